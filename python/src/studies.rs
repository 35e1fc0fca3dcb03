//! The paper's Fig. 4–6 studies of `dsa_sim`: the obstacle-angle sweep
//! (`dsa_sim::studies::collision`), the inertia-ratio sweep of the two-wing pair
//! (`dsa_sim::studies::inertia_ratio`) and the wing-damage protocol (`dsa_sim::studies::damage`).
//!
//! Each returns a dict of 1-D numpy arrays (one entry per point, in the order the study
//! computes them), the study's scalars, its `points` as plain Python objects (the serde
//! form of the library's result) and `csv`: the very text the CLI writes for the same
//! inputs. The GIL is released while computing, on a pool of its own (see
//! [`crate::study::pool`]).
//!
//! `progress(done, total)`, if given, is called with the study's runs done and in all
//! (`dsa_sim::studies::StudyProgress`): from the calling thread, holding the GIL, with
//! increasing `done` ending at `total` (runs finishing together are reported as one call
//! with the larger count). The study runs on a thread of its own meanwhile; if the
//! callback raises, no further run starts, the runs going finish, and the exception is
//! raised from the study function, which returns nothing.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;

use dsa_sim::studies::collision::{
    collision_sweep_with_progress as sim_collisions, CollisionPoint,
};
use dsa_sim::studies::damage::{wing_damage_with_progress as wing_damage, DamagePoint, DrivePoint};
use dsa_sim::studies::inertia_ratio::{
    inertia_ratio_sweep_with_progress as sim_ratios, to_csv, InertiaRatioPoint,
};
use dsa_sim::studies::inertia_ratio::{PairPoint, WingPoint};
use dsa_sim::studies::StudyProgress;
use dsa_sim::SimError;
use numpy::PyArray1;
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::to_py_plain;
use crate::errors::IntoPyResult;
use crate::scenario::Scenario;
use crate::study::pool;

/// The library names the list arguments after the CLI's options (`--angles-deg`); from
/// Python they are the keyword arguments (`angles_deg`).
fn rename_arg(e: SimError, cli: &str, py_name: &str) -> SimError {
    match e {
        SimError::InvalidValue {
            key,
            value,
            allowed,
        } if key == cli => SimError::InvalidValue {
            key: py_name.to_string(),
            value,
            allowed,
        },
        other => other,
    }
}

/// Runs `study` on `pool` with the GIL released, handing it a progress hook when the
/// Python `progress(done, total)` is given (see the module doc). The outer error is the
/// callback's exception (or a non-callable `progress`), the inner one the study's.
fn run_study<T: Send>(
    py: Python<'_>,
    pool: &rayon::ThreadPool,
    progress: Option<&Bound<'_, PyAny>>,
    study: impl FnOnce(Option<StudyProgress<'_>>) -> Result<T, SimError> + Send,
) -> PyResult<Result<T, SimError>> {
    let Some(cb) = progress.filter(|p| !p.is_none()) else {
        return Ok(py.detach(|| pool.install(|| study(None))));
    };
    if !cb.is_callable() {
        return Err(PyTypeError::new_err(
            "progress: must be a callable progress(done, total)",
        ));
    }
    let cb = cb.clone().unbind();
    let (tx, rx) = mpsc::channel::<(usize, usize)>();
    let (result, raised) = py.detach(move || {
        let stop = AtomicBool::new(false);
        std::thread::scope(|scope| {
            let stop = &stop;
            let worker = scope.spawn(move || {
                let hook = |done: usize, total: usize| {
                    let _ = tx.send((done, total));
                    !stop.load(Ordering::SeqCst)
                };
                pool.install(|| study(Some(&hook)))
                // `tx` is dropped here: the loop below ends with the study.
            });
            let (mut last, mut raised) = (0usize, None);
            while let Ok((mut done, total)) = rx.recv() {
                // Counts may arrive out of order from the pool's threads: take the
                // largest waiting, report only increases.
                while let Ok((d, _)) = rx.try_recv() {
                    done = done.max(d);
                }
                if raised.is_some() || done <= last {
                    continue;
                }
                last = done;
                if let Err(e) = Python::attach(|py| cb.call1(py, (done, total)).map(|_| ())) {
                    stop.store(true, Ordering::SeqCst);
                    raised = Some(e);
                }
            }
            let result = worker
                .join()
                .unwrap_or_else(|panic| std::panic::resume_unwind(panic));
            (result, raised)
        })
    });
    match raised {
        Some(e) => Err(e),
        None => Ok(result),
    }
}

fn f64s<'py, T>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    name: &str,
    xs: &[T],
    f: impl Fn(&T) -> f64,
) -> PyResult<()> {
    d.set_item(name, PyArray1::from_vec(py, xs.iter().map(f).collect()))
}

fn bools<'py, T>(
    py: Python<'py>,
    d: &Bound<'py, PyDict>,
    name: &str,
    xs: &[T],
    f: impl Fn(&T) -> bool,
) -> PyResult<()> {
    d.set_item(name, PyArray1::from_vec(py, xs.iter().map(f).collect()))
}

/// Paper Fig. 4C–E: for each obstacle angle φ* (°) both drive modes, dSA (`"async"`)
/// and the synchronous drive at the unobstructed dSA frequency, exactly as `dsa-sim
/// collisions` (`dsa_sim::studies::collision::collision_sweep`). Returns a dict with
/// `free_frequency_hz`, `free_amplitude_deg`, `points` (list of dicts), `csv`, and per
/// mode (`"async"`, `"sync"`) a dict of arrays over the angles: `frequency_hz` (NaN when
/// stopped), `amplitude_deg`, `mean_force_n`, `peak_force_n`, `contact_fraction`,
/// `stopped`.
#[pyfunction]
#[pyo3(signature = (scenario, angles_deg, overrides = None, threads = None, progress = None))]
pub fn collision_sweep<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    angles_deg: Vec<f64>,
    overrides: Option<&Bound<'py, PyDict>>,
    threads: Option<&Bound<'py, PyAny>>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = Scenario::with_overrides(py, &scenario.inner, overrides)?;
    let pool = pool(threads)?;
    let sw = run_study(py, &pool, progress, |p| {
        sim_collisions(&base, &angles_deg, p)
    })?
    .map_err(|e| rename_arg(e, "--angles-deg", "angles_deg"))
    .py_err(py)?;
    let out = PyDict::new(py);
    out.set_item("angles_deg", PyArray1::from_slice(py, &angles_deg))?;
    out.set_item("free_frequency_hz", sw.free_frequency_hz)?;
    out.set_item("free_amplitude_deg", sw.free_amplitude_deg)?;
    for mode in ["async", "sync"] {
        let pts: Vec<&CollisionPoint> = sw.points.iter().filter(|p| p.mode == mode).collect();
        let d = PyDict::new(py);
        f64s(py, &d, "frequency_hz", &pts, |p| {
            p.frequency_hz.unwrap_or(f64::NAN)
        })?;
        f64s(py, &d, "amplitude_deg", &pts, |p| p.amplitude_deg)?;
        f64s(py, &d, "mean_force_n", &pts, |p| p.mean_force_n)?;
        f64s(py, &d, "peak_force_n", &pts, |p| p.peak_force_n)?;
        f64s(py, &d, "contact_fraction", &pts, |p| p.contact_fraction)?;
        bools(py, &d, "stopped", &pts, |p| p.stopped)?;
        out.set_item(mode, d)?;
    }
    out.set_item("points", to_py_plain(py, &sw.points)?)?;
    out.set_item("csv", sw.to_csv())?;
    Ok(out)
}

fn pair_point<'py>(
    py: Python<'py>,
    pts: &[InertiaRatioPoint],
    f: fn(&InertiaRatioPoint) -> &PairPoint,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let wing = |name: &str, w: fn(&PairPoint) -> &WingPoint| -> PyResult<()> {
        f64s(py, &d, &format!("frequency_{name}_hz"), pts, |p| {
            w(f(p)).frequency_hz
        })?;
        f64s(py, &d, &format!("amplitude_{name}_deg"), pts, |p| {
            w(f(p)).amplitude_deg
        })
    };
    wing("left", |p| &p.left)?;
    wing("right", |p| &p.right)?;
    f64s(py, &d, "phase_difference_deg", pts, |p| {
        f(p).phase_difference_deg
    })?;
    f64s(py, &d, "phase_drift_deg", pts, |p| f(p).phase_drift_deg)?;
    f64s(py, &d, "max_stretch_mm", pts, |p| f(p).max_stretch_mm)?;
    Ok(d)
}

/// Paper Fig. 5G,H: the two-wing pair at each inertia ratio I1/I2
/// (`coupling.inertia_ratio`), with the scenario's strings and without, exactly as
/// `dsa-sim inertia-ratio` (`dsa_sim::studies::inertia_ratio::inertia_ratio_sweep`). Returns a
/// dict with `inertia_ratio`, `i1_g_mm2`, `i2_g_mm2` arrays, `points`, `csv`, and for
/// `"coupled"` and `"uncoupled"` a dict of arrays: `frequency_left_hz`,
/// `frequency_right_hz`, `amplitude_left_deg`, `amplitude_right_deg`,
/// `phase_difference_deg`, `phase_drift_deg`, `max_stretch_mm`.
#[pyfunction]
#[pyo3(signature = (scenario, ratios, overrides = None, threads = None, progress = None))]
pub fn inertia_ratio_sweep<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    ratios: Vec<f64>,
    overrides: Option<&Bound<'py, PyDict>>,
    threads: Option<&Bound<'py, PyAny>>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = Scenario::with_overrides(py, &scenario.inner, overrides)?;
    let pool = pool(threads)?;
    let pts = run_study(py, &pool, progress, |p| sim_ratios(&base, &ratios, p))?
        .map_err(|e| rename_arg(e, "--ratios", "ratios"))
        .py_err(py)?;
    let out = PyDict::new(py);
    f64s(py, &out, "inertia_ratio", &pts, |p| p.inertia_ratio)?;
    f64s(py, &out, "i1_g_mm2", &pts, |p| p.i1_g_mm2)?;
    f64s(py, &out, "i2_g_mm2", &pts, |p| p.i2_g_mm2)?;
    out.set_item("coupled", pair_point(py, &pts, |p| &p.coupled)?)?;
    out.set_item("uncoupled", pair_point(py, &pts, |p| &p.uncoupled)?)?;
    out.set_item("points", to_py_plain(py, &pts)?)?;
    out.set_item("csv", to_csv(&pts))?;
    Ok(out)
}

fn drive<'py>(
    py: Python<'py>,
    pts: &[DamagePoint],
    f: fn(&DamagePoint) -> &DrivePoint,
) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    f64s(py, &d, "frequency_hz", pts, |p| f(p).frequency_hz)?;
    f64s(py, &d, "amplitude_deg", pts, |p| f(p).amplitude_deg)?;
    bools(py, &d, "at_stop", pts, |p| f(p).at_stop)?;
    Ok(d)
}

/// Paper Fig. 6C,D: the wing-damage protocol of `dsa_sim::studies::damage::wing_damage` (dSA at
/// the scenario's μ, r3; the synchronous drive at the intact dSA frequency with the duty
/// amplitude calibrated to the intact dSA stroke), exactly as `dsa-sim damage`. Returns
/// a dict with `intact_frequency_hz`, `intact_amplitude_deg`, `sync_amplitude`,
/// `sync_intact_amplitude_deg`, arrays `cut_fraction`, `inertia_g_mm2`, `resonance_hz`,
/// `frequency_rise_pct`, `amplitude_change_pct`, per drive (`"dsa"`, `"sync"`) a dict of
/// `frequency_hz`, `amplitude_deg`, `at_stop`; `points` and `csv`.
#[pyfunction]
#[pyo3(signature = (scenario, cuts, overrides = None, threads = None, progress = None))]
pub fn damage_sweep<'py>(
    py: Python<'py>,
    scenario: &Scenario,
    cuts: Vec<f64>,
    overrides: Option<&Bound<'py, PyDict>>,
    threads: Option<&Bound<'py, PyAny>>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = Scenario::with_overrides(py, &scenario.inner, overrides)?;
    let pool = pool(threads)?;
    let st = run_study(py, &pool, progress, |p| wing_damage(&base, &cuts, p))?
        .map_err(|e| rename_arg(e, "--cuts", "cuts"))
        .py_err(py)?;
    let out = PyDict::new(py);
    out.set_item("intact_frequency_hz", st.intact_frequency_hz)?;
    out.set_item("intact_amplitude_deg", st.intact_amplitude_deg)?;
    out.set_item("sync_amplitude", st.sync_amplitude)?;
    out.set_item("sync_intact_amplitude_deg", st.sync_intact_amplitude_deg)?;
    let pts = &st.points;
    f64s(py, &out, "cut_fraction", pts, |p| p.cut_fraction)?;
    f64s(py, &out, "inertia_g_mm2", pts, |p| p.inertia_g_mm2)?;
    f64s(py, &out, "resonance_hz", pts, |p| p.resonance_hz)?;
    f64s(py, &out, "frequency_rise_pct", pts, |p| {
        p.frequency_rise_pct
    })?;
    f64s(py, &out, "amplitude_change_pct", pts, |p| {
        p.amplitude_change_pct
    })?;
    out.set_item("dsa", drive(py, pts, |p| &p.dsa)?)?;
    out.set_item("sync", drive(py, pts, |p| &p.sync)?)?;
    out.set_item("points", to_py_plain(py, pts)?)?;
    out.set_item("csv", st.to_csv())?;
    Ok(out)
}
