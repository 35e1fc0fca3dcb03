//! Back-EMF → speed calibration, fitted as a monotone piecewise-linear table by isotonic
//! least squares (a QP solved with Clarabel), from a simulated calibration run or from a
//! recorded calibration log (a rig with an encoder or a tachometer: the paper's
//! "calibration measurement curve", Fig. 1E).
//!
//! # Calibration run (simulated)
//!
//! The robot is driven synchronously (`sim.mode = "sync"`, the scenario's `sync.*`
//! settings) with the synchronised estimator's sampling plan, so that the coast-window
//! ADC readings `v_i = OUT1 − OUT2` (divider, noise and quantisation included) can be
//! paired with the true stroke velocity `ω_i` at each sample instant — what a bench
//! calibration against an encoder would record ([`simulated_log`]).
//!
//! # Calibration log (recorded)
//!
//! [`read_calibration_log`] reads the same pairs from a file (format told by its first
//! bytes: the MCAP magic, else CSV):
//!
//! - **CSV**: a header line, then one line per terminal reading. Columns: `v_diff_v`
//!   (`OUT1 − OUT2` in the coast window, V) or both `v1_v` and `v2_v`; `omega_ref_rad_s`
//!   (the reference speed at the reading's instant, output shaft, rad/s); `t_s` optional
//!   (s). Other columns are ignored. Every row must have the header's number of fields (a
//!   cut last line is a truncated file) and finite numbers in the columns used.
//! - **MCAP** (JSON messages, as `dsa-sim run --out` and `telemetry-to-mcap` write them):
//!   the readings on `/<wing>/terminals` (field `v_diff_v`) and the reference on
//!   `/<wing>/reference` (field `omega_rad_s`), each stamped with its log time; the
//!   reference is interpolated linearly to each reading's instant (readings outside the
//!   reference's time span are dropped). `<wing>` is `wing0`, `left` or `right` (the
//!   first with both topics) unless given.
//!
//! [`CalibrationLog::to_csv`] and [`CalibrationLog::write_mcap`] write the same formats
//! (e.g. a simulated rig's log, with the true speed as the reference).
//!
//! # Fit
//!
//! Readings with `|v|` above `estimator.reject_above_v` (the estimator's own rejection)
//! or non-finite are dropped. The reference speeds must then cover at least
//! `±min_speed_rad_s` (default 100 rad/s, ≈ 60 % of the default robot's self-excited
//! peak stroke speed 2π · 21.9 Hz · 67.4° ≈ 162 rad/s; the table extrapolates its end
//! segments beyond its knots): a log that does not is refused, nothing written.
//!
//! Knots `x_0 < … < x_{K−1}` are spread over the observed voltage range (quantiles), the
//! table is `f(v) = Σ_j y_j h_j(v)` with hat functions `h_j` (linear interpolation), and
//!
//! ```text
//! minimise  Σ_i (ω_i − f(v_i))²   subject to   y_{j+1} − y_j ≥ 0
//! ```
//!
//! i.e. `½ yᵀ (2 HᵀH) y − (2 Hᵀω)ᵀ y` with `A y + s = 0, s ∈ ℝ₊^{K−1}`, `A = [y_j − y_{j+1}]`
//! (Clarabel's standard form). A tiny ridge (1e-9 of the trace) keeps `P` definite if a knot
//! interval holds no data. The result feeds `calibration.form = "table"`
//! (dsa-core's `Calibration::Table`, at most 16 points).
//!
//! Figure: the paper's Methods calibration curve (no figure panel); used by
//! `dsa-sim calibrate [--log FILE]`; tests: the unit tests below, `host-sim/tests/cli.rs`
//! and `host-sim/tests/calibrate_log.rs`.

use std::path::Path;

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettingsBuilder, DefaultSolver, IPSolver, SolverStatus, SupportedConeT,
};
use serde::Serialize;

use dsa_core::controller::Mode;

use crate::config::params::EstimatorMethod;
use crate::config::scenario::Scenario;
use crate::error::SimError;
use crate::io::atomic::{write_atomic_with, Partial};
use crate::io::mcap_in::read_mcap;
use crate::io::mcap_out::{json_channel, mcap_err, message, ns, open};
use crate::sim::simulate;

/// Options of a calibration.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CalibrationOptions {
    /// Number of table points, 2 to 16.
    pub points: usize,
    /// Speed (rad/s) the reference must reach in both directions (the log must cover
    /// `[−min_speed_rad_s, +min_speed_rad_s]`); default 100.
    pub min_speed_rad_s: f64,
}

/// The default of [`CalibrationOptions::min_speed_rad_s`] (rad/s): ≈ 60 % of the default
/// robot's self-excited peak stroke speed (≈ 162 rad/s at 21.9 Hz, 67.4°).
pub const DEFAULT_MIN_SPEED_RAD_S: f64 = 100.0;

impl Default for CalibrationOptions {
    fn default() -> Self {
        CalibrationOptions {
            points: 9,
            min_speed_rad_s: DEFAULT_MIN_SPEED_RAD_S,
        }
    }
}

/// A fitted table.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CalibrationFit {
    /// Knot voltages (V), increasing.
    pub volts: Vec<f64>,
    /// Speeds at the knots (rad/s), non-decreasing.
    pub omega_rad_s: Vec<f64>,
    /// Samples used.
    pub samples: usize,
    /// RMS residual of the table (rad/s).
    pub rms_residual_rad_s: f64,
    /// Slope of an ordinary least-squares line through the data (V·s/rad), for comparison
    /// with `motor.ke_v_s_per_rad`.
    pub linear_ke_v_s_per_rad: f64,
    /// Solver status.
    pub status: String,
}

impl CalibrationFit {
    /// The TOML lines that select this table (what `dsa-sim calibrate` prints and writes
    /// with `--out`).
    ///
    /// Written by hand, not with the `toml` crate: every number has exactly six decimals
    /// (`1.500000`), the file format users have, and `toml` would write the shortest
    /// round-trip form instead (`1.5`, `0.12345678901234`). The text is valid TOML (the
    /// test reads it back with `toml`).
    #[must_use]
    pub fn to_toml(&self) -> String {
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x:.6}"))
                .collect::<Vec<_>>()
                .join(", ")
        };
        format!(
            "[calibration]\nform = \"table\"\ntable_volts = [{}]\ntable_omega_rad_s = [{}]\n",
            list(&self.volts),
            list(&self.omega_rad_s)
        )
    }
}

/// Fits a monotone table to `(volts, omega)` pairs with `k` knots.
pub fn fit_monotone_table(v: &[f64], w: &[f64], k: usize) -> Result<CalibrationFit, SimError> {
    let n = v.len().min(w.len());
    if !(2..=16).contains(&k) {
        return Err(SimError::invalid("points", k, "must be in [2, 16]"));
    }
    if n < 2 * k {
        return Err(SimError::Request(format!(
            "calibration needs at least {} samples, got {n}",
            2 * k
        )));
    }
    let mut sorted: Vec<f64> = v[..n].to_vec();
    sorted.sort_by(f64::total_cmp);
    let mut knots: Vec<f64> = (0..k)
        .map(|j| sorted[((n - 1) as f64 * j as f64 / (k - 1) as f64).round() as usize])
        .collect();
    knots.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    if knots.len() < 2 {
        return Err(SimError::Request(
            "calibration samples span no voltage range".into(),
        ));
    }
    let k = knots.len();
    // Hat-basis normal equations.
    let mut hth = vec![vec![0.0; k]; k];
    let mut htw = vec![0.0; k];
    for i in 0..n {
        let x = v[i].clamp(knots[0], knots[k - 1]);
        let mut j = 0;
        while j + 2 < k && x > knots[j + 1] {
            j += 1;
        }
        let f = (x - knots[j]) / (knots[j + 1] - knots[j]);
        let (a, b) = (1.0 - f, f);
        hth[j][j] += a * a;
        hth[j][j + 1] += a * b;
        hth[j + 1][j] += a * b;
        hth[j + 1][j + 1] += b * b;
        htw[j] += a * w[i];
        htw[j + 1] += b * w[i];
    }
    let trace: f64 = (0..k).map(|j| hth[j][j]).sum();
    let ridge = 1e-9 * trace.max(1.0);
    // Upper triangle of P = 2 HᵀH, column-major (CSC).
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for c in 0..k {
        for (r, row) in hth.iter().enumerate().take(c + 1) {
            let mut x = 2.0 * row[c];
            if r == c {
                x += 2.0 * ridge;
            }
            if x != 0.0 {
                rowval.push(r);
                nzval.push(x);
            }
        }
        colptr.push(rowval.len());
    }
    let p = CscMatrix::new(k, k, colptr, rowval, nzval);
    let q: Vec<f64> = htw.iter().map(|x| -2.0 * x).collect();
    // A y + s = 0, s ≥ 0 with rows y_j − y_{j+1}.
    let m = k - 1;
    let (mut colptr, mut rowval, mut nzval) = (vec![0usize], Vec::new(), Vec::new());
    for c in 0..k {
        if c >= 1 {
            rowval.push(c - 1);
            nzval.push(-1.0);
        }
        if c < m {
            rowval.push(c);
            nzval.push(1.0);
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(m, k, colptr, rowval, nzval);
    let b = vec![0.0; m];
    let cones = [SupportedConeT::NonnegativeConeT(m)];
    let settings = DefaultSettingsBuilder::default()
        .verbose(false)
        .build()
        .map_err(|e| SimError::Solver(format!("{e:?}")))?;
    let mut solver = DefaultSolver::new(&p, &q, &a, &b, &cones, settings)
        .map_err(|e| SimError::Solver(format!("{e}")))?;
    solver.solve();
    let status = solver.solution.status;
    if !matches!(status, SolverStatus::Solved | SolverStatus::AlmostSolved) {
        return Err(SimError::Solver(format!("{status:?}")));
    }
    let mut y = solver.solution.x.clone();
    // Remove solver round-off so that the table is exactly monotone.
    for j in 1..k {
        if y[j] < y[j - 1] {
            y[j] = y[j - 1];
        }
    }
    let eval = |x: f64| {
        let x = x.clamp(knots[0], knots[k - 1]);
        let mut j = 0;
        while j + 2 < k && x > knots[j + 1] {
            j += 1;
        }
        let f = (x - knots[j]) / (knots[j + 1] - knots[j]);
        y[j] + f * (y[j + 1] - y[j])
    };
    let rms = ((0..n).map(|i| (w[i] - eval(v[i])).powi(2)).sum::<f64>() / n as f64).sqrt();
    let (mw, mv) = (
        w[..n].iter().sum::<f64>() / n as f64,
        v[..n].iter().sum::<f64>() / n as f64,
    );
    let sxy: f64 = (0..n).map(|i| (w[i] - mw) * (v[i] - mv)).sum();
    let sxx: f64 = (0..n).map(|i| (w[i] - mw).powi(2)).sum();
    Ok(CalibrationFit {
        volts: knots,
        omega_rad_s: y,
        samples: n,
        rms_residual_rad_s: rms,
        linear_ke_v_s_per_rad: if sxx > 0.0 { sxy / sxx } else { f64::NAN },
        status: format!("{status:?}"),
    })
}

/// Pairs of terminal readings and reference speeds: a calibration rig's log.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct CalibrationLog {
    /// Instant of each reading (s); NaN where the log has none (a CSV without `t_s`).
    pub t_s: Vec<f64>,
    /// Differential terminal reading `OUT1 − OUT2` (V).
    pub v_diff_v: Vec<f64>,
    /// Reference speed at the reading's instant (rad/s, output shaft).
    pub omega_ref_rad_s: Vec<f64>,
}

/// CSV column of the reading's instant (optional).
pub const CSV_TIME: &str = "t_s";
/// CSV column of the differential reading.
pub const CSV_V_DIFF: &str = "v_diff_v";
/// CSV columns of the two terminals (instead of [`CSV_V_DIFF`]).
pub const CSV_V1_V2: [&str; 2] = ["v1_v", "v2_v"];
/// CSV column of the reference speed.
pub const CSV_REFERENCE: &str = "omega_ref_rad_s";
/// MCAP topic group of the readings (`/<wing>/terminals`) and its field.
pub const MCAP_TERMINALS: (&str, &str) = ("terminals", "v_diff_v");
/// MCAP topic group of the reference speed (`/<wing>/reference`) and its field.
pub const MCAP_REFERENCE: (&str, &str) = ("reference", "omega_rad_s");

impl CalibrationLog {
    /// The CSV text of the log: `t_s,v_diff_v,omega_ref_rad_s`, numbers in Rust's
    /// shortest round-trip form (read back exactly).
    #[must_use]
    pub fn to_csv(&self) -> String {
        crate::io::csv::table(
            &[CSV_TIME, CSV_V_DIFF, CSV_REFERENCE],
            (0..self.v_diff_v.len()).map(|i| {
                [
                    format!("{}", self.t_s[i]),
                    format!("{}", self.v_diff_v[i]),
                    format!("{}", self.omega_ref_rad_s[i]),
                ]
            }),
        )
    }

    /// Writes the log as MCAP (`/<wing>/terminals` with `v_diff_v`, `/<wing>/reference`
    /// with `omega_rad_s`, both stamped `t_s`), atomically (`<path>.partial`, renamed when
    /// complete). Every reading needs a finite, non-negative, non-decreasing `t_s`.
    pub fn write_mcap(&self, path: &Path, wing: &str) -> Result<(), SimError> {
        let ok = self.t_s.iter().all(|t| t.is_finite() && *t >= 0.0)
            && self.t_s.windows(2).all(|p| p[1] >= p[0]);
        if !ok {
            return Err(SimError::Request(
                "a calibration MCAP needs finite, non-negative, non-decreasing reading instants"
                    .into(),
            ));
        }
        write_atomic_with(path, Partial::Appended, |tmp| {
            let mut w = open(tmp)?;
            let term = [MCAP_TERMINALS.1];
            let refr = [MCAP_REFERENCE.1];
            let ct = json_channel(
                &mut w,
                "dsa_wing.calibration_terminals",
                &format!("/{wing}/{}", MCAP_TERMINALS.0),
                &term,
                &[("wing", wing)],
            )?;
            let cr = json_channel(
                &mut w,
                "dsa_wing.calibration_reference",
                &format!("/{wing}/{}", MCAP_REFERENCE.0),
                &refr,
                &[("wing", wing)],
            )?;
            let mut seq = 0u32;
            for i in 0..self.v_diff_v.len() {
                for (c, f, x) in [
                    (ct, &term, self.v_diff_v[i]),
                    (cr, &refr, self.omega_ref_rad_s[i]),
                ] {
                    seq = seq.wrapping_add(1);
                    let t = ns(self.t_s[i]);
                    w.write_to_known_channel(
                        &mcap::records::MessageHeader {
                            channel_id: c,
                            sequence: seq,
                            log_time: t,
                            publish_time: t,
                        },
                        message(f, &[x]).as_bytes(),
                    )
                    .map_err(mcap_err)?;
                }
            }
            w.finish().map_err(mcap_err)?;
            Ok(())
        })
    }
}

/// Runs the calibration experiment on a scenario (synchronous drive, synchronised
/// sampling) and returns every terminal reading with the true speed at its instant as
/// the reference: what a rig with an ideal encoder would log.
pub fn simulated_log(s: &Scenario) -> Result<CalibrationLog, SimError> {
    let mut c = s.clone();
    c.edit(|p| {
        p.sim.mode = Mode::Sync;
        p.estimator.method = EstimatorMethod::Synchronized;
    })?;
    let run = simulate(&c)?;
    let sa = &run.samples;
    Ok(CalibrationLog {
        t_s: sa.t.clone(),
        v_diff_v: sa.v1.iter().zip(&sa.v2).map(|(a, b)| a - b).collect(),
        omega_ref_rad_s: sa.omega_true.clone(),
    })
}

/// Fits the table to a calibration log: drops readings above `reject_above` (V, the
/// estimator's `estimator.reject_above_v`) or non-finite, refuses a log whose reference
/// speeds do not cover `±opts.min_speed_rad_s`, then [`fit_monotone_table`].
pub fn fit_log(
    log: &CalibrationLog,
    reject_above: f64,
    opts: &CalibrationOptions,
) -> Result<CalibrationFit, SimError> {
    let s = opts.min_speed_rad_s;
    if !(s.is_finite() && s >= 0.0) {
        return Err(SimError::invalid(
            "min_speed_rad_s",
            s,
            "must be finite and ≥ 0",
        ));
    }
    let (mut v, mut w) = (Vec::new(), Vec::new());
    for (d, o) in log.v_diff_v.iter().zip(&log.omega_ref_rad_s) {
        if d.is_finite() && o.is_finite() && d.abs() <= reject_above {
            v.push(*d);
            w.push(*o);
        }
    }
    let lo = w.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = w.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if w.is_empty() || lo > -s || hi < s {
        let range = if w.is_empty() {
            "no usable reading".to_string()
        } else {
            format!("reference speeds [{lo:.1}, {hi:.1}] rad/s")
        };
        return Err(SimError::Request(format!(
            "the calibration log does not cover the speed range: {range} in {} readings \
             with |v_diff_v| ≤ {reject_above} V; it must reach −{s} and +{s} rad/s \
             (min_speed_rad_s): drive the rig faster in both directions, or lower the \
             requirement",
            v.len()
        )));
    }
    fit_monotone_table(&v, &w, opts.points)
}

/// Runs the calibration experiment on a scenario and fits the table
/// ([`simulated_log`], then [`fit_log`] with the scenario's `estimator.reject_above_v`).
pub fn calibrate(s: &Scenario, opts: &CalibrationOptions) -> Result<CalibrationFit, SimError> {
    let log = simulated_log(s)?;
    fit_log(&log, s.estimator().reject_above, opts)
}

/// Fits the table to a recorded calibration log read from `path`
/// ([`read_calibration_log`]), with the scenario's `estimator.reject_above_v`.
pub fn calibrate_from_file(
    s: &Scenario,
    path: &Path,
    wing: Option<&str>,
    opts: &CalibrationOptions,
) -> Result<CalibrationFit, SimError> {
    let log = read_calibration_log(path, wing)?;
    fit_log(&log, s.estimator().reject_above, opts).map_err(|e| match e {
        SimError::Request(m) => SimError::Request(format!("{}: {m}", path.display())),
        other => other,
    })
}

/// Reads a calibration log (MCAP if the file starts with the MCAP magic, else CSV; the
/// formats are in the module docs). Errors name the file and the missing column, topic or
/// field, or the line that is cut or not a number.
pub fn read_calibration_log(path: &Path, wing: Option<&str>) -> Result<CalibrationLog, SimError> {
    let bytes = std::fs::read(path).map_err(|e| SimError::Io {
        path: path.display().to_string(),
        source: e,
    })?;
    let named = |e: SimError| match e {
        SimError::Request(m) => SimError::Request(format!("{}: {m}", path.display())),
        SimError::Mcap(m) => SimError::Mcap(format!("{}: {m}", path.display())),
        other => other,
    };
    if bytes.starts_with(b"\x89MCAP") {
        calibration_log_from_mcap(&bytes, wing).map_err(named)
    } else {
        calibration_log_from_csv(&bytes).map_err(named)
    }
}

/// Parses a calibration CSV (module docs).
pub fn calibration_log_from_csv(bytes: &[u8]) -> Result<CalibrationLog, SimError> {
    let mut r = ::csv::ReaderBuilder::new()
        .has_headers(true)
        .flexible(false)
        .trim(::csv::Trim::All)
        .from_reader(bytes);
    let header: Vec<String> = r
        .headers()
        .map_err(|e| SimError::Request(format!("CSV header: {e}")))?
        .iter()
        .map(str::to_string)
        .collect();
    let col = |name: &str| header.iter().position(|h| h == name);
    let need = format!(
        "a calibration CSV needs the columns `{CSV_V_DIFF}` (or `{}` and `{}`) and \
         `{CSV_REFERENCE}`, optionally `{CSV_TIME}`; the header has: {}",
        CSV_V1_V2[0],
        CSV_V1_V2[1],
        header.join(", ")
    );
    let reading = match (col(CSV_V_DIFF), col(CSV_V1_V2[0]), col(CSV_V1_V2[1])) {
        (Some(d), _, _) => (d, None),
        (None, Some(a), Some(b)) => (a, Some(b)),
        _ => {
            return Err(SimError::Request(format!(
                "no column `{CSV_V_DIFF}`: {need}"
            )))
        }
    };
    let reference = col(CSV_REFERENCE)
        .ok_or_else(|| SimError::Request(format!("no column `{CSV_REFERENCE}`: {need}")))?;
    let time = col(CSV_TIME);
    let cut = if bytes.ends_with(b"\n") {
        ""
    } else {
        "; the file does not end with a line break (truncated?)"
    };
    let mut log = CalibrationLog::default();
    for (i, rec) in r.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| {
            SimError::Request(format!(
                "line {line}: {e} (the header has {} fields; a truncated file?){cut}",
                header.len()
            ))
        })?;
        let num = |c: usize| -> Result<f64, SimError> {
            let text = rec.get(c).unwrap_or("");
            match text.parse::<f64>() {
                Ok(x) if x.is_finite() => Ok(x),
                _ => Err(SimError::Request(format!(
                    "line {line}, column `{}`: `{text}` is not a finite number{cut}",
                    header[c]
                ))),
            }
        };
        let v = match reading {
            (d, None) => num(d)?,
            (a, Some(b)) => num(a)? - num(b)?,
        };
        log.v_diff_v.push(v);
        log.omega_ref_rad_s.push(num(reference)?);
        log.t_s.push(match time {
            Some(c) => num(c)?,
            None => f64::NAN,
        });
    }
    Ok(log)
}

/// Reads a calibration MCAP from its bytes (module docs).
pub fn calibration_log_from_mcap(
    bytes: &[u8],
    wing: Option<&str>,
) -> Result<CalibrationLog, SimError> {
    let mcap = read_mcap(bytes)?;
    let wings: Vec<&str> = match wing {
        Some(w) => vec![w],
        None => vec!["wing0", "left", "right"],
    };
    let topic = |w: &str, g: &str| format!("/{w}/{g}");
    let found = wings.iter().find(|w| {
        mcap.topic(&topic(w, MCAP_TERMINALS.0)).is_some()
            && mcap.topic(&topic(w, MCAP_REFERENCE.0)).is_some()
    });
    let Some(w) = found else {
        return Err(SimError::Request(format!(
            "no /<wing>/{} and /<wing>/{} topics (looked for {}): a calibration log needs the \
             terminal readings (`{}`) and a reference speed from an encoder or tachometer \
             (`{}`, rad/s)",
            MCAP_TERMINALS.0,
            MCAP_REFERENCE.0,
            wings.join(", "),
            MCAP_TERMINALS.1,
            MCAP_REFERENCE.1
        )));
    };
    let (tn, rn) = (topic(w, MCAP_TERMINALS.0), topic(w, MCAP_REFERENCE.0));
    let term = mcap.topic(&tn).expect("checked");
    let refr = mcap.topic(&rn).expect("checked");
    let v = term.field(&tn, MCAP_TERMINALS.1)?;
    let o = refr.field(&rn, MCAP_REFERENCE.1)?;
    // The reference's finite points, in time order.
    let mut pts: Vec<(f64, f64)> = refr
        .t
        .iter()
        .zip(o)
        .filter(|(t, x)| t.is_finite() && x.is_finite())
        .map(|(t, x)| (*t, *x))
        .collect();
    pts.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut log = CalibrationLog::default();
    for (t, x) in term.t.iter().zip(v) {
        let j = pts.partition_point(|p| p.0 < *t);
        let w = if j < pts.len() && pts[j].0 == *t {
            pts[j].1
        } else if j == 0 || j == pts.len() {
            continue;
        } else {
            let (a, b) = (pts[j - 1], pts[j]);
            a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)
        };
        log.t_s.push(*t);
        log.v_diff_v.push(*x);
        log.omega_ref_rad_s.push(w);
    }
    Ok(log)
}

#[cfg(test)]
mod tests {
    use super::*;

    // Noisy data from a known monotone curve (a line with a kink): the fitted table is
    // monotone and within noise of the truth at the knots.
    #[test]
    fn isotonic_fit_recovers_a_monotone_curve() {
        let truth = |x: f64| if x < 0.0 { 60.0 * x } else { 70.0 * x };
        let mut v = Vec::new();
        let mut w = Vec::new();
        let mut state = 12345u64;
        for i in 0..4000 {
            let x = -3.0 + 6.0 * i as f64 / 3999.0;
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            let noise = ((state >> 11) as f64 / (1u64 << 53) as f64 - 0.5) * 2.0;
            v.push(x);
            w.push(truth(x) + noise);
        }
        let fit = fit_monotone_table(&v, &w, 9).unwrap();
        assert!(fit.omega_rad_s.windows(2).all(|p| p[1] >= p[0]));
        for (x, y) in fit.volts.iter().zip(&fit.omega_rad_s) {
            assert!((y - truth(*x)).abs() < 0.5, "{x}: {y} vs {}", truth(*x));
        }
        assert!(fit.rms_residual_rad_s < 0.7);
    }

    #[test]
    fn the_toml_snippet_has_six_decimals_and_reads_back() {
        let fit = CalibrationFit {
            volts: vec![-1.5, 0.0, 0.123_456_789],
            omega_rad_s: vec![-90.0, 0.0, 7.000_000_4],
            samples: 3,
            rms_residual_rad_s: 0.0,
            linear_ke_v_s_per_rad: 0.0,
            status: "Solved".into(),
        };
        let text = fit.to_toml();
        assert_eq!(
            text,
            "[calibration]\nform = \"table\"\n\
             table_volts = [-1.500000, 0.000000, 0.123457]\n\
             table_omega_rad_s = [-90.000000, 0.000000, 7.000000]\n"
        );
        let t: toml::Table = toml::from_str(&text).unwrap();
        let c = t["calibration"].as_table().unwrap();
        assert_eq!(c["form"].as_str(), Some("table"));
        let v: Vec<f64> = c["table_volts"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_float().unwrap())
            .collect();
        assert_eq!(v, [-1.5, 0.0, 0.123457]);
    }

    // Data that violate monotonicity locally: the constraint binds and the result is
    // the isotonic (pool-adjacent-violators) answer — flat over the violation.
    #[test]
    fn constraint_binds_on_decreasing_data() {
        let v: Vec<f64> = (0..100).map(|i| i as f64 / 99.0).collect();
        let w: Vec<f64> = v.iter().map(|x| if *x < 0.5 { 1.0 } else { 0.0 }).collect();
        let fit = fit_monotone_table(&v, &w, 4).unwrap();
        let (lo, hi) = (fit.omega_rad_s[0], fit.omega_rad_s[3]);
        assert!(fit.omega_rad_s.windows(2).all(|p| p[1] >= p[0] - 1e-12));
        assert!(
            (hi - lo).abs() < 1e-4,
            "flat fit expected: {:?}",
            fit.omega_rad_s
        );
    }
}
