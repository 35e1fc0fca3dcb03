//! QEMU board (mps2-an386: Cortex-M4 with FPU, semihosting).
//!
//! Replays a terminal-voltage stimulus through the firmware's control path — the same
//! `control::Wing::period` the STM32G431's ADC interrupt calls — on the real instruction
//! set, writes one output record per period and reports instructions per control tick.
//!
//! Files (semihosting, relative to QEMU's working directory): reads `stimulus.bin`, writes
//! `qemu-out.bin` (formats in `dsa_firmware::stimulus`). Run with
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
use dsa_firmware::control::{boot_wing, report, wing::PeriodInput};
use dsa_firmware::stimulus::{
    StimulusHeader, StimulusRecord, OUTPUT_RECORD_LEN, STIMULUS_HEADER_LEN, STIMULUS_RECORD_LEN,
};

/// Output records buffered per semihosting write.
const OUT_BATCH: usize = 64;

#[entry]
fn main() -> ! {
    let code = match run() {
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

fn run() -> Result<(), &'static str> {
    let mut out = hio::hstdout().map_err(|_| "no semihosting stdout")?;
    let mut cp = cortex_m::Peripherals::take().ok_or("core peripherals taken")?;
    // SysTick on the core clock, free-running over its 24 bits.
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(0x00FF_FFFF);
    cp.SYST.clear_current();
    cp.SYST.enable_counter();

    let counts_per_kinstr = calibrate();

    let stim = semihost::File::open(b"stimulus.bin\0", semihost::MODE_RB)
        .ok_or("cannot open stimulus.bin")?;
    let res = semihost::File::open(b"qemu-out.bin\0", semihost::MODE_WB)
        .ok_or("cannot create qemu-out.bin")?;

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
        let t1 = cortex_m::peripheral::SYST::get_current();
        let dt = t0.wrapping_sub(t1) & 0x00FF_FFFF;
        total_counts += u64::from(dt);
        max_counts = max_counts.max(dt);
        let t0 = cortex_m::peripheral::SYST::get_current();
        let b = bare.tick(&TickInput {
            sync_samples: r.samples(),
            supply_v: r.supply_v,
        });
        let t1 = cortex_m::peripheral::SYST::get_current();
        core_counts += u64::from(t0.wrapping_sub(t1) & 0x00FF_FFFF);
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
    }
    if !res.write_all(&batch[..in_batch * OUTPUT_RECORD_LEN]) {
        return Err("write qemu-out.bin");
    }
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
    Ok(())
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

/// Semihosting file operations (ARM semihosting SYS_OPEN / READ / WRITE / CLOSE), which
/// `cortex-m-semihosting` 0.5 exposes only as raw calls.
mod semihost {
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

        /// Fills `buf` completely; false on end of file or error.
        pub fn read_exact(&self, buf: &mut [u8]) -> bool {
            // SAFETY: SYS_READ writes at most `buf.len()` bytes into `buf`, which is
            // exclusively borrowed for the call.
            #[allow(unsafe_code)]
            let not_read = unsafe {
                cortex_m_semihosting::syscall!(READ, self.0, buf.as_mut_ptr(), buf.len())
            };
            not_read == 0
        }

        /// Writes all of `buf`; false on error.
        pub fn write_all(&self, buf: &[u8]) -> bool {
            if buf.is_empty() {
                return true;
            }
            // SAFETY: SYS_WRITE only reads `buf.len()` bytes from `buf`.
            #[allow(unsafe_code)]
            let not_written =
                unsafe { cortex_m_semihosting::syscall!(WRITE, self.0, buf.as_ptr(), buf.len()) };
            not_written == 0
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
