//! Per-cell statistics of a sweep: success ratios with 95% Wilson intervals and the share of
//! each failure outcome, and the smallest k that reaches a success ratio.

use super::plan::SweepField;
use super::trials::TrialRow;
use navfield_math::flow::Outcome;

/// The 95% Wilson score interval for `successes` of `n`.
pub fn wilson(successes: usize, n: usize) -> (f64, f64) {
    if n == 0 {
        return (0.0, 1.0);
    }
    let z = 1.959_963_984_540_054;
    let (s, n) = (successes as f64, n as f64);
    let p = s / n;
    let denom = 1.0 + z * z / n;
    let centre = (p + z * z / (2.0 * n)) / denom;
    let half = z * (p * (1.0 - p) / n + z * z / (4.0 * n * n)).sqrt() / denom;
    ((centre - half).max(0.0), (centre + half).min(1.0))
}

/// One (m, k, eta, field) cell.
#[derive(Clone, Debug, PartialEq)]
pub struct Cell {
    /// The worlds' number of obstacles.
    pub m: u32,
    /// The field's k.
    pub k: f64,
    /// The step size.
    pub eta: f64,
    /// The field the agents followed.
    pub field: SweepField,
    /// Rows in the cell, one per trial.
    pub trials: usize,
    /// Count per outcome, in `Outcome::ALL` order.
    pub counts: [usize; 6],
}

impl Cell {
    /// Trials that reached the target (`converged`, the first of `Outcome::ALL`).
    pub fn successes(&self) -> usize {
        self.counts[0]
    }
    /// The success ratio, successes over trials (0 for a cell without trials).
    pub fn ratio(&self) -> f64 {
        self.successes() as f64 / self.trials.max(1) as f64
    }
    /// The 95% Wilson interval of the success ratio (`wilson`).
    pub fn interval(&self) -> (f64, f64) {
        wilson(self.successes(), self.trials)
    }
    /// The share of the trials that ended with outcome `o` (0 for a cell without trials).
    pub fn share(&self, o: Outcome) -> f64 {
        let i = Outcome::ALL.iter().position(|x| *x == o).unwrap_or(0);
        self.counts[i] as f64 / self.trials.max(1) as f64
    }
}

/// The cells of `rows` (in canonical order), ordered by field, m, k, eta.
pub fn cells(rows: &[TrialRow]) -> Vec<Cell> {
    let mut cells: Vec<Cell> = Vec::new();
    for r in rows {
        let i = match cells
            .iter()
            .position(|c| c.m == r.m && c.k == r.k && c.eta.total_cmp(&r.eta).is_eq() && c.field == r.field)
        {
            Some(i) => i,
            None => {
                cells.push(Cell { m: r.m, k: r.k, eta: r.eta, field: r.field, trials: 0, counts: [0; 6] });
                cells.len() - 1
            }
        };
        let c = &mut cells[i];
        c.trials += 1;
        c.counts[Outcome::ALL.iter().position(|o| *o == r.outcome).unwrap_or(3)] += 1;
    }
    cells.sort_by(|a, b| {
        (a.field, a.m).cmp(&(b.field, b.m)).then(a.k.total_cmp(&b.k)).then(a.eta.total_cmp(&b.eta))
    });
    cells
}

/// Per (field, m, eta): the smallest k whose success ratio reaches `level`, if any.
pub fn smallest_k(cells: &[Cell], level: f64) -> Vec<(SweepField, u32, f64, Option<f64>)> {
    let mut out: Vec<(SweepField, u32, f64, Option<f64>)> = Vec::new();
    for c in cells {
        let i = match out
            .iter()
            .position(|(f, m, eta, _)| *f == c.field && *m == c.m && eta.total_cmp(&c.eta).is_eq())
        {
            Some(i) => i,
            None => {
                out.push((c.field, c.m, c.eta, None));
                out.len() - 1
            }
        };
        if c.ratio() >= level && out[i].3.is_none_or(|k| c.k < k) {
            out[i].3 = Some(c.k);
        }
    }
    out
}

/// The summary CSV: one line per cell.
pub fn summary_csv(cells: &[Cell], with_eta: bool) -> String {
    let mut s = String::from("m,k,");
    if with_eta {
        s.push_str("eta,");
    }
    s.push_str("field,trials,converged,success_ratio,ci_low,ci_high");
    for o in &Outcome::ALL[1..] {
        s.push(',');
        s.push_str(o.name());
    }
    s.push('\n');
    for c in cells {
        let (lo, hi) = c.interval();
        s.push_str(&format!("{},{:?},", c.m, c.k));
        if with_eta {
            s.push_str(&format!("{:?},", c.eta));
        }
        s.push_str(&format!(
            "{},{},{},{:.6},{:.6},{:.6}",
            c.field.name(),
            c.trials,
            c.successes(),
            c.ratio(),
            lo,
            hi
        ));
        for o in &Outcome::ALL[1..] {
            s.push_str(&format!(",{:.6}", c.share(*o)));
        }
        s.push('\n');
    }
    s
}
