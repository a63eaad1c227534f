//! `navfield.sweep`: the paper's Monte Carlo study, and the merge of its shards.

use navfield::numbers::{MAX_VALUES, fmt};
use navfield::sweep::manifest::SweepManifest;
use navfield::sweep::merge::{Part, merge_shards};
use navfield::sweep::plan::{
    DEFAULT_ETA, DEFAULT_FIELDS, DEFAULT_K, DEFAULT_M, SweepField, SweepPlan, obstacle_counts, parse_fields,
    parse_shard, parse_values,
};
use navfield::sweep::summary::{Cell, TrappedEnds, cells};
use navfield::sweep::trials::{TrialRow, row_end, run_units};
use navfield::{FlowParams, Outcome};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{Real, Whole, backend_choice, from_json, plain, py_err, real, to_json, value_error};
use crate::long::{On, run};

/// Values given as a number, a sequence, or the command line's list or range (`"2..7"`,
/// `"10..200:10"`); `default` in that form. Numbers are taken as the command line takes a
/// list (`numbers::parse_values`): finite, at most `MAX_VALUES` of them, sorted and without
/// repeats, so that `[3, 2]`, `"2,3"` and `"2..3"` are one sweep.
fn values(obj: Option<&Bound<'_, PyAny>>, what: &str, default: &str) -> PyResult<Vec<f64>> {
    let given: Vec<f64> = match obj.map(plain).transpose()? {
        None => return parse_values(what, default).map_err(py_err),
        Some(o) if o.is_none() => return parse_values(what, default).map_err(py_err),
        Some(o) => {
            if let Ok(s) = o.extract::<String>() {
                return parse_values(what, &s).map_err(py_err);
            } else if let Ok(v) = o.extract::<Real>() {
                vec![v.0]
            } else {
                let v: Vec<Real> = o.extract().map_err(|_| {
                    value_error(format!(
                        "{what}: expected a real number, a sequence of them or a string such as \"2..7\""
                    ))
                })?;
                v.into_iter().map(|r| r.0).collect()
            }
        }
    };
    if given.len() > MAX_VALUES {
        return Err(value_error(format!("{what}: {} values; at most {MAX_VALUES}", given.len())));
    }
    if let Some(v) = given.iter().find(|v| !v.is_finite()) {
        return Err(value_error(format!("{what}: {} is not a finite number", fmt(*v))));
    }
    let mut given = given;
    given.sort_by(f64::total_cmp);
    given.dedup();
    Ok(given)
}

/// `fields=`: a sequence of names or the command line's comma-separated list.
fn fields(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<SweepField>> {
    let names: Vec<String> = match obj.map(plain).transpose()? {
        Some(o) if !o.is_none() => match o.extract::<String>() {
            Ok(s) => s.split(',').map(|f| f.trim().to_string()).collect(),
            Err(_) => o.extract().map_err(|_| {
                value_error(
                    "fields: expected a sequence of names or a string such as \"navigation,corrected\"",
                )
            })?,
        },
        _ => DEFAULT_FIELDS.split(',').map(str::to_string).collect(),
    };
    parse_fields(names.iter().map(String::as_str)).map_err(py_err)
}

/// `shard=`: (i, n) or "i/n".
fn shard(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<(u32, u32)>> {
    let Some(o) = obj.map(plain).transpose()? else { return Ok(None) };
    if o.is_none() {
        return Ok(None);
    }
    let text = match o.extract::<String>() {
        Ok(s) => s,
        Err(_) => {
            let bad = || value_error("shard must be (i, n) or \"i/n\"");
            let items: Vec<Bound<'_, PyAny>> = o.extract().map_err(|_| bad())?;
            // Whole numbers, not bools (which Python counts as ints).
            let pair: Vec<i64> = items
                .iter()
                .map(|v| {
                    if v.is_instance_of::<pyo3::types::PyBool>() {
                        Err(bad())
                    } else {
                        v.extract().map_err(|_| bad())
                    }
                })
                .collect::<PyResult<_>>()?;
            let [i, n] = pair[..] else { return Err(bad()) };
            format!("{i}/{n}")
        }
    };
    parse_shard(&text).map(Some).map_err(py_err)
}

/// The trials as columns, named as in `trials.csv`, in its row order: `end` "" where the
/// file's column is empty, `end_x` and `end_y` NaN where they are.
fn trials_dict<'py>(py: Python<'py>, rows: &[TrialRow]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let np = py.import("numpy")?;
    let strings = |v: Vec<&str>| -> PyResult<Bound<'py, PyAny>> {
        np.call_method1("array", (PyList::new(py, v)?, "U"))
    };
    d.set_item("m", PyArray1::from_vec(py, rows.iter().map(|r| r.m).collect::<Vec<u32>>()))?;
    d.set_item("k", PyArray1::from_vec(py, rows.iter().map(|r| r.k).collect::<Vec<f64>>()))?;
    d.set_item("field", strings(rows.iter().map(|r| r.field.name()).collect())?)?;
    d.set_item("trial", PyArray1::from_vec(py, rows.iter().map(|r| r.trial).collect::<Vec<u32>>()))?;
    d.set_item("outcome", strings(rows.iter().map(|r| r.outcome.name()).collect())?)?;
    d.set_item("steps", PyArray1::from_vec(py, rows.iter().map(|r| r.steps).collect::<Vec<u32>>()))?;
    let obstacle: Vec<i32> = rows.iter().map(|r| r.obstacle.map_or(-1, |o| o as i32)).collect();
    d.set_item("obstacle", PyArray1::from_vec(py, obstacle))?;
    let col = |f: &dyn Fn(&TrialRow) -> f64| PyArray1::from_vec(py, rows.iter().map(f).collect::<Vec<f64>>());
    d.set_item("start_x", col(&|r| r.start[0]))?;
    d.set_item("start_y", col(&|r| r.start[1]))?;
    d.set_item("target_x", col(&|r| r.target[0]))?;
    d.set_item("target_y", col(&|r| r.target[1]))?;
    d.set_item("lambda", col(&|r| r.lambda))?;
    d.set_item("end", strings(rows.iter().map(|r| r.end.as_ref().map_or("", |e| e.name())).collect())?)?;
    let end_at =
        |r: &TrialRow, i: usize| r.end.as_ref().and_then(|e| e.position()).map_or(f64::NAN, |p| p[i]);
    d.set_item("end_x", col(&|r| end_at(r, 0)))?;
    d.set_item("end_y", col(&|r| end_at(r, 1)))?;
    d.set_item("eta", col(&|r| r.eta))?;
    Ok(d)
}

/// The cells as columns, named as in `summary.csv`, in its row order; shares unrounded.
fn summary_dict<'py>(py: Python<'py>, cells: &[Cell]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    let col = |f: &dyn Fn(&Cell) -> f64| PyArray1::from_vec(py, cells.iter().map(f).collect::<Vec<f64>>());
    d.set_item("m", PyArray1::from_vec(py, cells.iter().map(|c| c.m).collect::<Vec<u32>>()))?;
    d.set_item("k", col(&|c| c.k))?;
    d.set_item("eta", col(&|c| c.eta))?;
    let names: Vec<&str> = cells.iter().map(|c| c.field.name()).collect();
    d.set_item("field", py.import("numpy")?.call_method1("array", (PyList::new(py, names)?, "U"))?)?;
    d.set_item(
        "trials",
        PyArray1::from_vec(py, cells.iter().map(|c| c.trials as u64).collect::<Vec<u64>>()),
    )?;
    d.set_item(
        "converged",
        PyArray1::from_vec(py, cells.iter().map(|c| c.successes() as u64).collect::<Vec<u64>>()),
    )?;
    d.set_item("success_ratio", col(&|c| c.ratio()))?;
    d.set_item("ci_low", col(&|c| c.interval().0))?;
    d.set_item("ci_high", col(&|c| c.interval().1))?;
    for o in &Outcome::ALL[1..] {
        d.set_item(o.name(), col(&|c| c.share(*o)))?;
    }
    let counts = |f: fn(&TrappedEnds) -> usize| {
        PyArray1::from_vec(py, cells.iter().map(|c| f(&c.trapped) as u64).collect::<Vec<u64>>())
    };
    d.set_item("trapped_node", counts(|t| t.node))?;
    d.set_item("trapped_focus", counts(|t| t.focus))?;
    d.set_item("trapped_saddle", counts(|t| t.saddle))?;
    d.set_item("trapped_none", counts(|t| t.none))?;
    d.set_item("trapped_target", counts(|t| t.target))?;
    Ok(d)
}

/// What a sweep or a merge returns: the trials, the summary recomputed from them, and the
/// manifest (as a dict, the JSON of the manifest the command line writes beside trials.csv).
fn result<'py>(py: Python<'py>, rows: &[TrialRow], manifest: &SweepManifest) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("trials", trials_dict(py, rows)?)?;
    d.set_item("summary", summary_dict(py, &cells(rows))?)?;
    d.set_item("manifest", from_json(py, &manifest.to_json())?)?;
    Ok(d)
}

/// The paper's Monte Carlo study, as ``navfield sweep`` runs it with the same flags: for every
/// m and trial, the paper's random world and start (``World.random(m, seed, trial)``), run
/// with every field, k and eta.
///
/// Parameters (keyword-only; each is the flag of the same name, with its default):
///
/// - ``m``: obstacle counts; a number, a sequence (numpy arrays too) or the command line's
///   list or range (``"2,4"``, ``"2..7"``). Default ``"2..7"``.
/// - ``k``: values of k (dimensionless, positive), in the same forms (``"10..200:10"``).
///   Default ``"20,40,60"``.
/// - ``trials``: worlds per m, trials 0 .. trials - 1. Default 100.
/// - ``fields``: a sequence of names from "navigation", "corrected" and "corrected+outer",
///   or their comma-separated list. Default all three.
/// - ``seed``: the generator's seed. Default 1.
/// - ``eta``: step sizes (world units), in the forms of ``k``. Default 0.01.
/// - ``eps``: the normalization constant of the step x <- x + eta g / (|g| + eps). Default
///   1e-4.
/// - ``max_steps``: the step budget of each flow. Default 50 000.
/// - ``tol``: the success radius (world units) around the target. Default None: each eta.
/// - ``stall``: stall detection (``--no-stall`` is ``stall=False``). Default True.
/// - ``shard``: ``(i, n)`` or ``"i/n"``: run every n-th (m, trial) from the i-th, as
///   ``--shard i/n``. Default None: the whole sweep.
/// - ``backend``: "auto", "cpu" or "gpu". Default None: ``NAVFIELD_BACKEND``, else "auto".
/// - ``precision``: "f32" or "f64", the GPU's arithmetic (``--precision``). Default None: f32
///   on the GPU (the CPU is always f64).
/// - ``progress``: True for a tqdm bar, or a callable ``progress(done, total)`` counting
///   (m, trial) units. Default None: none.
///
/// Returns a dict with ``trials`` (the columns of ``trials.csv`` as arrays, in its row order:
/// m, k, field, trial, outcome (names), steps, obstacle (-1 for none), start_x, start_y,
/// target_x, target_y, lambda, end (the equilibrium a stalled or step-limit trial ended at:
/// "stable node", "stable focus", "saddle", ..., "target" or "none"; "" for other outcomes),
/// end_x, end_y (its position; NaN without one), and eta always), ``summary`` (the columns
/// of ``summary.csv``, shares unrounded, the trapped_* columns counts) and ``manifest`` (the
/// manifest ``navfield sweep`` writes beside ``trials.csv``, as a dict, with no ``command``
/// and ``sha256`` None: no command line, no file).
/// ``navfield.sweep`` wraps it in a ``SweepResult``; ``merge_sweeps`` joins the shards.
#[pyfunction]
#[pyo3(signature = (*, m = None, k = None, trials = Whole(100), fields = None, seed = Whole(1), eta = None,
    eps = Real(navfield::consts::DEFAULT_EPS), max_steps = Whole(navfield::consts::DEFAULT_MAX_STEPS), tol = None,
    stall = true, shard = None, backend = None, precision = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    m: Option<&Bound<'py, PyAny>>,
    k: Option<&Bound<'py, PyAny>>,
    trials: Whole<u32>,
    fields: Option<&Bound<'py, PyAny>>,
    seed: Whole<u64>,
    eta: Option<&Bound<'py, PyAny>>,
    eps: Real,
    max_steps: Whole<u32>,
    tol: Option<Real>,
    stall: bool,
    shard: Option<&Bound<'py, PyAny>>,
    backend: Option<String>,
    precision: Option<String>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let plan = SweepPlan {
        seed: seed.0,
        ms: obstacle_counts(&values(m, "m", DEFAULT_M)?).map_err(py_err)?,
        trials: trials.0,
        fields: self::fields(fields)?,
        ks: values(k, "k", DEFAULT_K)?,
        etas: values(eta, "eta", DEFAULT_ETA)?,
        flow: FlowParams { eps: eps.0, max_steps: max_steps.0, stall, ..FlowParams::default() },
        tol: real(tol),
        critical_k: false,
    };
    plan.check().map_err(py_err)?;
    let shard = self::shard(shard)?;
    plan.check_worlds(shard).map_err(py_err)?;
    let choice = backend_choice(backend.as_deref(), precision.as_deref())?;
    let units = plan.shard_units(shard);
    let (rows, manifest) = run(py, On::Backend(choice), progress, "sweep", |backend, report| {
        // The manifest the command line writes for this sweep on this backend.
        let mut manifest = SweepManifest::new("sweep trials", &plan, shard, Some(backend), None);
        // Runs as the command line's; units come in canonical order and each run's rows
        // too, so the rows are in canonical order.
        let per_chunk = plan.units_per_run(backend);
        let mut rows = Vec::new();
        for (n, chunk) in units.chunks(per_chunk).enumerate() {
            rows.extend(run_units(&plan, chunk, &|_| false, backend)?);
            report(((n + 1) * per_chunk).min(units.len()), units.len());
        }
        manifest.rows = Some(rows.len() as u64);
        Ok((rows, manifest))
    })?;
    result(py, &rows, &manifest)
}

/// The rows of a ``trials`` dict (the columns ``sweep`` returns); `name` names it in messages.
fn trial_rows(part: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<TrialRow>> {
    let get = |column: &str| -> PyResult<Bound<'_, PyAny>> {
        let v = part
            .get_item(column)
            .map_err(|_| value_error(format!("{name}: its trials lack the column '{column}'")))?;
        plain(&v)
    };
    let bad = |column: &str| value_error(format!("{name}: its trials column '{column}' is not of its type"));
    let ints = |column: &str| -> PyResult<Vec<u32>> { get(column)?.extract().map_err(|_| bad(column)) };
    let floats = |column: &str| -> PyResult<Vec<f64>> { get(column)?.extract().map_err(|_| bad(column)) };
    let names = |column: &str| -> PyResult<Vec<String>> { get(column)?.extract().map_err(|_| bad(column)) };
    let (m, trial, steps) = (ints("m")?, ints("trial")?, ints("steps")?);
    let (field, outcome, end) = (names("field")?, names("outcome")?, names("end")?);
    let obstacle: Vec<i64> = get("obstacle")?.extract().map_err(|_| bad("obstacle"))?;
    let (k, eta, lambda) = (floats("k")?, floats("eta")?, floats("lambda")?);
    let (sx, sy, tx, ty) = (floats("start_x")?, floats("start_y")?, floats("target_x")?, floats("target_y")?);
    let (ex, ey) = (floats("end_x")?, floats("end_y")?);
    let n = m.len();
    let lens = [
        k.len(),
        field.len(),
        trial.len(),
        outcome.len(),
        steps.len(),
        obstacle.len(),
        sx.len(),
        sy.len(),
        tx.len(),
        ty.len(),
        lambda.len(),
        end.len(),
        ex.len(),
        ey.len(),
        eta.len(),
    ];
    if lens.iter().any(|&l| l != n) {
        return Err(value_error(format!("{name}: its trials columns differ in length")));
    }
    (0..n)
        .map(|i| {
            let outcome = outcome[i].parse::<Outcome>().map_err(|e| value_error(format!("{name}: {e}")))?;
            // NaN is the file's empty column; a position is both coordinates or neither.
            let position = match (ex[i].is_nan(), ey[i].is_nan()) {
                (true, true) => None,
                (false, false) if ex[i].is_finite() && ey[i].is_finite() => Some([ex[i], ey[i], 0.0]),
                _ => {
                    return Err(value_error(format!(
                        "{name}: trial row {i}'s end_x, end_y are not a position"
                    )));
                }
            };
            let end = row_end(outcome, &end[i], position).ok_or_else(|| {
                value_error(format!(
                    "{name}: trial row {i}'s end '{}' does not fit its outcome '{}'",
                    end[i],
                    outcome.name()
                ))
            })?;
            Ok(TrialRow {
                m: m[i],
                k: k[i],
                eta: eta[i],
                field: SweepField::parse(&field[i]).map_err(|e| value_error(format!("{name}: {e}")))?,
                trial: trial[i],
                outcome,
                steps: steps[i],
                obstacle: u32::try_from(obstacle[i]).ok(),
                start: [sx[i], sy[i]],
                target: [tx[i], ty[i]],
                lambda: lambda[i],
                end,
            })
        })
        .collect()
}

/// Joins the shards of one sweep into the result of one unsharded run, by the rules and with
/// the messages of ``navfield merge`` (the library's ``merge_shards``), the parts named
/// ``part 0``, ``part 1``, ... in the order given where the command line names files.
///
/// ``parts``: a sequence of ``(trials, manifest)`` pairs, each the ``trials`` and ``manifest``
/// of a ``sweep`` result (or of a ``SweepResult``), in any order. Raises ``ValueError`` unless
/// they are every shard of one sweep exactly once, each with exactly its shard's rows.
///
/// Returns a dict like ``sweep``'s: ``trials`` in canonical order (m, trial, field, k, eta),
/// ``summary`` recomputed, and ``manifest`` the merged sweep's (no shard, ``merged_from``
/// naming the parts).
#[pyfunction]
pub fn merge_sweeps<'py>(py: Python<'py>, parts: Vec<Bound<'py, PyAny>>) -> PyResult<Bound<'py, PyDict>> {
    let mut shards = Vec::with_capacity(parts.len());
    for (i, part) in parts.iter().enumerate() {
        let name = format!("part {i}");
        let (trials, manifest): (Bound<'py, PyAny>, Bound<'py, PyAny>) =
            part.extract().map_err(|_| value_error(format!("{name}: expected a (trials, manifest) pair")))?;
        let manifest: SweepManifest = serde_json::from_value(to_json(&manifest)?)
            .map_err(|e| value_error(format!("{name}: not a sweep manifest ({e})")))?;
        shards.push(Part { rows: trial_rows(&trials, &name)?, name, manifest });
    }
    let mut merged = merge_shards(shards, None).map_err(py_err)?;
    merged.manifest.rows = Some(merged.rows.len() as u64);
    result(py, &merged.rows, &merged.manifest)
}
