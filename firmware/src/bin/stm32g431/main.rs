//! dsa-wing firmware for the STM32G431 (Cortex-M4F at 170 MHz) with two TB9051FTG carriers.
//!
//! - TIM1 (left) / TIM8 (right): PWM on EN, coast off-time, direction on PWM1/PWM2, and
//!   CC4 triggers of the injected ADC conversions inside the coast window (`bridge`).
//! - ADC1 / ADC2: both motor terminals per trigger, plus the supply on ADC1 (`adc`).
//! - ADC1_2 interrupt (highest priority, alone at it): collects the samples of a period;
//!   after its last event it runs `control::Wing::period` (dsa-core `Controller::tick` and
//!   the fault logic) and writes the next period's compare values.
//! - Main loop (thread mode, below every interrupt): telemetry out and commands in over
//!   USART2 with DMA (`link`), watchdog feeding.
//!
//! Safety: reset state is coast (ENB is pulled high and EN low on the carriers; the firmware
//! drives ENB high before anything else). Any fault (DIAG low while enabled, supply out of
//! range, a controller fault, a missed deadline) coasts **both** wings at once (ENB high and
//! EN forced low). A panic or hard fault coasts both and waits for the independent watchdog;
//! after a watchdog reset the wings stay coasted until a mode command. Pin map and clock
//! tree: `firmware/README.md`.
#![no_std]
#![no_main]
#![deny(unsafe_code)]

mod adc;
mod bridge;
mod link;

use core::cell::RefCell;

use cortex_m::interrupt::{self as cs, Mutex};
use cortex_m_rt::{entry, exception, ExceptionFrame};
use dsa_core::controller::Mode;
use dsa_core::estimator::{TerminalSample, SYNC_MAX_SAMPLES};
use dsa_firmware::control::adc::AdcScale;
use dsa_firmware::control::commands::{self, CommandLog};
use dsa_firmware::control::timing::{EventKind, Schedule};
use dsa_firmware::control::wing::{PeriodInput, Wing};
use dsa_firmware::control::{boot_wing, report};
use dsa_telemetry::{encode_into, Decoder, FaultFlags, Frame, Message, Sample, Wing as WingId};
use stm32g4xx_hal::gpio::{GpioExt, Input, Output, PinState, PushPull, PB12, PB13, PB14, PB15};
use stm32g4xx_hal::pwr::{PwrExt, VoltageScale};
use stm32g4xx_hal::rcc::{Config, Enable, PllConfig, PllMDiv, PllNMul, PllRDiv, PllSrc, RccExt};
use stm32g4xx_hal::stm32::{self, interrupt, Interrupt, ADC1, ADC2, TIM1, TIM8};

/// PWM frequency (Hz). Any whole divisor of 170 MHz in 500..=20 000 works; the controller
/// and the timer are derived from it together.
const PWM_HZ: u32 = 2_000;
/// Mode after a normal power-up: the robot is untethered, so it starts flapping (the
/// controller's dSA law self-excites from the first back-EMF).
const BOOT_MODE: Mode = Mode::Async;
/// Watchdog reload: LSI 32 kHz / 4 = 8 kHz, 80 counts = 10 ms (20 PWM periods at 2 kHz).
const WATCHDOG_RELOAD: u16 = 80;
/// Counter ticks kept between "now" and the next ADC trigger when re-arming CC4 (≈ 1 µs).
const ARM_MARGIN_TICKS: u32 = 85;
/// Telemetry samples queued between the interrupt and the main loop.
const QUEUE_LEN: usize = 8;

/// Per-wing run-time state of the interrupt.
struct WingRt {
    wing: Wing,
    schedule: Schedule,
    next: usize,
    samples: [TerminalSample; SYNC_MAX_SAMPLES],
    n: usize,
    diag_fault: bool,
    faulted: bool,
    period: u32,
    last_terminals: TerminalSample,
}

impl WingRt {
    fn new(wing: Wing) -> Self {
        let schedule = wing.initial_schedule();
        Self {
            wing,
            schedule,
            next: 0,
            samples: [TerminalSample::default(); SYNC_MAX_SAMPLES],
            n: 0,
            diag_fault: false,
            faulted: false,
            period: 0,
            last_terminals: TerminalSample::default(),
        }
    }
}

/// A tiny FIFO of telemetry samples (interrupt → main loop).
struct Queue {
    items: [Option<Sample>; QUEUE_LEN],
    head: usize,
    len: usize,
    dropped: bool,
}

impl Queue {
    const fn new() -> Self {
        Self {
            items: [None; QUEUE_LEN],
            head: 0,
            len: 0,
            dropped: false,
        }
    }

    fn push(&mut self, s: Sample) {
        if self.len == QUEUE_LEN {
            self.dropped = true;
            return;
        }
        self.items[(self.head + self.len) % QUEUE_LEN] = Some(s);
        self.len += 1;
    }

    fn pop(&mut self) -> Option<Sample> {
        if self.len == 0 {
            return None;
        }
        let s = self.items[self.head].take();
        self.head = (self.head + 1) % QUEUE_LEN;
        self.len -= 1;
        s
    }
}

/// Everything the ADC interrupt owns; the main loop borrows it in short critical sections.
struct Shared {
    wings: [WingRt; 2],
    tim1: TIM1,
    tim8: TIM8,
    adc1: ADC1,
    adc2: ADC2,
    enb_left: PB12<Output<PushPull>>,
    enb_right: PB14<Output<PushPull>>,
    diag_left: PB13<Input>,
    diag_right: PB15<Input>,
    scale: AdcScale,
    supply_v: f32,
    forced_coast: bool,
    queue: Queue,
    ticks: u32,
}

/// The state lives in a `singleton!` (zero-initialised `.bss`, no flash image) and is
/// reached through this pointer-sized slot.
static SHARED: Mutex<RefCell<Option<&'static mut Shared>>> = Mutex::new(RefCell::new(None));

impl Shared {
    fn tim(&self, w: usize) -> &stm32::tim1::RegisterBlock {
        if w == 0 {
            &self.tim1
        } else {
            &self.tim8
        }
    }

    /// Both bridges to coast now: ENB high first (the driver's own disable), then EN low.
    fn coast_both(&mut self) {
        self.enb_left.set_high();
        self.enb_right.set_high();
        bridge::force_coast(&self.tim1);
        bridge::force_coast(&self.tim8);
        self.forced_coast = true;
    }

    fn release_both(&mut self) {
        bridge::release(&self.tim1);
        bridge::release(&self.tim8);
        self.enb_left.set_low();
        self.enb_right.set_low();
        self.forced_coast = false;
    }

    fn on_adc(&mut self) {
        if adc::take_jeos(&self.adc1) {
            let (r1, r2) = (adc::data(&self.adc1, 0), adc::data(&self.adc1, 1));
            self.supply_v = self.scale.volts(adc::data(&self.adc1, 2));
            self.on_event(0, r1, r2);
        }
        if adc::take_jeos(&self.adc2) {
            let (r1, r2) = (adc::data(&self.adc2, 0), adc::data(&self.adc2, 1));
            self.on_event(1, r1, r2);
        }
    }

    fn on_event(&mut self, w: usize, raw1: u16, raw2: u16) {
        let diag_low = if w == 0 {
            self.diag_left.is_low()
        } else {
            self.diag_right.is_low()
        };
        let forced = self.forced_coast;
        let scale = self.scale;
        let rt = &mut self.wings[w];
        if rt.next == 0 {
            // First trigger of the period: the update event that started it is past.
            let tim = if w == 0 { &*self.tim1 } else { &*self.tim8 };
            bridge::clear_update(tim);
        }
        match rt.schedule.get(rt.next).map(|(_, k)| k) {
            // DIAG is low whenever the outputs are disabled: only a low during the drive
            // window with the driver enabled is a fault.
            Some(EventKind::DiagCheck) => rt.diag_fault |= diag_low && !forced,
            Some(EventKind::Sample(_)) => {
                if rt.n < SYNC_MAX_SAMPLES {
                    rt.samples[rt.n] = TerminalSample {
                        v1: scale.volts(raw1),
                        v2: scale.volts(raw2),
                    };
                    rt.n += 1;
                }
            }
            Some(EventKind::SupplyOnly) | None => {}
        }
        rt.next += 1;
        if let Some((t, _)) = rt.schedule.get(rt.next) {
            let tim = if w == 0 { &*self.tim1 } else { &*self.tim8 };
            if bridge::count(tim) + ARM_MARGIN_TICKS < t {
                bridge::arm_event(tim, t);
                return;
            }
            // Too late for the remaining samples of this period: tick with what we have.
        }
        self.end_period(w);
    }

    fn end_period(&mut self, w: usize) {
        let overrun = bridge::update_pending(self.tim(w));
        let supply_v = self.supply_v;
        let rt = &mut self.wings[w];
        let input = PeriodInput {
            samples: &rt.samples[..rt.n],
            supply_v,
            diag_fault: rt.diag_fault,
        };
        let out = rt.wing.period(&input);
        if rt.n > 0 {
            rt.last_terminals = rt.samples[rt.n - 1];
        }
        rt.faulted = !out.faults.is_empty() || overrun;
        let mut faults = out.faults;
        if overrun {
            faults.insert(FaultFlags::TELEMETRY_OVERRUN);
        }
        let sample = report::is_reported(rt.period).then(|| {
            let mut s = report::telemetry_sample(
                if w == 0 { WingId::Left } else { WingId::Right },
                rt.period,
                rt.last_terminals,
                supply_v,
                rt.wing.controller().mode(),
                &out,
            );
            s.faults = faults;
            s
        });
        rt.schedule = out.schedule;
        rt.next = 0;
        rt.n = 0;
        rt.diag_fault = false;
        rt.period = rt.period.wrapping_add(1);
        let timing = *rt.wing.timing();

        let any = self.wings[0].faulted || self.wings[1].faulted;
        if any && !self.forced_coast {
            self.coast_both();
        } else if !any && self.forced_coast {
            self.release_both();
        }
        let first = out.schedule.get(0).map_or(0, |(t, _)| t);
        bridge::write_period(self.tim(w), &timing, &out.setting, first);
        if let Some(s) = sample {
            self.queue.push(s);
        }
        self.ticks = self.ticks.wrapping_add(1);
    }
}

#[interrupt]
fn ADC1_2() {
    cs::free(|c| {
        if let Some(s) = SHARED.borrow(c).borrow_mut().as_mut() {
            s.on_adc();
        }
    });
}

#[entry]
fn main() -> ! {
    let dp = stm32::Peripherals::take().unwrap_or_else(|| halt());
    let watchdog_reset = dp.RCC.csr().read().iwdgrstf().bit_is_set();
    dp.RCC.csr().modify(|_, w| w.rmvf().set_bit());

    // 170 MHz: HSI16 / M 4 = 4 MHz × N 85 = 340 MHz VCO / R 2. Range 1 boost mode is
    // required above 150 MHz; the HAL sets the flash wait states.
    let pwr = dp
        .PWR
        .constrain()
        .vos(VoltageScale::Range1 { enable_boost: true })
        .freeze();
    let pll = PllConfig {
        mux: PllSrc::HSI,
        m: PllMDiv::DIV_4,
        n: PllNMul::MUL_85,
        r: Some(PllRDiv::DIV_2),
        q: None,
        p: None,
    };
    let mut rcc = dp
        .RCC
        .constrain()
        .freeze(Config::pll().pll_cfg(pll).boost(true), pwr);

    let gpioa = dp.GPIOA.split(&mut rcc);
    let gpiob = dp.GPIOB.split(&mut rcc);
    // Coast first: ENB high on both carriers.
    let enb_left = gpiob.pb12.into_push_pull_output_in_state(PinState::High);
    let enb_right = gpiob.pb14.into_push_pull_output_in_state(PinState::High);
    let diag_left = gpiob.pb13.into_pull_up_input();
    let diag_right = gpiob.pb15.into_pull_up_input();
    // Timer outputs.
    let _en_l = gpioa.pa8.into_alternate::<6>();
    let _pwm1_l = gpioa.pa9.into_alternate::<6>();
    let _pwm2_l = gpioa.pa10.into_alternate::<6>();
    let _en_r = gpiob.pb3.into_alternate::<4>();
    let _pwm1_r = gpiob.pb4.into_alternate::<4>();
    let _pwm2_r = gpiob.pb5.into_alternate::<3>();
    // Analog inputs.
    let _out1_l = gpioa.pa0.into_analog();
    let _out2_l = gpioa.pa1.into_analog();
    let _vs = gpiob.pb1.into_analog();
    let _out1_r = gpioa.pa6.into_analog();
    let _out2_r = gpioa.pa7.into_analog();

    let mode = if watchdog_reset { Mode::Off } else { BOOT_MODE };
    let mut wings = [
        boot_wing(PWM_HZ, mode).unwrap_or_else(|_| halt()),
        boot_wing(PWM_HZ, mode).unwrap_or_else(|_| halt()),
    ];
    if watchdog_reset {
        for w in &mut wings {
            w.latch_fault(FaultFlags::WATCHDOG_RESET);
        }
    }
    let timing = *wings[0].timing();
    let rts = wings.map(WingRt::new);

    TIM1::enable(&mut rcc);
    TIM8::enable(&mut rcc);
    let first = |rt: &WingRt| rt.schedule.get(0).map_or(0, |(t, _)| t);
    bridge::setup(&dp.TIM1, &timing, bridge::Outputs::Main, first(&rts[0]));
    bridge::setup(
        &dp.TIM8,
        &timing,
        bridge::Outputs::Complementary,
        first(&rts[1]),
    );

    stm32::ADC12_COMMON::enable(&mut rcc);
    adc::setup_common(&dp.ADC12_COMMON);
    adc::setup(&dp.ADC1, &[1, 2, 12], adc::JEXTSEL_TIM1_CC4);
    adc::setup(&dp.ADC2, &[3, 4], adc::JEXTSEL_TIM8_CC4);

    // Telemetry link.
    let _tx = gpioa.pa2.into_alternate::<7>();
    let _rx = gpioa.pa3.into_alternate::<7>();
    stm32::USART2::enable(&mut rcc);
    link::setup_usart(&dp.USART2, rcc.clocks.apb1_clk.raw());
    let tdr = dp.USART2.tdr().as_ptr() as u32;
    let rdr = dp.USART2.rdr().as_ptr() as u32;
    stm32::DMA1::enable(&mut rcc);
    stm32::DMAMUX::enable(&mut rcc);
    let tx_buf = cortex_m::singleton!(: [u8; dsa_telemetry::MAX_FRAME_LEN * 2] =
        [0; dsa_telemetry::MAX_FRAME_LEN * 2])
    .unwrap_or_else(|| halt());
    let rx_buf =
        cortex_m::singleton!(: [u8; link::RX_LEN] = [0; link::RX_LEN]).unwrap_or_else(|| halt());
    let mut link = link::Link::new(dp.DMA1, &dp.DMAMUX, tdr, rdr, tx_buf, rx_buf);

    let tim1 = dp.TIM1;
    let tim8 = dp.TIM8;
    let shared = cortex_m::singleton!(: Shared = Shared {
            wings: rts,
            tim1,
            tim8,
            adc1: dp.ADC1,
            adc2: dp.ADC2,
            enb_left,
            enb_right,
            diag_left,
            diag_right,
            scale: AdcScale::board(),
            supply_v: 0.0,
            forced_coast: true,
            queue: Queue::new(),
            ticks: 0,
    })
    .unwrap_or_else(|| halt());
    cs::free(|c| {
        SHARED.borrow(c).replace(Some(shared));
    });

    let iwdg = dp.IWDG;
    watchdog_start(&iwdg);

    // SAFETY: unmasking the ADC interrupt is what starts the control path; its handler
    // only touches `SHARED` inside a critical section, and no critical section elsewhere
    // relies on the interrupt staying masked.
    #[allow(unsafe_code)]
    unsafe {
        cortex_m::peripheral::NVIC::unmask(Interrupt::ADC1_2);
    }
    cs::free(|c| {
        if let Some(s) = SHARED.borrow(c).borrow_mut().as_mut() {
            // Enable the drivers (EN is still low: coast until the controller drives) and
            // start the timers, the right wing half a period behind the left one.
            s.release_both();
            bridge::start(&s.tim1, 0);
            bridge::start(&s.tim8, (timing.period_ticks() / 2) as u16);
        }
    });

    let mut decoder: Decoder<{ dsa_telemetry::MAX_PAYLOAD_LEN }> = Decoder::new();
    let mut log = CommandLog::default();
    let mut status_due = false;
    let mut seq: u16 = 0;
    let mut last_ticks = 0u32;
    loop {
        // Commands in: decoded outside the critical section, applied inside it whole.
        link.poll_rx(|bytes| {
            for r in decoder.feed(bytes) {
                match r {
                    Ok(frame) => {
                        cs::free(|c| {
                            if let Some(s) = SHARED.borrow(c).borrow_mut().as_mut() {
                                let mut w = [s.wings[0].wing, s.wings[1].wing];
                                if commands::apply(&mut w, &mut log, &frame)
                                    == commands::Outcome::Applied
                                {
                                    s.wings[0].wing = w[0];
                                    s.wings[1].wing = w[1];
                                }
                            }
                        });
                    }
                    Err(e) => log.reject(e),
                }
                status_due = true;
            }
        });

        // Telemetry out.
        if link.tx_idle() {
            let msg = if status_due {
                status_due = false;
                Some(Message::Status(log.status()))
            } else {
                cs::free(|c| {
                    SHARED
                        .borrow(c)
                        .borrow_mut()
                        .as_mut()
                        .and_then(|s| s.queue.pop())
                        .map(Message::Sample)
                })
            };
            if let Some(m) = msg {
                let frame = Frame::new(seq, m);
                seq = seq.wrapping_add(1);
                link.send(|buf| encode_into(&frame, buf).unwrap_or(0));
            }
        }

        // Feed the watchdog only while the control interrupt keeps ticking.
        let ticks = cs::free(|c| SHARED.borrow(c).borrow().as_ref().map_or(0, |s| s.ticks));
        if ticks != last_ticks {
            last_ticks = ticks;
            iwdg.kr().write(|w| w.key().feed());
        }
    }
}

/// Starts the independent watchdog (it cannot be stopped until reset).
fn watchdog_start(iwdg: &stm32::IWDG) {
    iwdg.kr().write(|w| w.key().start());
    iwdg.kr().write(|w| w.key().unlock());
    iwdg.pr().write(|w| w.pr().divide_by4());
    iwdg.rlr().write(|w| w.rl().set(WATCHDOG_RELOAD));
    while iwdg.sr().read().bits() != 0 {}
    iwdg.kr().write(|w| w.key().feed());
}

/// Both bridges to coast without any state: ENB high (PB12, PB14) through the GPIO set
/// register, then the timers' main output enable off (all outputs to their low idle
/// level). Used by the panic and hard-fault handlers.
fn emergency_coast() {
    // SAFETY: the panic / fault path owns the machine from here on; the writes are single
    // atomic register stores (GPIOB BSRR set bits, BDTR.MOE clear) that are correct
    // whatever state the rest of the firmware left these peripherals in.
    #[allow(unsafe_code)]
    unsafe {
        let gpiob = &*stm32::GPIOB::ptr();
        gpiob.bsrr().write(|w| w.bs12().set_bit().bs14().set_bit());
        bridge::outputs_off(&*stm32::TIM1::ptr());
        bridge::outputs_off(&*stm32::TIM8::ptr());
    }
}

/// Coasts and waits for the watchdog (or, before it runs, forever in coast).
fn halt() -> ! {
    emergency_coast();
    loop {
        cortex_m::asm::nop();
    }
}

#[panic_handler]
fn panic(_info: &core::panic::PanicInfo) -> ! {
    halt()
}

#[exception]
#[allow(unsafe_code)]
unsafe fn HardFault(_frame: &ExceptionFrame) -> ! {
    halt()
}
