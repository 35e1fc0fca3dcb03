//! PWM timer arithmetic and the per-period event schedule.
//!
//! The advanced timer (TIM1 / TIM8) counts up from 0 to `arr` and wraps (edge-aligned),
//! so one PWM period is `arr + 1` counter ticks of `1 / counter_hz`. Channel 1 (EN) is
//! high while `CNT < CCR1`: that is the drive part of the period, the rest is coast.
//! Channel 4 triggers the injected ADC conversions: every entry of a [`Schedule`] is one
//! CC4 match, and the last one ends the period's work with the control tick.

use dsa_core::estimator::{SamplePlan, SYNC_MAX_SAMPLES};
use dsa_core::mapper::{BridgeCommand, Direction};

/// Lowest PWM frequency supported (Hz).
pub const PWM_HZ_MIN: u32 = 500;
/// Highest PWM frequency supported (Hz): the TB9051FTG is specified to 20 kHz.
pub const PWM_HZ_MAX: u32 = 20_000;

/// Why a timer setting was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum TimingError {
    /// `pwm_hz` outside [`PWM_HZ_MIN`]..=[`PWM_HZ_MAX`].
    PwmOutOfRange,
    /// The timer clock does not divide into a whole number of ticks per period.
    NotExact,
}

/// Prescaler and auto-reload of an up-counting advanced timer for one PWM frequency.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PwmTiming {
    /// Value for `PSC` (counter clock = timer clock / (psc + 1)).
    pub psc: u16,
    /// Value for `ARR` (period = arr + 1 ticks).
    pub arr: u16,
    /// Counter clock (Hz).
    pub counter_hz: u32,
    /// `counter_hz` as `f32` (kept so the per-period path does no conversion).
    counter_hz_f32: f32,
}

impl PwmTiming {
    /// The smallest prescaler that keeps `arr` within 16 bits (the finest duty resolution).
    /// The period must be a whole number of counter ticks so that the controller's period
    /// and the timer's agree exactly.
    ///
    /// 170 MHz, 2 kHz: psc 1, 42 500 ticks of 85 MHz. 170 MHz, 20 kHz: psc 0, 8 500 ticks.
    pub fn new(timer_clock_hz: u32, pwm_hz: u32) -> Result<Self, TimingError> {
        if !(PWM_HZ_MIN..=PWM_HZ_MAX).contains(&pwm_hz) {
            return Err(TimingError::PwmOutOfRange);
        }
        let ticks_total = timer_clock_hz / pwm_hz;
        if ticks_total * pwm_hz != timer_clock_hz {
            return Err(TimingError::NotExact);
        }
        let mut div = ticks_total.div_ceil(65_536).max(1);
        while div <= 65_536 {
            if ticks_total.is_multiple_of(div) {
                let period = ticks_total / div;
                let counter_hz = timer_clock_hz / div;
                return Ok(Self {
                    psc: (div - 1) as u16,
                    arr: (period - 1) as u16,
                    counter_hz,
                    counter_hz_f32: counter_hz as f32,
                });
            }
            div += 1;
        }
        Err(TimingError::NotExact)
    }

    /// Counter ticks per PWM period.
    pub fn period_ticks(&self) -> u32 {
        u32::from(self.arr) + 1
    }

    /// The PWM period (s) as the controller must see it.
    pub fn period_s(&self) -> f32 {
        (f64::from(self.period_ticks()) / f64::from(self.counter_hz)) as f32
    }

    /// Drive ticks for a duty fraction (rounded, clamped to `0..=period_ticks`).
    pub fn duty_ticks(&self, duty: f32) -> u32 {
        let x = duty * (self.period_ticks() as f32) + 0.5;
        if x.is_nan() || x < 0.0 {
            return 0;
        }
        (x as u32).min(self.period_ticks())
    }

    /// The PWM frequency (Hz).
    pub fn pwm_hz(&self) -> f32 {
        (f64::from(self.counter_hz) / f64::from(self.period_ticks())) as f32
    }

    /// A time from the period start (s), rounded to counter ticks and clamped to the
    /// period. Non-finite or negative times give 0.
    pub fn ticks(&self, t_s: f32) -> u32 {
        let x = t_s * self.counter_hz_f32 + 0.5;
        if x.is_nan() || x < 0.0 {
            return 0;
        }
        let t = x as u32; // saturating float-to-int cast
        t.min(self.period_ticks())
    }
}

/// The three compare values of one wing for one period (what TIM1/TIM8 CCR1..3 get).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BridgeSetting {
    /// CCR1 (EN): drive for `en_ticks` from the period start, then coast. `0` is coast all
    /// period, `period_ticks` is enabled all period.
    pub en_ticks: u32,
    /// PWM1 level for the whole period.
    pub pwm1_high: bool,
    /// PWM2 level for the whole period.
    pub pwm2_high: bool,
}

impl BridgeSetting {
    /// Coast: EN low all period, both direction inputs low. The reset and fault state.
    pub const COAST: Self = Self {
        en_ticks: 0,
        pwm1_high: false,
        pwm2_high: false,
    };

    /// Maps a dsa-core bridge command onto the TB9051FTG inputs:
    /// forward = PWM1 high / PWM2 low (OUT1 to Vs), reverse the opposite, brake = enabled
    /// with both low (both low-side switches on), coast = disabled.
    pub fn from_command(cmd: &BridgeCommand, timing: &PwmTiming) -> Self {
        match *cmd {
            BridgeCommand::Coast => Self::COAST,
            BridgeCommand::Brake => Self {
                en_ticks: timing.period_ticks(),
                pwm1_high: false,
                pwm2_high: false,
            },
            BridgeCommand::Drive { direction, duty } => {
                let en_ticks = timing.duty_ticks(duty);
                if en_ticks == 0 {
                    return Self::COAST;
                }
                let forward = matches!(direction, Direction::Forward);
                Self {
                    en_ticks,
                    pwm1_high: forward,
                    pwm2_high: !forward,
                }
            }
        }
    }

    /// CCR value for a direction channel: 0 is low all period, `period_ticks` high.
    pub fn level_ticks(high: bool, timing: &PwmTiming) -> u32 {
        if high {
            timing.period_ticks()
        } else {
            0
        }
    }
}

/// What one CC4 match of the period is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum EventKind {
    /// Middle of the drive window: read DIAG (it is only meaningful while enabled) and
    /// convert the supply.
    DiagCheck,
    /// Synchronised back-EMF sample number `n` of the plan (both terminals + supply).
    Sample(u8),
    /// No window this period: convert the supply only, late in the period, so that the
    /// control tick still runs once per period.
    SupplyOnly,
}

/// Maximum events per period: the DIAG check plus every synchronised sample.
pub const MAX_EVENTS: usize = SYNC_MAX_SAMPLES + 1;

/// Timing limits of the schedule.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ScheduleLimits {
    /// Shortest drive window in which DIAG is checked (s): the driver needs time after EN
    /// rises before DIAG is valid, and the check must land inside the window.
    pub diag_min_on_s: f32,
    /// Minimum spacing of two CC4 events (s): one injected sequence (3 conversions) plus
    /// the interrupt that re-arms CC4.
    pub min_event_gap_s: f32,
    /// Time kept free at the period end (s) for the control tick.
    pub end_guard_s: f32,
}

impl Default for ScheduleLimits {
    fn default() -> Self {
        Self {
            diag_min_on_s: 40e-6,
            min_event_gap_s: 3e-6,
            end_guard_s: 10e-6,
        }
    }
}

/// [`ScheduleLimits`] converted to counter ticks once, off the per-period path.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TickLimits {
    diag_min_on: u32,
    gap: u32,
    last_allowed: u32,
}

impl TickLimits {
    /// Converts the limits for `timing`.
    pub fn new(limits: &ScheduleLimits, timing: &PwmTiming) -> Self {
        Self {
            diag_min_on: timing.ticks(limits.diag_min_on_s).max(1),
            gap: timing.ticks(limits.min_event_gap_s).max(1),
            last_allowed: timing
                .period_ticks()
                .saturating_sub(timing.ticks(limits.end_guard_s)),
        }
    }
}

/// The CC4 events of one period, in counter ticks from the period start, increasing.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Schedule {
    ticks: [u32; MAX_EVENTS],
    kinds: [EventKind; MAX_EVENTS],
    len: u8,
}

impl Schedule {
    /// Builds the schedule of a period from its bridge setting and the controller's plan.
    /// Samples closer than `min_event_gap_s` to the previous event, or after the end guard,
    /// are dropped (the estimator then averages fewer samples). Never empty.
    pub fn build(
        setting: &BridgeSetting,
        plan: &SamplePlan,
        timing: &PwmTiming,
        limits: &TickLimits,
    ) -> Self {
        let mut s = Self {
            ticks: [0; MAX_EVENTS],
            kinds: [EventKind::SupplyOnly; MAX_EVENTS],
            len: 0,
        };
        let last_allowed = limits.last_allowed;
        let gap = limits.gap;
        if setting.en_ticks >= limits.diag_min_on {
            s.push(setting.en_ticks / 2, EventKind::DiagCheck);
        }
        let count = usize::from(plan.count).min(SYNC_MAX_SAMPLES);
        for i in 0..count {
            let t = timing.ticks(plan.first_offset_s + i as f32 * plan.spacing_s);
            let after_prev = match s.last() {
                Some(prev) => t >= prev + gap,
                None => true,
            };
            // A sample must lie in the coast window: EN low from en_ticks on.
            // Brake and full drive have no coast window: EN is high all period.
            let in_coast = t >= setting.en_ticks && setting.en_ticks < timing.period_ticks();
            if after_prev && in_coast && t <= last_allowed {
                s.push(t, EventKind::Sample(i as u8));
            }
        }
        if !s.has_tick_event() {
            s.push(
                last_allowed.max(s.last().map_or(0, |p| p + gap)),
                EventKind::SupplyOnly,
            );
        }
        s
    }

    fn push(&mut self, t: u32, kind: EventKind) {
        let i = usize::from(self.len);
        if i < MAX_EVENTS {
            self.ticks[i] = t;
            self.kinds[i] = kind;
            self.len += 1;
        }
    }

    fn last(&self) -> Option<u32> {
        self.len.checked_sub(1).map(|i| self.ticks[usize::from(i)])
    }

    /// The schedule ends with an event after which the tick may run: a sample or the
    /// supply-only conversion (a lone DIAG check in mid-drive is too early).
    fn has_tick_event(&self) -> bool {
        self.len > 0 && !matches!(self.kinds[usize::from(self.len - 1)], EventKind::DiagCheck)
    }

    /// Number of events.
    pub fn len(&self) -> usize {
        usize::from(self.len)
    }

    /// Never true (a schedule always has its tick event); for completeness.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// Event `i`: (counter ticks from the period start, kind).
    pub fn get(&self, i: usize) -> Option<(u32, EventKind)> {
        if i < self.len() {
            Some((self.ticks[i], self.kinds[i]))
        } else {
            None
        }
    }

    /// Number of synchronised samples in the schedule.
    pub fn sample_count(&self) -> usize {
        self.kinds[..self.len()]
            .iter()
            .filter(|k| matches!(k, EventKind::Sample(_)))
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn timing_2khz_and_20khz_at_170mhz() {
        let t = PwmTiming::new(170_000_000, 2_000).unwrap();
        assert_eq!((t.psc, t.arr, t.counter_hz), (1, 42_499, 85_000_000));
        assert_eq!(t.period_s(), 5e-4);
        let t = PwmTiming::new(170_000_000, 20_000).unwrap();
        assert_eq!((t.psc, t.arr), (0, 8_499));
        assert_eq!(
            PwmTiming::new(170_000_000, 25_000),
            Err(TimingError::PwmOutOfRange)
        );
        assert_eq!(
            PwmTiming::new(170_000_000, 3_001),
            Err(TimingError::NotExact)
        );
    }

    #[test]
    fn ticks_round_and_clamp() {
        let t = PwmTiming::new(170_000_000, 2_000).unwrap();
        assert_eq!(t.ticks(0.0), 0);
        assert_eq!(t.ticks(-1.0), 0);
        assert_eq!(t.ticks(f32::NAN), 0);
        assert_eq!(t.ticks(1.0), t.period_ticks());
        assert_eq!(t.ticks(1e-6), 85);
    }

    #[test]
    fn commands_map_to_tb9051_inputs() {
        let t = PwmTiming::new(170_000_000, 2_000).unwrap();
        let fwd = BridgeSetting::from_command(
            &BridgeCommand::Drive {
                direction: Direction::Forward,
                duty: 0.5,
            },
            &t,
        );
        assert_eq!(
            fwd,
            BridgeSetting {
                en_ticks: 21_250,
                pwm1_high: true,
                pwm2_high: false
            }
        );
        let rev = BridgeSetting::from_command(
            &BridgeCommand::Drive {
                direction: Direction::Reverse,
                duty: 0.5,
            },
            &t,
        );
        assert!(!rev.pwm1_high && rev.pwm2_high);
        let brake = BridgeSetting::from_command(&BridgeCommand::Brake, &t);
        assert_eq!(brake.en_ticks, t.period_ticks());
        assert!(!brake.pwm1_high && !brake.pwm2_high);
        assert_eq!(
            BridgeSetting::from_command(&BridgeCommand::Coast, &t),
            BridgeSetting::COAST
        );
    }

    #[test]
    fn schedule_has_diag_then_samples_in_coast() {
        let t = PwmTiming::new(170_000_000, 2_000).unwrap();
        let set = BridgeSetting {
            en_ticks: 21_250,
            pwm1_high: true,
            pwm2_high: false,
        };
        let plan = SamplePlan {
            first_offset_s: 300e-6,
            spacing_s: 10e-6,
            count: 3,
        };
        let s = Schedule::build(
            &set,
            &plan,
            &t,
            &TickLimits::new(&ScheduleLimits::default(), &t),
        );
        assert_eq!(s.len(), 4);
        assert_eq!(s.get(0), Some((10_625, EventKind::DiagCheck)));
        assert_eq!(s.get(1), Some((25_500, EventKind::Sample(0))));
        assert_eq!(s.get(3), Some((27_200, EventKind::Sample(2))));
        assert_eq!(s.sample_count(), 3);
    }

    #[test]
    fn schedule_without_window_still_ticks() {
        let t = PwmTiming::new(170_000_000, 2_000).unwrap();
        let plan = SamplePlan {
            first_offset_s: 0.0,
            spacing_s: 0.0,
            count: 0,
        };
        let brake = BridgeSetting::from_command(&BridgeCommand::Brake, &t);
        let s = Schedule::build(
            &brake,
            &plan,
            &t,
            &TickLimits::new(&ScheduleLimits::default(), &t),
        );
        assert_eq!(s.len(), 2);
        assert_eq!(s.get(1).unwrap().1, EventKind::SupplyOnly);
        assert!(s.get(1).unwrap().0 < t.period_ticks());
        // Samples inside the drive window are never taken.
        let set = BridgeSetting {
            en_ticks: 30_000,
            pwm1_high: true,
            pwm2_high: false,
        };
        let plan = SamplePlan {
            first_offset_s: 100e-6,
            spacing_s: 10e-6,
            count: 2,
        };
        let s = Schedule::build(
            &set,
            &plan,
            &t,
            &TickLimits::new(&ScheduleLimits::default(), &t),
        );
        assert_eq!(s.sample_count(), 0);
    }
}
