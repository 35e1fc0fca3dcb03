//! A wing with geometry: blade-element (quasi-steady) lift and drag, passive pitch, and the
//! inertia of the membrane, the spar, the added mass and the hub.
//!
//! # Geometry
//!
//! One wing, flapping about the vertical stroke axis of its motor shaft. Blade elements
//! sit at radius `r ∈ [r₀, r₀ + ℓ(1−c)]` from the stroke axis: `r₀` the root offset of the
//! hinge, `ℓ` the wing's length (root to tip), `c` the fraction of the length cut off
//! (damage, paper Fig. 6: the outer elements are removed, the remaining ones keep their
//! chord). The chord at `x = (r − r₀)/ℓ` is `c_max · ĉ(x)`:
//!
//! - rectangular: `ĉ = 1`;
//! - elliptic (a half ellipse, widest at the root): `ĉ = √(1 − x²)`.
//!
//! The leading edge is straight and carries the spar; the membrane hangs behind it.
//!
//! # Moments (Ellington's, over the blade elements)
//!
//! ```text
//! S₂ = ∫ c r² dr      (lift)                 S₃ = ∫ c r³ dr   (drag torque)
//! H₂ = ∫ c² r² dr     (pitch moment, added mass)   A = ∫ c dr  (area)
//! ```
//!
//! evaluated by the midpoint rule over `n` equal elements ([`BladeElementWing::moments`];
//! the elliptic chord's √ singularity at the tip converges as `n^{-3/2}`, the unit tests
//! check both planforms against closed forms).
//!
//! # Inertia about the stroke axis
//!
//! ```text
//! I_wing = σ S₂ + λ ∫ r² dr + (π/4) ρ H₂ + I_hub
//! ```
//!
//! `σ` the membrane's areal density, `λ` the spar's linear density (over the remaining
//! length), `(π/4) ρ c² per unit span` the added mass of a flat plate accelerated normal to
//! itself (Sane & Dickinson 2001, J. Exp. Biol. 204:2607, their Eq. 11 term), taken at
//! `α = 90°`, the pitch the quasi-static hinge gives at stroke reversal, where the stroke
//! acceleration — and with it the added-mass force — peaks. `I_hub` is the connector and
//! hinge at the root: never cut. The chordwise extent of the membrane does not add to the
//! stroke inertia (at `α = 90°` the chord is parallel to the stroke axis).
//!
//! # Quasi-steady forces (Dickinson, Lehmann & Sane 1999, Science 284:1954)
//!
//! Per blade element, at angle of attack `α` (the same for all elements: the wing is rigid
//! and pitches about its root hinge as a whole),
//! `dL = ½ ρ c (r φ')² C_L(α) dr`, `dD = ½ ρ c (r φ')² C_D(α) dr`, with the robofly fits
//! (`α` in degrees)
//!
//! ```text
//! C_L(α) = 0.225 + 1.58 sin(2.13 α − 7.20°)      C_D(α) = 1.92 − 1.55 cos(2.04 α − 9.82°)
//! ```
//!
//! so the lift (vertical, the stroke plane being horizontal) and the drag torque about the
//! stroke axis are
//!
//! ```text
//! L = ½ ρ C_L(α) S₂ φ'²          τ_aero = ½ ρ C_D(α) S₃ |φ'| φ'
//! ```
//!
//! # Passive pitch: quasi-static
//!
//! The flexure hinge is a torsional spring `k_h` about the leading edge with stops at
//! `±θ_max` (paper: ±45°). The pitch `θ = 90° − α` (0: the wing hangs vertical) balances
//! the aerodynamic moment of the normal force about the hinge line,
//!
//! ```text
//! k_h θ = ½ ρ φ'² C_N(α) x̂_cp(α) H₂,   C_N = C_L cos α + C_D sin α,   x̂_cp = 0.82 α/π + 0.05
//! ```
//!
//! (`x̂_cp` the chordwise centre of pressure over the chord, the fit to Dickinson et al.'s
//! data used by Whitney & Wood 2010, J. Fluid Mech. 660:197, `α` in radians), clipped at
//! `θ_max`. The balance depends on `φ'²` only, so `α(φ')` and both coefficients are
//! functions of the stroke speed: they are tabulated at construction on a uniform grid in
//! `φ'²` up to the speed where the hinge reaches its stop ([`PITCH_TABLE_NODES`] nodes,
//! bisection per node) and linearly interpolated; above it `α = 90° − θ_max`.
//!
//! Why quasi-static and not a pitch state: the hinge's aerodynamic rotational damping
//! (the chord sweeping the air at `c θ'`) is large against its small pitch inertia, and at
//! the calibrated hinge the wing sits on its ±45° stop over most of each half-stroke, so
//! what matters for the stroke — the drag and lift at mid-stroke — is the stop's `α`; a
//! dynamic pitch (own inertia, delayed rotation, rotational circulation, wake capture) would
//! change the forces near reversal, where the speed and the forces are small. It keeps the
//! stroke a two-state ODE, so both fidelities and the energy ledger are unchanged: the drag
//! torque is a function of `φ'` like the lumped `Γ|φ'|φ'`. The body's climb speed (< 1 m/s)
//! is neglected against the blade speed (≈ 8 m/s at the centre of pressure).

use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};

/// Nodes of the quasi-static pitch table (uniform in `φ'²` up to the hinge stop).
pub const PITCH_TABLE_NODES: usize = 49;

/// The wing's outline.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Planform {
    /// Constant chord.
    Rectangular,
    /// Half ellipse, widest at the root: `ĉ(x) = √(1 − x²)`.
    Elliptic,
}

impl Planform {
    /// The chord over the maximum chord at `x = (r − r₀)/ℓ` ∈ [0, 1].
    #[inline]
    #[must_use]
    pub fn chord_ratio(self, x: f64) -> f64 {
        match self {
            Planform::Rectangular => 1.0,
            Planform::Elliptic => (1.0 - x * x).max(0.0).sqrt(),
        }
    }
}

/// Robofly lift coefficient `C_L(α)` (Dickinson, Lehmann & Sane 1999), `α` in radians.
///
/// ```
/// use dsa_sim::plant::blade_element::lift_coefficient;
/// let cl = lift_coefficient(45f64.to_radians());
/// assert!((cl - (0.225 + 1.58 * (2.13f64 * 45.0 - 7.2).to_radians().sin())).abs() < 1e-12);
/// ```
#[inline]
#[must_use]
pub fn lift_coefficient(alpha: f64) -> f64 {
    0.225 + 1.58 * (2.13 * alpha - 7.20_f64.to_radians()).sin()
}

/// Robofly drag coefficient `C_D(α)` (Dickinson, Lehmann & Sane 1999), `α` in radians.
///
/// ```
/// use dsa_sim::plant::blade_element::drag_coefficient;
/// assert!((drag_coefficient(0.0) - (1.92 - 1.55 * 9.82f64.to_radians().cos())).abs() < 1e-12);
/// ```
#[inline]
#[must_use]
pub fn drag_coefficient(alpha: f64) -> f64 {
    1.92 - 1.55 * (2.04 * alpha - 9.82_f64.to_radians()).cos()
}

/// Chordwise centre of pressure over the chord, from the leading edge (`α` in radians).
#[inline]
#[must_use]
pub fn centre_of_pressure(alpha: f64) -> f64 {
    0.82 * alpha.abs() / PI + 0.05
}

/// Normal-force coefficient `C_L cos α + C_D sin α`.
#[inline]
#[must_use]
pub fn normal_coefficient(alpha: f64) -> f64 {
    lift_coefficient(alpha) * alpha.cos() + drag_coefficient(alpha) * alpha.sin()
}

/// The wing's geometry, mass and hinge (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BladeElementWing {
    /// Outline.
    pub planform: Planform,
    /// Root offset `r₀`: stroke axis to the wing root (m).
    pub root_offset: f64,
    /// Length `ℓ` of the intact wing, root to tip (m).
    pub length: f64,
    /// Largest chord `c_max` (m).
    pub chord: f64,
    /// Fraction of the length cut off at the tip (damage), in [0, 1).
    pub cut_fraction: f64,
    /// Membrane areal density `σ` (kg/m²).
    pub membrane_density: f64,
    /// Leading-edge spar linear density `λ` (kg/m).
    pub spar_density: f64,
    /// Hub (connector, hinge) inertia about the stroke axis, not cut (kg·m²).
    pub hub_inertia: f64,
    /// Air density `ρ` (kg/m³).
    pub air_density: f64,
    /// Pitch hinge stiffness `k_h` (N·m/rad).
    pub hinge_stiffness: f64,
    /// Pitch stop `θ_max` (rad).
    pub pitch_stop: f64,
    /// Blade elements over the remaining length.
    pub elements: usize,
}

/// The blade-element integrals of a wing (SI).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Moments {
    /// `A = ∫ c dr` (m²).
    pub area: f64,
    /// `S₂ = ∫ c r² dr` (m⁴).
    pub s2: f64,
    /// `S₃ = ∫ c r³ dr` (m⁵).
    pub s3: f64,
    /// `H₂ = ∫ c² r² dr` (m⁵).
    pub h2: f64,
    /// `∫ r² dr` over the remaining length (m³).
    pub r2: f64,
}

/// The wing's contributions to the stroke inertia (kg·m²).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WingInertia {
    /// Membrane `σ S₂`.
    pub membrane: f64,
    /// Spar `λ ∫ r² dr`.
    pub spar: f64,
    /// Added mass `(π/4) ρ H₂`.
    pub added_mass: f64,
    /// Hub.
    pub hub: f64,
}

impl WingInertia {
    /// Everything the wing adds to the shaft.
    #[must_use]
    pub fn total(&self) -> f64 {
        self.membrane + self.spar + self.added_mass + self.hub
    }
}

impl BladeElementWing {
    /// The remaining length `ℓ (1 − c)` (m).
    #[must_use]
    pub fn remaining_length(&self) -> f64 {
        self.length * (1.0 - self.cut_fraction)
    }

    /// Chord at radius `r` (m; 0 outside the remaining wing).
    #[must_use]
    pub fn chord_at(&self, r: f64) -> f64 {
        let x = (r - self.root_offset) / self.length;
        if x < 0.0 || r > self.root_offset + self.remaining_length() {
            0.0
        } else {
            self.chord * self.planform.chord_ratio(x)
        }
    }

    /// The integrals over `elements` blade elements (midpoint rule).
    #[must_use]
    pub fn moments(&self) -> Moments {
        let n = self.elements.max(1);
        let dr = self.remaining_length() / n as f64;
        let mut m = Moments::default();
        for j in 0..n {
            let r = self.root_offset + (j as f64 + 0.5) * dr;
            let x = (r - self.root_offset) / self.length;
            let c = self.chord * self.planform.chord_ratio(x);
            let r2 = r * r;
            m.area += c * dr;
            m.s2 += c * r2 * dr;
            m.s3 += c * r2 * r * dr;
            m.h2 += c * c * r2 * dr;
            m.r2 += r2 * dr;
        }
        m
    }

    /// The wing's stroke inertia, part by part.
    #[must_use]
    pub fn inertia(&self) -> WingInertia {
        let m = self.moments();
        WingInertia {
            membrane: self.membrane_density * m.s2,
            spar: self.spar_density * m.r2,
            added_mass: FRAC_PI_4 * self.air_density * m.h2,
            hub: self.hub_inertia,
        }
    }

    /// The wing's own mass, membrane + spar (kg; the hub is not counted).
    #[must_use]
    pub fn mass(&self) -> f64 {
        let m = self.moments();
        self.membrane_density * m.area + self.spar_density * self.remaining_length()
    }

    /// The quasi-steady aerodynamics of this wing (passive pitch tabulated).
    #[must_use]
    pub fn aero(&self) -> QuasiSteady {
        QuasiSteady::new(
            self.moments(),
            self.air_density,
            self.hinge_stiffness,
            self.pitch_stop,
        )
    }
}

/// Quasi-steady lift and drag torque of a rigid wing with a quasi-static pitch hinge,
/// as functions of the stroke speed (see the module doc). `Copy`, so it lives inside
/// [`crate::plant::wing::Mechanics`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct QuasiSteady {
    /// `½ ρ S₂` (kg·m): lift = this × `C_L` × `φ'²`.
    pub half_rho_s2: f64,
    /// `½ ρ S₃` (kg·m²): drag torque = this × `C_D` × `|φ'| φ'`.
    pub half_rho_s3: f64,
    /// `φ'²` at which the hinge reaches its stop (rad²/s²; ∞ without a hinge spring).
    pub omega2_stop: f64,
    inv_step: f64,
    cl: [f64; PITCH_TABLE_NODES],
    cd: [f64; PITCH_TABLE_NODES],
    alpha: [f64; PITCH_TABLE_NODES],
}

impl QuasiSteady {
    /// Tabulates the pitch balance for the wing moments `m`, air density `rho`, hinge
    /// stiffness `k_h` and pitch stop `theta_max` (all SI).
    #[must_use]
    pub fn new(m: Moments, rho: f64, k_h: f64, theta_max: f64) -> QuasiSteady {
        let alpha_min = FRAC_PI_2 - theta_max;
        // Hinge moment per φ'²: ½ ρ H₂ C_N(α) x̂_cp(α); the balance k_h (π/2 − α) = q φ'² C_N x̂.
        let q = 0.5 * rho * m.h2;
        let moment = |a: f64| q * normal_coefficient(a) * centre_of_pressure(a);
        let omega2_of = |a: f64| k_h * (FRAC_PI_2 - a) / moment(a);
        let omega2_stop = if k_h > 0.0 && m.h2 > 0.0 {
            omega2_of(alpha_min)
        } else {
            f64::INFINITY
        };
        let mut qs = QuasiSteady {
            half_rho_s2: 0.5 * rho * m.s2,
            half_rho_s3: 0.5 * rho * m.s3,
            omega2_stop,
            inv_step: 0.0,
            cl: [0.0; PITCH_TABLE_NODES],
            cd: [0.0; PITCH_TABLE_NODES],
            alpha: [0.0; PITCH_TABLE_NODES],
        };
        if !omega2_stop.is_finite() {
            // No hinge spring (or no wing): the wing sits on its stop at any speed.
            let a = if k_h > 0.0 { FRAC_PI_2 } else { alpha_min };
            qs.alpha = [a; PITCH_TABLE_NODES];
            qs.cl = [lift_coefficient(a); PITCH_TABLE_NODES];
            qs.cd = [drag_coefficient(a); PITCH_TABLE_NODES];
            return qs;
        }
        let step = omega2_stop / (PITCH_TABLE_NODES - 1) as f64;
        qs.inv_step = 1.0 / step;
        for j in 0..PITCH_TABLE_NODES {
            let w2 = j as f64 * step;
            // k_h (π/2 − α) − w2 · moment(α): + at α = π/2 − θ_max..., bisect on [α_min, π/2].
            let a = if j == 0 {
                FRAC_PI_2
            } else if j == PITCH_TABLE_NODES - 1 {
                alpha_min
            } else {
                let (mut lo, mut hi) = (alpha_min, FRAC_PI_2);
                for _ in 0..60 {
                    let mid = 0.5 * (lo + hi);
                    // residual < 0: the aerodynamic moment wins, the wing pitches further.
                    if k_h * (FRAC_PI_2 - mid) - w2 * moment(mid) < 0.0 {
                        hi = mid;
                    } else {
                        lo = mid;
                    }
                }
                0.5 * (lo + hi)
            };
            qs.alpha[j] = a;
            qs.cl[j] = lift_coefficient(a);
            qs.cd[j] = drag_coefficient(a);
        }
        qs
    }

    /// Interpolation node and weight for `φ'²`.
    #[inline]
    fn at(&self, omega2: f64) -> (usize, f64) {
        let u = omega2 * self.inv_step;
        if u.is_nan() || u >= (PITCH_TABLE_NODES - 1) as f64 {
            return (PITCH_TABLE_NODES - 2, 1.0);
        }
        let j = u as usize;
        (j, u - j as f64)
    }

    #[inline]
    fn lerp(t: &[f64; PITCH_TABLE_NODES], (j, w): (usize, f64)) -> f64 {
        t[j] + w * (t[j + 1] - t[j])
    }

    /// Angle of attack `α` at stroke speed `omega` (rad, in [90° − θ_max, 90°]).
    #[inline]
    #[must_use]
    pub fn angle_of_attack(&self, omega: f64) -> f64 {
        Self::lerp(&self.alpha, self.at(omega * omega))
    }

    /// Passive pitch `θ = 90° − α`, signed with the stroke velocity (rad).
    #[inline]
    #[must_use]
    pub fn pitch(&self, omega: f64) -> f64 {
        (FRAC_PI_2 - self.angle_of_attack(omega)).copysign(omega)
    }

    /// The largest drag coefficient `½ ρ S₃ max C_D` (N·m·s²): the drag torque's slope
    /// `∂τ/∂φ'` is at most `2 ×` this `× |φ'|` (`C_D` falls as the wing pitches with speed),
    /// what the RK4 stability bound needs ([`crate::plant::wing::Mechanics::eigen_bound`]).
    #[must_use]
    pub fn drag_bound(&self) -> f64 {
        self.half_rho_s3 * self.cd.iter().fold(0.0_f64, |a, &c| a.max(c))
    }

    /// Drag torque about the stroke axis, opposing `omega` (N·m).
    #[inline]
    #[must_use]
    pub fn drag_torque(&self, omega: f64) -> f64 {
        self.half_rho_s3 * Self::lerp(&self.cd, self.at(omega * omega)) * omega.abs() * omega
    }

    /// Vertical lift (N).
    #[inline]
    #[must_use]
    pub fn lift(&self, omega: f64) -> f64 {
        self.half_rho_s2 * Self::lerp(&self.cl, self.at(omega * omega)) * omega * omega
    }

    /// Drag torque and lift together (one table look-up).
    #[inline]
    #[must_use]
    pub fn drag_and_lift(&self, omega: f64) -> (f64, f64) {
        let w2 = omega * omega;
        let at = self.at(w2);
        (
            self.half_rho_s3 * Self::lerp(&self.cd, at) * omega.abs() * omega,
            self.half_rho_s2 * Self::lerp(&self.cl, at) * w2,
        )
    }
}

/// Where a wing's aerodynamic force acts (SI): the spanwise centre of pressure of the
/// quasi-steady forces and the chord that scales the chordwise one.
///
/// Lift and drag per element both go as `c r²`, so their resultant acts at the radius
/// `r_cp = S₃/S₂` (their moment about the stroke axis over the force), whatever `α`;
/// chordwise it sits `x̂_cp(α) c̄` behind the leading edge, `c̄ = H₂/S₂` the `c r²`-weighted
/// chord ([`centre_of_pressure`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PressureCentre {
    /// `r_cp = S₃/S₂` (m).
    pub radius: f64,
    /// `c̄ = H₂/S₂` (m).
    pub chord: f64,
}

impl BladeElementWing {
    /// The wing's [`PressureCentre`] (zeros for a wing of no area).
    #[must_use]
    pub fn pressure_centre(&self) -> PressureCentre {
        let m = self.moments();
        if m.s2 > 0.0 {
            PressureCentre {
                radius: m.s3 / m.s2,
                chord: m.h2 / m.s2,
            }
        } else {
            PressureCentre {
                radius: 0.0,
                chord: 0.0,
            }
        }
    }
}

/// One wing's aerodynamic load in its stroke frame (SI): `z` the stroke axis (the lift's
/// direction), `x` the span at `φ = 0`, `φ` right-handed about `z`; the moment is about the
/// hinge point on the stroke axis.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StrokeLoad {
    /// Force on the wing (N).
    pub force: [f64; 3],
    /// Moment of that force about the stroke-frame origin (N·m).
    pub moment: [f64; 3],
}

impl StrokeLoad {
    /// The quasi-steady load of a wing at stroke angle `phi` moving at `omega` (rad/s), with
    /// lift `lift` and drag `drag` (N, magnitudes: [`QuasiSteady::lift`] and
    /// [`QuasiSteady::drag_torque`]`/ r_cp`, or their means over a step) and the air
    /// arriving at the centre of pressure from above at `climb` (m/s along `+z` of the
    /// wing's own motion: a climbing or rolling-up wing).
    ///
    /// The span is `ŝ = (cos φ, sin φ, 0)`, the blade moves along `ê = sign(φ') ẑ × ŝ` at
    /// `U = r_cp |φ'|`. The climb tilts the relative wind by the inflow angle
    /// `λ = atan2(climb, U)`: lift `L (cos λ ẑ − sin λ ê)` normal to it, drag
    /// `−D (cos λ ê + sin λ ẑ)` along it (the angle of attack's change `−λ` is neglected:
    /// `C_L` is flat near the 45° stop, `dC_L/dα` = 0.08 /rad there). The force acts at
    /// `r_cp ŝ + x̂_cp(α) c̄ (−cos α ê − sin α ẑ)` (the chordwise centre of pressure on the
    /// pitched chord, the trailing edge below and behind the leading edge).
    #[must_use]
    #[allow(clippy::too_many_arguments)]
    pub fn at(
        cp: &PressureCentre,
        alpha: f64,
        lift: f64,
        drag: f64,
        phi: f64,
        omega: f64,
        climb: f64,
    ) -> StrokeLoad {
        let (sp, cph) = phi.sin_cos();
        let sgn = if omega < 0.0 { -1.0 } else { 1.0 };
        let e = [-sp * sgn, cph * sgn];
        let u = cp.radius * omega.abs();
        let lam = climb.atan2(u);
        let (sl, cl) = lam.sin_cos();
        // Horizontal part along ê and vertical part.
        let fe = -lift * sl - drag * cl;
        let fz = lift * cl - drag * sl;
        let force = [fe * e[0], fe * e[1], fz];
        let xc = centre_of_pressure(alpha) * cp.chord;
        let (sa, ca) = alpha.sin_cos();
        let p = [
            cp.radius * cph - xc * ca * e[0],
            cp.radius * sp - xc * ca * e[1],
            -xc * sa,
        ];
        let moment = [
            p[1] * force[2] - p[2] * force[1],
            p[2] * force[0] - p[0] * force[2],
            p[0] * force[1] - p[1] * force[0],
        ];
        StrokeLoad { force, moment }
    }
}

/// The chordwise integrals the dynamic pitch needs (SI), over the remaining blade elements
/// (midpoint rule, as [`BladeElementWing::moments`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PitchMoments {
    /// `∫ c³ dr / 3` (m⁴): the membrane's pitch inertia about the leading edge over `σ`.
    pub c3_third: f64,
    /// `∫ r c² dr / 2` (m⁴): the membrane's stroke–pitch product of inertia over `σ`.
    pub rc2_half: f64,
    /// `∫ c⁴ dr` (m⁵): rotational added mass and rotational drag.
    pub c4: f64,
}

impl BladeElementWing {
    /// The chordwise integrals of the dynamic pitch ([`PitchMoments`]).
    #[must_use]
    pub fn pitch_moments(&self) -> PitchMoments {
        let n = self.elements.max(1);
        let dr = self.remaining_length() / n as f64;
        let mut m = PitchMoments::default();
        for j in 0..n {
            let r = self.root_offset + (j as f64 + 0.5) * dr;
            let x = (r - self.root_offset) / self.length;
            let c = self.chord * self.planform.chord_ratio(x);
            m.c3_third += c * c * c / 3.0 * dr;
            m.rc2_half += r * c * c / 2.0 * dr;
            m.c4 += c * c * c * c * dr;
        }
        m
    }

    /// The dynamic passive pitch of this wing (`wing.pitch_model = dynamic`): hinge
    /// damping `c_h`, pitch-stop stiffness and damping (SI).
    #[must_use]
    pub fn pitch_dynamics(
        &self,
        damping: f64,
        stop_stiffness: f64,
        stop_damping: f64,
    ) -> PitchDynamics {
        let m = self.moments();
        let pm = self.pitch_moments();
        let rho = self.air_density;
        PitchDynamics {
            half_rho_s2: 0.5 * rho * m.s2,
            half_rho_s3: 0.5 * rho * m.s3,
            half_rho_h2: 0.5 * rho * m.h2,
            membrane_pitch_inertia: self.membrane_density * pm.c3_third,
            added_pitch_inertia: 9.0 * PI / 128.0 * rho * pm.c4,
            product: self.membrane_density * pm.rc2_half,
            rotational_drag: rho * drag_coefficient(FRAC_PI_2) / 8.0 * pm.c4,
            stiffness: self.hinge_stiffness,
            damping,
            stop: self.pitch_stop,
            stop_stiffness,
            stop_damping,
        }
    }
}

/// The pitch state of a wing with dynamic pitch: `θ = 90° − α`, positive when the trailing
/// edge lags a positive stroke (the sign of [`QuasiSteady::pitch`]), and `θ'`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PitchState {
    /// Pitch θ (rad).
    pub theta: f64,
    /// Pitch rate θ' (rad/s).
    pub theta_dot: f64,
}

/// The flexure hinge as its own degree of freedom (`wing.pitch_model = dynamic`, see
/// `docs/physics.md` §14). The membrane is a rigid plate hinged at the leading edge; with
/// the stroke φ it has the kinetic energy
///
/// ```text
/// T = ½ (I_s + I_m sin²θ) φ'² − J cosθ φ' θ' + ½ (I_m + I_a) θ'²
/// ```
///
/// (`I_s` the stroke inertia of [`crate::plant::wing::Mechanics::inertia`], `I_m = σ∫c³/3`
/// the membrane's pitch inertia about the leading edge, `J = σ∫r c²/2` the stroke–pitch
/// product, `I_a = (9π/128) ρ ∫c⁴` the rotational added inertia of a flat plate about its
/// leading edge). Lagrange's equations give
///
/// ```text
/// (I_s + I_m s²) φ'' − J c θ'' = Q_φ − 2 I_m s c φ' θ' − J s θ'²
/// −J c φ'' + (I_m + I_a) θ'' = Q_θ + I_m s c φ'²
/// Q_θ = ½ρH₂ C_N(α) x̂_cp(α) |φ'|φ' − k_h θ − c_h θ' − K_rd |θ'|θ' − M_stop
/// ```
///
/// with `s = sin θ`, `c = cos θ`, `α = 90° − |θ|`, `K_rd = ρ C_D(90°) ∫c⁴ / 8` the
/// rotational drag of the plate turning about its leading edge, and the stroke's drag
/// torque `½ρS₃C_D(α)|φ'|φ'` and lift `½ρS₂C_L(α)φ'²` at the dynamic `α` (the lift's
/// sign reversed, continuously through `C_L(90°)`, when the wing is pitched against the
/// stroke). At a constant stroke speed the steady pitch balances
/// `k_h θ = ½ρH₂C_N x̂_cp φ'² + I_m sinθ cosθ φ'²`: the quasi-static hinge of
/// [`QuasiSteady`] without the last (centrifugal) term.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PitchDynamics {
    /// `½ ρ S₂` (kg·m).
    pub half_rho_s2: f64,
    /// `½ ρ S₃` (kg·m²).
    pub half_rho_s3: f64,
    /// `½ ρ H₂` (kg·m²): the aerodynamic pitch moment over `C_N x̂_cp φ'²`.
    pub half_rho_h2: f64,
    /// Membrane pitch inertia about the leading edge `I_m` (kg·m²).
    pub membrane_pitch_inertia: f64,
    /// Rotational added inertia `I_a` (kg·m²).
    pub added_pitch_inertia: f64,
    /// Stroke–pitch product of inertia `J` (kg·m²).
    pub product: f64,
    /// Rotational drag `K_rd` (N·m·s²/rad²).
    pub rotational_drag: f64,
    /// Hinge stiffness `k_h` (N·m/rad).
    pub stiffness: f64,
    /// Hinge damping `c_h` (N·m·s/rad).
    pub damping: f64,
    /// Pitch stop `θ_max` (rad).
    pub stop: f64,
    /// Pitch-stop contact stiffness (N·m/rad).
    pub stop_stiffness: f64,
    /// Pitch-stop contact damping (N·m·s/rad).
    pub stop_damping: f64,
}

/// What the pitch and the air do at one instant ([`PitchDynamics::forces`]).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PitchForces {
    /// Stroke drag torque (N·m, opposing `φ'`).
    pub drag_torque: f64,
    /// Lift (N).
    pub lift: f64,
    /// Aerodynamic pitch moment of the translational force, `½ρH₂C_N x̂_cp |φ'|φ'` (N·m).
    pub aero_moment: f64,
    /// Rotational drag moment `K_rd |θ'|θ'` (N·m, opposing `θ'`).
    pub rotational_drag: f64,
    /// Hinge damping moment `c_h θ'` (N·m).
    pub hinge_damping: f64,
    /// Pitch-stop spring moment (N·m, restoring).
    pub stop_spring: f64,
    /// Pitch-stop damping moment (N·m, only in contact).
    pub stop_damping: f64,
}

impl PitchDynamics {
    /// Forces at stroke speed `omega` and pitch state `p`.
    #[inline]
    #[must_use]
    pub fn forces(&self, omega: f64, p: PitchState) -> PitchForces {
        let mag = p.theta.abs().min(FRAC_PI_2);
        let alpha = FRAC_PI_2 - mag;
        let w2 = omega * omega;
        let cl = lift_coefficient(alpha);
        let cl = if p.theta * omega >= 0.0 {
            cl
        } else {
            2.0 * lift_coefficient(FRAC_PI_2) - cl
        };
        let over = p.theta.abs() - self.stop;
        let (stop_spring, stop_damping) = if over > 0.0 {
            (
                self.stop_stiffness * over * p.theta.signum(),
                self.stop_damping * p.theta_dot,
            )
        } else {
            (0.0, 0.0)
        };
        PitchForces {
            drag_torque: self.half_rho_s3 * drag_coefficient(alpha) * omega.abs() * omega,
            lift: self.half_rho_s2 * cl * w2,
            aero_moment: self.half_rho_h2
                * normal_coefficient(alpha)
                * centre_of_pressure(alpha)
                * omega.abs()
                * omega,
            rotational_drag: self.rotational_drag * p.theta_dot.abs() * p.theta_dot,
            hinge_damping: self.damping * p.theta_dot,
            stop_spring,
            stop_damping,
        }
    }

    /// Total pitch inertia `I_m + I_a` (kg·m²).
    #[must_use]
    pub fn pitch_inertia(&self) -> f64 {
        self.membrane_pitch_inertia + self.added_pitch_inertia
    }

    /// Kinetic energy of the pitch and its coupling to the stroke, and the hinge and stop
    /// potential, on top of the stroke's `½ I_s φ'²` (J).
    #[must_use]
    pub fn stored_energy(&self, omega: f64, p: PitchState) -> f64 {
        let (s, c) = p.theta.sin_cos();
        let over = (p.theta.abs() - self.stop).max(0.0);
        0.5 * self.membrane_pitch_inertia * s * s * omega * omega
            - self.product * c * omega * p.theta_dot
            + 0.5 * self.pitch_inertia() * p.theta_dot * p.theta_dot
            + 0.5 * self.stiffness * p.theta * p.theta
            + 0.5 * self.stop_stiffness * over * over
    }

    /// `(φ'', θ'')` for the stroke inertia `i_s`, the stroke's generalized force `q_phi`
    /// (motor minus everything passive on the shaft, drag included) and the pitch forces
    /// `f` (module doc of [`PitchDynamics`]).
    #[inline]
    #[must_use]
    pub fn accelerations(
        &self,
        i_s: f64,
        q_phi: f64,
        omega: f64,
        p: PitchState,
        f: &PitchForces,
    ) -> (f64, f64) {
        let (s, c) = p.theta.sin_cos();
        let im = self.membrane_pitch_inertia;
        let m11 = i_s + im * s * s;
        let m12 = -self.product * c;
        let m22 = self.pitch_inertia();
        let q_theta = f.aero_moment
            - self.stiffness * p.theta
            - f.hinge_damping
            - f.rotational_drag
            - f.stop_spring
            - f.stop_damping;
        let r1 = q_phi
            - 2.0 * im * s * c * omega * p.theta_dot
            - self.product * s * p.theta_dot * p.theta_dot;
        let r2 = q_theta + im * s * c * omega * omega;
        let det = m11 * m22 - m12 * m12;
        ((m22 * r1 - m12 * r2) / det, (m11 * r2 - m12 * r1) / det)
    }

    /// An upper bound on the pitch mode's eigenvalue magnitude (1/s) at stroke speed
    /// `omega`, pitch rate `theta_dot`, with the stop's stiffness and damping when `near`
    /// it; `i_s` the stroke inertia (the Schur complement `I_m + I_a − J²/I_s` is the
    /// pitch's effective inertia).
    #[must_use]
    pub fn eigen_bound(&self, i_s: f64, omega: f64, theta_dot: f64, near: bool) -> f64 {
        let i_eff = self.pitch_inertia() - self.product * self.product / i_s;
        // |d(C_N x̂_cp)/dα| ≤ 3 over [0, 90°] (C_N' ≤ 3.3 · x̂ ≤ 0.46, plus C_N ≤ 3.5 · 0.26).
        let mut k = self.stiffness
            + 3.0 * self.half_rho_h2 * omega * omega
            + self.membrane_pitch_inertia * omega * omega;
        let mut c = self.damping + 2.0 * self.rotational_drag * theta_dot.abs();
        if near {
            k += self.stop_stiffness;
            c += self.stop_damping;
        }
        c / i_eff + (k / i_eff).sqrt()
    }

    /// The steady pitch at a constant stroke speed `omega` (rad, signed with it): the root
    /// of `k_h θ − ½ρH₂C_N x̂_cp φ'² − I_m sinθ cosθ φ'²` below the stop, by bisection,
    /// or on the stop (the stop's penetration added) when the moment there exceeds `k_h θ_max`.
    #[must_use]
    pub fn steady_pitch(&self, omega: f64) -> f64 {
        let w2 = omega * omega;
        let residual = |th: f64| {
            let a = FRAC_PI_2 - th;
            let over = (th - self.stop).max(0.0);
            self.stiffness * th + self.stop_stiffness * over
                - self.half_rho_h2 * normal_coefficient(a) * centre_of_pressure(a) * w2
                - self.membrane_pitch_inertia * th.sin() * th.cos() * w2
        };
        let (mut lo, mut hi) = (0.0, FRAC_PI_2);
        for _ in 0..80 {
            let mid = 0.5 * (lo + hi);
            if residual(mid) < 0.0 {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        (0.5 * (lo + hi)).copysign(omega)
    }
}

/// The unit tests' wing (70 mm, 25 mm chord, 45° pitch stop), also used by the wing loop's
/// tests in [`crate::plant::wing`].
#[cfg(test)]
pub(crate) fn test_wing(planform: Planform) -> BladeElementWing {
    BladeElementWing {
        planform,
        root_offset: 7.5e-3,
        length: 70e-3,
        chord: 25e-3,
        cut_fraction: 0.0,
        membrane_density: 0.05,
        spar_density: 5e-4,
        hub_inertia: 22e-9,
        air_density: 1.2,
        hinge_stiffness: 2e-3,
        pitch_stop: 45f64.to_radians(),
        elements: 400,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wing(planform: Planform) -> BladeElementWing {
        test_wing(planform)
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a / b - 1.0).abs()
    }

    // Rectangular wing from r0 to R = r0 + ℓ: ∫ c r^n dr = c (R^{n+1} − r0^{n+1})/(n+1).
    // The midpoint rule's error is ≤ 2.5e-6 here (h²/24 of a polynomial); tolerance 1e-5.
    #[test]
    fn rectangular_moments_match_closed_forms() {
        for cut in [0.0, 0.25, 0.5] {
            let w = BladeElementWing {
                cut_fraction: cut,
                ..wing(Planform::Rectangular)
            };
            let (r0, r1, c) = (w.root_offset, w.root_offset + w.remaining_length(), w.chord);
            let p = |n: i32| (r1.powi(n + 1) - r0.powi(n + 1)) / f64::from(n + 1);
            let m = w.moments();
            assert!(rel(m.s2, c * p(2)) < 1e-5, "{cut}");
            assert!(rel(m.s3, c * p(3)) < 1e-5);
            assert!(rel(m.h2, c * c * p(2)) < 1e-5);
            assert!(rel(m.area, c * (r1 - r0)) < 1e-12);
        }
    }

    // Half-elliptic wing ĉ = √(1 − x²), r = r0 + ℓx: ∫ (r0 + ℓx)^n √(1−x²) ℓ dx by the
    // binomial theorem and m_k = ∫₀¹ x^k √(1−x²) dx = π/4, 1/3, π/16, 2/15 (k = 0..3).
    // With 400 elements the midpoint rule is off by 1.4e-5 (A), 4.8e-5 (S₂), 7.0e-5 (S₃)
    // and 3.6e-6 (H₂, a polynomial); tolerances 5e-4 (10× below the issue's 0.5 %).
    #[test]
    fn elliptic_moments_match_closed_forms() {
        let w = wing(Planform::Elliptic);
        let (r0, l, c) = (w.root_offset, w.length, w.chord);
        let mk = [PI / 4.0, 1.0 / 3.0, PI / 16.0, 2.0 / 15.0];
        let binom = |n: usize, k: usize| -> f64 {
            (1..=k).fold(1.0, |acc, i| acc * (n + 1 - i) as f64 / i as f64)
        };
        let int = |n: usize| -> f64 {
            (0..=n)
                .map(|k| binom(n, k) * r0.powi((n - k) as i32) * l.powi(k as i32) * mk[k])
                .sum::<f64>()
                * l
        };
        let m = w.moments();
        assert!(
            rel(m.area, c * int(0)) < 5e-3 / 10.0,
            "{}",
            rel(m.area, c * int(0))
        );
        assert!(rel(m.s2, c * int(2)) < 5e-4, "{}", rel(m.s2, c * int(2)));
        assert!(rel(m.s3, c * int(3)) < 5e-4, "{}", rel(m.s3, c * int(3)));
        // H₂ = c² ∫ r² (1 − x²) dr: a polynomial.
        let h2 = c
            * c
            * l
            * (0..=2)
                .map(|k| {
                    let r2k = binom(2, k) * r0.powi(2 - k as i32) * l.powi(k as i32);
                    r2k * (1.0 / (k as f64 + 1.0) - 1.0 / (k as f64 + 3.0))
                })
                .sum::<f64>();
        assert!(rel(m.h2, h2) < 1e-5, "{}", rel(m.h2, h2));
    }

    // Inertia, drag torque and lift against the closed forms (rectangular and elliptic),
    // at a speed where the hinge sits on its stop (α = 45°, coefficients exact), to 0.5 %
    // (the issue's tolerance; the errors are those of the moments above, < 1e-4).
    #[test]
    fn inertia_drag_and_lift_match_closed_forms() {
        for planform in [Planform::Rectangular, Planform::Elliptic] {
            let w = wing(planform);
            let (r0, l, c, rho) = (w.root_offset, w.length, w.chord, w.air_density);
            let r1 = r0 + l;
            let (s2, s3, h2) = match planform {
                Planform::Rectangular => (
                    c * (r1.powi(3) - r0.powi(3)) / 3.0,
                    c * (r1.powi(4) - r0.powi(4)) / 4.0,
                    c * c * (r1.powi(3) - r0.powi(3)) / 3.0,
                ),
                Planform::Elliptic => {
                    let s2 = c * l * (r0 * r0 * PI / 4.0 + 2.0 * r0 * l / 3.0 + l * l * PI / 16.0);
                    let s3 = c
                        * l
                        * (r0.powi(3) * PI / 4.0
                            + 3.0 * r0 * r0 * l / 3.0
                            + 3.0 * r0 * l * l * PI / 16.0
                            + l.powi(3) * 2.0 / 15.0);
                    let h2 = c
                        * c
                        * l
                        * (r0 * r0 * (2.0 / 3.0)
                            + 2.0 * r0 * l * (1.0 / 2.0 - 1.0 / 4.0)
                            + l * l * (1.0 / 3.0 - 1.0 / 5.0));
                    (s2, s3, h2)
                }
            };
            let i = w.membrane_density * s2
                + w.spar_density * (r1.powi(3) - r0.powi(3)) / 3.0
                + PI / 4.0 * rho * h2
                + w.hub_inertia;
            assert!(rel(w.inertia().total(), i) < 5e-3, "{planform:?} inertia");
            let a = w.aero();
            let omega = 2.0 * a.omega2_stop.sqrt();
            let a45 = 45f64.to_radians();
            let drag = 0.5 * rho * drag_coefficient(a45) * s3 * omega * omega;
            let lift = 0.5 * rho * lift_coefficient(a45) * s2 * omega * omega;
            assert!(rel(a.drag_torque(omega), drag) < 5e-3, "{planform:?} drag");
            assert!(
                rel(a.drag_torque(-omega), -drag) < 5e-3,
                "{planform:?} drag sign"
            );
            assert!(rel(a.lift(omega), lift) < 5e-3, "{planform:?} lift");
            assert!(
                rel(a.lift(-omega), lift) < 5e-3,
                "{planform:?} lift, upstroke"
            );
        }
    }

    // The tabulated pitch satisfies the hinge balance between the nodes to within the
    // interpolation error, is 90° at rest and sits on the stop above omega2_stop.
    #[test]
    fn quasi_static_pitch_balances_the_hinge() {
        let w = wing(Planform::Elliptic);
        let a = w.aero();
        let m = w.moments();
        assert!((a.angle_of_attack(0.0) - FRAC_PI_2).abs() < 1e-12);
        let top = a.omega2_stop.sqrt();
        assert!((a.pitch(1.5 * top) - w.pitch_stop).abs() < 1e-12);
        assert!((a.pitch(-1.5 * top) + w.pitch_stop).abs() < 1e-12);
        let mut last = FRAC_PI_2;
        for j in 1..40 {
            let omega = top * f64::from(j) / 40.0;
            let al = a.angle_of_attack(omega);
            assert!(al <= last, "monotonic");
            last = al;
            let spring = w.hinge_stiffness * (FRAC_PI_2 - al);
            let aero = 0.5
                * w.air_density
                * m.h2
                * omega
                * omega
                * normal_coefficient(al)
                * centre_of_pressure(al);
            assert!(
                (spring - aero).abs() < 0.01 * w.hinge_stiffness * w.pitch_stop,
                "{j}"
            );
        }
    }

    // Cutting removes the outer elements: the remaining integrals equal an uncut wing of
    // the shorter length only for the rectangle (the ellipse keeps its root chords).
    #[test]
    fn cut_removes_the_outer_elements() {
        let w = wing(Planform::Elliptic);
        let half = BladeElementWing {
            cut_fraction: 0.5,
            ..w
        };
        let (a, b) = (w.moments(), half.moments());
        assert!(b.s2 < a.s2 && b.s3 < a.s3 && b.area > 0.5 * a.area);
        assert!(half.chord_at(w.root_offset + 0.6 * w.length) == 0.0);
        assert!(half.chord_at(w.root_offset + 0.4 * w.length) > 0.9 * w.chord);
    }
    // The stroke-frame load against its definitions: without climb the force is L ẑ − D ê,
    // its moment about the stroke axis is −D r_cp sign(φ') = −τ_aero (the drag torque the
    // stroke equation sees, exactly), and the lift's moment about the span-normal
    // horizontal axis is L r_cp.
    #[test]
    fn stroke_load_matches_the_drag_torque_and_lift() {
        let w = wing(Planform::Elliptic);
        let a = w.aero();
        let cp = w.pressure_centre();
        let m = w.moments();
        assert!(rel(cp.radius, m.s3 / m.s2) < 1e-15);
        for (phi, omega) in [(0.3, 150.0), (-0.7, -120.0), (1.1, 40.0)] {
            let alpha = a.angle_of_attack(omega);
            let lift = a.lift(omega);
            let drag = a.drag_torque(omega).abs() / cp.radius;
            let l = StrokeLoad::at(&cp, alpha, lift, drag, phi, omega, 0.0);
            assert!(rel(l.force[2], lift) < 1e-12);
            let horiz = (l.force[0].powi(2) + l.force[1].powi(2)).sqrt();
            assert!(rel(horiz, drag) < 1e-12);
            // Drag opposes the blade velocity (−sin φ, cos φ)·φ'.
            let v = [-phi.sin() * omega, phi.cos() * omega];
            assert!(l.force[0] * v[0] + l.force[1] * v[1] < 0.0);
            assert!(rel(l.moment[2], -a.drag_torque(omega)) < 1e-9, "{phi}");
            // Lift about the horizontal axis ŝ × ẑ... the moment's horizontal part has
            // magnitude ≥ L r_cp (the chordwise offset adds the drag's moment).
            let mh = l.moment[0] * phi.sin() - l.moment[1] * phi.cos();
            assert!(
                rel(mh, lift * cp.radius) < 1e-9,
                "{mh} vs {}",
                lift * cp.radius
            );
        }
    }

    // Climb tilts the force back by λ: the vertical force falls to L cos λ − D sin λ, the
    // magnitude √(L² + D²) is kept.
    #[test]
    fn climb_tilts_the_force() {
        let w = wing(Planform::Rectangular);
        let cp = w.pressure_centre();
        let (lift, drag, omega) = (0.05, 0.045, 150.0);
        let u = cp.radius * omega;
        let climb = 1.0;
        let lam = (climb / u).atan();
        let l = StrokeLoad::at(&cp, 0.8, lift, drag, 0.2, omega, climb);
        assert!(rel(l.force[2], lift * lam.cos() - drag * lam.sin()) < 1e-12);
        let norm = l.force.iter().map(|f| f * f).sum::<f64>().sqrt();
        assert!(rel(norm, (lift * lift + drag * drag).sqrt()) < 1e-12);
    }
}
