//! `dsa-pil`: host side of the firmware's processor-in-the-loop run and of its recorded
//! stimulus.
//!
//! ```text
//! dsa-pil record --out STIMULUS [SCENARIO] [--set key=value]... [--fidelity F] [--duration-s T]
//!                [--seed N] [--rl-compensation on|off]
//! dsa-pil pil --kernel QEMU_ELF --dir RUN_DIR [--qemu qemu-system-arm] [--csv FILE]
//!             [SCENARIO] [--set key=value]... [--fidelity F] [--duration-s T] [--seed N]
//!             [--rl-compensation on|off]
//! dsa-pil pil-pair --kernel QEMU_ELF --dir RUN_DIR [--qemu qemu-system-arm]
//!             [SCENARIO] [--set key=value]... [--fidelity F] [--duration-s T] [--seed N]
//! ```
//!
//! The scenario options are `dsa-sim`'s own (`dsa_sim::cli::ScenarioArgs`), plus
//! `--rl-compensation on|off`, which overrides the mapper's RL on-time compensation of the
//! scenario's controller (`Scenario::controller_config()`); `on` takes the scenario's
//! `motor.resistance_ohm`, `motor.inductance_uh`, `calibration.ke_v_s_per_rad` and
//! `bridge.diode_drop_v`. Without the flag the scenario's own configuration is used as it
//! is (host-sim's `mapper.rl_compensation` key, once it exists). With an override the
//! reference is host-sim's closed loop (`dsa_sim::simulate_with_controller`) around
//! dsa-core's `Controller` with that configuration, otherwise `dsa_sim::simulate` itself.
//!
//! `record` runs host-sim's closed loop of a scenario (the built-in default robot, the
//! blade-element wing, when none is given; `firmware/ci.sh` and `firmware/pil.sh` name
//! `scenarios/nominal.toml`, the lumped wing their checks were set up with) and
//! writes, per period, exactly what it fed to its `Controller` — the synchronised terminal
//! samples (`f32` volts from its ADC model) and the supply — as the QEMU replay's stimulus
//! (`dsa_firmware::stimulus`). The loop is host-sim's own
//! (`dsa_sim::simulate_with_controller`) around dsa-core's `Controller` wrapped in a
//! [`recorder::Recorder`]; it checks that the run equals `dsa_sim::simulate` bit for bit,
//! so the recording is host-sim's run.
//!
//! `pil` closes host-sim's plant around the firmware's control path running in QEMU
//! (`dsa_firmware::pil`, [`board::QemuBoard`] as the loop's controller), one exchange per
//! control tick, and requires the run to equal
//! `dsa_sim::simulate` of the same scenario in every field of every period: duty, τ_D,
//! μτ_D, ω̂ and its validity, fault, bridge mode, and the plant's trajectory (φ, φ',
//! currents, terminal readings).
//!
//! `pil-pair` runs a two-wing scenario (`dsa-sim pair`, `scenarios/fig5_coupled_wings.toml`
//! by default) with both wings on the board ([`board::QemuPairBoard`]): host-sim's two
//! plants, ADCs and crossed strings (`dsa_sim::studies::pair`) around the firmware's two
//! wings, one exchange per period carrying both wings' samples and replies (and the
//! scenario's mode switch as a `SetMode` command). It requires the run to equal
//! `dsa_sim::studies::pair::simulate_pair` of the same scenario bit for bit: both wings'
//! per-period series (the 14 fields above) and ADC samples, the strings' stretch and
//! torque, and the pair summary (phase difference, drift, asymmetry, ...).

mod board;
mod compare;
mod recorder;

use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use clap::{Parser, Subcommand, ValueEnum};
use dsa_core::controller::{Controller, ControllerConfig, Mode};
use dsa_core::estimator::EstimatorConfig;
use dsa_core::mapper::RlCompensation;
use dsa_firmware::control::default_config;
use dsa_firmware::stimulus::StimulusHeader;
use dsa_sim::cli::ScenarioArgs;
use dsa_sim::config::keys::Choice;
use dsa_sim::sim::n_periods;
use dsa_sim::studies::pair::{
    simulate_pair, simulate_pair_with_controller, wing_scenarios, PairRun,
};
use dsa_sim::{simulate, simulate_with_controller, RunOptions, Scenario, TickController, Trace};

use board::{QemuBoard, QemuOptions, QemuPairBoard};
use compare::{compare, compare_columns, Comparison};
use recorder::Recorder;

#[derive(Parser)]
#[command(name = "dsa-pil", about = "Firmware PIL run and recorded stimulus")]
struct Cli {
    #[command(subcommand)]
    cmd: Cmd,
}

/// `--rl-compensation`: the mapper's RL on-time compensation, overriding the scenario's.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
enum OnOff {
    /// On, from the scenario's motor resistance and inductance, calibration Ke and bridge
    /// diode drop.
    On,
    /// Off: the uncompensated mapper.
    Off,
}

#[derive(Subcommand)]
enum Cmd {
    /// Record host-sim's closed-loop controller inputs as the QEMU replay's stimulus.
    Record {
        #[command(flatten)]
        s: ScenarioArgs,
        /// Stimulus file to write.
        #[arg(long)]
        out: PathBuf,
        /// Override the scenario controller's RL on-time compensation.
        #[arg(long, value_enum)]
        rl_compensation: Option<OnOff>,
    },
    /// Processor-in-the-loop: host-sim's plant around the firmware in QEMU.
    Pil {
        #[command(flatten)]
        s: ScenarioArgs,
        /// Override the scenario controller's RL on-time compensation.
        #[arg(long, value_enum)]
        rl_compensation: Option<OnOff>,
        /// The QEMU board image (firmware `--bin qemu --features qemu`, release).
        #[arg(long)]
        kernel: PathBuf,
        /// Working directory for the pipes and QEMU's log.
        #[arg(long)]
        dir: PathBuf,
        /// The emulator.
        #[arg(long, default_value = "qemu-system-arm")]
        qemu: PathBuf,
        /// Write the PIL run's per-period series (and instructions per tick) as CSV.
        #[arg(long)]
        csv: Option<PathBuf>,
    },
    /// Processor-in-the-loop of a two-wing scenario: both wings on the board in QEMU.
    PilPair {
        #[command(flatten)]
        s: ScenarioArgs,
        /// The QEMU board image (firmware `--bin qemu --features qemu`, release).
        #[arg(long)]
        kernel: PathBuf,
        /// Working directory for the pipes and QEMU's log.
        #[arg(long)]
        dir: PathBuf,
        /// The emulator.
        #[arg(long, default_value = "qemu-system-arm")]
        qemu: PathBuf,
    },
}

fn main() -> ExitCode {
    let r = match Cli::parse().cmd {
        Cmd::Record {
            s,
            out,
            rl_compensation,
        } => record(&s, rl_compensation, &out),
        Cmd::Pil {
            s,
            rl_compensation,
            kernel,
            dir,
            qemu,
            csv,
        } => pil(
            &s,
            rl_compensation,
            &QemuOptions { qemu, kernel, dir },
            csv.as_deref(),
        ),
        Cmd::PilPair {
            mut s,
            kernel,
            dir,
            qemu,
        } => {
            if s.scenario.is_none() {
                s.scenario = Some(PathBuf::from(DEFAULT_PAIR_SCENARIO));
            }
            pil_pair(&s, &QemuOptions { qemu, kernel, dir })
        }
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("dsa-pil: {e}");
            ExitCode::FAILURE
        }
    }
}

/// The pair scenario `pil-pair` runs without one: paper Fig. 5D–F, in this checkout's
/// `scenarios/`.
const DEFAULT_PAIR_SCENARIO: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/../../scenarios/fig5_coupled_wings.toml"
);

fn scenario(a: &ScenarioArgs) -> Result<Scenario, String> {
    a.load().map_err(|e| e.to_string())
}

/// The scenario's RL compensation values (SI, f32 as `Scenario::controller_config` rounds
/// them): `motor.resistance_ohm`, `motor.inductance_uh`, `calibration.ke_v_s_per_rad`,
/// `bridge.diode_drop_v`; the period is set by `try_build`.
fn scenario_rl(s: &Scenario) -> RlCompensation {
    let p = s.params();
    RlCompensation {
        resistance_ohm: p.motor.resistance_ohm as f32,
        inductance_h: (p.motor.inductance_uh * 1e-6) as f32,
        ke_v_s_per_rad: p.calibration.ke_v_s_per_rad as f32,
        diode_drop_v: p.bridge.diode_drop_v as f32,
        period_s: s.period_s() as f32,
    }
}

/// The controller configuration of the run: the scenario's, with the mapper's RL
/// compensation overridden by `--rl-compensation` if given. The second value says whether
/// it differs from `Scenario::controller_config()`.
fn run_config(s: &Scenario, rl: Option<OnOff>) -> Result<(ControllerConfig, bool), String> {
    let own = s.controller_config().map_err(|e| e.to_string())?;
    let Some(rl) = rl else {
        return Ok((own, false));
    };
    let mut m = *own.mapper();
    m.rl_compensation = match rl {
        OnOff::On => Some(scenario_rl(s)),
        OnOff::Off => None,
    };
    let cfg = own
        .to_builder()
        .mapper(m)
        .try_build()
        .map_err(|e| format!("--rl-compensation: {e}"))?;
    Ok((cfg, cfg != own))
}

fn describe(s: &Scenario, cfg: &ControllerConfig) -> String {
    let p = s.params();
    let rl = match cfg.mapper().rl_compensation {
        Some(c) => format!(
            "RL compensation on (R {} ohm, L {} uH, Ke {}, Vf {} V)",
            c.resistance_ohm,
            f64::from(c.inductance_h) * 1e6,
            c.ke_v_s_per_rad,
            c.diode_drop_v
        ),
        None => "RL compensation off".into(),
    };
    format!(
        "scenario '{}' ({} mode, mu {}, r3 {}/s, kappa {}, duty limit {}, {rl}), {} plant, {} s \
         at {} Hz",
        p.sim.name,
        p.sim.mode.word(),
        p.dsa.mu,
        p.dsa.r3_per_s,
        p.dsa.kappa,
        p.mapper.duty_max,
        s.fidelity().name(),
        p.sim.duration_s,
        p.control.pwm_hz
    )
}

fn check_identical(what: &str, c: &Comparison) -> Result<(), String> {
    check_rows(what, "period", c)
}

/// [`check_identical`] for a comparison whose rows are `row`s (periods, samples).
fn check_rows(what: &str, row: &str, c: &Comparison) -> Result<(), String> {
    if c.identical() {
        return Ok(());
    }
    let (f, k, a, b) = c.first.unwrap_or(("?", 0, 0.0, 0.0));
    Err(format!(
        "{what}: {} values differ over {} {row}s; first: {f} at {row} {k}: host-sim {a:e} \
         ({:#018x}), here {b:e} ({:#018x})",
        c.mismatches,
        c.periods,
        a.to_bits(),
        b.to_bits()
    ))
}

/// host-sim's run of `s`: `dsa_sim::simulate` itself, or, when the configuration was
/// overridden, host-sim's closed loop around dsa-core's `Controller` holding `cfg`.
fn reference(
    s: &Scenario,
    cfg: &ControllerConfig,
    overridden: bool,
) -> Result<(Trace, f64), String> {
    let t = Instant::now();
    let trace = if overridden {
        closed_loop(s, &mut Controller::new(*cfg))?
    } else {
        simulate(s).map_err(|e| e.to_string())?.trace
    };
    Ok((trace, t.elapsed().as_secs_f64()))
}

/// host-sim's closed loop of `s` around `ctl`, with the per-period trace.
fn closed_loop<C: TickController>(s: &Scenario, ctl: &mut C) -> Result<Trace, String> {
    let opts = RunOptions {
        record: true,
        progress: None,
    };
    let run = simulate_with_controller(s, ctl, &opts).map_err(|e| e.to_string())?;
    Ok(run.trace)
}

/// Driving periods (forward or reverse) and the largest |φ| of the late half (°).
fn driving_and_amplitude(t: &Trace) -> (usize, f64) {
    let driving = t.bridge_mode.iter().filter(|&&m| m == 1 || m == 2).count();
    let amp = t
        .phi
        .iter()
        .skip(t.phi.len() / 2)
        .fold(0.0f64, |m, p| m.max(p.abs()))
        .to_degrees();
    (driving, amp)
}

/// The firmware samples synchronously (PIL link and stimulus format alike).
fn check_synchronized(cfg: &ControllerConfig) -> Result<(), String> {
    if matches!(cfg.estimator(), EstimatorConfig::Synchronized(_)) {
        Ok(())
    } else {
        Err("the firmware samples synchronously: set estimator.method = \"synchronized\"".into())
    }
}

fn record(a: &ScenarioArgs, rl: Option<OnOff>, out: &PathBuf) -> Result<(), String> {
    let s = scenario(a)?;
    let (cfg, overridden) = run_config(&s, rl)?;
    let pwm = s.params().control.pwm_hz;
    let fw = default_config(pwm as f32).map_err(|e| format!("{e:?}"))?;
    if cfg != fw || s.mode() != Mode::Async {
        return Err(format!(
            "the QEMU replay runs the firmware's boot configuration (dsa-core defaults, RL \
             compensation on for the default robot, async): record a scenario whose \
             controller keys are at their defaults.\n  scenario: {cfg:?}\n  firmware: {fw:?}"
        ));
    }
    check_synchronized(&cfg)?;
    let (reference, _) = reference(&s, &cfg, overridden)?;
    let mut rec = Recorder::new(Controller::new(cfg));
    let trace = closed_loop(&s, &mut rec)?;
    let recs = rec.records;
    check_identical(
        "recording loop vs host-sim's run",
        &compare(&reference, &trace),
    )?;
    let hdr = StimulusHeader {
        n_periods: recs.len() as u32,
        pwm_hz: pwm as u32,
    };
    let mut bytes = hdr.to_bytes().to_vec();
    let mut samples = 0usize;
    for r in &recs {
        bytes.extend_from_slice(&r.to_bytes());
        samples += usize::from(r.count);
    }
    std::fs::write(out, &bytes).map_err(|e| format!("{}: {e}", out.display()))?;
    let (driving, amp) = driving_and_amplitude(&trace);
    println!(
        "dsa-pil record: {}: {} periods, {samples} synchronised samples, {driving} driving \
         periods, late half amplitude {amp:.1} deg; the loop equals host-sim's run bit for \
         bit; wrote {}",
        describe(&s, &cfg),
        recs.len(),
        out.display()
    );
    Ok(())
}

fn pil(
    a: &ScenarioArgs,
    rl: Option<OnOff>,
    q: &QemuOptions,
    csv: Option<&std::path::Path>,
) -> Result<(), String> {
    let s = scenario(a)?;
    let (cfg, overridden) = run_config(&s, rl)?;
    check_synchronized(&cfg)?;
    let n = n_periods(&s);
    let (reference, host_wall) = reference(&s, &cfg, overridden)?;

    let started = Instant::now();
    let mut board = QemuBoard::start(q, &cfg, s.mode(), n as u32)?;
    let setup_wall = started.elapsed().as_secs_f64();
    // The firmware must have designed the same filter on the MCU's instruction set.
    let host_biquad = *dsa_core::controller::Controller::new(cfg).coefficients();
    let hb = [
        host_biquad.b0,
        host_biquad.b1,
        host_biquad.b2,
        host_biquad.a1,
        host_biquad.a2,
    ];
    if hb.map(f32::to_bits) != board.ready.biquad.map(f32::to_bits) {
        let msg = format!(
            "the board's dSA biquad {:?} differs from the host's {hb:?}",
            board.ready.biquad
        );
        drop(board); // stops QEMU
        return Err(msg);
    }
    let loop_start = Instant::now();
    let trace = match closed_loop(&s, &mut board) {
        Ok(t) => t,
        Err(e) => {
            drop(board); // stops QEMU
            return Err(format!("PIL loop: {e}"));
        }
    };
    let loop_wall = loop_start.elapsed().as_secs_f64();
    let cpk = u64::from(board.ready.counts_per_kinstr.max(1));
    let counts = board.finish()?;
    let total_wall = started.elapsed().as_secs_f64();

    let c = compare(&reference, &trace);
    let instr: Vec<u64> = counts.iter().map(|&x| u64::from(x) * 1000 / cpk).collect();
    let mean = instr.iter().sum::<u64>() / instr.len().max(1) as u64;
    let max = instr.iter().copied().max().unwrap_or(0);
    if let Some(p) = csv {
        write_csv(p, &trace, &instr)?;
    }
    let (driving, amp) = driving_and_amplitude(&trace);
    println!(
        "dsa-pil: {}: host-sim reference {:.3} s wall; PIL (QEMU mps2-an386, -icount shift=0) \
         {:.3} s wall ({:.3} s start-up, {:.1} us per period exchanged)",
        describe(&s, &cfg),
        host_wall,
        total_wall,
        setup_wall,
        loop_wall / n.max(1) as f64 * 1e6
    );
    println!(
        "dsa-pil: {} periods ({:.3} simulated s), {driving} driving, late half amplitude \
         {amp:.1} deg; firmware instructions per tick mean {mean} max {max}",
        c.periods,
        c.periods as f64 * s.period_s()
    );
    let mut line = String::new();
    for (f, d) in &c.max_abs {
        let _ = write!(line, " {f} {d}");
    }
    println!("dsa-pil: max |host-sim − PIL| per field:{line}");
    check_identical("PIL vs host-sim's run", &c)?;
    println!(
        "dsa-pil: PASS: {} periods bit-identical to host-sim's closed loop in all 14 fields \
         (duty, tau_d, u, omega_est, valid, fault, bridge mode, phi, phi_dot, currents, \
         terminal readings, t); max difference {}",
        c.periods,
        c.max_abs_overall()
    );
    Ok(())
}

fn write_csv(p: &std::path::Path, t: &Trace, instr: &[u64]) -> Result<(), String> {
    let mut s = String::from(
        "period,t_s,phi_rad,phi_dot_rad_s,duty,tau_d,u,omega_est_rad_s,valid,bridge_mode,fault,current_a,instructions\n",
    );
    for k in 0..t.t.len() {
        let _ = writeln!(
            s,
            "{k},{},{},{},{},{},{},{},{},{},{},{},{}",
            t.t[k],
            t.phi[k],
            t.phi_dot[k],
            t.duty[k],
            t.tau_d[k],
            t.u[k],
            t.omega_est[k],
            u8::from(t.valid[k]),
            t.bridge_mode[k],
            t.fault[k],
            t.current[k],
            instr.get(k).copied().unwrap_or(0)
        );
    }
    std::fs::write(p, s).map_err(|e| format!("{}: {e}", p.display()))
}

/// Mean and largest of the instruction counts `x`.
fn mean_max(x: impl Iterator<Item = u64> + Clone) -> (u64, u64) {
    let n = x.clone().count().max(1) as u64;
    (x.clone().sum::<u64>() / n, x.max().unwrap_or(0))
}

/// The pair's comparisons, each named: both wings' per-period series and samples, the
/// strings' series, and the summary (its `Debug` text, every number in shortest
/// round-trip form, so equal text is equal bits).
fn compare_pair(a: &PairRun, b: &PairRun) -> Vec<(String, Comparison)> {
    let mut out = Vec::new();
    for (name, ra, rb) in [("left", &a.left, &b.left), ("right", &a.right, &b.right)] {
        out.push((
            format!("{name} wing per-period series"),
            compare(&ra.trace, &rb.trace),
        ));
        out.push((
            format!("{name} wing ADC samples"),
            compare_columns(
                ra.samples.t.len(),
                rb.samples.t.len(),
                ra.samples.columns(),
                rb.samples.columns(),
            ),
        ));
    }
    let bits = |v: &[[f64; 2]]| v.iter().flatten().map(|x| x.to_bits()).collect::<Vec<_>>();
    for (name, field, x, y) in [
        ("string stretch", "stretch_m", &a.stretch_m, &b.stretch_m),
        (
            "string torque",
            "string_torque_n_m",
            &a.string_torque_n_m,
            &b.string_torque_n_m,
        ),
    ] {
        let (bx, by) = (bits(x), bits(y));
        let pairs = || bx.iter().zip(&by).enumerate().filter(|(_, (p, q))| p != q);
        out.push((
            name.to_string(),
            Comparison {
                periods: x.len().min(y.len()),
                mismatches: bx.len().abs_diff(by.len()) + pairs().count(),
                // Row = period (two values per period: [left, right]).
                first: pairs()
                    .next()
                    .map(|(i, (p, q))| (field, i / 2, f64::from_bits(*p), f64::from_bits(*q))),
                max_abs: Vec::new(),
            },
        ));
    }
    let (sa, sb) = (format!("{:?}", a.summary), format!("{:?}", b.summary));
    out.push((
        "pair summary".to_string(),
        Comparison {
            periods: 1,
            mismatches: usize::from(sa != sb),
            first: (sa != sb).then_some(("summary", 0, 0.0, 0.0)),
            max_abs: Vec::new(),
        },
    ));
    out
}

fn pil_pair(a: &ScenarioArgs, q: &QemuOptions) -> Result<(), String> {
    let s = scenario(a)?;
    let (ls, rs) = wing_scenarios(&s).map_err(|e| e.to_string())?;
    let cfg = [
        ls.controller_config().map_err(|e| e.to_string())?,
        rs.controller_config().map_err(|e| e.to_string())?,
    ];
    for c in &cfg {
        check_synchronized(c)?;
    }
    let n = n_periods(&ls);
    let opts = RunOptions {
        record: true,
        progress: None,
    };
    let t = Instant::now();
    let reference = simulate_pair(&s, &opts).map_err(|e| e.to_string())?;
    let host_wall = t.elapsed().as_secs_f64();

    let started = Instant::now();
    let mut board = QemuPairBoard::start(q, [&cfg[0], &cfg[1]], [ls.mode(), rs.mode()], n as u32)?;
    let setup_wall = started.elapsed().as_secs_f64();
    for (i, name) in ["left", "right"].into_iter().enumerate() {
        let c = *Controller::new(cfg[i]).coefficients();
        let hb = [c.b0, c.b1, c.b2, c.a1, c.a2];
        if hb.map(f32::to_bits) != board.ready[i].biquad.map(f32::to_bits) {
            return Err(format!(
                "the board's {name} dSA biquad {:?} differs from the host's {hb:?}",
                board.ready[i].biquad
            ));
        }
    }
    let loop_start = Instant::now();
    let run = simulate_pair_with_controller(&s, &mut board, &opts)
        .map_err(|e| format!("PIL pair loop: {e}"))?;
    let loop_wall = loop_start.elapsed().as_secs_f64();
    let cpk = u64::from(board.ready[0].counts_per_kinstr.max(1));
    let counts = board.finish()?;
    let total_wall = started.elapsed().as_secs_f64();
    let instr = |i: usize| counts.iter().map(move |c| u64::from(c[i]) * 1000 / cpk);
    let (lm, lx) = mean_max(instr(0));
    let (rm, rx) = mean_max(instr(1));
    let (bm, bx) = mean_max(
        counts
            .iter()
            .map(|c| (u64::from(c[0]) + u64::from(c[1])) * 1000 / cpk),
    );

    let p = s.params();
    println!(
        "dsa-pil pil-pair: scenario '{}' ({} mode{}, strings {}, inertia ratio {}, phase \
         offset {} deg), {} plants, {} s at {} Hz: host-sim reference {host_wall:.3} s wall; \
         PIL (QEMU mps2-an386, -icount shift=0) {total_wall:.3} s wall ({setup_wall:.3} s \
         start-up, {:.1} us per period exchanged)",
        p.sim.name,
        p.sim.mode.word(),
        match s.mode_switch() {
            Some((ts, m)) => format!(", {m:?} from {ts} s"),
            None => String::new(),
        },
        if s.strings().is_some() {
            "crossed"
        } else {
            "none"
        },
        p.coupling.inertia_ratio,
        p.coupling.phase_offset_deg,
        s.fidelity().name(),
        p.sim.duration_s,
        p.control.pwm_hz,
        loop_wall / n.max(1) as f64 * 1e6
    );
    println!(
        "dsa-pil pil-pair: {n} periods per wing; phase difference {:.2} deg (before the \
         switch {:.2}), asymmetry {:.4}, frequencies {:?} / {:?} Hz; firmware instructions \
         per tick: left mean {lm} max {lx}, right mean {rm} max {rx}, both wings mean {bm} \
         max {bx}",
        run.summary.phase_difference_deg,
        run.summary.phase_difference_before_switch_deg,
        run.summary.asymmetry,
        run.summary.left.frequency_hz,
        run.summary.right.frequency_hz,
    );
    let (sa, sb) = (
        format!("{:?}", reference.summary),
        format!("{:?}", run.summary),
    );
    if let Some((x, y)) = sa.split(", ").zip(sb.split(", ")).find(|(x, y)| x != y) {
        println!("dsa-pil pil-pair: pair summary: first difference: host-sim `{x}`, here `{y}`");
    }
    let mut failed = Vec::new();
    for (what, c) in compare_pair(&reference, &run) {
        let row = if what.ends_with("samples") {
            "sample"
        } else {
            "period"
        };
        match check_rows(&what, row, &c) {
            Ok(()) => println!("dsa-pil pil-pair: {what}: {} rows bit-identical", c.periods),
            Err(e) => {
                println!("dsa-pil pil-pair: {e}");
                failed.push(what);
            }
        }
    }
    if !failed.is_empty() {
        return Err(format!(
            "PIL pair vs host-sim's pair loop: {} differ",
            failed.join(", ")
        ));
    }
    println!(
        "dsa-pil pil-pair: PASS: both wings' {n} periods bit-identical to host-sim's pair loop \
         (per-period series, ADC samples, strings, summary)"
    );
    Ok(())
}
