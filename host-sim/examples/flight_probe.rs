//! Prints a flight's body state every 25 ms (a probe for docs/freeflight.md):
//! `cargo run --release -p dsa-sim --example flight_probe -- SCENARIO [key=value ...]`.

use dsa_sim::sim::RunOptions;
use dsa_sim::studies::flight::{simulate_flight, Release};
use dsa_sim::Scenario;

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let mut args = std::env::args().skip(1);
    let path = args
        .next()
        .ok_or("usage: flight_probe SCENARIO [key=value ...]")?;
    let mut s = Scenario::from_toml_file(std::path::Path::new(&path))?;
    for kv in args {
        let (k, v) = kv.split_once('=').ok_or("key=value")?;
        s.set_from_text(k, v)?;
    }
    s.check_consistency()?;
    let af = dsa_sim::studies::flight::Airframe::of(&s)?;
    println!(
        "mass {:.4} g, com z {:.2} mm, J diag {:.3e} {:.3e} {:.3e}, offdiag max {:.1e}, foot {:.1} mm, c {:.1} g mm2, r_cp {:.2} mm, chord {:.2} mm",
        af.body.mass * 1e3,
        af.body.centre_of_mass.z * 1e3,
        af.body.inertia[(0, 0)],
        af.body.inertia[(1, 1)],
        af.body.inertia[(2, 2)],
        af.body.inertia[(0, 1)].abs().max(af.body.inertia[(0, 2)].abs()).max(af.body.inertia[(1, 2)].abs()),
        af.foot * 1e3,
        af.rotor_coupling * 1e9,
        af.pressure_centre.radius * 1e3,
        af.pressure_centre.chord * 1e3
    );
    if let Some(d) = af.dampers {
        println!(
            "disk {:.4} m2, upper z {:.1} mm inflow {:.3}, lower z {:.1} mm inflow {:.3}, vi(49 mN) {:.3} m/s",
            d.disk_area,
            d.upper.z * 1e3,
            d.upper.inflow,
            d.lower.z * 1e3,
            d.lower.inflow,
            d.induced_velocity(0.049)
        );
    }
    let r = simulate_flight(&s, &Release::default(), &RunOptions::default())?;
    println!("t_s height_mm vz_m_s tilt_deg roll pitch yaw wx wy wz lift_l_mn lift_r_mn x_mm y_mm");
    let z0 = r.pose[0].translation.vector.z;
    for (k, t) in r.t_s.iter().enumerate() {
        if k % 50 != 49 {
            continue;
        }
        let p = r.pose[k];
        let (ro, pi, ya) = p.rotation.euler_angles();
        let tilt = (p.rotation * nalgebra::Vector3::z())
            .z
            .clamp(-1.0, 1.0)
            .acos();
        let w = r.omega[k];
        let lo = k.saturating_sub(49);
        let mean =
            |j: usize| r.lift_n[lo..=k].iter().map(|l| l[j]).sum::<f64>() / (k - lo + 1) as f64;
        println!(
            "{t:.3} {:.1} {:.3} {:.1} {:.1} {:.1} {:.1} {:.2} {:.2} {:.2} {:.1} {:.1} {:.1} {:.1}",
            (p.translation.vector.z - z0) * 1e3,
            r.velocity[k].z,
            tilt.to_degrees(),
            ro.to_degrees(),
            pi.to_degrees(),
            ya.to_degrees(),
            w.x,
            w.y,
            w.z,
            mean(0) * 1e3,
            mean(1) * 1e3,
            p.translation.vector.x * 1e3,
            p.translation.vector.y * 1e3,
        );
    }
    let k0 = (r.release_s / 5e-4) as usize;
    let held = &r.wing_torque_nm[k0 / 2..k0];
    let m = held.iter().fold(nalgebra::Vector3::zeros(), |a, t| a + t) / held.len() as f64;
    println!(
        "mean wing torque while held (N·mm): {:.4} {:.4} {:.4}",
        m.x * 1e3,
        m.y * 1e3,
        m.z * 1e3
    );
    println!("{}", serde_json::to_string(&r.summary)?);
    Ok(())
}
