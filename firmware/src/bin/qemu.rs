//! QEMU board (mps2-an386: Cortex-M4 with FPU, semihosting).
//!
//! Two modes, chosen by the semihosting command line
//! (`-semihosting-config enable=on,target=native,arg=qemu[,arg=pil]`):
//!
//! - **replay** (default): replays a terminal-voltage stimulus through the firmware's
//!   control path — the same `control::Wing::period` the STM32G431's ADC interrupt calls —
//!   on the real instruction set, writes one output record per period and reports
//!   instructions per control tick. Files (relative to QEMU's working directory): reads
//!   `stimulus.bin`, writes `qemu-out.bin` (formats in `dsa_firmware::stimulus`) and
//!   `telemetry.bin`, the telemetry byte stream the robot would send on its UART for this
//!   wing: a leading `0x00`, then one dsa-telemetry `Sample` frame (running `seq`) per
//!   reported period (`report::TELEMETRY_DECIMATION`), built by `report::telemetry_sample`
//!   as on the STM32G431. The telemetry is encoded outside the timed control path.
//! - **pil** (`arg=pil`): processor-in-the-loop. Reads the setup and then one stimulus
//!   record per period from the pipe `pil-down`, which the host plant (`tools/pil-host/`) fills
//!   with what its ADC read in the period the board's last command drove; answers each
//!   with the next command and plan on `pil-up` (formats in `dsa_firmware::pil`). The
//!   setup's telemetry command frames configure the wings through `control::commands`,
//!   the path the STM32G431's command link uses. Writes `telemetry.bin` as the replay
//!   does (the closed-loop run's telemetry, for `dsa-sim telemetry-to-mcap` and
//!   `dsa-sim identify`).
//!   A two-wing setup (`DSAPIL02`) closes both wings, each with its own host plant: one
//!   exchange per period carries both wings' records, any command frames (a mode switch)
//!   and both replies.
//!
//! Run with
//! `-icount shift=0 -semihosting-config enable=on,target=native` (see `.cargo/config.toml`):
//! with `icount` the SysTick counts are a deterministic function of the instructions run.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

use core::fmt::Write as _;

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hio};
use dsa_core::controller::{Controller, Mode, TickInput};
use dsa_core::estimator::TerminalSample;
use dsa_firmware::control::commands::{self, CommandLog};
use dsa_firmware::control::{
    boot_wing, report,
    wing::{PeriodInput, PeriodOutput},
};
use dsa_firmware::pil::{self, Ready, Reply, Setup};
use dsa_firmware::stimulus::{
    StimulusHeader, StimulusRecord, OUTPUT_RECORD_LEN, STIMULUS_HEADER_LEN, STIMULUS_RECORD_LEN,
};
use dsa_telemetry::{encode_into, Decoder, Frame, Message, Wing as WingId, MAX_FRAME_LEN};

/// Output records buffered per semihosting write.
const OUT_BATCH: usize = 64;
/// Telemetry frames buffered (at most) per semihosting write.
const TELEMETRY_BATCH: usize = 64;

#[entry]
fn main() -> ! {
    let result = if semihost::cmdline_has(pil::MODE_ARG) {
        run_pil()
    } else {
        run()
    };
    let code = match result {
        Ok(()) => debug::EXIT_SUCCESS,
        Err(msg) => {
            let _ = hio::hstderr().map(|mut e| {
                let _ = writeln!(e, "qemu board: {msg}");
            });
            debug::EXIT_FAILURE
        }
    };
    debug::exit(code);
    loop {
        cortex_m::asm::wfi();
    }
}

/// Starts SysTick on the core clock, free-running over its 24 bits, and returns its
/// calibrated counts per 1000 instructions.
fn start_systick() -> Result<u32, &'static str> {
    let mut cp = cortex_m::Peripherals::take().ok_or("core peripherals taken")?;
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(0x00FF_FFFF);
    cp.SYST.clear_current();
    cp.SYST.enable_counter();
    Ok(calibrate())
}

/// SysTick counts since `t0` (a down-counter, 24 bits).
fn counts_since(t0: u32) -> u32 {
    t0.wrapping_sub(cortex_m::peripheral::SYST::get_current()) & 0x00FF_FFFF
}

/// Processor-in-the-loop: one control tick per stimulus record received, one reply sent.
fn run_pil() -> Result<(), &'static str> {
    let mut out = hio::hstdout().map_err(|_| "no semihosting stdout")?;
    let counts_per_kinstr = start_systick()?;
    // The host opens pil-down for writing, then pil-up for reading: same order here.
    let down =
        semihost::File::open(pil::DOWN_PIPE, semihost::MODE_RB).ok_or("cannot open pil-down")?;
    let up = semihost::File::open(pil::UP_PIPE, semihost::MODE_WB).ok_or("cannot open pil-up")?;

    let mut hdr = [0u8; pil::SETUP_LEN];
    if !down.read_exact(&mut hdr) {
        return Err("short PIL setup");
    }
    let setup = Setup::from_bytes(&hdr).ok_or("bad PIL setup")?;
    let mut cmd_bytes = [0u8; pil::MAX_SETUP_COMMAND_BYTES];
    let cmd_bytes = &mut cmd_bytes[..setup.command_bytes as usize];
    if !down.read_exact(cmd_bytes) {
        return Err("short PIL setup commands");
    }
    // Both wings boot as on the STM32G431; the setup's commands reach them through the
    // command path (validated, all-or-nothing). The left wing is closed with the plant,
    // or both wings with theirs in a two-wing run.
    let mut wings = [
        boot_wing(setup.pwm_hz, Mode::Async).map_err(|_| "bad pwm_hz")?,
        boot_wing(setup.pwm_hz, Mode::Async).map_err(|_| "bad pwm_hz")?,
    ];
    let mut log = CommandLog::default();
    let mut decoder: Decoder<{ dsa_telemetry::MAX_PAYLOAD_LEN }> = Decoder::new();
    for r in decoder.feed(cmd_bytes) {
        match r {
            Ok(frame) => {
                commands::apply(&mut wings, &mut log, &frame);
            }
            Err(e) => log.reject(e),
        }
    }
    if setup.pair {
        let r = run_pil_pair(
            &mut out,
            &down,
            &up,
            &setup,
            &mut wings,
            &mut log,
            &mut decoder,
            counts_per_kinstr,
        );
        down.close();
        up.close();
        return r;
    }
    let [mut wing, _] = wings;
    let ready = Ready::of(&wing, log.accepted, log.rejected, counts_per_kinstr);
    if !up.write_all(&ready.to_bytes()) {
        return Err("write pil-up");
    }

    let mut tele = TelemetryOut::create()?;
    let mut rec = [0u8; STIMULUS_RECORD_LEN];
    let (mut total_counts, mut max_counts) = (0u64, 0u32);
    for period in 0..setup.n_periods {
        if !down.read_exact(&mut rec) {
            return Err("pil-down closed before the last period");
        }
        let r = StimulusRecord::from_bytes(&rec).ok_or("bad stimulus record")?;
        let t0 = cortex_m::peripheral::SYST::get_current();
        let o = wing.period(&PeriodInput {
            samples: r.samples(),
            supply_v: r.supply_v,
            diag_fault: false,
        });
        let dt = counts_since(t0);
        total_counts += u64::from(dt);
        max_counts = max_counts.max(dt);
        if !up.write_all(&Reply::of(period, &o, dt).to_bytes()) {
            return Err("write pil-up");
        }
        // The telemetry the robot would send, outside the timed region.
        tele.period(
            period,
            r.samples(),
            r.supply_v,
            wing.controller().mode(),
            &o,
        )?;
    }
    down.close();
    up.close();
    let (tele_frames, tele_bytes) = tele.finish()?;
    let k = u64::from(counts_per_kinstr.max(1));
    let n = u64::from(setup.n_periods.max(1));
    let _ = writeln!(
        out,
        "qemu board (pil): {} periods closed with the host plant; setup commands \
         {} accepted, {} rejected; instructions per control tick (control path): mean {} \
         max {}; telemetry: {tele_frames} Sample frames, {tele_bytes} bytes to telemetry.bin",
        setup.n_periods,
        log.accepted,
        log.rejected,
        total_counts * 1000 / n / k,
        u64::from(max_counts) * 1000 / k
    );
    Ok(())
}

/// Processor-in-the-loop with both wings (`dsa_firmware::pil`, two-wing run): per period
/// the host's command frames go through the command path, then each wing ticks on its
/// own stimulus record (left, then right, each timed alone), and both replies go back.
#[allow(clippy::too_many_arguments)]
fn run_pil_pair(
    out: &mut hio::HostStream,
    down: &semihost::File,
    up: &semihost::File,
    setup: &Setup,
    wings: &mut [dsa_firmware::control::wing::Wing; 2],
    log: &mut CommandLog,
    decoder: &mut Decoder<{ dsa_telemetry::MAX_PAYLOAD_LEN }>,
    counts_per_kinstr: u32,
) -> Result<(), &'static str> {
    for w in wings.iter() {
        let ready = Ready::of(w, log.accepted, log.rejected, counts_per_kinstr);
        if !up.write_all(&ready.to_bytes()) {
            return Err("write pil-up");
        }
    }
    let mut hdr = [0u8; pil::TICK_HEADER_LEN];
    let mut cmd = [0u8; pil::MAX_TICK_COMMAND_BYTES];
    let mut rec = [[0u8; STIMULUS_RECORD_LEN]; 2];
    let (mut total, mut max) = ([0u64; 2], [0u32; 2]);
    let (mut both_total, mut both_max) = (0u64, 0u32);
    for period in 0..setup.n_periods {
        if !down.read_exact(&mut hdr) {
            return Err("pil-down closed before the last period");
        }
        let n = pil::tick_command_bytes(&hdr).ok_or("too many command bytes in a period")?;
        if !down.read_exact(&mut cmd[..n]) {
            return Err("short period commands");
        }
        for r in decoder.feed(&cmd[..n]) {
            match r {
                Ok(frame) => {
                    commands::apply(wings, log, &frame);
                }
                Err(e) => log.reject(e),
            }
        }
        for r in rec.iter_mut() {
            if !down.read_exact(r) {
                return Err("pil-down closed before the last period");
            }
        }
        let mut tick = |i: usize| -> Result<Reply, &'static str> {
            let r = StimulusRecord::from_bytes(&rec[i]).ok_or("bad stimulus record")?;
            let t0 = cortex_m::peripheral::SYST::get_current();
            let o = wings[i].period(&PeriodInput {
                samples: r.samples(),
                supply_v: r.supply_v,
                diag_fault: false,
            });
            let dt = counts_since(t0);
            total[i] += u64::from(dt);
            max[i] = max[i].max(dt);
            Ok(Reply::of(period, &o, dt))
        };
        let replies = [tick(0)?, tick(1)?];
        let both = replies[0].tick_counts + replies[1].tick_counts;
        both_total += u64::from(both);
        both_max = both_max.max(both);
        let reply = pil::PairReply {
            wings: replies,
            accepted: log.accepted,
            rejected: log.rejected,
        };
        if !up.write_all(&reply.to_bytes()) {
            return Err("write pil-up");
        }
    }
    let k = u64::from(counts_per_kinstr.max(1));
    let n = u64::from(setup.n_periods.max(1));
    let _ = writeln!(
        out,
        "qemu board (pil, two wings): {} periods closed with the host plants; commands \
         {} accepted, {} rejected; instructions per control tick (control path): left \
         mean {} max {}, right mean {} max {}, both wings mean {} max {}",
        setup.n_periods,
        log.accepted,
        log.rejected,
        total[0] * 1000 / n / k,
        u64::from(max[0]) * 1000 / k,
        total[1] * 1000 / n / k,
        u64::from(max[1]) * 1000 / k,
        both_total * 1000 / n / k,
        u64::from(both_max) * 1000 / k
    );
    Ok(())
}

fn run() -> Result<(), &'static str> {
    let mut out = hio::hstdout().map_err(|_| "no semihosting stdout")?;
    let counts_per_kinstr = start_systick()?;

    let stim = semihost::File::open(b"stimulus.bin\0", semihost::MODE_RB)
        .ok_or("cannot open stimulus.bin")?;
    let res = semihost::File::open(b"qemu-out.bin\0", semihost::MODE_WB)
        .ok_or("cannot create qemu-out.bin")?;
    let mut tele = TelemetryOut::create()?;

    let mut hdr = [0u8; STIMULUS_HEADER_LEN];
    if !stim.read_exact(&mut hdr) {
        return Err("short stimulus header");
    }
    let hdr = StimulusHeader::from_bytes(&hdr).ok_or("bad stimulus magic")?;
    let mut wing = boot_wing(hdr.pwm_hz, Mode::Async).map_err(|_| "bad pwm_hz")?;
    // A bare controller on the same inputs, timed alone: the dsa-core share of the tick.
    let c = wing.controller().coefficients();
    let _ = writeln!(
        out,
        "qemu board: dSA biquad b0 {:08x} b1 {:08x} b2 {:08x} a1 {:08x} a2 {:08x}",
        c.b0.to_bits(),
        c.b1.to_bits(),
        c.b2.to_bits(),
        c.a1.to_bits(),
        c.a2.to_bits()
    );
    let mut bare = Controller::new(*wing.controller().config());
    bare.set_mode(Mode::Async);
    let mut core_counts: u64 = 0;

    let mut batch = [0u8; OUT_BATCH * OUTPUT_RECORD_LEN];
    let mut in_batch = 0usize;
    let mut total_counts: u64 = 0;
    let mut max_counts: u32 = 0;
    let mut rec = [0u8; STIMULUS_RECORD_LEN];
    for period in 0..hdr.n_periods {
        if !stim.read_exact(&mut rec) {
            return Err("short stimulus record");
        }
        let r = StimulusRecord::from_bytes(&rec).ok_or("bad stimulus record")?;
        let input = PeriodInput {
            samples: r.samples(),
            supply_v: r.supply_v,
            diag_fault: false,
        };
        let t0 = cortex_m::peripheral::SYST::get_current();
        let o = wing.period(&input);
        let dt = counts_since(t0);
        total_counts += u64::from(dt);
        max_counts = max_counts.max(dt);
        let t0 = cortex_m::peripheral::SYST::get_current();
        let b = bare.tick(&TickInput {
            sync_samples: r.samples(),
            supply_v: r.supply_v,
        });
        core_counts += u64::from(counts_since(t0));
        if b.tau_d.to_bits() != o.tick.tau_d.to_bits() {
            return Err("bare controller and control path disagree");
        }

        let bytes = report::output_record(period, &o).to_bytes();
        batch[in_batch * OUTPUT_RECORD_LEN..(in_batch + 1) * OUTPUT_RECORD_LEN]
            .copy_from_slice(&bytes);
        in_batch += 1;
        if in_batch == OUT_BATCH {
            if !res.write_all(&batch) {
                return Err("write qemu-out.bin");
            }
            in_batch = 0;
        }

        // Telemetry (outside the timed region), as the STM32G431's `end_period` builds it.
        tele.period(
            period,
            r.samples(),
            r.supply_v,
            wing.controller().mode(),
            &o,
        )?;
    }
    if !res.write_all(&batch[..in_batch * OUTPUT_RECORD_LEN]) {
        return Err("write qemu-out.bin");
    }
    let (tele_frames, tele_bytes) = tele.finish()?;
    stim.close();
    res.close();

    let n = u64::from(hdr.n_periods.max(1));
    // Instructions = counts · 1000 / counts_per_kinstr.
    let mean_instr = total_counts * 1000 / n / u64::from(counts_per_kinstr.max(1));
    let max_instr = u64::from(max_counts) * 1000 / u64::from(counts_per_kinstr.max(1));
    let core_instr = core_counts * 1000 / n / u64::from(counts_per_kinstr.max(1));
    let _ = writeln!(
        out,
        "qemu board: {} periods replayed; instructions per control tick (control path): \
         mean {} max {}; of which dsa-core Controller::tick alone: mean {} \
         (SysTick {} counts per 1000 instructions, calibrated)",
        hdr.n_periods, mean_instr, max_instr, core_instr, counts_per_kinstr
    );
    let _ = writeln!(
        out,
        "qemu board: telemetry: {tele_frames} Sample frames (every {} periods), \
         {tele_bytes} bytes to telemetry.bin",
        report::TELEMETRY_DECIMATION
    );
    Ok(())
}

/// The board's telemetry byte stream into `telemetry.bin`, as the STM32G431 sends it on
/// its UART: one `0x00` before the first frame (docs/telemetry.md), then a `Sample` frame
/// (running `seq`) per reported period (`report::TELEMETRY_DECIMATION`), built by
/// `report::telemetry_sample` from the last synchronised reading seen.
struct TelemetryOut {
    file: semihost::File,
    buf: [u8; TELEMETRY_BATCH * MAX_FRAME_LEN],
    len: usize,
    frames: u32,
    bytes: u64,
    seq: u16,
    last: TerminalSample,
}

impl TelemetryOut {
    fn create() -> Result<Self, &'static str> {
        let file = semihost::File::open(b"telemetry.bin\0", semihost::MODE_WB)
            .ok_or("cannot create telemetry.bin")?;
        Ok(TelemetryOut {
            file,
            buf: [0u8; TELEMETRY_BATCH * MAX_FRAME_LEN],
            len: 1,
            frames: 0,
            bytes: 0,
            seq: 0,
            last: TerminalSample::default(),
        })
    }

    /// Period `period`'s frame, if it is a reported one.
    fn period(
        &mut self,
        period: u32,
        samples: &[TerminalSample],
        supply_v: f32,
        mode: Mode,
        o: &PeriodOutput,
    ) -> Result<(), &'static str> {
        if let Some(last) = samples.last() {
            self.last = *last;
        }
        if !report::is_reported(period) {
            return Ok(());
        }
        let sample = report::telemetry_sample(WingId::Left, period, self.last, supply_v, mode, o);
        if self.buf.len() - self.len < MAX_FRAME_LEN {
            if !self.file.write_all(&self.buf[..self.len]) {
                return Err("write telemetry.bin");
            }
            self.bytes += self.len as u64;
            self.len = 0;
        }
        let frame = Frame::new(self.seq, Message::Sample(sample));
        self.seq = self.seq.wrapping_add(1);
        self.len += encode_into(&frame, &mut self.buf[self.len..])
            .map_err(|_| "telemetry frame does not fit")?;
        self.frames += 1;
        Ok(())
    }

    /// Flushes and closes the file: (frames, bytes).
    fn finish(mut self) -> Result<(u32, u64), &'static str> {
        if !self.file.write_all(&self.buf[..self.len]) {
            return Err("write telemetry.bin");
        }
        self.bytes += self.len as u64;
        self.file.close();
        Ok((self.frames, self.bytes))
    }
}

/// SysTick counts per 1000 instructions, measured on a loop of known length
/// (`cortex_m::asm::delay(2n)` runs n iterations of `subs; bne`, 2 instructions each,
/// on ARMv7-M). With `-icount shift=0` every instruction takes 1 ns of virtual time.
fn calibrate() -> u32 {
    const N: u32 = 1_000_000; // instructions in the loop
    let t0 = cortex_m::peripheral::SYST::get_current();
    cortex_m::asm::delay(N);
    let t1 = cortex_m::peripheral::SYST::get_current();
    let counts = t0.wrapping_sub(t1) & 0x00FF_FFFF;
    (u64::from(counts) * 1000 / u64::from(N)) as u32
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    let _ = hio::hstderr().map(|mut e| {
        let _ = writeln!(e, "qemu board panic: {info}");
    });
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

/// Semihosting file operations (ARM semihosting SYS_OPEN / READ / WRITE / CLOSE) and the
/// command line (SYS_GET_CMDLINE), which `cortex-m-semihosting` 0.5 exposes only as raw
/// calls.
mod semihost {
    /// Whether `word` is one of the space-separated words of the semihosting command line
    /// (QEMU: the `arg=` values of `-semihosting-config`, or the kernel name and
    /// `-append`).
    pub fn cmdline_has(word: &[u8]) -> bool {
        let mut buf = [0u8; 128];
        // SAFETY: SYS_GET_CMDLINE writes at most `buf.len()` bytes (NUL included) into
        // `buf`, which is exclusively borrowed for the call.
        #[allow(unsafe_code)]
        let r = unsafe { cortex_m_semihosting::syscall!(GET_CMDLINE, buf.as_mut_ptr(), buf.len()) };
        if r != 0 {
            return false;
        }
        let end = buf.iter().position(|&b| b == 0).unwrap_or(buf.len());
        buf[..end].split(|&b| b == b' ').any(|w| w == word)
    }

    /// `fopen` mode "rb".
    pub const MODE_RB: usize = 1;
    /// `fopen` mode "wb".
    pub const MODE_WB: usize = 5;

    /// An open host file.
    pub struct File(usize);

    impl File {
        /// Opens `name` (NUL-terminated) with a semihosting mode.
        pub fn open(name: &[u8], mode: usize) -> Option<Self> {
            let len = name.len().checked_sub(1)?;
            if name.last() != Some(&0) {
                return None;
            }
            // SAFETY: SYS_OPEN reads `len` bytes from `name`, which lives across the
            // call and is NUL-terminated as the call requires.
            #[allow(unsafe_code)]
            let fd = unsafe { cortex_m_semihosting::syscall!(OPEN, name.as_ptr(), mode, len) };
            if fd == usize::MAX {
                None
            } else {
                Some(Self(fd))
            }
        }

        /// Fills `buf` completely; false on end of file or error. A pipe may return
        /// fewer bytes than asked (SYS_READ returns how many were *not* read): the rest is
        /// read again; a call that reads nothing is end of file.
        pub fn read_exact(&self, buf: &mut [u8]) -> bool {
            let mut done = 0;
            while done < buf.len() {
                let want = buf.len() - done;
                // SAFETY: SYS_READ writes at most `want` bytes at `buf[done..]`, which is
                // exclusively borrowed for the call.
                #[allow(unsafe_code)]
                let not_read = unsafe {
                    cortex_m_semihosting::syscall!(READ, self.0, buf[done..].as_mut_ptr(), want)
                };
                if not_read >= want {
                    return false;
                }
                done += want - not_read;
            }
            true
        }

        /// Writes all of `buf`; false on error (SYS_WRITE returns how many bytes were not
        /// written; a call that writes nothing is an error).
        pub fn write_all(&self, buf: &[u8]) -> bool {
            let mut done = 0;
            while done < buf.len() {
                let want = buf.len() - done;
                // SAFETY: SYS_WRITE only reads `want` bytes from `buf[done..]`.
                #[allow(unsafe_code)]
                let not_written = unsafe {
                    cortex_m_semihosting::syscall!(WRITE, self.0, buf[done..].as_ptr(), want)
                };
                if not_written >= want {
                    return false;
                }
                done += want - not_written;
            }
            true
        }

        /// Closes the file.
        pub fn close(self) {
            // SAFETY: SYS_CLOSE takes the handle only; no memory is passed.
            #[allow(unsafe_code)]
            unsafe {
                cortex_m_semihosting::syscall!(CLOSE, self.0);
            }
        }
    }
}
