//! `navfield.basin` and the map it returns.

use std::path::PathBuf;

use navfield::basin::{Attractor, BasinMap as CoreMap};
use navfield::output::OutputSet;
use navfield::provenance::{Provenance, world_record};
use navfield::refinement::RefineParams;
use navfield::render::basin::{basin_picture_in, steps_range as own_steps_range};
use navfield::render::colormap::{STEPS_RANGE_KEY, ScaleChoice, ScaleFlags};
use navfield::render::formats::{Format, write_figure};
use navfield::render::picture_title;
use navfield::render::print::{Print, SvgText};
use navfield::stops::StopPoints;
use navfield::view::view_grid;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{Real, RunArgs, Whole, backend_choice, from_json, py_err, real, value_error, whole};
use crate::long::{On, run};
use crate::world::World;

/// A basin-of-attraction map: where the flow from every pixel centre of a grid ends. Row 0
/// is the top of the picture (the largest v); pixel (col, row) starts at
/// u = umin + (col + 0.5)(umax - umin)/W, v = vmax - (row + 0.5)(vmax - vmin)/H.
///
/// The arrays are those ``navfield basin --npy`` writes, byte for byte: ``labels`` (uint8
/// outcome codes, (H, W); names in ``navfield.OUTCOMES``), ``attractor`` (int32: 0 the target's
/// basin, 1.. spurious attractors', -2, -3, ... stalled at saddle 1, 2, ..., -1 none; every
/// stalled or step-limit pixel is attributed to the equilibrium its end point lies at, as
/// ``navfield basin --help`` says), ``steps`` (uint32), ``final`` (float32 end points, (H, W,
/// dim)), ``computed`` (uint8: 1 where the pixel's flow was run); and ``obstacle`` (uint32,
/// the obstacle entered, 4294967295 for none).
#[pyclass(module = "navfield", name = "BasinMap", frozen)]
pub struct BasinMap {
    map: CoreMap,
    world: navfield::World,
    source: String,
    #[pyo3(get)]
    labels: Py<PyAny>,
    #[pyo3(get)]
    attractor: Py<PyAny>,
    #[pyo3(get)]
    steps: Py<PyAny>,
    #[pyo3(get, name = "final")]
    finals: Py<PyAny>,
    #[pyo3(get)]
    computed: Py<PyAny>,
    #[pyo3(get)]
    obstacle: Py<PyAny>,
}

impl BasinMap {
    fn summary_value(&self, output: &str) -> PyResult<serde_json::Value> {
        let record = Provenance::new(output, None).with("world", world_record(&self.world, &self.source));
        navfield::maps::summary(&self.map, record).map_err(py_err)
    }

    /// `attractors` and `saddles` as lists of dicts.
    fn listed<'py>(&self, py: Python<'py>, list: &[Attractor]) -> PyResult<Bound<'py, PyList>> {
        let out = PyList::empty(py);
        for a in list {
            let d = PyDict::new(py);
            d.set_item("id", a.id)?;
            d.set_item("position", pyo3::types::PyTuple::new(py, &a.position[..self.map.dim])?)?;
            d.set_item("type", a.kind.name())?;
            d.set_item("capture_radius", a.capture)?;
            d.set_item("pixels", a.pixels)?;
            d.set_item("fraction", self.map.attractor_fraction(a))?;
            out.append(d)?;
        }
        Ok(out)
    }
}

#[pymethods]
impl BasinMap {
    /// The spurious attractors, largest basin first: dicts with ``id`` (as in ``attractor``),
    /// ``position`` (tuple of dim floats: the exact equilibrium), ``type`` ("stable node" or
    /// "stable focus"), ``capture_radius``, ``pixels`` and ``fraction`` (of the free pixels).
    #[getter]
    fn attractors<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        self.listed(py, &self.map.attractors)
    }

    /// The saddles pixels stalled at, most pixels first: dicts as ``attractors``'s, whose
    /// ``id`` s appears in ``attractor`` as ``-1 - s``.
    #[getter]
    fn saddles<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyList>> {
        self.listed(py, &self.map.saddles)
    }

    /// Trapped pixels (stalled or at the step limit) whose end point lies near no equilibrium
    /// of the field; expected 0 (a ``UserWarning`` says when it is not).
    #[getter]
    fn unexplained(&self) -> usize {
        self.map.unexplained
    }

    /// Each outcome's share of the free pixels, by name (``invalid-start`` is always 0).
    #[getter]
    fn fractions<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for (o, f) in self.map.fractions() {
            d.set_item(o.name(), f)?;
        }
        Ok(d)
    }

    /// ``(umin, umax, vmin, vmax)``: the box of the pixels' edges in the picture's axes, for
    /// ``matplotlib.pyplot.imshow(map.labels, extent=map.extent)`` (origin "upper").
    #[getter]
    fn extent(&self) -> (f64, f64, f64, f64) {
        let g = &self.map.grid;
        (g.u_range.0, g.u_range.1, g.v_range.0, g.v_range.1)
    }

    /// ``(H, W)``.
    #[getter]
    fn shape(&self) -> (u32, u32) {
        (self.map.grid.height, self.map.grid.width)
    }

    /// The backend that ran the flows, e.g. ``"cpu (2 threads)"``.
    #[getter]
    fn backend(&self) -> String {
        self.map.backend.clone()
    }

    /// Seconds the map took.
    #[getter]
    fn wall_seconds(&self) -> f64 {
        self.map.wall_seconds
    }

    /// The JSON summary ``navfield basin --json`` writes (grid, parameters, fractions,
    /// attractors, timing), as a dict; its ``command`` is absent.
    fn summary<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        from_json(py, &self.summary_value("basin summary")?)
    }

    /// Writes the picture ``navfield basin --out`` draws to ``path`` (.png, .svg or .pdf by the
    /// extension), with the summary as its provenance; written to a temporary file and renamed,
    /// so a failure leaves no half-written file. ``width`` (a length with its unit, ``"3.5in"``,
    /// ``"89mm"``; default 3.5in), ``font_pt`` (default 8) and ``svg_text`` (``"text"`` or
    /// ``"paths"``) are ``--width``, ``--font-pt`` and ``--svg-text``; ``scale_from`` (a
    /// summary's path) and ``steps_range`` (``(lo, hi)`` in steps) are ``--scale-from`` and
    /// ``--steps-range``.
    #[pyo3(signature = (path, *, width=None, font_pt=None, svg_text="text", scale_from=None, steps_range=None))]
    #[allow(clippy::too_many_arguments)]
    fn save(
        &self,
        py: Python<'_>,
        path: PathBuf,
        width: Option<String>,
        font_pt: Option<f64>,
        svg_text: &str,
        scale_from: Option<PathBuf>,
        steps_range: Option<(Real, Real)>,
    ) -> PyResult<()> {
        let svg_text = match svg_text {
            "text" => SvgText::Text,
            "paths" => SvgText::Paths,
            other => {
                return Err(value_error(format!("svg_text must be \"text\" or \"paths\", found {other:?}")));
            }
        };
        let print = Print::from_flags(width.as_deref(), font_pt, svg_text, Print::COLUMN).map_err(py_err)?;
        let title =
            picture_title("basins", &self.map.field, Some(&self.map.flow), &self.world, &self.map.grid);
        let flags =
            ScaleFlags { from: "scale_from", ends: "steps_range", key: STEPS_RANGE_KEY, positive: true };
        let ends = steps_range.map(|(lo, hi)| (lo.0, hi.0));
        let choice = ScaleChoice { from: scale_from, lo: ends.map(|e| e.0), hi: ends.map(|e| e.1) };
        let steps = choice.range(&flags, || own_steps_range(&self.map)).map_err(py_err)?;
        let mut summary = self.summary_value("basin picture")?;
        summary[STEPS_RANGE_KEY] = serde_json::json!([steps.0, steps.1]);
        let (map, world) = (&self.map, &self.world);
        py.detach(|| {
            let mut outputs = OutputSet::new();
            Format::of("path", &path)?;
            outputs.declare("path", &path)?;
            let figure = basin_picture_in(world, map, &title, steps, &print)?;
            write_figure(&mut outputs, &path, &figure, &print, &summary)?;
            outputs.commit().map(|_| ())
        })
        .map_err(py_err)
    }

    fn __repr__(&self) -> String {
        let g = &self.map.grid;
        let converged = self.map.fractions().first().map_or(0.0, |(_, f)| *f);
        format!(
            "BasinMap({}x{} pixels, {} k={}, converged {:.1}% of free pixels, {} spurious attractor{}, {})",
            g.width,
            g.height,
            self.map.field.kind.name(),
            self.map.field.k,
            100.0 * converged,
            self.map.attractors.len(),
            if self.map.attractors.len() == 1 { "" } else { "s" },
            self.map.backend
        )
    }
}

/// `res=`: N or (W, H), whole numbers (not bools); anything else is the command line's
/// message for a bad `--res`.
fn resolution(res: &Bound<'_, PyAny>) -> PyResult<(u32, u32)> {
    if let Ok(Whole(n)) = res.extract::<Whole<u32>>() {
        return Ok((n, n));
    }
    res.extract::<(Whole<u32>, Whole<u32>)>().map(|(w, h)| (w.0, h.0)).map_err(|_| {
        value_error(navfield::view::bad_res(&res.str().map(|s| s.to_string()).unwrap_or_default()))
    })
}

/// The basin map of ``world``: the same map as ``navfield basin`` with the same flags, the
/// flow from every pixel centre of a grid.
///
/// - ``world``: the ``World``. No default.
/// - ``field`` ("navigation" or "corrected"), ``k``, ``outer_barrier``, ``eta``, ``eps``,
///   ``max_steps``, ``tol``, ``stall``: each None is the world's ``[run]`` value, else the
///   default: no field (``ValueError``, as the command line asks for ``--field``), no default k
///   (``ValueError``), the outer barrier on for the navigation field only, eta = 0.01, eps =
///   1e-4, 50 000 steps, tol = eta (world units), stall detection on (off when either
///   ``stall`` or ``[run]`` turns it off).
/// - ``res``: N or (W, H) pixels, 1 to 8192 a side. Default None: 256 x 256.
/// - ``box``: (umin, umax, vmin, vmax), world units. Default None: the workspace's bounding
///   square, widened about its centre to square pixels.
/// - ``slice``: 3-D worlds only, the plane ``"ab@x,y,z"`` (e.g. ``"xz@0,0,0"``). Default
///   None: the x-y plane through the target.
/// - ``refine``: ``--refine`` with its default spacing (8) and margin (1). Default False.
/// - ``stop_at_equilibria``: ``--stop-at-equilibria``: stop an agent as stalled once it is
///   within tol of a stable spurious equilibrium located first. Default None: with
///   ``refine`` only.
/// - ``entropy_box``: ``--entropy-box``, the side in pixels of the boxes of the summary's
///   basin entropy. Default None: the command line's default.
/// - ``backend``: "auto", "cpu" or "gpu". Default None: ``NAVFIELD_BACKEND``, else "auto".
/// - ``precision``: "f32" or "f64", the GPU's arithmetic (``--precision``). Default None:
///   f32 on the GPU (the CPU is always f64).
/// - ``progress``: True for a tqdm bar, or ``progress(done, total)`` counting pixels.
///   Default None.
///
/// Runs with the GIL released; Ctrl-C raises ``KeyboardInterrupt`` within a fraction of a
/// second. Raises ``ValueError`` for bad input, ``navfield.GpuError`` when the GPU fails.
#[pyfunction]
#[pyo3(signature = (world, *, field = None, k = None, outer_barrier = None, eta = None, eps = None,
    max_steps = None, tol = None, stall = None, res = None, r#box = None, slice = None, refine = false,
    stop_at_equilibria = None, entropy_box = None, backend = None, precision = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn basin(
    py: Python<'_>,
    world: &World,
    field: Option<String>,
    k: Option<Real>,
    outer_barrier: Option<bool>,
    eta: Option<Real>,
    eps: Option<Real>,
    max_steps: Option<Whole<u32>>,
    tol: Option<Real>,
    stall: Option<bool>,
    res: Option<&Bound<'_, PyAny>>,
    r#box: Option<[Real; 4]>,
    slice: Option<String>,
    refine: bool,
    stop_at_equilibria: Option<bool>,
    entropy_box: Option<Whole<u32>>,
    backend: Option<String>,
    precision: Option<String>,
    progress: Option<&Bound<'_, PyAny>>,
) -> PyResult<BasinMap> {
    let args = RunArgs {
        field,
        k: real(k),
        outer_barrier,
        eta: real(eta),
        eps: real(eps),
        max_steps: whole(max_steps),
        tol: real(tol),
        stall,
    };
    let (field, flow) = args.resolve(&world.world)?;
    let res = res.map(resolution).transpose()?.unwrap_or((256, 256));
    let grid =
        view_grid(&world.world, res, r#box.map(|b| b.map(|r| r.0)), slice.as_deref()).map_err(py_err)?;
    let choice = backend_choice(backend.as_deref(), precision.as_deref())?;
    let refine = refine.then(RefineParams::default);
    let entropy_box = whole(entropy_box).unwrap_or(navfield::entropy::DEFAULT_BOX);
    navfield::entropy::check_box(entropy_box).map_err(py_err)?;
    let w = &world.world;
    let map = run(py, On::Backend(choice), progress, "basin", |backend, report| {
        let total = grid.len();
        let progress = |done: usize| report(done, total);
        let stops = StopPoints::where_asked(w, &field, &flow, stop_at_equilibria, refine.is_some())?;
        let mut map =
            CoreMap::exact_or_refined(w, (field, flow, stops), grid, refine.as_ref(), backend, &progress)?;
        map.entropy_box = entropy_box;
        Ok(map)
    })?;
    if let Some(w) = map.unexplained_warning() {
        let message = std::ffi::CString::new(w).map_err(|e| value_error(e.to_string()))?;
        PyErr::warn(py, &py.get_type::<pyo3::exceptions::PyUserWarning>(), &message, 1)?;
    }
    let (h, wd, dim) = (map.grid.height as usize, map.grid.width as usize, map.dim);
    let computed: Vec<u8> = map.computed_flags().collect();
    let labels = PyArray1::from_slice(py, &map.labels).reshape([h, wd])?.into_any().unbind();
    let attractor = PyArray1::from_slice(py, &map.attractor).reshape([h, wd])?.into_any().unbind();
    let steps = PyArray1::from_slice(py, &map.steps).reshape([h, wd])?.into_any().unbind();
    let finals = PyArray1::from_slice(py, &map.finals).reshape([h, wd, dim])?.into_any().unbind();
    let computed = PyArray1::from_vec(py, computed).reshape([h, wd])?.into_any().unbind();
    let obstacle = PyArray1::from_slice(py, &map.obstacle).reshape([h, wd])?.into_any().unbind();
    Ok(BasinMap {
        map,
        world: world.world.clone(),
        source: world.source.clone(),
        labels,
        attractor,
        steps,
        finals,
        computed,
        obstacle,
    })
}
