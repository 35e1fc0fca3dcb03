//! From a log to a robot, and from a target wingbeat to dSA gains: `dsa_sim`'s identify
//! (`dsa_sim::studies::identify`), tune (`dsa_sim::studies::tune`) and calibrate
//! (`dsa_sim::studies::calibrate`), the computations behind `dsa-sim identify`, `tune` and
//! `calibrate`.
//!
//! Each returns the CLI's `--json` object as plain Python objects (the serde form of the
//! library's report) and what the CLI writes with `--out` (the robot scenario, the
//! `[calibration]` snippet). Numeric arguments are real numbers (not `bool` or `str`),
//! refused with a `ParameterError` naming the Python argument; the GIL is released while
//! computing.

use std::path::PathBuf;

use dsa_sim::studies::calibrate::{
    calibrate as sim_calibrate, calibrate_from_file, CalibrationOptions, DEFAULT_MIN_SPEED_RAD_S,
};
use dsa_sim::studies::identify::{identify_file, IdentifyOptions};
use dsa_sim::SimError;
use pyo3::prelude::*;

use crate::convert::{is_bool, real_arg, to_py_plain};
use crate::errors::{parameter_error, IntoPyResult};
use crate::scenario::Scenario;

/// The library names its options after the CLI's (`--ke-v-s-per-rad`); from Python they
/// are the keyword arguments (`ke_v_s_per_rad`).
fn python_names(e: SimError) -> SimError {
    match e {
        SimError::InvalidValue {
            key,
            value,
            allowed,
        } if key.starts_with("--") => SimError::InvalidValue {
            key: key.trim_start_matches("--").replace('-', "_"),
            value,
            allowed,
        },
        other => other,
    }
}

/// An optional real argument (`None` stays `None`).
fn opt_real(name: &str, obj: Option<&Bound<'_, PyAny>>, allowed: &str) -> PyResult<Option<f64>> {
    obj.filter(|o| !o.is_none())
        .map(|o| real_arg(name, o, allowed))
        .transpose()
}

/// Identifies the robot in the MCAP log `log` (a simulator run or a `telemetry-to-mcap`
/// file) from the board's signals only, as `dsa-sim identify LOG`. Returns
/// `(report, robot)`: the `--json` report as a dict, and the identified robot as a
/// `Scenario` (what `--out robot.toml` writes) or `None` when only parameter groups are
/// identifiable. Options as the CLI's: `ke_v_s_per_rad` (`--ke-v-s-per-rad`),
/// `resistance_ohm`, `use_current` (not `--no-current`), `supply_v`, `kernel_ms` (default
/// 8), `wing`. A log that does not excite the system is a `ValueError` naming the run to
/// record instead; an unreadable or truncated file an `OSError`.
#[pyfunction]
#[pyo3(signature = (log, *, ke_v_s_per_rad = None, resistance_ohm = None, use_current = true,
                    supply_v = None, kernel_ms = None, wing = None))]
#[allow(clippy::too_many_arguments)]
pub fn identify<'py>(
    py: Python<'py>,
    log: PathBuf,
    ke_v_s_per_rad: Option<&Bound<'py, PyAny>>,
    resistance_ohm: Option<&Bound<'py, PyAny>>,
    use_current: bool,
    supply_v: Option<&Bound<'py, PyAny>>,
    kernel_ms: Option<&Bound<'py, PyAny>>,
    wing: Option<String>,
) -> PyResult<(Bound<'py, PyAny>, Option<Scenario>)> {
    let real = "must be a real number";
    let o = IdentifyOptions {
        ke_v_s_per_rad: opt_real("ke_v_s_per_rad", ke_v_s_per_rad, real)?,
        resistance_ohm: opt_real("resistance_ohm", resistance_ohm, real)?,
        use_current,
        supply_v: opt_real("supply_v", supply_v, real)?,
        kernel_ms: opt_real("kernel_ms", kernel_ms, real)?
            .unwrap_or(IdentifyOptions::default().kernel_ms),
        wing,
        ..IdentifyOptions::default()
    };
    let id = py
        .detach(|| identify_file(&log, &o).map_err(python_names))
        .py_err(py)?;
    let report = to_py_plain(py, &id.report)?;
    Ok((report, id.robot.map(|inner| Scenario { inner })))
}

/// Tunes μ and r3 of `scenario` (κ held) for a target steady frequency (Hz) and half
/// amplitude (°), as `dsa-sim tune --frequency-hz F --amplitude-deg A`. Returns
/// `(report, tuned)`: the `--json` report as a dict (`dsa.mu`, `dsa.r3_per_s`,
/// `dsa.kappa` at its top level, `reachable`, the margins, every run) and the scenario
/// with the chosen (or nearest reachable) gains. An unreachable target is not an error:
/// `reachable` is false and `message` says what is reachable nearest to it.
#[pyfunction]
#[pyo3(signature = (scenario, frequency_hz, amplitude_deg))]
pub fn tune<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    frequency_hz: &Bound<'py, PyAny>,
    amplitude_deg: &Bound<'py, PyAny>,
) -> PyResult<(Bound<'py, PyAny>, Scenario)> {
    let f = real_arg("frequency_hz", frequency_hz, "must be in (0, 500]")?;
    let a = real_arg("amplitude_deg", amplitude_deg, "must be in (0, 180]")?;
    let base = scenario.inner.clone();
    let (r, tuned) = py
        .detach(|| {
            let r = dsa_sim::studies::tune::tune(&base, f, a).map_err(python_names)?;
            let mut s = base.clone();
            s.edit(|p| {
                p.dsa.mu = r.mu;
                p.dsa.r3_per_s = r.r3_per_s;
            })?;
            Ok::<_, SimError>((r, s))
        })
        .py_err(py)?;
    Ok((to_py_plain(py, &r)?, Scenario { inner: tuned }))
}

/// Fits the monotone back-EMF → speed table, as `dsa-sim calibrate`: from the scenario's
/// simulated calibration run, or with `log` from a recorded calibration log (CSV or
/// MCAP: terminal readings and a reference speed, `--log`). `points` (2–16, default 9),
/// `min_speed_rad_s` (the speed the reference must reach in both directions, default
/// 100), `wing` (MCAP topic prefix). Returns `(fit, toml)`: the `--json` object as a dict
/// and the `[calibration]` snippet `--out` writes.
#[pyfunction]
#[pyo3(signature = (scenario, *, log = None, points = None, min_speed_rad_s = None, wing = None))]
pub fn calibrate<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    log: Option<PathBuf>,
    points: Option<&Bound<'py, PyAny>>,
    min_speed_rad_s: Option<&Bound<'py, PyAny>>,
    wing: Option<String>,
) -> PyResult<(Bound<'py, PyAny>, String)> {
    let points = match points.filter(|o| !o.is_none()) {
        None => CalibrationOptions::default().points,
        Some(o) => {
            let shown = || o.repr().map(|r| r.to_string()).unwrap_or_default();
            let allowed = "must be an integer in [2, 16]";
            if is_bool(o) {
                return Err(parameter_error(py, "points", &shown(), allowed));
            }
            match o
                .extract::<i64>()
                .ok()
                .and_then(|n| usize::try_from(n).ok())
            {
                Some(n) => n,
                None => return Err(parameter_error(py, "points", &shown(), allowed)),
            }
        }
    };
    let opts = CalibrationOptions {
        points,
        min_speed_rad_s: opt_real("min_speed_rad_s", min_speed_rad_s, "must be finite and ≥ 0")?
            .unwrap_or(DEFAULT_MIN_SPEED_RAD_S),
    };
    let s = scenario.inner.clone();
    let fit = py
        .detach(|| match &log {
            Some(path) => calibrate_from_file(&s, path, wing.as_deref(), &opts),
            None => sim_calibrate(&s, &opts),
        })
        .py_err(py)?;
    Ok((to_py_plain(py, &fit)?, fit.to_toml()))
}
