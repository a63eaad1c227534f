//! Between Python values and the core's: errors, JSON-like values, point arrays, the run
//! parameters and the backend choice.

use navfield::world::RunSpec;
use navfield::{BackendChoice, Error, Field, FieldKind, FlowParams, Precision, World};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyKeyboardInterrupt, PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::GpuError;

/// A core error as the Python exception a caller expects, with the command line's message:
/// `ValueError` for bad input, `OSError` for files, `GpuError` for the GPU, `RuntimeError`
/// for what should not happen. `Interrupted` is re-raised by the caller (`long`).
pub fn py_err(e: impl Into<Error>) -> PyErr {
    use navfield::engine::Error as Run;
    let e = e.into();
    let message = e.to_string();
    match e {
        Error::Run(Run::Gpu(_) | Run::NoGpu(_)) => GpuError::new_err(message),
        Error::Io { .. } => PyOSError::new_err(message),
        Error::Run(Run::Internal(_)) => PyRuntimeError::new_err(message),
        Error::Run(Run::Interrupted) => PyKeyboardInterrupt::new_err(message),
        Error::World { .. } | Error::Run(Run::Input(_)) => PyValueError::new_err(message),
    }
}

pub fn value_error(message: impl Into<String>) -> PyErr {
    PyValueError::new_err(message.into())
}

/// A Python value of plain data (dicts, lists, tuples, numbers, strings, booleans, None, and
/// numpy arrays or scalars through `tolist`) as JSON.
pub fn to_json(obj: &Bound<'_, PyAny>) -> PyResult<serde_json::Value> {
    use serde_json::Value;
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if obj.is_instance_of::<PyBool>() {
        return Ok(Value::Bool(obj.extract()?));
    }
    if obj.is_instance_of::<PyInt>() {
        return Ok(match (obj.extract::<i64>(), obj.extract::<u64>()) {
            (Ok(i), _) => Value::from(i),
            (_, Ok(u)) => Value::from(u),
            _ => Value::from(obj.extract::<f64>()?),
        });
    }
    if obj.is_instance_of::<PyFloat>() {
        let v: f64 = obj.extract()?;
        return serde_json::Number::from_f64(v)
            .map(Value::Number)
            .ok_or_else(|| value_error(format!("{v} is not a finite number")));
    }
    if obj.is_instance_of::<PyString>() {
        return Ok(Value::String(obj.extract()?));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut map = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String =
                k.extract().map_err(|_| value_error(format!("a key must be a string, found {k}")))?;
            map.insert(key, to_json(&v)?);
        }
        return Ok(Value::Object(map));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let items: Vec<Bound<'_, PyAny>> = obj.try_iter()?.collect::<PyResult<_>>()?;
        return items.iter().map(to_json).collect::<PyResult<Vec<_>>>().map(Value::Array);
    }
    if obj.hasattr("tolist")? {
        return to_json(&obj.call_method0("tolist")?);
    }
    Err(value_error(format!("cannot use {} here: expected numbers, lists or dicts", obj.get_type().name()?)))
}

/// `obj` as plain Python values: a numpy array or scalar through `tolist` (so arrays are
/// lists, and scalars numbers), anything else as it is.
pub fn plain<'py>(obj: &Bound<'py, PyAny>) -> PyResult<Bound<'py, PyAny>> {
    if obj.hasattr("tolist")? { obj.call_method0("tolist") } else { Ok(obj.clone()) }
}

/// JSON as Python values (through the `json` module, so numbers and nesting are as
/// `json.loads` gives them).
pub fn from_json<'py>(py: Python<'py>, value: &serde_json::Value) -> PyResult<Bound<'py, PyAny>> {
    py.import("json")?.call_method1("loads", (value.to_string(),))
}

/// A real number where the command line takes one (k, eta, eps, tol, a box's bounds): a
/// Python or numpy int or float, a 0-d array too. A bool, a complex (whose imaginary part a
/// cast would drop), a string or anything else is a `TypeError`, named by pyo3 after the
/// argument.
pub struct Real(pub f64);

impl<'a, 'py> FromPyObject<'a, 'py> for Real {
    type Error = PyErr;

    fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        let refuse = || -> PyResult<Self> {
            Err(PyTypeError::new_err(format!("expected a real number, found {}", type_name(&obj))))
        };
        if obj.is_instance_of::<PyBool>() {
            return refuse();
        }
        if obj.is_instance_of::<PyInt>() || obj.is_instance_of::<PyFloat>() {
            return Ok(Real(obj.extract()?));
        }
        // numpy's scalars and 0-d arrays, of a real kind only.
        if obj.hasattr("dtype")? && obj.getattr("ndim")?.extract::<usize>().is_ok_and(|n| n == 0) {
            if real_kind(&obj.getattr("dtype")?)? {
                return Ok(Real(obj.call_method0("item")?.extract()?));
            }
        }
        refuse()
    }
}

/// A whole number where the command line takes one (a step budget, a count, a seed, a
/// resolution): a Python or numpy int. A bool (which Python counts as an int) or a float is
/// a `TypeError`; a number out of `T`'s range (a negative count) a `ValueError`, as the
/// command line refuses it.
pub struct Whole<T>(pub T);

macro_rules! whole {
    ($($t:ty),*) => {$(
        impl<'a, 'py> FromPyObject<'a, 'py> for Whole<$t> {
            type Error = PyErr;

            fn extract(obj: Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
                let int = !obj.is_instance_of::<PyBool>()
                    && (obj.is_instance_of::<PyInt>()
                        || obj.getattr("dtype").is_ok_and(|d| {
                            d.getattr("kind").and_then(|k| k.extract::<String>()).is_ok_and(|k| k == "i" || k == "u")
                        }));
                if !int {
                    return Err(PyTypeError::new_err(format!(
                        "expected a whole number, found {}",
                        type_name(&obj)
                    )));
                }
                let index = obj.call_method0("__index__")?;
                // Beyond i128 is beyond every `T` too.
                match index.extract::<i128>().ok().and_then(|n| <$t>::try_from(n).ok()) {
                    Some(n) => Ok(Whole(n)),
                    None => Err(value_error(format!(
                        "expected a whole number from 0 to {}, found {index}",
                        <$t>::MAX
                    ))),
                }
            }
        }
    )*};
}
whole!(u32, u64, usize);

/// An optional `Whole` as the number it holds.
pub fn whole<T>(w: Option<Whole<T>>) -> Option<T> {
    w.map(|w| w.0)
}

/// An optional `Real` as the number it holds.
pub fn real(r: Option<Real>) -> Option<f64> {
    r.map(|r| r.0)
}

/// `obj`'s type as Python names it, or its numpy dtype.
fn type_name(obj: &Bound<'_, PyAny>) -> String {
    match obj.getattr("dtype") {
        Ok(d) => format!("{} of dtype {d}", obj.get_type().name().map(|n| n.to_string()).unwrap_or_default()),
        Err(_) => obj.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into()),
    }
}

/// Whether a numpy dtype holds real numbers (signed or unsigned ints, floats): not bools,
/// complex numbers, strings, objects, dates or records.
fn real_kind(dtype: &Bound<'_, PyAny>) -> PyResult<bool> {
    let kind: String = dtype.getattr("kind")?.extract()?;
    Ok(matches!(kind.as_str(), "i" | "u" | "f"))
}

/// `obj` as N points of `dim` coordinates (an (N, dim) array or nested sequence of real
/// numbers), padded to 3-D as the core's batches take them. As the command line refuses a
/// points or starts file that holds them, a row with NaN or an infinity is refused, and so
/// is an array of another kind than ints or floats (bools, complex numbers, strings,
/// objects: a cast would change them). `what` names the argument in messages.
pub fn points(obj: &Bound<'_, PyAny>, dim: usize, what: &str) -> PyResult<Vec<[f64; 3]>> {
    let np = obj.py().import("numpy")?;
    let arr = np.call_method1("asarray", (obj,))?;
    let dtype = arr.getattr("dtype")?;
    if !real_kind(&dtype)? {
        return Err(value_error(format!("{what} must be an array of real numbers, found dtype {dtype}")));
    }
    let arr = np.call_method1("ascontiguousarray", (arr, "float64"))?;
    let arr = arr.cast::<numpy::PyUntypedArray>()?;
    let shape = arr.shape().to_vec();
    if shape.len() != 2 || shape[1] != dim {
        return Err(value_error(format!(
            "{what} must be an (N, {dim}) array for this {dim}-D world, found shape {shape:?}"
        )));
    }
    let flat = arr.call_method0("ravel")?;
    let flat = flat.cast::<PyArray1<f64>>()?;
    let v = flat.to_vec().map_err(|e| value_error(e.to_string()))?;
    v.chunks(dim)
        .enumerate()
        .map(|(i, c)| {
            // The rule and the words of a points file's (`starts::parse_npy_points`).
            if !c.iter().all(|x| x.is_finite()) {
                return Err(value_error(format!("{what}: row {i}: not {dim} finite numbers")));
            }
            let mut p = [0.0; 3];
            p[..dim].copy_from_slice(c);
            Ok(p)
        })
        .collect()
}

/// The field and flow keywords every flow-running function takes; `None` is the world's
/// `[run]` value, else the built-in default (`RunSpec::resolve`).
#[derive(Clone, Debug, Default)]
pub struct RunArgs {
    pub field: Option<String>,
    pub k: Option<f64>,
    pub outer_barrier: Option<bool>,
    pub eta: Option<f64>,
    pub eps: Option<f64>,
    pub max_steps: Option<u32>,
    pub tol: Option<f64>,
    pub stall: Option<bool>,
}

impl RunArgs {
    /// The field and flow for `world`: the keywords over the world's `[run]` table, by the
    /// rule the command line uses (`RunSpec::resolve`), refusals included.
    pub fn resolve(&self, world: &World) -> PyResult<(Field, FlowParams)> {
        let given = RunSpec {
            field: self.field.as_deref().map(parse_field).transpose()?,
            outer_barrier: self.outer_barrier,
            k: self.k,
            eta: self.eta,
            eps: self.eps,
            max_steps: self.max_steps,
            tol: self.tol,
            stall: self.stall,
            start: None,
        };
        world.run_defaults().resolve(&given).map_err(py_err)
    }
}

/// A field's name, as `FieldKind` parses it for the command line.
pub fn parse_field(s: &str) -> PyResult<FieldKind> {
    s.parse().map_err(value_error)
}

/// `backend=`: "auto", "cpu" or "gpu"; `None` is `NAVFIELD_BACKEND`, else auto. With
/// `precision=`: "f32" or "f64" for the GPU's flows (`--precision`); `None` is f32 there.
pub fn backend_choice(
    backend: Option<&str>,
    precision: Option<&str>,
) -> PyResult<(BackendChoice, Option<Precision>)> {
    let flag = backend.map(|b| b.parse::<BackendChoice>().map_err(value_error)).transpose()?;
    let precision = precision.map(|p| p.parse::<Precision>().map_err(value_error)).transpose()?;
    Ok((BackendChoice::resolve(flag).map_err(py_err)?, precision))
}
