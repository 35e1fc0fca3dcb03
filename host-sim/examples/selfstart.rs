//! Issue 9 (self-start from rest) measurements, phase 1. Run from the repo root:
//!
//! ```sh
//! cargo run --release -p dsa-sim --example selfstart -- gain     # small-signal drive gain
//! cargo run --release -p dsa-sim --example selfstart -- start    # self-start, 0.5° and rest
//! cargo run --release -p dsa-sim --example selfstart -- onset    # μ onset at r3 = 60
//! cargo run --release -p dsa-sim --example selfstart -- agree    # averaged vs switching
//! cargo run --release -p dsa-sim --example selfstart -- growth   # growth rate vs linear
//! ```
//! Every case runs with the mapper's RL compensation off and on (the key
//! `mapper.rl_compensation`, dsa-core `MapperConfig::rl_compensation`).
use dsa_core::controller::{Controller, ControllerConfig};
use dsa_sim::config::params::RlCompensationMode;
use dsa_sim::plant::fidelity::{AveragedPlant, DriveCommand, Plant, PlantModel, SwitchingPlant};
use dsa_sim::plant::wing::MechState;
use dsa_sim::{simulate_with_controller, RunOptions, Scenario};
use rayon::prelude::*;

const LS_UH: [f64; 4] = [10.0, 90.0, 200.0, 300.0];

fn config(s: &Scenario, comp: bool) -> ControllerConfig {
    let mut s = s.clone();
    s.edit(|p| {
        p.mapper.rl_compensation = if comp {
            RlCompensationMode::On
        } else {
            RlCompensationMode::Off
        }
    })
    .expect("mapper.rl_compensation");
    s.controller_config().expect("config")
}

struct Out {
    t: Vec<f64>,
    phi: Vec<f64>,
    steady_deg: f64,
    freq: Option<f64>,
}

fn run(s: &Scenario, comp: bool) -> Out {
    let mut ctl = Controller::new(config(s, comp));
    let r = simulate_with_controller(s, &mut ctl, &RunOptions::default()).expect("run");
    Out {
        t: r.trace.t.clone(),
        phi: r.trace.phi.clone(),
        steady_deg: r.summary.amplitude_deg,
        freq: r.summary.frequency_hz,
    }
}

/// Peaks of |φ| (local maxima of |φ| between zero crossings): (t, |φ| in degrees).
fn peaks(o: &Out) -> Vec<(f64, f64)> {
    let mut p = Vec::new();
    let (mut best, mut tb) = (0.0f64, 0.0);
    for k in 1..o.phi.len() {
        if o.phi[k].signum() != o.phi[k - 1].signum() {
            if best > 0.0 {
                p.push((tb, best.to_degrees()));
            }
            best = 0.0;
        }
        if o.phi[k].abs() > best {
            best = o.phi[k].abs();
            tb = o.t[k];
        }
    }
    p
}

/// First time |φ| reaches `frac` of `target_deg` (None if never).
fn time_to(o: &Out, target_deg: f64, frac: f64) -> Option<f64> {
    let lim = (frac * target_deg).to_radians();
    o.t.iter()
        .zip(&o.phi)
        .find(|(_, p)| p.abs() >= lim)
        .map(|(t, _)| *t)
}

/// The default robot with the lumped wing (docs/physics.md §13 was measured on it).
fn lumped() -> Scenario {
    let mut s = Scenario::defaults();
    s.edit(|p| p.wing.model = dsa_sim::config::params::WingModel::Lumped)
        .unwrap();
    s
}

fn scen(kv: &[(&str, String)]) -> Scenario {
    let mut s = lumped();
    for (k, v) in kv {
        s.set_from_text(k, v)
            .unwrap_or_else(|e| panic!("{k}={v}: {e}"));
    }
    s
}

fn gain() {
    // Period-average current at a frozen speed (huge inertia) from both plants, against
    // the ideal |d|(V_s − K_e ω)/R, at ω = 0 (rest) and the compensated duty.
    let base = lumped();
    println!("L_uH  d       T_on_us  avg/ideal  sw/ideal  incr_gain  | comp_T_on_us comp_avg/ideal comp_sw/ideal");
    for l in LS_UH {
        let mut s = base.clone();
        s.edit(|p| p.motor.inductance_uh = l).unwrap();
        let mut m: PlantModel = s.plant_model();
        m.mech.inertia = 1e3;
        m.mech.stiffness = 0.0;
        m.mech.viscous = 0.0;
        m.mech.drag = 0.0;
        m.mech.coulomb = 0.0;
        let (vs, r) = (m.bridge.supply_v, m.motor.resistance);
        let period = 5e-4;
        let s0 = MechState {
            phi: 0.0,
            omega: 0.0,
        };
        let cur = |d: f64, sw: bool| -> f64 {
            let mut rd = Vec::new();
            if sw {
                SwitchingPlant::new(m, s0, 2e-6)
                    .run_period(DriveCommand::Drive { duty: d }, period, &[], &mut rd)
                    .mean_current
            } else {
                AveragedPlant::new(m, s0, period, false)
                    .run_period(DriveCommand::Drive { duty: d }, period, &[], &mut rd)
                    .mean_current
            }
        };
        let rl = config(&s, true).mapper().rl_compensation.unwrap();
        for d in [
            0.0005, 0.001, 0.002, 0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.4, 0.7,
        ] {
            let ideal = d * vs / r;
            let (a, w) = (cur(d, false), cur(d, true));
            let h = 1e-3 * d;
            let incr = (cur(d + h, false) - cur(d - h, false)) / (2.0 * h) / (vs / r);
            let dc = f64::from(rl.compensate(d as f32, 0.0, vs as f32, 0.7));
            let (ca, cw) = (cur(dc, false), cur(dc, true));
            println!(
                "{l:5} {d:<7} {:8.2} {:9.4} {:9.4} {:9.4}  | {:10.2} {:12.5} {:12.5}",
                d * period * 1e6,
                a / ideal,
                w / ideal,
                incr,
                dc * period * 1e6,
                ca / ideal,
                cw / ideal
            );
        }
        // Describing-function gain of a sinusoidal duty d_a sin θ (fundamental of the
        // average current over the ideal d_a V_s/R), uncompensated.
        print!("      DF gain (uncompensated) at d_a =");
        for da in [0.001, 0.003, 0.01, 0.03, 0.1] {
            let n = 200;
            let mut acc = 0.0;
            for k in 0..n {
                let th = std::f64::consts::PI * (k as f64 + 0.5) / n as f64;
                acc += cur(da * th.sin(), false) * th.sin();
            }
            let fund = 2.0 / n as f64 * acc; // (2/π)∫₀^π i sinθ dθ
            print!(" {da}: {:.3}", fund / (da * vs / r));
        }
        println!();
    }
}

fn fids() -> [&'static str; 2] {
    ["averaged", "switching"]
}

fn start() {
    // (a) noise off, from 0.5°; (b) exact rest, default noise, 20 seeds.
    println!("case            fid        L_uH comp  steady_deg  t90_s (0.5 s goal)  [rest: n_ok/20, worst t90]");
    let mut jobs = Vec::new();
    for f in fids() {
        for l in LS_UH {
            for comp in [false, true] {
                jobs.push((f, l, comp));
            }
        }
    }
    let res: Vec<String> = jobs
        .par_iter()
        .map(|&(f, l, comp)| {
            let a = run(
                &scen(&[
                    ("sim.fidelity", f.into()),
                    ("motor.inductance_uh", l.to_string()),
                    ("sim.initial_phi_deg", "0.5".into()),
                    ("adc.noise_mv", "0".into()),
                    ("sim.duration_s", "1.5".into()),
                    ("sim.analysis_window_s", "0.5".into()),
                ]),
                comp,
            );
            let ta = time_to(&a, a.steady_deg.max(1e-9), 0.9);
            let mut ok = 0;
            let mut worst: f64 = 0.0;
            let mut amps = Vec::new();
            for seed in 1..=20u64 {
                let b = run(
                    &scen(&[
                        ("sim.fidelity", f.into()),
                        ("motor.inductance_uh", l.to_string()),
                        ("sim.initial_phi_deg", "0".into()),
                        ("sim.seed", seed.to_string()),
                        ("sim.duration_s", "1.5".into()),
                        ("sim.analysis_window_s", "0.5".into()),
                    ]),
                    comp,
                );
                amps.push(b.steady_deg);
                // 90 % of the steady amplitude of a started run (the 0.5° run's).
                let target = if a.steady_deg > 10.0 { a.steady_deg } else { 60.0 };
                match time_to(&b, target, 0.9) {
                    Some(t) if t <= 0.5 => {
                        ok += 1;
                        worst = worst.max(t);
                    }
                    Some(t) => worst = worst.max(t),
                    None => worst = f64::INFINITY,
                }
            }
            let amin = amps.iter().cloned().fold(f64::INFINITY, f64::min);
            format!(
                "0.5°/rest  {f:10} {l:5} {:4}  {:9.2}  {:>8}   rest: {ok:2}/20 worst {worst:.3} s (min steady {amin:.2}°)",
                if comp { "on" } else { "off" },
                a.steady_deg,
                ta.map_or("never".into(), |t| format!("{t:.3}")),
            )
        })
        .collect();
    for r in res {
        println!("{r}");
    }
}

/// Envelope growth (1/s) from peaks in [t0, t1], least squares on ln peak.
fn growth(o: &Out, t0: f64, t1: f64, max_deg: f64) -> Option<f64> {
    let p: Vec<(f64, f64)> = peaks(o)
        .into_iter()
        .filter(|&(t, a)| t >= t0 && t <= t1 && a < max_deg)
        .collect();
    if p.len() < 4 {
        return None;
    }
    let n = p.len() as f64;
    let (mt, ml) = (
        p.iter().map(|x| x.0).sum::<f64>() / n,
        p.iter().map(|x| x.1.ln()).sum::<f64>() / n,
    );
    let num: f64 = p.iter().map(|x| (x.0 - mt) * (x.1.ln() - ml)).sum();
    let den: f64 = p.iter().map(|x| (x.0 - mt).powi(2)).sum();
    Some(num / den)
}

fn growth_cmd() {
    // Small oscillation from 0.5°, noise off and a 16-bit ADC (quantisation out of the
    // way) and the default 12-bit with noise: envelope growth over the peaks below 5°
    // in the first 0.4 s, against the linear +26.6 1/s.
    println!("fid        L_uH comp adc        growth_1/s (linear +26.57)");
    let mut jobs = Vec::new();
    for f in fids() {
        for l in LS_UH {
            for comp in [false, true] {
                for adc in ["16bit", "default"] {
                    jobs.push((f, l, comp, adc));
                }
            }
        }
    }
    let res: Vec<String> = jobs
        .par_iter()
        .map(|&(f, l, comp, adc)| {
            let mut kv = vec![
                ("sim.fidelity", f.to_string()),
                ("motor.inductance_uh", l.to_string()),
                ("sim.initial_phi_deg", "0.5".into()),
                ("sim.duration_s", "0.5".into()),
                ("sim.analysis_window_s", "0.2".into()),
            ];
            if adc == "16bit" {
                kv.push(("adc.bits", "16".into()));
                kv.push(("adc.noise_mv", "0".into()));
            }
            let o = run(&scen(&kv), comp);
            let g = growth(&o, 0.0, 0.4, 5.0);
            format!(
                "{f:10} {l:5} {:4} {adc:8} {}",
                if comp { "on" } else { "off" },
                g.map_or("—".into(), |g| format!("{g:+.2}"))
            )
        })
        .collect();
    for r in res {
        println!("{r}");
    }
}

/// Grows (true) or decays from a 1° start at μ, r3 = 60 over 0.8 s.
fn grows(f: &str, l: f64, comp: bool, mu: f64) -> bool {
    let o = run(
        &scen(&[
            ("sim.fidelity", f.into()),
            ("motor.inductance_uh", l.to_string()),
            ("dsa.mu", mu.to_string()),
            ("sim.initial_phi_deg", "1".into()),
            ("sim.duration_s", "0.8".into()),
            ("sim.analysis_window_s", "0.3".into()),
        ]),
        comp,
    );
    let p = peaks(&o);
    let first: Vec<f64> = p.iter().filter(|x| x.0 < 0.15).map(|x| x.1).collect();
    let last: Vec<f64> = p.iter().filter(|x| x.0 > 0.65).map(|x| x.1).collect();
    if first.is_empty() || last.is_empty() {
        return false;
    }
    let m = |v: &[f64]| v.iter().sum::<f64>() / v.len() as f64;
    m(&last) > m(&first)
}

fn onset() {
    println!("fid        L_uH comp  μ_onset (1° start, default ADC+noise; linear 14.56)");
    let mut jobs = Vec::new();
    for f in fids() {
        for l in LS_UH {
            for comp in [false, true] {
                jobs.push((f, l, comp));
            }
        }
    }
    let res: Vec<String> = jobs
        .par_iter()
        .map(|&(f, l, comp)| {
            let (mut lo, mut hi) = (5.0f64, 125.0f64);
            if grows(f, l, comp, lo) {
                return format!("{f:10} {l:5} {comp:5} < {lo}");
            }
            if !grows(f, l, comp, hi) {
                return format!("{f:10} {l:5} {comp:5} > {hi}");
            }
            for _ in 0..8 {
                let mid = 0.5 * (lo + hi);
                if grows(f, l, comp, mid) {
                    hi = mid;
                } else {
                    lo = mid;
                }
            }
            format!(
                "{f:10} {l:5} {:4}  {:.2} ({:+.1} % of linear)",
                if comp { "on" } else { "off" },
                0.5 * (lo + hi),
                (0.5 * (lo + hi) / 14.56 - 1.0) * 100.0
            )
        })
        .collect();
    for r in res {
        println!("{r}");
    }
}

fn agree() {
    // Seeded random points over the issue's ranges plus the issue's worst point (μ 78,
    // r3 123 at the default inertia): amplitude difference switching vs averaged.
    let mut pts = vec![(78.0, 123.0, 600.0)];
    let mut x: u64 = 0x9E37_79B9_7F4A_7C15;
    let mut rnd = || {
        x ^= x << 13;
        x ^= x >> 7;
        x ^= x << 17;
        (x >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..11 {
        let mu = 78.0 + rnd() * (217.0 - 78.0);
        let r3 = 28.0 + rnd() * (123.0 - 28.0);
        let iw = 419.0 + rnd() * (888.0 - 419.0); // wing.inertia_g_mm2
        pts.push((mu, r3, iw));
    }
    println!("mu     r3    I_wing  L_uH comp  A_avg   A_sw   dA%    f_avg  f_sw  df%");
    let mut jobs = Vec::new();
    for &(mu, r3, iw) in &pts {
        for l in [90.0, 200.0] {
            for comp in [false, true] {
                jobs.push((mu, r3, iw, l, comp));
            }
        }
    }
    let res: Vec<String> = jobs
        .par_iter()
        .map(|&(mu, r3, iw, l, comp)| {
            let kv = |f: &str| {
                scen(&[
                    ("sim.fidelity", f.into()),
                    ("motor.inductance_uh", l.to_string()),
                    ("dsa.mu", format!("{mu:.3}")),
                    ("dsa.r3_per_s", format!("{r3:.3}")),
                    ("wing.inertia_g_mm2", format!("{iw:.1}")),
                    ("sim.initial_phi_deg", "5".into()),
                    ("sim.duration_s", "2".into()),
                    ("sim.analysis_window_s", "1".into()),
                ])
            };
            let a = run(&kv("averaged"), comp);
            let b = run(&kv("switching"), comp);
            let fa = a.freq.unwrap_or(f64::NAN);
            let fb = b.freq.unwrap_or(f64::NAN);
            format!(
                "{mu:6.1} {r3:5.1} {iw:6.1} {l:5} {:4} {:6.2} {:6.2} {:+6.2} {:6.2} {:6.2} {:+5.2}",
                if comp { "on" } else { "off" },
                a.steady_deg,
                b.steady_deg,
                (a.steady_deg / b.steady_deg - 1.0) * 100.0,
                fa,
                fb,
                (fa / fb - 1.0) * 100.0
            )
        })
        .collect();
    for r in res {
        println!("{r}");
    }
}

fn coulomb() {
    // Gearbox Coulomb friction τ_c (tanh over ω_c = 0.5 rad/s), compensation on, 200 µH:
    // steady amplitude from exact rest (default noise, seed 1) and from released angles;
    // RMS drive torque at rest (first 50 ms) against τ_c.
    let angles = [0.1, 0.2, 0.3, 0.5, 1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 12.0];
    let mut jobs = Vec::new();
    for f in fids() {
        for tc in [0.005, 0.02, 0.05, 0.2, 0.55] {
            jobs.push((f, tc));
        }
    }
    let res: Vec<String> = jobs
        .par_iter()
        .map(|&(f, tc)| {
            let base = |phi0: f64, noise: bool| {
                let mut kv = vec![
                    ("sim.fidelity", f.to_string()),
                    ("motor.coulomb_n_mm", tc.to_string()),
                    ("sim.initial_phi_deg", phi0.to_string()),
                    ("sim.duration_s", "1.5".into()),
                    ("sim.analysis_window_s", "0.5".into()),
                ];
                if !noise {
                    kv.push(("adc.noise_mv", "0".into()));
                }
                scen(&kv)
            };
            let mut ctl = Controller::new(config(&base(0.0, true), true));
            let r = simulate_with_controller(&base(0.0, true), &mut ctl, &RunOptions::default())
                .expect("run");
            let n = 100.min(r.trace.current.len());
            let kt = r.scenario.params().motor.kt_n_mm_per_a;
            let rms = (r.trace.current[..n].iter().map(|i| i * i).sum::<f64>() / n as f64).sqrt() * kt;
            let mut line = format!(
                "{f:10} τ_c {tc:5} N·mm: rest → {:6.2}°, drive torque RMS at rest {rms:.2e} N·mm; released (noise on) from",
                r.summary.amplitude_deg
            );
            for a in angles {
                let o = run(&base(a, true), true);
                line.push_str(&format!(" {a}°→{:.1}", o.steady_deg));
            }
            line
        })
        .collect();
    for r in res {
        println!("{r}");
    }
}

fn main() {
    match std::env::args().nth(1).as_deref() {
        Some("gain") => gain(),
        Some("start") => start(),
        Some("onset") => onset(),
        Some("agree") => agree(),
        Some("growth") => growth_cmd(),
        Some("coulomb") => coulomb(),
        _ => eprintln!("usage: selfstart gain|start|onset|agree|growth"),
    }
}
