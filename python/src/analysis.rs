//! `navfield.simulate`, `navfield.eval`, `navfield.equilibria` and `navfield.continuation`.

use navfield::attractors::{basin_seed_map, check_seed_res, clusters_record, match_clusters, seed_clusters};
use navfield::continuation::{check_res, continue_in_k, parse_k_range};
use navfield::equilibria::{SearchOptions, find_equilibria};
use navfield::eval::{columns, evaluate_points};
use navfield::flow::TracedPath;
use navfield::{Agent, AgentResult, Batch, Job, Scene};
use numpy::{PyArray1, PyArrayMethods};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{
    Real, RunArgs, Whole, backend_choice, from_json, points as to_points, py_err, real, value_error, whole,
};
use crate::long::{On, run};
use crate::world::World;

/// Runs the paper's discrete flow x <- x + eta g / (|g| + eps) from each row of ``starts`` in
/// ``world`` until each agent's outcome: the same run as ``navfield simulate`` with the same
/// flags.
///
/// - ``world``: the ``World``. No default.
/// - ``starts``: an (N, dim) array of start positions, world units. No default.
/// - ``field``, ``k``, ``outer_barrier``, ``eta``, ``eps``, ``max_steps``, ``tol``, ``stall``:
///   the field and flow (the flags of the same name); each None is the world's ``[run]``
///   value, else the default: no field (``ValueError``, as the command line
///   asks for ``--field``), no default k (``ValueError``), the outer barrier on for the navigation field
///   only, eta = 0.01, eps = 1e-4, 50 000 steps, tol = eta (world units), stall detection on
///   (off when either ``stall`` or ``[run]`` turns it off).
/// - ``backend``: "auto", "cpu" or "gpu". Default None: ``NAVFIELD_BACKEND``, else "auto".
/// - ``precision``: "f32" or "f64", the GPU's arithmetic. Default None: f32 on the GPU (the
///   CPU is always f64).
/// - ``trajectories``: also return each agent's path. Default False.
/// - ``every``: with ``trajectories``, keep every ``every``-th step (>= 1; the start and the
///   end always). Default 10.
/// - ``progress``: True for a tqdm bar, or ``progress(done, total)`` counting agents.
///   Default None.
///
/// Returns a dict of arrays in the order of ``starts``: ``outcome`` (uint8 codes, (N,); names in
/// ``navfield.OUTCOMES``), ``steps`` (uint32), ``obstacle`` (int32, the obstacle entered, -1 for
/// none) and ``final`` (float64 end points, (N, dim)). With ``trajectories=True`` also
/// ``paths``: per agent a float64 (T, dim) array of its positions every ``every``-th step (the
/// start and the end always) and ``path_steps``: the uint32 (T,) step numbers, from the same run.
#[pyfunction]
#[pyo3(signature = (world, starts, *, field = None, k = None, outer_barrier = None, eta = None,
    eps = None, max_steps = None, tol = None, stall = None, backend = None, precision = None, trajectories = false,
    every = Whole(10), progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn simulate<'py>(
    py: Python<'py>,
    world: &World,
    starts: &Bound<'py, PyAny>,
    field: Option<String>,
    k: Option<Real>,
    outer_barrier: Option<bool>,
    eta: Option<Real>,
    eps: Option<Real>,
    max_steps: Option<Whole<u32>>,
    tol: Option<Real>,
    stall: Option<bool>,
    backend: Option<String>,
    precision: Option<String>,
    trajectories: bool,
    every: Whole<u32>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let w = &world.world;
    let dim = w.dim;
    let (field, flow) = RunArgs {
        field,
        k: real(k),
        outer_barrier,
        eta: real(eta),
        eps: real(eps),
        max_steps: whole(max_steps),
        tol: real(tol),
        stall,
    }
    .resolve(w)?;
    let starts = to_points(starts, dim, "starts")?;
    let every = every.0;
    if every == 0 {
        return Err(value_error("every must be at least 1"));
    }
    let choice = backend_choice(backend.as_deref(), precision.as_deref())?;
    let scene = Scene::from_world(w);
    let agents = starts.iter().map(|&start| Agent { scene: 0, job: 0, start }).collect();
    let batch = Batch::new(vec![scene], vec![Job { field, flow }], agents).map_err(py_err)?;
    let n = starts.len();
    let (results, paths): (Vec<AgentResult>, Vec<TracedPath>) =
        run(py, On::Backend(choice), progress, "simulate", |backend, report| {
            let out = if trajectories {
                let traced = backend.trace(&batch, every)?;
                (traced.iter().map(|(_, r)| *r).collect(), traced.into_iter().map(|(p, _)| p).collect())
            } else {
                (backend.run(&batch)?, Vec::new())
            };
            report(n, n);
            Ok(out)
        })?;
    let d = PyDict::new(py);
    let outcome: Vec<u8> = results.iter().map(|r| r.outcome.code() as u8).collect();
    let steps: Vec<u32> = results.iter().map(|r| r.steps).collect();
    let obstacle: Vec<i32> = results.iter().map(|r| r.obstacle.map_or(-1, |o| o as i32)).collect();
    let finals: Vec<f64> = results.iter().flat_map(|r| r.position[..dim].to_vec()).collect();
    d.set_item("outcome", PyArray1::from_vec(py, outcome))?;
    d.set_item("steps", PyArray1::from_vec(py, steps))?;
    d.set_item("obstacle", PyArray1::from_vec(py, obstacle))?;
    d.set_item("final", PyArray1::from_vec(py, finals).reshape([n, dim])?)?;
    if trajectories {
        let (list, list_steps) = (PyList::empty(py), PyList::empty(py));
        for p in &paths {
            let xs: Vec<f64> = p.iter().flat_map(|(_, x)| x[..dim].to_vec()).collect();
            list.append(PyArray1::from_vec(py, xs).reshape([p.len(), dim])?)?;
            list_steps.append(PyArray1::from_vec(py, p.iter().map(|(t, _)| *t).collect::<Vec<u32>>()))?;
        }
        d.set_item("paths", list)?;
        d.set_item("path_steps", list_steps)?;
    }
    Ok(d)
}

/// The field at each row of ``points``: the table ``navfield eval --points P.npy --out
/// V.npy`` writes (f64, on the CPU).
///
/// - ``world``: the ``World``. No default.
/// - ``points``: an (N, dim) array of positions, world units. No default.
/// - ``field``, ``k``, ``outer_barrier``: each None is the world's ``[run]`` value, else the
///   no default field or k (``ValueError``, as the command line asks for ``--field`` and
///   ``--k``), the outer barrier on for the navigation field only.
/// - ``jacobian``: also the Jacobians' columns (``--jacobian``). Default False.
///
/// Returns ``(columns, values)``: the column names (``free``, ``g_x``, ..., ``log_phi``, with
/// ``jacobian=True`` also ``jg_*`` and ``jh_*``) and a float64 (N, len(columns)) array, one row
/// per point (every column but ``free`` is NaN outside the free space). ``navfield.eval``
/// wraps them in an ``Evaluation``.
#[pyfunction]
#[pyo3(signature = (world, points, *, field = None, k = None, outer_barrier = None, jacobian = false))]
pub fn eval<'py>(
    py: Python<'py>,
    world: &World,
    points: &Bound<'py, PyAny>,
    field: Option<String>,
    k: Option<Real>,
    outer_barrier: Option<bool>,
    jacobian: bool,
) -> PyResult<(Vec<String>, Bound<'py, PyAny>)> {
    let w = &world.world;
    let dim = w.dim;
    let (field, _) = RunArgs { field, k: real(k), outer_barrier, ..RunArgs::default() }.resolve(w)?;
    let pts: Vec<Vec<f64>> = to_points(points, dim, "points")?.iter().map(|p| p[..dim].to_vec()).collect();
    let scene = Scene::from_world(w);
    let values = run(py, On::Cpu, None, "eval", |_, _| Ok(evaluate_points(&pts, &scene, &field)?))?;
    let names = columns(dim, jacobian);
    let data: Vec<f64> = values.iter().flat_map(|v| v.row(dim, jacobian)).collect();
    let table = PyArray1::from_vec(py, data).reshape([values.len(), names.len()])?;
    Ok((names, table.into_any()))
}

/// Every equilibrium of the field in the free space, as ``navfield equilibria --json`` finds
/// and reports them (without the provenance): a dict with ``equilibria`` (each with
/// ``position``, ``target``, ``type``, ``unstable``, eigenvalues of grad g and grad h as
/// [re, im] pairs, ``log_p``, ``residual_h``), ``counts``, ``poincare_hopf``, ``search``,
/// ``grid``, ``basin_res`` and ``basin_clusters``.
///
/// - ``world``: the ``World``. No default.
/// - ``field``, ``k``, ``outer_barrier``, ``eta``, ``eps``, ``max_steps``, ``tol``, ``stall``:
///   the field and flow (the flags of the same name); each None is the world's ``[run]``
///   value, else the default: no field (``ValueError``, as the command line
///   asks for ``--field``), no default k (``ValueError``), the outer barrier on for the navigation field
///   only, eta = 0.01, eps = 1e-4, 50 000 steps, tol = eta (world units), stall detection on
///   (off when either ``stall`` or ``[run]`` turns it off).
/// - ``backend``: "auto", "cpu" or "gpu". Default None: ``NAVFIELD_BACKEND``, else "auto".
/// - ``precision``: "f32" or "f64", the GPU's arithmetic. Default None: f32 on the GPU (the
///   CPU is always f64).
/// - The flow keywords, ``backend`` and ``precision`` apply to the seed basin map.
/// - ``grid``: seed points per side. Default None: 48 in 2-D, 16 in 3-D.
/// - ``basin_res``: the resolution (pixels a side) of the basin map whose stall clusters are
///   also seeds; 0 for none. Default 64.
#[pyfunction]
#[pyo3(signature = (world, *, field = None, k = None, outer_barrier = None, eta = None, eps = None,
    max_steps = None, tol = None, stall = None, grid = None, basin_res = Whole(64), backend = None, precision = None))]
#[allow(clippy::too_many_arguments)]
pub fn equilibria<'py>(
    py: Python<'py>,
    world: &World,
    field: Option<String>,
    k: Option<Real>,
    outer_barrier: Option<bool>,
    eta: Option<Real>,
    eps: Option<Real>,
    max_steps: Option<Whole<u32>>,
    tol: Option<Real>,
    stall: Option<bool>,
    grid: Option<Whole<usize>>,
    basin_res: Whole<u32>,
    backend: Option<String>,
    precision: Option<String>,
) -> PyResult<Bound<'py, PyAny>> {
    let w = &world.world;
    let dim = w.dim;
    let (field, flow) = RunArgs {
        field,
        k: real(k),
        outer_barrier,
        eta: real(eta),
        eps: real(eps),
        max_steps: whole(max_steps),
        tol: real(tol),
        stall,
    }
    .resolve(w)?;
    let mut options = SearchOptions::for_dim(dim);
    let basin_res = basin_res.0;
    if let Some(g) = grid {
        options.grid = g.0;
    }
    options.check(dim).map_err(py_err)?;
    // The command line's order: every limit before a backend is chosen.
    if basin_res > 0 {
        check_seed_res(basin_res).map_err(py_err)?;
    }
    let choice = backend_choice(backend.as_deref(), precision.as_deref())?;
    let value = run(py, On::Backend(choice), None, "equilibria", |backend, _| {
        let clusters = if basin_res > 0 {
            seed_clusters(&basin_seed_map(w, &field, flow, basin_res, backend)?)
        } else {
            Vec::new()
        };
        options.extra_seeds = clusters.iter().map(|c| c.position).collect();
        let set = find_equilibria(w, &field, &options)?;
        let matches = match_clusters(w, &set, &flow, &clusters);
        let clusters = clusters_record(&clusters, &matches, dim);
        let mut v = set.to_json();
        if let Some(o) = v.as_object_mut() {
            o.insert("grid".into(), options.grid.into());
            o.insert("basin_res".into(), basin_res.into());
            o.insert("basin_clusters".into(), clusters);
        }
        Ok(v)
    })?;
    from_json(py, &value)
}

/// Follows the equilibria of the field over increasing values of k, as ``navfield continue
/// --json`` reports them (without the provenance): a dict with ``ks``, ``branches`` (id,
/// target, born, died, points with k, position, type, unstable, basin_fraction),
/// ``critical_k``, ``spurious_windows`` (the intervals of k with a spurious stable
/// equilibrium, as [lo, hi] pairs), ``spurious_rises`` (the k where their count rises) and,
/// with ``res``, the boundary fractions and ``tipping`` (for consecutive
/// values of k, of the starts in basin ``from`` at the lower, the share in basin ``to`` at
/// the higher: ``navfield continue --tipping``'s rows, branch ids as ints, outcomes as names).
///
/// - ``world``: the ``World``. No default.
/// - ``ks``: the values of k, increasing: a sequence, or the command line's range
///   "A..B:STEP" (e.g. ``"1..100:1"``). No default.
/// - ``res``: a basin map of res x res pixels at each k, for the basin fractions. Default
///   None: no maps.
/// - ``field``, ``outer_barrier``, ``eta``, ``eps``, ``max_steps``, ``tol``, ``stall``:
///   the field and flow (the flags of the same name); each None is the world's ``[run]``
///   value, else the default: no field (``ValueError``, as the command line
///   asks for ``--field``), the outer barrier on for the navigation field only, eta = 0.01, eps = 1e-4,
///   50 000 steps, tol = eta (world units), stall detection on
///   (off when either ``stall`` or ``[run]`` turns it off).
/// - ``backend``: "auto", "cpu" or "gpu". Default None: ``NAVFIELD_BACKEND``, else "auto".
/// - ``precision``: "f32" or "f64", the GPU's arithmetic. Default None: f32 on the GPU (the
///   CPU is always f64).
/// - The flow keywords, ``backend`` and ``precision`` apply to the basin maps.
/// - ``progress``: True for a tqdm bar, or ``progress(done, total)`` counting values of k.
///   Default None.
#[pyfunction]
#[pyo3(signature = (world, ks, *, field = None, outer_barrier = None, res = None, eta = None,
    eps = None, max_steps = None, tol = None, stall = None, backend = None, precision = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn continuation<'py>(
    py: Python<'py>,
    world: &World,
    ks: &Bound<'py, PyAny>,
    field: Option<String>,
    outer_barrier: Option<bool>,
    res: Option<Whole<u32>>,
    eta: Option<Real>,
    eps: Option<Real>,
    max_steps: Option<Whole<u32>>,
    tol: Option<Real>,
    stall: Option<bool>,
    backend: Option<String>,
    precision: Option<String>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let res = whole(res);
    let w = &world.world;
    let ks: Vec<f64> = match ks.extract::<String>() {
        Ok(s) => parse_k_range(&s).map_err(value_error)?,
        Err(_) => ks.extract::<Vec<Real>>()?.into_iter().map(|r| r.0).collect(),
    };
    let first = ks.first().copied();
    let (field, flow) = RunArgs {
        field,
        k: first,
        outer_barrier,
        eta: real(eta),
        eps: real(eps),
        max_steps: whole(max_steps),
        tol: real(tol),
        stall,
    }
    .resolve(w)?;
    if let Some(res) = res {
        check_res(res).map_err(py_err)?;
    }
    let choice = backend_choice(backend.as_deref(), precision.as_deref())?;
    let total = ks.len();
    let value = run(py, On::Backend(choice), progress, "continue", |backend, report| {
        let c = continue_in_k(w, &field, &ks, res.map(|r| (r, flow, backend)), &|i| report(i, total))?;
        Ok(c.to_json())
    })?;
    from_json(py, &value)
}
