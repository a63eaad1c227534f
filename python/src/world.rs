//! `navfield.World`: a validated world, from a file, TOML text, the paper's generator or
//! plain Python values.

use navfield::sweep::generator::paper_world;
use navfield::{Error, WorldSpec};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::convert::{Whole, py_err, to_json, value_error};

/// A world: a spherical workspace, a quadratic potential and ellipsoidal obstacles, validated
/// in full (docs/guide/src/world-format.md). Lengths are in the world's units; the dimension ``dim`` (2 or 3) is
/// the length of the workspace's centre.
///
/// ``World(workspace=..., potential=..., obstacles=[...], name=None, run=None)`` takes the
/// tables of a world file as plain Python values (numpy arrays allowed), with the same keys:
/// ``workspace={"center": [0, 0], "radius": 20}``, ``potential={"target": [0, 0], "Q": ...}``
/// (``Q`` optional), each obstacle either ``{"center", "A", "r"}`` or ``{"center",
/// "semi_axes", "rotation_deg"}`` (2-D) / ``"rotation"`` (3-D), and ``run`` the ``[run]``
/// table of defaults (``field``, ``k``, ``outer_barrier``, ``eta``, ``eps``, ``max_steps``,
/// ``tol``, ``stall``, ``start``). ``obstacles`` defaults to none, ``name`` to unnamed,
/// ``run`` to an empty table; ``workspace`` and ``potential`` have no default (``Q`` defaults
/// to the identity). Raises ``ValueError`` with the reason (naming the obstacle) for a bad
/// world.
#[pyclass(module = "navfield", name = "World", frozen)]
pub struct World {
    pub world: navfield::World,
    /// Where it came from, for the provenance of saved pictures.
    pub source: String,
}

impl World {
    fn checked(spec: WorldSpec, source: &str) -> PyResult<World> {
        let world = navfield::World::from_spec(spec)
            .map_err(|error| py_err(Error::World { file: source.into(), error }))?;
        Ok(World { world, source: source.into() })
    }
}

#[pymethods]
impl World {
    #[new]
    #[pyo3(signature = (workspace, potential, obstacles = None, name = None, run = None))]
    fn new(
        workspace: &Bound<'_, PyAny>,
        potential: &Bound<'_, PyAny>,
        obstacles: Option<&Bound<'_, PyAny>>,
        name: Option<String>,
        run: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<World> {
        let mut spec = serde_json::Map::new();
        if let Some(n) = name {
            spec.insert("name".into(), n.into());
        }
        spec.insert("workspace".into(), to_json(workspace)?);
        spec.insert("potential".into(), to_json(potential)?);
        let obstacles = match obstacles {
            Some(o) => to_json(o)?,
            None => serde_json::Value::Array(Vec::new()),
        };
        spec.insert("obstacles".into(), obstacles);
        if let Some(r) = run {
            spec.insert("run".into(), to_json(r)?);
        }
        let spec: WorldSpec = serde_json::from_value(serde_json::Value::Object(spec))
            .map_err(|e| value_error(format!("<python>: {e}")))?;
        World::checked(spec, "<python>")
    }

    /// Reads and validates a world file (TOML). Raises ``OSError`` when it cannot be read and
    /// ``ValueError`` (naming the file, the line or obstacle, and the reason) when it is not
    /// a valid world.
    #[staticmethod]
    fn from_toml(path: std::path::PathBuf) -> PyResult<World> {
        let world = navfield::input::load_world(&path).map_err(py_err)?;
        Ok(World { world, source: path.display().to_string() })
    }

    /// Parses and validates TOML text, as in a world file.
    #[staticmethod]
    // Python's name for it; `World` is a Python class, not a Rust type to parse into.
    #[allow(clippy::should_implement_trait)]
    fn from_str(text: &str) -> PyResult<World> {
        let world = navfield::World::from_toml(text)
            .map_err(|error| py_err(Error::World { file: "<string>".into(), error }))?;
        Ok(World { world, source: "<string>".into() })
    }

    /// The paper's random world number ``trial`` (default 0) with ``m`` obstacles (no
    /// default) for ``seed`` (no default): the world ``navfield random --m M --seed SEED
    /// --trial TRIAL`` writes, and the one trial ``trial`` of a sweep over ``m`` runs. Its
    /// ``[run]`` start is the trial's start.
    #[staticmethod]
    #[pyo3(signature = (m, seed, trial = Whole(0)))]
    fn random(m: Whole<u32>, seed: Whole<u64>, trial: Whole<u32>) -> PyResult<World> {
        let (m, seed, trial) = (m.0, seed.0, trial.0);
        let pw = paper_world(seed, m, trial).map_err(py_err)?;
        Ok(World {
            world: pw.world,
            source: format!("navfield random --m {m} --seed {seed} --trial {trial}"),
        })
    }

    /// The paper's sufficient condition for the navigation function, per obstacle: a list of
    /// dicts with ``obstacle`` (index), ``mu_min``, ``mu_max`` (extreme eigenvalues of A),
    /// ``distance`` (from the target), ``lhs`` and ``rhs`` of
    /// (lambda_max/lambda_min)(mu_max/mu_min) < 1 + d_i/(r_i mu_max), and ``holds``.
    fn check<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for i in 0..self.world.obstacles.len() {
            let c = self.world.condition(i);
            let d = PyDict::new(py);
            d.set_item("obstacle", i)?;
            d.set_item("mu_min", c.mu_min)?;
            d.set_item("mu_max", c.mu_max)?;
            d.set_item("distance", c.distance)?;
            d.set_item("lhs", c.lhs)?;
            d.set_item("rhs", c.rhs)?;
            d.set_item("holds", c.holds)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The world as TOML text; ``World.from_str`` reads it back to the same world.
    fn to_toml(&self) -> String {
        self.world.to_toml()
    }

    /// The world's name (``"unnamed"`` when it has none).
    #[getter]
    fn name(&self) -> &str {
        self.world.name()
    }

    /// 2 or 3.
    #[getter]
    fn dim(&self) -> usize {
        self.world.dim
    }

    /// The workspace's centre, shape (dim,).
    #[getter]
    fn center<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.world.center0.as_slice())
    }

    /// The workspace's radius.
    #[getter]
    fn radius(&self) -> f64 {
        self.world.radius0
    }

    /// The target x*, shape (dim,).
    #[getter]
    fn target<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_slice(py, self.world.target.as_slice())
    }

    /// The obstacles as dicts ``{"center": (dim,), "A": (dim, dim), "r": float}``, with
    /// beta_i(x) = 1/2 (x - c)^T A (x - c) - 1/2 r^2, whatever form they were given in.
    #[getter]
    fn obstacles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        let list = PyList::empty(py);
        for o in &self.world.obstacles {
            let d = PyDict::new(py);
            d.set_item("center", PyArray1::from_slice(py, o.center.as_slice()))?;
            let rows: Vec<Vec<f64>> = o.a.row_iter().map(|r| r.iter().copied().collect()).collect();
            d.set_item("A", numpy::PyArray2::from_vec2(py, &rows).map_err(|e| value_error(e.to_string()))?)?;
            d.set_item("r", o.r)?;
            list.append(d)?;
        }
        Ok(list)
    }

    /// The ``[run]`` table's defaults as a dict (missing keys are unset).
    #[getter]
    fn run<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        let v = serde_json::to_value(self.world.run_defaults()).map_err(|e| value_error(e.to_string()))?;
        crate::convert::from_json(py, &v)
    }

    fn __repr__(&self) -> String {
        let w = &self.world;
        let fmt = |v: &[f64]| v.iter().map(|x| format!("{x}")).collect::<Vec<_>>().join(", ");
        format!(
            "World(name={:?}, dim={}, workspace: centre ({}) radius {}, target ({}), {} obstacle{})",
            w.name(),
            w.dim,
            fmt(w.center0.as_slice()),
            w.radius0,
            fmt(w.target.as_slice()),
            w.obstacles.len(),
            if w.obstacles.len() == 1 { "" } else { "s" }
        )
    }

    /// Pickled as its TOML text (e.g. to send it to Dask workers).
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Bound<'py, PyTuple>)> {
        let py = slf.py();
        let from_str = py.get_type::<World>().getattr("from_str")?;
        let args = PyTuple::new(py, [slf.get().world.to_toml()])?;
        Ok((from_str, args))
    }
}
