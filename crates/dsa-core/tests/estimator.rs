//! Both estimators on synthesised terminal waveforms.
//!
//! The waveform of one PWM period of a TB9051FTG-style bridge at `Vs` = 15 V, as
//! PHYSICS-NOTES §4 describes it: drive (differential ±Vs, less the switch drops) for the
//! ON time; at turn-off the winding current keeps flowing through the body diodes, so the
//! differential clamps at ∓(Vs + 2 Vf) for a few µs; then the terminals show the
//! back-EMF `Ke·ω` plus Gaussian ADC noise. The speed profile is known, `ω(t) = 150
//! sin(2π·22 t)` rad/s (the nominal wingbeat: 68° half amplitude at 22 Hz gives 164
//! rad/s peak), and the duty follows the paper's saturated drive, so the off window
//! shrinks to 30 % of the period at the peaks.

use dsa_core::controller::{Controller, ControllerConfig, Mode, TickInput};
use dsa_core::estimator::{
    reconstruct, EstimatorConfig, FreeRunningConfig, SyncConfig, TerminalSample,
};

const VS: f64 = 15.0;
const VF: f64 = 0.7;
const KE: f64 = 0.0157;
const T: f64 = 5e-4;
const CLAMP_S: f64 = 6e-6;

fn omega(t: f64) -> f64 {
    150.0 * libm::sin(2.0 * core::f64::consts::PI * 22.0 * t)
}

/// Deterministic Gaussian noise (Box–Muller over a 64-bit LCG): no extra dependency.
struct Noise(u64);
impl Noise {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    fn gauss(&mut self, sigma: f64) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        sigma * libm::sqrt(-2.0 * libm::log(u1)) * libm::cos(2.0 * core::f64::consts::PI * u2)
    }
}

/// Terminal voltages at time `t` within period `k` driven with signed duty `d`.
fn terminals(t: f64, period_start: f64, d: f64, noise: &mut Noise) -> TerminalSample {
    let tau = t - period_start;
    let on = d.abs() * T;
    let (v1, v2) = if tau < on {
        if d > 0.0 {
            (VS - 0.1, 0.1)
        } else {
            (0.1, VS - 0.1)
        }
    } else if d != 0.0 && tau < on + CLAMP_S {
        // Freewheeling through the body diodes, opposite polarity to the drive.
        if d > 0.0 {
            (-VF, VS + VF)
        } else {
            (VS + VF, -VF)
        }
    } else {
        // Floating at back-EMF; the divider reference splits it about ground.
        let e = KE * omega(t);
        (0.5 * e + noise.gauss(0.01), -0.5 * e + noise.gauss(0.01))
    };
    TerminalSample {
        v1: v1 as f32,
        v2: v2 as f32,
    }
}

/// The duty the paper's saturated dSA drive would apply: roughly in phase with the
/// velocity, saturated at 0.7.
fn duty_for(t: f64) -> f64 {
    (omega(t) / 100.0).clamp(-0.7, 0.7)
}

/// Runs `periods` PWM periods; returns (estimate, true speed at the reference instant)
/// per period, where the reference instant is the middle of that period's off window.
fn run(estimator: EstimatorConfig, periods: usize) -> Vec<(f64, f64, bool)> {
    let cfg = ControllerConfig::builder()
        .estimator(estimator)
        .try_build()
        .unwrap();
    let mut ctl = Controller::new(cfg);
    ctl.set_mode(Mode::Off); // the duty pattern is imposed by the test, not the filter
    let mut noise = Noise(7);
    let mut out = Vec::new();
    let mut plan = ctl.last_output().next_plan;
    let adc_dt = 1e-4;
    let adc_phase = 37e-6; // unsynchronised free-running ADC
    let mut next_adc = adc_phase;
    for k in 0..periods {
        let t0 = k as f64 * T;
        let d = duty_for(t0);
        // The plan the controller made was for its own (coast) command; for the
        // synchronised method re-plan for the duty actually imposed here.
        if let EstimatorConfig::Synchronized(s) = estimator {
            plan = s.plan((d.abs() * T) as f32, T as f32);
        }
        let mut sync = Vec::new();
        for i in 0..plan.count {
            let ts = t0 + f64::from(plan.first_offset_s) + f64::from(i) * f64::from(plan.spacing_s);
            sync.push(terminals(ts, t0, d, &mut noise));
        }
        while next_adc < t0 + T {
            ctl.on_adc_sample(terminals(next_adc, t0, d, &mut noise));
            next_adc += adc_dt;
        }
        let o = ctl.tick(&TickInput {
            sync_samples: &sync,
            supply_v: 15.0,
        });
        let t_ref = t0 + 0.5 * (d.abs() * T + T);
        out.push((f64::from(o.omega_est), omega(t_ref), o.omega_valid));
    }
    out
}

fn rms_error(v: &[(f64, f64, bool)]) -> f64 {
    let s: f64 = v.iter().map(|(e, w, _)| (e - w) * (e - w)).sum();
    libm::sqrt(s / v.len() as f64)
}

// Synchronised: 4 samples × 10 mV noise per terminal → differential σ ≈ 14 mV/√4 = 7 mV
// = 0.45 rad/s, plus the speed change over the 15 µs burst (< 0.3 rad/s). We allow
// 1.5 rad/s RMS (1 % of the 150 rad/s amplitude).
#[test]
fn synchronised_recovers_speed_profile() {
    let r = run(EstimatorConfig::Synchronized(SyncConfig::default()), 200);
    assert!(
        r.iter().all(|x| x.2),
        "every period has a coast window at duty ≤ 0.7"
    );
    let e = rms_error(&r);
    eprintln!("synchronised estimator: RMS error {e:.3} rad/s over 200 periods");
    assert!(e < 1.5, "RMS error {e} rad/s");
    // Sign correct in both directions of rotation.
    for (est, w, _) in &r {
        if w.abs() > 10.0 {
            assert_eq!(est.signum(), w.signum(), "{est} vs {w}");
        }
    }
}

// Free-running (paper): 1–3 valid samples per period, spread over the off window and
// not centred on it. The speed changes by up to 20 700 rad/s² × 150 µs ≈ 3 rad/s across
// the window; with the noise, we allow 4 rad/s RMS (2.7 % of the amplitude).
#[test]
fn free_running_recovers_speed_profile() {
    let r = run(
        EstimatorConfig::FreeRunning(FreeRunningConfig::default()),
        200,
    );
    let e = rms_error(&r);
    eprintln!("free-running estimator: RMS error {e:.3} rad/s over 200 periods");
    assert!(e < 4.0, "RMS error {e} rad/s");
    for (est, w, _) in &r {
        if w.abs() > 15.0 {
            assert_eq!(est.signum(), w.signum(), "{est} vs {w}");
        }
    }
}

// With no off window (a synchronised plan that fits nothing, or brake), the estimate is
// not valid and the held value is reported.
#[test]
fn no_off_window_is_invalid() {
    let s = SyncConfig::default();
    // 99 % duty leaves 5 µs: less than blanking + guard.
    assert_eq!(s.plan(0.99 * T as f32, T as f32).count, 0);
    let cfg = ControllerConfig::builder().try_build().unwrap();
    let mut ctl = Controller::new(cfg);
    let o = ctl.tick(&TickInput {
        sync_samples: &[TerminalSample { v1: 1.0, v2: 0.0 }],
        supply_v: 15.0,
    });
    assert!(o.omega_valid);
    let o = ctl.tick(&TickInput {
        sync_samples: &[],
        supply_v: 15.0,
    });
    assert!(!o.omega_valid);
    // held value: the f32 calibration of 1 V (1/0.0157 = 63.69 rad/s)
    assert!((f64::from(o.omega_est) - 1.0 / KE).abs() < 1e-4);
    // Samples of the ON phase (15 V) are rejected, not averaged in.
    let o = ctl.tick(&TickInput {
        sync_samples: &[TerminalSample { v1: 15.0, v2: 0.0 }],
        supply_v: 15.0,
    });
    assert!(!o.omega_valid);
}

// The paper's offline reconstruction bridges the PWM-on gaps of a ramp exactly: linear
// interpolation of a linear signal is exact.
#[test]
fn reconstruction_is_exact_on_a_ramp() {
    let n = 100;
    let truth: Vec<f32> = (0..n).map(|i| -2.0 + 0.04 * i as f32).collect();
    let mut samples = truth.clone();
    for (i, s) in samples.iter_mut().enumerate() {
        if i % 5 < 3 && i > 0 && i < n - 1 {
            *s = 15.0; // PWM on
        }
    }
    let mut out = vec![0.0; n];
    let valid = reconstruct(&samples, 8.0, &mut out);
    assert!(valid >= n * 2 / 5);
    for (a, b) in out.iter().zip(&truth) {
        assert!((a - b).abs() < 1e-5, "{a} vs {b}");
    }
}
