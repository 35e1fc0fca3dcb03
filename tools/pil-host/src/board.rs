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
//!
//! [`QemuPairBoard`] is the same board closing both its wings, each with its own host
//! plant (a `pair` scenario, the strings between the plants in the host): a
//! [`PairController`] for `dsa_sim::studies::pair::simulate_pair_with_controller`, one
//! exchange per period carrying both wings' records, any mode command, and both replies.

use std::fs::{self, File};
use std::io::{Read, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

use dsa_core::controller::{ControllerConfig, Fault, Mode, TickInput, TickOutput};
use dsa_core::estimator::TerminalSample;
use dsa_firmware::control::boot_wing;
use dsa_firmware::control::commands::{self, CommandLog, Outcome};
use dsa_firmware::control::wing::{rl_params, telemetry_mode, telemetry_shape};
use dsa_firmware::pil::{self, PairReply, Ready, Reply, Setup};
use dsa_sim::plant::coupling::Side;
use dsa_sim::studies::pair::PairController;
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
    setup_commands_pair([want, want], [mode, mode])
}

/// One wing's setup commands in their fixed order (see [`setup_commands`]); `None` where
/// a wing has no command (RL compensation off: nothing after the duty limit).
fn wing_setup(want: &ControllerConfig, mode: Mode) -> [Option<CommandKind>; 7] {
    let rl = want.mapper().rl_compensation.map(|c| rl_params(&c));
    [
        Some(CommandKind::SetDsa {
            mu: want.dsa().mu(),
            r3_per_s: want.dsa().r3_per_s(),
            kappa: want.dsa().kappa(),
        }),
        Some(CommandKind::SetRlCompensation { params: None }),
        Some(CommandKind::SetDutyLimit {
            duty_max: want.mapper().duty_max,
        }),
        rl.map(|p| CommandKind::SetRlCompensation { params: Some(p) }),
        Some(CommandKind::SetSync {
            amplitude: want.sync().amplitude,
            frequency_hz: want.sync().frequency_hz,
            phase_rad: want.sync().phase_rad,
        }),
        Some(CommandKind::SetSyncBand {
            shape: telemetry_shape(want.sync().waveform),
            band_start_hz: want.sync().band_start_hz,
            band_end_hz: want.sync().band_end_hz,
            chirp_duration_s: want.sync().chirp_duration_s,
            tones: want.sync().tones,
        }),
        Some(CommandKind::SetMode {
            mode: telemetry_mode(mode),
        }),
    ]
}

/// Encodes `(wings, kind)` commands as consecutive frames numbered from `first_seq`.
fn encode_commands(cmds: &[(WingMask, CommandKind)], first_seq: u16) -> Result<Vec<u8>, String> {
    let mut bytes = Vec::new();
    for (i, (wings, kind)) in cmds.iter().enumerate() {
        let frame = Frame::new(
            first_seq.wrapping_add(i as u16),
            TmCommand {
                wings: *wings,
                kind: *kind,
            },
        );
        let mut wire = [0u8; MAX_FRAME_LEN];
        let n = encode_into(&frame, &mut wire).map_err(|e| format!("encode {kind:?}: {e:?}"))?;
        bytes.extend_from_slice(&wire[..n]);
    }
    Ok(bytes)
}

/// [`setup_commands`] for two wings configured apart (`[left, right]`, e.g. a pair's
/// right wing with its synchronous-drive phase offset): a command both wings get alike is
/// one frame to both (`WingMask::BOTH`), one they get differently a frame to each. Equal
/// configurations give exactly [`setup_commands`]' frames.
pub fn setup_commands_pair(
    want: [&ControllerConfig; 2],
    mode: [Mode; 2],
) -> Result<Vec<u8>, String> {
    for w in want {
        let pwm = w.pwm_hz();
        if pwm.fract() != 0.0 || !(1.0..=1e6).contains(&pwm) {
            return Err(format!(
                "control.pwm_hz = {pwm}: the firmware needs a whole number"
            ));
        }
    }
    let pwm = want[0].pwm_hz();
    if want[1].pwm_hz().to_bits() != pwm.to_bits() {
        return Err("both wings of the board run at one PWM rate".into());
    }
    let (l, r) = (wing_setup(want[0], mode[0]), wing_setup(want[1], mode[1]));
    let mut cmds = Vec::new();
    for (a, b) in l.into_iter().zip(r) {
        match (a, b) {
            (Some(a), Some(b)) if a == b => cmds.push((WingMask::BOTH, a)),
            (a, b) => {
                cmds.extend(a.map(|a| (WingMask::LEFT, a)));
                cmds.extend(b.map(|b| (WingMask::RIGHT, b)));
            }
        }
    }
    let bytes = encode_commands(&cmds, 0)?;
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
    for (i, name) in ["left", "right"].into_iter().enumerate() {
        let got = wings[i].controller().config();
        if got != want[i] || wings[i].controller().mode() != mode[i] {
            return Err(format!(
                "the scenario's controller ({name} wing) differs from what the firmware can \
                 be set to over telemetry (μ, r3, κ, duty limit, RL compensation, sync \
                 drive and waveform, mode): keep the other controller keys at their defaults.\n  \
                 scenario: {:?}\n  firmware: {got:?}",
                want[i]
            ));
        }
    }
    Ok(bytes)
}

/// QEMU running the board image in PIL mode, and the two pipes to it.
struct Link {
    child: Child,
    /// The pipes (`pil-down` to write, `pil-up` to read); `None` once closed.
    pipes: Option<(File, File)>,
}

impl Link {
    /// Makes the pipes in `opts.dir`, starts QEMU there and opens the pipes in the order
    /// the board opens them.
    fn start(opts: &QemuOptions) -> Result<Self, String> {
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
        let pipes = loop {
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
        // From here on, dropping the link on an error stops QEMU.
        Ok(Link {
            child,
            pipes: Some(pipes),
        })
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

    /// Sends the setup (`pair`: a two-wing run) with its command frames and reads the
    /// board's `Ready` messages (one per wing of the run); all frames must be accepted.
    fn setup(
        &mut self,
        pwm_hz: u32,
        n_periods: u32,
        cmd_bytes: &[u8],
        pair: bool,
    ) -> Result<Vec<Ready>, String> {
        let setup = Setup {
            pwm_hz,
            n_periods,
            command_bytes: cmd_bytes.len() as u32,
            pair,
        };
        let mut msg = setup.to_bytes().to_vec();
        msg.extend_from_slice(cmd_bytes);
        self.send(&msg)?;
        let frames = cmd_bytes.iter().filter(|&&b| b == 0).count() as u32;
        let mut readies = Vec::new();
        for _ in 0..(if pair { 2 } else { 1 }) {
            let mut rb = [0u8; pil::READY_LEN];
            self.recv(&mut rb)?;
            let ready = Ready::from_bytes(&rb).ok_or("bad ready message from the board")?;
            if ready.accepted != frames || ready.rejected != 0 {
                return Err(format!(
                    "the board applied {} of {frames} setup commands ({} rejected)",
                    ready.accepted, ready.rejected
                ));
            }
            readies.push(ready);
        }
        Ok(readies)
    }

    /// Closes the pipes and waits for QEMU to exit after the last period; its exit status
    /// must be success.
    fn finish(&mut self) -> Result<(), String> {
        self.pipes = None;
        let started = Instant::now();
        loop {
            match self.child.try_wait() {
                Ok(Some(st)) if st.success() => return Ok(()),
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

impl Drop for Link {
    /// Stops QEMU if it is still running (a failed or abandoned run).
    fn drop(&mut self) {
        self.pipes = None;
        if let Ok(None) = self.child.try_wait() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
    }
}

/// A reply's tick output (its command is the board's, after its fault logic).
fn tick_output(rep: &Reply) -> Result<TickOutput, String> {
    let (duty, tau_d, u, omega_est, omega_valid) = rep.tick_fields();
    Ok(TickOutput {
        command: rep.command().ok_or("unknown command code in reply")?,
        duty,
        tau_d,
        u,
        omega_est,
        omega_valid,
        next_plan: rep.plan().ok_or("bad plan in reply")?,
        fault: core_fault(rep.core_fault)?,
    })
}

/// The output in force before the first period: the ready message's command and plan.
fn first_output(ready: &Ready) -> TickOutput {
    TickOutput {
        command: ready.command,
        next_plan: ready.plan,
        ..TickOutput::default()
    }
}

/// The QEMU board in PIL mode.
pub struct QemuBoard {
    link: Link,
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
        let mut link = Link::start(opts)?;
        let ready = link.setup(cfg.pwm_hz() as u32, n_periods, &cmd_bytes, false)?[0];
        Ok(QemuBoard {
            link,
            ready,
            tick_counts: Vec::with_capacity(n_periods as usize),
            period: 0,
            mode,
            last: first_output(&ready),
            unsupported: None,
        })
    }

    /// Closes the pipes and waits for QEMU to exit after the last period; its exit status
    /// must be success. Returns the SysTick counts of every tick.
    pub fn finish(mut self) -> Result<Vec<u32>, String> {
        self.link.finish()?;
        Ok(std::mem::take(&mut self.tick_counts))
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
                 setup (the two-wing run, dsa-pil pil-pair, sends a mid-run switch)",
                self.mode
            ));
        }
    }

    /// The firmware samples synchronously; a free-running sample fails the next tick.
    fn on_adc_sample(&mut self, _sample: TerminalSample) {
        self.unsupported = Some(FREE_RUNNING.into());
    }

    fn last_output(&self) -> TickOutput {
        self.last
    }

    fn tick(&mut self, input: &TickInput<'_>) -> Result<TickOutput, String> {
        if let Some(e) = self.unsupported.take() {
            return Err(e);
        }
        let r = stimulus_record(input)?;
        self.link.send(&r.to_bytes())?;
        let mut b = [0u8; pil::REPLY_LEN];
        self.link.recv(&mut b)?;
        let rep = Reply::from_bytes(&b);
        if rep.record.period != self.period {
            return Err(format!(
                "reply for period {} out of step",
                rep.record.period
            ));
        }
        self.period += 1;
        self.tick_counts.push(rep.tick_counts);
        self.last = tick_output(&rep)?;
        Ok(self.last)
    }
}

const FREE_RUNNING: &str = "free-running sample: the firmware samples synchronously (set \
     estimator.method = \"synchronized\")";

/// Both wings of the QEMU board in a two-wing PIL run (`dsa_firmware::pil`, "DSAPIL02"):
/// a [`PairController`], so `dsa_sim::studies::pair::simulate_pair_with_controller` runs
/// a pair scenario's two plants, ADCs and strings around it exactly as `simulate_pair`
/// runs them around two dsa-core `Controller`s.
pub struct QemuPairBoard {
    link: Link,
    /// The board's ready messages, `[left, right]`.
    pub ready: [Ready; 2],
    /// SysTick counts of every tick's control-path call, `[left, right]` per period.
    pub tick_counts: Vec<[u32; 2]>,
    period: u32,
    /// The mode each wing runs (setup, then the mode commands sent).
    mode: [Mode; 2],
    /// Mode changes to send with the next period, per wing.
    pending: [Option<Mode>; 2],
    /// Sequence number of the next command frame.
    seq: u16,
    /// Command frames sent so far (setup included): the board's accepted count.
    frames: u32,
    /// The outputs in force: the ready messages' first commands and plans, then replies.
    last: [TickOutput; 2],
    /// A request the board cannot follow, reported by the next tick.
    unsupported: Option<String>,
}

impl QemuPairBoard {
    /// Starts QEMU and configures the board's wings for `n_periods` of `cfg` in `mode`
    /// (`[left, right]`).
    pub fn start(
        opts: &QemuOptions,
        cfg: [&ControllerConfig; 2],
        mode: [Mode; 2],
        n_periods: u32,
    ) -> Result<Self, String> {
        let cmd_bytes = setup_commands_pair(cfg, mode)?;
        let frames = cmd_bytes.iter().filter(|&&b| b == 0).count() as u32;
        let mut link = Link::start(opts)?;
        let r = link.setup(cfg[0].pwm_hz() as u32, n_periods, &cmd_bytes, true)?;
        let ready = [r[0], r[1]];
        Ok(QemuPairBoard {
            link,
            ready,
            tick_counts: Vec::with_capacity(n_periods as usize),
            period: 0,
            mode,
            pending: [None; 2],
            seq: frames as u16,
            frames,
            last: ready.map(|r| first_output(&r)),
            unsupported: None,
        })
    }

    /// Closes the pipes and waits for QEMU to exit after the last period; its exit status
    /// must be success. Returns the SysTick counts of every tick, `[left, right]`.
    pub fn finish(mut self) -> Result<Vec<[u32; 2]>, String> {
        self.link.finish()?;
        Ok(std::mem::take(&mut self.tick_counts))
    }

    /// The command frames of the pending mode changes: one to both wings when both
    /// switch to the same mode, else one per wing.
    fn mode_commands(&mut self) -> Result<Vec<u8>, String> {
        let cmds = mode_frames(self.pending);
        self.pending = [None; 2];
        if cmds.is_empty() {
            return Ok(Vec::new());
        }
        let bytes = encode_commands(&cmds, self.seq)?;
        self.seq = self.seq.wrapping_add(cmds.len() as u16);
        self.frames += cmds.len() as u32;
        if bytes.len() > pil::MAX_TICK_COMMAND_BYTES {
            return Err(format!(
                "{} command bytes in a period, the board takes at most {}",
                bytes.len(),
                pil::MAX_TICK_COMMAND_BYTES
            ));
        }
        Ok(bytes)
    }
}

/// The mode commands of pending changes `[left, right]`: none, one to both wings when
/// both switch to the same mode, else one per wing that switches.
fn mode_frames(pending: [Option<Mode>; 2]) -> Vec<(WingMask, CommandKind)> {
    match pending {
        [Some(a), Some(b)] if a == b => vec![(WingMask::BOTH, set_mode(a))],
        [a, b] => a
            .map(|m| (WingMask::LEFT, set_mode(m)))
            .into_iter()
            .chain(b.map(|m| (WingMask::RIGHT, set_mode(m))))
            .collect(),
    }
}

fn set_mode(m: Mode) -> CommandKind {
    CommandKind::SetMode {
        mode: telemetry_mode(m),
    }
}

fn side_index(side: Side) -> usize {
    match side {
        Side::Left => 0,
        Side::Right => 1,
    }
}

/// One exchange per period for both wings: the pending mode commands and both wings'
/// stimulus records down, the board's `PairReply` up.
impl PairController for QemuPairBoard {
    type Error = String;

    /// A change of a wing's mode (`sim.switch_mode` at `sim.switch_time_s`) goes to the
    /// board as a `SetMode` command with the next period's records, and the command path
    /// applies it before that period's ticks, as dsa-core's `set_mode` before its tick.
    fn set_mode(&mut self, side: Side, mode: Mode) {
        let i = side_index(side);
        if mode != self.mode[i] {
            self.mode[i] = mode;
            self.pending[i] = Some(mode);
        }
    }

    /// The firmware samples synchronously; a free-running sample fails the next tick.
    fn on_adc_sample(&mut self, _side: Side, _sample: TerminalSample) {
        self.unsupported = Some(FREE_RUNNING.into());
    }

    fn last_output(&self, side: Side) -> TickOutput {
        self.last[side_index(side)]
    }

    fn tick(
        &mut self,
        left: &TickInput<'_>,
        right: &TickInput<'_>,
    ) -> Result<[TickOutput; 2], String> {
        if let Some(e) = self.unsupported.take() {
            return Err(e);
        }
        let cmd = self.mode_commands()?;
        let mut msg = pil::tick_header(cmd.len() as u32).to_vec();
        msg.extend_from_slice(&cmd);
        msg.extend_from_slice(&stimulus_record(left)?.to_bytes());
        msg.extend_from_slice(&stimulus_record(right)?.to_bytes());
        self.link.send(&msg)?;
        let mut b = [0u8; pil::PAIR_REPLY_LEN];
        self.link.recv(&mut b)?;
        let rep = PairReply::from_bytes(&b);
        for (w, name) in rep.wings.iter().zip(["left", "right"]) {
            if w.record.period != self.period {
                return Err(format!(
                    "{name} wing's reply for period {} out of step",
                    w.record.period
                ));
            }
        }
        if rep.accepted != self.frames || rep.rejected != 0 {
            return Err(format!(
                "the board applied {} of {} commands ({} rejected)",
                rep.accepted, self.frames, rep.rejected
            ));
        }
        self.period += 1;
        self.tick_counts
            .push([rep.wings[0].tick_counts, rep.wings[1].tick_counts]);
        self.last = [tick_output(&rep.wings[0])?, tick_output(&rep.wings[1])?];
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

#[cfg(test)]
mod tests {
    use super::*;
    use dsa_sim::studies::pair::wing_scenarios;
    use dsa_sim::Scenario;

    /// The frames of a setup, decoded: (mask bits, kind).
    fn frames(bytes: &[u8]) -> Vec<(WingMask, CommandKind)> {
        let mut dec: Decoder<{ dsa_telemetry::MAX_PAYLOAD_LEN }> = Decoder::new();
        dec.feed(bytes)
            .map(|r| match r.unwrap().message {
                dsa_telemetry::Message::Command(c) => (c.wings, c.kind),
                m => panic!("not a command: {m:?}"),
            })
            .collect()
    }

    fn fig5() -> Scenario {
        let p = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../scenarios/fig5_coupled_wings.toml"
        );
        Scenario::from_toml_file(std::path::Path::new(p)).unwrap()
    }

    #[test]
    fn equal_wings_give_the_single_wing_setup() {
        // The single-wing PIL's bytes are the pair setup of two equal wings: seven frames
        // to both wings (SetDsa, RL off, duty limit, RL on, sync, sync band, mode).
        let s = Scenario::defaults();
        let cfg = s.controller_config().unwrap();
        let one = setup_commands(&cfg, Mode::Async).unwrap();
        let two = setup_commands_pair([&cfg, &cfg], [Mode::Async; 2]).unwrap();
        assert_eq!(one, two);
        let f = frames(&one);
        assert_eq!(f.len(), 7);
        assert!(f.iter().all(|(m, _)| *m == WingMask::BOTH));
    }

    #[test]
    fn a_pair_sets_each_wing_apart_where_they_differ() {
        // Fig. 5's right wing drives 60° ahead (coupling.phase_offset_deg): its SetSync
        // goes to it alone, the rest to both; the host run of the frames through the
        // firmware's command path (inside setup_commands_pair) then gives each wing its
        // scenario's configuration exactly.
        let (ls, rs) = wing_scenarios(&fig5()).unwrap();
        let (lc, rc) = (
            ls.controller_config().unwrap(),
            rs.controller_config().unwrap(),
        );
        assert_ne!(lc, rc);
        let bytes = setup_commands_pair([&lc, &rc], [ls.mode(), rs.mode()]).unwrap();
        // Seven commands, six alike (one frame each) and SetSync apart (two frames).
        let f = frames(&bytes);
        assert_eq!(f.len(), 8);
        let sync: Vec<_> = f
            .iter()
            .filter(|(_, k)| matches!(k, CommandKind::SetSync { .. }))
            .collect();
        assert_eq!(sync.len(), 2);
        assert_eq!((sync[0].0, sync[1].0), (WingMask::LEFT, WingMask::RIGHT));
        let phase = |k: &CommandKind| match *k {
            CommandKind::SetSync { phase_rad, .. } => phase_rad,
            _ => unreachable!(),
        };
        // 60° apart, as f32 radians.
        let d = phase(&sync[1].1) - phase(&sync[0].1);
        assert!((f64::from(d) - 60f64.to_radians()).abs() < 1e-6, "{d}");
    }

    #[test]
    fn a_pair_refuses_what_no_command_reaches() {
        // The estimator's sample count has no telemetry command: a right wing that
        // differs there must be refused, naming the wing.
        let s = Scenario::defaults();
        let lc = s.controller_config().unwrap();
        let mut t = s.clone();
        t.edit(|p| p.estimator.samples = 2).unwrap();
        let rc = t.controller_config().unwrap();
        assert_ne!(lc, rc);
        let e = setup_commands_pair([&lc, &rc], [Mode::Async; 2]).unwrap_err();
        assert!(e.contains("right wing"), "{e}");
    }

    #[test]
    fn mode_switches_become_the_fewest_frames() {
        assert!(mode_frames([None, None]).is_empty());
        assert_eq!(
            mode_frames([Some(Mode::Async), Some(Mode::Async)]),
            vec![(WingMask::BOTH, set_mode(Mode::Async))]
        );
        assert_eq!(
            mode_frames([Some(Mode::Off), Some(Mode::Async)]),
            vec![
                (WingMask::LEFT, set_mode(Mode::Off)),
                (WingMask::RIGHT, set_mode(Mode::Async))
            ]
        );
        assert_eq!(
            mode_frames([None, Some(Mode::Sync)]),
            vec![(WingMask::RIGHT, set_mode(Mode::Sync))]
        );
        // A switch frame fits a period's command bytes.
        let b = encode_commands(&mode_frames([Some(Mode::Off), Some(Mode::Async)]), 7).unwrap();
        assert!(b.len() <= pil::MAX_TICK_COMMAND_BYTES, "{}", b.len());
    }
}
