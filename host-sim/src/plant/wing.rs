//! Wing-stroke mechanics on the motor output shaft.
//!
//! # Equation
//!
//! The paper's Eq. 1 plus the linear dissipation that a finite onset needs
//! (PHYSICS-NOTES §2), the gearbox's Coulomb friction and a stroke stop:
//!
//! ```text
//! I φ'' + b φ' + Γ|φ'|φ' + τ_c tanh(φ'/ω_c) + k φ + τ_stop(φ, φ') = τ_m
//! ```
//!
//! - `I = I_wing + I_motor`: wing (with added mass) plus the motor and gearbox inertia
//!   reflected to the output shaft (paper: 541 g·mm², Fig. S2).
//! - `b`: gearbox viscous friction; `τ_c`: gearbox Coulomb friction, regularised with
//!   `tanh(φ'/ω_c)`, `ω_c` = [`COULOMB_SMOOTHING_RAD_S`], so that the right-hand side stays
//!   Lipschitz for RK4 (a stick-slip model would need event handling at every reversal).
//! - `Γ|φ'|φ'`: time-averaged quadratic aerodynamic drag (paper Eq. 1).
//! - `k φ`: the steel coil spring in parallel with the wing (paper: 12.9 N·mm/rad, unit
//!   corrected, PHYSICS-NOTES §1).
//! - `τ_stop`: a stiff spring–damper acting only past `|φ| > φ_stop` (the stroke stop of the
//!   hinge/connector): `τ_stop = sign(φ) (k_s (|φ| − φ_stop)) + c_s φ'` when in contact.
//!   It is conservative apart from `c_s`, and its potential is counted in the energy
//!   bookkeeping.
//! - `τ_m`: motor torque at the output shaft, `K_t i` (see [`crate::plant::motor`]).
//! - `τ_load`: an external [`Load`] on the shaft, added to the left-hand side: none, a
//!   rigid obstacle ([`crate::plant::contact`]) or the crossed coupling strings to the other wing
//!   ([`crate::plant::coupling`], the other wing's angle held at its predicted mid-period value).
//!   A hand's [`Hold`] (issue 9's catch, [`crate::plant::hold`]) acts on top of it and is
//!   booked with it. Its work `∫ τ_load φ' dt` (energy leaving the wing into the load) and
//!   impulse `∫ τ_load dt` are integrated with the other power terms.
//! - On the free-flying body ([`Load::InFlight`]) the shaft's frame moves: the load adds
//!   the frame torque `c Ω'`, and the blade-element wing's drag torque and lift are taken at
//!   the air-relative rate `φ' + Ω + u·ê(φ)/r_cp` ([`FrameMotion`], [`Mechanics::air_rate`]:
//!   the body's yaw rate and its velocity at the shaft along the blade's motion); the aero
//!   power term is then the air's work on the shaft in the body frame, `τ_aero(air rate) φ'`.
//!
//! Integration is classical RK4, with the motor torque supplied by the caller as a function
//! of time within the step and of the stage velocity. The power terms (shaft, viscous, aero,
//! Coulomb, stop damping) are integrated as extra states so that the energy ledger is
//! consistent with the trajectory to the order of the method.

use crate::plant::blade_element::{PitchDynamics, PitchForces, PitchState, QuasiSteady};
use crate::plant::cage::{PoleImpulses, PoleStops};
use crate::plant::contact::Obstacle;
use crate::plant::coupling::{CrossedStrings, Side};
use crate::plant::hold::Hold;

/// Velocity scale (rad/s) of the `tanh` regularisation of Coulomb friction.
pub const COULOMB_SMOOTHING_RAD_S: f64 = 0.5;

/// The `h·|λ|` RK4 steps are kept below. Classical RK4 is stable for `h|λ|` up to 2.785
/// on the negative real axis (damping) and 2.828 on the imaginary axis (oscillation);
/// 2.5 leaves a margin for the nonlinear terms (stop, clamp, `tanh`) that the linearised
/// bound only approximates.
pub const RK4_STABLE_H_LAMBDA: f64 = 2.5;

/// The body's motion as one wing's air sees it on the free-flying body, held over a step
/// (in that wing's stroke frame: z the stroke axis, x the span at `φ = 0`).
///
/// The blade's speed through the air at the centre of pressure `r_cp` is `r_cp (φ' + Ω) +
/// u·ê(φ)`, `ê = (−sin φ, cos φ, 0)` the blade's direction of motion and `u` the body's
/// velocity at the shaft (its translation, and its rotation's motion of the shaft point):
/// as a stroke rate, [`Self::air_rate`] `= φ' + Ω + (u_y cos φ − u_x sin φ)/r_cp`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FrameMotion {
    /// `Ω`, the body's angular velocity about the stroke axis (rad/s, right-handed about it
    /// like `φ`).
    pub rate: f64,
    /// `(u_x, u_y)/r_cp`: the body's velocity at the shaft in the stroke plane (stroke frame)
    /// over the wing's centre-of-pressure radius (rad/s).
    pub velocity: [f64; 2],
}

impl FrameMotion {
    /// The stroke rate the air sees at stroke angle `phi` for a stroke rate `omega` relative
    /// to the shaft's frame (rad/s).
    #[inline]
    #[must_use]
    pub fn air_rate(&self, phi: f64, omega: f64) -> f64 {
        let (s, c) = phi.sin_cos();
        omega + self.rate + (c * self.velocity[1] - s * self.velocity[0])
    }
}

/// The crossed strings as seen from one shaft, the other wing's state frozen for the step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StringsLink {
    /// Geometry and stiffness.
    pub strings: CrossedStrings,
    /// Which wing this shaft is.
    pub side: Side,
    /// The other wing's stroke angle (rad).
    pub other_phi: f64,
    /// The other wing's stroke velocity (rad/s).
    pub other_omega: f64,
}

impl StringsLink {
    /// The strings' torque on this shaft's left-hand side (N·m).
    #[inline]
    #[must_use]
    pub fn torque(&self, phi: f64, omega: f64) -> f64 {
        self.strings
            .torque_on_damped(self.side, phi, self.other_phi, omega, self.other_omega)
    }
}

/// An external load on the output shaft.
// `Poles` holds its fixed-capacity stops inline (no allocation per period), so it is the
// largest variant; a `Load` is set once per period, not copied per step.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Load {
    /// Nothing attached.
    #[default]
    Free,
    /// A rigid obstacle in the stroke path (penalty contact).
    Obstacle(Obstacle),
    /// The crossed coupling strings, with the other wing's angle frozen at `other_phi`
    /// (rad) for the step.
    Strings {
        /// Geometry and stiffness.
        strings: CrossedStrings,
        /// Which wing this shaft is.
        side: Side,
        /// The other wing's stroke angle (rad).
        other_phi: f64,
        /// The other wing's stroke velocity (rad/s).
        other_omega: f64,
    },
    /// An obstacle and the crossed strings together (the trackway's left wing, Fig. 6F,G).
    ObstacleAndStrings {
        /// The obstacle.
        obstacle: Obstacle,
        /// Geometry and stiffness of the strings.
        strings: CrossedStrings,
        /// Which wing this shaft is.
        side: Side,
        /// The other wing's stroke angle (rad).
        other_phi: f64,
        /// The other wing's stroke velocity (rad/s).
        other_omega: f64,
    },
    /// A wing on the free-flying body ([`crate::studies::flight`]): the cage's poles (none
    /// in open air) and the crossed strings as in [`Load::Poles`], plus the body's rotation
    /// about the stroke axis seen from the body frame: its inertial torque `c Ω'` (`c =
    /// I_wing + I_m/N` the angular momentum per stroke speed of the wing and rotor, `Ω'` the
    /// body's angular acceleration about the stroke axis), and the body's motion the air
    /// sees added to the stroke ([`FrameMotion`]: its rate `Ω` and its velocity at the
    /// shaft): the blade-element wing's drag torque and lift are taken at the air-relative
    /// rate ([`Mechanics::air_rate`]). Both are held constant over the step.
    InFlight {
        /// This period's pole stops (empty in open air).
        stops: PoleStops,
        /// The crossed strings, if coupled.
        strings: Option<StringsLink>,
        /// `c Ω'` on the left-hand side (N·m).
        frame_torque: f64,
        /// The body's rate about the stroke axis and velocity at the shaft.
        frame: FrameMotion,
    },
    /// The cage's poles in the swept path (compliant wing, friction; [`crate::plant::cage`]),
    /// optionally with the crossed strings. Each stop's impulses are integrated into
    /// [`MechEnergy::poles`].
    Poles {
        /// This period's stops.
        stops: PoleStops,
        /// The crossed strings, if coupled.
        strings: Option<StringsLink>,
    },
}

impl Load {
    /// Torque of the load on the left-hand side (opposing +φ when positive), N·m.
    #[inline]
    #[must_use]
    pub fn torque(&self, phi: f64, omega: f64) -> f64 {
        match *self {
            Load::Free => 0.0,
            Load::Obstacle(o) => o.torque(phi, omega),
            Load::Strings {
                strings,
                side,
                other_phi,
                other_omega,
            } => strings.torque_on_damped(side, phi, other_phi, omega, other_omega),
            Load::ObstacleAndStrings {
                obstacle,
                strings,
                side,
                other_phi,
                other_omega,
            } => {
                obstacle.torque(phi, omega)
                    + strings.torque_on_damped(side, phi, other_phi, omega, other_omega)
            }
            Load::InFlight {
                stops,
                strings,
                frame_torque,
                ..
            } => {
                frame_torque
                    + stops.torque(phi, omega)
                    + strings.map_or(0.0, |l| l.torque(phi, omega))
            }
            Load::Poles { stops, strings } => {
                stops.torque(phi, omega) + strings.map_or(0.0, |l| l.torque(phi, omega))
            }
        }
    }

    /// Whether a stiff load is within `margin` rad of engaging (finer steps needed).
    #[inline]
    #[must_use]
    pub fn near_contact(&self, phi: f64, margin: f64) -> bool {
        match *self {
            Load::Obstacle(o) | Load::ObstacleAndStrings { obstacle: o, .. } => o.near(phi, margin),
            Load::Poles { stops, .. } | Load::InFlight { stops, .. } => stops.near(phi, margin),
            _ => false,
        }
    }
}

/// The wing's aerodynamics (`wing.model`).
// The blade-element variant holds its pitch table inline (≈ 1.2 kB) so that `Mechanics`
// stays `Copy` and the look-up needs no indirection; a `Mechanics` is built once per run
// and advanced in place, never copied per step.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub enum Aero {
    /// The lumped quadratic drag `Γ|φ'|φ'` of [`Mechanics::drag`] (paper Eq. 1), no lift.
    #[default]
    Lumped,
    /// Blade-element quasi-steady drag torque and lift with a quasi-static pitch hinge
    /// ([`crate::plant::blade_element`]); [`Mechanics::drag`] is not used.
    BladeElement(QuasiSteady),
    /// The blade-element wing with the issue-10 options ([`WingExt`]): a dynamic pitch
    /// hinge and/or a load-dependent gear mesh loss. With neither, the scenario builds
    /// [`Aero::BladeElement`] (so existing outputs stay bit-identical).
    BladeElementExt(WingExt),
}

/// The blade-element wing with a dynamic pitch hinge (`wing.pitch_model = dynamic`) and/or
/// the gearbox's load-dependent mesh loss (`motor.gear_mesh_loss`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WingExt {
    /// The quasi-static aerodynamics (used when `pitch` is `None`).
    pub qs: QuasiSteady,
    /// The pitch hinge as its own degree of freedom; the pitch state lives with the plant
    /// ([`Mechanics::rk4_step_pitched`]).
    pub pitch: Option<PitchDynamics>,
    /// Gear mesh loss `ε`: a Coulomb-like torque `ε |τ_m| tanh(φ'/ω_c)` opposing the
    /// stroke, proportional to the transmitted motor torque (sliding friction at the teeth
    /// grows with the tooth load; docs/physics.md §14).
    pub gear_mesh: f64,
}

/// Lumped output-shaft mechanics of one wing (SI).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Mechanics {
    /// Total inertia `I` (kg·m²).
    pub inertia: f64,
    /// Spring stiffness `k` (N·m/rad).
    pub stiffness: f64,
    /// Quadratic aerodynamic drag `Γ` (N·m·s²/rad²).
    pub drag: f64,
    /// Viscous friction `b` (N·m·s/rad).
    pub viscous: f64,
    /// Coulomb friction `τ_c` (N·m).
    pub coulomb: f64,
    /// Stroke stop angle `φ_stop` (rad).
    pub stop_angle: f64,
    /// Stop stiffness `k_s` (N·m/rad).
    pub stop_stiffness: f64,
    /// Stop damping `c_s` (N·m·s/rad).
    pub stop_damping: f64,
    /// External load on the shaft.
    pub load: Load,
    /// Aerodynamic model: the lumped `Γ` or a blade-element wing.
    pub aero: Aero,
    /// A hand holding the wing (on top of `load`), if caught.
    pub hold: Option<Hold>,
}

/// Mechanical state.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MechState {
    /// Stroke angle φ (rad).
    pub phi: f64,
    /// Stroke velocity φ' (rad/s).
    pub omega: f64,
}

/// Energies (J) integrated on the mechanical side.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct MechEnergy {
    /// Work done by the motor on the shaft, `∫ τ_m φ' dt`.
    pub shaft: f64,
    /// Viscous loss `∫ b φ'² dt`.
    pub viscous: f64,
    /// Aerodynamic loss `∫ Γ |φ'|³ dt`.
    pub aero: f64,
    /// Coulomb loss `∫ τ_c tanh(φ'/ω_c) φ' dt`.
    pub coulomb: f64,
    /// Stop damping loss `∫ c_s φ'² dt` while in contact.
    pub stop: f64,
    /// Work done by the wing on the external load, `∫ τ_load φ' dt` (J).
    pub load: f64,
    /// Impulse of the load torque, `∫ τ_load dt` (N·m·s; not an energy, kept here so it
    /// follows the trajectory to the order of the method).
    pub load_impulse: f64,
    /// Impulse of the wing's lift, `∫ L dt` (N·s; 0 for the lumped wing, which has no lift).
    pub lift_impulse: f64,
    /// Impulses of the cage's pole contacts, slot by slot of the `Load::Poles` stops
    /// (N·s; zero without poles).
    pub poles: PoleImpulses,
}

impl MechEnergy {
    /// All dissipated mechanical energy.
    #[must_use]
    pub fn dissipated(&self) -> f64 {
        self.viscous + self.aero + self.coulomb + self.stop
    }
}

/// Adds each stop's impulses over one RK4 step, `x` the four stage states `(φ, ω)` with
/// the method's weights. Kept out of line: the step without poles stays as small as before.
#[inline(never)]
fn pole_impulses(stops: &PoleStops, x: &[(f64, f64, f64); 4], acc: &mut PoleImpulses) {
    for (i, st) in stops.stops().iter().enumerate() {
        for &(phi, omega, wi) in x {
            acc.add(i, wi, &stops.stop_force(st, phi, omega));
        }
    }
}

impl Mechanics {
    /// Passive torque (everything except the motor) on the left-hand side, and the powers
    /// `(viscous, aero, coulomb, stop_damping)` it dissipates; `air` is
    /// [`Self::air_rate`]`(phi, omega)`, which the caller computes once per stage.
    #[inline]
    fn passive(&self, phi: f64, omega: f64, air: f64) -> (f64, [f64; 4]) {
        let visc = self.viscous * omega;
        let aero = match &self.aero {
            Aero::Lumped => self.drag * omega.abs() * omega,
            Aero::BladeElement(q) => q.drag_torque(air),
            // The dynamic pitch's drag depends on θ: added in `stage_pitched`.
            Aero::BladeElementExt(x) => match x.pitch {
                None => x.qs.drag_torque(air),
                Some(_) => 0.0,
            },
        };
        let coul = if self.coulomb > 0.0 {
            self.coulomb * (omega / COULOMB_SMOOTHING_RAD_S).tanh()
        } else {
            0.0
        };
        let over = phi.abs() - self.stop_angle;
        let (stop_k, stop_c) = if over > 0.0 {
            (
                self.stop_stiffness * over * phi.signum(),
                self.stop_damping * omega,
            )
        } else {
            (0.0, 0.0)
        };
        let torque = visc + aero + coul + self.stiffness * phi + stop_k + stop_c;
        (
            torque,
            [visc * omega, aero * omega, coul * omega, stop_c * omega],
        )
    }

    /// [`Self::passive`] plus the load: total torque and the load torque.
    #[inline]
    fn passive_loaded(&self, phi: f64, omega: f64, air: f64) -> (f64, [f64; 4], f64) {
        let (t, p) = self.passive(phi, omega, air);
        if matches!(self.load, Load::Free) && self.hold.is_none() {
            (t, p, 0.0)
        } else {
            let mut l = self.load.torque(phi, omega);
            if let Some(h) = self.hold {
                l += h.torque(phi, omega);
            }
            (t + l, p, l)
        }
    }

    /// The stroke rate the air sees at stroke angle `phi` for a stroke rate `omega` relative
    /// to the shaft's frame (rad/s): [`FrameMotion::air_rate`] of [`Load::InFlight`],
    /// `omega` itself under every other load (bench, pair, trackway). The blade-element
    /// wing's drag torque and lift are taken at it inside the RK4 stages (the lumped wing
    /// never flies and keeps `omega`; the dynamic pitch is refused in flight and keeps
    /// `omega` too).
    #[inline]
    #[must_use]
    pub fn air_rate(&self, phi: f64, omega: f64) -> f64 {
        match self.load {
            Load::InFlight { frame, .. } => frame.air_rate(phi, omega),
            _ => omega,
        }
    }

    /// The wing's vertical lift at stroke speed `omega` through the air (N; 0 for the
    /// lumped wing). Inside its own RK4 the wing passes [`Self::air_rate`].
    #[inline]
    #[must_use]
    pub fn lift(&self, omega: f64) -> f64 {
        match &self.aero {
            Aero::Lumped => 0.0,
            Aero::BladeElement(q) => q.lift(omega),
            Aero::BladeElementExt(x) => x.qs.lift(omega),
        }
    }

    /// The wing's passive pitch at stroke speed `omega` (rad, signed with `omega`; 0 for the
    /// lumped wing).
    #[inline]
    #[must_use]
    pub fn pitch(&self, omega: f64) -> f64 {
        match &self.aero {
            Aero::Lumped => 0.0,
            Aero::BladeElement(q) => q.pitch(omega),
            Aero::BladeElementExt(x) => x.qs.pitch(omega),
        }
    }

    /// The wing's pitch (rad): the dynamic hinge's `θ` from `p` when it has one, else the
    /// quasi-static [`Self::pitch`] at `s.omega`.
    #[must_use]
    pub fn pitch_of(&self, s: MechState, p: PitchState) -> f64 {
        match &self.aero {
            Aero::BladeElementExt(WingExt { pitch: Some(_), .. }) => p.theta,
            _ => self.pitch(s.omega),
        }
    }

    /// The wing's lift (N) at stroke state `s` and pitch state `p`.
    #[must_use]
    pub fn lift_of(&self, s: MechState, p: PitchState) -> f64 {
        match &self.aero {
            Aero::BladeElementExt(WingExt { pitch: Some(d), .. }) => d.forces(s.omega, p).lift,
            _ => self.lift(s.omega),
        }
    }

    /// The gear mesh loss `ε` (0 unless [`Aero::BladeElementExt`] sets it).
    #[must_use]
    pub fn gear_mesh(&self) -> f64 {
        match &self.aero {
            Aero::BladeElementExt(x) => x.gear_mesh,
            _ => 0.0,
        }
    }

    /// The dynamic pitch hinge, if the wing has one.
    #[must_use]
    pub fn pitch_dynamics(&self) -> Option<PitchDynamics> {
        match &self.aero {
            Aero::BladeElementExt(x) => x.pitch,
            _ => None,
        }
    }

    /// Angular acceleration for a motor torque `tau_m` (N·m).
    #[inline]
    #[must_use]
    pub fn accel(&self, s: MechState, tau_m: f64) -> f64 {
        (tau_m
            - self
                .passive_loaded(s.phi, s.omega, self.air_rate(s.phi, s.omega))
                .0)
            / self.inertia
    }

    /// [`Self::accel`] with the pitch state `p` (the dynamic hinge's coupling to the
    /// stroke; equal to `accel` for every other wing).
    #[must_use]
    pub fn accel_pitched(&self, s: MechState, p: PitchState, tau_m: f64) -> f64 {
        match &self.aero {
            Aero::BladeElementExt(x) => {
                let (d, _) = self.stage_pitched(x, &|_, _| tau_m, 0.0, s.phi, s.omega, p);
                d[1]
            }
            _ => self.accel(s, tau_m),
        }
    }

    /// [`Self::stored_energy`] plus the dynamic pitch's kinetic, coupling, hinge and stop
    /// energy (J).
    #[must_use]
    pub fn stored_energy_pitched(&self, s: MechState, p: PitchState) -> f64 {
        self.stored_energy(s)
            + self
                .pitch_dynamics()
                .map_or(0.0, |d| d.stored_energy(s.omega, p))
    }

    /// [`Self::stable_step`] with the dynamic pitch's mode bounded too (at the pitch rate
    /// of `p`, its stop always counted).
    #[must_use]
    pub fn stable_step_pitched(
        &self,
        s: MechState,
        p: PitchState,
        near: bool,
        extra_damping: f64,
    ) -> f64 {
        let mut bound = self.eigen_bound(s, near, extra_damping);
        if let Some(d) = self.pitch_dynamics() {
            bound += d.eigen_bound(self.inertia, s.omega, p.theta_dot, true);
        }
        RK4_STABLE_H_LAMBDA / bound
    }

    /// Stored mechanical energy: kinetic, spring and stop potential (J).
    #[must_use]
    pub fn stored_energy(&self, s: MechState) -> f64 {
        let over = (s.phi.abs() - self.stop_angle).max(0.0);
        0.5 * self.inertia * s.omega * s.omega
            + 0.5 * self.stiffness * s.phi * s.phi
            + 0.5 * self.stop_stiffness * over * over
    }

    /// Whether the state is in, or within `margin` rad of, the stop or a stiff load, or
    /// held (the stiff hold needs the fine steps too).
    #[must_use]
    pub fn near_stop(&self, s: MechState, margin: f64) -> bool {
        s.phi.abs() > self.stop_angle - margin
            || self.load.near_contact(s.phi, margin)
            || self.hold.is_some()
    }

    /// An upper bound on `|λ|`, the magnitude of the eigenvalues of the linearised
    /// mechanics at `s` (1/s): `(b + 2Γ|φ'| + τ_c/ω_c + c_e + c_load)/I + √((k + k_load)/I)`
    /// (`Γ` the lumped drag, plus the blade-element wing's `½ρS₃ max C_D`), with `c_e` an extra damping the caller knows of (the motor's `K_t K_e / R`), and,
    /// when `near` the stop or the obstacle, their stiffness and damping added
    /// (`k_s + k_o`, `c_s + c_o`). The coupling strings count always, linearised as
    /// `k_c d²`, `c_c d²`. For a linear oscillator `|λ| ≤ max(c/I, √(k/I))`, so the
    /// sum bounds it whether under- or overdamped.
    #[must_use]
    pub fn eigen_bound(&self, s: MechState, near: bool, extra_damping: f64) -> f64 {
        let drag = match &self.aero {
            Aero::Lumped => self.drag,
            Aero::BladeElement(q) => self.drag + q.drag_bound(),
            Aero::BladeElementExt(x) => self.drag + x.qs.drag_bound(),
        };
        // The drag's slope is taken at the larger of the shaft's and the air's rate.
        let rate = s.omega.abs().max(self.air_rate(s.phi, s.omega).abs());
        let mut c = self.viscous
            + 2.0 * drag * rate
            + self.coulomb / COULOMB_SMOOTHING_RAD_S
            + extra_damping;
        let mut k = self.stiffness;
        if near {
            c += self.stop_damping;
            k += self.stop_stiffness;
        }
        match self.load {
            Load::Obstacle(o) if near => {
                c += o.damping;
                k += o.stiffness;
            }
            Load::Strings { strings, .. } => {
                let d2 = strings.arm * strings.arm;
                c += strings.damping * d2;
                k += strings.stiffness * d2;
            }
            Load::Poles { stops, strings } | Load::InFlight { stops, strings, .. } => {
                if near {
                    let (kp, cp) = stops.stiffness_damping_bound();
                    k += kp;
                    c += cp;
                }
                if let Some(l) = strings {
                    let d2 = l.strings.arm * l.strings.arm;
                    c += l.strings.damping * d2;
                    k += l.strings.stiffness * d2;
                }
            }
            _ => {}
        }
        c / self.inertia + (k / self.inertia).sqrt()
    }

    /// The longest RK4 step that stays inside RK4's stability region at `s`:
    /// [`RK4_STABLE_H_LAMBDA`] `/` [`Self::eigen_bound`] (infinite for a bound of 0).
    #[must_use]
    pub fn stable_step(&self, s: MechState, near: bool, extra_damping: f64) -> f64 {
        RK4_STABLE_H_LAMBDA / self.eigen_bound(s, near, extra_damping)
    }

    /// One RK4 stage: `([φ', φ''], powers)` at `(t, φ, ω)`, the powers being
    /// `[τ_m ω, viscous, aero, Coulomb, stop damping, τ_load ω, τ_load, lift]`. Always inlined
    /// into [`Self::rk4_step`] (four calls per step; a call costs as much as the stage).
    #[inline(always)]
    fn stage<F: Fn(f64, f64) -> f64>(
        &self,
        torque: &F,
        inv_i: f64,
        t: f64,
        phi: f64,
        omega: f64,
    ) -> ([f64; 2], [f64; 8]) {
        let tau = torque(t, omega);
        let air = self.air_rate(phi, omega);
        let (passive, p, l) = self.passive_loaded(phi, omega, air);
        (
            [omega, (tau - passive) * inv_i],
            [
                tau * omega,
                p[0],
                p[1],
                p[2],
                p[3],
                l * omega,
                l,
                self.lift(air),
            ],
        )
    }

    /// One RK4 step of length `h`. `torque(t, omega)` is the motor torque at time `t` in
    /// `[0, h]` from the step start, for a stage velocity `omega`.
    ///
    /// Returns the acceleration at the step start (the first stage's `φ''`, what
    /// [`Self::accel`] gives for `torque(0, ω₀)` up to rounding), so that callers
    /// interpolating inside the step need not evaluate it again.
    #[inline]
    pub fn rk4_step<F: Fn(f64, f64) -> f64>(
        &self,
        s: &mut MechState,
        e: &mut MechEnergy,
        h: f64,
        torque: F,
    ) -> f64 {
        if let Aero::BladeElementExt(_) = self.aero {
            // Callers holding a pitch state use `rk4_step_pitched`; here it starts at rest.
            let mut p = PitchState::default();
            return self.rk4_step_pitched(s, &mut p, e, h, torque);
        }
        let inv_i = 1.0 / self.inertia;
        let f = |t: f64, phi: f64, omega: f64| self.stage(&torque, inv_i, t, phi, omega);
        let (k1, p1) = f(0.0, s.phi, s.omega);
        let (k2, p2) = f(0.5 * h, s.phi + 0.5 * h * k1[0], s.omega + 0.5 * h * k1[1]);
        let (k3, p3) = f(0.5 * h, s.phi + 0.5 * h * k2[0], s.omega + 0.5 * h * k2[1]);
        let (k4, p4) = f(h, s.phi + h * k3[0], s.omega + h * k3[1]);
        let w = h / 6.0;
        if let Load::Poles { stops, .. } | Load::InFlight { stops, .. } = &self.load {
            // Each stop's impulses with the method's weights, at the four stage states.
            let x = [
                (s.phi, s.omega, w),
                (s.phi + 0.5 * h * k1[0], s.omega + 0.5 * h * k1[1], 2.0 * w),
                (s.phi + 0.5 * h * k2[0], s.omega + 0.5 * h * k2[1], 2.0 * w),
                (s.phi + h * k3[0], s.omega + h * k3[1], w),
            ];
            pole_impulses(stops, &x, &mut e.poles);
        }
        s.phi += w * (k1[0] + 2.0 * k2[0] + 2.0 * k3[0] + k4[0]);
        s.omega += w * (k1[1] + 2.0 * k2[1] + 2.0 * k3[1] + k4[1]);
        let q = |j: usize| w * (p1[j] + 2.0 * p2[j] + 2.0 * p3[j] + p4[j]);
        e.shaft += q(0);
        e.viscous += q(1);
        e.aero += q(2);
        e.coulomb += q(3);
        e.stop += q(4);
        if !matches!(self.load, Load::Free) || self.hold.is_some() {
            e.load += q(5);
            e.load_impulse += q(6);
        }
        if let Aero::BladeElement(_) = self.aero {
            e.lift_impulse += q(7);
        }
        k1[1]
    }

    /// One stage of the extended wing ([`Aero::BladeElementExt`]): the derivatives
    /// `[φ', φ'', θ', θ'']` and the powers of [`Self::stage`], with the mesh loss booked as
    /// Coulomb, the hinge damping as viscous, the pitch stop's damping as stop, and the air's
    /// work on the pitch (`−M_aero θ' + K_rd |θ'|³`) as aero.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn stage_pitched<F: Fn(f64, f64) -> f64>(
        &self,
        x: &WingExt,
        torque: &F,
        t: f64,
        phi: f64,
        omega: f64,
        p: PitchState,
    ) -> ([f64; 4], [f64; 8]) {
        let tau = torque(t, omega);
        let air = self.air_rate(phi, omega);
        let (passive, pw, l) = self.passive_loaded(phi, omega, air);
        let mesh = if x.gear_mesh > 0.0 {
            x.gear_mesh * tau.abs() * (omega / COULOMB_SMOOTHING_RAD_S).tanh()
        } else {
            0.0
        };
        let (acc, f, lift) = match &x.pitch {
            Some(d) => {
                let f = d.forces(omega, p);
                let q_phi = tau - passive - mesh - f.drag_torque;
                let (a, b) = d.accelerations(self.inertia, q_phi, omega, p, &f);
                ([a, b], f, f.lift)
            }
            None => (
                [(tau - passive - mesh) / self.inertia, 0.0],
                PitchForces::default(),
                x.qs.lift(air),
            ),
        };
        let td = p.theta_dot;
        (
            [omega, acc[0], td, acc[1]],
            [
                tau * omega,
                pw[0] + f.hinge_damping * td,
                pw[1] + f.drag_torque * omega - f.aero_moment * td + f.rotational_drag * td,
                pw[2] + mesh * omega,
                pw[3] + f.stop_damping * td,
                l * omega,
                l,
                lift,
            ],
        )
    }

    /// One RK4 step of length `h` with the wing's pitch state `p` (advanced too when the
    /// wing has a dynamic pitch hinge). Equal to [`Self::rk4_step`] for every wing but
    /// [`Aero::BladeElementExt`]. Returns the stroke acceleration at the step start.
    pub fn rk4_step_pitched<F: Fn(f64, f64) -> f64>(
        &self,
        s: &mut MechState,
        p: &mut PitchState,
        e: &mut MechEnergy,
        h: f64,
        torque: F,
    ) -> f64 {
        let Aero::BladeElementExt(x) = &self.aero else {
            return self.rk4_step(s, e, h, torque);
        };
        let f = |t: f64, y: [f64; 4]| {
            let ps = PitchState {
                theta: y[2],
                theta_dot: y[3],
            };
            self.stage_pitched(x, &torque, t, y[0], y[1], ps)
        };
        let y0 = [s.phi, s.omega, p.theta, p.theta_dot];
        let add = |y: [f64; 4], k: [f64; 4], c: f64| {
            [
                y[0] + c * k[0],
                y[1] + c * k[1],
                y[2] + c * k[2],
                y[3] + c * k[3],
            ]
        };
        let (k1, p1) = f(0.0, y0);
        let y2 = add(y0, k1, 0.5 * h);
        let (k2, p2) = f(0.5 * h, y2);
        let y3 = add(y0, k2, 0.5 * h);
        let (k3, p3) = f(0.5 * h, y3);
        let y4 = add(y0, k3, h);
        let (k4, p4) = f(h, y4);
        let w = h / 6.0;
        if let Load::Poles { stops, .. } | Load::InFlight { stops, .. } = &self.load {
            let xs = [
                (y0[0], y0[1], w),
                (y2[0], y2[1], 2.0 * w),
                (y3[0], y3[1], 2.0 * w),
                (y4[0], y4[1], w),
            ];
            pole_impulses(stops, &xs, &mut e.poles);
        }
        let nxt = |j: usize| y0[j] + w * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j]);
        s.phi = nxt(0);
        s.omega = nxt(1);
        p.theta = nxt(2);
        p.theta_dot = nxt(3);
        let q = |j: usize| w * (p1[j] + 2.0 * p2[j] + 2.0 * p3[j] + p4[j]);
        e.shaft += q(0);
        e.viscous += q(1);
        e.aero += q(2);
        e.coulomb += q(3);
        e.stop += q(4);
        if !matches!(self.load, Load::Free) || self.hold.is_some() {
            e.load += q(5);
            e.load_impulse += q(6);
        }
        e.lift_impulse += q(7);
        k1[1]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mech() -> Mechanics {
        Mechanics {
            inertia: 1141e-9,
            stiffness: 12.9e-3,
            drag: 0.0,
            viscous: 0.0,
            coulomb: 0.0,
            stop_angle: 2.0,
            stop_stiffness: 10.0,
            stop_damping: 0.0,
            load: Load::Free,
            aero: Aero::Lumped,
            hold: None,
        }
    }

    // Undamped: the free oscillation runs at sqrt(k/I) (24.6 Hz for 541 g·mm² in the paper;
    // 16.9 Hz for our 1141 g·mm²) and conserves energy to RK4 accuracy.
    #[test]
    fn free_oscillation_matches_analytic() {
        let m = mech();
        let wn = (m.stiffness / m.inertia).sqrt();
        let mut s = MechState {
            phi: 0.5,
            omega: 0.0,
        };
        let mut e = MechEnergy::default();
        let e0 = m.stored_energy(s);
        let h = 1e-5;
        let n = 100_000; // 1 s
        for _ in 0..n {
            m.rk4_step(&mut s, &mut e, h, |_, _| 0.0);
        }
        let t = n as f64 * h;
        assert!((s.phi - 0.5 * (wn * t).cos()).abs() < 1e-6);
        assert!((m.stored_energy(s) - e0).abs() / e0 < 1e-9);
    }

    /// A blade-element wing (the blade-element module's test wing: rectangular, 70 mm,
    /// 25 mm chord, 45° stop) on a flywheel of 1 kg·m², so that the stroke rate is constant
    /// over a 1 µs step to 2e-10 relative (drag torque ≲ 0.06 N·m at the test's 500 rad/s).
    fn flywheel_wing() -> (Mechanics, QuasiSteady) {
        use crate::plant::blade_element::{test_wing, Planform};
        let w = test_wing(Planform::Rectangular);
        let q = w.aero();
        let m = Mechanics {
            inertia: 1.0,
            stiffness: 0.0,
            aero: Aero::BladeElement(q),
            ..mech()
        };
        (m, q)
    }

    fn in_flight(frame_rate: f64) -> Load {
        Load::InFlight {
            stops: PoleStops::default(),
            strings: None,
            frame_torque: 0.0,
            frame: FrameMotion {
                rate: frame_rate,
                velocity: [0.0; 2],
            },
        }
    }

    // In flight the air sees the stroke rate plus the body's yaw rate: the drag torque and
    // the lift are the closed forms ½ρS₃C_D(45°)|φ'+Ω|(φ'+Ω) and ½ρS₂C_L(45°)(φ'+Ω)² (the
    // hinge on its 45° stop at both air rates, so the coefficients are the robofly fits'
    // exact values). Expected values from the wing's moments, not from the table; the
    // tolerance 1e-9 is the flywheel's rate change over the step (rk4 weights exact).
    #[test]
    fn in_flight_drag_and_lift_see_the_air_relative_rate() {
        use crate::plant::blade_element::{drag_coefficient, lift_coefficient};
        let (m0, q) = flywheel_wing();
        let top = q.omega2_stop.sqrt();
        let a45 = 45f64.to_radians();
        for (omega, yaw) in [
            (2.0 * top, 0.3 * top),
            (-2.5 * top, 0.4 * top),
            (3.0 * top, -3.0 * top - 2.0 * top),
        ] {
            let m = Mechanics {
                load: in_flight(yaw),
                ..m0
            };
            let air = omega + yaw;
            assert!(air * air > q.omega2_stop, "on the stop at {air}");
            let drag = q.half_rho_s3 * drag_coefficient(a45) * air.abs() * air;
            let lift = q.half_rho_s2 * lift_coefficient(a45) * air * air;
            let s = MechState { phi: 0.0, omega };
            // The stroke's acceleration is the drag torque's alone (no spring at φ = 0, no
            // friction): −τ_aero(φ' + Ω)/I.
            let acc = m.accel(s, 0.0);
            assert!(
                ((-acc * m.inertia) / drag - 1.0).abs() < 1e-9,
                "{acc} vs {drag}"
            );
            let (mut s1, mut e) = (s, MechEnergy::default());
            // Over 1 µs the flywheel's rate changes by τ h / I ≲ 6e-8 rad/s, ≲ 2e-10 of it.
            let h = 1e-6;
            m.rk4_step(&mut s1, &mut e, h, |_, _| 0.0);
            assert!(
                (e.lift_impulse / h / lift - 1.0).abs() < 1e-9,
                "{} vs {lift}",
                e.lift_impulse / h
            );
            // The air's work on the shaft in the body frame: τ_aero(φ' + Ω) φ'.
            assert!((e.aero / h / (drag * omega) - 1.0).abs() < 1e-9);
            // The same wing without the body's rate gives the closed form at φ'.
            let m_free = Mechanics {
                load: in_flight(0.0),
                ..m0
            };
            let d0 = q.half_rho_s3 * drag_coefficient(a45) * omega.abs() * omega;
            assert!(((-m_free.accel(s, 0.0)) / d0 - 1.0).abs() < 1e-9);
        }
    }

    // The body's velocity at the shaft enters as the blade's speed through the air at the
    // centre of pressure: the expected rate is computed here from the geometry, the
    // centre of pressure's position p(φ) = r_cp (cos φ, sin φ) differentiated numerically
    // (central difference, step 1e-6 rad: error ~1e-12 relative) plus the body's velocity,
    // projected on the blade's direction of motion ê = ẑ × p/|p|, over r_cp. The drag torque
    // is then the closed form at that rate (flywheel wing, hinge on its 45° stop; 1e-9 as
    // in the test above) and the lift impulse too.
    #[test]
    fn in_flight_drag_and_lift_see_the_body_velocity_along_the_blade() {
        use crate::plant::blade_element::{drag_coefficient, lift_coefficient};
        let (m0, q) = flywheel_wing();
        let top = q.omega2_stop.sqrt();
        let r_cp = q.half_rho_s3 / q.half_rho_s2;
        let a45 = 45f64.to_radians();
        for (phi, omega, rate, u) in [
            (0.3, 2.0 * top, 0.2 * top, [0.7, -1.1]),
            (-1.0, -2.5 * top, 0.0, [-1.5, 0.4]),
            (1.2, 3.0 * top, -0.1 * top, [2.0, 2.0]),
        ] {
            let frame = FrameMotion {
                rate,
                velocity: [u[0] / r_cp, u[1] / r_cp],
            };
            let m = Mechanics {
                load: Load::InFlight {
                    stops: PoleStops::default(),
                    strings: None,
                    frame_torque: 0.0,
                    frame,
                },
                ..m0
            };
            let p = |a: f64| [r_cp * a.cos(), r_cp * a.sin()];
            let d = 1e-6;
            let (pp, pm) = (p(phi + d), p(phi - d));
            // The blade's velocity relative to the body at φ' = omega + rate (the yaw turns
            // it with the stroke), plus the body's velocity at the shaft.
            let w = omega + rate;
            let vel = [
                (pp[0] - pm[0]) / (2.0 * d) * w + u[0],
                (pp[1] - pm[1]) / (2.0 * d) * w + u[1],
            ];
            let e = [-phi.sin(), phi.cos()];
            let air = (vel[0] * e[0] + vel[1] * e[1]) / r_cp;
            assert!(
                (m.air_rate(phi, omega) / air - 1.0).abs() < 1e-9,
                "{} vs {air}",
                m.air_rate(phi, omega)
            );
            assert!(air * air > q.omega2_stop, "on the stop at {air}");
            let drag = q.half_rho_s3 * drag_coefficient(a45) * air.abs() * air;
            let s = MechState { phi, omega };
            assert!(((-m.accel(s, 0.0) * m.inertia) / drag - 1.0).abs() < 1e-9);
            let (mut s1, mut e1) = (s, MechEnergy::default());
            let h = 1e-6;
            m.rk4_step(&mut s1, &mut e1, h, |_, _| 0.0);
            // Over 1 µs φ moves by ≲ 5e-4 rad: the lift at the step's mean air rate, to the
            // step's change of the projected velocity (≲ 1e-3 relative at these rates).
            let lift = q.half_rho_s2 * lift_coefficient(a45) * air * air;
            assert!((e1.lift_impulse / h / lift - 1.0).abs() < 2e-3);
        }
    }

    // With the body's rate and torque zero, a wing in flight is bit-identical to the free
    // wing (state and every ledger entry over 2000 steps of a driven stroke with the spring,
    // friction and the stop): the air-relative rate changes nothing on the bench, the pair
    // or the trackway, where it is never set.
    #[test]
    fn in_flight_without_body_rate_is_bit_identical_to_free() {
        let (m0, _) = flywheel_wing();
        let base = Mechanics {
            inertia: 1141e-9,
            stiffness: 12.9e-3,
            viscous: 1.5e-5,
            coulomb: 2e-4,
            stop_angle: 1.2,
            stop_damping: 1e-3,
            ..m0
        };
        let fl = Mechanics {
            load: in_flight(0.0),
            ..base
        };
        let (mut a, mut b) = (
            MechState {
                phi: 0.1,
                omega: 50.0,
            },
            MechState {
                phi: 0.1,
                omega: 50.0,
            },
        );
        let (mut ea, mut eb) = (MechEnergy::default(), MechEnergy::default());
        let drive = |t: f64, w: f64| 2e-2 * (140.0 * t).sin() - 1e-5 * w;
        for k in 0..2000 {
            let t0 = f64::from(k) * 2e-5;
            base.rk4_step(&mut a, &mut ea, 2e-5, |t, w| drive(t0 + t, w));
            fl.rk4_step(&mut b, &mut eb, 2e-5, |t, w| drive(t0 + t, w));
        }
        assert!(
            ea.lift_impulse > 0.0 && ea.stop > 0.0,
            "lift and stop exercised"
        );
        assert_eq!(a, b);
        assert_eq!(ea, eb);
        assert_eq!(base.eigen_bound(a, true, 0.0), fl.eigen_bound(b, true, 0.0));
    }

    // With damping, the stored energy lost equals the integrated dissipation (ledger
    // consistency) to integration accuracy.
    #[test]
    fn ledger_balances_dissipation() {
        let m = Mechanics {
            drag: 4.93e-7,
            viscous: 1.5e-5,
            coulomb: 2e-4,
            stop_angle: 0.4,
            stop_damping: 1e-3,
            ..mech()
        };
        let mut s = MechState {
            phi: 0.0,
            omega: 200.0,
        };
        let mut e = MechEnergy::default();
        let e0 = m.stored_energy(s);
        for _ in 0..20_000 {
            m.rk4_step(&mut s, &mut e, 1e-5, |_, _| 0.0);
        }
        let lost = e0 - m.stored_energy(s);
        assert!(e.stop > 0.0, "the stop was reached");
        // RK4 through the stiff stop contact: agreement to 1e-4 of the initial energy.
        assert!(
            (lost - e.dissipated()).abs() < 1e-4 * e0,
            "{lost} vs {}",
            e.dissipated()
        );
    }
}
