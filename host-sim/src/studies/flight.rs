//! Paper Fig. 7A–D and Fig. 1F: one free flight of the robot in open air, and a hand
//! catching it in flight.
//!
//! Generalises [`crate::studies::trackway`]: two complete wing loops (each its own motor,
//! bridge, ADC and dsa-core `Controller`, the crossed strings between the shafts) advance
//! one PWM period at a time; after each period each wing's period-mean aerodynamic force
//! and moment ([`StrokeLoad`], from its lift impulse and drag torque over the period) act
//! on the 6-DoF body of [`crate::plant::body`] with the two air dampers of
//! [`crate::plant::dampers`], gravity, and the reaction of the wing's and rotor's angular
//! momentum about the stroke axis (`−(I_wing + I_m/N) Δφ'/T`, PHYSICS-NOTES §6: the
//! reflected rotor inertia `I_m` is not world angular momentum, the rotor's own is
//! `I_m/N`). The model, its numbers and their sources: `docs/freeflight.md`.
//!
//! The body is held at its release pose until `flight.release_s` (the wings start as on
//! the trackway: the right wing at `−φ₀`), then flies for `flight.duration_s`. A hand catch
//! (`catch.*`) holds the body where it is (upright, its yaw kept, as a hand holding the
//! robot would) until `flight.release_s` after `catch.t_off_s`, and with `flight.catch_holds =
//! "body_and_wings"` both wings too (each wing loop's own catch event); released, the
//! body flies on from rest.
//!
//! Outcome (after the release, first failure wins): tilt beyond `flight.tip_over_deg` is
//! [`FlightOutcome::TipOver`]; the centre of mass farther than `flight.escape_radius_mm`
//! from the cage axis is [`FlightOutcome::Escape`]; below the release height after
//! `flight.sinking_after_s` is [`FlightOutcome::Sinking`]; none of these and the top
//! (`flight.top_height_mm` above the release height) reached is
//! [`FlightOutcome::Success`]; the top never reached is sinking too.

use std::time::Instant;

use nalgebra::{Isometry3, Matrix3, Point3, Unit, UnitQuaternion, Vector3};
use serde::Serialize;

use crate::config::params::{CatchHolds, DamperModel, WingModel, KEY};
use crate::config::scenario::{Fidelity, Scenario};
use crate::error::SimError;
use crate::plant::blade_element::{PressureCentre, QuasiSteady, StrokeLoad};
use crate::plant::body::{pose, BodyState, Part, RigidBody};
use crate::plant::cage::{Cage, PoleStops, WingFrame};
use crate::plant::coupling::Side;
use crate::plant::dampers::{Damper, Dampers};
use crate::plant::trackway::G;
use crate::plant::wing::{Aero, FrameMotion, Load, MechState, StringsLink};
use crate::plant::Plant;
use crate::sim::run::check_finite;
use crate::sim::{Run, RunOptions, ScenarioLoop, Summary};

/// Body steps per PWM period with a cage (its stiff body contact; 25 µs steps).
pub const CONTACT_SUBSTEPS: u32 = 20;

/// Release conditions of one flight (SI, world frame z up, origin at the cage centre on
/// the floor).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize)]
pub struct Release {
    /// Centre of mass, world x (m).
    pub x_m: f64,
    /// Centre of mass, world y (m).
    pub y_m: f64,
    /// Yaw about world z (rad).
    pub yaw_rad: f64,
    /// Roll about the body's x (rad).
    pub roll_rad: f64,
    /// Pitch about the body's y (rad).
    pub pitch_rad: f64,
}

/// A captive flight's prescribed body motion ([`simulate_captive`]): from the release on
/// the body stays at the upright release pose while the air sees it moving at `velocity`
/// and turning at `omega` (both body frame), as on a wind-tunnel balance (translation) or a
/// rotary balance (rotation). The wings, motors and controllers run free.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Captive {
    /// Velocity of the centre of mass (body frame, m/s).
    pub velocity: Vector3<f64>,
    /// Angular velocity (body frame, rad/s).
    pub omega: Vector3<f64>,
}

/// How a flight ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum FlightOutcome {
    /// Reached the top and stayed airborne, upright and inside, to the end.
    Success,
    /// Tilted beyond `flight.tip_over_deg`.
    TipOver,
    /// Below the release height after `flight.sinking_after_s`, or never reached the top.
    Sinking,
    /// Left the cage horizontally (`flight.escape_radius_mm`).
    Escape,
}

/// What one flight produced (mm, deg, s from the release, mN).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FlightSummary {
    /// The outcome.
    pub outcome: FlightOutcome,
    /// When the outcome's failure happened (s after the release; `null` for a success or a
    /// flight that never reached the top).
    pub failure_time_s: Option<f64>,
    /// First time the centre of mass is `flight.top_height_mm` above its release height
    /// (s after the release; `null` if never).
    pub top_time_s: Option<f64>,
    /// Highest rise of the centre of mass above its release height (mm).
    pub max_height_mm: f64,
    /// Rise at the end of the flight (mm).
    pub final_height_mm: f64,
    /// Rise 1 s after the release (mm; the paper's open-air "≈ 50 cm within 1 s").
    pub climb_mm_in_1s: f64,
    /// Largest tilt from the vertical after the release (°).
    pub max_tilt_deg: f64,
    /// Largest horizontal distance from the cage axis (mm).
    pub max_radius_mm: f64,
    /// Mean yaw rate about world z over the flight (°/s; the paper's "continuous yaw").
    pub mean_yaw_rate_deg_per_s: f64,
    /// Both wings' vertical (stroke-axis) force, mean over the flight (mN).
    pub lift_mn: f64,
    /// Left wing's lift over the flight (mN).
    pub left_lift_mn: f64,
    /// Right wing's lift over the flight (mN).
    pub right_lift_mn: f64,
    /// Robot weight `m g` (mN).
    pub weight_mn: f64,
    /// Robot mass from the parts list (g).
    pub mass_g: f64,
    /// Release conditions.
    pub release: Release,
    /// Left wing (wing 1).
    pub left: Summary,
    /// Right wing.
    pub right: Summary,
}

/// A finished flight.
#[derive(Clone, Debug, PartialEq)]
pub struct FlightRun {
    /// The base scenario.
    pub scenario: Scenario,
    /// Summary.
    pub summary: FlightSummary,
    /// Period end times (s from the start of the run; empty unless recorded).
    pub t_s: Vec<f64>,
    /// Body pose at each period end (empty unless recorded).
    pub pose: Vec<Isometry3<f64>>,
    /// Body velocity (world, m/s) at each period end (empty unless recorded).
    pub velocity: Vec<Vector3<f64>>,
    /// Body angular velocity (body frame, rad/s) at each period end (empty unless
    /// recorded).
    pub omega: Vec<Vector3<f64>>,
    /// Each wing's period-mean force along its stroke axis `[left, right]` (N; empty
    /// unless recorded).
    pub lift_n: Vec<[f64; 2]>,
    /// Each wing's passive pitch at the period end `[left, right]`, at the air-relative
    /// stroke rate the wing loop used ([`WingPeriod::frame`]; rad; empty unless recorded).
    pub pitch_rad: Vec<[f64; 2]>,
    /// The dampers' force on the body (body frame, N; empty unless recorded).
    pub damper_force_n: Vec<Vector3<f64>>,
    /// Both wings' torque on the body about its centre of mass, aerodynamic and inertial
    /// reaction (body frame, N·m; empty unless recorded).
    pub wing_torque_nm: Vec<Vector3<f64>>,
    /// Each wing's own period: its lift over the period and its stroke state at the
    /// period's two ends, before the body's motion is applied (`[left, right]`; empty
    /// unless recorded). With [`wing_load`] this replays the wings' load on the body at
    /// any imposed body motion ([`crate::studies::hover_modes`]).
    pub wing_periods: Vec<[WingPeriod; 2]>,
    /// The poles' period-mean force on each wing's robot side `[left, right]` (world, N;
    /// zero without a cage; empty unless recorded).
    pub pole_force_n: Vec<[Vector3<f64>; 2]>,
    /// The cage's body contact force, poles and floor (world, N; zero without a cage;
    /// empty unless recorded).
    pub body_contact_n: Vec<Vector3<f64>>,
    /// The time the flight starts, `flight.release_s` (s).
    pub release_s: f64,
    /// Left wing.
    pub left: Run,
    /// Right wing.
    pub right: Run,
}

/// One wing over one PWM period, as the flight loop hands it to [`wing_load`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WingPeriod {
    /// The wing's own lift over the period: its lift impulse over the period / T (N),
    /// taken at the air-relative stroke rate `frame.air_rate(φ, φ')`.
    pub lift: f64,
    /// The body's motion the wing's own lift and drag torque were taken at over the period
    /// ([`Load::InFlight`]'s `frame`: its rate about the stroke axis and its velocity at
    /// the shaft).
    pub frame: FrameMotion,
    /// Stroke state at the period's start.
    pub start: MechState,
    /// Stroke state at the period's end.
    pub end: MechState,
}

/// The robot as the flight loop sees it (SI, body frame: origin at the centre of mass).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Airframe {
    /// Mass and inertia from the parts list.
    pub body: RigidBody,
    /// The wing hinges' stroke-frame origins `[left, right]` (on the stroke axes, in the
    /// stroke plane; m).
    pub hinge: [Vector3<f64>; 2],
    /// Span direction at `φ = 0` `[left, right]`: the left wing points to `+y`, the right
    /// to `−y`; both stroke axes are `+z`, `φ` right-handed about it (so symmetric flapping
    /// is `φ_left = −φ_right`, as in [`crate::plant::coupling`]: positive `φ_left` moves the
    /// left wing backwards, positive `φ_right` the right wing forwards).
    pub zero: [Vector3<f64>; 2],
    /// The dampers (`None`: `damper.model = "none"`).
    pub dampers: Option<Dampers>,
    /// Distance from the centre of mass down to the body's lowest point (the lower damper's
    /// bottom edge; m).
    pub foot: f64,
    /// Angular momentum per stroke speed about the stroke axis of one wing's moving parts,
    /// `I_wing + I_m/N` (kg·m²).
    pub rotor_coupling: f64,
    /// Where the wing's force acts.
    pub pressure_centre: PressureCentre,
    /// Span coordinates of the wing root and tip from the stroke axis (m).
    pub span: [f64; 2],
}

impl Airframe {
    /// The airframe of a scenario's `body.*`, `damper.*` and wing keys.
    pub fn of(s: &Scenario) -> Result<Airframe, SimError> {
        let (b, d) = (s.body(), s.damper());
        let wing = s.blade_element_wing();
        let half = s.coupling().half_spacing;
        let zs = b.stroke_plane;
        let len = wing.remaining_length();
        let m_w = wing.mass();
        let r_w = wing.root_offset + 0.5 * len;
        let rod = m_w * len * len / 12.0;
        // The two crossed sails of one damper, each of half its mass.
        let (w, h) = (d.sail_width, d.sail_height);
        let sail = |m: f64| {
            let own_xy = 0.5 * m * ((w * w + h * h) / 12.0 + h * h / 12.0);
            Vector3::new(own_xy, own_xy, m * w * w / 12.0)
        };
        let mut parts = vec![
            Part::solid_box(
                b.chassis_mass,
                Vector3::zeros(),
                Vector3::new(b.chassis_depth, b.chassis_width, b.chassis_height),
            ),
            Part::point(b.motor_mass, Vector3::new(0.0, half, 0.0)),
            Part::point(b.motor_mass, Vector3::new(0.0, -half, 0.0)),
            Part::rod_z(b.spine_mass, Vector3::zeros(), b.height),
        ];
        for sign in [-1.0, 1.0] {
            parts.push(Part {
                mass: m_w,
                position: Vector3::new(0.0, sign * (half + r_w), zs),
                own_inertia: Vector3::new(rod, 0.0, rod),
            });
            parts.push(Part {
                mass: d.mass,
                position: Vector3::new(0.0, 0.0, sign * d.offset),
                own_inertia: sail(d.mass),
            });
        }
        let body = RigidBody::from_parts(&parts).ok_or_else(|| {
            SimError::invalid(
                KEY.body.chassis_g,
                s.params().body.chassis_g,
                "the parts list must have a positive mass and a non-singular inertia",
            )
        })?;
        let com = body.centre_of_mass;
        let hinge = [
            Vector3::new(0.0, half, zs) - com,
            Vector3::new(0.0, -half, zs) - com,
        ];
        let tip = half + wing.root_offset + len;
        let disk = d.disk_stroke * tip * tip;
        let stroke_z = zs - com.z;
        let damper = |z: f64| Damper {
            z: z - com.z,
            sail_area: w * h,
            inflow: d.wake_fraction * Dampers::inflow_factor(z - com.z - stroke_z, disk),
        };
        let dampers = (d.model != DamperModel::None).then(|| Dampers {
            upper: damper(d.offset),
            lower: damper(-d.offset),
            normal_coefficient: d.normal_coefficient,
            air_density: s.wing().air_density,
            disk_area: disk,
            induced_flow: d.model == DamperModel::Induced,
        });
        let foot = (d.offset + 0.5 * h).max(0.5 * b.height) + com.z;
        let rotor_coupling = wing.inertia().total() + s.motor().inertia / s.motor().gear_ratio;
        Ok(Airframe {
            body,
            hinge,
            zero: [Vector3::y(), -Vector3::y()],
            dampers,
            foot,
            rotor_coupling,
            pressure_centre: wing.pressure_centre(),
            span: [wing.root_offset, wing.root_offset + len],
        })
    }

    /// Wing `i`'s [`WingFrame`] (world) with the body at `pose`.
    #[must_use]
    pub fn wing_frame(&self, i: usize, pose: &Isometry3<f64>) -> WingFrame {
        WingFrame::from_body(
            pose,
            &Point3::from(self.hinge[i]),
            &Vector3::z_axis(),
            &Unit::new_normalize(self.zero[i]),
            self.span[0],
            self.span[1],
        )
    }

    /// Wing `i`'s stroke-frame → body-frame rotation (columns: zero direction, `z × zero`,
    /// `z`).
    #[must_use]
    pub fn stroke_frame(&self, i: usize) -> Matrix3<f64> {
        let x = self.zero[i];
        let z = Vector3::z();
        Matrix3::from_columns(&[x, z.cross(&x), z])
    }

    /// The body's motion as wing `i`'s air sees it ([`FrameMotion`]), for the body moving
    /// at `v_body` (centre of mass, body frame, m/s) and `omega` (body frame, rad/s): the
    /// rate about the stroke axis, and the velocity of the shaft point `v + ω × hinge` in
    /// the stroke plane over the centre-of-pressure radius (zero without one).
    #[must_use]
    pub fn frame_motion(
        &self,
        i: usize,
        v_body: &Vector3<f64>,
        omega: &Vector3<f64>,
    ) -> FrameMotion {
        let rs = self.stroke_frame(i);
        let r = self.pressure_centre.radius;
        let u = if r > 0.0 {
            rs.transpose() * (v_body + omega.cross(&self.hinge[i])) / r
        } else {
            Vector3::zeros()
        };
        FrameMotion {
            rate: omega.dot(&(rs * Vector3::z())),
            velocity: [u.x, u.y],
        }
    }
}

/// The two wings' scenarios `(left, right)` of a flight scenario: as on the trackway
/// ([`crate::studies::trackway::wing_scenarios`]), lasting `flight.release_s +
/// flight.duration_s`, with the catch kept on the wings only for `flight.catch_holds =
/// "body_and_wings"`.
pub fn wing_scenarios(s: &Scenario) -> Result<(Scenario, Scenario), SimError> {
    if s.params().wing.model != WingModel::BladeElement {
        return Err(SimError::invalid(
            KEY.wing.model,
            "\"lumped\"",
            "must be \"blade_element\" in flight (the lumped wing has no lift)",
        ));
    }
    let (mut l, mut r) = crate::studies::trackway::wing_scenarios(s)?;
    let f = &s.params().flight;
    let total = f.release_s + f.duration_s;
    let holds_wings = f.catch_holds == CatchHolds::BodyAndWings;
    let window = s.params().sim.analysis_window_s.min(total);
    for w in [&mut l, &mut r] {
        w.edit(|q| {
            q.sim.duration_s = total;
            q.sim.analysis_window_s = window;
            if !holds_wings {
                q.catch.t_on_s = 600.0;
                q.catch.t_off_s = 600.0;
            }
        })?;
        w.check_consistency()?;
    }
    Ok((l, r))
}

/// Runs one flight of a scenario from `release`.
pub fn simulate_flight(
    s: &Scenario,
    release: &Release,
    opts: &RunOptions<'_>,
) -> Result<FlightRun, SimError> {
    for (v, name) in [
        (release.x_m, "release.x_m"),
        (release.y_m, "release.y_m"),
        (release.yaw_rad, "release.yaw_rad"),
        (release.roll_rad, "release.roll_rad"),
        (release.pitch_rad, "release.pitch_rad"),
    ] {
        if !v.is_finite() {
            return Err(SimError::invalid(name, v, "must be a finite number"));
        }
    }
    fly_either(s, release, None, opts)
}

/// A captive flight of `s` ([`Captive`]): released upright on the axis, the body then held
/// at its release pose with the air seeing it move as `c` prescribes, the wings free. The
/// run is recorded (`opts.record` is taken as true): [`FlightRun::wing_periods`] with
/// [`wing_load`] at `c`'s motion give the wings' load on the body in every period, which is
/// what the captive body feels (the hover-mode slopes with the strokes free to respond,
/// [`crate::studies::hover_modes`]). Errors: a non-finite motion (named), and those of
/// [`simulate_flight`].
pub fn simulate_captive(
    s: &Scenario,
    c: &Captive,
    opts: &RunOptions<'_>,
) -> Result<FlightRun, SimError> {
    for (v, name) in [(c.velocity, "captive.velocity"), (c.omega, "captive.omega")] {
        if !v.iter().all(|x| x.is_finite()) {
            return Err(SimError::invalid(name, v.norm(), "must be finite"));
        }
    }
    let opts = RunOptions {
        record: true,
        progress: opts.progress,
    };
    fly_either(s, &Release::default(), Some(c), &opts)
}

fn fly_either(
    s: &Scenario,
    release: &Release,
    captive: Option<&Captive>,
    opts: &RunOptions<'_>,
) -> Result<FlightRun, SimError> {
    let (ls, rs) = wing_scenarios(s)?;
    match s.fidelity() {
        Fidelity::Averaged => fly(
            s,
            release,
            captive,
            &ls,
            &rs,
            ls.averaged_plant(),
            rs.averaged_plant(),
            opts,
        ),
        Fidelity::Switching => fly(
            s,
            release,
            captive,
            &ls,
            &rs,
            ls.switching_plant(),
            rs.switching_plant(),
            opts,
        ),
    }
}

/// One wing's load on the body over a period: force and torque about the centre of mass
/// (body frame), and its force along the stroke axis (N).
///
/// The wing's own lift and drag over the period (`wp.lift`, the lift impulse over the
/// period; the drag from the drag torque at the period's two ends) were taken at the
/// air-relative stroke rate `ω_w = wp.frame.air_rate(φ, ω)`: the body's rate about the
/// stroke axis and its velocity at the shaft that the wing loop held over the period
/// ([`FrameMotion`]). They are corrected for the difference from the body's motion given
/// here at the centre of pressure: its velocity along the blade's direction of motion sets
/// the blade's speed through the air, `ω_eff = ω + u/r_cp` (`u` includes the yaw part
/// `Ω_z r_cp`), so lift and drag change by `½ρS₂C(α)(ω_eff² − ω_w²)` (the flapping
/// counter-force of a translating, pitching or rolling body, first order in the period).
/// In the flight `v_body` and `omega` are the motion the wing loop was given, so the
/// correction vanishes and nothing is counted twice; the hover-modes replay imposes a
/// different motion and gets its slope from it. The velocity along the stroke axis tilts
/// the relative wind ([`StrokeLoad::at`]).
///
/// Returns `(force, torque, f_z)` for wing `i` (0 left, 1 right) of `af`, with the wing's
/// own period `wp`, the body moving at `v_body` (centre of mass, body frame, m/s) and
/// `omega` (body frame, rad/s).
pub fn wing_load(
    af: &Airframe,
    i: usize,
    qs: &QuasiSteady,
    wp: &WingPeriod,
    v_body: &Vector3<f64>,
    omega: &Vector3<f64>,
    period: f64,
) -> (Vector3<f64>, Vector3<f64>, f64) {
    let cp = &af.pressure_centre;
    let (a0, a1) = (wp.start, wp.end);
    let phi = 0.5 * (a0.phi + a1.phi);
    let w = 0.5 * (a0.omega + a1.omega);
    // The air-relative rate the wing's own lift and drag were taken at.
    let w_own = wp.frame.air_rate(phi, w);
    let mut drag = if cp.radius > 0.0 {
        0.5 * (qs.drag_torque(wp.frame.air_rate(a0.phi, a0.omega)).abs()
            + qs.drag_torque(wp.frame.air_rate(a1.phi, a1.omega)).abs())
            / cp.radius
    } else {
        0.0
    };
    let mut lift = wp.lift;
    let rs = af.stroke_frame(i);
    let (sp, cph) = phi.sin_cos();
    let span = rs * Vector3::new(cph, sp, 0.0);
    let e_plus = rs * Vector3::new(-sp, cph, 0.0);
    let p = af.hinge[i] + span * cp.radius;
    let vp = v_body + omega.cross(&p);
    let mut w_eff = w_own;
    if cp.radius > 0.0 {
        w_eff = w + vp.dot(&e_plus) / cp.radius;
        let d2 = w_eff * w_eff - w_own * w_own;
        let alpha = qs.angle_of_attack(w_own);
        lift = (lift + qs.half_rho_s2 * crate::plant::blade_element::lift_coefficient(alpha) * d2)
            .max(0.0);
        drag = (drag + qs.half_rho_s2 * crate::plant::blade_element::drag_coefficient(alpha) * d2)
            .max(0.0);
    }
    let climb = vp.dot(&(rs * Vector3::z()));
    let l = StrokeLoad::at(cp, qs.angle_of_attack(w_own), lift, drag, phi, w_eff, climb);
    let f = rs * Vector3::from(l.force);
    let m = rs * Vector3::from(l.moment) + af.hinge[i].cross(&f);
    // The wing's and rotor's angular momentum about the stroke axis: its change is a
    // reaction torque on the body.
    let reaction = rs
        * Vector3::new(
            0.0,
            0.0,
            -af.rotor_coupling * (a1.omega - a0.omega) / period,
        );
    (f, m + reaction, f.z)
}

/// The quasi-steady blade-element aerodynamics the flight loop's wing loads use, of a
/// wing scenario ([`wing_scenarios`]); an error for the lumped wing or the dynamic pitch.
pub fn flight_aero(ws: &Scenario) -> Result<QuasiSteady, SimError> {
    match ws.mechanics().aero {
        Aero::BladeElement(q) => Ok(q),
        Aero::BladeElementExt(e) if e.pitch.is_none() => Ok(e.qs),
        Aero::BladeElementExt(_) => Err(SimError::invalid(
            KEY.wing.pitch_model,
            "\"dynamic\"",
            "must be \"quasi_static\" in flight (the flight loop's wing loads use the \
             quasi-static pitch)",
        )),
        Aero::Lumped => Err(SimError::invalid(
            KEY.wing.model,
            "\"lumped\"",
            "must be \"blade_element\"",
        )),
    }
}

#[allow(clippy::too_many_lines, clippy::too_many_arguments)]
fn fly<P: Plant>(
    s: &Scenario,
    release: &Release,
    captive: Option<&Captive>,
    ls: &Scenario,
    rs: &Scenario,
    lp: P,
    rp: P,
    opts: &RunOptions<'_>,
) -> Result<FlightRun, SimError> {
    let af = Airframe::of(s)?;
    let f = s.flight();
    let strings = s.strings();
    let (lm, rm) = (ls.mechanics(), rs.mechanics());
    let qs = flight_aero(ls)?;
    let mut l = ScenarioLoop::new(ls, lp, opts.record)?;
    let mut r = ScenarioLoop::new(rs, rp, opts.record)?;
    let n = l.n_periods;
    let period = s.period_s();
    let k_release = (f.release / period).round() as u64;
    let k_1s = k_release + (1.0 / period).round() as u64;
    let k_sink = k_release + (f.sinking_after / period).round() as u64;
    // The hand lets go of the wings at `catch.t_off_s` and of the body `flight.release_s`
    // later, once the wings flap again (the takeoff's protocol).
    let total = f.release + f.duration;
    let c = &s.params().catch;
    let catch = (c.t_on_s < total && c.t_off_s > c.t_on_s).then(|| {
        (
            (c.t_on_s / period).round() as u64,
            ((c.t_off_s + f.release) / period).round() as u64,
        )
    });
    let mass = af.body.mass;
    let gravity = Vector3::new(0.0, 0.0, -mass * G);
    // The flight tether (off at its defaults): its pull per height of the attach point and
    // the attach point from the centre of mass (body frame).
    let tether_pull = f.tether_density * G + f.tether_stiffness;
    let tether_arm = Vector3::new(0.0, 0.0, f.tether_attach - af.body.centre_of_mass.z);
    let tilt0 = UnitQuaternion::from_euler_angles(release.roll_rad, release.pitch_rad, 0.0);
    // Standing on the floor: the lowest point (the lower damper's edge; with a cage its
    // contact capsule's end sphere) just touches it.
    let foot = match s.cage() {
        Some(_) => {
            let b = s.body_shape();
            af.foot.max(b.below + b.radius)
        }
        None => af.foot,
    };
    let z0 = foot * (tilt0 * Vector3::z()).z.max(0.0);
    let start = pose(
        release.x_m,
        release.y_m,
        z0,
        release.roll_rad,
        release.pitch_rad,
        release.yaw_rad,
    );
    let mut st = BodyState::at_rest(start);
    let mut held_at = start;
    let lag = s.damper().inflow_lag;
    let cage: Option<Cage> = s.cage();
    let body_shape = s.body_shape();
    let mut stops = [PoleStops::default(); 2];
    if let Some(c) = &cage {
        stops = [PoleStops::empty(c.law, c.wing); 2];
    }
    let mut thrust_f = 0.0;
    let (mut imp_l, mut imp_r) = (0.0, 0.0);
    let mut rec = Recording::default();
    let (mut max_h, mut max_tilt, mut max_rad) = (0.0_f64, 0.0_f64, 0.0_f64);
    let mut climb_1s = f64::NAN;
    let mut top = None;
    let mut failure: Option<(FlightOutcome, f64)> = None;
    let mut lift_sum = [0.0; 2];
    let mut yaw_unwrapped = 0.0;
    let mut yaw_accel = 0.0;
    let mut last_yaw = release.yaw_rad;
    let started = Instant::now();
    let progress_every = (n / 100).max(1);
    for k in 0..n {
        let (a0, b0) = (l.mech_state(), r.mech_state());
        // The body's yaw acceleration of the last period, about each (parallel) stroke axis
        // (both stroke axes are the body z).
        let frame_torque = af.rotor_coupling * yaw_accel;
        // The body's motion as each wing's air sees it over this period (the body state
        // at its start, also what the wing loads below take).
        let v_body = st.pose.rotation.inverse() * st.velocity;
        let frame = [
            af.frame_motion(0, &v_body, &st.omega),
            af.frame_motion(1, &v_body, &st.omega),
        ];
        if let Some(c) = &cage {
            stops[0] = c.wing_stops(&af.wing_frame(0, &st.pose), a0.phi, &stops[0]);
            stops[1] = c.wing_stops(&af.wing_frame(1, &st.pose), b0.phi, &stops[1]);
        }
        let link = |side, o: MechState| {
            strings.map(|c| StringsLink {
                strings: c,
                side,
                other_phi: o.phi + 0.5 * period * o.omega,
                other_omega: o.omega,
            })
        };
        l.set_load(Load::InFlight {
            stops: stops[0],
            strings: link(Side::Left, b0),
            frame_torque,
            frame: frame[0],
        });
        r.set_load(Load::InFlight {
            stops: stops[1],
            strings: link(Side::Right, a0),
            frame_torque,
            frame: frame[1],
        });
        let poles_before = [l.ledger().mech.poles, r.ledger().mech.poles];
        l.step(k);
        r.step(k);
        check_finite(l.mech_state(), k, period)?;
        check_finite(r.mech_state(), k, period)?;
        let (a1, b1) = (l.mech_state(), r.mech_state());
        let (il, ir) = (l.ledger().mech.lift_impulse, r.ledger().mech.lift_impulse);
        let (fl, fr) = ((il - imp_l) / period, (ir - imp_r) / period);
        (imp_l, imp_r) = (il, ir);
        let rot = st.pose.rotation;
        let wp_l = WingPeriod {
            lift: fl,
            frame: frame[0],
            start: a0,
            end: a1,
        };
        let wp_r = WingPeriod {
            lift: fr,
            frame: frame[1],
            start: b0,
            end: b1,
        };
        let (f_l, t_l, z_l) = wing_load(&af, 0, &qs, &wp_l, &v_body, &st.omega, period);
        let (f_r, t_r, z_r) = wing_load(&af, 1, &qs, &wp_r, &v_body, &st.omega, period);
        let thrust = z_l + z_r;
        thrust_f = if lag > 0.0 {
            thrust_f + (thrust - thrust_f) * (period / lag).min(1.0)
        } else {
            thrust
        };
        let (f_d, t_d) = af
            .dampers
            .map_or((Vector3::zeros(), Vector3::zeros()), |d| {
                d.load(&v_body, &st.omega, d.induced_velocity(thrust_f))
            });
        // The cage: the poles' reaction on each wing's robot side (period means; world
        // frame). The body's own contact is summed over the body's substeps below.
        let (mut pole_f, mut pole_t) = ([Vector3::zeros(); 2], Vector3::zeros());
        let mut contact_f = Vector3::zeros();
        let mut contact_t = Vector3::zeros();
        if cage.is_some() {
            let com = Point3::from(st.pose.translation.vector);
            let after = [l.ledger().mech.poles, r.ledger().mech.poles];
            for i in 0..2 {
                let re = stops[i].reaction(&after[i].since(&poles_before[i]));
                pole_f[i] = re.impulse() / period;
                pole_t += re.moment_about(&com) / period;
            }
        }
        let caught = catch.is_some_and(|(on, off)| k >= on && k < off);
        let held = k < k_release || caught;
        if held {
            if catch.is_some_and(|(on, _)| k == on) {
                // The hand holds the body where it is, upright, its yaw kept.
                let yaw = st.pose.rotation.euler_angles().2;
                let p = st.pose.translation.vector;
                held_at = pose(p.x, p.y, p.z, 0.0, 0.0, yaw);
            }
            st = BodyState::at_rest(if k < k_release { start } else { held_at });
            yaw_accel = 0.0;
        } else if let Some(c) = captive {
            // Held at the release pose; the air sees the prescribed motion (its yaw rate
            // constant: no frame torque).
            st = BodyState {
                pose: start,
                velocity: start.rotation * c.velocity,
                omega: c.omega,
            };
            yaw_accel = 0.0;
        } else {
            let mut force = rot * (f_l + f_r + f_d) + gravity + pole_f[0] + pole_f[1];
            let mut torque = t_l + t_r + t_d + rot.inverse() * pole_t;
            if tether_pull > 0.0 {
                let (tf, tt) = tether_load(&st.pose, &tether_arm, tether_pull);
                force += tf;
                torque += tt;
            }
            let wz = st.omega.z;
            // The body's own contact with the poles and the floor is stiff (a 40 N/mm
            // penalty on a 5 g body with ≈ 3e-6 kg·m² at up to 120 mm: modes up to
            // ≈ 1.2e4 rad/s): with a cage the body takes CONTACT_SUBSTEPS steps per period,
            // the contact evaluated at each.
            let n_sub = if cage.is_some() {
                f.body_substeps.max(CONTACT_SUBSTEPS)
            } else {
                f.body_substeps
            };
            let h = period / f64::from(n_sub);
            for _ in 0..n_sub {
                let (cf, ct) = match &cage {
                    Some(c) => {
                        let w_world = st.pose.rotation * st.omega;
                        c.body_contact(&st.pose, &st.velocity, &w_world, &body_shape)
                    }
                    None => (Vector3::zeros(), Vector3::zeros()),
                };
                contact_f += cf / f64::from(n_sub);
                contact_t += ct / f64::from(n_sub);
                let tq = torque + st.pose.rotation.inverse() * ct;
                af.body.step(&mut st, &(force + cf), &tq, h);
                if cage.is_none() {
                    floor(&af, &mut st);
                }
            }
            yaw_accel = (st.omega.z - wz) / period;
        }
        if !(st.pose.translation.vector.iter().all(|x| x.is_finite())
            && st.velocity.iter().all(|x| x.is_finite())
            && st.omega.iter().all(|x| x.is_finite()))
        {
            return Err(SimError::NonFinite {
                period: k,
                time_s: (k + 1) as f64 * period,
                phi: a1.phi,
                omega: a1.omega,
            });
        }
        let t = (k + 1) as f64 * period;
        let p = st.pose.translation.vector;
        let h = p.z - z0;
        let yaw = st.pose.rotation.euler_angles().2;
        let mut dy = yaw - last_yaw;
        if dy > std::f64::consts::PI {
            dy -= 2.0 * std::f64::consts::PI;
        } else if dy < -std::f64::consts::PI {
            dy += 2.0 * std::f64::consts::PI;
        }
        last_yaw = yaw;
        if k >= k_release {
            yaw_unwrapped += dy;
            let tf = t - f.release;
            let tilt = st.tilt();
            let rad = p.x.hypot(p.y);
            max_h = max_h.max(h);
            max_tilt = max_tilt.max(tilt);
            max_rad = max_rad.max(rad);
            lift_sum[0] += z_l;
            lift_sum[1] += z_r;
            if k + 1 == k_1s {
                climb_1s = h;
            }
            let at_top = match &cage {
                Some(c) => p.z >= c.top(),
                None => h >= f.top_height,
            };
            if top.is_none() && at_top {
                top = Some(tf);
            }
            if failure.is_none() {
                if tilt > f.tip_over {
                    failure = Some((FlightOutcome::TipOver, tf));
                } else if rad > f.escape_radius
                    || cage.as_ref().is_some_and(|c| c.escaped(&Point3::from(p)))
                {
                    failure = Some((FlightOutcome::Escape, tf));
                } else if k + 1 >= k_sink && h < 0.0 && !caught {
                    failure = Some((FlightOutcome::Sinking, tf));
                }
            }
        }
        if opts.record {
            rec.t_s.push(t);
            rec.pose.push(st.pose);
            rec.velocity.push(st.velocity);
            rec.omega.push(st.omega);
            rec.lift.push([z_l, z_r]);
            rec.pitch.push([
                lm.pitch(frame[0].air_rate(a1.phi, a1.omega)),
                rm.pitch(frame[1].air_rate(b1.phi, b1.omega)),
            ]);
            rec.damper.push(f_d);
            rec.wing_torque.push(t_l + t_r);
            rec.wing.push([wp_l, wp_r]);
            rec.pole.push(pole_f);
            rec.contact.push(contact_f);
        }
        if let Some(p) = opts.progress {
            if k % progress_every == 0 {
                p(k as f64 / n as f64);
            }
        }
    }
    let wall = started.elapsed().as_secs_f64();
    let left = l.finish(ls, wall);
    let right = r.finish(rs, wall);
    let flown = n.saturating_sub(k_release).max(1) as f64;
    let final_h = st.pose.translation.vector.z - z0;
    let (outcome, failure_time_s) = match (failure, top) {
        (Some((o, t)), _) => (o, Some(t)),
        (None, Some(_)) => (FlightOutcome::Success, None),
        (None, None) => (FlightOutcome::Sinking, None),
    };
    let summary = FlightSummary {
        outcome,
        failure_time_s,
        top_time_s: top,
        max_height_mm: max_h * 1e3,
        final_height_mm: final_h * 1e3,
        climb_mm_in_1s: if climb_1s.is_finite() {
            climb_1s * 1e3
        } else {
            final_h * 1e3
        },
        max_tilt_deg: max_tilt.to_degrees(),
        max_radius_mm: max_rad * 1e3,
        mean_yaw_rate_deg_per_s: yaw_unwrapped.to_degrees() / (flown * period),
        lift_mn: (lift_sum[0] + lift_sum[1]) / flown * 1e3,
        left_lift_mn: lift_sum[0] / flown * 1e3,
        right_lift_mn: lift_sum[1] / flown * 1e3,
        weight_mn: mass * G * 1e3,
        mass_g: mass * 1e3,
        release: *release,
        left: left.summary.clone(),
        right: right.summary.clone(),
    };
    Ok(FlightRun {
        scenario: s.clone(),
        summary,
        t_s: rec.t_s,
        pose: rec.pose,
        velocity: rec.velocity,
        omega: rec.omega,
        lift_n: rec.lift,
        pitch_rad: rec.pitch,
        damper_force_n: rec.damper,
        wing_torque_nm: rec.wing_torque,
        wing_periods: rec.wing,
        pole_force_n: rec.pole,
        body_contact_n: rec.contact,
        release_s: f.release,
        left,
        right,
    })
}

#[derive(Default)]
struct Recording {
    t_s: Vec<f64>,
    pose: Vec<Isometry3<f64>>,
    velocity: Vec<Vector3<f64>>,
    omega: Vec<Vector3<f64>>,
    lift: Vec<[f64; 2]>,
    pitch: Vec<[f64; 2]>,
    damper: Vec<Vector3<f64>>,
    wing_torque: Vec<Vector3<f64>>,
    wing: Vec<[WingPeriod; 2]>,
    pole: Vec<[Vector3<f64>; 2]>,
    contact: Vec<Vector3<f64>>,
}

/// The flight tether's load on the body at `pose`: a wire hanging vertically from the
/// attach point `arm` (body frame, from the centre of mass) to the floor, pulling down with
/// `pull` (N/m: `λ g` of its weight plus any stiffness) times the attach point's height
/// above the floor. Returns the force (world, N) and its torque about the centre of mass
/// (body frame, N·m). With the attach point below the centre of mass the torque turns the
/// body back upright: a pendulum of stiffness `pull · z · |arm|` per radian of tilt.
#[must_use]
pub fn tether_load(
    pose: &Isometry3<f64>,
    arm: &Vector3<f64>,
    pull: f64,
) -> (Vector3<f64>, Vector3<f64>) {
    let at = pose.translation.vector + pose.rotation * arm;
    let force = Vector3::new(0.0, 0.0, -pull * at.z.max(0.0));
    (force, arm.cross(&(pose.rotation.inverse() * force)))
}

/// The open-air floor: an inelastic, sticking floor under the body's lowest point (the
/// bottom of the lower damper, on the body axis). A body that reaches it stops there
/// (velocity and angular velocity zeroed while it is pushed into it).
fn floor(af: &Airframe, st: &mut BodyState) {
    let foot = st.pose * nalgebra::Point3::new(0.0, 0.0, -af.foot);
    if foot.z < 0.0 {
        st.pose.translation.vector.z -= foot.z;
        if st.velocity.z < 0.0 {
            st.velocity = Vector3::zeros();
            st.omega = Vector3::zeros();
        }
    }
}
