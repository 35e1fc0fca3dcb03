//! The calibrated blade-element wing (`wing.model = "blade_element"`, docs/physics.md §14)
//! against the paper's numbers: 91.2 mN lift (Fig. S1), the nominal 22 Hz / 68°, the
//! 15.5 Hz wing-attached resonance (Fig. S3) and the 24.1 Hz motor-only resonance.

use dsa_core::controller::Mode;
use dsa_sim::config::params::{TrackwayMount, WingModel};
use dsa_sim::sim::RunOptions;
use dsa_sim::studies::trackway::simulate_trackway;
use dsa_wing_tests::{scenario, summary};

fn blade(p: &mut dsa_sim::config::params::Params) {
    p.wing.model = WingModel::BladeElement;
    // A push: the hinge losses make the small-signal onset from the default 5° too weak
    // on the RL bridge (docs/physics.md §14).
    p.sim.initial_phi_deg = 20.0;
}

// Nominal point μ = 125, r3 = 60 (paper: 22 Hz, 68°, simulation). Expected 22 ± 1 Hz and
// 68 ± 5°, as the lumped wing's test; ours 22.09 Hz / 70.06° (switching 22.08 Hz /
// 70.16°; 21.94 Hz / 68.9° before issue 9's RL compensation and ON-window averaged plant).
#[test]
fn nominal_point() {
    for fidelity in ["averaged", "switching"] {
        let s = summary(&scenario(|p| {
            blade(p);
            if fidelity == "switching" {
                p.sim.fidelity = dsa_sim::config::params::Fidelity::Switching;
            }
        }));
        let f = s.frequency_hz.expect("oscillating");
        eprintln!("{fidelity}: {f:.3} Hz, {:.2}°", s.amplitude_deg);
        assert!((f - 22.0).abs() <= 1.0, "{fidelity}: {f}");
        assert!(
            (s.amplitude_deg - 68.0).abs() <= 5.0,
            "{fidelity}: {}",
            s.amplitude_deg
        );
    }
}

// Maximum lift (paper 91.2 mN = 1.8 × the 5 g weight, Fig. S1), read as both wings'
// stroke-averaged lift on a load cell at the nominal operating point, where the drive is
// at the 0.7 duty limit for ≈ 30 % of the periods: the robot's two wings with their
// crossed strings, the last 0.5 s of 2 s. Expected within 5 % (ours 91.96 mN, +0.8 %;
// 89.4 mN before issue 9).
#[test]
fn maximum_lift() {
    let s = scenario(|p| {
        blade(p);
        p.trackway.mount = TrackwayMount::LoadCell;
        p.sim.duration_s = 2.0;
        p.sim.analysis_window_s = 0.5;
    });
    let r = simulate_trackway(
        &s,
        &RunOptions {
            record: false,
            progress: None,
        },
    )
    .unwrap();
    let l = r.summary.lift_mn;
    eprintln!(
        "lift {l:.2} mN (left {:.2}, right {:.2})",
        r.summary.left_lift_mn, r.summary.right_lift_mn
    );
    assert!((l / 91.2 - 1.0).abs() <= 0.05, "{l}");
    assert_eq!(r.summary.max_height_mm, 0.0, "the load cell holds the body");
}

// Wing-attached resonance (paper 15.5 Hz, n = 5, Fig. S3): synchronous drive at duty
// amplitude 0.2 swept 13–19 Hz, the parabola through the three largest strokes peaks
// within 15.5 ± 0.5 Hz (ours 15.14 Hz). The motor-only resonance √(k/(I_m + I_hub)) is
// the paper's 24.1 Hz to 0.5 % (541 + 22 g·mm², k = 12.9 N·mm/rad).
#[test]
fn resonances() {
    let freqs: Vec<f64> = (0..13).map(|i| 13.0 + 0.5 * f64::from(i)).collect();
    let amps: Vec<f64> = freqs
        .iter()
        .map(|f| {
            summary(&scenario(|p| {
                p.wing.model = WingModel::BladeElement;
                p.sim.mode = Mode::Sync;
                p.sync.amplitude = 0.2;
                p.sync.frequency_hz = *f;
                p.sim.duration_s = 3.0;
                p.sim.analysis_window_s = 1.0;
            }))
            .amplitude_deg
        })
        .collect();
    let i = (0..amps.len()).fold(0, |m, j| if amps[j] > amps[m] { j } else { m });
    assert!(i > 0 && i + 1 < amps.len(), "peak at the edge: {amps:?}");
    let (a, b, c) = (amps[i - 1], amps[i], amps[i + 1]);
    let peak = freqs[i] + 0.5 * 0.5 * (a - c) / (a - 2.0 * b + c);
    eprintln!("synchronous peak {peak:.2} Hz, {amps:.1?}");
    assert!((peak - 15.5).abs() <= 0.5, "{peak}");
    let s = scenario(|p| p.wing.model = WingModel::BladeElement);
    let i_motor = s.motor().inertia + s.wing().hub_inertia;
    let f = (s.wing().stiffness / i_motor).sqrt() / std::f64::consts::TAU;
    assert!((f / 24.1 - 1.0).abs() < 5e-3, "{f}");
}

// The lumped wing (`wing.model = "lumped"`, the figure tests' robot) is untouched by the
// blade-element keys: its mechanics are the old formula (600 + 541 g·mm², Γ = 4.93e-4
// N·mm·s²), without lift.
#[test]
fn lumped_wing_is_unchanged() {
    let s = scenario(|_| {});
    assert_eq!(s.params().wing.model, WingModel::Lumped);
    let m = s.mechanics();
    assert_eq!(m.inertia, (600.0 + 541.0) * 1e-9);
    assert_eq!(m.drag, 4.93e-4 * 1e-3);
    assert_eq!(m.lift(100.0), 0.0);
}

// The built-in default robot (`Scenario::default()`, no key changed: the 5° start, μ = 125,
// r3 = 60, averaged plant, the last 1 s of 2 s) is the blade-element wing, at the paper's
// Fig. 3 star 22 ± 1 Hz / 68 ± 5° (measured 22.09 Hz / 70.06°), and the single wing lifts:
// its time-mean lift over the analysis window, the plant's own lift law
// `Mechanics::lift(φ')` averaged over the period-end samples (2 kHz, ≈ 90 a stroke), is
// positive (measured 48.64 mN; below the 91.2 mN of both wings, Fig. S1).
#[test]
fn default_robot_is_the_blade_element_wing() {
    let s = dsa_sim::Scenario::default();
    assert_eq!(s.params().wing.model, WingModel::BladeElement);
    let run = dsa_sim::sim::simulate_with(
        &s,
        &RunOptions {
            record: true,
            progress: None,
        },
    )
    .unwrap();
    let sm = &run.summary;
    let f = sm.frequency_hz.expect("oscillating");
    let window = s.params().sim.duration_s - s.params().sim.analysis_window_s;
    let m = s.mechanics();
    let lifts: Vec<f64> = (0..run.trace.t.len())
        .filter(|&k| run.trace.t[k] > window)
        .map(|k| m.lift(run.trace.phi_dot[k]))
        .collect();
    let lift_mn = 1e3 * lifts.iter().sum::<f64>() / lifts.len() as f64;
    eprintln!(
        "default robot: {f:.3} Hz, {:.2}°, one wing's lift {lift_mn:.2} mN",
        sm.amplitude_deg
    );
    assert!((f - 22.0).abs() <= 1.0, "{f}");
    assert!(
        (sm.amplitude_deg - 68.0).abs() <= 5.0,
        "{}",
        sm.amplitude_deg
    );
    assert!(lift_mn > 0.0 && lift_mn < 91.2, "{lift_mn}");
}
