//! `simulate` and the `Run` it returns.

use std::path::PathBuf;

use dsa_sim::sim::simulate_with;
use dsa_sim::sim::trace::ColumnValues;
use dsa_sim::Trace;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{frozen_array, to_py_plain};
use crate::errors::IntoPyResult;
use crate::scenario::Scenario;

/// The derived per-period array: the differential terminal voltage OUT1 − OUT2, placed
/// after the column it follows.
const V_TERMINAL: &str = "v_terminal";
/// The column `v_terminal` follows.
const V_TERMINAL_AFTER: &str = "v_terminal2";

/// Names of the per-period arrays: the columns of `dsa_sim::sim::Trace` in their order,
/// with the derived `v_terminal` after `v_terminal2`.
pub fn trace_fields() -> Vec<&'static str> {
    let mut v = Vec::with_capacity(Trace::COLUMNS.len() + 1);
    for c in Trace::COLUMNS {
        v.push(c.name);
        if c.name == V_TERMINAL_AFTER {
            v.push(V_TERMINAL);
        }
    }
    v
}

/// One finished closed-loop run: per-PWM-period numpy arrays (read-only), the ADC
/// samples, the summary and the scenario. Row `k` is period `k`; `t[k]` is its end.
#[pyclass(module = "dsa_wing._core", name = "Run", frozen)]
pub struct Run {
    run: dsa_sim::Run,
    arrays: Py<PyDict>,
    samples: Py<PyDict>,
    load: Py<PyDict>,
}

/// A read-only numpy array of a column, in its element type.
fn column_array<'py>(py: Python<'py>, v: ColumnValues<'_>) -> PyResult<Bound<'py, PyAny>> {
    match v {
        ColumnValues::F64(x) => frozen_array(py, x),
        ColumnValues::Bool(x) => frozen_array(py, x),
        ColumnValues::U8(x) => frozen_array(py, x),
        ColumnValues::U16(x) => frozen_array(py, x),
    }
}

impl Run {
    pub(crate) fn new(py: Python<'_>, run: dsa_sim::Run) -> PyResult<Run> {
        let tr = &run.trace;
        let arrays = PyDict::new(py);
        for c in tr.columns() {
            arrays.set_item(c.spec.name, column_array(py, c.values)?)?;
            if c.spec.name == V_TERMINAL_AFTER {
                let diff: Vec<f64> = tr
                    .v_terminal1
                    .iter()
                    .zip(&tr.v_terminal2)
                    .map(|(a, b)| a - b)
                    .collect();
                arrays.set_item(V_TERMINAL, frozen_array(py, &diff)?)?;
            }
        }
        let samples = PyDict::new(py);
        for c in run.samples.columns() {
            samples.set_item(c.spec.name, column_array(py, c.values)?)?;
        }
        let load = PyDict::new(py);
        for c in run.load.columns() {
            load.set_item(c.spec.name, column_array(py, c.values)?)?;
        }
        Ok(Run {
            run,
            arrays: arrays.unbind(),
            samples: samples.unbind(),
            load: load.unbind(),
        })
    }

    pub(crate) fn field<'py>(&self, py: Python<'py>, name: &str) -> PyResult<Bound<'py, PyAny>> {
        self.arrays.bind(py).as_any().get_item(name)
    }

    pub(crate) fn arrays_copy<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.arrays.bind(py).copy()
    }
}

#[pymethods]
impl Run {
    /// Period end times (s).
    #[getter]
    fn t<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "t")
    }
    /// True stroke angle (rad).
    #[getter]
    fn phi<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "phi")
    }
    /// True stroke velocity (rad/s).
    #[getter]
    fn phi_dot<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "phi_dot")
    }
    /// dSA activation τ_D computed at the period end.
    #[getter]
    fn tau_d<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "tau_d")
    }
    /// Actuation command u = μ τ_D.
    #[getter]
    fn u<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "u")
    }
    /// Signed duty applied during the period.
    #[getter]
    fn duty<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "duty")
    }
    /// Period-average winding current (A).
    #[getter]
    fn current<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "current")
    }
    /// Winding current at the period end (A).
    #[getter]
    fn current_end<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "current_end")
    }
    /// Last OUT1 reading of the period (V; NaN if none).
    #[getter]
    fn v_terminal1<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "v_terminal1")
    }
    /// Last OUT2 reading of the period (V; NaN if none).
    #[getter]
    fn v_terminal2<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "v_terminal2")
    }
    /// Differential terminal voltage OUT1 − OUT2 of the last reading (V; NaN if none).
    #[getter]
    fn v_terminal<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "v_terminal")
    }
    /// Back-EMF speed estimate of the controller (rad/s).
    #[getter]
    fn omega_est<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "omega_est")
    }
    /// Whether the estimate was fresh.
    #[getter]
    fn valid<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "valid")
    }
    /// Bridge command of the period: 0 coast, 1 forward, 2 reverse, 3 brake.
    #[getter]
    fn bridge_mode<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "bridge_mode")
    }
    /// Fault bits of the tick (0 when none).
    #[getter]
    fn fault<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        self.field(py, "fault")
    }

    /// The external load per period (`dsa_sim::sim::LoadTrace`): `torque_n_m` (period-mean
    /// load torque on the shaft: obstacle contact or coupling strings), and with an
    /// obstacle the force sensor's `force_raw_n` (period-mean contact force at the lever
    /// arm) and `force_n` (the same through the sensor's Kaiser FIR, the `/wing0/contact`
    /// force). Empty arrays when not recorded (and the forces without an obstacle).
    #[getter]
    fn load<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.load.bind(py).copy()
    }

    /// Every ADC sample the controller received: `{"t", "v1", "v2", "omega_true"}`.
    #[getter]
    fn samples<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.samples.bind(py).copy()
    }

    /// All per-period arrays by name (a new dict of the same read-only arrays).
    fn arrays<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        self.arrays.bind(py).copy()
    }

    /// The run summary as a dict, exactly what `dsa-sim run --json` prints.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        to_py_plain(py, &self.run.summary)
    }

    /// The summary as the JSON text `dsa-sim run --json` writes.
    fn summary_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.run.summary)
            .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))
    }

    /// The scenario that ran.
    #[getter]
    fn scenario(&self) -> Scenario {
        Scenario {
            inner: self.run.scenario.clone(),
        }
    }

    /// PWM period (s).
    #[getter]
    fn period_s(&self) -> f64 {
        self.run.period_s
    }

    /// Wall-clock time of the simulation loop (s).
    #[getter]
    fn wall_time_s(&self) -> f64 {
        self.run.wall_time_s
    }

    /// Writes the run as MCAP (the same file `dsa-sim run --out` writes). Releases the
    /// GIL while writing.
    fn to_mcap(&self, py: Python<'_>, path: PathBuf) -> PyResult<()> {
        let run = &self.run;
        py.detach(|| dsa_sim::write_mcap(run, &path)).py_err(py)
    }

    fn __len__(&self) -> usize {
        self.run.trace.t.len()
    }

    fn __repr__(&self) -> String {
        let s = &self.run.summary;
        let f = s
            .frequency_hz
            .map_or_else(|| "None".to_string(), |f| format!("{f:.3}"));
        format!(
            "Run(name={:?}, fidelity={}, periods={}, frequency_hz={f}, amplitude_deg={:.3}, converged={})",
            s.name,
            s.fidelity.name(),
            s.periods,
            s.amplitude_deg,
            s.converged
        )
    }
}

/// Runs `scenario` with flat overrides `{"section.name_unit": value}` (checked, then the
/// cross-key rules) and returns the [`Run`]. The GIL is released while simulating.
/// `record=False` keeps only the summary (empty arrays).
#[pyfunction]
#[pyo3(signature = (scenario, overrides = None, record = true))]
pub fn simulate(
    py: Python<'_>,
    scenario: &Scenario,
    overrides: Option<&Bound<'_, PyDict>>,
    record: bool,
) -> PyResult<Run> {
    let run = Scenario::run_detached(py, &scenario.inner, overrides, record, simulate_with)?;
    Run::new(py, run)
}
