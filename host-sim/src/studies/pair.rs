//! Paper Fig. 5: two full wings — each with its own motor, bridge, ADC and dsa-core
//! `Controller`, as on the robot — coupled by the crossed strings of [`crate::plant::coupling`].
//!
//! Both wings advance one PWM period at a time. Before each period, each wing's shaft
//! gets the strings' torque as a [`Load::Strings`] with the other wing's angle frozen at
//! its predicted mid-period value `φ + φ' T/2` (the midpoint rule: second order in T, the
//! coupling torque is smooth), so the pair is a co-simulation of two unchanged single-wing
//! loops. Without strings (`coupling.strings = "none"`) the wings run side by side,
//! uncoupled.
//!
//! The wings differ only in what the experiment varies: the left wing's total inertia is
//! `coupling.inertia_ratio` × the right's (the right keeps the scenario's), the right
//! wing's synchronous-drive phase is shifted by `coupling.phase_offset_deg`, and its ADC
//! noise seed is the scenario's + 1.
//!
//! The controller side is a [`PairController`]: the host-sim default is two dsa-core
//! `Controller`s ([`Wings`]), ticked one after the other; the firmware in QEMU
//! (`tools/pil-host`, `dsa-pil pil-pair`) is one, ticking both wings of the board in one
//! exchange, and [`simulate_pair_with_controller`] runs the same loop around it.
//!
//! Scenario `scenarios/fig5_coupled_wings.toml`; tests `tests/fig5_coupled_wings.rs` and
//! `tests/mcap_pair_readback.rs`; figure `dsa_wing.figures.fig5ef`.

use std::time::Instant;

use dsa_core::controller::{Controller, Mode, TickInput, TickOutput};
use dsa_core::estimator::TerminalSample;
use serde::Serialize;

use crate::config::params::{WingModel, KEY};
use crate::config::scenario::{Fidelity, Scenario};
use crate::error::SimError;
use crate::plant::coupling::{CrossedStrings, Side};
use crate::plant::wing::Load;
use crate::plant::Plant;
use crate::sim::{Run, RunOptions, ScenarioLoop, Summary, TickController};

/// What a two-wing run produced.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct PairSummary {
    /// Whether the strings were attached.
    pub coupled: bool,
    /// Left wing (wing 1).
    pub left: Summary,
    /// Right wing (wing 2).
    pub right: Summary,
    /// Phase of φ2 relative to φ1 over the analysis window (°, in (−180, 180]), from the
    /// fundamental Fourier coefficients at the left wing's frequency: 180 is the paper's
    /// symmetric flapping φ1 = −φ2.
    pub phase_difference_deg: f64,
    /// The same over the 0.2 s before the mode switch (NaN without a switch).
    pub phase_difference_before_switch_deg: f64,
    /// Phase of φ2 relative to φ1 over the second half of the analysis window minus that
    /// over the first half (°, wrapped to (−180, 180]), both at the left wing's frequency:
    /// ≈ 0 when the wings are phase-locked, `360 Δf T_window/2` when they run at
    /// frequencies `Δf` apart.
    pub phase_drift_deg: f64,
    /// RMS of `(φ1 + φ2)/2` over the window relative to the RMS of `(φ1 − φ2)/2`: 0 for
    /// perfectly symmetric flapping.
    pub asymmetry: f64,
    /// Largest string stretch over the window (mm).
    pub max_stretch_mm: f64,
}

/// A finished two-wing run.
#[derive(Clone, Debug, PartialEq)]
pub struct PairRun {
    /// The base scenario.
    pub scenario: Scenario,
    /// Left wing (its own scenario: the base with the left inertia).
    pub left: Run,
    /// Right wing.
    pub right: Run,
    /// String stretches `[Δs_1, Δs_2]` at each period end (m; empty unless recorded).
    pub stretch_m: Vec<[f64; 2]>,
    /// String torques on `(left, right)` at each period end (N·m; empty unless recorded).
    pub string_torque_n_m: Vec<[f64; 2]>,
    /// Summary.
    pub summary: PairSummary,
}

/// The two wings' scenarios `(left, right)` of a base scenario.
///
/// Errors: the scenario's own errors, an obstacle, an inertia ratio that leaves the left
/// wing no positive wing inertia, or an inertia ratio other than 1 on a wing that is not
/// the lumped one (the ratio is set through `wing.inertia_g_mm2`; refused naming
/// `coupling.inertia_ratio` and `wing.model`).
pub fn wing_scenarios(s: &Scenario) -> Result<(Scenario, Scenario), SimError> {
    s.check_consistency()?;
    if s.obstacle_event().is_some() {
        return Err(SimError::invalid(
            KEY.obstacle.mode,
            "\"rigid\"",
            "must be \"none\" in a two-wing run (the strings are the shaft load)",
        ));
    }
    let p = s.params();
    let ratio = p.coupling.inertia_ratio;
    if ratio != 1.0 && p.wing.model != WingModel::Lumped {
        // The ratio is set through wing.inertia_g_mm2, which only the lumped wing reads.
        return Err(SimError::invalid(
            KEY.coupling.inertia_ratio,
            ratio,
            format!(
                "must be 1 with {} = \"{}\" (the ratio sets the lumped wing's \
                 wing.inertia_g_mm2; the blade-element wing's inertia is its geometry)",
                KEY.wing.model,
                p.wing.model.name()
            ),
        ));
    }
    let keep3 = (1.0 - p.wing.cut_fraction).powi(3);
    let motor = p.motor.inertia_g_mm2;
    let i2 = p.wing.inertia_g_mm2 * keep3 + motor;
    let wing1 = (ratio * i2 - motor) / keep3;
    let mut left = s.clone();
    left.edit(|p| p.wing.inertia_g_mm2 = wing1).map_err(|_| {
        SimError::invalid(
            KEY.coupling.inertia_ratio,
            ratio,
            format!(
                "must leave the left wing a positive wing inertia: > {:.4} (motor {motor} g·mm² over total {i2:.1})",
                motor / i2
            ),
        )
    })?;
    let mut right = s.clone();
    right.edit(|q| q.sync.phase_deg = p.sync.phase_deg + p.coupling.phase_offset_deg)?;
    right.edit(|q| q.sim.seed = p.sim.seed.saturating_add(1))?;
    Ok((left, right))
}

/// Phase of `b` relative to `a` (°) from their Fourier coefficients at `f_hz`.
pub(crate) fn phase_of(t: &[f64], a: &[f64], b: &[f64], f_hz: f64) -> f64 {
    let w = std::f64::consts::TAU * f_hz;
    let (ma, mb) = (mean(a), mean(b));
    let (mut ar, mut ai, mut br, mut bi) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..t.len() {
        let (c, s) = ((w * t[i]).cos(), (w * t[i]).sin());
        ar += (a[i] - ma) * c;
        ai -= (a[i] - ma) * s;
        br += (b[i] - mb) * c;
        bi -= (b[i] - mb) * s;
    }
    // arg(B / A)
    let d = (bi * ar - br * ai).atan2(br * ar + bi * ai).to_degrees();
    if d <= -180.0 {
        d + 360.0
    } else {
        d
    }
}

/// An angle in degrees wrapped to (−180, 180].
fn wrap_deg(d: f64) -> f64 {
    let w = d.rem_euclid(360.0);
    if w > 180.0 {
        w - 360.0
    } else {
        w
    }
}

fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len().max(1) as f64
}

/// The controller side of a two-wing run: both wings' controllers, ticked together at
/// the end of each period (a two-wing board answers both in one exchange).
///
/// Per period and wing the loop calls [`set_mode`](Self::set_mode) for the schedule's
/// mode changes (and once per wing before the first period, the wing's `sim.mode`) and
/// [`on_adc_sample`](Self::on_adc_sample) for every free-running sample, in the order
/// the single-wing loop calls them ([`TickController`]), then [`tick`](Self::tick) once
/// with both wings' synchronised samples and supply; the outputs drive each wing's next
/// period.
pub trait PairController {
    /// Why a tick failed (a lost link, a reply out of step).
    type Error: std::fmt::Display;

    /// Switches one wing's controller mode.
    fn set_mode(&mut self, side: Side, mode: Mode);

    /// Feeds one free-running ADC sample to one wing (the paper's estimator).
    fn on_adc_sample(&mut self, side: Side, sample: TerminalSample);

    /// One wing's output in force before the next tick (before the first: its initial
    /// state).
    fn last_output(&self, side: Side) -> TickOutput;

    /// One control period of both wings, at its end: `[left, right]` outputs.
    fn tick(
        &mut self,
        left: &TickInput<'_>,
        right: &TickInput<'_>,
    ) -> Result<[TickOutput; 2], Self::Error>;
}

/// Two independent single-wing controllers, `[left, right]`: host-sim's pair (two
/// dsa-core `Controller`s, [`simulate_pair`]), ticked left then right.
#[derive(Clone, Debug)]
pub struct Wings<C>(pub [C; 2]);

fn index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

impl<C: TickController> PairController for Wings<C> {
    type Error = C::Error;

    fn set_mode(&mut self, side: Side, mode: Mode) {
        self.0[index(side)].set_mode(mode);
    }

    fn on_adc_sample(&mut self, side: Side, sample: TerminalSample) {
        self.0[index(side)].on_adc_sample(sample);
    }

    fn last_output(&self, side: Side) -> TickOutput {
        self.0[index(side)].last_output()
    }

    fn tick(
        &mut self,
        left: &TickInput<'_>,
        right: &TickInput<'_>,
    ) -> Result<[TickOutput; 2], C::Error> {
        let [l, r] = &mut self.0;
        Ok([l.tick(left)?, r.tick(right)?])
    }
}

/// A call of a wing's loop for the pair controller.
#[derive(Clone, Copy, Debug)]
enum Relayed {
    Mode(Mode),
    Sample(TerminalSample),
}

/// A wing's controller inside its [`ScenarioLoop`] when a [`PairController`] decides:
/// keeps the output in force and queues the loop's calls, in order, for the pair loop to
/// hand on before the common tick.
#[derive(Debug)]
struct Relay {
    last: TickOutput,
    calls: Vec<Relayed>,
}

impl TickController for Relay {
    type Error = &'static str;

    fn set_mode(&mut self, mode: Mode) {
        self.calls.push(Relayed::Mode(mode));
    }

    fn on_adc_sample(&mut self, sample: TerminalSample) {
        self.calls.push(Relayed::Sample(sample));
    }

    fn last_output(&self) -> TickOutput {
        self.last
    }

    /// A pair's wing never ticks alone: the pair loop ticks both through the pair
    /// controller.
    fn tick(&mut self, _: &TickInput<'_>) -> Result<TickOutput, &'static str> {
        Err("a wing of a pair ticks through its pair controller")
    }
}

/// Hands the calls `relay` queued to `ctl` for `side`, in order.
fn relay<C: PairController>(relay: &mut Relay, side: Side, ctl: &mut C) {
    for c in relay.calls.drain(..) {
        match c {
            Relayed::Mode(m) => ctl.set_mode(side, m),
            Relayed::Sample(x) => ctl.on_adc_sample(side, x),
        }
    }
}

/// Runs a two-wing scenario around host-sim's own controllers: one dsa-core `Controller`
/// per wing, each with its wing's configuration ([`wing_scenarios`]).
pub fn simulate_pair(s: &Scenario, opts: &RunOptions<'_>) -> Result<PairRun, SimError> {
    let (ls, rs) = wing_scenarios(s)?;
    let mut ctl = Wings([
        Controller::new(ls.controller_config()?),
        Controller::new(rs.controller_config()?),
    ]);
    run_with(s, &ls, &rs, &mut ctl, opts)
}

/// Runs a two-wing scenario's plants, strings, ADCs and events around `ctl` instead of
/// host-sim's two `Controller`s: everything else is what [`simulate_pair`] does, step for
/// step, so a pair controller that computes what two `Controller`s compute gives the same
/// run bit for bit. `ctl` must hold each wing's configuration
/// (`Scenario::controller_config` of [`wing_scenarios`]' left and right); the loop sets
/// the modes. A failed tick ends the run with [`SimError::Controller`] naming the period.
pub fn simulate_pair_with_controller<C: PairController>(
    s: &Scenario,
    ctl: &mut C,
    opts: &RunOptions<'_>,
) -> Result<PairRun, SimError> {
    let (ls, rs) = wing_scenarios(s)?;
    run_with(s, &ls, &rs, ctl, opts)
}

fn run_with<C: PairController>(
    s: &Scenario,
    ls: &Scenario,
    rs: &Scenario,
    ctl: &mut C,
    opts: &RunOptions<'_>,
) -> Result<PairRun, SimError> {
    match s.fidelity() {
        Fidelity::Averaged => run_pair(
            s,
            ls,
            rs,
            ls.averaged_plant(),
            rs.averaged_plant(),
            ctl,
            opts,
        ),
        Fidelity::Switching => run_pair(
            s,
            ls,
            rs,
            ls.switching_plant(),
            rs.switching_plant(),
            ctl,
            opts,
        ),
    }
}

/// One wing's loop around a [`Relay`] of `ctl`'s `side`, its mode set as the single-wing
/// loop sets it (before the loop reads the first output).
fn wing_loop<P: Plant, C: PairController>(
    s: &Scenario,
    plant: P,
    side: Side,
    ctl: &mut C,
    record: bool,
) -> Result<ScenarioLoop<P, Relay>, SimError> {
    ctl.set_mode(side, s.mode());
    let relay = Relay {
        last: ctl.last_output(side),
        calls: Vec::with_capacity(16),
    };
    let mut w = ScenarioLoop::with_controller(s, plant, relay, record)?;
    // The loop's own `set_mode(sim.mode)`, already handed on above.
    w.controller_mut().calls.clear();
    Ok(w)
}

fn run_pair<P: Plant, C: PairController>(
    s: &Scenario,
    ls: &Scenario,
    rs: &Scenario,
    lp: P,
    rp: P,
    ctl: &mut C,
    opts: &RunOptions<'_>,
) -> Result<PairRun, SimError> {
    let strings: Option<CrossedStrings> = s.strings();
    let mut l = wing_loop(ls, lp, Side::Left, ctl, opts.record)?;
    let mut r = wing_loop(rs, rp, Side::Right, ctl, opts.record)?;
    let n = l.n_periods;
    let period = s.period_s();
    let (mut t, mut p1, mut p2) = (Vec::new(), Vec::new(), Vec::new());
    let (mut stretch, mut torque) = (Vec::new(), Vec::new());
    let started = Instant::now();
    let progress_every = (n / 100).max(1);
    for k in 0..n {
        if let Some(c) = strings {
            let (a, b) = (l.mech_state(), r.mech_state());
            let (a_mid, b_mid) = (
                a.phi + 0.5 * period * a.omega,
                b.phi + 0.5 * period * b.omega,
            );
            l.set_load(Load::Strings {
                strings: c,
                side: Side::Left,
                other_phi: b_mid,
                other_omega: b.omega,
            });
            r.set_load(Load::Strings {
                strings: c,
                side: Side::Right,
                other_phi: a_mid,
                other_omega: a.omega,
            });
        }
        // Each wing's period up to its tick (the wings' periods are independent given
        // the loads set above), then both ticks, then the rest of both periods.
        let (pl, pr) = (l.begin_period(k), r.begin_period(k));
        relay(l.controller_mut(), Side::Left, ctl);
        relay(r.controller_mut(), Side::Right, ctl);
        let [ol, or] =
            ctl.tick(&l.tick_input(), &r.tick_input())
                .map_err(|e| SimError::Controller {
                    period: k,
                    message: e.to_string(),
                })?;
        l.controller_mut().last = ol;
        r.controller_mut().last = or;
        l.end_period(pl, &ol);
        r.end_period(pr, &or);
        let (a, b) = (l.mech_state().phi, r.mech_state().phi);
        t.push((k + 1) as f64 * period);
        p1.push(a);
        p2.push(b);
        if opts.record {
            if let Some(c) = strings {
                stretch.push(c.stretches(a, b));
                let (ta, tb) = c.torques(a, b);
                torque.push([ta, tb]);
            } else {
                stretch.push([f64::NAN; 2]);
                torque.push([0.0; 2]);
            }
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
    let win = ((s.sim().analysis_window / period).round() as usize).min(t.len());
    let w0 = t.len() - win;
    let f = left
        .summary
        .frequency_hz
        .or(right.summary.frequency_hz)
        .unwrap_or(f64::NAN);
    let phase = if f.is_finite() {
        phase_of(&t[w0..], &p1[w0..], &p2[w0..], f)
    } else {
        f64::NAN
    };
    let drift = if f.is_finite() && win >= 20 {
        let h = w0 + win / 2;
        let first = phase_of(&t[w0..h], &p1[w0..h], &p2[w0..h], f);
        let second = phase_of(&t[h..], &p1[h..], &p2[h..], f);
        wrap_deg(second - first)
    } else {
        f64::NAN
    };
    let before = match s.mode_switch() {
        Some((ts, _)) => {
            let k1 = ((ts / period).round() as usize).min(t.len());
            let k0 = k1.saturating_sub((0.2 / period).round() as usize);
            let f_sync = s.sync().frequency;
            if k1 > k0 + 10 && f_sync > 0.0 {
                phase_of(&t[k0..k1], &p1[k0..k1], &p2[k0..k1], f_sync)
            } else {
                f64::NAN
            }
        }
        None => f64::NAN,
    };
    let rms = |g: &dyn Fn(usize) -> f64| {
        ((w0..t.len()).map(|i| g(i).powi(2)).sum::<f64>() / win.max(1) as f64).sqrt()
    };
    let common = rms(&|i| 0.5 * (p1[i] + p2[i]));
    let diff = rms(&|i| 0.5 * (p1[i] - p2[i]));
    let max_stretch = strings.map_or(0.0, |c| {
        (w0..t.len())
            .map(|i| {
                let [a, b] = c.stretches(p1[i], p2[i]);
                a.max(b).max(0.0)
            })
            .fold(0.0, f64::max)
            * 1e3
    });
    let summary = PairSummary {
        coupled: strings.is_some(),
        left: left.summary.clone(),
        right: right.summary.clone(),
        phase_difference_deg: phase,
        phase_difference_before_switch_deg: before,
        phase_drift_deg: drift,
        asymmetry: if diff > 0.0 { common / diff } else { f64::NAN },
        max_stretch_mm: max_stretch,
    };
    Ok(PairRun {
        scenario: s.clone(),
        left,
        right,
        stretch_m: stretch,
        string_torque_n_m: torque,
        summary,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::params::SwitchMode;
    use crate::sim::simulate_with_controller;

    /// A scenario of 200 periods, sync drive switched to async at 0.05 s (the lumped wing).
    fn switching() -> Scenario {
        let mut s = Scenario::defaults();
        s.edit(|p| {
            p.wing.model = WingModel::Lumped;
            p.sim.duration_s = 0.1;
            p.sim.analysis_window_s = 0.05;
            p.sim.mode = Mode::Sync;
            p.sim.switch_mode = SwitchMode::Async;
            p.sim.switch_time_s = 0.05;
        })
        .unwrap();
        s
    }

    /// Counts ticks and notes each `set_mode` with the number of ticks before it.
    struct Log<C> {
        inner: C,
        ticks: [u64; 2],
        modes: Vec<(Side, u64, Mode)>,
        fail_at: Option<u64>,
    }

    impl<C: PairController> PairController for Log<C> {
        type Error = String;
        fn set_mode(&mut self, side: Side, mode: Mode) {
            self.modes.push((side, self.ticks[index(side)], mode));
            self.inner.set_mode(side, mode);
        }
        fn on_adc_sample(&mut self, side: Side, sample: TerminalSample) {
            self.inner.on_adc_sample(side, sample);
        }
        fn last_output(&self, side: Side) -> TickOutput {
            self.inner.last_output(side)
        }
        fn tick(
            &mut self,
            left: &TickInput<'_>,
            right: &TickInput<'_>,
        ) -> Result<[TickOutput; 2], String> {
            if self.fail_at == Some(self.ticks[0]) {
                return Err("link lost".into());
            }
            self.ticks[0] += 1;
            self.ticks[1] += 1;
            self.inner.tick(left, right).map_err(|e| e.to_string())
        }
    }

    /// A single-wing controller noting each `set_mode` with the ticks before it.
    struct SingleLog {
        inner: Controller,
        ticks: u64,
        modes: Vec<(u64, Mode)>,
    }

    impl TickController for SingleLog {
        type Error = std::convert::Infallible;
        fn set_mode(&mut self, mode: Mode) {
            self.modes.push((self.ticks, mode));
            TickController::set_mode(&mut self.inner, mode);
        }
        fn on_adc_sample(&mut self, sample: TerminalSample) {
            TickController::on_adc_sample(&mut self.inner, sample);
        }
        fn last_output(&self) -> TickOutput {
            *self.inner.last_output()
        }
        fn tick(&mut self, input: &TickInput<'_>) -> Result<TickOutput, Self::Error> {
            self.ticks += 1;
            TickController::tick(&mut self.inner, input)
        }
    }

    fn wings(s: &Scenario) -> Wings<Controller> {
        let (ls, rs) = wing_scenarios(s).unwrap();
        Wings([
            Controller::new(ls.controller_config().unwrap()),
            Controller::new(rs.controller_config().unwrap()),
        ])
    }

    // An inertia ratio other than 1 is set through wing.inertia_g_mm2: refused on the
    // default robot's blade-element wing (naming both keys), accepted on the lumped wing,
    // whose left wing then carries ratio × the right's total inertia (1.2 × 1141 g·mm²).
    #[test]
    fn an_inertia_ratio_needs_the_lumped_wing() {
        let mut s = Scenario::defaults();
        s.edit(|p| p.coupling.inertia_ratio = 1.2).unwrap();
        let e = wing_scenarios(&s).unwrap_err().to_string();
        assert!(
            e.contains(KEY.coupling.inertia_ratio) && e.contains(KEY.wing.model),
            "{e}"
        );
        s.edit(|p| p.coupling.inertia_ratio = 1.0).unwrap();
        assert!(wing_scenarios(&s).is_ok());
        s.edit(|p| {
            p.coupling.inertia_ratio = 1.2;
            p.wing.model = WingModel::Lumped;
        })
        .unwrap();
        let (l, r) = wing_scenarios(&s).unwrap();
        let ratio = l.mechanics().inertia / r.mechanics().inertia;
        assert!((ratio - 1.2).abs() < 1e-12, "{ratio}");
    }

    #[test]
    fn modes_reach_the_pair_controller_where_the_single_loop_sets_them() {
        // The reference is the single-wing loop of the left wing's scenario: the tick
        // count before each set_mode there must be the pair's, for both wings.
        let s = switching();
        let (ls, _) = wing_scenarios(&s).unwrap();
        let mut single = SingleLog {
            inner: Controller::new(ls.controller_config().unwrap()),
            ticks: 0,
            modes: Vec::new(),
        };
        simulate_with_controller(&ls, &mut single, &RunOptions::default()).unwrap();
        // Sync before the first tick, async after 0.05 s = 100 periods at 2 kHz.
        assert_eq!(single.modes, vec![(0, Mode::Sync), (100, Mode::Async)]);

        let mut log = Log {
            inner: wings(&s),
            ticks: [0; 2],
            modes: Vec::new(),
            fail_at: None,
        };
        let run = simulate_pair_with_controller(&s, &mut log, &RunOptions::default()).unwrap();
        for side in [Side::Left, Side::Right] {
            let got: Vec<(u64, Mode)> = log
                .modes
                .iter()
                .filter(|m| m.0 == side)
                .map(|m| (m.1, m.2))
                .collect();
            assert_eq!(got, single.modes, "{side:?}");
        }
        // And the run is host-sim's pair run, bit for bit.
        let own = simulate_pair(&s, &RunOptions::default()).unwrap();
        assert_eq!(run.left.trace, own.left.trace);
        assert_eq!(run.right.trace, own.right.trace);
    }

    #[test]
    fn a_failed_tick_ends_the_run_naming_its_period() {
        let s = switching();
        let mut log = Log {
            inner: wings(&s),
            ticks: [0; 2],
            modes: Vec::new(),
            fail_at: Some(37),
        };
        match simulate_pair_with_controller(&s, &mut log, &RunOptions::default()) {
            Err(SimError::Controller { period, message }) => {
                assert_eq!((period, message.as_str()), (37, "link lost"));
            }
            other => panic!("expected a controller error, got {:?}", other.map(|_| ())),
        }
    }
}
