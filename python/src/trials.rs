//! Monte Carlo flight trials (`dsa_sim::studies::trials`, paper Fig. 7F–H): a range of
//! trial indices flown in parallel with the GIL released, per-trial numpy arrays out; the
//! Wilson interval; one trial flown again with its trajectory recorded.
//!
//! A range `first .. first + count` is what one executor task runs (`dsa_wing.trials`
//! splits `0 .. n` into ranges); trial `i` depends on the scenario's `sim.seed` and `i`
//! only, so any split gives the same trials.

use dsa_sim::plant::body::BodyState;
use dsa_sim::studies::flight::FlightOutcome;
use dsa_sim::studies::trials::{
    fly_trial, parse_mode, run_range, wilson, TrialOptions, TrialResult, Z95,
};
use dsa_sim::SimError;
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::to_py_plain;
use crate::errors::IntoPyResult;
use crate::scenario::Scenario;
use crate::study::pool;

/// The outcome words, in the order of their codes (`outcome_code`): 0 success,
/// 1 tip_over, 2 sinking, 3 escape.
pub const OUTCOMES: [&str; 4] = ["success", "tip_over", "sinking", "escape"];

fn code(o: FlightOutcome) -> u8 {
    match o {
        FlightOutcome::Success => 0,
        FlightOutcome::TipOver => 1,
        FlightOutcome::Sinking => 2,
        FlightOutcome::Escape => 3,
    }
}

/// Checks a number of trials as `dsa-sim trials --n` does (1 ..=
/// `dsa_sim::io::limits::MAX_TRIALS`), the error naming `name`.
#[pyfunction]
#[pyo3(signature = (n, name = "n"))]
pub fn check_trials(py: Python<'_>, n: u64, name: &str) -> PyResult<()> {
    dsa_sim::io::limits::check_trials(name, n).py_err(py)
}

/// Checks a drive mode word as `dsa-sim trials --mode` does (`"async"` or `"sync"`), the
/// error naming `mode`.
#[pyfunction]
pub fn check_mode(py: Python<'_>, mode: &str) -> PyResult<()> {
    parse_mode("mode", mode).map(|_| ()).py_err(py)
}

/// The Wilson 95 % score interval `(low, high)` of `k` successes in `n` trials
/// (`dsa_sim::studies::trials::wilson`).
#[pyfunction]
pub fn wilson95(k: u64, n: u64) -> (f64, f64) {
    wilson(k, n, Z95)
}

/// Trials `first .. first + count` of a scenario under drive `mode` (`"async"` or
/// `"sync"`), in parallel with the GIL released, exactly as `dsa-sim trials` flies them.
/// Returns a dict of 1-D arrays over the trials: `index`, `noise_seed`, `outcome_code`
/// (0 success, 1 tip_over, 2 sinking, 3 escape), `release_x_m`, `release_y_m`,
/// `release_yaw_rad`, `release_roll_rad`, `release_pitch_rad`, `failure_time_s` and
/// `top_time_s` (NaN for none), `max_height_mm`, `final_height_mm`, `max_tilt_deg`,
/// `max_radius_mm`, `mean_yaw_rate_deg_per_s`, `lift_mn`; and `trials`, the list of
/// per-trial dicts of `dsa-sim trials --json`.
#[pyfunction]
#[pyo3(signature = (scenario, mode, first, count, overrides = None, threads = None))]
pub fn trials<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    mode: &str,
    first: u64,
    count: u64,
    overrides: Option<&Bound<'py, PyDict>>,
    threads: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mode = parse_mode("mode", mode).py_err(py)?;
    let base = Scenario::with_overrides(py, &scenario.inner, overrides)?;
    let pool = pool(threads)?;
    let ts: Vec<TrialResult> = py
        .detach(|| {
            pool.install(|| run_range(&base, mode, first, count, "n", &TrialOptions::default()))
        })
        .py_err(py)?;
    let out = PyDict::new(py);
    let f = |name: &str, g: fn(&TrialResult) -> f64| -> PyResult<()> {
        out.set_item(name, PyArray1::from_vec(py, ts.iter().map(g).collect()))
    };
    f("release_x_m", |t| t.release.x_m)?;
    f("release_y_m", |t| t.release.y_m)?;
    f("release_yaw_rad", |t| t.release.yaw_rad)?;
    f("release_roll_rad", |t| t.release.roll_rad)?;
    f("release_pitch_rad", |t| t.release.pitch_rad)?;
    f("failure_time_s", |t| t.failure_time_s.unwrap_or(f64::NAN))?;
    f("top_time_s", |t| t.top_time_s.unwrap_or(f64::NAN))?;
    f("max_height_mm", |t| t.max_height_mm)?;
    f("final_height_mm", |t| t.final_height_mm)?;
    f("max_tilt_deg", |t| t.max_tilt_deg)?;
    f("max_radius_mm", |t| t.max_radius_mm)?;
    f("mean_yaw_rate_deg_per_s", |t| t.mean_yaw_rate_deg_per_s)?;
    f("lift_mn", |t| t.lift_mn)?;
    out.set_item(
        "index",
        PyArray1::from_vec(py, ts.iter().map(|t| t.index).collect()),
    )?;
    out.set_item(
        "noise_seed",
        PyArray1::from_vec(py, ts.iter().map(|t| t.noise_seed).collect()),
    )?;
    out.set_item(
        "outcome_code",
        PyArray1::from_vec(py, ts.iter().map(|t| code(t.outcome)).collect()),
    )?;
    out.set_item("trials", to_py_plain(py, &ts)?)?;
    Ok(out)
}

/// Trial `index` of a scenario under drive `mode`, flown again with its series recorded
/// (the same flight as in [`trials`]): a dict with `t_s` (s after the release), the centre
/// of mass `x_m`, `y_m`, `z_m` (world, m), `tilt_deg` (from the vertical), each from the
/// release on; `release` and `summary` (= `dsa-sim fly --json` of that flight) as plain
/// objects.
#[pyfunction]
#[pyo3(signature = (scenario, mode, index, overrides = None))]
pub fn trial_flight<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    mode: &str,
    index: u64,
    overrides: Option<&Bound<'py, PyDict>>,
) -> PyResult<Bound<'py, PyDict>> {
    let mode = parse_mode("mode", mode).py_err(py)?;
    let base = Scenario::with_overrides(py, &scenario.inner, overrides)?;
    if index >= dsa_sim::io::limits::MAX_TRIALS {
        return Err(SimError::invalid(
            "index",
            index,
            format!(
                "must be an integer in [0, {}]",
                dsa_sim::io::limits::MAX_TRIALS - 1
            ),
        ))
        .py_err(py);
    }
    let (d, run) = py
        .detach(|| fly_trial(&base, mode, index, true))
        .py_err(py)?;
    let keep: Vec<usize> = (0..run.t_s.len())
        .filter(|&k| run.t_s[k] >= run.release_s)
        .collect();
    let series =
        |g: &dyn Fn(usize) -> f64| PyArray1::from_vec(py, keep.iter().map(|&k| g(k)).collect());
    let out = PyDict::new(py);
    out.set_item("t_s", series(&|k| run.t_s[k] - run.release_s))?;
    out.set_item("x_m", series(&|k| run.pose[k].translation.vector.x))?;
    out.set_item("y_m", series(&|k| run.pose[k].translation.vector.y))?;
    out.set_item("z_m", series(&|k| run.pose[k].translation.vector.z))?;
    out.set_item(
        "tilt_deg",
        series(&|k| BodyState::at_rest(run.pose[k]).tilt().to_degrees()),
    )?;
    out.set_item("index", d.index)?;
    out.set_item("release", to_py_plain(py, &d.release)?)?;
    out.set_item("summary", to_py_plain(py, &run.summary)?)?;
    out.set_item("outcomes", PyList::new(py, OUTCOMES)?)?;
    Ok(out)
}
