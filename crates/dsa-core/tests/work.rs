//! Under a prescribed sinusoidal wing motion, the dSA torque does positive net work on
//! the wing exactly at the frequencies where the linear analysis of wing + dSA predicts
//! instability, and negative work where it predicts stability.
//!
//! Independent reference: Routh–Hurwitz on the characteristic quartic of the undamped
//! wing `I s² + k` closed with `G(s)` at small μ (PHYSICS-NOTES §2),
//! `I s⁴ + I α2 s³ + (I α3 + k) s² + (k α2 + μ b0) s + k α3 = 0`,
//! for a wing whose natural frequency `√(k/I)` is the test frequency.

use dsa_core::biquad::Df2tState;
use dsa_core::dsa::DsaParams;

/// Net work per cycle (J, per unit μ) of `τ_D` on `φ = sin(ωt)`, from the discrete filter
/// driven at 20 kHz with the true velocity, integrated over 10 steady cycles.
fn net_work_per_cycle(p: &DsaParams, omega: f64) -> f64 {
    let q = p.design();
    let t = f64::from(p.sample_period_s());
    let mut s = Df2tState::ZERO;
    let period = 2.0 * core::f64::consts::PI / omega;
    let n_cycle = (period / t).round() as usize;
    let mut work = 0.0;
    for n in 0..(n_cycle * 40) {
        // Velocity held over [nT, (n+1)T): its value at the middle of the step.
        let tm = (n as f64 + 0.5) * t;
        let v = omega * libm::cos(omega * tm);
        let tau = f64::from(q.process(&mut s, v as f32));
        if n >= n_cycle * 30 {
            work += tau * v * t;
        }
    }
    work / 10.0
}

/// Routh–Hurwitz: is the quartic with these positive-leading coefficients unstable?
fn quartic_unstable(a4: f64, a3: f64, a2: f64, a1: f64, a0: f64) -> bool {
    let all_pos = a4 > 0.0 && a3 > 0.0 && a2 > 0.0 && a1 > 0.0 && a0 > 0.0;
    let h2 = a3 * a2 - a4 * a1;
    let h3 = a3 * a2 * a1 - a4 * a1 * a1 - a3 * a3 * a0;
    !(all_pos && h2 > 0.0 && h3 > 0.0)
}

#[test]
fn positive_work_exactly_where_linear_analysis_is_unstable() {
    let p = DsaParams::builder()
        .r3_per_s(60.0)
        .kappa(0.5)
        .sample_period_s(5e-5)
        .try_build()
        .unwrap();
    let b0 = p.numerator_gain();
    let (a2, a3) = (p.alpha2(), p.alpha3());
    let inertia = 1141e-9; // kg·m², the default robot
    let mu = 1e-9; // small gain: the linear question is the sign of the dSA's damping
                   // The boundary is √κ·r3 = 42.4 rad/s (6.75 Hz); skip ±5 % around it where the work
                   // is too small to sign reliably.
    let boundary = libm::sqrt(a3);
    let mut checked = 0;
    for f_hz in [1.0, 2.0, 4.0, 6.0, 7.5, 10.0, 15.5, 22.0, 40.0, 80.0] {
        let w = 2.0 * core::f64::consts::PI * f_hz;
        if (w / boundary - 1.0).abs() < 0.05 {
            continue;
        }
        let k = inertia * w * w;
        let unstable = quartic_unstable(
            inertia,
            inertia * a2,
            inertia * a3 + k,
            k * a2 + mu * b0,
            k * a3,
        );
        let work = net_work_per_cycle(&p, w);
        assert_eq!(
            work > 0.0,
            unstable,
            "f = {f_hz} Hz: work {work:e}, Routh–Hurwitz unstable = {unstable}"
        );
        // Analytic work per cycle with φ = sin ωt (velocity amplitude ω):
        // W = ∫ τ φ' dt = ½ ω² Re G(jω) · 2π/ω = π ω Re G(jω). The discrete run pairs the
        // torque at nT with the velocity at (n+½)T, a phase error of ωT/2 (≤ 1.3 % of |G|
        // at 80 Hz): we allow 2 % of π ω |G(jω)|.
        let (re, im) = p.continuous_response(w);
        let analytic = core::f64::consts::PI * w * re;
        let scale = core::f64::consts::PI * w * libm::hypot(re, im);
        assert!(
            (work - analytic).abs() <= 0.02 * scale,
            "f = {f_hz} Hz: {work} vs analytic {analytic}"
        );
        checked += 1;
    }
    assert!(checked >= 9);
}
