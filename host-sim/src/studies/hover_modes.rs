//! Issue 11: why the untethered open-air hover is unstable, measured — the hover's
//! attitude modes from the flight model's own loads (docs/freeflight.md, "Open-air
//! attitude: the hover's modes").
//!
//! # What is measured
//!
//! A flight of the scenario is run from an upright release and recorded. Over an integer
//! number of stroke cycles of it (the window [`ModeOptions::window_s`] after the release)
//! each PWM period's wing state (its own lift and its stroke state at the period's ends,
//! [`WingPeriod`]) is replayed through the flight loop's own wing load
//! ([`wing_load`]: [`crate::plant::blade_element::StrokeLoad`] with the body-motion
//! corrections) with a small imposed body velocity or angular velocity, and the
//! period-averaged force and moment about the centre of mass are differenced (central
//! differences, ± [`ModeOptions::speed_step`] m/s, ± [`ModeOptions::rate_step`] rad/s).
//! The dampers' slopes are the same central differences of
//! [`crate::plant::dampers::Dampers::load`] at the window's mean thrust (its induced flow)
//! and mean body velocity. Nothing is taken from a formula: the slopes are the model's.
//!
//! # The linear model per tilt axis
//!
//! Pitch (tilt `θ` about body `y`, lateral world speed `u` along `x`) and roll (tilt `φ`
//! about body `x`, lateral speed `v` along `y`), about a state with thrust `T` (the
//! wings' body-z force, period mean) and climb speed `w₀`:
//!
//! ```text
//! m u' = X_u (u − w₀ θ) + X_q q + T θ      θ' = q      J_y q' = M_u (u − w₀ θ) + M_q q
//! m v' = Y_v (v + w₀ φ) + Y_p p − T φ      φ' = p      J_x p' = L_v (v + w₀ φ) + L_p p
//! ```
//!
//! (`u − w₀θ` is the body-frame lateral speed of a tilted climbing body; the thrust turns
//! with the body; no moment depends on the tilt itself: the downwash runs along the body
//! axis, gravity acts at the centre of mass.) With one drag slope `b_i` at height `z_i`
//! this is the lead's `λ³ + (B/m + K/J)λ² + (BK − S²)/(mJ) λ + T S/(mJ)` with
//! `B = −X_u`, `S = −X_q = −M_u`, `K = −M_q` (pitch). [`AxisModel::eigenvalues`] gives the
//! roots of the 3 × 3 system; [`coupled_eigenvalues`] those of the 6 × 6 system with the
//! measured cross slopes (roll–pitch coupling through the wings) kept.
//!
//! # Frozen and captive slopes
//!
//! The replay holds the stroke kinematics as flown: it measures what the air does to the
//! wings as they moved, not what the strokes do in answer to the body's motion. Since each
//! wing's own stroke equation takes its drag and lift at the air-relative rate (the body's
//! yaw rate and its velocity at the shaft, [`crate::plant::wing::FrameMotion`]), the
//! strokes do answer: a drift along the stroke shifts its mean angle, one along the span
//! changes the two strokes differently. [`captive_slopes`] measures the slopes with that
//! answer included, from captive flights ([`simulate_captive`]: the body held upright, the
//! air seeing it move at a prescribed velocity or rate, the wings free), as a wind-tunnel
//! or rotary balance would. [`ModeReport`] gives both models' eigenvalues.
//!
//! The comparison with the nonlinear flight is [`fit_tilt_mode`]: the stroke-averaged tilt
//! about one axis of a flight released with a small tilt, fitted by a damped sinusoid
//! (or a real exponential) by least squares.

use nalgebra::{Matrix3, Matrix6, Vector3};
use rayon::prelude::*;
use serde::Serialize;

use crate::config::params::KEY;
use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::plant::trackway::G;
use crate::sim::RunOptions;
use crate::studies::flight::{
    flight_aero, simulate_captive, simulate_flight, wing_load, wing_scenarios, Airframe, Captive,
    FlightRun, Release, WingPeriod,
};

/// How the slopes are measured.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ModeOptions {
    /// The averaging window after the release `(from, to)` (s); trimmed to whole stroke
    /// cycles of the left wing.
    pub window_s: (f64, f64),
    /// Body-speed step of the central differences (m/s).
    pub speed_step: f64,
    /// Body-rate step of the central differences (rad/s).
    pub rate_step: f64,
}

impl ModeOptions {
    /// The captive slopes' options ([`captive_slopes`]): the window 0.3–0.8 s after the
    /// release (≈ 11 strokes; the stroke amplitude settles within ≈ 0.1 s of a change of
    /// the motion), steps 0.05 m/s and 0.5 rad/s: large enough that the strokes' response
    /// stands above the ADC noise's cycle-to-cycle spread, small against the divergence's
    /// lateral speeds (≈ 0.5 m/s at 30°). Halving them moves the captive pitch root by
    /// 0.5 % (test).
    #[must_use]
    pub fn captive() -> Self {
        ModeOptions {
            window_s: (0.3, 0.8),
            speed_step: 0.05,
            rate_step: 0.5,
        }
    }
}

impl Default for ModeOptions {
    /// The window 0.2–0.7 s after the release (≈ 11 strokes at 22 Hz; the release
    /// transient tilts the upright-released body by up to 8° (sync) or 22° (dSA) there,
    /// which the slopes see only through the wings' kinematics and the mean axial speed), steps 1 mm/s and 0.01 rad/s (their halving
    /// changes the slopes by 3.8e-9 relative, measured: the loads are smooth at that scale).
    fn default() -> Self {
        ModeOptions {
            window_s: (0.2, 0.7),
            speed_step: 1e-3,
            rate_step: 1e-2,
        }
    }
}

/// The derivatives of the body-frame force `F` (N) and moment about the centre of mass
/// `M` (N·m) with respect to the body-frame velocity `v` (m/s) and angular velocity `ω`
/// (rad/s): rows `(F_x, F_y, F_z, M_x, M_y, M_z)`, columns `(v_x, v_y, v_z, ω_x, ω_y, ω_z)`.
pub type LoadJacobian = Matrix6<f64>;

/// The measured slopes of one hover state.
#[derive(Clone, Debug, PartialEq)]
pub struct HoverSlopes {
    /// Both wings (period means over the window).
    pub wings: LoadJacobian,
    /// Both dampers (zero without dampers).
    pub dampers: LoadJacobian,
    /// Mean thrust: both wings' body-z force over the window (N).
    pub thrust: f64,
    /// Mean climb speed over the window (world z, m/s).
    pub climb: f64,
    /// The body-frame axial speed the slopes are taken about (the window's mean, m/s).
    pub base_speed: f64,
    /// Both wings' body-z force with the window's stroke kinematics and the body at rest
    /// (N): what a hovering body of these wings would get.
    pub thrust_at_rest: f64,
    /// Mass (kg).
    pub mass: f64,
    /// Roll and pitch inertias `(J_x, J_y)` about the centre of mass (kg·m²).
    pub inertia: (f64, f64),
    /// The dampers' induced velocity `v_i` at the mean thrust (m/s).
    pub induced_velocity: f64,
    /// Stroke cycles in the window.
    pub cycles: usize,
    /// PWM periods per stroke cycle (the window's mean, rounded).
    pub cycle_periods: usize,
    /// Largest tilt in the window (rad).
    pub max_tilt: f64,
}

/// One tilt axis's linear model (SI; module doc).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AxisModel {
    /// Mass `m` (kg).
    pub mass: f64,
    /// Inertia about the tilt axis (kg·m²).
    pub inertia: f64,
    /// Thrust `T` (N).
    pub thrust: f64,
    /// Climb speed `w₀` (m/s).
    pub climb: f64,
    /// Sign of the thrust's lateral force per tilt: `+1` for pitch (`+θ` pushes `+x`),
    /// `−1` for roll (`+φ` pushes `−y`).
    pub tilt_sign: f64,
    /// Lateral force per lateral speed `X_u` (N·s/m).
    pub force_per_speed: f64,
    /// Lateral force per tilt rate `X_q` (N·s).
    pub force_per_rate: f64,
    /// Moment per lateral speed `M_u` (N·s).
    pub moment_per_speed: f64,
    /// Moment per tilt rate `M_q` (N·m·s).
    pub moment_per_rate: f64,
    /// Moment per tilt `M_θ` (N·m/rad): zero for the frozen-kinematics slopes; the wings'
    /// moments measured in a flight ([`unresolved_tilt_moment`]) when set.
    pub moment_per_tilt: f64,
}

/// Which tilt axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Axis {
    /// Tilt about body `y`, lateral motion along `x` (the wings' stroke direction).
    Pitch,
    /// Tilt about body `x`, lateral motion along `y` (the wings' span direction).
    Roll,
}

/// An eigenvalue `re + i·im` (1/s).
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Eigen {
    /// Growth rate (1/s; positive: unstable).
    pub re: f64,
    /// Angular frequency (rad/s; ≥ 0, one of each conjugate pair).
    pub im: f64,
}

impl AxisModel {
    /// State matrix of `(lateral speed, tilt, tilt rate)`.
    #[must_use]
    pub fn matrix(&self) -> Matrix3<f64> {
        let (m, j, s, w) = (self.mass, self.inertia, self.tilt_sign, self.climb);
        // Body-frame lateral speed = lateral world speed − s w₀ · tilt.
        Matrix3::new(
            self.force_per_speed / m,
            (s * self.thrust - s * w * self.force_per_speed) / m,
            self.force_per_rate / m,
            0.0,
            0.0,
            1.0,
            self.moment_per_speed / j,
            (self.moment_per_tilt - s * w * self.moment_per_speed) / j,
            self.moment_per_rate / j,
        )
    }

    /// The characteristic polynomial `λ³ + a₂λ² + a₁λ + a₀` of [`AxisModel::matrix`]:
    /// `(a₂, a₁, a₀)`.
    #[must_use]
    pub fn characteristic(&self) -> (f64, f64, f64) {
        let a = self.matrix();
        let tr = a.trace();
        let minors = a[(0, 0)] * a[(1, 1)] - a[(0, 1)] * a[(1, 0)] + a[(0, 0)] * a[(2, 2)]
            - a[(0, 2)] * a[(2, 0)]
            + a[(1, 1)] * a[(2, 2)]
            - a[(1, 2)] * a[(2, 1)];
        (-tr, minors, -a.determinant())
    }

    /// Routh–Hurwitz for the cubic: stable iff `a₂, a₀ > 0` and `a₂ a₁ > a₀`.
    #[must_use]
    pub fn routh_hurwitz_stable(&self) -> bool {
        let (a2, a1, a0) = self.characteristic();
        a2 > 0.0 && a0 > 0.0 && a2 * a1 > a0
    }

    /// The three eigenvalues (conjugate pairs listed once with `im > 0`), the largest
    /// growth rate first.
    #[must_use]
    pub fn eigenvalues(&self) -> Vec<Eigen> {
        eigen_list(self.matrix().complex_eigenvalues().iter().copied())
    }

    /// The least stable eigenvalue.
    #[must_use]
    pub fn dominant(&self) -> Eigen {
        self.eigenvalues()[0]
    }

    /// The lead's lumped coefficients `(B, S, K)` (kg/s, kg·m/s, kg·m²/s): `B = −X_u`,
    /// `S` the mean of the two cross slopes `∓X_q`, `∓M_u` (signed so that a drag above
    /// the centre of mass is positive), `K = −M_q`.
    #[must_use]
    pub fn lumped(&self) -> (f64, f64, f64) {
        let s = -self.tilt_sign * 0.5 * (self.force_per_rate + self.moment_per_speed);
        (-self.force_per_speed, s, -self.moment_per_rate)
    }
}

fn eigen_list(it: impl Iterator<Item = nalgebra::Complex<f64>>) -> Vec<Eigen> {
    let mut v: Vec<Eigen> = it
        .filter(|c| c.im >= -1e-12 * c.norm().max(1.0))
        .map(|c| Eigen {
            re: c.re,
            im: c.im.abs(),
        })
        .collect();
    v.sort_by(|a, b| b.re.total_cmp(&a.re));
    v
}

impl HoverSlopes {
    /// Wings + dampers.
    #[must_use]
    pub fn total(&self) -> LoadJacobian {
        self.wings + self.dampers
    }

    /// The linear model of one axis from the total slopes.
    #[must_use]
    pub fn axis(&self, axis: Axis) -> AxisModel {
        self.axis_of(axis, &self.total())
    }

    /// The linear model of one axis from the slopes `jac` (e.g. the wings alone).
    #[must_use]
    pub fn axis_of(&self, axis: Axis, jac: &LoadJacobian) -> AxisModel {
        // Rows/columns: force along the lateral axis `l`, moment about the tilt axis `t`.
        let (l, t, sign, inertia) = match axis {
            Axis::Pitch => (0, 4, 1.0, self.inertia.1),
            Axis::Roll => (1, 3, -1.0, self.inertia.0),
        };
        AxisModel {
            mass: self.mass,
            inertia,
            thrust: self.thrust,
            climb: self.climb,
            tilt_sign: sign,
            force_per_speed: jac[(l, l)],
            force_per_rate: jac[(l, t)],
            moment_per_speed: jac[(t, l)],
            moment_per_rate: jac[(t, t)],
            moment_per_tilt: 0.0,
        }
    }
}

/// The eigenvalues of the coupled lateral model, states `(u, v, φ, θ, p, q)` (both tilt
/// axes with every measured cross slope between them), the largest growth rate first.
#[must_use]
pub fn coupled_eigenvalues(h: &HoverSlopes) -> Vec<Eigen> {
    let j = h.total();
    let (m, t, w) = (h.mass, h.thrust, h.climb);
    let (jx, jy) = h.inertia;
    // Body lateral speeds: v_bx = u − w θ, v_by = v + w φ; body rates p, q.
    // Index map into the Jacobian columns: v_x 0, v_y 1, ω_x 3, ω_y 4.
    let mut a = Matrix6::zeros();
    // Rows of forces/moments in terms of (u, v, φ, θ, p, q).
    let row = |r: usize| -> [f64; 6] {
        [
            j[(r, 0)],
            j[(r, 1)],
            w * j[(r, 1)],
            -w * j[(r, 0)],
            j[(r, 3)],
            j[(r, 4)],
        ]
    };
    let (fx, fy, mx, my) = (row(0), row(1), row(3), row(4));
    for c in 0..6 {
        a[(0, c)] = fx[c] / m;
        a[(1, c)] = fy[c] / m;
        a[(4, c)] = mx[c] / jx;
        a[(5, c)] = my[c] / jy;
    }
    a[(0, 3)] += t / m;
    a[(1, 2)] -= t / m;
    a[(2, 4)] = 1.0;
    a[(3, 5)] = 1.0;
    eigen_list(a.complex_eigenvalues().iter().copied())
}

/// The periods of a recorded flight within `window` after the release, trimmed to whole
/// stroke cycles (upward zero crossings of the left wing's stroke angle): their index
/// range and the number of cycles.
fn cycle_window(run: &FlightRun, window: (f64, f64)) -> Option<(usize, usize, usize)> {
    let t0 = run.release_s + window.0;
    let t1 = run.release_s + window.1;
    let mut ups = Vec::new();
    for (k, w) in run.wing_periods.iter().enumerate() {
        let t = run.t_s[k];
        if t < t0 || t > t1 {
            continue;
        }
        if w[0].start.phi < 0.0 && w[0].end.phi >= 0.0 {
            ups.push(k);
        }
    }
    (ups.len() >= 2).then(|| (ups[0], *ups.last().unwrap_or(&0), ups.len() - 1))
}

/// The slopes of the hover state of `s`: one recorded upright flight, the wing loads
/// replayed over whole stroke cycles of [`ModeOptions::window_s`] (module doc).
pub fn hover_slopes(s: &Scenario, o: &ModeOptions) -> Result<HoverSlopes, SimError> {
    check_options(o)?;
    let run = simulate_flight(s, &Release::default(), &RunOptions::default())?;
    slopes_of_run(s, &run, o)
}

fn check_options(o: &ModeOptions) -> Result<(), SimError> {
    let (a, b) = o.window_s;
    if !(a.is_finite() && b.is_finite() && a >= 0.0 && b > a) {
        return Err(SimError::invalid(
            "hover_modes.window_s",
            format!("({a}, {b})"),
            "must be 0 ≤ from < to (s after the release)",
        ));
    }
    for (v, name) in [
        (o.speed_step, "hover_modes.speed_step"),
        (o.rate_step, "hover_modes.rate_step"),
    ] {
        if !(v.is_finite() && v > 0.0 && v < 1.0) {
            return Err(SimError::invalid(name, v, "must be in (0, 1)"));
        }
    }
    Ok(())
}

/// The wings' load slopes with the strokes free to respond: captive flights of `s`
/// ([`simulate_captive`]: the body held upright, the air seeing it move at the axial speed
/// `base_speed` (body z, m/s) plus one step of one velocity or rate component, the wings,
/// motors and controllers running free), each one's wing loads averaged over whole stroke
/// cycles of the window and central-differenced. Where [`hover_slopes`] replays frozen
/// stroke kinematics, these include what the strokes do in answer: a drift along the stroke
/// shifts the stroke's mean angle (the drag of the half-stroke moving into the wind is the
/// larger), one along the span changes the two strokes differently. Every captive flight
/// flies the scenario's seed, so the ADC noise is common to the two sides of a difference;
/// the 12 flights run in parallel (rayon).
///
/// `o`'s window is the captive flights' averaging window after the release (the strokes
/// settled to the prescribed motion), its steps the differences' ([`ModeOptions::captive`]).
pub fn captive_slopes(
    s: &Scenario,
    base_speed: f64,
    o: &ModeOptions,
) -> Result<LoadJacobian, SimError> {
    check_options(o)?;
    if !base_speed.is_finite() {
        return Err(SimError::invalid(
            "hover_modes.base_speed",
            base_speed,
            "must be finite",
        ));
    }
    // Each captive flight lasts only past the window.
    let mut s = s.clone();
    s.edit(|p| p.flight.duration_s = o.window_s.1 + 0.05)?;
    let s = &s;
    let af = Airframe::of(s)?;
    let (ls, _) = wing_scenarios(s)?;
    let qs = flight_aero(&ls)?;
    let period = s.period_s();
    let base = Vector3::new(0.0, 0.0, base_speed);
    let mean_load = |c: &Captive| -> Result<[f64; 6], SimError> {
        let run = simulate_captive(s, c, &RunOptions::default())?;
        let (k0, k1, _) = cycle_window(&run, o.window_s).ok_or_else(|| {
            SimError::invalid(
                KEY.flight.duration_s,
                s.params().flight.duration_s,
                "must cover the captive window with at least one whole stroke cycle",
            )
        })?;
        let periods = &run.wing_periods[k0..k1];
        Ok(mean_wing_load(&af, &qs, periods, &c.velocity, &c.omega, period).0)
    };
    // The 12 captive flights (± a step of each component) are independent: in parallel.
    let steps: Vec<(usize, f64, Captive)> = (0..12)
        .map(|j| {
            let (c, sign) = (j / 2, if j % 2 == 0 { 1.0 } else { -1.0 });
            let (step, e) = column_step(c, o);
            let motion = Captive {
                velocity: base + sign * e[0],
                omega: sign * e[1],
            };
            (c, step, motion)
        })
        .collect();
    let loads = steps
        .par_iter()
        .map(|(_, _, m)| mean_load(m))
        .collect::<Result<Vec<_>, _>>()?;
    let mut jac = LoadJacobian::zeros();
    for (pair, (lp, lm)) in steps.chunks(2).zip(loads.chunks(2).map(|l| (l[0], l[1]))) {
        let (c, step, _) = pair[0];
        for r in 0..6 {
            jac[(r, c)] = (lp[r] - lm[r]) / (2.0 * step);
        }
    }
    Ok(jac)
}

/// [`hover_slopes`] of an already recorded flight `run` of `s`.
pub fn slopes_of_run(
    s: &Scenario,
    run: &FlightRun,
    o: &ModeOptions,
) -> Result<HoverSlopes, SimError> {
    check_options(o)?;
    let af = Airframe::of(s)?;
    let (ls, _) = wing_scenarios(s)?;
    let qs = flight_aero(&ls)?;
    let period = s.period_s();
    let (k0, k1, cycles) = cycle_window(run, o.window_s).ok_or_else(|| {
        SimError::invalid(
            KEY.flight.duration_s,
            s.params().flight.duration_s,
            "must cover the hover-mode window with at least one whole stroke cycle",
        )
    })?;
    let periods = &run.wing_periods[k0..k1];
    let n = periods.len() as f64;
    // Mean body state over the window (body frame).
    let mut v_mean = Vector3::zeros();
    let mut climb = 0.0;
    let mut max_tilt = 0.0_f64;
    for k in k0..k1 {
        let rot = run.pose[k].rotation;
        v_mean += rot.inverse() * run.velocity[k];
        climb += run.velocity[k].z;
        let z = rot * Vector3::z();
        max_tilt = max_tilt.max(z.z.clamp(-1.0, 1.0).acos());
    }
    v_mean /= n;
    climb /= n;
    // The base: hovering at the mean climb speed, not rotating.
    let base_v = Vector3::new(0.0, 0.0, v_mean.z);
    let mean_load =
        |v: &Vector3<f64>, w: &Vector3<f64>| mean_wing_load(&af, &qs, periods, v, w, period);
    let (_, thrust) = mean_load(&base_v, &Vector3::zeros());
    let (_, thrust_at_rest) = mean_load(&Vector3::zeros(), &Vector3::zeros());
    let mut wings = LoadJacobian::zeros();
    let mut dampers = LoadJacobian::zeros();
    let d = af.dampers;
    let v_i = d.map_or(0.0, |d| d.induced_velocity(thrust));
    for c in 0..6 {
        let (step, e) = column_step(c, o);
        let (vp, wp) = (base_v + e[0], e[1]);
        let (vm, wm) = (base_v - e[0], -e[1]);
        let (lp, _) = mean_load(&vp, &wp);
        let (lm, _) = mean_load(&vm, &wm);
        for r in 0..6 {
            wings[(r, c)] = (lp[r] - lm[r]) / (2.0 * step);
        }
        if let Some(d) = d {
            let (fp, tp) = d.load(&vp, &wp, v_i);
            let (fm, tm) = d.load(&vm, &wm, v_i);
            for r in 0..3 {
                dampers[(r, c)] = (fp[r] - fm[r]) / (2.0 * step);
                dampers[(r + 3, c)] = (tp[r] - tm[r]) / (2.0 * step);
            }
        }
    }
    let j = af.body.inertia;
    Ok(HoverSlopes {
        wings,
        dampers,
        thrust,
        climb,
        base_speed: v_mean.z,
        thrust_at_rest,
        mass: af.body.mass,
        inertia: (j[(0, 0)], j[(1, 1)]),
        induced_velocity: v_i,
        cycles,
        cycle_periods: ((k1 - k0) as f64 / cycles as f64).round() as usize,
        max_tilt,
    })
}

/// Both wings' load on the body averaged over `periods` at the body motion `v`, `w` (body
/// frame): `([F, M], F_z)`, the force and moment about the centre of mass and the wings'
/// body-z force (N, N·m).
fn mean_wing_load(
    af: &Airframe,
    qs: &crate::plant::blade_element::QuasiSteady,
    periods: &[[WingPeriod; 2]],
    v: &Vector3<f64>,
    w: &Vector3<f64>,
    period: f64,
) -> ([f64; 6], f64) {
    let mut acc = [0.0; 6];
    let mut fz = 0.0;
    for p in periods {
        for (i, wp) in p.iter().enumerate() {
            let (f, t, z) = wing_load(af, i, qs, wp, v, w, period);
            for c in 0..3 {
                acc[c] += f[c];
                acc[c + 3] += t[c];
            }
            fz += z;
        }
    }
    let n = periods.len() as f64;
    (acc.map(|x| x / n), fz / n)
}

/// Column `c` of a load Jacobian (`v_x, v_y, v_z, ω_x, ω_y, ω_z`): its step (`o`'s speed
/// or rate step) and the step as `[velocity, angular velocity]`.
fn column_step(c: usize, o: &ModeOptions) -> (f64, [Vector3<f64>; 2]) {
    let step = if c < 3 { o.speed_step } else { o.rate_step };
    let mut e = [Vector3::zeros(), Vector3::zeros()];
    e[c / 3][c % 3] = step;
    (step, e)
}

/// `s` with the chassis mass changed so that the weight is the wings' thrust over
/// `thrust_to_weight` (the thrust at rest, [`HoverSlopes::thrust_at_rest`], of an upright
/// flight of `s`):
/// a lift-matched hover of the same wings (the default robot's 1.8 × weight of lift climbs
/// at ≈ 2 m/s, docs/freeflight.md). Returns the scenario and the chassis mass (kg).
pub fn lift_matched(
    s: &Scenario,
    thrust_to_weight: f64,
    o: &ModeOptions,
) -> Result<(Scenario, f64), SimError> {
    if !(thrust_to_weight.is_finite() && (0.5..=2.0).contains(&thrust_to_weight)) {
        return Err(SimError::invalid(
            "hover_modes.thrust_to_weight",
            thrust_to_weight,
            "must be in [0.5, 2]",
        ));
    }
    let h = hover_slopes(s, o)?;
    let extra = h.thrust_at_rest / (thrust_to_weight * G) - h.mass;
    let chassis = s.body().chassis_mass + extra;
    if chassis.is_nan() || chassis <= 0.0 {
        return Err(SimError::invalid(
            KEY.body.chassis_g,
            chassis * 1e3,
            "must stay positive for the lift-matched hover",
        ));
    }
    let mut out = s.clone();
    out.edit(|p| p.body.chassis_g = chassis * 1e3)?;
    Ok((out, chassis))
}

/// The wings' moment about `axis` that the frozen slopes cannot hold, per radian of tilt,
/// measured in a recorded flight `run` of `s` with the slopes `h` (N·m/rad):
/// `(kinematic, total)`. Per stroke cycle (`stroke_periods` periods) after `from_s`, while
/// the tilt stays below `max_tilt`: *kinematic* is the wings' mean moment with the recorded
/// stroke kinematics and the body at rest (its axial speed kept) — the wing loops' own
/// response, their lift split between left and right; *total* is the wings' mean moment at
/// the recorded body motion (what the flight applied) minus the frozen slopes times the
/// cycle's mean body motion — the kinematic part plus what the body's oscillation within
/// the stroke (its flapping-frequency yaw, roll and sway) rectifies. Each is the
/// least-squares slope (with an intercept) against the cycle's mean tilt. `None` with
/// fewer than 4 cycles.
pub fn unresolved_tilt_moment(
    s: &Scenario,
    run: &FlightRun,
    h: &HoverSlopes,
    axis: Axis,
    stroke_periods: usize,
    from_s: f64,
    max_tilt: f64,
) -> Result<Option<(f64, f64)>, SimError> {
    let af = Airframe::of(s)?;
    let (ls, _) = wing_scenarios(s)?;
    let qs = flight_aero(&ls)?;
    let period = s.period_s();
    let tilt = tilt_series(run, axis, 1);
    let row = match axis {
        Axis::Pitch => 4,
        Axis::Roll => 3,
    };
    let n = stroke_periods.max(1);
    let k0 = ((run.release_s + from_s) / period).round() as usize;
    let (mut xs, mut kin, mut tot) = (Vec::new(), Vec::new(), Vec::new());
    let mut k = k0;
    while k + n <= run.wing_periods.len() {
        let (mut th, mut m_rest, mut m_act) = (0.0, 0.0, 0.0);
        let mut mean = nalgebra::Vector6::zeros();
        for (j, th_j) in tilt.iter().enumerate().skip(k).take(n) {
            let rot = run.pose[j].rotation;
            let vb = rot.inverse() * run.velocity[j];
            let w = run.omega[j];
            let base = Vector3::new(0.0, 0.0, vb.z);
            for (i, wp) in run.wing_periods[j].iter().enumerate() {
                let (_, t0, _) = wing_load(&af, i, &qs, wp, &base, &Vector3::zeros(), period);
                let (_, t1, _) = wing_load(&af, i, &qs, wp, &vb, &w, period);
                m_rest += t0[row - 3];
                m_act += t1[row - 3];
            }
            mean += nalgebra::Vector6::new(vb.x, vb.y, vb.z - h.base_speed, w.x, w.y, w.z);
            th += th_j;
        }
        let c = n as f64;
        let th = th / c;
        if th.abs() > max_tilt {
            break;
        }
        let pred = (h.wings * (mean / c))[row];
        xs.push(th);
        kin.push(m_rest / c);
        tot.push(m_act / c - pred);
        k += n;
    }
    if xs.len() < 4 {
        return Ok(None);
    }
    Ok(slope(&xs, &kin).zip(slope(&xs, &tot)))
}

fn slope(xs: &[f64], ys: &[f64]) -> Option<f64> {
    let c = xs.len() as f64;
    let (mx, my) = (xs.iter().sum::<f64>() / c, ys.iter().sum::<f64>() / c);
    let sxy: f64 = xs.iter().zip(ys).map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = xs.iter().map(|x| (x - mx).powi(2)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// One tilt axis of a [`ModeReport`].
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct AxisReport {
    /// The frozen-kinematics linear model (wings + dampers).
    pub model: AxisModel,
    /// Its least stable eigenvalue.
    pub frozen: Eigen,
    /// The wings' kinematic moment per tilt measured in the tilted flight
    /// ([`unresolved_tilt_moment`]; N·m/rad; 0 if it could not be fitted).
    pub kinematic_moment_per_tilt: f64,
    /// The least stable eigenvalue with that moment added to the model.
    pub with_kinematics: Eigen,
    /// All the wings' moment per tilt the frozen slopes leave out, kinematic and rectified
    /// ([`unresolved_tilt_moment`]; N·m/rad).
    pub unresolved_moment_per_tilt: f64,
    /// The least stable eigenvalue with that moment added to the model.
    pub with_unresolved: Eigen,
    /// The linear model with the wings' captive slopes ([`captive_slopes`]: the strokes
    /// free to respond) in place of the frozen ones, the dampers' kept.
    pub captive_model: AxisModel,
    /// Its least stable eigenvalue.
    pub captive: Eigen,
    /// The nonlinear flight's fitted tilt mode (`None` if it could not be fitted).
    pub nonlinear: Option<TiltFit>,
    /// Outcome of that flight.
    pub outcome: crate::studies::flight::FlightOutcome,
}

/// The hover's modes of one scenario: slopes, linear models and the nonlinear check.
#[derive(Clone, Debug, PartialEq)]
pub struct ModeReport {
    /// The measured slopes.
    pub slopes: HoverSlopes,
    /// Pitch.
    pub pitch: AxisReport,
    /// Roll.
    pub roll: AxisReport,
    /// The coupled 6 × 6 frozen-kinematics model's eigenvalues.
    pub coupled: Vec<Eigen>,
    /// The wings' captive slopes ([`captive_slopes`] about the window's axial speed).
    pub captive_wings: LoadJacobian,
}

/// Tilt at which the nonlinear fits stop (rad): 30°, far enough for a clean exponential,
/// below the tip-over's 60°.
pub const FIT_MAX_TILT: f64 = std::f64::consts::FRAC_PI_6;

/// Start of the nonlinear fits after the release (s): past the release transient.
pub const FIT_FROM_S: f64 = 0.1;

/// The full report of `s`: [`hover_slopes`] of an upright flight, then for each axis a
/// flight released with `tilt` (rad) about it, its fitted mode ([`fit_tilt_mode`]) and the
/// moments the frozen slopes leave out ([`unresolved_tilt_moment`]), both over [`FIT_FROM_S`] to
/// [`FIT_MAX_TILT`].
pub fn mode_report(s: &Scenario, o: &ModeOptions, tilt: f64) -> Result<ModeReport, SimError> {
    if !(tilt.is_finite() && tilt.abs() <= 0.2) {
        return Err(SimError::invalid(
            "hover_modes.tilt_rad",
            tilt,
            "must be a finite tilt of at most 0.2 rad",
        ));
    }
    let slopes = hover_slopes(s, o)?;
    let captive_wings = captive_slopes(s, slopes.base_speed, &ModeOptions::captive())?;
    let captive_total = captive_wings + slopes.dampers;
    let stroke = stroke_periods(s, &slopes);
    let mut axes = Vec::new();
    for axis in [Axis::Pitch, Axis::Roll] {
        let rel = match axis {
            Axis::Pitch => Release {
                pitch_rad: tilt,
                ..Release::default()
            },
            Axis::Roll => Release {
                roll_rad: tilt,
                ..Release::default()
            },
        };
        let run = simulate_flight(s, &rel, &RunOptions::default())?;
        let model = slopes.axis(axis);
        let (m_k, m_t) =
            unresolved_tilt_moment(s, &run, &slopes, axis, stroke, FIT_FROM_S, FIT_MAX_TILT)?
                .unwrap_or((0.0, 0.0));
        let with = |m: f64| {
            AxisModel {
                moment_per_tilt: m,
                ..model
            }
            .dominant()
        };
        let captive_model = slopes.axis_of(axis, &captive_total);
        axes.push(AxisReport {
            model,
            frozen: model.dominant(),
            captive_model,
            captive: captive_model.dominant(),
            kinematic_moment_per_tilt: m_k,
            with_kinematics: with(m_k),
            unresolved_moment_per_tilt: m_t,
            with_unresolved: with(m_t),
            nonlinear: fit_tilt_mode(&run, axis, stroke, FIT_FROM_S, FIT_MAX_TILT),
            outcome: run.summary.outcome,
        });
    }
    let coupled = coupled_eigenvalues(&slopes);
    Ok(ModeReport {
        slopes,
        pitch: axes[0],
        roll: axes[1],
        coupled,
        captive_wings,
    })
}

/// PWM periods per stroke cycle of the hover state (the window's mean cycle).
#[must_use]
pub fn stroke_periods(s: &Scenario, h: &HoverSlopes) -> usize {
    h.cycle_periods.max(1).min((1.0 / s.period_s()) as usize)
}

/// A fitted tilt mode of a nonlinear flight.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct TiltFit {
    /// Growth rate (1/s).
    pub growth: f64,
    /// Angular frequency (rad/s; 0 for a real exponential).
    pub frequency: f64,
    /// RMS residual over the RMS of the fitted tilt (0: exact).
    pub residual: f64,
    /// Fitted span after the release (s).
    pub span_s: (f64, f64),
}

/// The tilt about `axis` of a recorded flight (rad; the body axis's swing in the body's
/// yaw frame), averaged over `avg` periods centred on each period (one stroke cycle
/// removes the flapping).
#[must_use]
pub fn tilt_series(run: &FlightRun, axis: Axis, avg: usize) -> Vec<f64> {
    let raw: Vec<f64> = run
        .pose
        .iter()
        .map(|p| {
            let yaw = p.rotation.euler_angles().2;
            let z = p.rotation * Vector3::z();
            let (sy, cy) = yaw.sin_cos();
            // z in the yawed frame.
            let zx = cy * z.x + sy * z.y;
            let zy = -sy * z.x + cy * z.y;
            match axis {
                Axis::Pitch => zx.atan2(z.z),
                Axis::Roll => (-zy).atan2(z.z),
            }
        })
        .collect();
    let n = raw.len();
    let half = avg / 2;
    let mut pre = vec![0.0; n + 1];
    for k in 0..n {
        pre[k + 1] = pre[k] + raw[k];
    }
    (0..n)
        .map(|k| {
            let a = k.saturating_sub(half);
            let b = (k + half + 1).min(n);
            (pre[b] - pre[a]) / (b - a) as f64
        })
        .collect()
}

/// Fits the tilt about `axis` of `run` after the release, from `from_s` until the tilt
/// first exceeds `max_tilt` (rad) or the run ends: `θ(t) ≈ e^{σt}(a cos ωt + b sin ωt) + c`
/// by least squares over a grid of `ω` (0 to 30 rad/s) and a refined `σ` (the growth of
/// the fitted envelope), samples every 5 ms of the stroke-averaged tilt.
#[must_use]
pub fn fit_tilt_mode(
    run: &FlightRun,
    axis: Axis,
    stroke_periods: usize,
    from_s: f64,
    max_tilt: f64,
) -> Option<TiltFit> {
    let tilt = tilt_series(run, axis, stroke_periods);
    let mut t = Vec::new();
    let mut y = Vec::new();
    let step = ((5e-3 / run.scenario.period_s()).round() as usize).max(1);
    for (k, &th) in tilt.iter().enumerate().step_by(step) {
        let tf = run.t_s[k] - run.release_s;
        if tf < from_s {
            continue;
        }
        if th.abs() > max_tilt {
            break;
        }
        t.push(tf);
        y.push(th);
    }
    if t.len() < 20 {
        return None;
    }
    let t0 = t[0];
    let tt: Vec<f64> = t.iter().map(|x| x - t0).collect();
    // For fixed (σ, ω) the fit is linear in (a, b, c): solve the 3 × 3 normal equations.
    let sse = |sig: f64, om: f64| -> f64 {
        let mut ata = Matrix3::zeros();
        let mut aty = Vector3::zeros();
        let basis = |x: f64| {
            let e = (sig * x).exp();
            if om > 0.0 {
                Vector3::new(e * (om * x).cos(), e * (om * x).sin(), 1.0)
            } else {
                Vector3::new(e, 0.0, 1.0)
            }
        };
        for (x, yy) in tt.iter().zip(&y) {
            let b = basis(*x);
            ata += b * b.transpose();
            aty += b * *yy;
        }
        if om == 0.0 {
            ata[(1, 1)] = 1.0;
        }
        let Some(c) = ata.lu().solve(&aty) else {
            return f64::INFINITY;
        };
        tt.iter()
            .zip(&y)
            .map(|(x, yy)| (basis(*x).dot(&c) - yy).powi(2))
            .sum()
    };
    let mut best = (f64::INFINITY, 0.0, 0.0);
    for io in 0..=60 {
        let om = 0.5 * f64::from(io);
        for is in 0..=80 {
            let sig = -5.0 + 0.25 * f64::from(is);
            let e = sse(sig, om);
            if e < best.0 {
                best = (e, sig, om);
            }
        }
    }
    // Refine by coordinate halving.
    let (mut ds, mut dom) = (0.125, 0.25);
    for _ in 0..40 {
        for (a, b) in [(ds, 0.0), (-ds, 0.0), (0.0, dom), (0.0, -dom)] {
            let (s2, o2) = (best.1 + a, (best.2 + b).max(0.0));
            let e = sse(s2, o2);
            if e < best.0 {
                best = (e, s2, o2);
            }
        }
        ds *= 0.7;
        dom *= 0.7;
    }
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let var: f64 = y.iter().map(|v| (v - mean).powi(2)).sum();
    Some(TiltFit {
        growth: best.1,
        frequency: best.2,
        residual: (best.0 / var.max(1e-300)).sqrt(),
        span_s: (t0, *t.last().unwrap_or(&t0)),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::studies::flight::simulate_flight;

    fn model(b: f64, s: f64, k: f64, thrust: f64) -> AxisModel {
        AxisModel {
            mass: 5e-3,
            inertia: 3e-6,
            thrust,
            climb: 0.0,
            tilt_sign: 1.0,
            force_per_speed: -b,
            force_per_rate: -s,
            moment_per_speed: -s,
            moment_per_rate: -k,
            moment_per_tilt: 0.0,
        }
    }

    fn open_air(mode: &str, duration_s: f64) -> Scenario {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../scenarios/fig7_trials_open_air.toml"
        );
        let mut s = Scenario::from_toml_file(std::path::Path::new(path)).expect("scenario");
        let mode = match mode {
            "sync" => dsa_core::controller::Mode::Sync,
            _ => dsa_core::controller::Mode::Async,
        };
        s.edit(|p| {
            p.sim.mode = mode;
            p.flight.duration_s = duration_s;
        })
        .expect("edit");
        s
    }

    // The dampers' central differences against their closed form: at zero sideways speed
    // the sail force k u_n with k = ½ρC_N A_s |u| has the slope −½ρC_N A_s |w_i| per damper
    // (w_i = inflow_i v_i + the body's axial speed, the flow along the sail), and about the
    // tilt axes −Σ ½ρC_N A_s |w_i| z_i² (plant/dampers.rs module doc). |u| changes only to
    // second order in the step, (δ/|w|)²/2 ≈ 3e-7 at 1 mm/s on ≈ 1.2 m/s: 1e-6 relative
    // (measured 8e-8).
    #[test]
    fn damper_slopes_are_the_closed_form() {
        let s = open_air("sync", 0.8);
        let h = hover_slopes(&s, &ModeOptions::default()).expect("slopes");
        let d = Airframe::of(&s)
            .expect("airframe")
            .dampers
            .expect("dampers");
        let (mut b, mut k) = (0.0, 0.0);
        for dm in [d.upper, d.lower] {
            let w = (dm.inflow * h.induced_velocity + h.base_speed).abs();
            let slope = 0.5 * d.air_density * d.normal_coefficient * dm.sail_area * w;
            b += slope;
            k += slope * dm.z * dm.z;
        }
        let j = h.dampers;
        for (got, want) in [
            (j[(0, 0)], -b),
            (j[(1, 1)], -b),
            (j[(3, 3)], -k),
            (j[(4, 4)], -k),
        ] {
            assert!((got / want - 1.0).abs() < 1e-6, "{got} vs {want}");
        }
        // The flow through the sails is the induced flow plus the climb (> 1 m/s here).
        assert!(h.base_speed > 1.0, "{}", h.base_speed);
    }

    // The wings' slopes do not depend on the difference step: halving both steps changes
    // every slope of the pitch and roll blocks by < 1e-4 of the largest in its row
    // (central differences of loads that are smooth at these steps; measured 3.8e-9).
    // The thrust at rest is the two wings' lift, near the load cell's 92 mN (1.8 × weight;
    // docs/physics.md §14: 80–110 mN).
    #[test]
    fn wing_slopes_converge_in_the_step() {
        let s = open_air("sync", 0.8);
        let run = simulate_flight(&s, &Release::default(), &RunOptions::default()).expect("run");
        let o = ModeOptions::default();
        let a = slopes_of_run(&s, &run, &o).expect("a");
        let half = ModeOptions {
            speed_step: 0.5 * o.speed_step,
            rate_step: 0.5 * o.rate_step,
            ..o
        };
        let b = slopes_of_run(&s, &run, &half).expect("b");
        for r in [0, 1, 3, 4] {
            let scale = (0..6).map(|c| a.wings[(r, c)].abs()).fold(0.0, f64::max);
            for c in [0, 1, 3, 4] {
                let d = (a.wings[(r, c)] - b.wings[(r, c)]).abs();
                assert!(d < 1e-4 * scale, "({r},{c}): {d} of {scale}");
            }
        }
        assert!(
            (0.08..0.11).contains(&a.thrust_at_rest),
            "{}",
            a.thrust_at_rest
        );
        // Bad options name what is wrong.
        let e = slopes_of_run(
            &s,
            &run,
            &ModeOptions {
                speed_step: f64::NAN,
                ..o
            },
        )
        .unwrap_err();
        assert!(e.to_string().contains("speed_step"), "{e}");
        let e = lift_matched(&s, 3.0, &o).unwrap_err();
        assert!(e.to_string().contains("thrust_to_weight"), "{e}");
    }

    // The lift-matched hover: the chassis made heavier so that the thrust at rest is
    // 1.02 × weight. Its own upright flight, from which the slopes are taken, has thrust at
    // rest over weight within 3 % of 1.02 (measured 1.006: the heavier robot's window
    // kinematics differ a little from the default robot's, which set the chassis) and it
    // climbs far slower than the default robot (measured −0.25 m/s, falling as it pitches
    // over in the window, against 2.2 m/s; asserted below 0.5 m/s).
    #[test]
    fn lift_matched_hover_has_the_thrust_of_its_weight() {
        let s = open_air("sync", 0.8);
        let o = ModeOptions::default();
        let (h_s, chassis) = lift_matched(&s, 1.02, &o).expect("lift-matched");
        assert!(chassis > s.body().chassis_mass, "{chassis}");
        let h = hover_slopes(&h_s, &o).expect("slopes");
        let ratio = h.thrust_at_rest / (h.mass * G);
        assert!((ratio / 1.02 - 1.0).abs() < 0.03, "{ratio}");
        assert!(h.climb < 0.5, "{}", h.climb);
    }

    // The hover's modes (sync, the default open-air robot; docs/freeflight.md "the hover's
    // modes", "The wing sees the body's translation"). Pinned as measured:
    // - frozen stroke kinematics: pitch and roll both decay (−1.74 ± 2.32i, −1.74 /s);
    // - captive slopes (the strokes free to answer the body's motion): a forward drift
    //   shifts the strokes aft, so the pitch moment per forward speed changes sign (wings
    //   and dampers: frozen −5.29e-5, captive +9.20e-5 N·s; the wings alone −1.10e-4 and
    //   +3.48e-5) and pitch turns unstable (+1.61 /s; asserted > 0.5) — the upright flight
    //   pitches over (stroke-averaged pitch 34.7° 1 s after the release, asserted > 15°;
    //   before the wing saw the body's translation it stayed below 8°) and tips over at
    //   1.89 s; halving the captive steps moves
    //   the captive pitch root by 0.5 % (asserted < 5 %: the slopes are linear at these
    //   steps);
    // - roll stays stable in the captive model (−1.68 ± 0.53i), which holds the body's
    //   yaw, while the flight's roll grows (+2.80 /s, a clean exponential, residual 0.007):
    //   the roll divergence is the body's flapping-frequency yaw, which no captive slope
    //   holds (the yaw-locked control of docs/freeflight.md).
    #[test]
    fn captive_slopes_turn_the_pitch_unstable() {
        let s = open_air("sync", 2.0);
        let r = mode_report(&s, &ModeOptions::default(), 0.5_f64.to_radians()).expect("report");
        assert!(r.pitch.frozen.re < 0.0 && r.roll.frozen.re < 0.0, "{r:?}");
        let (frozen_mu, captive_mu) = (
            r.pitch.model.moment_per_speed,
            r.pitch.captive_model.moment_per_speed,
        );
        assert!(
            frozen_mu < 0.0 && captive_mu > 0.0,
            "{frozen_mu} {captive_mu}"
        );
        assert!(r.pitch.captive.re > 0.5, "{:?}", r.pitch.captive);
        assert!(r.roll.captive.re < 0.0, "{:?}", r.roll.captive);
        let roll = r.roll.nonlinear.expect("roll fit");
        assert!(roll.growth > 1.0 && roll.residual < 0.05, "{roll:?}");
        let half = ModeOptions {
            speed_step: 0.025,
            rate_step: 0.25,
            ..ModeOptions::captive()
        };
        let c2 = captive_slopes(&s, r.slopes.base_speed, &half).expect("half steps");
        let p2 = r
            .slopes
            .axis_of(Axis::Pitch, &(c2 + r.slopes.dampers))
            .dominant();
        assert!(
            (p2.re / r.pitch.captive.re - 1.0).abs() < 0.05,
            "{p2:?} vs {:?}",
            r.pitch.captive
        );
        let run = simulate_flight(
            &s,
            &Release::default(),
            &RunOptions {
                record: true,
                progress: None,
            },
        )
        .expect("upright");
        let k = ((run.release_s + 1.0) / s.period_s()).round() as usize;
        let tilt = tilt_series(&run, Axis::Pitch, stroke_periods(&s, &r.slopes))[k];
        assert!(tilt.to_degrees() > 15.0, "{}", tilt.to_degrees());
        assert_eq!(
            run.summary.outcome,
            crate::studies::flight::FlightOutcome::TipOver
        );
    }

    // The captive model as a prediction (sync, the stroke plane at 25 mm,
    // `scenarios/fig7_trials_open_air_stroke_plane_25.toml`; docs/freeflight.md "The stroke
    // plane"): there the captive pitch root (measured −1.22 ± 2.76i) and the flight's
    // fitted pitch mode after a 0.5° pitch release (measured −1.21 /s at 2.35 rad/s over
    // 0.1–2.5 s, residual 0.02) agree to 1 % in the decay rate and 17 % in the frequency,
    // while the frozen model is unstable (+1.04 ± 5.24i). Asserted: both decay, the rates
    // within 25 % and the frequencies within 25 %; the frozen root positive.
    #[test]
    fn captive_pitch_predicts_the_flight_at_a_higher_stroke_plane() {
        let mut s = open_air("sync", 2.5);
        s.edit(|p| p.body.stroke_plane_mm = 25.0).expect("edit");
        let r = mode_report(&s, &ModeOptions::default(), 0.5_f64.to_radians()).expect("report");
        let (cap, frozen) = (r.pitch.captive, r.pitch.frozen);
        let fit = r.pitch.nonlinear.expect("pitch fit");
        eprintln!("captive {cap:?} frozen {frozen:?} flight {fit:?}");
        assert!(frozen.re > 0.0, "{frozen:?}");
        assert!(cap.re < 0.0 && fit.growth < 0.0, "{cap:?} {fit:?}");
        assert!((cap.re / fit.growth - 1.0).abs() < 0.25, "{cap:?} {fit:?}");
        assert!(
            (cap.im / fit.frequency - 1.0).abs() < 0.25,
            "{cap:?} {fit:?}"
        );
    }

    // Bad input to the captive measurement is refused by name before any flight: a
    // non-finite prescribed motion (`captive.velocity`, `captive.omega`), a non-finite base
    // speed, and options out of range (the same checks as the frozen slopes').
    #[test]
    fn captive_input_is_refused_by_name() {
        let s = open_air("sync", 1.0);
        let bad = Captive {
            velocity: Vector3::new(f64::NAN, 0.0, 0.0),
            omega: Vector3::zeros(),
        };
        let e = simulate_captive(&s, &bad, &RunOptions::default()).unwrap_err();
        assert!(e.to_string().contains("captive.velocity"), "{e}");
        let bad = Captive {
            velocity: Vector3::zeros(),
            omega: Vector3::new(0.0, f64::INFINITY, 0.0),
        };
        let e = simulate_captive(&s, &bad, &RunOptions::default()).unwrap_err();
        assert!(e.to_string().contains("captive.omega"), "{e}");
        let e = captive_slopes(&s, f64::NAN, &ModeOptions::captive()).unwrap_err();
        assert!(e.to_string().contains("base_speed"), "{e}");
        let o = ModeOptions {
            speed_step: 0.0,
            ..ModeOptions::captive()
        };
        let e = captive_slopes(&s, 2.0, &o).unwrap_err();
        assert!(e.to_string().contains("speed_step"), "{e}");
    }

    // The lead's cubic: λ³ + (B/m + K/J)λ² + (BK − S²)/(mJ) λ + T S/(mJ) (module doc; one
    // drag slope at one height, T = mg). Exact to rounding.
    #[test]
    fn characteristic_is_the_pendulum_cubic() {
        let (b, s, k, t) = (0.011, 0.011 * 0.0165, 0.011 * 0.0165 * 0.0165, 0.049);
        let m = model(b, s, k, t);
        let (a2, a1, a0) = m.characteristic();
        let (mm, j) = (5e-3, 3e-6);
        assert!((a2 - (b / mm + k / j)).abs() < 1e-9 * a2.abs());
        assert!((a1 - (b * k - s * s) / (mm * j)).abs() < 1e-6 * (b * k / (mm * j)));
        assert!((a0 - t * s / (mm * j)).abs() < 1e-9 * a0.abs());
    }

    // The eigenvalues' sign against Routh–Hurwitz on constructed cases: a single drag at
    // one height (BK = S², a₁ = 0: unstable for any S > 0, T > 0), the same with extra
    // rotational damping K (stable once (B/m + K/J)(BK − S²) > T S), and S < 0 (a₀ < 0).
    #[test]
    fn eigenvalues_agree_with_routh_hurwitz() {
        let cases = [
            model(0.011, 0.011 * 0.0165, 0.011 * 0.0165 * 0.0165, 0.049),
            model(0.011, 1.8e-4, 3.0e-4, 0.049),
            model(0.011, 1.8e-4, 3.0e-5, 0.049),
            model(0.011, -1.0e-4, 3.0e-4, 0.049),
            model(0.002, 1.0e-5, 1.0e-5, 0.049),
        ];
        let mut seen = [false, false];
        for m in cases {
            let stable = m.dominant().re < 0.0;
            assert_eq!(stable, m.routh_hurwitz_stable(), "{m:?}");
            seen[usize::from(stable)] = true;
        }
        assert!(seen[0] && seen[1], "both signs covered");
        // Single drag at one height: a₁ = 0 → a₂ a₁ = 0 < a₀: unstable.
        assert!(!cases[0].routh_hurwitz_stable());
        assert!(cases[1].routh_hurwitz_stable());
    }
}
