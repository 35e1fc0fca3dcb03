//! The motor + wing plant at two fidelities, behind one interface.
//!
//! Both fidelities advance the plant by one PWM period under a [`DriveCommand`], read the
//! true terminal voltages at the requested instants of that period, and keep an energy
//! [`Ledger`]. Timing follows `docs/core-api.md`: a `Drive` period is ON (drive) for
//! `|duty|·T` from the period start, then COAST until its end; `Coast` and `Brake` hold for
//! the whole period.
//!
//! - [`AveragedPlant`]: the motor replaced by its PWM-period average (see
//!   [`crate::plant::motor`]): `τ_m = K_t |d| (sign(d) V_s − K_e ω)/R`, integrated by RK4 with one
//!   step per window (`sim.averaged_step_us`, finer near the stroke stop or a hold; see
//!   "Where in the period" below). Terminal samples
//!   use a cubic Hermite interpolation of ω inside the step; during the ON part they read
//!   the supply, in COAST the floating back-EMF (the diode-clamp interval, a few µs, is
//!   not represented). Supply energy is exact for the step: `∫|d| V_s (V_s − sign(d) K_e ω)/R dt
//!   = |d| V_s (V_s h − sign(d) K_e Δφ)/R`.
//! - [`SwitchingPlant`]: every PWM edge and every sample instant is an event; between
//!   events the topology is fixed, the current follows the closed-form RL solution
//!   ([`crate::plant::motor::RlStep`], exact in L/R) and the mechanics take RK4 steps of at most
//!   `sim.switching_step_us` while current flows (250 µs when floating). In coast the
//!   diode-clamp phase ends exactly at the current's zero crossing.
//!
//! # Where in the period
//!
//! The exact RL average (`sim.averaged_model = "rl"`) delivers the period's charge in the
//! ON window `[0, |d|T)` — current `ī·T/(|d|T)` there, zero in the coast after it — as the
//! switching waveform does (the diode tail after the ON edge, `≤ τ ln 2`, is folded into
//! the window): two RK4 steps per driven period. Spreading the same charge uniformly over
//! the period delays the torque by `(1 − |d|)T/2` (≤ 250 µs, 2° of phase at 22 Hz), which
//! near the onset, where the net negative damping is small, shifted the amplitude by up to
//! +8 % against the switching plant (μ 78, r3 123; issue 9, docs/paper-comparison.md); with
//! the ON window the two agree within 0.5 % over the oscillating region
//! (`tests/self_start.rs`). The ideal textbook average (`"ideal"`) keeps the uniform
//! spreading: it is the model the linear analysis and the scipy reference assume.

use crate::plant::blade_element::PitchState;
use crate::plant::hold::Hold;
use crate::plant::motor::{
    terminal_voltages, BridgeParams, BridgeState, MotorParams, RlStep, Topology,
};
use crate::plant::wing::{Load, MechEnergy, MechState, Mechanics};

/// What the bridge is told to do for one PWM period.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum DriveCommand {
    /// Drive for `|duty|·T` (forward if `duty > 0`), then coast.
    Drive {
        /// Signed duty in `[−1, 1]`.
        duty: f64,
    },
    /// High impedance for the whole period.
    Coast,
    /// Both low-side switches on for the whole period.
    Brake,
}

impl DriveCommand {
    /// Signed duty (0 for coast and brake).
    #[must_use]
    pub fn duty(self) -> f64 {
        match self {
            DriveCommand::Drive { duty } => duty,
            _ => 0.0,
        }
    }

    /// Bridge state at `offset` seconds into a period of length `period`.
    #[must_use]
    pub fn bridge_at(self, offset: f64, period: f64) -> BridgeState {
        match self {
            DriveCommand::Drive { duty } => {
                if offset < duty.abs() * period {
                    if duty > 0.0 {
                        BridgeState::Forward
                    } else {
                        BridgeState::Reverse
                    }
                } else {
                    BridgeState::Coast
                }
            }
            DriveCommand::Coast => BridgeState::Coast,
            DriveCommand::Brake => BridgeState::Brake,
        }
    }

    /// Log code of the period's command: 0 coast, 1 forward, 2 reverse, 3 brake.
    #[must_use]
    pub fn code(self) -> u8 {
        match self {
            DriveCommand::Drive { duty } if duty > 0.0 => 1,
            DriveCommand::Drive { duty } if duty < 0.0 => 2,
            DriveCommand::Drive { .. } | DriveCommand::Coast => 0,
            DriveCommand::Brake => 3,
        }
    }
}

/// True terminal voltages at one instant.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TerminalReading {
    /// Offset from the period start (s).
    pub offset: f64,
    /// OUT1 (V).
    pub v1: f64,
    /// OUT2 (V).
    pub v2: f64,
    /// True stroke velocity at that instant (rad/s), for logging only.
    pub omega: f64,
}

/// Electrical energies (J).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ElecEnergy {
    /// Energy drawn from the supply (negative when regenerating).
    pub supply: f64,
    /// Copper loss `∫ R i² dt`.
    pub copper: f64,
    /// Body-diode loss `∫ 2 V_f |i| dt`.
    pub diode: f64,
}

/// Energy ledger of a plant since its start.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Ledger {
    /// Electrical side.
    pub elec: ElecEnergy,
    /// Mechanical side.
    pub mech: MechEnergy,
}

/// What one period did, for logging.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct PeriodResult {
    /// Period-average winding current (A).
    pub mean_current: f64,
    /// Winding current at the end of the period (A); the average model reports the mean.
    pub end_current: f64,
}

/// One PWM period of plant.
pub trait Plant {
    /// Advances by one period of length `period` under `cmd`, reading the terminals at the
    /// sorted `offsets` (from the period start) into `readings` (cleared first).
    fn run_period(
        &mut self,
        cmd: DriveCommand,
        period: f64,
        offsets: &[f64],
        readings: &mut Vec<TerminalReading>,
    ) -> PeriodResult;
    /// Mechanical state.
    fn mech_state(&self) -> MechState;
    /// The dynamic pitch hinge's state (at rest for every other wing).
    fn pitch_state(&self) -> PitchState;
    /// Energy ledger.
    fn ledger(&self) -> Ledger;
    /// Stored energy: mechanical plus magnetic (J).
    fn stored_energy(&self) -> f64;
    /// Attaches an external load to the shaft from now on (see [`crate::plant::wing::Load`]).
    fn set_load(&mut self, load: Load);
    /// Holds the shaft with a hand's compliant hold from now on, or frees it (`None`; see
    /// [`crate::plant::hold`]); on top of the load.
    fn set_hold(&mut self, hold: Option<Hold>);
}

/// The most RK4 sub-steps one PWM period is split into for stiffness
/// ([`PlantModel::stable_step`]); a scenario that needs more is refused before it runs
/// (`Scenario::check_consistency`), and a run whose state still grows past what the bound
/// predicted ends with [`crate::SimError::NonFinite`].
pub const MAX_SUBSTEPS_PER_PERIOD: usize = 20_000;

/// The physical pieces both fidelities share.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantModel {
    /// Output-shaft mechanics.
    pub mech: Mechanics,
    /// Motor constants.
    pub motor: MotorParams,
    /// Bridge parameters.
    pub bridge: BridgeParams,
    /// ADC divider reference (V), which sets where floating terminals sit.
    pub divider_reference_v: f64,
}

/// Averaged fidelity, see the module docs.
#[derive(Clone, Debug)]
pub struct AveragedPlant {
    m: PlantModel,
    s: MechState,
    p: PitchState,
    ledger: Ledger,
    step: f64,
    ideal: bool,
}

impl PlantModel {
    /// The longest stable RK4 step at `s` ([`Mechanics::stable_step`]), with the motor's
    /// electromagnetic damping `K_t K_e / R` (the drive's torque falls with speed) added.
    #[inline]
    #[must_use]
    pub fn stable_step(&self, s: MechState, near: bool) -> f64 {
        self.mech.stable_step(s, near, self.extra_damping())
    }

    /// The motor's electromagnetic damping `K_t K_e / R`, plus, with a gear mesh loss `ε`,
    /// the slope bound of its `tanh`, `ε K_t (V_s/R) / ω_c` (at the stall torque).
    #[inline]
    fn extra_damping(&self) -> f64 {
        let em = self.motor.kt * self.motor.ke / self.motor.resistance;
        let eps = self.mech.gear_mesh();
        if eps > 0.0 {
            em + eps * self.motor.kt * self.bridge.supply_v
                / self.motor.resistance
                / crate::plant::wing::COULOMB_SMOOTHING_RAD_S
        } else {
            em
        }
    }

    /// [`Self::stable_step`] with the dynamic pitch's mode at pitch state `p`
    /// ([`Mechanics::stable_step_pitched`]); equal to it for every other wing.
    #[inline]
    #[must_use]
    pub fn stable_step_pitched(&self, s: MechState, p: PitchState, near: bool) -> f64 {
        if self.mech.pitch_dynamics().is_some() {
            self.mech
                .stable_step_pitched(s, p, near, self.extra_damping())
        } else {
            self.stable_step(s, near)
        }
    }
}

impl AveragedPlant {
    /// A plant at state `s0`, with RK4 steps of at most `step` s; `ideal` selects the
    /// textbook average without the winding's L/R (see [`DriveCommand`] docs of the
    /// module).
    #[must_use]
    pub fn new(m: PlantModel, s0: MechState, step: f64, ideal: bool) -> AveragedPlant {
        AveragedPlant {
            m,
            s: s0,
            p: PitchState::default(),
            ledger: Ledger::default(),
            step,
            ideal,
        }
    }
}

/// Period averages of one drive/coast PWM period at a frozen speed `omega`:
/// `(mean current (A), supply energy (J), diode energy (J), copper energy (J))`; the copper
/// loss is what remains of the supply energy after the diodes and the electromechanical
/// conversion `K_e ω Q` (the winding's magnetic energy is zero at both period ends).
///
/// `ideal`: the textbook average `ī = |d|(sign(d)V_s − K_e ω)/R`, no supply return.
/// Otherwise the exact RL waveform of the period (current zero at the period start):
/// during `T_on = |d|T`, `i = I_ss(1 − e^{−t/τ})`, `I_ss = (σV_s − K_e ω)/R`; then the
/// diode clamp `i = i_∞ + (i_on − i_∞)e^{−t/τ}`, `i_∞ = (−σ_i(V_s+2V_f) − K_e ω)/R`, until
/// it reaches zero at `t_z = τ ln(1 − i_on/i_∞)` (capped at the period end). The charges
/// `Q_on = I_ss(T_on − τ(1 − e^{−T_on/τ}))` and
/// `Q_off = i_∞ t_z + (i_on − i_∞) τ (1 − e^{−t_z/τ})` give `ī = (Q_on + Q_off)/T`, the
/// supply energy `σV_s Q_on − V_s|Q_off|` and the diode loss `2V_f|Q_off|`.
///
/// [`DriveWave`] holds the ω-independent part (duty, ON time, `e^{−T_on/τ}`, one `exp` per
/// period) and returns the averages with their exact ω-derivatives (what
/// [`LinearAverage`] needs), so a period costs one `exp` and one `ln`.
#[derive(Clone, Copy, Debug)]
struct DriveWave {
    cmd: DriveCommand,
    period: f64,
    ideal: bool,
    sigma: f64,
    t_on: f64,
    tau: f64,
    e_on: f64,
}

impl DriveWave {
    #[inline]
    fn new(m: &PlantModel, cmd: DriveCommand, period: f64, ideal: bool) -> DriveWave {
        let tau = m.motor.inductance / m.motor.resistance;
        let (sigma, t_on, e_on) = match cmd {
            DriveCommand::Drive { duty } if duty != 0.0 => {
                let t_on = duty.abs().min(1.0) * period;
                let e_on = if ideal { 0.0 } else { (-t_on / tau).exp() };
                (duty.signum(), t_on, e_on)
            }
            _ => (0.0, 0.0, 0.0),
        };
        DriveWave {
            cmd,
            period,
            ideal,
            sigma,
            t_on,
            tau,
            e_on,
        }
    }

    /// `(mean current, supply, diode, copper)` at speed `omega` (see above) and their
    /// derivatives with respect to `omega`, in closed form (the only transcendental is the
    /// `ln` of the clamp time).
    #[inline]
    fn average_and_slope(&self, m: &PlantModel, omega: f64) -> ([f64; 4], [f64; 4]) {
        let ke = m.motor.ke;
        let ([i, supply, diode], [di, dsupply, ddiode]) = self.electrical(m, omega);
        let t = self.period;
        (
            [i, supply, diode, supply - diode - ke * omega * i * t],
            [
                di,
                dsupply,
                ddiode,
                dsupply - ddiode - ke * t * (i + omega * di),
            ],
        )
    }

    /// `([ī, supply, diode], [dī/dω, d supply/dω, d diode/dω])`.
    #[inline]
    fn electrical(&self, m: &PlantModel, omega: f64) -> ([f64; 3], [f64; 3]) {
        let (r, ke) = (m.motor.resistance, m.motor.ke);
        let vs = m.bridge.supply_v;
        let period = self.period;
        // Every current here is affine in ω with this slope.
        let k = -ke / r;
        match self.cmd {
            DriveCommand::Drive { duty } if duty != 0.0 => {
                let (sigma, t_on, tau, e_on) = (self.sigma, self.t_on, self.tau, self.e_on);
                let i_ss = (sigma * vs - ke * omega) / r;
                if self.ideal {
                    let q = i_ss * t_on;
                    let dq = k * t_on;
                    return (
                        [q / period, sigma * vs * q, 0.0],
                        [dq / period, sigma * vs * dq, 0.0],
                    );
                }
                let a_on = t_on - tau * (1.0 - e_on);
                let b_on = 1.0 - e_on;
                let (q_on, dq_on) = (i_ss * a_on, k * a_on);
                let (i_on, di_on) = (i_ss * b_on, k * b_on);
                let (mut q_off, mut dq_off) = (0.0, 0.0);
                if i_on != 0.0 {
                    let clamp = vs + 2.0 * m.bridge.diode_drop_v;
                    let i_inf = (-i_on.signum() * clamp - ke * omega) / r;
                    let inv_inf = 1.0 / i_inf;
                    let ratio = 1.0 - i_on * inv_inf;
                    if i_inf * i_on < 0.0 && ratio > 1.0 {
                        // d ratio/dω = −(i_on' i_∞ − i_on i_∞')/i_∞², i_on' = k b_on, i_∞' = k.
                        let dratio = -k * (b_on * i_inf - i_on) * inv_inf * inv_inf;
                        let t_full = tau * ratio.ln();
                        let (t_z, dt_z, e_z, de_z) = if t_full <= period - t_on {
                            // e^{−t_z/τ} = 1/ratio exactly.
                            let e_z = 1.0 / ratio;
                            (t_full, tau * dratio * e_z, e_z, -e_z * e_z * dratio)
                        } else {
                            let t_z = period - t_on;
                            (t_z, 0.0, (-t_z / tau).exp(), 0.0)
                        };
                        q_off = i_inf * t_z + (i_on - i_inf) * tau * (1.0 - e_z);
                        dq_off = k * t_z + i_inf * dt_z + (di_on - k) * tau * (1.0 - e_z)
                            - (i_on - i_inf) * tau * de_z;
                    }
                }
                let sq = if q_off < 0.0 { -1.0 } else { 1.0 };
                let vf2 = 2.0 * m.bridge.diode_drop_v;
                (
                    [
                        (q_on + q_off) / period,
                        sigma * vs * q_on - vs * q_off.abs(),
                        vf2 * q_off.abs(),
                    ],
                    [
                        (dq_on + dq_off) / period,
                        sigma * vs * dq_on - vs * sq * dq_off,
                        vf2 * sq * dq_off,
                    ],
                )
            }
            DriveCommand::Brake => ([-ke * omega / r, 0.0, 0.0], [k, 0.0, 0.0]),
            _ => ([0.0; 3], [0.0; 3]),
        }
    }
}

/// A period's averages, linearised in ω about the speed at the period start (they are
/// affine in ω up to the small dependence of the diode-clamp time on the back-EMF): the
/// tangent at the start speed, in closed form.
#[derive(Clone, Copy, Debug)]
struct LinearAverage {
    omega_ref: f64,
    current: f64,
    current_slope: f64,
    supply: f64,
    supply_slope: f64,
    diode: f64,
    diode_slope: f64,
    copper: f64,
    copper_slope: f64,
}

impl LinearAverage {
    fn new(m: &PlantModel, cmd: DriveCommand, omega: f64, period: f64, ideal: bool) -> Self {
        if matches!(cmd, DriveCommand::Coast) {
            return LinearAverage {
                omega_ref: omega,
                current: 0.0,
                current_slope: 0.0,
                supply: 0.0,
                supply_slope: 0.0,
                diode: 0.0,
                diode_slope: 0.0,
                copper: 0.0,
                copper_slope: 0.0,
            };
        }
        let wave = DriveWave::new(m, cmd, period, ideal);
        let ([i0, s0, q0, c0], [di, ds, dq, dc]) = wave.average_and_slope(m, omega);
        LinearAverage {
            omega_ref: omega,
            current: i0,
            current_slope: di,
            supply: s0,
            supply_slope: ds,
            diode: q0,
            diode_slope: dq,
            copper: c0,
            copper_slope: dc,
        }
    }

    #[inline]
    fn current(&self, omega: f64) -> f64 {
        self.current + self.current_slope * (omega - self.omega_ref)
    }
}

/// Cubic Hermite interpolant of `y` on `[0, h]` from the end values and slopes, built once
/// per step and evaluated at every sample instant of the step. The basis form
/// `y = (2u³−3u²+1) y₀ + (u³−2u²+u) h y₀' + (−2u³+3u²) y₁ + (u³−u²) h y₁'`, `u = t/h`,
/// collected in powers of `u` and evaluated by Horner:
///
/// ```text
/// y(u) = y₀ + u (c₁ + u (c₂ + u c₃)),   c₁ = h y₀',
/// c₂ = 3 (y₁ − y₀) − h (2 y₀' + y₁'),   c₃ = 2 (y₀ − y₁) + h (y₀' + y₁')
/// ```
///
/// (one multiply by `1/h` and three multiply–adds per sample instead of a division and
/// the four basis polynomials).
#[derive(Clone, Copy, Debug)]
struct Hermite {
    y0: f64,
    c1: f64,
    c2: f64,
    c3: f64,
    h: f64,
    inv_h: f64,
}

impl Hermite {
    #[inline]
    fn new(y0: f64, dy0: f64, y1: f64, dy1: f64, h: f64) -> Hermite {
        Hermite {
            y0,
            c1: h * dy0,
            c2: 3.0 * (y1 - y0) - h * (2.0 * dy0 + dy1),
            c3: 2.0 * (y0 - y1) + h * (dy0 + dy1),
            h,
            inv_h: 1.0 / h,
        }
    }

    /// `y` at `t` from the step start (clamped to `[0, h]`).
    #[inline]
    fn at(&self, t: f64) -> f64 {
        let u = t.clamp(0.0, self.h) * self.inv_h;
        self.y0 + u * (self.c1 + u * (self.c2 + u * self.c3))
    }
}

impl Plant for AveragedPlant {
    fn run_period(
        &mut self,
        cmd: DriveCommand,
        period: f64,
        offsets: &[f64],
        readings: &mut Vec<TerminalReading>,
    ) -> PeriodResult {
        readings.clear();
        let m = &self.m;
        let kt = m.motor.kt;
        // Substeps: one per window normally, ≤ 25 µs near the stop (stiff contact), and
        // within RK4's stability limit where a stiff stop, contact, friction or drag
        // needs it (never at the defaults).
        let near = m.mech.near_stop(self.s, 0.15);
        let h_max = if near {
            self.step.min(25e-6)
        } else {
            self.step
        };
        let h_max = h_max.min(m.stable_step_pitched(self.s, self.p, near));
        let avg = LinearAverage::new(m, cmd, self.s.omega, period, self.ideal);
        // The exact RL average delivers the period's charge where the switching waveform
        // does, in the ON window `[0, |d|T)` (the diode tail after it lasts ≤ L/R·ln 2):
        // there the current is `ī·T/T_on`, zero in the coast after it (module docs, "Where
        // in the period"). The ideal textbook average spreads it over the whole period.
        let t_on = match cmd {
            DriveCommand::Drive { duty } if !self.ideal && duty != 0.0 => {
                (duty.abs() * period).min(period)
            }
            _ => period,
        };
        let mut next_sample = 0;
        let mut charge = 0.0;
        let mut t0 = 0.0;
        for (len, on) in [(t_on, true), (period - t_on, false)] {
            if len <= 0.0 {
                continue;
            }
            // `ceil` is a libm call on baseline x86-64: skipped in the usual one-step case.
            let n = if h_max >= len {
                1
            } else {
                ((len / h_max).ceil().max(1.0) as usize).min(MAX_SUBSTEPS_PER_PERIOD)
            };
            let h = len / n as f64;
            let scale = if on { period / t_on } else { 0.0 };
            let cur = |w: f64| scale * avg.current(w);
            for _ in 0..n {
                let s0 = self.s;
                // φ'' at the step start comes with RK4's first stage.
                let a0 = m.mech.rk4_step_pitched(
                    &mut self.s,
                    &mut self.p,
                    &mut self.ledger.mech,
                    h,
                    |_, w| kt * cur(w),
                );
                // Per-period energies are affine in ω, so their integral over the step is
                // exact at the mean speed Δφ/h.
                let w_mean = (self.s.phi - s0.phi) / h - avg.omega_ref;
                let frac = scale * h / period;
                charge += frac * (avg.current + avg.current_slope * w_mean) * period;
                self.ledger.elec.supply += (avg.supply + avg.supply_slope * w_mean) * frac;
                self.ledger.elec.diode += (avg.diode + avg.diode_slope * w_mean) * frac;
                self.ledger.elec.copper += (avg.copper + avg.copper_slope * w_mean) * frac;
                if next_sample < offsets.len() {
                    let a1 = m.mech.accel_pitched(self.s, self.p, kt * cur(self.s.omega));
                    let omega_at = Hermite::new(s0.omega, a0, self.s.omega, a1, h);
                    while next_sample < offsets.len() && offsets[next_sample] < t0 + h + 1e-15 {
                        let off = offsets[next_sample];
                        let w = omega_at.at(off - t0);
                        let emf = m.motor.ke * w;
                        let top = match cmd.bridge_at(off, period) {
                            BridgeState::Coast => Topology::Float,
                            st => Topology::of(st, 1.0, emf, &m.bridge),
                        };
                        let (v1, v2) =
                            terminal_voltages(top, emf, &m.bridge, m.divider_reference_v);
                        readings.push(TerminalReading {
                            offset: off,
                            v1,
                            v2,
                            omega: w,
                        });
                        next_sample += 1;
                    }
                }
                t0 += h;
            }
        }
        let mean = charge / period;
        PeriodResult {
            mean_current: mean,
            end_current: mean,
        }
    }

    fn mech_state(&self) -> MechState {
        self.s
    }

    fn pitch_state(&self) -> PitchState {
        self.p
    }

    fn ledger(&self) -> Ledger {
        self.ledger
    }

    fn stored_energy(&self) -> f64 {
        self.m.mech.stored_energy_pitched(self.s, self.p)
    }

    fn set_load(&mut self, load: Load) {
        self.m.mech.load = load;
    }

    fn set_hold(&mut self, hold: Option<Hold>) {
        self.m.mech.hold = hold;
    }
}

/// Largest RK4 step of the switching plant while the bridge floats (zero current, no
/// motor torque: the wing's free dynamics, which the averaged plant integrates with one
/// 500 µs step per period). 250 µs moves the nominal amplitude by 2e-9 relative to 100 µs.
const H_FLOAT: f64 = 250e-6;

/// Switching fidelity, see the module docs.
#[derive(Clone, Debug)]
pub struct SwitchingPlant {
    m: PlantModel,
    s: MechState,
    p: PitchState,
    i: f64,
    ledger: Ledger,
    h_conduct: f64,
    h_float: f64,
}

impl SwitchingPlant {
    /// A plant at state `s0` with zero current; RK4 steps of at most `h_conduct` while
    /// current flows.
    #[must_use]
    pub fn new(m: PlantModel, s0: MechState, h_conduct: f64) -> SwitchingPlant {
        SwitchingPlant {
            m,
            s: s0,
            p: PitchState::default(),
            i: 0.0,
            ledger: Ledger::default(),
            h_conduct,
            h_float: H_FLOAT.max(h_conduct),
        }
    }

    /// Winding current (A).
    #[must_use]
    pub fn current(&self) -> f64 {
        self.i
    }

    /// Advances `dt` with the bridge in `state`; returns `∫ i dt`.
    fn advance(&mut self, state: BridgeState, dt: f64) -> f64 {
        let m = self.m;
        let (kt, ke) = (m.motor.kt, m.motor.ke);
        let near = m.mech.near_stop(self.s, 0.15);
        let mut left = dt;
        let mut charge = 0.0;
        let mut guard = 0u32;
        while left > 1e-13 && guard < 1_000_000 {
            guard += 1;
            let emf = ke * self.s.omega;
            let top = Topology::of(state, self.i, emf, &m.bridge);
            let h_base = if near {
                self.h_conduct.min(10e-6)
            } else {
                self.h_conduct
            };
            // RK4's stability limit where a stiff term needs it (never at the defaults).
            let h_stable = m
                .stable_step_pitched(self.s, self.p, near)
                .max(dt / MAX_SUBSTEPS_PER_PERIOD as f64);
            let h_lim = h_base.min(h_stable);
            if let Topology::Float = top {
                let h = left.min(if near {
                    h_lim
                } else {
                    self.h_float.min(h_stable)
                });
                m.mech.rk4_step_pitched(
                    &mut self.s,
                    &mut self.p,
                    &mut self.ledger.mech,
                    h,
                    |_, _| 0.0,
                );
                left -= h;
                continue;
            }
            let a0 = m.mech.accel_pitched(self.s, self.p, kt * self.i);
            let v = top.winding_voltage(emf, &m.bridge);
            let step = RlStep::new(&m.motor, v, self.i, emf, ke * a0);
            // Once the exponential transient has died out the current is smooth (the
            // back-EMF ramp only): allow steps up to 4× longer.
            let settled = matches!(top, Topology::Driven { .. })
                && step.transient().abs() < 1e-3 * step.steady().abs().max(1e-3);
            let mut h = left.min(if settled && !near {
                (4.0 * h_base).min(h_stable)
            } else {
                h_lim
            });
            let mut to_zero = false;
            if let Topology::DiodeClamp { .. } = top {
                if self.i != 0.0 {
                    if let Some(tz) = step.zero_crossing(h) {
                        h = tz;
                        to_zero = true;
                    }
                }
            }
            // The end current comes with the step's values (same exponential, squared).
            let mut i_end = step.steady() + step.transient();
            if h > 0.0 {
                let ((qi, qi2), cur) = step.step_values(h);
                i_end = cur[2];
                // RK4 evaluates the torque at exactly t = 0, h/2 and h.
                let tq = [kt * cur[0], kt * cur[1], kt * cur[2]];
                m.mech.rk4_step_pitched(
                    &mut self.s,
                    &mut self.p,
                    &mut self.ledger.mech,
                    h,
                    |t, _| {
                        if t == 0.0 {
                            tq[0]
                        } else if t == h {
                            tq[2]
                        } else {
                            tq[1]
                        }
                    },
                );
                charge += qi;
                self.ledger.elec.copper += m.motor.resistance * qi2;
                match top {
                    Topology::Driven { supply_sign, .. } => {
                        self.ledger.elec.supply += supply_sign * m.bridge.supply_v * qi;
                    }
                    Topology::DiodeClamp { sign } => {
                        let q_abs = sign * qi;
                        self.ledger.elec.supply -= m.bridge.supply_v * q_abs;
                        self.ledger.elec.diode += 2.0 * m.bridge.diode_drop_v * q_abs;
                    }
                    Topology::Float => {}
                }
            }
            self.i = if to_zero { 0.0 } else { i_end };
            left -= h;
        }
        charge
    }

    /// From `t0` to the period end the bridge floats (coast, zero current): larger RK4
    /// steps, with the samples read at Hermite-interpolated speeds instead of splitting
    /// the steps at every sample instant.
    fn float_to_end(
        &mut self,
        t0: f64,
        period: f64,
        offsets: &[f64],
        readings: &mut Vec<TerminalReading>,
    ) {
        let m = self.m;
        let clamp = m.bridge.supply_v + 2.0 * m.bridge.diode_drop_v;
        let mut t = t0;
        let mut k = 0;
        while t < period - 1e-13 {
            let near = m.mech.near_stop(self.s, 0.15);
            let h_max = if near { 10e-6 } else { self.h_float };
            let h_max = h_max.min(
                m.stable_step_pitched(self.s, self.p, near)
                    .max((period - t0) / MAX_SUBSTEPS_PER_PERIOD as f64),
            );
            let h = (period - t).min(h_max);
            let s0 = self.s;
            let a0 = m.mech.rk4_step_pitched(
                &mut self.s,
                &mut self.p,
                &mut self.ledger.mech,
                h,
                |_, _| 0.0,
            );
            let a1 = m.mech.accel_pitched(self.s, self.p, 0.0);
            let omega_at = Hermite::new(s0.omega, a0, self.s.omega, a1, h);
            while let Some(&o) = offsets.get(k) {
                let o = o.clamp(0.0, period);
                if o > t + h + 1e-15 {
                    break;
                }
                let w = omega_at.at(o - t);
                let emf = m.motor.ke * w;
                let (v1, v2) = terminal_voltages(
                    if emf.abs() > clamp {
                        Topology::DiodeClamp {
                            sign: -emf.signum(),
                        }
                    } else {
                        Topology::Float
                    },
                    emf,
                    &m.bridge,
                    m.divider_reference_v,
                );
                readings.push(TerminalReading {
                    offset: o,
                    v1,
                    v2,
                    omega: w,
                });
                k += 1;
            }
            t += h;
        }
        for &o in &offsets[k.min(offsets.len())..] {
            readings.push(self.read(BridgeState::Coast, o.clamp(0.0, period)));
        }
    }

    fn read(&self, state: BridgeState, offset: f64) -> TerminalReading {
        let emf = self.m.motor.ke * self.s.omega;
        let top = Topology::of(state, self.i, emf, &self.m.bridge);
        let (v1, v2) = terminal_voltages(top, emf, &self.m.bridge, self.m.divider_reference_v);
        TerminalReading {
            offset,
            v1,
            v2,
            omega: self.s.omega,
        }
    }
}

impl Plant for SwitchingPlant {
    fn run_period(
        &mut self,
        cmd: DriveCommand,
        period: f64,
        offsets: &[f64],
        readings: &mut Vec<TerminalReading>,
    ) -> PeriodResult {
        readings.clear();
        let edge = match cmd {
            DriveCommand::Drive { duty } => (duty.abs() * period).min(period),
            _ => period,
        };
        let mut t = 0.0;
        let mut charge = 0.0;
        let mut k = 0;
        let mut edge_done = !(edge > 0.0 && edge < period);
        // Walk the events in time order: samples, the ON→COAST edge, the period end.
        loop {
            // Floating for the rest of the period: one fast path for all its samples.
            if t >= edge
                && self.i == 0.0
                && matches!(cmd.bridge_at(t, period), BridgeState::Coast)
                && matches!(
                    Topology::of(
                        BridgeState::Coast,
                        0.0,
                        self.m.motor.ke * self.s.omega,
                        &self.m.bridge
                    ),
                    Topology::Float
                )
            {
                self.float_to_end(t, period, &offsets[k.min(offsets.len())..], readings);
                break;
            }
            let next_edge = if edge_done { period } else { edge };
            let (target, is_sample) = match offsets.get(k) {
                Some(&o) if o.clamp(0.0, period) <= next_edge => (o.clamp(0.0, period), true),
                _ => (next_edge, false),
            };
            if target > t {
                charge += self.advance(cmd.bridge_at(t, period), target - t);
                t = target;
            }
            if is_sample {
                readings.push(self.read(cmd.bridge_at(target, period), target));
                k += 1;
            } else if !edge_done {
                edge_done = true;
            } else {
                break;
            }
        }
        PeriodResult {
            mean_current: charge / period,
            end_current: self.i,
        }
    }

    fn mech_state(&self) -> MechState {
        self.s
    }

    fn pitch_state(&self) -> PitchState {
        self.p
    }

    fn ledger(&self) -> Ledger {
        self.ledger
    }

    fn stored_energy(&self) -> f64 {
        self.m.mech.stored_energy_pitched(self.s, self.p)
            + 0.5 * self.m.motor.inductance * self.i * self.i
    }

    fn set_load(&mut self, load: Load) {
        self.m.mech.load = load;
    }

    fn set_hold(&mut self, hold: Option<Hold>) {
        self.m.mech.hold = hold;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> PlantModel {
        PlantModel {
            mech: Mechanics {
                // Huge inertia: the speed stays constant over a period.
                inertia: 1.0,
                stiffness: 0.0,
                drag: 0.0,
                viscous: 0.0,
                coulomb: 0.0,
                stop_angle: 10.0,
                stop_stiffness: 0.0,
                stop_damping: 0.0,
                load: crate::plant::wing::Load::Free,
                aero: Default::default(),
                hold: None,
            },
            motor: MotorParams {
                resistance: 9.0,
                inductance: 200e-6,
                ke: 0.0157,
                kt: 0.0157,
                gear_ratio: 26.0,
            },
            bridge: BridgeParams {
                supply_v: 15.0,
                diode_drop_v: 0.8,
                float_diode_drop_v: 0.4,
            },
            divider_reference_v: 0.3,
        }
    }

    // At constant speed, the switching plant's period-mean current equals the averaged
    // plant's closed-form RL average (both derived from the same circuit, one by events,
    // one analytically), and the `ideal` average is ≈ 5 % higher at duty 0.7.
    #[test]
    fn period_mean_current_matches_closed_form() {
        let m = model();
        let s0 = MechState {
            phi: 0.0,
            omega: 100.0,
        };
        let cmd = DriveCommand::Drive { duty: 0.7 };
        let mut sw = SwitchingPlant::new(m, s0, 5e-6);
        let mut av = AveragedPlant::new(m, s0, 500e-6, false);
        let mut id = AveragedPlant::new(m, s0, 500e-6, true);
        let mut r = Vec::new();
        let a = sw.run_period(cmd, 500e-6, &[], &mut r).mean_current;
        let b = av.run_period(cmd, 500e-6, &[], &mut r).mean_current;
        let c = id.run_period(cmd, 500e-6, &[], &mut r).mean_current;
        assert!((a / b - 1.0).abs() < 1e-6, "{a} vs {b}");
        assert!(c / b > 1.04 && c / b < 1.06, "{c} vs {b}");
        // Supply energy agrees too (drive plus the diode-clamp return).
        let (ea, eb) = (sw.ledger().elec.supply, av.ledger().elec.supply);
        assert!((ea / eb - 1.0).abs() < 1e-5, "{ea} vs {eb}");
        assert!(sw.current() == 0.0, "current decayed to zero in coast");
    }

    // The closed-form ω-derivatives of the period averages equal central differences of the
    // averages themselves, in drive (forward, reverse, clamp capped at the period end),
    // ideal drive and brake.
    #[test]
    fn period_average_slopes_are_derivatives() {
        let m = model();
        for (duty, ideal) in [(0.7, false), (-0.4, false), (0.999, false), (0.5, true)] {
            for cmd in [DriveCommand::Drive { duty }, DriveCommand::Brake] {
                let w = DriveWave::new(&m, cmd, 500e-6, ideal);
                for omega in [-300.0, -20.0, 0.0, 35.0, 250.0] {
                    let (_, d) = w.average_and_slope(&m, omega);
                    let h = 1e-3;
                    let (p, _) = w.average_and_slope(&m, omega + h);
                    let (q, _) = w.average_and_slope(&m, omega - h);
                    for j in 0..4 {
                        let fd = (p[j] - q[j]) / (2.0 * h);
                        let scale = fd.abs().max(1e-9);
                        assert!(
                            (d[j] - fd).abs() < 1e-6 * scale,
                            "{cmd:?} ω {omega} term {j}: {} vs {fd}",
                            d[j]
                        );
                    }
                }
            }
        }
    }

    // The Horner-form Hermite interpolant reproduces a cubic (end values and slopes of
    // y = 1 + 2t − 3t² + 5t³ on [0, h]) and its ends.
    #[test]
    fn hermite_reproduces_a_cubic() {
        let y = |t: f64| 1.0 + 2.0 * t - 3.0 * t * t + 5.0 * t * t * t;
        let dy = |t: f64| 2.0 - 6.0 * t + 15.0 * t * t;
        let h = 0.7;
        let p = Hermite::new(y(0.0), dy(0.0), y(h), dy(h), h);
        for k in 0..=20 {
            let t = h * f64::from(k) / 20.0;
            assert!(
                (p.at(t) - y(t)).abs() < 1e-13,
                "{t}: {} vs {}",
                p.at(t),
                y(t)
            );
        }
        assert_eq!(p.at(-1.0), y(0.0));
        assert!((p.at(2.0) - y(h)).abs() < 1e-13);
    }

    // Coast after drive: samples in the diode clamp read the clamp, later ones float at
    // the back-EMF (differential exact). Brake gives the braking current −K_e ω/R.
    #[test]
    fn terminals_through_a_period_and_brake() {
        let m = model();
        let s0 = MechState {
            phi: 0.0,
            omega: 100.0,
        };
        let mut sw = SwitchingPlant::new(m, s0, 5e-6);
        let mut r = Vec::new();
        let offs = [100e-6, 352e-6, 430e-6];
        sw.run_period(DriveCommand::Drive { duty: 0.7 }, 500e-6, &offs, &mut r);
        assert_eq!(r.len(), 3);
        assert_eq!((r[0].v1, r[0].v2), (15.0, 0.0));
        assert!((r[1].v1 + 0.8).abs() < 1e-12 && (r[1].v2 - 15.8).abs() < 1e-12);
        assert!((r[2].v1 - r[2].v2 - 0.0157 * r[2].omega).abs() < 1e-9);
        let mut br = SwitchingPlant::new(m, s0, 5e-6);
        let res = br.run_period(DriveCommand::Brake, 500e-6, &[], &mut r);
        let expect = -0.0157 * 100.0 / 9.0;
        assert!(
            (res.end_current / expect - 1.0).abs() < 1e-3,
            "{}",
            res.end_current
        );
        assert!(br.mech_state().omega < 100.0);
    }
}
