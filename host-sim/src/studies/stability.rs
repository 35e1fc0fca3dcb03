//! Linear stability of the wing + dSA loop and its Hopf thresholds.
//!
//! # Linearisation
//!
//! About `φ = φ' = τ_D = 0`, with the duty unsaturated, the loop is
//!
//! ```text
//! I φ'' + b_lin φ' + k φ = G τ_D,            τ_D'' + α2 τ_D' + α3 τ_D = −b0 φ'
//! ```
//!
//! - `G` = shaft torque per unit τ_D: `μ · gain · K_t V_s / R` for the voltage mapping
//!   (averaged drive: `τ = K_t d V_s / R` to first order), `μ · torque_per_unit` for the
//!   torque mapping.
//! - `b_lin = b + τ_c/ω_c`: the gearbox's viscous friction plus the slope at rest of the
//!   plant's regularised Coulomb term `τ_c tanh(φ'/ω_c)` (`ω_c` =
//!   [`crate::plant::wing::COULOMB_SMOOTHING_RAD_S`], 0.5 rad/s). That slope is a property
//!   of the regularisation, valid for `|φ'| ≪ ω_c`; a real stiction is stronger still
//!   (docs/physics.md, "Small-signal drive gain and self-start"). The averaged
//!   drive/coast current `|d|(sign(d) V_s − K_e ω)/R` has back-EMF damping
//!   `|d| K_e K_t / R`, which vanishes to first order at `d = 0` (and the torque mapping
//!   cancels it by feed-forward), so it adds nothing here; it does damp the
//!   finite-amplitude cycle. Quadratic aero drag has zero slope at rest and drops out.
//!   `G` assumes the ideal (or RL-compensated) drive average: the uncompensated RL bridge
//!   has zero small-signal gain at `d = 0`, see `dsa_core::mapper`.
//! - `α2 = r3(1+κ)`, `α3 = κ r3²`, `b0` = the dSA numerator (raw or peak-normalised,
//!   from `dsa_core::dsa::DsaParams::numerator_gain`).
//!
//! The 4-state matrix (`x = [φ, φ', τ_D, τ_D']`) is
//!
//! ```text
//! [   0      1      0     0  ]
//! [ −k/I  −b/I    G/I     0  ]
//! [   0      0      0     1  ]
//! [   0    −b0   −α3   −α2   ]
//! ```
//!
//! and its eigenvalues come from nalgebra. The characteristic polynomial is
//! `(I s² + b s + k)(s² + α2 s + α3) + G b0 s`, i.e. `a4 s⁴ + a3 s³ + a2 s² + a1 s + a0` with
//! `a4 = I, a3 = I α2 + b, a2 = I α3 + b α2 + k, a1 = b α3 + k α2 + G b0, a0 = k α3`.
//! Routh–Hurwitz: stable iff all `a_i > 0` and `Δ3 = a3 a2 a1 − a4 a1² − a3² a0 > 0`.
//! `Δ3` is a downward parabola in `a1`, so the loop loses stability (a Hopf bifurcation,
//! the pair crossing at `ω_c = sqrt(a1/a3)`) when `G b0` exceeds
//! `a1⁺ − (b α3 + k α2)`, `a1⁺ = a3 (a2 + sqrt(a2² − 4 a4 a0)) / (2 a4)`: a closed-form
//! threshold in μ. With `b = 0` and the raw numerator this is exactly the paper's Eq. 3,
//! `μ_c = I r3 (1+κ)(1 − (k/I)/(κ r3²))`, and `ω_c = sqrt(κ) r3`. The threshold in r3 at
//! fixed μ is found by bisection on the sign of `Δ3`.
//!
//! # Wing models
//!
//! `I`, `b` and `k` are the scenario's [`Scenario::mechanics`], so both wings are
//! linearised: the lumped wing (`I = I_motor + I_wing`, `b` the gearbox's) and the
//! blade-element wing with its quasi-static pitch (the default robot: `I` from its
//! geometry with the added mass at α = 90°, the pitch at rest; `b` the gearbox's plus
//! the hinge's viscous loss, `τ_c` both Coulomb terms). Its quasi-steady drag
//! `½ρC_D(α)S₃|φ'|φ'` and the gear mesh loss `ε|τ_m| tanh(φ'/ω_c)` are of second order
//! at rest and drop out as Γ does. The dynamic pitch hinge (`wing.pitch_model =
//! "dynamic"`) is refused, naming the key: its stroke–pitch inertia coupling `J φ'θ'` is
//! linear at rest, so the loop would need the pitch's two states as well.
//!
//! Figure: the white threshold curve of Fig. 3A,B and the paper's Eq. 3; scenario
//! `scenarios/threshold_r3_60.toml`; tests: `tests/threshold.rs` and the unit tests below.

use nalgebra::Matrix4;
use serde::Serialize;

use dsa_core::dsa::{DsaParams, Numerator};
use dsa_core::mapper::MappingMode;

use crate::config::params::{PitchModel, WingModel, KEY};
use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::plant::wing::COULOMB_SMOOTHING_RAD_S;

/// The linear model's constants (SI).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct LinearModel {
    /// Inertia (kg·m²).
    pub inertia: f64,
    /// Linear damping `b_lin` (N·m·s/rad).
    pub damping: f64,
    /// Stiffness (N·m/rad).
    pub stiffness: f64,
    /// Torque per unit τ_D per unit μ (N·m): `G = μ · torque_per_mu`.
    pub torque_per_mu: f64,
    /// μ.
    pub mu: f64,
    /// r3 (1/s).
    pub r3: f64,
    /// κ.
    pub kappa: f64,
    /// Whether the numerator is peak-normalised (else raw).
    pub peak_normalized: bool,
}

/// One eigenvalue.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Eigen {
    /// Real part (1/s).
    pub re: f64,
    /// Imaginary part (rad/s).
    pub im: f64,
}

/// What `dsa-sim stability` reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StabilityReport {
    /// The model.
    pub model: LinearModel,
    /// Eigenvalues at the scenario's point, largest real part first.
    pub eigenvalues: Vec<Eigen>,
    /// Whether the rest state is unstable (the oscillation self-starts).
    pub unstable: bool,
    /// Hopf threshold in μ at the scenario's r3 (`None` if unstable for every μ > 0).
    pub mu_threshold: Option<f64>,
    /// Oscillation frequency at the μ threshold (Hz).
    pub threshold_frequency_hz: Option<f64>,
    /// r3 values in the scanned range where stability changes at the scenario's μ.
    pub r3_thresholds: Vec<f64>,
    /// The paper's Eq. 3 evaluated with this I, k, r3, κ (the undamped, raw-numerator
    /// limit), in torque units per unit τ_D.
    pub paper_eq3_torque_threshold: f64,
    /// Our threshold in the same units with `b = 0` and the raw numerator (equals Eq. 3).
    pub undamped_raw_torque_threshold: Option<f64>,
}

impl LinearModel {
    /// The linear model of a scenario.
    ///
    /// Errors: the controller configuration's, or a dynamic pitch hinge (naming
    /// `wing.pitch_model`, see the module's "Wing models").
    pub fn of(s: &Scenario) -> Result<LinearModel, SimError> {
        let p = s.params();
        if p.wing.model == WingModel::BladeElement && p.wing.pitch_model == PitchModel::Dynamic {
            return Err(SimError::invalid(
                KEY.wing.pitch_model,
                "\"dynamic\"",
                "must be \"quasi_static\" for the linear analysis (the dynamic hinge couples \
                 the pitch to the stroke at rest; the 4-state loop has no pitch states)",
            ));
        }
        let cfg = s.controller_config()?;
        let m = s.mechanics();
        let motor = s.motor_params();
        let supply = s.bridge().supply;
        let torque_per_mu = match cfg.mapper().mode {
            MappingMode::Voltage { gain_per_unit } => {
                f64::from(gain_per_unit) * motor.kt * supply / motor.resistance
            }
            MappingMode::Torque {
                torque_per_unit_n_m,
                ..
            } => f64::from(torque_per_unit_n_m),
        };
        Ok(LinearModel {
            inertia: m.inertia,
            damping: m.viscous + m.coulomb / COULOMB_SMOOTHING_RAD_S,
            stiffness: m.stiffness,
            torque_per_mu,
            mu: s.dsa().mu,
            r3: s.dsa().r3,
            kappa: s.dsa().kappa,
            peak_normalized: s.dsa().numerator != Numerator::Raw,
        })
    }

    fn alphas(&self) -> (f64, f64, f64) {
        let a2 = self.r3 * (1.0 + self.kappa);
        let a3 = self.kappa * self.r3 * self.r3;
        let b0 = if self.peak_normalized {
            peak_numerator(self.r3, self.kappa)
        } else {
            a3
        };
        (a2, a3, b0)
    }

    /// The state matrix.
    #[must_use]
    pub fn matrix(&self) -> Matrix4<f64> {
        let (a2, a3, b0) = self.alphas();
        let (i, b, k) = (self.inertia, self.damping, self.stiffness);
        let g = self.mu * self.torque_per_mu;
        Matrix4::new(
            0.0,
            1.0,
            0.0,
            0.0, //
            -k / i,
            -b / i,
            g / i,
            0.0, //
            0.0,
            0.0,
            0.0,
            1.0, //
            0.0,
            -b0,
            -a3,
            -a2,
        )
    }

    /// Eigenvalues, largest real part first.
    #[must_use]
    pub fn eigenvalues(&self) -> Vec<Eigen> {
        let mut e: Vec<Eigen> = self
            .matrix()
            .complex_eigenvalues()
            .iter()
            .map(|c| Eigen { re: c.re, im: c.im })
            .collect();
        e.sort_by(|a, b| b.re.total_cmp(&a.re).then(b.im.total_cmp(&a.im)));
        e
    }

    /// Routh–Hurwitz `Δ3` (positive: stable if the coefficients are positive).
    #[must_use]
    pub fn hurwitz(&self) -> f64 {
        let (a2, a3, b0) = self.alphas();
        let (i, b, k) = (self.inertia, self.damping, self.stiffness);
        let g = self.mu * self.torque_per_mu;
        let (c4, c3, c2, c1, c0) = (
            i,
            i * a2 + b,
            i * a3 + b * a2 + k,
            b * a3 + k * a2 + g * b0,
            k * a3,
        );
        c3 * c2 * c1 - c4 * c1 * c1 - c3 * c3 * c0
    }

    /// The loop gain `G b0` (N·m/s²) at which Δ3 vanishes and the frequency there,
    /// `None` if the loop is unstable for every positive gain.
    #[must_use]
    pub fn critical_gain(&self) -> Option<(f64, f64)> {
        let (a2, a3, _) = self.alphas();
        let (i, b, k) = (self.inertia, self.damping, self.stiffness);
        let (c4, c3, c2, c0) = (i, i * a2 + b, i * a3 + b * a2 + k, k * a3);
        let disc = c2 * c2 - 4.0 * c4 * c0;
        if disc < 0.0 {
            return None;
        }
        let a1_hi = c3 * (c2 + disc.sqrt()) / (2.0 * c4);
        let g_b0 = a1_hi - (b * a3 + k * a2);
        (g_b0 > 0.0).then(|| (g_b0, (a1_hi / c3).sqrt()))
    }

    /// Hopf threshold in μ and the frequency (Hz) of the oscillation born there.
    #[must_use]
    pub fn mu_threshold(&self) -> Option<(f64, f64)> {
        let (_, _, b0) = self.alphas();
        self.critical_gain().map(|(g, w)| {
            (
                g / (b0 * self.torque_per_mu),
                w / (2.0 * std::f64::consts::PI),
            )
        })
    }

    /// r3 values in `[lo, hi]` where stability changes (μ fixed), found on a log grid of
    /// `n` points and refined by bisection.
    #[must_use]
    pub fn r3_thresholds(&self, lo: f64, hi: f64, n: usize) -> Vec<f64> {
        let at = |r3: f64| LinearModel { r3, ..*self }.hurwitz();
        let mut out = Vec::new();
        let n = n.max(2);
        let ratio = (hi / lo).powf(1.0 / (n - 1) as f64);
        let mut x0 = lo;
        let mut f0 = at(x0);
        for j in 1..n {
            let x1 = lo * ratio.powi(j as i32);
            let f1 = at(x1);
            if f0.signum() != f1.signum() {
                let (mut a, mut b, mut fa) = (x0, x1, f0);
                for _ in 0..80 {
                    let m = 0.5 * (a + b);
                    let fm = at(m);
                    if fm.signum() == fa.signum() {
                        a = m;
                        fa = fm;
                    } else {
                        b = m;
                    }
                }
                out.push(0.5 * (a + b));
            }
            x0 = x1;
            f0 = f1;
        }
        out
    }
}

/// Peak-normalised numerator `b0 = r3 (1−κ) / (κ^{κ/(1−κ)} − κ^{1/(1−κ)})` (`e r3` at κ = 1),
/// computed by dsa-core.
fn peak_numerator(r3: f64, kappa: f64) -> f64 {
    DsaParams::builder()
        .r3_per_s(r3 as f32)
        .kappa(kappa as f32)
        .sample_period_s(1e-6)
        .try_build()
        .map(|p| p.numerator_gain())
        .unwrap_or_else(|_| {
            if (kappa - 1.0).abs() < 1e-4 {
                std::f64::consts::E * r3
            } else {
                r3 * (1.0 - kappa)
                    / (kappa.powf(kappa / (1.0 - kappa)) - kappa.powf(1.0 / (1.0 - kappa)))
            }
        })
}

/// The stability report of a scenario.
pub fn stability(s: &Scenario) -> Result<StabilityReport, SimError> {
    let m = LinearModel::of(s)?;
    let eig = m.eigenvalues();
    let unstable = eig.first().is_some_and(|e| e.re > 0.0);
    let mu_t = m.mu_threshold();
    let eq3 = m.inertia
        * m.r3
        * (1.0 + m.kappa)
        * (1.0 - (m.stiffness / m.inertia) / (m.kappa * m.r3 * m.r3));
    let undamped = LinearModel {
        damping: 0.0,
        peak_normalized: false,
        torque_per_mu: 1.0,
        ..m
    };
    Ok(StabilityReport {
        model: m,
        eigenvalues: eig,
        unstable,
        mu_threshold: mu_t.map(|x| x.0),
        threshold_frequency_hz: mu_t.map(|x| x.1),
        r3_thresholds: m.r3_thresholds(1.0, 2000.0, 400),
        paper_eq3_torque_threshold: eq3,
        undamped_raw_torque_threshold: undamped.mu_threshold().map(|x| x.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model(r3: f64) -> LinearModel {
        LinearModel {
            inertia: 1141e-9,
            damping: 0.0,
            stiffness: 12.9e-3,
            torque_per_mu: 1.0,
            mu: 0.0,
            r3,
            kappa: 0.5,
            peak_normalized: false,
        }
    }

    // Paper Eq. 3 (b = 0, raw numerator) and the Hopf frequency sqrt(κ) r3: analytic.
    // r3 = 300 puts the bracket of Eq. 3 positive (κ r3² = 45 000 > k/I = 11 306).
    #[test]
    fn undamped_raw_threshold_is_paper_eq3() {
        for r3 in [200.0, 300.0, 800.0] {
            let m = model(r3);
            let eq3 = m.inertia * r3 * 1.5 * (1.0 - (m.stiffness / m.inertia) / (0.5 * r3 * r3));
            let (mu, f) = m.mu_threshold().unwrap();
            assert!((mu / eq3 - 1.0).abs() < 1e-9, "{mu} vs {eq3}");
            assert!((f * 2.0 * std::f64::consts::PI - 0.5f64.sqrt() * r3).abs() < 1e-6 * r3);
            // Eigenvalues agree: stable just below, unstable just above.
            let below = LinearModel { mu: 0.99 * mu, ..m }.eigenvalues()[0].re;
            let above = LinearModel { mu: 1.01 * mu, ..m }.eigenvalues()[0].re;
            assert!(below < 0.0 && above > 0.0, "{below} {above}");
        }
        // At the paper's operating point (r3 = 60) the bracket is negative: no finite
        // threshold (PHYSICS-NOTES §2).
        assert!(model(60.0).mu_threshold().is_none());
    }

    // The linear damping of a scenario is b + τ_c/ω_c: the slope at rest of
    // b φ' + τ_c tanh(φ'/ω_c) (analytic: d/dφ' tanh(φ'/ω_c) = 1/ω_c at 0), checked with
    // τ_c = 0.02 N·mm (the issue's example) and 0; a central difference of the plant's own
    // friction torque at rest agrees to 1e-9.
    #[test]
    fn linear_damping_includes_coulomb_slope() {
        for tc_n_mm in [0.0, 0.02, 0.55] {
            let mut s = Scenario::defaults();
            s.edit(|p| {
                p.wing.model = WingModel::Lumped;
                p.motor.coulomb_n_mm = tc_n_mm;
            })
            .unwrap();
            let lin = LinearModel::of(&s).unwrap();
            let b = 0.015e-3;
            let expect = b + tc_n_mm * 1e-3 / 0.5;
            assert!(
                (lin.damping / expect - 1.0).abs() < 1e-12,
                "{} vs {expect}",
                lin.damping
            );
            let m = s.mechanics();
            let h = 1e-6;
            let fric = |w: f64| m.viscous * w + m.coulomb * (w / COULOMB_SMOOTHING_RAD_S).tanh();
            let fd = (fric(h) - fric(-h)) / (2.0 * h);
            assert!((fd / expect - 1.0).abs() < 1e-9, "{fd} vs {expect}");
        }
    }

    // The default robot's blade-element wing: the linear model's I, b and k are the
    // slopes at rest of the plant's own equation of motion (`Mechanics::accel`, drag,
    // hinge losses and spring included), by central differences to 1e-6; b is the
    // gearbox's 0.015 plus the hinge's 0.035 N·mm·s/rad and I the geometry's 573 g·mm²
    // plus the motor's 541 (docs/physics.md §14: 1114 g·mm², μ_c = 56.0 at r3 = 60).
    #[test]
    fn blade_element_wing_is_linearised_from_its_plant() {
        use crate::plant::wing::MechState;
        let s = Scenario::defaults();
        assert_eq!(s.params().wing.model, WingModel::BladeElement);
        let lin = LinearModel::of(&s).unwrap();
        let m = s.mechanics();
        let acc = |phi: f64, omega: f64, tau: f64| m.accel(MechState { phi, omega }, tau);
        let h = 1e-6;
        let i_fd = 1e-6 / acc(0.0, 0.0, 1e-6);
        let b_fd = -i_fd * (acc(0.0, h, 0.0) - acc(0.0, -h, 0.0)) / (2.0 * h);
        let k_fd = -i_fd * (acc(h, 0.0, 0.0) - acc(-h, 0.0, 0.0)) / (2.0 * h);
        for (name, got, fd) in [
            ("I", lin.inertia, i_fd),
            ("b", lin.damping, b_fd),
            ("k", lin.stiffness, k_fd),
        ] {
            assert!((got / fd - 1.0).abs() < 1e-6, "{name}: {got} vs {fd}");
        }
        assert!((lin.damping - 0.05e-3).abs() < 1e-15, "{}", lin.damping);
        assert!((lin.inertia * 1e9 - 1114.0).abs() < 1.0, "{}", lin.inertia);
        let (mu_c, _) = lin.mu_threshold().unwrap();
        assert!((mu_c - 56.0).abs() < 0.05, "{mu_c}");
    }

    // The dynamic pitch hinge has no place in the 4-state loop: refused, naming it.
    #[test]
    fn dynamic_pitch_refused() {
        let mut s = Scenario::defaults();
        s.edit(|p| p.wing.pitch_model = PitchModel::Dynamic)
            .unwrap();
        let e = LinearModel::of(&s).unwrap_err().to_string();
        assert!(e.contains(KEY.wing.pitch_model), "{e}");
        assert!(stability(&s).is_err());
    }

    // With viscous damping the threshold is finite at r3 = 60, and the eigenvalue
    // crossing happens exactly there.
    #[test]
    fn damped_threshold_matches_eigenvalues() {
        let m = LinearModel {
            damping: 1.5e-5,
            peak_normalized: true,
            ..model(60.0)
        };
        let (mu, f) = m.mu_threshold().unwrap();
        let below = LinearModel {
            mu: mu * (1.0 - 1e-6),
            ..m
        }
        .eigenvalues()[0];
        let above = LinearModel {
            mu: mu * (1.0 + 1e-6),
            ..m
        }
        .eigenvalues()[0];
        assert!(below.re < 0.0 && above.re > 0.0);
        assert!((above.im.abs() / (2.0 * std::f64::consts::PI) - f).abs() < 1e-3 * f);
    }
}
