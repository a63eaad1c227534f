//! `navfield.sweep`: the paper's Monte Carlo study, and the merge of its shards.

use navfield::sweep::plan::{SweepField, SweepPlan, obstacle_counts, parse_shard, parse_values};
use navfield::sweep::summary::{Cell, cells};
use navfield::sweep::trials::{Row, TrialRow, run_units};
use navfield::{FlowParams, Outcome};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::{backend_choice, py_err, value_error};
use crate::long::{On, run};

/// Values given as a number, a sequence, or the command line's list or range (`"2..7"`,
/// `"10..200:10"`); `default` in that form.
fn values(obj: Option<&Bound<'_, PyAny>>, what: &str, default: &str) -> PyResult<Vec<f64>> {
    match obj {
        None => parse_values(what, default).map_err(py_err),
        Some(o) => {
            if let Ok(s) = o.extract::<String>() {
                parse_values(what, &s).map_err(py_err)
            } else if let Ok(v) = o.extract::<f64>() {
                Ok(vec![v])
            } else {
                o.extract::<Vec<f64>>().map_err(|_| {
                    value_error(format!(
                        "{what}: expected a number, a sequence of numbers or a string such as \"2..7\""
                    ))
                })
            }
        }
    }
}

/// `fields=`: a sequence of names or the command line's comma-separated list.
fn fields(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Vec<SweepField>> {
    let names: Vec<String> = match obj {
        None => vec!["navigation".into(), "corrected".into(), "corrected+outer".into()],
        Some(o) => match o.extract::<String>() {
            Ok(s) => s.split(',').map(|f| f.trim().to_string()).collect(),
            Err(_) => o.extract()?,
        },
    };
    let mut fields: Vec<SweepField> =
        names.iter().map(|f| SweepField::parse(f)).collect::<navfield::Result<_>>().map_err(py_err)?;
    // The plan's canonical order, as the command line sorts them.
    fields.sort();
    fields.dedup();
    Ok(fields)
}

/// `shard=`: (i, n) or "i/n".
fn shard(obj: Option<&Bound<'_, PyAny>>) -> PyResult<Option<(u32, u32)>> {
    let Some(o) = obj else { return Ok(None) };
    if o.is_none() {
        return Ok(None);
    }
    let text = match o.extract::<String>() {
        Ok(s) => s,
        Err(_) => {
            let (i, n): (i64, i64) =
                o.extract().map_err(|_| value_error("shard must be (i, n) or \"i/n\""))?;
            format!("{i}/{n}")
        }
    };
    parse_shard(&text).map(Some).map_err(py_err)
}

/// The trials as columns, named as in `trials.csv`, in its row order.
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
    Ok(d)
}

fn result<'py>(py: Python<'py>, rows: &[TrialRow]) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("trials", trials_dict(py, rows)?)?;
    d.set_item("summary", summary_dict(py, &cells(rows))?)?;
    Ok(d)
}

/// The paper's Monte Carlo study, as ``navfield sweep`` runs it with the same flags: for every
/// m and trial, the paper's random world and start (``World.random(m, seed, trial)``), run
/// with every field and k. ``m``, ``k`` and ``eta`` each take a number, a sequence or the
/// command line's form (``"2..7"``, ``"10..200:10"``); ``fields`` names from "navigation",
/// "corrected" and "corrected+outer". ``shard=(i, n)`` runs every n-th (m, trial) from the
/// i-th, as ``--shard i/n``; ``navfield.merge_sweeps`` joins the shards.
///
/// Returns a dict with ``trials`` (columns of ``trials.csv`` as arrays, in its row order: m,
/// k, field, trial, outcome (names), steps, obstacle (-1 for none), start_x, start_y,
/// target_x, target_y, lambda, and eta always) and ``summary`` (the columns of
/// ``summary.csv``, shares unrounded). ``navfield.sweep`` wraps it in a ``SweepResult``.
#[pyfunction]
#[pyo3(signature = (*, m = None, k = None, trials = 100, fields = None, seed = 1, eta = None,
    eps = navfield::consts::DEFAULT_EPS, max_steps = navfield::consts::DEFAULT_MAX_STEPS, tol = None,
    stall = true, shard = None, backend = None, precision = None, progress = None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    m: Option<&Bound<'py, PyAny>>,
    k: Option<&Bound<'py, PyAny>>,
    trials: u32,
    fields: Option<&Bound<'py, PyAny>>,
    seed: u64,
    eta: Option<&Bound<'py, PyAny>>,
    eps: f64,
    max_steps: u32,
    tol: Option<f64>,
    stall: bool,
    shard: Option<&Bound<'py, PyAny>>,
    backend: Option<String>,
    precision: Option<String>,
    progress: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyDict>> {
    let plan = SweepPlan {
        seed,
        ms: obstacle_counts(&values(m, "m", "2..7")?).map_err(py_err)?,
        trials,
        fields: self::fields(fields)?,
        ks: values(k, "k", "20,40,60")?,
        etas: values(eta, "eta", "0.01")?,
        flow: FlowParams { eps, max_steps, stall, ..FlowParams::default() },
        tol,
        critical_k: false,
    };
    plan.check().map_err(py_err)?;
    let shard = self::shard(shard)?;
    plan.check_worlds(shard).map_err(py_err)?;
    let choice = backend_choice(backend.as_deref(), precision.as_deref())?;
    let units = plan.shard_units(shard);
    let rows = run(py, On::Backend(choice), progress, "sweep", |backend, report| {
        // Runs as the command line's; units come in canonical order and each run's rows
        // too, so the rows are in canonical order.
        let per_chunk = plan.units_per_run(backend);
        let mut rows = Vec::new();
        for (n, chunk) in units.chunks(per_chunk).enumerate() {
            rows.extend(run_units(&plan, chunk, &|_| false, backend)?);
            report(((n + 1) * per_chunk).min(units.len()), units.len());
        }
        Ok(rows)
    })?;
    result(py, &rows)
}

/// Joins the ``trials`` dicts of a sweep's shards into the result of one unsharded run: the
/// rows in canonical order (m, trial, field, k, eta) and the summary recomputed. Raises
/// ``ValueError`` when a row appears twice.
#[pyfunction]
pub fn merge_trials<'py>(py: Python<'py>, parts: Vec<Bound<'py, PyDict>>) -> PyResult<Bound<'py, PyDict>> {
    let mut rows = Vec::new();
    for part in &parts {
        let get = |name: &str| -> PyResult<Bound<'py, PyAny>> {
            let v = part
                .get_item(name)?
                .ok_or_else(|| value_error(format!("a part's trials lack the column '{name}'")))?;
            if v.hasattr("tolist")? { v.call_method0("tolist") } else { Ok(v) }
        };
        let m: Vec<u32> = get("m")?.extract()?;
        let k: Vec<f64> = get("k")?.extract()?;
        let field: Vec<String> = get("field")?.extract()?;
        let trial: Vec<u32> = get("trial")?.extract()?;
        let outcome: Vec<String> = get("outcome")?.extract()?;
        let steps: Vec<u32> = get("steps")?.extract()?;
        let obstacle: Vec<i64> = get("obstacle")?.extract()?;
        let f = |name: &str| -> PyResult<Vec<f64>> { get(name)?.extract() };
        let (sx, sy, tx, ty, lambda, eta) =
            (f("start_x")?, f("start_y")?, f("target_x")?, f("target_y")?, f("lambda")?, f("eta")?);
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
            eta.len(),
        ];
        if lens.iter().any(|&l| l != n) {
            return Err(value_error("a part's trials columns differ in length"));
        }
        for i in 0..n {
            rows.push(TrialRow {
                m: m[i],
                k: k[i],
                eta: eta[i],
                field: SweepField::parse(&field[i]).map_err(py_err)?,
                trial: trial[i],
                outcome: outcome[i].parse::<Outcome>().map_err(value_error)?,
                steps: steps[i],
                obstacle: u32::try_from(obstacle[i]).ok(),
                start: [sx[i], sy[i]],
                target: [tx[i], ty[i]],
                lambda: lambda[i],
            });
        }
    }
    rows.sort_by(|a, b| a.key().canonical_cmp(&b.key()));
    if let Some(w) = rows.windows(2).find(|w| w[0].key().canonical_cmp(&w[1].key()).is_eq()) {
        let r = &w[0];
        return Err(value_error(format!(
            "the parts overlap: m = {}, trial {}, {} k = {} eta = {} appears twice",
            r.m,
            r.trial,
            r.field.name(),
            r.k,
            r.eta
        )));
    }
    result(py, &rows)
}
