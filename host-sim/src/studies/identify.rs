//! System identification from a log: the wing and motor parameters (I, k, b, Γ, τ_c, R,
//! L) by constrained least squares on the equation of motion and the electrical equation,
//! solved with Clarabel, from only what the board measures.
//!
//! # What the log gives
//!
//! A simulator MCAP (`/wing0/...`) or a `telemetry-to-mcap` log of a robot
//! (`/left/...`, `/right/...`). Used: the coast-window terminal readings
//! `v = OUT1 − OUT2` (`terminals`, the back-EMF `K_e ω`), the applied duty (`drive`, stamped
//! at the end of the period it applied in), the supply (`board.supply_v`; a simulator log
//! has no board topic and its scenario record's `bridge.supply_v` stands in) and, if the
//! log has one, a period-mean current topic (`motor.current_a`: a board with current
//! sensing; the simulator writes it). Never used: `state`, `omega_true_rad_s`, the
//! estimator's output, or any plant parameter of the scenario record. The time base is
//! `control.pwm_hz` (simulator) or `period_index` against the stamps (recorded).
//!
//! # Velocity, angle and the differentiation filter
//!
//! `ω(t) = v/K_e` at the readings' instants (a simulator log stamps each sample; a recorded
//! log carries the last synchronised sample of the period, whose instant is recomputed
//! with dsa-core's default `SyncConfig::plan` from the period's duty), averaged per period,
//! interpolated (Catmull–Rom) to the period midpoints `m_k = (k + ½)T`; `φ` is its
//! running trapezoid integral (its unknown offset and any drift from a calibration offset
//! are the two nuisance columns `1` and `t`).
//!
//! Every term of the equation of motion is then filtered by the same zero-phase low-pass
//! kernel `h(s) = cos⁴(πs/2W)/(¾W)`, `|s| < W` (unit area, half width
//! `W = kernel_ms`, default 8 ms: −3 dB near 70 Hz, above the 5–40 Hz band of the
//! chirp). The acceleration term becomes `h * φ'' = h' * ω` (integration by parts; `h`
//! vanishes at ±W), so **no derivative of measured data is taken** and the filtered equation
//! holds exactly: the filter removes noise but adds no bias (a Savitzky–Golay derivative
//! applied to φ'' alone would shrink the acceleration and not the other terms). The
//! convolutions are Riemann sums on the period grid; with `h` smooth to its third
//! derivative at ±W the mismatch between `h' * ω` and `h * ω'` is `O(T⁴)` (unit test).
//!
//! # The equations
//!
//! Mechanical (`wing.rs`), `K_t = K_e` (SI, output shaft):
//!
//! ```text
//! I (h'*ω) + b (h*ω) + Γ (h*|ω|ω) + τ_c (h*tanh(ω/ω_c)) + k (h*φ) + c₀ (h*1) + c₁ (h*t) = K_t (h*ī)
//! ```
//!
//! Electrical, per period (`motor.rs`, the averaged plant's exact RL period average):
//! during `|d|T` the winding sees `sign(d) V_s − K_e ω`, then coasts through the body
//! diodes (clamp `V_s + 2V_f`) until the current is zero, so `ī = g(d, K_e ω, V_s, V_f;
//! τ_e)/R` with `τ_e = L/R` and `g` in volts, independent of `R` (closed form in
//! [`rl_period_volts`]). The torque of period k acts at the middle of its ON pulse
//! `(k + |d|/2)T` (switching plant, the averaged plant's exact RL average, a real bridge),
//! or at the period's middle for the ideal textbook average (`sim.averaged_model =
//! "ideal"`, which spreads the period-average torque over the whole period).
//!
//! `g` is evaluated at the back-EMF of the middle of the ON pulse (`emf` interpolated to
//! `(k + |d|/2)T`; the period's middle for the ideal average), where the winding carries
//! the period's current.
//!
//! - **With a current topic**: the mechanical equation takes the measured `ī`; the
//!   electrical one `ī_k = θ g_k(τ_e)`, `θ = 1/R ≥ 0`, is a one-parameter constrained LS for
//!   each `τ_e`, and `τ_e` the golden-section minimiser of its residual over
//!   [0.5 µs, 500 µs].
//! - **With R given** (`--resistance-ohm`): `ī = g(τ_e)/R` enters the mechanical equation;
//!   `τ_e` is found by golden section on the mechanical residual relative to the filtered
//!   torque's size, `‖Aθ − y(τ_e)‖²/‖y(τ_e)‖²` (the absolute residual would shrink with a
//!   weaker modelled drive and run `τ_e` to the end of its range).
//! - **Neither, or no K_e** (`--ke-v-s-per-rad`, else the log's
//!   `calibration.ke_v_s_per_rad`, the board's calibration): velocity is known only in
//!   volts and torque only as `K_t/R` × volts, so only the groups `I R/K_e²`, `b R/K_e²`,
//!   `Γ R/K_e³`, `τ_c R/K_e`, `k R/K_e²` are identifiable; they are reported and no robot
//!   file is written.
//!
//! # Solver
//!
//! The columns are scaled to unit norm; the QP `min ‖A θ − y‖²` (`P = 2AᵀA`,
//! `q = −2Aᵀy`) with the bounds as `NonnegativeConeT` rows goes to Clarabel. Bounds
//! (SI, the keys' ranges): `I ∈ [1e-10, 1e-3]`, `k ∈ [0, 10]`, `b, Γ, τ_c ∈ [0, 0.1]`,
//! `R ∈ [0.01, 1e4]`; `c₀, c₁` free. The condition number is that of the column-scaled
//! `A` (√ of the eigenvalue ratio of `AᵀA`). Confidence intervals (95 %, ±1.96 σ) come
//! from the residual covariance `σ² (AᵀA)⁻¹`, inflated by the Bartlett (Newey–West)
//! factor `1 + 2 Σ_l (1 − l/(L+1)) ρ_l` over the kernel's support `L = 2W/T`, because
//! the filter correlates neighbouring residuals.
//!
//! R and L (current topic): the larger of the electrical fit's residual covariance (the
//! joint Jacobian `[g, θ ∂g/∂τ_e]`, Newey–West inflated; `R = 1/θ`, `L = τ_e R` by the
//! delta method) and a delete-a-block jackknife over 10 contiguous
//! blocks. L with R given: `τ_e`'s marginal variance in the joint covariance of the
//! mechanical parameters and `τ_e` (Jacobian `[A, −∂y/∂τ_e]`). Neither holds a constant
//! model error (docs/identify.md: R +0.005 % on the averaged plant, with an interval of
//! ±0.002 % on a noise-free current). A `τ_e` at an end of its range is flagged
//! `at_bound`; an L and R the RL compensation refuses give a robot file with
//! `mapper.rl_compensation = "off"` and a note.
//!
//! # Refusal
//!
//! Before any fit: shorter than 1 s, fewer than 1000 velocity readings, an RMS back-EMF
//! under 50 mV (≈ no motion) or an RMS duty under 0.01 (no drive), or one frequency only
//! — less than 15 % of the velocity's power outside the dominant line and its harmonics
//! (a steady sine or a self-excited cycle). After the fit: a condition number above 1e5.
//! Each names the excitation to record instead ([`EXCITATION_HINT`]).

use std::collections::BTreeMap;
use std::path::Path;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

use dsa_core::estimator::SyncConfig;

use crate::config::params::{RlCompensationMode, WingModel, KEY};
use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::io::mcap_in::{read_mcap_file, McapLog};
use crate::plant::wing::COULOMB_SMOOTHING_RAD_S;

/// The excitation a refusal asks for.
pub const EXCITATION_HINT: &str = "record a broadband synchronous drive instead, e.g. \
`dsa-sim run --set sim.mode=sync --set sync.waveform=chirp --set sync.band_start_hz=5 \
--set sync.band_end_hz=40 --set sync.chirp_duration_s=4 --set sync.amplitude=0.4 \
--set sim.duration_s=4 --set sim.analysis_window_s=4 --out chirp.mcap` (on the robot: \
Sync mode with the same sync.* settings; sync.waveform = multisine works too)";

/// Options of an identification.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifyOptions {
    /// Back-EMF constant (V·s/rad); `None`: the log's `calibration.ke_v_s_per_rad`.
    pub ke_v_s_per_rad: Option<f64>,
    /// Winding resistance (Ω), if known; `None`: estimated from a current topic.
    pub resistance_ohm: Option<f64>,
    /// Use a current topic if the log has one.
    pub use_current: bool,
    /// Body-diode drop of the bridge (V).
    pub diode_drop_v: f64,
    /// Supply (V) for a log without a board topic; `None`: the log's `bridge.supply_v`.
    pub supply_v: Option<f64>,
    /// Half width of the filter kernel (ms).
    pub kernel_ms: f64,
    /// Topic prefix (`wing0`, `left`, `right`); `None`: the first with data.
    pub wing: Option<String>,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        IdentifyOptions {
            ke_v_s_per_rad: None,
            resistance_ohm: None,
            use_current: true,
            diode_drop_v: 0.8,
            supply_v: None,
            kernel_ms: 8.0,
            wing: None,
        }
    }
}

/// One estimated quantity, in its key's unit.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// Scenario key (physical estimates) or group name.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Value.
    pub value: f64,
    /// 95 % confidence half width (same unit).
    pub ci95: f64,
    /// Whether a bound of the QP is active.
    pub at_bound: bool,
}

/// The excitation measures of the log.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Excitation {
    /// Log duration (s).
    pub duration_s: f64,
    /// Periods with a velocity reading.
    pub readings: usize,
    /// RMS back-EMF (V).
    pub rms_back_emf_v: f64,
    /// RMS duty.
    pub rms_duty: f64,
    /// Strongest velocity line (Hz).
    pub dominant_hz: f64,
    /// Fraction of the velocity power outside the dominant line and its harmonics.
    pub broadband_fraction: f64,
}

/// What `dsa-sim identify` reports.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct IdentifyReport {
    /// `simulator` or `recorded`.
    pub source: String,
    /// Topic prefix used.
    pub wing: String,
    /// PWM frequency (Hz).
    pub pwm_hz: f64,
    /// Supply (V).
    pub supply_v: f64,
    /// How the electrical side was closed: `current topic`, `resistance given`, `groups only`.
    pub electrical: String,
    /// Whether physical parameters (true) or only groups (false) were identified.
    pub physical: bool,
    /// Excitation measures.
    pub excitation: Excitation,
    /// The estimates (physical: scenario keys; else the groups).
    pub parameters: Vec<Estimate>,
    /// Condition number of the column-scaled mechanical regression.
    pub condition_number: f64,
    /// Condition number of the electrical regression (with a current topic).
    pub electrical_condition_number: Option<f64>,
    /// Fraction of the filtered torque's variance the mechanical model explains.
    pub r_squared: f64,
    /// RMS residual of the filtered mechanical equation (N·m, or V in groups).
    pub rms_residual: f64,
    /// Kernel half width (ms).
    pub kernel_ms: f64,
    /// Clarabel's status of the final solve.
    pub solver_status: String,
    /// Notes (assumptions made, what is not identifiable).
    pub notes: Vec<String>,
}

/// An identification: the report and, with physical parameters, the robot scenario.
#[derive(Clone, Debug)]
pub struct Identification {
    /// The report.
    pub report: IdentifyReport,
    /// The identified robot (defaults elsewhere), if physical parameters were identified.
    pub robot: Option<Scenario>,
}

/// The board's signals on the period grid.
#[derive(Clone, Debug)]
struct BoardLog {
    source: &'static str,
    wing: String,
    period: f64,
    /// Time of the start of period 0 (s).
    t0: f64,
    /// Duty per period (interpolated where the log skipped a period).
    duty: Vec<f64>,
    supply: f64,
    /// Velocity readings (time s, back-EMF V), one per period that had one.
    vt: Vec<f64>,
    vv: Vec<f64>,
    current: Option<Vec<f64>>,
    pulse_timing: bool,
    ke_meta: Option<f64>,
    notes: Vec<String>,
}

fn meta_f64(log: &McapLog, key: &str) -> Option<f64> {
    log.meta("scenario", key)
        .and_then(|s| s.trim().parse().ok())
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

/// Linear interpolation over NaN gaps (ends held).
fn fill_gaps(x: &mut [f64]) {
    let idx: Vec<usize> = (0..x.len()).filter(|&i| x[i].is_finite()).collect();
    if idx.is_empty() {
        return;
    }
    for i in 0..x.len() {
        if x[i].is_finite() {
            continue;
        }
        let p = idx.partition_point(|&j| j < i);
        x[i] = if p == 0 {
            x[idx[0]]
        } else if p == idx.len() {
            x[idx[p - 1]]
        } else {
            let (a, b) = (idx[p - 1], idx[p]);
            x[a] + (x[b] - x[a]) * (i - a) as f64 / (b - a) as f64
        };
    }
}

fn load_board_log(log: &McapLog, o: &IdentifyOptions) -> Result<BoardLog, SimError> {
    let prefixes: Vec<String> = match &o.wing {
        Some(w) => vec![w.clone()],
        None => ["wing0", "left", "right"]
            .iter()
            .map(|s| s.to_string())
            .collect(),
    };
    let wing = prefixes
        .iter()
        .find(|w| {
            log.topic(&format!("/{w}/terminals"))
                .is_some_and(|t| !t.t.is_empty())
                && log.topic(&format!("/{w}/drive")).is_some()
        })
        .cloned()
        .ok_or_else(|| {
            SimError::Request(format!(
                "the log has no /<wing>/terminals and /<wing>/drive topics (looked for {}): \
                 identify needs the terminal readings and the duty",
                prefixes.join(", ")
            ))
        })?;
    let topic = |name: &str| format!("/{wing}/{name}");
    let drive = log.topic(&topic("drive")).expect("checked");
    let term = log.topic(&topic("terminals")).expect("checked");
    let duty_col = drive.field(&topic("drive"), "duty")?;
    let vcol = term.field(&topic("terminals"), "v_diff_v")?;
    let board = log.topic(&topic("board"));
    let mut notes = Vec::new();
    let recorded = board.is_some();
    // Time base.
    let period = if let Some(b) = board {
        let idx = b.field(&topic("board"), "period_index")?;
        let mut est: Vec<f64> =
            b.t.iter()
                .zip(idx)
                .filter(|(t, p)| p.is_finite() && **t > 0.0)
                .map(|(t, p)| t / (p + 1.0))
                .collect();
        median(&mut est)
    } else {
        let hz = meta_f64(log, KEY.control.pwm_hz).ok_or_else(|| {
            SimError::Request(
                "the log has neither a board topic nor a control.pwm_hz in its scenario record: \
                 no time base"
                    .into(),
            )
        })?;
        1.0 / hz
    };
    if !(period.is_finite() && period > 0.0) {
        return Err(SimError::Request(
            "the log's time base is not usable".into(),
        ));
    }
    let supply = if let Some(v) = o.supply_v {
        v
    } else if let Some(b) = board {
        let mut s: Vec<f64> = b
            .field(&topic("board"), "supply_v")?
            .iter()
            .copied()
            .filter(|x| x.is_finite())
            .collect();
        median(&mut s)
    } else {
        notes.push("supply from the log's scenario record (bridge.supply_v)".into());
        meta_f64(log, KEY.bridge.supply_v)
            .ok_or_else(|| SimError::Request("no supply in the log: pass --supply-v".into()))?
    };
    // Period index of a stamp at the end of period k: k = round(t/T) − 1.
    let pidx = |t: f64| (t / period).round() as i64 - 1;
    let kmin = drive.t.iter().map(|&t| pidx(t)).min().unwrap_or(0).max(0);
    let kmax = drive.t.iter().map(|&t| pidx(t)).max().unwrap_or(-1);
    if kmax < kmin {
        return Err(SimError::Request("the log has no drive messages".into()));
    }
    let n = (kmax - kmin + 1) as usize;
    let mut duty = vec![f64::NAN; n];
    for (t, d) in drive.t.iter().zip(duty_col) {
        let k = pidx(*t) - kmin;
        if (0..n as i64).contains(&k) {
            duty[k as usize] = *d;
        }
    }
    let known = duty.iter().filter(|d| d.is_finite()).count();
    if known < n {
        notes.push(format!(
            "duty known in {known} of {n} periods, linearly interpolated in the others"
        ));
    }
    fill_gaps(&mut duty);
    let t0 = kmin as f64 * period;
    let reject = 8.0;
    let sync = SyncConfig::default();
    // Velocity readings, averaged per period.
    let mut acc: BTreeMap<i64, (f64, f64, usize)> = BTreeMap::new();
    for (t, v) in term.t.iter().zip(vcol) {
        if !(v.is_finite() && v.abs() <= reject) {
            continue;
        }
        let (k, ts) = if recorded {
            // Stamped at the period end: the instant is the last sample of the plan.
            let k = pidx(*t);
            let d = duty.get((k - kmin).max(0) as usize).copied().unwrap_or(0.0);
            let plan = sync.plan((d.abs() * period) as f32, period as f32);
            if plan.count == 0 {
                continue;
            }
            let off = f64::from(plan.first_offset_s)
                + f64::from(plan.spacing_s) * f64::from(plan.count - 1);
            (k, k as f64 * period + off)
        } else {
            ((t / period).floor() as i64, *t)
        };
        let e = acc.entry(k).or_insert((0.0, 0.0, 0));
        e.0 += ts;
        e.1 += v;
        e.2 += 1;
    }
    if recorded {
        notes.push(
            "recorded log: reading instants from dsa-core's default synchronised sample plan"
                .into(),
        );
    }
    let (mut vt, mut vv) = (Vec::new(), Vec::new());
    for (k, (ts, sv, c)) in acc {
        if k < kmin || k > kmax {
            continue;
        }
        vt.push(ts / c as f64);
        vv.push(sv / c as f64);
    }
    let current = if o.use_current {
        log.topic(&topic("motor"))
            .and_then(|m| m.fields.get("current_a").map(|c| (m, c)))
            .map(|(m, c)| {
                let mut i = vec![f64::NAN; n];
                for (t, x) in m.t.iter().zip(c) {
                    let k = pidx(*t) - kmin;
                    if (0..n as i64).contains(&k) {
                        i[k as usize] = *x;
                    }
                }
                fill_gaps(&mut i);
                i
            })
    } else {
        None
    };
    // The averaged plant delivers each period's charge in its ON window unless it runs the
    // ideal textbook average (`sim.averaged_model = "ideal"`), as the switching plant and a
    // real bridge do (plant/fidelity.rs, "Where in the period").
    let pulse_timing = recorded
        || log.meta("scenario", KEY.sim.fidelity) != Some("averaged")
        || log.meta("scenario", KEY.sim.averaged_model) != Some("ideal");
    Ok(BoardLog {
        source: if recorded { "recorded" } else { "simulator" },
        wing,
        period,
        t0,
        duty,
        supply,
        vt,
        vv,
        current,
        pulse_timing,
        ke_meta: meta_f64(log, KEY.calibration.ke_v_s_per_rad),
        notes,
    })
}

/// `R ī` (V) of one PWM period of signed duty `d` at back-EMF `emf = K_e ω` (V): drive
/// for `|d| T`, then the diode clamp `V_s + 2 V_f` until the current reaches zero (or the
/// period ends), the exact RL solution with `τ_e = L/R` (the averaged plant's model;
/// `τ_e → 0` gives the ideal `|d|(sign(d) V_s − emf)`).
#[must_use]
pub fn rl_period_volts(d: f64, emf: f64, vs: f64, vf: f64, tau: f64, period: f64) -> f64 {
    if d == 0.0 || !d.is_finite() {
        return 0.0;
    }
    let s = d.signum();
    let t_on = d.abs().min(1.0) * period;
    let e_on = (-t_on / tau).exp();
    let a = s * vs - emf; // R · I_ss
    let q_on = a * (t_on - tau * (1.0 - e_on));
    let i_on = a * (1.0 - e_on);
    let mut q_off = 0.0;
    if i_on != 0.0 {
        let i_inf = -i_on.signum() * (vs + 2.0 * vf) - emf;
        let ratio = 1.0 - i_on / i_inf;
        if i_inf * i_on < 0.0 && ratio > 1.0 {
            let t_full = tau * ratio.ln();
            let (t_z, e_z) = if t_full <= period - t_on {
                (t_full, 1.0 / ratio)
            } else {
                let t_z = period - t_on;
                (t_z, (-t_z / tau).exp())
            };
            q_off = i_inf * t_z + (i_on - i_inf) * tau * (1.0 - e_z);
        }
    }
    (q_on + q_off) / period
}

/// Catmull–Rom (non-uniform) interpolation of `(xs, ys)` at `x` (ends held linear).
fn interp(xs: &[f64], ys: &[f64], x: f64) -> f64 {
    let n = xs.len();
    if n == 0 {
        return f64::NAN;
    }
    if n == 1 || x <= xs[0] {
        return ys[0];
    }
    if x >= xs[n - 1] {
        return ys[n - 1];
    }
    let j = xs.partition_point(|&a| a <= x).clamp(1, n - 1) - 1;
    let (x0, x1, y0, y1) = (xs[j], xs[j + 1], ys[j], ys[j + 1]);
    let h = x1 - x0;
    let slope = |i: usize| -> f64 {
        let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
        (ys[b] - ys[a]) / (xs[b] - xs[a])
    };
    let (m0, m1) = (slope(j), slope(j + 1));
    let u = (x - x0) / h;
    let (u2, u3) = (u * u, u * u * u);
    (2.0 * u3 - 3.0 * u2 + 1.0) * y0
        + (u3 - 2.0 * u2 + u) * h * m0
        + (-2.0 * u3 + 3.0 * u2) * y1
        + (u3 - u2) * h * m1
}

/// Power spectrum check: (dominant frequency, fraction outside its harmonics).
fn spectrum_check(x: &[f64], dt: f64) -> (f64, f64) {
    let n = x.len();
    let mean = x.iter().sum::<f64>() / n as f64;
    let win: Vec<f64> = (0..n)
        .map(|i| {
            let w = (std::f64::consts::PI * i as f64 / (n - 1).max(1) as f64).sin();
            (x[i] - mean) * w * w
        })
        .collect();
    let dur = n as f64 * dt;
    let df = 1.0 / dur;
    let fmax = (0.25 / dt).min(200.0);
    let mut spec = Vec::new();
    let mut f = 2.0 * df;
    while f <= fmax {
        let (c, s) = (0..n).fold((0.0, 0.0), |(c, s), i| {
            let a = std::f64::consts::TAU * f * i as f64 * dt;
            (c + win[i] * a.cos(), s + win[i] * a.sin())
        });
        spec.push((f, c * c + s * s));
        f += df;
    }
    let total: f64 = spec.iter().map(|p| p.1).sum();
    let (f0, _) = spec
        .iter()
        .copied()
        .fold((0.0, -1.0), |a, p| if p.1 > a.1 { p } else { a });
    if total <= 0.0 || f0 <= 0.0 {
        return (f0, 0.0);
    }
    let half = (4.0 * df).max(0.03 * f0);
    let line: f64 = spec
        .iter()
        .filter(|(f, _)| {
            let h = (f / f0).round();
            h >= 1.0 && (f - h * f0).abs() <= half * h.sqrt()
        })
        .map(|p| p.1)
        .sum();
    (f0, 1.0 - line / total)
}

/// `min ‖A θ − y‖²` with `lo ≤ θ ≤ hi` (NaN: free), columns scaled to unit norm, by
/// Clarabel. Returns `(θ, status, at_bound)`.
fn bounded_lsq(
    a: &DMatrix<f64>,
    y: &DVector<f64>,
    lo: &[f64],
    hi: &[f64],
) -> Result<(Vec<f64>, String, Vec<bool>), SimError> {
    let p = a.ncols();
    let scale: Vec<f64> = (0..p)
        .map(|j| {
            let s = a.column(j).norm();
            if s > 0.0 {
                s
            } else {
                1.0
            }
        })
        .collect();
    let mut as_ = a.clone();
    for (j, s) in scale.iter().enumerate() {
        as_.column_mut(j).unscale_mut(*s);
    }
    let ata = as_.transpose() * &as_;
    let aty = as_.transpose() * y;
    let ridge = 1e-12 * ata.trace();
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for c in 0..p {
        for r in 0..=c {
            let mut x = 2.0 * ata[(r, c)];
            if r == c {
                x += 2.0 * ridge;
            }
            rowval.push(r);
            nzval.push(x);
        }
        colptr.push(rowval.len());
    }
    let pm = CscMatrix::new(p, p, colptr, rowval, nzval);
    let q: Vec<f64> = aty.iter().map(|x| -2.0 * x).collect();
    // Rows: θ_j ≤ hi (x_j s_j... in scaled units x = θ·scale).
    let mut rows: Vec<(usize, f64, f64)> = Vec::new(); // (col, coeff, b)
    for j in 0..p {
        if hi[j].is_finite() {
            rows.push((j, 1.0, hi[j] * scale[j]));
        }
        if lo[j].is_finite() {
            rows.push((j, -1.0, -lo[j] * scale[j]));
        }
    }
    let m = rows.len();
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for c in 0..p {
        for (r, row) in rows.iter().enumerate() {
            if row.0 == c {
                rowval.push(r);
                nzval.push(row.1);
            }
        }
        colptr.push(rowval.len());
    }
    let am = CscMatrix::new(m, p, colptr, rowval, nzval);
    let b: Vec<f64> = rows.iter().map(|r| r.2).collect();
    let cones = [SupportedConeT::NonnegativeConeT(m)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| SimError::Solver(format!("{e:?}")))?;
    let mut solver = DefaultSolver::new(&pm, &q, &am, &b, &cones, settings)
        .map_err(|e| SimError::Solver(format!("{e}")))?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(SimError::Solver(format!("{status:?}")));
    }
    let theta: Vec<f64> = solver
        .solution
        .x
        .iter()
        .zip(&scale)
        .map(|(x, s)| x / s)
        .collect();
    // Active bounds, judged in the scaled coordinates (all O(‖x‖)).
    let x = &solver.solution.x;
    let tol = 1e-7 * x.iter().fold(1e-300f64, |m, v| m.max(v.abs()));
    let at_bound = (0..p)
        .map(|j| {
            (lo[j].is_finite() && (x[j] - lo[j] * scale[j]).abs() <= tol)
                || (hi[j].is_finite() && (hi[j] * scale[j] - x[j]).abs() <= tol)
        })
        .collect();
    Ok((theta, format!("{status:?}"), at_bound))
}

/// Condition number of `A` with unit-norm columns.
fn condition(a: &DMatrix<f64>) -> f64 {
    let mut s = a.clone();
    for j in 0..s.ncols() {
        let n = s.column(j).norm();
        if n > 0.0 {
            s.column_mut(j).unscale_mut(n);
        }
    }
    let sv = s.singular_values();
    let (mx, mn) = sv
        .iter()
        .fold((0.0f64, f64::INFINITY), |(a, b), &x| (a.max(x), b.min(x)));
    if mn > 0.0 {
        mx / mn
    } else {
        f64::INFINITY
    }
}

/// Golden-section minimum of `f` over `ln x ∈ [ln lo, ln hi]`.
fn golden_log(lo: f64, hi: f64, mut f: impl FnMut(f64) -> f64) -> f64 {
    let (mut a, mut b) = (lo.ln(), hi.ln());
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let mut c = b - g * (b - a);
    let mut d = a + g * (b - a);
    let (mut fc, mut fd) = (f(c.exp()), f(d.exp()));
    for _ in 0..40 {
        if fc < fd {
            b = d;
            d = c;
            fd = fc;
            c = b - g * (b - a);
            fc = f(c.exp());
        } else {
            a = c;
            c = d;
            fc = fd;
            d = a + g * (b - a);
            fd = f(d.exp());
        }
        if (b - a).abs() < 1e-4 {
            break;
        }
    }
    (0.5 * (a + b)).exp()
}

/// Bartlett-weighted autocorrelation inflation of the residual variance.
fn newey_west(r: &[f64], lags: usize) -> f64 {
    let n = r.len();
    let c0: f64 = r.iter().map(|x| x * x).sum::<f64>() / n as f64;
    if c0 <= 0.0 {
        return 1.0;
    }
    let mut f = 1.0;
    for l in 1..=lags.min(n / 4) {
        let cl: f64 = (l..n).map(|i| r[i] * r[i - l]).sum::<f64>() / n as f64;
        f += 2.0 * (1.0 - l as f64 / (lags + 1) as f64) * cl / c0;
    }
    f.max(1.0)
}

/// Search range of `τ_e = L/R` (s): 0.5 µs to 500 µs.
const TAU_E_RANGE: (f64, f64) = (5e-7, 5e-4);

/// Whether `τ_e` sits at an end of [`TAU_E_RANGE`] (within 1 % in log).
fn tau_at_bound(tau: f64) -> bool {
    let (lo, hi) = TAU_E_RANGE;
    (tau / lo).ln() < 0.01 || (hi / tau).ln() < 0.01
}

/// Variances (SI) of the electrical estimates.
#[derive(Clone, Copy, Debug)]
struct ElectricalCi {
    /// var R (Ω²); 0 when R is given.
    var_r: f64,
    /// var τ_e (s²).
    var_tau: f64,
    /// var L (H²).
    var_l: f64,
}

impl Default for ElectricalCi {
    fn default() -> Self {
        ElectricalCi {
            var_r: 0.0,
            var_tau: f64::NAN,
            var_l: f64::NAN,
        }
    }
}

/// Blocks of the delete-a-block jackknife of the electrical estimates.
const JACKKNIFE_BLOCKS: usize = 10;

/// Delete-a-block jackknife variances of the estimates `est(rows)` over `n` rows cut into
/// [`JACKKNIFE_BLOCKS`] contiguous blocks: `(B−1)/B Σ_b (x_(−b) − x̄)²` for each of the
/// three estimates; NaN (then ignored by `max`) for fewer than 2 rows per block.
fn jackknife(n: usize, est: impl Fn(&[usize]) -> [f64; 3]) -> [f64; 3] {
    let b = JACKKNIFE_BLOCKS;
    if n < 2 * b {
        return [f64::NAN; 3];
    }
    let reps: Vec<[f64; 3]> = (0..b)
        .map(|j| {
            let (lo, hi) = (j * n / b, (j + 1) * n / b);
            let rows: Vec<usize> = (0..n).filter(|i| !(lo..hi).contains(i)).collect();
            est(&rows)
        })
        .collect();
    let mut var = [0.0; 3];
    for (q, v) in var.iter_mut().enumerate() {
        let mean = reps.iter().map(|r| r[q]).sum::<f64>() / b as f64;
        *v = (b - 1) as f64 / b as f64 * reps.iter().map(|r| (r[q] - mean).powi(2)).sum::<f64>();
    }
    var
}

/// `σ² (JᵀJ)⁻¹` for the Jacobian `jac` of a least-squares fit at its optimum with
/// residuals `e`: `σ²` the residual variance over `n − p` degrees of freedom, inflated by
/// the Newey–West factor over `lags` ([`newey_west`]); NaN if `JᵀJ` is singular.
fn joint_covariance(jac: &DMatrix<f64>, e: &[f64], lags: usize) -> DMatrix<f64> {
    let (n, p) = jac.shape();
    let sse: f64 = e.iter().map(|x| x * x).sum();
    let sigma2 = sse / n.saturating_sub(p).max(1) as f64 * newey_west(e, lags);
    (jac.transpose() * jac)
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(p, p, f64::NAN))
        * sigma2
}

/// Column names of the mechanical regression.
const COLS: usize = 7;

struct Mech {
    /// Filtered regressors (rows: interior grid points).
    a: DMatrix<f64>,
    /// The back-EMF (V) at the middle of each period's ON pulse, `(k + |d|/2) T` (the
    /// period's middle for the ideal textbook average): where the electrical equation
    /// of the period is evaluated, as the winding carries its current then.
    emf_pulse: Vec<f64>,
    /// Kernel weights for the torque: `rows × periods` applied lazily.
    rows: Vec<usize>,
    hw: usize,
}

/// `h(s) = cos⁴(πs/2W) / (¾ W)`: unit area, and its first three derivatives vanish at
/// ±W, so the Riemann sums of `h * f` and `h' * f` are accurate to `O(T⁴)` (a cos² kernel,
/// whose `h''` jumps at ±W, leaves an `O(T²)` mismatch between `h' * ω` and `h * ω'` that
/// biases the inertia by ≈ 0.25 % at 30 Hz).
fn kernel(s: f64, w: f64) -> f64 {
    if s.abs() >= w {
        0.0
    } else {
        let c = (std::f64::consts::PI * s / (2.0 * w)).cos();
        c * c * c * c / (0.75 * w)
    }
}

/// `h'(s) = −(8π / 3W²) cos³(πs/2W) sin(πs/2W)`.
fn dkernel(s: f64, w: f64) -> f64 {
    if s.abs() >= w {
        0.0
    } else {
        let x = std::f64::consts::PI * s / (2.0 * w);
        let c = x.cos();
        -8.0 * std::f64::consts::PI / (3.0 * w * w) * c * c * c * x.sin()
    }
}

fn build_mech(bl: &BoardLog, ke: f64, wc: f64, w: f64) -> Mech {
    let t = bl.period;
    let n = bl.duty.len();
    let emf: Vec<f64> = (0..n)
        .map(|k| interp(&bl.vt, &bl.vv, bl.t0 + (k as f64 + 0.5) * t))
        .collect();
    let omega: Vec<f64> = emf.iter().map(|e| e / ke).collect();
    let mut phi = vec![0.0; n];
    for k in 1..n {
        phi[k] = phi[k - 1] + 0.5 * (omega[k] + omega[k - 1]) * t;
    }
    let base: Vec<[f64; COLS]> = (0..n)
        .map(|k| {
            let o = omega[k];
            [
                0.0,
                o,
                o.abs() * o,
                (o / wc).tanh(),
                phi[k],
                1.0,
                (k as f64 + 0.5) * t,
            ]
        })
        .collect();
    let hw = (w / t).ceil() as usize + 1;
    let rows: Vec<usize> = (hw..n.saturating_sub(hw)).collect();
    let mut a = DMatrix::zeros(rows.len(), COLS);
    for (r, &i) in rows.iter().enumerate() {
        for j in i - hw..=i + hw {
            let s = (i as f64 - j as f64) * t;
            let (h, dh) = (kernel(s, w) * t, dkernel(s, w) * t);
            if h == 0.0 && dh == 0.0 {
                continue;
            }
            a[(r, 0)] += dh * omega[j];
            for c in 1..COLS {
                a[(r, c)] += h * base[j][c];
            }
        }
    }
    let emf_pulse: Vec<f64> = (0..n)
        .map(|k| {
            let c = if bl.pulse_timing {
                k as f64 + 0.5 * bl.duty[k].abs().min(1.0)
            } else {
                k as f64 + 0.5
            };
            interp(&bl.vt, &bl.vv, bl.t0 + c * t)
        })
        .collect();
    Mech {
        a,
        emf_pulse,
        rows,
        hw,
    }
}

/// Filters a per-period torque with the kernel at the regression rows.
fn filter_torque(bl: &BoardLog, m: &Mech, tau: &[f64], w: f64) -> DVector<f64> {
    let t = bl.period;
    let mut y = DVector::zeros(m.rows.len());
    for (r, &i) in m.rows.iter().enumerate() {
        let ti = (i as f64 + 0.5) * t;
        let lo = i.saturating_sub(m.hw + 1);
        let hi = (i + m.hw + 1).min(tau.len() - 1);
        let mut acc = 0.0;
        for (k, (tk, dk)) in tau.iter().zip(&bl.duty).enumerate().take(hi + 1).skip(lo) {
            let c = if bl.pulse_timing {
                (k as f64 + 0.5 * dk.abs().min(1.0)) * t
            } else {
                (k as f64 + 0.5) * t
            };
            acc += kernel(ti - c, w) * t * tk;
        }
        y[r] = acc;
    }
    y
}

/// Identifies a log read from `path`.
pub fn identify_file(path: &Path, o: &IdentifyOptions) -> Result<Identification, SimError> {
    let log = read_mcap_file(path)?;
    identify_log(&log, o).map_err(|e| match e {
        SimError::Request(m) => SimError::Request(format!("{}: {m}", path.display())),
        other => other,
    })
}

fn refuse(why: String) -> SimError {
    SimError::Request(format!(
        "the log does not excite the system enough to identify it: {why}; {EXCITATION_HINT}"
    ))
}

/// Identifies the robot in a log.
pub fn identify_log(log: &McapLog, o: &IdentifyOptions) -> Result<Identification, SimError> {
    if !(o.kernel_ms > 0.0 && o.kernel_ms <= 100.0) {
        return Err(SimError::invalid(
            "--kernel-ms",
            o.kernel_ms,
            "must be in (0, 100]",
        ));
    }
    // The keys' ranges (config/params.rs: motor.ke_v_s_per_rad, motor.resistance_ohm,
    // bridge.supply_v, bridge.diode_drop_v).
    let ranges = [
        ("--ke-v-s-per-rad", o.ke_v_s_per_rad, 1e-5, 10.0),
        ("--resistance-ohm", o.resistance_ohm, 0.01, 1e4),
        ("--supply-v", o.supply_v, 1.0, 60.0),
        ("diode_drop_v", Some(o.diode_drop_v), 0.0, 3.0),
    ];
    for (name, x, lo, hi) in ranges {
        if let Some(x) = x {
            if !(x >= lo && x <= hi) {
                return Err(SimError::invalid(
                    name,
                    x,
                    format!("must be in [{lo}, {hi}]"),
                ));
            }
        }
    }
    let mut bl = load_board_log(log, o)?;
    let t = bl.period;
    let n = bl.duty.len();
    let duration = n as f64 * t;
    let w = o.kernel_ms * 1e-3;
    // ---- excitation ----
    let rms = |x: &[f64]| (x.iter().map(|v| v * v).sum::<f64>() / x.len().max(1) as f64).sqrt();
    let emf_grid: Vec<f64> = (0..n)
        .map(|k| interp(&bl.vt, &bl.vv, bl.t0 + (k as f64 + 0.5) * t))
        .collect();
    let mut exc = Excitation {
        duration_s: duration,
        readings: bl.vt.len(),
        rms_back_emf_v: rms(&bl.vv),
        rms_duty: rms(&bl.duty),
        dominant_hz: f64::NAN,
        broadband_fraction: f64::NAN,
    };
    if duration < 1.0 || bl.vt.len() < 1000 {
        return Err(refuse(format!(
            "too short ({duration:.3} s, {} velocity readings; at least 1 s and 1000 readings)",
            bl.vt.len()
        )));
    }
    if exc.rms_back_emf_v < 0.05 {
        return Err(refuse(format!(
            "no motion (RMS back-EMF {:.1} mV < 50 mV)",
            exc.rms_back_emf_v * 1e3
        )));
    }
    if exc.rms_duty < 0.01 {
        return Err(refuse(format!(
            "no drive (RMS duty {:.4} < 0.01)",
            exc.rms_duty
        )));
    }
    // Spectrum on a decimation to at most 4000 points to keep it cheap.
    let step = (n / 4000).max(1);
    let dec: Vec<f64> = emf_grid.iter().step_by(step).copied().collect();
    let (f0, bb) = spectrum_check(&dec, t * step as f64);
    exc.dominant_hz = f0;
    exc.broadband_fraction = bb;
    if bb < 0.15 {
        return Err(refuse(format!(
            "one frequency only ({f0:.2} Hz and its harmonics carry {:.1} % of the velocity's power)",
            100.0 * (1.0 - bb)
        )));
    }
    // ---- electrical closure ----
    let ke_known = o.ke_v_s_per_rad.or(bl.ke_meta);
    if o.ke_v_s_per_rad.is_none() && bl.ke_meta.is_some() {
        bl.notes
            .push("K_e from the log's calibration.ke_v_s_per_rad (the board's calibration)".into());
    }
    let vf = o.diode_drop_v;
    let vs = bl.supply;
    let mut notes = bl.notes.clone();
    let mut electrical_cond = None;
    let (ke, r_used, mode) = match (ke_known, &bl.current, o.resistance_ohm) {
        (Some(ke), Some(_), None) => (ke, None, "current topic"),
        (Some(ke), _, Some(r)) => (ke, Some(r), "resistance given"),
        _ => (1.0, Some(1.0), "groups only"),
    };
    let physical = mode != "groups only";
    // The Coulomb regulariser ω_c in the regression's velocity unit (rad/s, or volts for
    // the groups, with the calibration's or the default robot's K_e).
    let wc = if physical {
        COULOMB_SMOOTHING_RAD_S
    } else {
        COULOMB_SMOOTHING_RAD_S * ke_known.unwrap_or(0.0157)
    };
    let mech = build_mech(&bl, ke, wc, w);
    let cond = condition(&mech.a);
    if cond > 1e5 {
        return Err(refuse(format!(
            "the regression is ill-conditioned (condition number {cond:.3e})"
        )));
    }
    let lo = [1e-10, 0.0, 0.0, 0.0, 0.0, f64::NAN, f64::NAN];
    let hi = [1e-3, 0.1, 0.1, 0.1, 10.0, f64::NAN, f64::NAN];
    let (lo, hi) = if physical {
        (lo, hi)
    } else {
        // groups: same signs, no upper bounds
        (
            [0.0, 0.0, 0.0, 0.0, 0.0, f64::NAN, f64::NAN],
            [f64::NAN; COLS],
        )
    };
    let torque_of = |tau_e: f64, r: f64| -> Vec<f64> {
        (0..n)
            .map(|k| ke * rl_period_volts(bl.duty[k], mech.emf_pulse[k], vs, vf, tau_e, t) / r)
            .collect()
    };
    let resid_norm = |y: &DVector<f64>| -> f64 {
        match bounded_lsq(&mech.a, y, &lo, &hi) {
            Ok((th, _, _)) => (&mech.a * DVector::from_vec(th) - y).norm_squared(),
            Err(_) => f64::INFINITY,
        }
    };
    // 95 % half widths of R (Ω) and τ_e = L/R (s), and their covariance, from the
    // electrical side's own residuals ([`electrical_intervals`]).
    let mut elec = ElectricalCi::default();
    let (y, r_est, tau_e) = match (mode, &bl.current) {
        ("current topic", Some(cur)) => {
            // Electrical: ī_k = θ g_k(τ_e), θ = 1/R.
            let driven: Vec<usize> = (0..n).filter(|&k| bl.duty[k] != 0.0).collect();
            // θ over the periods `rows` (indices into `driven`) at `tau_e`: (θ, SSE, Σī²).
            let fit_on = |rows: &[usize], tau_e: f64| -> (f64, f64, f64) {
                let g: Vec<f64> = rows
                    .iter()
                    .map(|&i| {
                        let k = driven[i];
                        rl_period_volts(bl.duty[k], mech.emf_pulse[k], vs, vf, tau_e, t)
                    })
                    .collect();
                let a = DMatrix::from_column_slice(g.len(), 1, &g);
                let yv = DVector::from_iterator(rows.len(), rows.iter().map(|&i| cur[driven[i]]));
                match bounded_lsq(&a, &yv, &[1e-4], &[100.0]) {
                    Ok((th, _, _)) => {
                        let r = (&a * th[0] - &yv).norm_squared();
                        (th[0], r, yv.norm_squared())
                    }
                    Err(_) => (f64::NAN, f64::INFINITY, 1.0),
                }
            };
            let all: Vec<usize> = (0..driven.len()).collect();
            let fit = |tau_e: f64| fit_on(&all, tau_e);
            let tau_e = golden_log(TAU_E_RANGE.0, TAU_E_RANGE.1, |x| fit(x).1);
            let (inv_r, res, tot) = fit(tau_e);
            // Joint (θ, τ_e) covariance of the electrical fit: J = [g, θ ∂g/∂τ_e].
            let g_of = |tau: f64| -> Vec<f64> {
                driven
                    .iter()
                    .map(|&k| rl_period_volts(bl.duty[k], mech.emf_pulse[k], vs, vf, tau, t))
                    .collect()
            };
            let h = 1e-3 * tau_e;
            let (g0, gp, gm) = (g_of(tau_e), g_of(tau_e + h), g_of(tau_e - h));
            let m = driven.len();
            let mut jac = DMatrix::zeros(m, 2);
            let mut e = vec![0.0; m];
            for (i, &k) in driven.iter().enumerate() {
                jac[(i, 0)] = g0[i];
                jac[(i, 1)] = inv_r * (gp[i] - gm[i]) / (2.0 * h);
                e[i] = cur[k] - inv_r * g0[i];
            }
            let c = joint_covariance(&jac, &e, 2 * mech.hw);
            // R = 1/θ: var R = var θ/θ⁴, cov(R, τ_e) = −cov(θ, τ_e)/θ² (delta method);
            // L = τ_e R: var L = R² var τ_e + τ_e² var R + 2 R τ_e cov(R, τ_e).
            let r = 1.0 / inv_r;
            let var_r = c[(0, 0)] / inv_r.powi(4);
            let cov_r_tau = -c[(0, 1)] / (inv_r * inv_r);
            let var_l = r * r * c[(1, 1)] + tau_e * tau_e * var_r + 2.0 * r * tau_e * cov_r_tau;
            // Delete-a-block jackknife over JACKKNIFE_BLOCKS contiguous blocks: the spread
            // of the estimates along the log also holds the model error that varies with
            // the excitation, which the residual covariance (noise only) misses.
            let jk = jackknife(driven.len(), |rows| {
                let te = golden_log(TAU_E_RANGE.0, TAU_E_RANGE.1, |x| fit_on(rows, x).1);
                let rb = 1.0 / fit_on(rows, te).0;
                [rb, te, te * rb]
            });
            elec = ElectricalCi {
                var_r: var_r.max(jk[0]),
                var_tau: c[(1, 1)].max(jk[1]),
                var_l: var_l.max(jk[2]),
            };
            electrical_cond = Some(1.0);
            notes.push(format!(
                "electrical fit explains {:.4} of the current's power",
                1.0 - res / tot.max(1e-300)
            ));
            let tau: Vec<f64> = cur.iter().map(|i| ke * i).collect();
            (
                filter_torque(&bl, &mech, &tau, w),
                Some(1.0 / inv_r),
                Some(tau_e),
            )
        }
        _ => {
            let r = r_used.unwrap_or(1.0);
            let y_of = |tau: f64| filter_torque(&bl, &mech, &torque_of(tau, r), w);
            // The residual relative to the torque's own size (1 − R² up to the mean): τ_e
            // scales the modelled torque, and the absolute residual would shrink with it
            // (a long τ_e, a weak drive, every parameter scaled down: the minimum at the
            // end of the range on a noisy log).
            let tau_e = golden_log(TAU_E_RANGE.0, TAU_E_RANGE.1, |x| {
                let y = y_of(x);
                resid_norm(&y) / y.norm_squared().max(1e-300)
            });
            let y = y_of(tau_e);
            // Joint covariance of the mechanical parameters and τ_e: J = [A, −∂y/∂τ_e]
            // (the residual is A θ − y(τ_e)); τ_e's marginal variance.
            if let Ok((th, _, _)) = bounded_lsq(&mech.a, &y, &lo, &hi) {
                let h = 1e-3 * tau_e;
                let dy = (y_of(tau_e + h) - y_of(tau_e - h)) / (2.0 * h);
                let mut jac = mech.a.clone().insert_column(COLS, 0.0);
                jac.column_mut(COLS).copy_from(&(-dy));
                let e = &mech.a * DVector::from_vec(th) - &y;
                let c = joint_covariance(&jac, e.as_slice(), 2 * mech.hw);
                elec.var_tau = c[(COLS, COLS)];
                elec.var_l = r * r * elec.var_tau;
            }
            (y, r_used.filter(|_| physical), Some(tau_e))
        }
    };
    let (theta, status, at_bound) = bounded_lsq(&mech.a, &y, &lo, &hi)?;
    let th = DVector::from_vec(theta.clone());
    let resid = &mech.a * &th - &y;
    let nr = resid.len();
    let sse = resid.norm_squared();
    let ymean = y.mean();
    let sst: f64 = y.iter().map(|v| (v - ymean).powi(2)).sum();
    let nw = newey_west(resid.as_slice(), 2 * mech.hw);
    let sigma2 = sse / (nr - COLS) as f64 * nw;
    let ata = mech.a.transpose() * &mech.a;
    let cov = ata
        .clone()
        .try_inverse()
        .unwrap_or_else(|| DMatrix::from_element(COLS, COLS, f64::NAN))
        * sigma2;
    let ci = |j: usize| 1.96 * cov[(j, j)].max(0.0).sqrt();
    let mut params = Vec::new();
    let mut robot = None;
    if physical {
        let r = r_est.unwrap_or(f64::NAN);
        let push = |params: &mut Vec<Estimate>, name: &str, unit: &str, j: usize, f: f64| {
            params.push(Estimate {
                name: name.into(),
                unit: unit.into(),
                value: theta[j] * f,
                ci95: ci(j) * f,
                at_bound: at_bound[j],
            });
        };
        push(&mut params, "inertia_total_g_mm2", "g·mm²", 0, 1e9);
        push(
            &mut params,
            KEY.motor.viscous_n_mm_s_per_rad,
            "N·mm·s/rad",
            1,
            1e3,
        );
        push(
            &mut params,
            KEY.wing.drag_n_mm_s2_per_rad2,
            "N·mm·s²/rad²",
            2,
            1e3,
        );
        push(&mut params, KEY.motor.coulomb_n_mm, "N·mm", 3, 1e3);
        push(
            &mut params,
            KEY.wing.stiffness_n_mm_per_rad,
            "N·mm/rad",
            4,
            1e3,
        );
        params.push(Estimate {
            name: KEY.motor.resistance_ohm.into(),
            unit: "Ω".into(),
            value: r,
            ci95: 1.96 * elec.var_r.max(0.0).sqrt(),
            at_bound: false,
        });
        if let Some(te) = tau_e {
            params.push(Estimate {
                name: KEY.motor.inductance_uh.into(),
                unit: "µH".into(),
                value: te * r * 1e6,
                ci95: 1.96 * elec.var_l.max(0.0).sqrt() * 1e6,
                at_bound: tau_at_bound(te),
            });
        }
        params.push(Estimate {
            name: KEY.motor.ke_v_s_per_rad.into(),
            unit: "V·s/rad".into(),
            value: ke,
            ci95: 0.0,
            at_bound: false,
        });
        if mode == "resistance given" {
            notes.push("R given, not estimated (ci95 0)".into());
        }
        if tau_e.is_some_and(tau_at_bound) {
            notes.push(format!(
                "L/R is at the end of its search range [{} µs, {} µs]: the inductance is not \
                 identifiable from this log",
                TAU_E_RANGE.0 * 1e6,
                TAU_E_RANGE.1 * 1e6
            ));
        }
        notes.push(
            "K_e given (calibration), not estimated: without a speed reference it is not identifiable"
                .into(),
        );
        notes.push(
            "the total inertia is identified; the wing/motor split is not (robot file: motor.inertia_g_mm2 kept, wing.inertia_g_mm2 = total − motor)"
                .into(),
        );
        if log.meta("scenario", KEY.wing.model) == Some(WingModel::BladeElement.name()) {
            notes.push(
                "the log's scenario record has wing.model = \"blade_element\": the fitted model is the lumped wing's (the drag law Γ|ω|ω, the hinge losses in b and τc), and the robot file sets wing.model = \"lumped\""
                    .into(),
            );
        }
        robot = Some(
            match robot_scenario(&params, ke, vs, t, RlCompensationMode::On) {
                Ok(s) => s,
                Err(e) => {
                    // The identified L/R can fail the compensation's rule (the current must
                    // decay within the coast): the robot file then runs the uncompensated
                    // mapper, and says so.
                    let Ok(s) = robot_scenario(&params, ke, vs, t, RlCompensationMode::Off) else {
                        return Err(e);
                    };
                    notes.push(format!(
                    "the robot file sets mapper.rl_compensation = \"off\": with the identified \
                     L and R the compensation is refused ({e})"
                ));
                    s
                }
            },
        );
    } else {
        let names = [
            ("I·R/Ke²", "kg·m²·Ω/(V·s)²"),
            ("b·R/Ke²", "N·m·s·Ω/(V·s)²"),
            ("Γ·R/Ke³", "N·m·s²·Ω/(V·s)³"),
            ("τc·R/Ke", "N·m·Ω/(V·s)"),
            ("k·R/Ke²", "N·m·Ω/(V·s)²"),
        ];
        for (j, (nm, u)) in names.iter().enumerate() {
            params.push(Estimate {
                name: (*nm).into(),
                unit: (*u).into(),
                value: theta[j],
                ci95: ci(j),
                at_bound: at_bound[j],
            });
        }
        if let Some(te) = tau_e {
            params.push(Estimate {
                name: "τe = L/R".into(),
                unit: "µs".into(),
                value: te * 1e6,
                ci95: 1.96 * elec.var_tau.max(0.0).sqrt() * 1e6,
                at_bound: tau_at_bound(te),
            });
        }
        notes.push(
            "only groups are identifiable: pass --ke-v-s-per-rad (calibration) and --resistance-ohm (or use a log with a current topic) for I, k, b, Γ, τc".into(),
        );
    }
    Ok(Identification {
        report: IdentifyReport {
            source: bl.source.into(),
            wing: bl.wing.clone(),
            pwm_hz: 1.0 / t,
            supply_v: vs,
            electrical: mode.into(),
            physical,
            excitation: exc,
            parameters: params,
            condition_number: cond,
            electrical_condition_number: electrical_cond,
            r_squared: if sst > 0.0 { 1.0 - sse / sst } else { f64::NAN },
            rms_residual: (sse / nr as f64).sqrt(),
            kernel_ms: o.kernel_ms,
            solver_status: status,
            notes,
        },
        robot,
    })
}

/// The robot scenario: the defaults with the identified parameters, on the lumped wing
/// (`wing.model = "lumped"`: the identified I, Γ are its keys; the blade-element wing
/// would not read them).
fn robot_scenario(
    p: &[Estimate],
    ke: f64,
    vs: f64,
    period: f64,
    rl: RlCompensationMode,
) -> Result<Scenario, SimError> {
    let get = |name: &str| p.iter().find(|e| e.name == name).map(|e| e.value);
    let mut s = Scenario::defaults();
    let motor_inertia = s.params().motor.inertia_g_mm2;
    let total = get("inertia_total_g_mm2").unwrap_or(f64::NAN);
    s.edit(|q| {
        q.sim.name = "identified".into();
        q.wing.model = WingModel::Lumped;
        if total > motor_inertia {
            q.wing.inertia_g_mm2 = total - motor_inertia;
        } else {
            q.motor.inertia_g_mm2 = 0.0;
            q.wing.inertia_g_mm2 = total;
        }
        q.wing.stiffness_n_mm_per_rad = get(KEY.wing.stiffness_n_mm_per_rad).unwrap_or(0.0);
        q.wing.drag_n_mm_s2_per_rad2 = get(KEY.wing.drag_n_mm_s2_per_rad2).unwrap_or(0.0);
        q.motor.viscous_n_mm_s_per_rad = get(KEY.motor.viscous_n_mm_s_per_rad).unwrap_or(0.0);
        q.motor.coulomb_n_mm = get(KEY.motor.coulomb_n_mm).unwrap_or(0.0);
        if let Some(r) = get(KEY.motor.resistance_ohm) {
            q.motor.resistance_ohm = r;
        }
        if let Some(l) = get(KEY.motor.inductance_uh) {
            q.motor.inductance_uh = l.clamp(1.0, 1e5);
        }
        q.motor.ke_v_s_per_rad = ke;
        q.motor.kt_n_mm_per_a = ke * 1e3;
        q.calibration.ke_v_s_per_rad = ke;
        q.bridge.supply_v = vs;
        q.control.pwm_hz = 1.0 / period;
        q.mapper.rl_compensation = rl;
    })?;
    Ok(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    // The RL period average: τ_e → 0 is the ideal |d|(sV_s − emf); it loses charge with
    // τ_e; a coast period carries none.
    #[test]
    fn rl_period_volts_limits() {
        let ideal = 0.4 * (15.0 - 1.0);
        assert!((rl_period_volts(0.4, 1.0, 15.0, 0.8, 1e-9, 5e-4) - ideal).abs() < 1e-4);
        let rl = rl_period_volts(0.4, 1.0, 15.0, 0.8, 22e-6, 5e-4);
        assert!(rl < ideal && rl > 0.9 * ideal, "{rl}");
        assert_eq!(rl_period_volts(0.0, 1.0, 15.0, 0.8, 22e-6, 5e-4), 0.0);
        let neg = rl_period_volts(-0.4, -1.0, 15.0, 0.8, 22e-6, 5e-4);
        assert!((neg + rl).abs() < 1e-12);
    }

    // The filtered derivative: h' * sin equals h * cos·ω (integration by parts) on the grid.
    #[test]
    fn kernel_derivative_is_consistent() {
        let (t, w, f) = (5e-4, 8e-3, 30.0);
        let om = std::f64::consts::TAU * f;
        let (mut a, mut b) = (0.0, 0.0);
        let hw = (w / t) as i64 + 1;
        for j in -hw..=hw {
            let s = j as f64 * t;
            a += dkernel(s, w) * t * (om * (0.1 - s)).sin();
            b += kernel(s, w) * t * om * (om * (0.1 - s)).cos();
        }
        assert!((a - b).abs() < 1e-5 * b.abs(), "{a} vs {b}");
    }

    // The delete-a-block jackknife of a mean is the variance of the mean from the block
    // means, Σ_b (m_b − m̄)² / (B (B − 1)) (equal blocks; the classical identity).
    #[test]
    fn jackknife_of_the_mean_is_the_block_means_variance() {
        let x: Vec<f64> = (0..1000).map(|i| ((i * 37) % 101) as f64 * 0.01).collect();
        let mean = |rows: &[usize]| rows.iter().map(|&i| x[i]).sum::<f64>() / rows.len() as f64;
        let jk = jackknife(x.len(), |rows| [mean(rows), 0.0, 0.0]);
        let b = JACKKNIFE_BLOCKS;
        let m: Vec<f64> = (0..b)
            .map(|j| mean(&(j * 100..(j + 1) * 100).collect::<Vec<_>>()))
            .collect();
        let mbar = m.iter().sum::<f64>() / b as f64;
        let want = m.iter().map(|v| (v - mbar).powi(2)).sum::<f64>() / (b * (b - 1)) as f64;
        assert!(
            (jk[0] - want).abs() <= 1e-12 * want.max(1e-300),
            "{} vs {want}",
            jk[0]
        );
        assert_eq!(jk[1], 0.0);
        assert!(jackknife(5, |_| [1.0; 3])[0].is_nan());
    }

    // τ_e at the ends of its search range is flagged, inside it is not.
    #[test]
    fn tau_at_the_range_ends_is_at_bound() {
        assert!(tau_at_bound(TAU_E_RANGE.0) && tau_at_bound(TAU_E_RANGE.1 * 0.995));
        assert!(!tau_at_bound(22e-6) && !tau_at_bound(TAU_E_RANGE.1 * 0.9));
    }

    // A sine's spectrum is one line; two incommensurate sines are not.
    #[test]
    fn spectrum_check_sees_one_line() {
        let dt = 1e-3;
        let one: Vec<f64> = (0..4000)
            .map(|i| (std::f64::consts::TAU * 21.7 * i as f64 * dt).sin())
            .collect();
        assert!(spectrum_check(&one, dt).1 < 0.05);
        let two: Vec<f64> = (0..4000)
            .map(|i| {
                let t = i as f64 * dt;
                (std::f64::consts::TAU * 21.7 * t).sin() + (std::f64::consts::TAU * 13.1 * t).sin()
            })
            .collect();
        assert!(spectrum_check(&two, dt).1 > 0.3);
    }
}
