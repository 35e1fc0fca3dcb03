//! `simulate_pair` and the `PairRun` it returns: two full wings (each its own motor,
//! bridge, ADC and dsa-core controller) co-simulated by `dsa_sim::studies::pair::simulate_pair`,
//! coupled by the crossed strings or not (paper Fig. 5).

use std::path::PathBuf;

use dsa_sim::studies::pair::{simulate_pair as sim_pair, PairRun as SimPairRun};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{frozen_pairs, to_py_plain};
use crate::errors::IntoPyResult;
use crate::run::Run;
use crate::scenario::Scenario;

/// A finished two-wing run: `left` and `right` are full :class:`Run` objects (each with
/// its own scenario: the left wing carries `coupling.inertia_ratio` × the right's total
/// inertia, the right one the synchronous phase offset and the next noise seed), `t` the
/// common period ends, `stretch_m` the string stretches `[Δs_1, Δs_2]` and
/// `string_torque_n_m` the string torques on `(left, right)`, shape `(n, 2)` (NaN
/// stretches and zero torques when uncoupled). `summary()` is `dsa-sim pair --json`.
#[pyclass(module = "dsa_wing._core", name = "PairRun", frozen)]
pub struct PairRun {
    run: SimPairRun,
    left: Py<Run>,
    right: Py<Run>,
    stretch: Py<PyAny>,
    torque: Py<PyAny>,
}

impl PairRun {
    fn new(py: Python<'_>, run: SimPairRun) -> PyResult<PairRun> {
        Ok(PairRun {
            left: Py::new(py, Run::new(py, run.left.clone())?)?,
            right: Py::new(py, Run::new(py, run.right.clone())?)?,
            stretch: frozen_pairs(py, &run.stretch_m)?.unbind(),
            torque: frozen_pairs(py, &run.string_torque_n_m)?.unbind(),
            run,
        })
    }
}

#[pymethods]
impl PairRun {
    /// Left wing (wing 1, inertia `I1`).
    #[getter]
    fn left(&self, py: Python<'_>) -> Py<Run> {
        self.left.clone_ref(py)
    }
    /// Right wing (wing 2, inertia `I2`).
    #[getter]
    fn right(&self, py: Python<'_>) -> Py<Run> {
        self.right.clone_ref(py)
    }
    /// Period end times (s), the same for both wings.
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.left.get().field(py, "t")
    }
    /// Left wing's stroke angle (rad).
    #[getter]
    fn phi_left<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.left.get().field(py, "phi")
    }
    /// Right wing's stroke angle (rad).
    #[getter]
    fn phi_right<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.right.get().field(py, "phi")
    }
    /// String stretches `[Δs_1, Δs_2]` at each period end (m), shape `(n, 2)`; NaN when
    /// uncoupled, negative when slack.
    #[getter]
    fn stretch_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.stretch.bind(py).clone()
    }
    /// String torques on `(left, right)` at each period end (N·m), shape `(n, 2)`.
    #[getter]
    fn string_torque_n_m<'py>(&self, py: Python<'py>) -> Bound<'py, PyAny> {
        self.torque.bind(py).clone()
    }
    /// Whether the strings were attached.
    #[getter]
    fn coupled(&self) -> bool {
        self.run.summary.coupled
    }
    /// The base scenario.
    #[getter]
    fn scenario(&self) -> Scenario {
        Scenario {
            inner: self.run.scenario.clone(),
        }
    }
    /// PWM period (s).
    #[getter]
    fn period_s(&self) -> f64 {
        self.run.left.period_s
    }
    /// The pair summary as a dict, exactly what `dsa-sim pair --json` prints: `coupled`,
    /// `left`, `right` (single-wing summaries), `phase_difference_deg`,
    /// `phase_difference_before_switch_deg`, `phase_drift_deg`, `asymmetry`,
    /// `max_stretch_mm` (NaN values as None, as in the JSON).
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py_plain(py, &self.run.summary)
    }
    /// The summary as JSON text.
    fn summary_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.run.summary)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }
    /// Both wings' per-period arrays: `{"left": {...}, "right": {...}}` (as `Run.arrays()`).
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("left", self.left.get().arrays_copy(py)?)?;
        d.set_item("right", self.right.get().arrays_copy(py)?)?;
        Ok(d)
    }
    /// Writes the pair as MCAP, the file `dsa-sim pair --out` writes: every single-wing
    /// topic under `/left/...` and `/right/...`, `/coupling/strings` when coupled.
    /// Releases the GIL while writing.
    fn to_mcap(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let run = &self.run;
        py.detach(|| dsa_sim::io::mcap_out::write_pair_mcap(run, &path))
            .py_err(py)
    }
    fn __len__(&self) -> usize {
        self.run.left.trace.t.len()
    }
    fn __repr__(&self) -> String {
        let s = &self.run.summary;
        let f = |x: Option<f64>| x.map_or_else(|| "None".to_string(), |f| format!("{f:.3}"));
        format!(
            "PairRun(coupled={}, periods={}, left=({} Hz, {:.2}°), right=({} Hz, {:.2}°), phase_difference_deg={:.2})",
            s.coupled,
            s.left.periods,
            f(s.left.frequency_hz),
            s.left.amplitude_deg,
            f(s.right.frequency_hz),
            s.right.amplitude_deg,
            s.phase_difference_deg
        )
    }
}

/// Runs a two-wing scenario with flat overrides (checked, then the cross-key rules) and
/// returns the [`PairRun`]. The GIL is released while simulating. `record=False` keeps
/// only the summary (empty arrays).
#[pyfunction]
#[pyo3(signature = (scenario, overrides = None, record = true))]
pub fn simulate_pair(
    py: Python<'_>,
    scenario: &Scenario,
    overrides: Option<&Bound<'_, PyDict>>,
    record: bool,
) -> PyResult<PairRun> {
    let run = Scenario::run_detached(py, &scenario.inner, overrides, record, sim_pair)?;
    PairRun::new(py, run)
}
