//! Back-EMF speed estimation from the motor's terminal voltages.
//!
//! The wing's velocity is never measured by an encoder: while the bridge is in coast (its
//! outputs high-impedance) the winding current decays through the body diodes in a few µs
//! and the terminals then show the back-EMF `E = Ke·ω` (output-shaft referred). Two
//! methods turn samples of the two terminal voltages `OUT1`, `OUT2` into `ω`:
//!
//! - **Free-running** ([`FreeRunningConfig`], the paper's method): the ADC samples the
//!   differential voltage at a fixed rate (10 kHz) unsynchronised to the PWM (2 kHz);
//!   samples whose magnitude exceeds a threshold (8 V) are "PWM on" (or diode clamp) and
//!   are dropped; the gaps are bridged by linear interpolation. The estimate used once per
//!   control period is the mean of the valid samples of that period; with none, the last
//!   valid value is held (and reported stale after `max_gap_s`). [`reconstruct`] gives
//!   the paper's interpolated signal offline.
//! - **Synchronised** ([`SyncConfig`], as in VESC or ST's six-step firmware): the PWM
//!   timer triggers one or several conversions inside the coast window after a blanking
//!   delay; the differential `OUT1 − OUT2` is averaged. [`SyncConfig::plan`] says where.
//!
//! Both convert volts to rad/s through a [`Calibration`].
//!
//! Effective delay: the estimate of period `k` is the speed at about the middle of its
//! coast window, `(1 + |d|)·T/2` after the period start. The controller feeds it to the
//! ZOH dSA filter as the velocity of period `k` and uses the filter's value at the end of
//! period `k` for the command of period `k+1` (see
//! [`Biquad::process_ahead`](crate::biquad::Biquad::process_ahead)). Relative to the
//! continuous model the sample is `|d|·T/2` *late* for the period it stands for, and the
//! torque of period `k+1` is held for the period: the drive current flows during its first
//! `|d|·T`, centred `|d|·T/2` after the period start. On the real (switching) bridge the
//! two offsets cancel to first order; a period-averaged plant that spreads the torque over
//! the whole period sees a net lag of `(1 − |d|)·T/2` (0.15–0.25 ms at 2 kHz).

use crate::error::{check, ConfigError, Requirement};

/// One simultaneous reading of both motor terminals, in volts (ADC counts already scaled
/// back through the divider), referred to the bridge ground.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TerminalSample {
    /// OUT1 (volts).
    pub v1: f32,
    /// OUT2 (volts).
    pub v2: f32,
}

impl TerminalSample {
    /// The differential voltage `OUT1 − OUT2` (volts).
    #[must_use]
    pub fn differential(&self) -> f32 {
        self.v1 - self.v2
    }
}

/// A speed estimate with its validity.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpeedEstimate {
    /// Output-shaft angular velocity (rad/s); the last valid value when `valid` is false.
    pub omega_rad_s: f32,
    /// Whether this period produced a usable measurement.
    pub valid: bool,
}

/// Maximum number of points of a [`LookupTable`].
pub const TABLE_MAX_POINTS: usize = 16;

/// A monotone calibration table from differential back-EMF (V) to speed (rad/s).
/// Linear interpolation inside, linear extrapolation from the end segments outside.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LookupTable {
    len: usize,
    volts: [f32; TABLE_MAX_POINTS],
    omega: [f32; TABLE_MAX_POINTS],
}

impl LookupTable {
    /// Builds a table from `(volts, rad/s)` points: 2 to [`TABLE_MAX_POINTS`] points,
    /// finite, volts strictly increasing, speed non-decreasing, not all equal.
    ///
    /// ```
    /// use dsa_core::estimator::LookupTable;
    /// let t = LookupTable::try_new(&[(-1.0, -60.0), (0.0, 0.0), (1.0, 65.0)]).unwrap();
    /// assert_eq!(t.eval(0.5), 32.5);
    /// assert!(LookupTable::try_new(&[(0.0, 1.0), (1.0, 0.0)]).is_err());
    /// ```
    pub fn try_new(points: &[(f32, f32)]) -> Result<Self, ConfigError> {
        let n = points.len();
        if !(2..=TABLE_MAX_POINTS).contains(&n) {
            return Err(ConfigError {
                field: "calibration.table",
                value: n as f32,
                requirement: Requirement::Rule("needs between 2 and 16 points"),
            });
        }
        let mut t = LookupTable {
            len: n,
            volts: [0.0; TABLE_MAX_POINTS],
            omega: [0.0; TABLE_MAX_POINTS],
        };
        for (i, &(v, w)) in points.iter().enumerate() {
            check("calibration.table.volts", v, Requirement::Finite)?;
            check("calibration.table.omega_rad_s", w, Requirement::Finite)?;
            if i > 0 {
                if v <= points[i - 1].0 {
                    return Err(ConfigError {
                        field: "calibration.table.volts",
                        value: v,
                        requirement: Requirement::Rule("must be strictly increasing"),
                    });
                }
                if w < points[i - 1].1 {
                    return Err(ConfigError {
                        field: "calibration.table.omega_rad_s",
                        value: w,
                        requirement: Requirement::Rule("must be non-decreasing (monotone)"),
                    });
                }
            }
            t.volts[i] = v;
            t.omega[i] = w;
        }
        if t.omega[n - 1] <= t.omega[0] {
            return Err(ConfigError {
                field: "calibration.table.omega_rad_s",
                value: t.omega[n - 1],
                requirement: Requirement::Rule("must not be constant"),
            });
        }
        Ok(t)
    }

    /// The points of the table.
    #[must_use]
    pub fn points(&self) -> (&[f32], &[f32]) {
        (&self.volts[..self.len], &self.omega[..self.len])
    }

    /// Speed (rad/s) for a differential voltage; bounded time (at most 16 comparisons).
    #[must_use]
    pub fn eval(&self, v: f32) -> f32 {
        let n = self.len;
        // Segment i spans [volts[i], volts[i+1]]; clamp to the end segments.
        let mut i = 0;
        while i + 2 < n && v > self.volts[i + 1] {
            i += 1;
        }
        let (v0, v1) = (self.volts[i], self.volts[i + 1]);
        let (w0, w1) = (self.omega[i], self.omega[i + 1]);
        w0 + (w1 - w0) * (v - v0) / (v1 - v0)
    }
}

/// Conversion from differential back-EMF (V) to output-shaft speed (rad/s).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Calibration {
    /// `ω = (v − offset_v) / ke_v_s_per_rad`.
    Linear {
        /// Back-EMF constant at the output shaft (V·s/rad); the paper measured 0.0157.
        ke_v_s_per_rad: f32,
        /// Voltage read at zero speed (V).
        offset_v: f32,
    },
    /// A monotone table (e.g. fitted from a calibration run).
    Table(LookupTable),
}

impl Default for Calibration {
    fn default() -> Self {
        Calibration::Linear {
            ke_v_s_per_rad: 0.0157,
            offset_v: 0.0,
        }
    }
}

impl Calibration {
    /// Validates the calibration constants.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if let Calibration::Linear {
            ke_v_s_per_rad,
            offset_v,
        } = *self
        {
            check(
                "calibration.ke_v_s_per_rad",
                ke_v_s_per_rad,
                Requirement::Closed {
                    min: 1e-6,
                    max: 10.0,
                },
            )?;
            check(
                "calibration.offset_v",
                offset_v,
                Requirement::Closed {
                    min: -5.0,
                    max: 5.0,
                },
            )?;
        }
        Ok(())
    }

    /// Speed (rad/s) for a differential back-EMF voltage.
    #[must_use]
    pub fn omega(&self, v: f32) -> f32 {
        match self {
            Calibration::Linear {
                ke_v_s_per_rad,
                offset_v,
            } => (v - offset_v) / ke_v_s_per_rad,
            Calibration::Table(t) => t.eval(v),
        }
    }
}

/// The paper's free-running method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FreeRunningConfig {
    /// ADC sample rate (Hz), 10 kHz in the paper.
    pub sample_rate_hz: f32,
    /// Samples with `|OUT1 − OUT2|` above this (V) are "PWM on" and dropped; 8 V in the
    /// paper (15 V supply, back-EMF at most about 4 V).
    pub on_threshold_v: f32,
    /// With no valid sample for longer than this (s) the estimate is reported invalid.
    pub max_gap_s: f32,
}

impl Default for FreeRunningConfig {
    fn default() -> Self {
        FreeRunningConfig {
            sample_rate_hz: 10_000.0,
            on_threshold_v: 8.0,
            max_gap_s: 1.5e-3,
        }
    }
}

/// Maximum number of synchronised samples per PWM period.
pub const SYNC_MAX_SAMPLES: usize = 8;

/// The synchronised method.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SyncConfig {
    /// Delay after the start of the coast window before sampling (s): the diode clamp
    /// lasts `≈ L/R·ln(...)`, a few µs for these motors.
    pub blanking_s: f32,
    /// Samples per PWM period, 1 to [`SYNC_MAX_SAMPLES`].
    pub samples: u8,
    /// Spacing between the samples (s).
    pub spacing_s: f32,
    /// Time kept free at the end of the period (s) for conversion and the control tick.
    pub guard_s: f32,
    /// Readings with `|OUT1 − OUT2|` above this (V) are rejected as not back-EMF.
    pub reject_above_v: f32,
}

impl Default for SyncConfig {
    fn default() -> Self {
        SyncConfig {
            blanking_s: 20e-6,
            samples: 4,
            spacing_s: 5e-6,
            guard_s: 10e-6,
            reject_above_v: 8.0,
        }
    }
}

/// Where to sample within one PWM period: `count` samples at
/// `first_offset_s + i·spacing_s` after the period start.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SamplePlan {
    /// Offset of the first sample from the period start (s).
    pub first_offset_s: f32,
    /// Spacing of the samples (s).
    pub spacing_s: f32,
    /// Number of samples; 0 when the period has no usable coast window.
    pub count: u8,
}

impl SyncConfig {
    /// The time the sampling burst needs, blanking and guard included (s).
    #[must_use]
    pub fn required_window_s(&self) -> f32 {
        self.blanking_s + self.guard_s + f32::from(self.samples.saturating_sub(1)) * self.spacing_s
    }

    /// Plans the samples of a period driven on for `on_time_s` (0 for coast) of
    /// `period_s`: centred in `[on_time + blanking, period − guard]`, as many as fit.
    /// `count == 0` when no sample fits (e.g. brake, or no off window at this duty).
    #[must_use]
    pub fn plan(&self, on_time_s: f32, period_s: f32) -> SamplePlan {
        let start = on_time_s + self.blanking_s;
        let end = period_s - self.guard_s;
        let window = end - start;
        if window.is_nan() || window < 0.0 {
            return SamplePlan {
                first_offset_s: 0.0,
                spacing_s: self.spacing_s,
                count: 0,
            };
        }
        let fit = if self.spacing_s > 0.0 {
            let k = window / self.spacing_s;
            // window ≥ 0 and finite here, so the cast is exact for the small values met.
            (k as u32).saturating_add(1)
        } else {
            u32::from(self.samples)
        };
        let count = fit.min(u32::from(self.samples)) as u8;
        let span = f32::from(count.saturating_sub(1)) * self.spacing_s;
        SamplePlan {
            first_offset_s: start + 0.5 * (window - span),
            spacing_s: self.spacing_s,
            count,
        }
    }

    /// Averages the valid differential readings (finite, `|v| ≤ reject_above_v`); `None`
    /// if there is none.
    #[must_use]
    pub fn average(&self, samples: &[TerminalSample]) -> Option<f32> {
        let mut sum = 0.0f32;
        let mut n = 0u32;
        for s in samples.iter().take(SYNC_MAX_SAMPLES) {
            let d = s.differential();
            if d.is_finite() && d.abs() <= self.reject_above_v {
                sum += d;
                n += 1;
            }
        }
        (n > 0).then(|| sum / n as f32)
    }
}

/// Which method the controller uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum EstimatorConfig {
    /// The paper's free-running, thresholded and interpolated method.
    FreeRunning(FreeRunningConfig),
    /// Synchronised sampling in the coast window (default).
    Synchronized(SyncConfig),
}

impl Default for EstimatorConfig {
    fn default() -> Self {
        EstimatorConfig::Synchronized(SyncConfig::default())
    }
}

impl EstimatorConfig {
    /// Validates the estimator settings against the PWM period `period_s` and the duty
    /// limit (the off window `(1 − duty_max)·T` must hold a sampling burst).
    pub fn validate(&self, period_s: f32, duty_max: f32) -> Result<(), ConfigError> {
        match *self {
            EstimatorConfig::FreeRunning(c) => {
                check(
                    "estimator.sample_rate_hz",
                    c.sample_rate_hz,
                    Requirement::Closed {
                        min: 2.0 / period_s,
                        max: 1e7,
                    },
                )?;
                check(
                    "estimator.on_threshold_v",
                    c.on_threshold_v,
                    Requirement::LeftOpen {
                        min: 0.0,
                        max: 100.0,
                    },
                )?;
                check(
                    "estimator.max_gap_s",
                    c.max_gap_s,
                    Requirement::Closed {
                        min: period_s,
                        max: 1.0,
                    },
                )?;
                // A free-running ADC must see at least one sample in the off window of a
                // period at full duty.
                check(
                    "mapper.duty_max",
                    duty_max,
                    Requirement::LeftOpen {
                        min: 0.0,
                        max: 1.0 - 1.0 / (c.sample_rate_hz * period_s),
                    },
                )?;
            }
            EstimatorConfig::Synchronized(c) => {
                check(
                    "estimator.blanking_s",
                    c.blanking_s,
                    Requirement::Closed {
                        min: 0.0,
                        max: period_s,
                    },
                )?;
                check(
                    "estimator.spacing_s",
                    c.spacing_s,
                    Requirement::Closed {
                        min: 0.0,
                        max: period_s,
                    },
                )?;
                check(
                    "estimator.guard_s",
                    c.guard_s,
                    Requirement::Closed {
                        min: 0.0,
                        max: period_s,
                    },
                )?;
                check(
                    "estimator.reject_above_v",
                    c.reject_above_v,
                    Requirement::LeftOpen {
                        min: 0.0,
                        max: 100.0,
                    },
                )?;
                check(
                    "estimator.samples",
                    f32::from(c.samples),
                    Requirement::Closed {
                        min: 1.0,
                        max: SYNC_MAX_SAMPLES as f32,
                    },
                )?;
                let need = c.required_window_s();
                check(
                    "mapper.duty_max",
                    duty_max,
                    Requirement::LeftOpen {
                        min: 0.0,
                        max: 1.0 - need / period_s,
                    },
                )?;
            }
        }
        Ok(())
    }
}

/// State of the free-running method between control ticks.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FreeRunningState {
    sum: f32,
    count: u32,
    last_valid_v: f32,
    have_valid: bool,
    samples_since_valid: u32,
    non_finite: bool,
}

impl FreeRunningState {
    /// Takes one free-running sample of the differential voltage (V).
    pub fn push(&mut self, cfg: &FreeRunningConfig, v_diff: f32) {
        self.samples_since_valid = self.samples_since_valid.saturating_add(1);
        if !v_diff.is_finite() {
            self.non_finite = true;
            return;
        }
        if v_diff.abs() > cfg.on_threshold_v {
            return;
        }
        self.sum += v_diff;
        self.count += 1;
        self.last_valid_v = v_diff;
        self.have_valid = true;
        self.samples_since_valid = 0;
    }

    /// Ends a control period: returns the period's mean valid voltage, or the held last
    /// valid one, with validity, and whether a non-finite sample was seen. Resets the
    /// per-period accumulators.
    pub fn take(&mut self, cfg: &FreeRunningConfig) -> (f32, bool, bool) {
        let non_finite = core::mem::take(&mut self.non_finite);
        let age_s = self.samples_since_valid as f32 / cfg.sample_rate_hz;
        let out = if self.count > 0 {
            // The held value is the period's mean, so a gap holds the last estimate.
            self.last_valid_v = self.sum / self.count as f32;
            (self.last_valid_v, true)
        } else {
            (self.last_valid_v, self.have_valid && age_s <= cfg.max_gap_s)
        };
        self.sum = 0.0;
        self.count = 0;
        (out.0, out.1, non_finite)
    }
}

/// The paper's offline reconstruction: samples with `|v| > threshold` (or non-finite)
/// are replaced by linear interpolation between the nearest valid neighbours (held at the
/// ends). Writes into `out` (same length as `samples`, extra entries untouched); returns
/// the number of valid samples. No allocation.
///
/// ```
/// use dsa_core::estimator::reconstruct;
/// let s = [1.0, 15.0, 15.0, 4.0];
/// let mut out = [0.0; 4];
/// assert_eq!(reconstruct(&s, 8.0, &mut out), 2);
/// assert_eq!(out, [1.0, 2.0, 3.0, 4.0]);
/// ```
pub fn reconstruct(samples: &[f32], threshold_v: f32, out: &mut [f32]) -> usize {
    let n = samples.len().min(out.len());
    let ok = |v: f32| v.is_finite() && v.abs() <= threshold_v;
    let mut valid = 0;
    let mut last: Option<usize> = None;
    for i in 0..n {
        if !ok(samples[i]) {
            continue;
        }
        valid += 1;
        out[i] = samples[i];
        match last {
            None => {
                for o in out.iter_mut().take(i) {
                    *o = samples[i];
                }
            }
            Some(j) if i > j + 1 => {
                let (a, b) = (samples[j], samples[i]);
                let span = (i - j) as f32;
                for (k, o) in out.iter_mut().enumerate().take(i).skip(j + 1) {
                    *o = a + (b - a) * (k - j) as f32 / span;
                }
            }
            Some(_) => {}
        }
        last = Some(i);
    }
    if let Some(j) = last {
        for o in out.iter_mut().take(n).skip(j + 1) {
            *o = samples[j];
        }
    }
    valid
}
