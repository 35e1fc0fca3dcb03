//! The firmware in QEMU as the controller side of host-sim's closed loop: [`QemuBoard`]
//! is a [`dsa_sim::TickController`], so `dsa_sim::simulate_with_controller` runs the
//! scenario's plant around it exactly as `dsa_sim::simulate` runs it around dsa-core.
//!
//! `QemuBoard::start` makes the two named pipes, starts `qemu-system-arm` on the QEMU
//! board image in PIL mode (`-icount shift=0`, semihosting), opens the pipes in the order
//! the board opens them (`pil-down` for writing, then `pil-up` for reading), sends the
//! setup (PWM rate, period count, the scenario as telemetry command frames) and checks the
//! board's `Ready`. Each tick then writes the period's stimulus record and reads the
//! board's reply.

use std::fs::{self, File};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use dsa_core::controller::{ControllerConfig, Fault, Mode, TickInput, TickOutput};
use dsa_core::estimator::{SamplePlan, TerminalSample};
use dsa_core::mapper::BridgeCommand;
use dsa_firmware::control::boot_wing;
use dsa_firmware::control::commands::{self, CommandLog, Outcome};
use dsa_firmware::control::wing::{rl_params, telemetry_mode, telemetry_shape};
use dsa_firmware::pil::{self, Ready, Reply, Setup};
use dsa_sim::TickController;
use dsa_telemetry::{
    encode_into, Command as TmCommand, CommandKind, Decoder, Frame, WingMask, MAX_FRAME_LEN,
};

use crate::recorder::stimulus_record;

/// How to start QEMU.
#[derive(Clone, Debug)]
pub struct QemuOptions {
    /// The emulator (`qemu-system-arm`).
    pub qemu: PathBuf,
    /// The QEMU board image (`target/thumbv7em-none-eabihf/release/qemu`).
    pub kernel: PathBuf,
    /// Working directory of the run (pipes and log).
    pub dir: PathBuf,
}

/// The telemetry command frames that turn the firmware's boot configuration into the
/// scenario's, and the check that they do: the same frames go through the same command
/// path on the host (`dsa_firmware::control::commands`), and the resulting configuration
/// must equal `want` in every field. Fails, naming the way out, when the scenario sets
/// something no command reaches (estimator timing, calibration, mapping law, ...).
///
/// The mapper's RL compensation (`want.mapper().rl_compensation`) is always sent, on with
/// its R, L, Ke, Vf or off, since the boot default (on) need not be the scenario's. It is
/// turned off before the duty limit changes and set after it, so that no intermediate
/// configuration fails dsa-core's `L/R ≤ (1 − duty_max)·T/2` when the final one passes.
pub fn setup_commands(want: &ControllerConfig, mode: Mode) -> Result<Vec<u8>, String> {
    let pwm = want.pwm_hz();
    if pwm.fract() != 0.0 || !(1.0..=1e6).contains(&pwm) {
        return Err(format!(
            "control.pwm_hz = {pwm}: the firmware needs a whole number"
        ));
    }
    let rl = want.mapper().rl_compensation.map(|c| rl_params(&c));
    let mut kinds = vec![
        CommandKind::SetDsa {
            mu: want.dsa().mu(),
            r3_per_s: want.dsa().r3_per_s(),
            kappa: want.dsa().kappa(),
        },
        CommandKind::SetRlCompensation { params: None },
        CommandKind::SetDutyLimit {
            duty_max: want.mapper().duty_max,
        },
    ];
    if rl.is_some() {
        kinds.push(CommandKind::SetRlCompensation { params: rl });
    }
    kinds.extend([
        CommandKind::SetSync {
            amplitude: want.sync().amplitude,
            frequency_hz: want.sync().frequency_hz,
            phase_rad: want.sync().phase_rad,
        },
        CommandKind::SetSyncBand {
            shape: telemetry_shape(want.sync().waveform),
            band_start_hz: want.sync().band_start_hz,
            band_end_hz: want.sync().band_end_hz,
            chirp_duration_s: want.sync().chirp_duration_s,
            tones: want.sync().tones,
        },
        CommandKind::SetMode {
            mode: telemetry_mode(mode),
        },
    ]);
    let mut bytes = Vec::new();
    for (seq, kind) in kinds.iter().enumerate() {
        let frame = Frame::new(
            seq as u16,
            TmCommand {
                wings: WingMask::BOTH,
                kind: *kind,
            },
        );
        let mut wire = [0u8; MAX_FRAME_LEN];
        let n = encode_into(&frame, &mut wire).map_err(|e| format!("encode {kind:?}: {e:?}"))?;
        bytes.extend_from_slice(&wire[..n]);
    }
    if bytes.len() > pil::MAX_SETUP_COMMAND_BYTES {
        return Err(format!(
            "{} setup bytes, the board takes at most {}",
            bytes.len(),
            pil::MAX_SETUP_COMMAND_BYTES
        ));
    }

    // The host run of the same bytes through the same decoder and command path.
    let pwm_u = pwm as u32;
    let boot = |m| boot_wing(pwm_u, m).map_err(|e| format!("firmware boot at {pwm_u} Hz: {e:?}"));
    let mut wings = [boot(Mode::Async)?, boot(Mode::Async)?];
    let mut log = CommandLog::default();
    let mut dec: Decoder<{ dsa_telemetry::MAX_PAYLOAD_LEN }> = Decoder::new();
    for r in dec.feed(&bytes) {
        let frame = r.map_err(|e| format!("setup frame does not decode: {e:?}"))?;
        if commands::apply(&mut wings, &mut log, &frame) != Outcome::Applied {
            return Err(format!(
                "the firmware's command path refuses {:?} (log {:?})",
                frame.message, log
            ));
        }
    }
    let got = wings[0].controller().config();
    if got != want || wings[0].controller().mode() != mode {
        return Err(format!(
            "the scenario's controller differs from what the firmware can be set to over \
             telemetry (μ, r3, κ, duty limit, RL compensation, sync drive and waveform, mode): keep the \
             other controller keys at their defaults.\n  scenario: {want:?}\n  firmware: \
             {got:?}"
        ));
    }
    Ok(bytes)
}

/// The QEMU board in PIL mode.
pub struct QemuBoard {
    child: Child,
    /// The pipes; `None` once closed by [`QemuBoard::finish`].
    pipes: Option<(File, File)>,
    /// The board's ready message.
    pub ready: Ready,
    /// SysTick counts of every tick's control-path call.
    pub tick_counts: Vec<u32>,
    period: u32,
    /// The mode the setup commands put the board in; it has no command channel after.
    mode: Mode,
    /// The output in force: the ready message's first command and plan, then each reply.
    last: TickOutput,
    /// A request the board cannot follow, reported by the next tick.
    unsupported: Option<String>,
}

impl QemuBoard {
    /// Starts QEMU and configures the board for `n_periods` of `cfg` in `mode`.
    pub fn start(
        opts: &QemuOptions,
        cfg: &ControllerConfig,
        mode: Mode,
        n_periods: u32,
    ) -> Result<Self, String> {
        let cmd_bytes = setup_commands(cfg, mode)?;
        fs::create_dir_all(&opts.dir).map_err(|e| format!("{}: {e}", opts.dir.display()))?;
        let down_path = opts.dir.join("pil-down");
        let up_path = opts.dir.join("pil-up");
        for p in [&down_path, &up_path] {
            let _ = fs::remove_file(p);
            let st = Command::new("mkfifo")
                .arg(p)
                .status()
                .map_err(|e| format!("mkfifo: {e}"))?;
            if !st.success() {
                return Err(format!("mkfifo {} failed", p.display()));
            }
        }
        let log = File::create(opts.dir.join("qemu-pil.log")).map_err(|e| e.to_string())?;
        let mut child = Command::new(&opts.qemu)
            .current_dir(&opts.dir)
            .args([
                "-cpu",
                "cortex-m4",
                "-machine",
                "mps2-an386",
                "-nographic",
                "-monitor",
                "none",
                "-serial",
                "none",
                "-icount",
                "shift=0",
                "-semihosting-config",
                "enable=on,target=native,arg=qemu,arg=pil",
                "-kernel",
            ])
            .arg(absolute(&opts.kernel)?)
            .stdin(Stdio::null())
            .stdout(log.try_clone().map_err(|e| e.to_string())?)
            .stderr(log)
            .spawn()
            .map_err(|e| format!("{}: {e}", opts.qemu.display()))?;

        // Opening a pipe blocks until the other end opens it: do it aside and watch QEMU.
        let (tx, rx) = mpsc::channel();
        let (dp, upp) = (down_path.clone(), up_path.clone());
        std::thread::spawn(move || {
            let r = File::options()
                .write(true)
                .open(&dp)
                .and_then(|d| File::open(&upp).map(|u| (d, u)));
            let _ = tx.send(r);
        });
        let started = Instant::now();
        let (down, up) = loop {
            match rx.recv_timeout(Duration::from_millis(50)) {
                Ok(Ok(pair)) => break pair,
                Ok(Err(e)) => {
                    let _ = child.kill();
                    return Err(format!("open pipes: {e}"));
                }
                Err(_) => {
                    if let Ok(Some(st)) = child.try_wait() {
                        return Err(format!(
                            "QEMU exited ({st}) before opening the pipes; see {}",
                            opts.dir.join("qemu-pil.log").display()
                        ));
                    }
                    if started.elapsed() > Duration::from_secs(60) {
                        let _ = child.kill();
                        return Err("QEMU did not open the pipes within 60 s".into());
                    }
                }
            }
        };
        // From here on, dropping `board` on an error stops QEMU.
        let mut board = QemuBoard {
            child,
            pipes: Some((down, up)),
            ready: Ready {
                accepted: 0,
                rejected: 0,
                counts_per_kinstr: 0,
                biquad: [0.0; 5],
                command: BridgeCommand::Coast,
                plan: SamplePlan::default(),
            },
            tick_counts: Vec::with_capacity(n_periods as usize),
            period: 0,
            mode,
            last: TickOutput::default(),
            unsupported: None,
        };
        let setup = Setup {
            pwm_hz: cfg.pwm_hz() as u32,
            n_periods,
            command_bytes: cmd_bytes.len() as u32,
        };
        let mut msg = setup.to_bytes().to_vec();
        msg.extend_from_slice(&cmd_bytes);
        board.send(&msg)?;
        let mut rb = [0u8; pil::READY_LEN];
        board.recv(&mut rb)?;
        board.ready = Ready::from_bytes(&rb).ok_or("bad ready message from the board")?;
        let frames = cmd_bytes.iter().filter(|&&b| b == 0).count() as u32;
        if board.ready.accepted != frames || board.ready.rejected != 0 {
            return Err(format!(
                "the board applied {} of {frames} setup commands ({} rejected)",
                board.ready.accepted, board.ready.rejected
            ));
        }
        board.last = TickOutput {
            command: board.ready.command,
            next_plan: board.ready.plan,
            ..TickOutput::default()
        };
        Ok(board)
    }

    fn send(&mut self, b: &[u8]) -> Result<(), String> {
        let (down, _) = self.pipes.as_mut().ok_or("pipes closed")?;
        down.write_all(b)
            .map_err(|e| format!("write pil-down: {e} (QEMU gone?)"))
    }

    fn recv(&mut self, b: &mut [u8]) -> Result<(), String> {
        let (_, up) = self.pipes.as_mut().ok_or("pipes closed")?;
        up.read_exact(b)
            .map_err(|e| format!("read pil-up: {e} (QEMU gone?)"))
    }

    /// Closes the pipes and waits for QEMU to exit after the last period; its exit status
    /// must be success. Returns the SysTick counts of every tick.
    pub fn finish(mut self) -> Result<Vec<u32>, String> {
        self.pipes = None;
        let started = Instant::now();
        loop {
            match self.child.try_wait() {
                Ok(Some(st)) if st.success() => return Ok(std::mem::take(&mut self.tick_counts)),
                Ok(Some(st)) => return Err(format!("QEMU exited with {st}")),
                Ok(None) if started.elapsed() > Duration::from_secs(30) => {
                    return Err("QEMU did not exit after the last period".into());
                }
                Ok(None) => std::thread::sleep(Duration::from_millis(5)),
                Err(e) => return Err(e.to_string()),
            }
        }
    }
}

impl Drop for QemuBoard {
    /// Stops QEMU if it is still running (a failed or abandoned run).
    fn drop(&mut self) {
        self.pipes = None;
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// One exchange per tick: the period's samples and supply down as a `StimulusRecord`, the
/// board's `Reply` up. The output's `command` is the board's (after its fault logic: what
/// its timer applies next), `fault` dsa-core's fault of the tick on the board.
impl TickController for QemuBoard {
    type Error = String;

    /// The board runs the mode its setup commands set; a different one (a mid-run
    /// `sim.switch_mode` at `sim.switch_time_s`) fails the next tick.
    fn set_mode(&mut self, mode: Mode) {
        if mode != self.mode {
            self.unsupported = Some(format!(
                "mode {mode:?} requested, the board runs {:?}: PIL sends commands only at \
                 setup",
                self.mode
            ));
        }
    }

    /// The firmware samples synchronously; a free-running sample fails the next tick.
    fn on_adc_sample(&mut self, _sample: TerminalSample) {
        self.unsupported = Some(
            "free-running sample: the firmware samples synchronously (set \
             estimator.method = \"synchronized\")"
                .into(),
        );
    }

    fn last_output(&self) -> TickOutput {
        self.last
    }

    fn tick(&mut self, input: &TickInput<'_>) -> Result<TickOutput, String> {
        if let Some(e) = self.unsupported.take() {
            return Err(e);
        }
        let r = stimulus_record(input)?;
        self.send(&r.to_bytes())?;
        let mut b = [0u8; pil::REPLY_LEN];
        self.recv(&mut b)?;
        let rep = Reply::from_bytes(&b);
        if rep.record.period != self.period {
            return Err(format!(
                "reply for period {} out of step",
                rep.record.period
            ));
        }
        self.period += 1;
        self.tick_counts.push(rep.tick_counts);
        let (duty, tau_d, u, omega_est, omega_valid) = rep.tick_fields();
        self.last = TickOutput {
            command: rep.command().ok_or("unknown command code in reply")?,
            duty,
            tau_d,
            u,
            omega_est,
            omega_valid,
            next_plan: rep.plan().ok_or("bad plan in reply")?,
            fault: core_fault(rep.core_fault)?,
        };
        Ok(self.last)
    }
}

/// dsa-core's fault from its bit (`Fault::bit`) in a reply.
fn core_fault(bits: u32) -> Result<Option<Fault>, String> {
    if bits == 0 {
        return Ok(None);
    }
    [
        Fault::NonFiniteSample,
        Fault::SupplyOutOfRange,
        Fault::EstimateLost,
        Fault::NonFiniteOutput,
    ]
    .into_iter()
    .find(|f| u32::from(f.bit()) == bits)
    .map(Some)
    .ok_or_else(|| format!("unknown dsa-core fault bits {bits:#x} in reply"))
}

fn absolute(p: &Path) -> Result<PathBuf, String> {
    fs::canonicalize(p).map_err(|e| format!("{}: {e}", p.display()))
}
