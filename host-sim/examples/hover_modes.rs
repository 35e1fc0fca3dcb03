//! The open-air hover's attitude modes (docs/freeflight.md, "Open-air attitude: the hover's
//! modes"): `cargo run --release -p dsa-sim --example hover_modes -- SCENARIO [ttw=R]
//! [tilt_deg=D] [map] [key=value ...]`. `ttw=R`: the lift-matched hover (chassis mass so
//! that the thrust at rest is R × weight); `map`: the design map over damper size, offset,
//! wake fraction and stroke-plane height.

use dsa_sim::studies::hover_modes::{lift_matched, mode_report, Eigen, ModeOptions, ModeReport};
use dsa_sim::Scenario;

fn eig(e: &Eigen) -> String {
    format!("{:+.2} ± {:.2}i", e.re, e.im)
}

fn print_report(r: &ModeReport) {
    let h = &r.slopes;
    println!(
        "m {:.3} g, J_x {:.3e}, J_y {:.3e} kg m2, T {:.2} mN (at rest {:.2}; W {:.2}), climb {:.3} m/s (body axial {:.3}), v_i {:.3} m/s, {} cycles of {} periods, max tilt {:.2} deg",
        h.mass * 1e3,
        h.inertia.0,
        h.inertia.1,
        h.thrust * 1e3,
        h.thrust_at_rest * 1e3,
        h.mass * 9.80665e3,
        h.climb,
        h.base_speed,
        h.induced_velocity,
        h.cycles,
        h.cycle_periods,
        h.max_tilt.to_degrees()
    );
    for (name, j) in [("wings", h.wings), ("dampers", h.dampers)] {
        println!("{name} jacobian rows Fx Fy Fz Mx My Mz / cols vx vy vz wx wy wz");
        for row in 0..6 {
            let v: Vec<String> = (0..6).map(|c| format!("{:+.3e}", j[(row, c)])).collect();
            println!("  {}", v.join(" "));
        }
    }
    for (name, a) in [("pitch", &r.pitch), ("roll", &r.roll)] {
        let axis = if name == "pitch" {
            dsa_sim::studies::hover_modes::Axis::Pitch
        } else {
            dsa_sim::studies::hover_modes::Axis::Roll
        };
        for (part, jac) in [
            ("wings", h.wings),
            ("wings captive", r.captive_wings),
            ("dampers", h.dampers),
            ("total", h.total()),
            ("total captive", r.captive_wings + h.dampers),
        ] {
            let m = h.axis_of(axis, &jac);
            let (b, s, k) = m.lumped();
            println!(
                "{name} {part}: X_u {:+.3e} X_q {:+.3e} M_u {:+.3e} M_q {:+.3e} | B {:.3e} S {:+.3e} K {:.3e} (S/B {:+.1} mm)",
                m.force_per_speed, m.force_per_rate, m.moment_per_speed, m.moment_per_rate,
                b, s, k, s / b * 1e3
            );
        }
        let all: Vec<String> = a.model.eigenvalues().iter().map(eig).collect();
        let cap: Vec<String> = a.captive_model.eigenvalues().iter().map(eig).collect();
        println!("{name}: captive eigenvalues {}", cap.join(", "));
        println!(
            "{name}: frozen eigenvalues {} | kinematic M_tilt {:+.3e} N m/rad -> {} | all unresolved {:+.3e} -> {} | nonlinear {:?}: {}",
            all.join(", "),
            a.kinematic_moment_per_tilt,
            eig(&a.with_kinematics),
            a.unresolved_moment_per_tilt,
            eig(&a.with_unresolved),
            a.outcome,
            a.nonlinear.map_or("no fit".to_string(), |f| format!(
                "growth {:+.2} /s, freq {:.2} rad/s, residual {:.3}, span {:.2}-{:.2} s",
                f.growth, f.frequency, f.residual, f.span_s.0, f.span_s.1
            ))
        );
    }
    let c: Vec<String> = r.coupled.iter().map(eig).collect();
    println!("coupled (frozen): {}", c.join(", "));
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: hover_modes SCENARIO [ttw=R] [tilt_deg=D] [map] [key=value ...]")?;
    let mut s = Scenario::from_toml_file(std::path::Path::new(&path))?;
    let (mut ttw, mut tilt_deg, mut map) = (None, 0.5_f64, false);
    for kv in args {
        if kv == "map" {
            map = true;
            continue;
        }
        let (k, v) = kv.split_once('=').ok_or("key=value")?;
        match k {
            "ttw" => ttw = Some(v.parse::<f64>()?),
            "tilt_deg" => tilt_deg = v.parse::<f64>()?,
            _ => s.set_from_text(k, v)?,
        }
    }
    s.check_consistency()?;
    let o = ModeOptions::default();
    let lift_match = |s: &Scenario| -> Result<Scenario, Box<dyn std::error::Error>> {
        Ok(match ttw {
            Some(r) => {
                let (s2, c) = lift_matched(s, r, &o)?;
                eprintln!("lift-matched T/W {r}: chassis {:.3} g", c * 1e3);
                s2
            }
            None => s.clone(),
        })
    };
    if !map {
        let s = lift_match(&s)?;
        print_report(&mode_report(&s, &o, tilt_deg.to_radians())?);
        return Ok(());
    }
    println!("| sail area × | offset mm | wake fraction | stroke plane mm | pitch frozen | pitch captive | roll frozen | roll captive | pitch / roll nonlinear growth (1/s) |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for scale in [1.0, 2.0, 4.0] {
        for offset in [70.0, 100.0] {
            for wake in [0.25, 1.0] {
                for plane in [45.0, 30.0, 15.0, 0.0, -15.0] {
                    let mut c = s.clone();
                    c.edit(|p| {
                        p.damper.sail_width_mm *= scale;
                        p.damper.offset_mm = offset;
                        p.damper.wake_fraction = wake;
                        p.body.stroke_plane_mm = plane;
                    })?;
                    let c = lift_match(&c)?;
                    let r = mode_report(&c, &o, tilt_deg.to_radians())?;
                    let g = |a: &dsa_sim::studies::hover_modes::AxisReport| {
                        a.nonlinear
                            .map_or("–".to_string(), |f| format!("{:+.2}", f.growth))
                    };
                    println!(
                        "| {scale} | {offset} | {wake} | {plane} | {} | {} | {} | {} | {} / {} |",
                        eig(&r.pitch.frozen),
                        eig(&r.pitch.captive),
                        eig(&r.roll.frozen),
                        eig(&r.roll.captive),
                        g(&r.pitch),
                        g(&r.roll)
                    );
                }
            }
        }
    }
    Ok(())
}
