//! Conversions between Python objects, scenario values and JSON-like summaries.

use dsa_sim::config::keys::Kind;
use dsa_sim::Value;
use numpy::ndarray::Array2;
use numpy::{IntoPyArray, PyArray1};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyList, PyString};

use crate::errors::parameter_error;

/// A `serde_json::Value` as plain Python objects (dict, list, float, int, str, bool,
/// None). Floats keep their exact bits; `null` (how serde writes a NaN or a `None`)
/// becomes `None`.
pub fn json_to_py<'py>(py: Python<'py>, v: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    Ok(match v {
        serde_json::Value::Null => py.None().into_bound(py),
        serde_json::Value::Bool(b) => PyBool::new(py, *b).to_owned().into_any(),
        serde_json::Value::Number(n) => {
            if let Some(u) = n.as_u64() {
                u.into_pyobject(py)?.into_any()
            } else if let Some(i) = n.as_i64() {
                i.into_pyobject(py)?.into_any()
            } else {
                n.as_f64().unwrap_or(f64::NAN).into_pyobject(py)?.into_any()
            }
        }
        serde_json::Value::String(s) => PyString::new(py, s).into_any(),
        serde_json::Value::Array(a) => {
            let items = a
                .iter()
                .map(|x| json_to_py(py, x))
                .collect::<PyResult<Vec<_>>>()?;
            PyList::new(py, items)?.into_any()
        }
        serde_json::Value::Object(o) => {
            let d = PyDict::new(py);
            for (k, x) in o {
                d.set_item(k, json_to_py(py, x)?)?;
            }
            d.into_any()
        }
    })
}

/// Any `serde::Serialize` as plain Python objects (via `serde_json::Value`).
pub fn to_py_plain<'py, T: serde::Serialize>(
    py: Python<'py>,
    x: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let v = serde_json::to_value(x)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(e.to_string()))?;
    json_to_py(py, &v)
}

/// The value of scenario key `key` as a Python object: int for integer keys, float for
/// other numbers, str, or list of floats.
pub fn value_to_py<'py>(py: Python<'py>, key: &str, v: &Value) -> PyResult<Bound<'py, PyAny>> {
    let integer = dsa_sim::config::params::spec(key)
        .is_some_and(|s| matches!(s.kind, dsa_sim::config::keys::Kind::Integer { .. }));
    Ok(match v {
        Value::Num(x) if integer && x.fract() == 0.0 && x.abs() < 9.1e15 => {
            (*x as i64).into_pyobject(py)?.into_any()
        }
        Value::Num(x) => x.into_pyobject(py)?.into_any(),
        Value::Text(t) => PyString::new(py, t).into_any(),
        Value::List(xs) => PyList::new(py, xs)?.into_any(),
    })
}

/// What a Python object given for `key` means as a scenario value.
pub enum Given {
    /// Text, parsed as on the command line (`--set key=TEXT`).
    Text(String),
    /// A typed value.
    Typed(Value),
}

/// Whether `obj` is a Python `bool` or a numpy `bool_` (which `float()` would silently
/// turn into 0 or 1).
pub fn is_bool(obj: &Bound<'_, PyAny>) -> bool {
    obj.is_instance_of::<PyBool>()
        || obj
            .get_type()
            .name()
            .is_ok_and(|n| n.to_str().is_ok_and(|n| n == "bool" || n == "bool_"))
}

/// A bool as TOML writes it (how the CLI shows `mu = true` in a scenario file).
fn bool_text(obj: &Bound<'_, PyAny>) -> String {
    if obj.is_truthy().unwrap_or(false) {
        "true".to_string()
    } else {
        "false".to_string()
    }
}

/// Reads a Python object given for `key` as a scenario file gives a value, with the same
/// checks and messages as the CLI (`dsa-sim run scenario.toml`): a real number (Python or
/// numpy) is a number, a sequence of numbers a list, a `str` text. A `str` is read as
/// text only for a key of words (`sim.fidelity`, `sim.name`); for a number key it is
/// refused as in a TOML file (`dsa.mu = "100": must be a number in [0, 10000]`), and so
/// is a `bool` (`dsa.mu = true: ...`), also inside a list. Refusals are
/// [`crate::errors::ParameterError`]s naming the key; an unknown key is left to the
/// scenario, which names the nearest one.
pub fn given_from_py(key: &str, obj: &Bound<'_, PyAny>) -> PyResult<Given> {
    let py = obj.py();
    let Some(spec) = dsa_sim::config::params::spec(key) else {
        return Ok(Given::Text(String::new()));
    };
    let allowed = format!("must be {}", spec.kind.describe());
    if is_bool(obj) {
        return Err(parameter_error(py, key, &bool_text(obj), &allowed));
    }
    if let Ok(s) = obj.cast::<PyString>() {
        let text = s.to_str()?.to_string();
        return Ok(match spec.kind {
            Kind::Choice(_) | Kind::Text => Given::Text(text),
            // Refused by the key's check, with the TOML message (the text quoted).
            _ => Given::Typed(Value::Text(text)),
        });
    }
    if let Ok(x) = obj.extract::<f64>() {
        return Ok(Given::Typed(Value::Num(x)));
    }
    if let Ok(xs) = obj.extract::<Vec<f64>>() {
        if let Ok(items) = obj.try_iter() {
            for item in items {
                let item = item?;
                if is_bool(&item) {
                    let shown = obj.repr().map(|r| r.to_string()).unwrap_or_default();
                    return Err(parameter_error(py, key, &shown, &allowed));
                }
            }
        }
        return Ok(Given::Typed(Value::List(xs)));
    }
    let shown = obj.repr().map(|r| r.to_string()).unwrap_or_default();
    Err(parameter_error(py, key, &shown, &allowed))
}

/// A real-number argument `name` of a function (not a scenario key): a Python or numpy
/// number, not a `bool` or a `str` (which `float()` would accept); else a
/// [`crate::errors::ParameterError`] naming `name` with `allowed`.
pub fn real_arg(name: &str, obj: &Bound<'_, PyAny>, allowed: &str) -> PyResult<f64> {
    let py = obj.py();
    let shown = || obj.repr().map(|r| r.to_string()).unwrap_or_default();
    if is_bool(obj) || obj.is_instance_of::<PyString>() {
        return Err(parameter_error(py, name, &shown(), allowed));
    }
    obj.extract::<f64>()
        .map_err(|_| parameter_error(py, name, &shown(), allowed))
}

/// The `threads` argument: `None` (one per core) or an integer in
/// 1 ..= [`dsa_sim::io::limits::MAX_THREADS`]; a `bool`, a float, a string or an integer
/// outside the range is a [`crate::errors::ParameterError`] naming `threads` and the
/// range (before any thread is started).
pub fn threads_arg(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(obj) = obj.filter(|o| !o.is_none()) else {
        return Ok(None);
    };
    let py = obj.py();
    let err = |shown: String| {
        crate::errors::to_py(py, dsa_sim::io::limits::threads_error("threads", shown))
    };
    if is_bool(obj) {
        return Err(err(obj.repr()?.to_string()));
    }
    let n = obj
        .extract::<i64>()
        .map_err(|_| err(obj.repr().map(|r| r.to_string()).unwrap_or_default()))?;
    let n = usize::try_from(n).map_err(|_| err(n.to_string()))?;
    dsa_sim::io::limits::check_threads("threads", Some(n))
        .map_err(|e| crate::errors::to_py(py, e))?;
    Ok(Some(n))
}

/// A read-only 1-D numpy array of `v` (the arrays a run hands out are views of its record).
pub fn frozen_array<'py, T: numpy::Element>(
    py: Python<'py>,
    v: &[T],
) -> PyResult<Bound<'py, PyAny>> {
    let a = PyArray1::from_slice(py, v);
    a.getattr("flags")?.setattr("writeable", false)?;
    Ok(a.into_any())
}

/// A read-only `(n, 2)` numpy array of per-wing pairs `(left, right)`.
pub fn frozen_pairs<'py>(py: Python<'py>, v: &[[f64; 2]]) -> PyResult<Bound<'py, PyAny>> {
    let a = Array2::from_shape_fn((v.len(), 2), |(i, j)| v[i][j]).into_pyarray(py);
    a.getattr("flags")?.setattr("writeable", false)?;
    Ok(a.into_any())
}
