//! `simulate_trackway` and the `TrackwayRun` it returns: the robot on the vertical
//! trackway (paper Fig. 6B,E,F,G), two blade-element wings lifting a 5 g body, computed by
//! `dsa_sim::studies::trackway::simulate_trackway`.

use std::path::PathBuf;

use dsa_sim::studies::trackway::{simulate_trackway as sim_trackway, TrackwayRun as SimRun};
use pyo3::prelude::*;

use crate::convert::{frozen_array, frozen_pairs, to_py_plain};
use crate::errors::IntoPyResult;
use crate::run::Run;
use crate::scenario::Scenario;

/// A finished trackway run: `left` and `right` are full :class:`Run` objects, `t` the
/// period ends (s), `height_m` the body height (m), `lift_n` and `pitch_rad` each wing's
/// period-mean lift (N) and passive pitch (rad), shape `(n, 2)` as `(left, right)`.
/// `summary()` is `dsa-sim trackway --json`.
#[pyclass(module = "dsa_wing._core", name = "TrackwayRun", frozen)]
pub struct TrackwayRun {
    run: SimRun,
    left: Py<Run>,
    right: Py<Run>,
    t: Py<PyAny>,
    height: Py<PyAny>,
    lift: Py<PyAny>,
    pitch: Py<PyAny>,
}

impl TrackwayRun {
    fn new(py: Python<'_>, run: SimRun) -> PyResult<TrackwayRun> {
        Ok(TrackwayRun {
            left: Py::new(py, Run::new(py, run.left.clone())?)?,
            right: Py::new(py, Run::new(py, run.right.clone())?)?,
            t: frozen_array(py, &run.t_s)?.unbind(),
            height: frozen_array(py, &run.height_m)?.unbind(),
            lift: frozen_pairs(py, &run.lift_n)?.unbind(),
            pitch: frozen_pairs(py, &run.pitch_rad)?.unbind(),
            run,
        })
    }
}

#[pymethods]
impl TrackwayRun {
    /// Left wing (the one the obstacle blocks).
    #[getter]
    fn left(&self, py: Python<'_>) -> Py<Run> {
        self.left.clone_ref(py)
    }
    /// Right wing.
    #[getter]
    fn right(&self, py: Python<'_>) -> Py<Run> {
        self.right.clone_ref(py)
    }
    /// Period end times (s).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.t.bind(py).clone()
    }
    /// Body height above the floor at each period end (m).
    #[getter]
    fn height_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.height.bind(py).clone()
    }
    /// Each wing's period-mean lift `(left, right)` (N), shape `(n, 2)`.
    #[getter]
    fn lift_n<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.lift.bind(py).clone()
    }
    /// Each wing's passive pitch at the period end `(left, right)` (rad), shape `(n, 2)`.
    #[getter]
    fn pitch_rad<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.pitch.bind(py).clone()
    }
    /// The base scenario.
    #[getter]
    fn scenario(&self) -> Scenario {
        Scenario {
            inner: self.run.scenario.clone(),
        }
    }
    /// The summary as a dict, exactly what `dsa-sim trackway --json` prints:
    /// `max_height_mm`, `steady_height_mm`, `climb_time_s`, `liftoff_time_s`, `lift_mn`,
    /// `left_lift_mn`, `right_lift_mn`, `weight_mn`, `obstacle_min_height_mm`,
    /// `recovery_time_s`, `phase_difference_deg`, `left`, `right` (None where null).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py_plain(py, &self.run.summary)
    }
    /// Writes the run as MCAP, the file `dsa-sim trackway --out` writes. Releases the GIL.
    fn to_mcap(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let run = &self.run;
        py.detach(|| dsa_sim::io::mcap_out::write_trackway_mcap(run, &path))
            .py_err(py)
    }
    fn __len__(&self) -> usize {
        self.run.t_s.len().max(self.run.left.trace.t.len())
    }
    fn __repr__(&self) -> String {
        let s = &self.run.summary;
        let f = |x: Option<f64>| x.map_or_else(|| "None".to_string(), |v| format!("{v:.3}"));
        format!(
            "TrackwayRun(lift_mn={:.1}, max_height_mm={:.1}, steady_height_mm={:.1}, climb_time_s={})",
            s.lift_mn,
            s.max_height_mm,
            s.steady_height_mm,
            f(s.climb_time_s)
        )
    }
}

/// Runs a trackway scenario with flat overrides and returns the [`TrackwayRun`]. The GIL
/// is released while simulating. `record=False` keeps only the summary (empty arrays).
#[pyfunction]
#[pyo3(signature = (scenario, overrides = None, record = true))]
pub fn simulate_trackway(
    py: Python<'_>,
    scenario: &Scenario,
    overrides: Option<&Bound<'_, pyo3::types::PyDict>>,
    record: bool,
) -> PyResult<TrackwayRun> {
    let run = Scenario::run_detached(py, &scenario.inner, overrides, record, sim_trackway)?;
    TrackwayRun::new(py, run)
}
