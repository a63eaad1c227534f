//! Sweeps: the paper's generator's statistics, exact shard and merge, resume, and broad
//! statistically safe bands on a small study.

use std::path::Path;
use std::process::Command;

use navfield::ends::{End, is_trapped, trial_end};
use navfield::equilibria::Kind;
use navfield::flow::run_agent;
use navfield::geometry::disjoint;
use navfield::sweep::paper_world;
use navfield::sweep::plan::{RowKey, SweepField, SweepPlan, parse_shard, parse_values};
use navfield::sweep::summary::{TRAPPED_COLUMNS, cells, summary_csv, wilson};
use navfield::sweep::trials::{Row, TrialRow, header, run_units};
use navfield::{CpuBackend, FlowParams, Outcome, Scene};

/// Kolmogorov–Smirnov distance of `v` from the uniform distribution on [lo, hi].
fn ks_uniform(mut v: Vec<f64>, lo: f64, hi: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len() as f64;
    v.iter()
        .enumerate()
        .map(|(i, x)| {
            let f = (x - lo) / (hi - lo);
            (f - i as f64 / n).abs().max(((i + 1) as f64 / n - f).abs())
        })
        .fold(0.0, f64::max)
}

#[test]
fn the_generator_draws_the_papers_distributions() {
    const N: u32 = 10_000;
    let mut first = [vec![], vec![], vec![], vec![], vec![]];
    let mut lambdas = Vec::new();
    for t in 0..N {
        let m = 1 + t % 7;
        let pw = paper_world(2026, m, t).unwrap();
        let w = &pw.world;
        assert_eq!(w.obstacles.len(), m as usize);
        for (i, o) in w.spec().obstacles.iter().enumerate() {
            let axes = o.semi_axes.as_ref().unwrap();
            let (r, mu, theta) = (axes[0], (axes[0] / axes[1]).powi(2), o.rotation_deg.unwrap());
            assert!(o.center.iter().all(|c| (-10.0..=10.0).contains(c)), "{:?}", o.center);
            assert!(
                (2.0..=4.0).contains(&r)
                    && (1.0 - 1e-9..=10.0 + 1e-9).contains(&mu)
                    && (-90.0..=90.0).contains(&theta)
            );
            assert_eq!(w.obstacles[i].r, r);
            if i == 0 {
                // The first obstacle is never redrawn, so its parameters are exactly uniform.
                for (k, v) in [o.center[0], o.center[1], r, mu, theta].into_iter().enumerate() {
                    first[k].push(v);
                }
            }
        }
        for i in 0..w.obstacles.len() {
            for j in i + 1..w.obstacles.len() {
                assert!(disjoint(&w.obstacles[i].ellipsoid(), &w.obstacles[j].ellipsoid()));
            }
        }
        assert!(pw.lambda > 0.0 && pw.lambda <= 20.0);
        assert_eq!(w.q[(1, 1)], pw.lambda);
        lambdas.push(pw.lambda);
        assert!(w.is_free(&w.target) && w.target.iter().all(|c| c.abs() <= 10.0));
        let start = nalgebra::DVector::from_vec(pw.start.to_vec());
        assert!(w.is_free(&start) && pw.start.iter().all(|c| c.abs() <= 20.0));
    }
    // KS at the 1% level: D < 1.628 / sqrt(n).
    let limit = 1.628 / (N as f64).sqrt();
    let ranges = [(-10.0, 10.0), (-10.0, 10.0), (2.0, 4.0), (1.0, 10.0), (-90.0, 90.0)];
    for (k, (v, (lo, hi))) in first.into_iter().zip(ranges).enumerate() {
        let d = ks_uniform(v, lo, hi);
        assert!(d < limit, "parameter {k}: KS distance {d} >= {limit}");
    }
    let d = ks_uniform(lambdas, 0.0, 20.0);
    assert!(d < limit, "lambda: KS distance {d}");
    // And the test can fail: a skewed sample is caught.
    let skewed: Vec<f64> = (0..N).map(|i| (f64::from(i) / f64::from(N)).powf(1.1) * 20.0).collect();
    assert!(ks_uniform(skewed, 0.0, 20.0) > limit);
}

#[test]
fn lists_ranges_and_shards_parse() {
    assert_eq!(parse_values("k", "20,40,60").unwrap(), vec![20.0, 40.0, 60.0]);
    assert_eq!(parse_values("m", "2..7").unwrap(), vec![2.0, 3.0, 4.0, 5.0, 6.0, 7.0]);
    let ks = parse_values("k", "10..200:10").unwrap();
    assert_eq!((ks.len(), ks[0], ks[19]), (20, 10.0, 200.0));
    assert_eq!(parse_values("k", "60,20,20").unwrap(), vec![20.0, 60.0]);
    for bad in ["", "a", "5..1", "1..5:0", "1..5:-1", "inf"] {
        assert!(parse_values("k", bad).is_err(), "{bad}");
    }
    assert_eq!(parse_shard("2/5").unwrap(), (2, 5));
    for bad in ["5/5", "1/0", "x/2", "3"] {
        assert!(parse_shard(bad).is_err(), "{bad}");
    }
}

#[test]
fn wilson_intervals_match_known_values() {
    let (lo, hi) = wilson(5, 10);
    assert!((lo - 0.236_593).abs() < 1e-5 && (hi - 0.763_407).abs() < 1e-5, "{lo} {hi}");
    let (lo, hi) = wilson(0, 20);
    assert!(lo == 0.0 && (hi - 0.161_125).abs() < 1e-5, "{hi}");
    let (lo, hi) = wilson(100, 100);
    assert!((lo - 0.963_007).abs() < 1e-5 && hi == 1.0, "{lo}");
}

#[test]
fn a_small_study_lands_in_broad_bands() {
    let plan = SweepPlan {
        seed: 11,
        ms: vec![2, 6],
        trials: 60,
        fields: SweepField::ALL.to_vec(),
        ks: vec![20.0, 60.0],
        etas: vec![0.01],
        flow: FlowParams::default(),
        tol: None,
        critical_k: false,
    };
    let rows = run_units(&plan, &plan.units(), &|_| false, &CpuBackend::default()).unwrap();
    assert_eq!(rows.len(), 2 * 60 * 3 * 2);
    let cells = cells(&rows);
    let ratio = |f: SweepField, m: u32, k: f64| {
        cells.iter().find(|c| c.field == f && c.m == m && c.k == k).unwrap().ratio()
    };
    // With two obstacles most trials succeed for every field; 60 trials put the 95% band
    // well inside these limits for any true ratio above 0.85.
    for f in SweepField::ALL {
        assert!(ratio(f, 2, 60.0) >= 0.7, "{f:?}");
    }
    // The corrected field without the outer barrier leaves the workspace at small k.
    let boundary = cells
        .iter()
        .filter(|c| c.field == SweepField::Corrected && c.k == 20.0)
        .map(|c| c.share(Outcome::Boundary))
        .sum::<f64>();
    assert!(boundary > 0.05, "{boundary}");
    // The navigation field never leaves it (its outer barrier repels).
    assert!(
        cells.iter().filter(|c| c.field == SweepField::Navigation).all(|c| c.share(Outcome::Boundary) == 0.0)
    );
    // The same trial for every field: the start and target columns agree across fields.
    let trial0: Vec<_> =
        rows.iter().filter(|r| r.m == 2 && r.trial == 0).map(|r| (r.start, r.target, r.lambda)).collect();
    assert!(trial0.windows(2).all(|w| w[0] == w[1]));
}

fn navfield(args: &[&str]) -> std::process::Output {
    Command::new(crate::common::navfield_bin()).args(args).output().unwrap()
}

const SMALL: [&str; 12] = [
    "sweep",
    "--m",
    "2..3",
    "--trials",
    "7",
    "--k",
    "20,40",
    "--fields",
    "navigation,corrected",
    "--max-steps",
    "4000",
    "--quiet",
];

fn sweep(extra: &[&str]) -> std::process::Output {
    let mut args = SMALL.to_vec();
    args.extend(extra);
    args.extend(["--backend", "cpu"]);
    let o = navfield(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

#[test]
fn shards_merge_into_the_unsharded_output_byte_for_byte() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    sweep(&["--out", &p("full.csv"), "--summary", &p("full-summary.csv")]);
    for i in 0..3 {
        sweep(&["--out", &p(&format!("part{i}.csv")), "--shard", &format!("{i}/3")]);
    }
    let o = navfield(&[
        "merge",
        &p("part2.csv"),
        &p("part0.csv"),
        &p("part1.csv"),
        "--out",
        &p("merged.csv"),
        "--summary",
        &p("merged-summary.csv"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let read = |n: &str| std::fs::read(p(n)).unwrap();
    assert_eq!(read("full.csv"), read("merged.csv"));
    assert_eq!(read("full-summary.csv"), read("merged-summary.csv"));
    let full = String::from_utf8(read("full.csv")).unwrap();
    assert_eq!(
        full.lines().next().unwrap(),
        "m,k,field,trial,outcome,steps,obstacle,start_x,start_y,target_x,target_y,lambda,end,end_x,end_y"
    );
    assert_eq!(full.lines().count(), 1 + 2 * 7 * 2 * 2);
    // Shards are disjoint: merging one twice is refused.
    let o = navfield(&["merge", &p("part0.csv"), &p("part0.csv"), "--out", &p("bad.csv")]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!Path::new(&p("bad.csv")).exists());
}

/// The manifest a journal of the run that wrote `finished` has: the same, as a journal.
pub fn journal_manifest(finished: &str, journal: &str) {
    let mut m: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(format!("{finished}.json")).unwrap()).unwrap();
    m["output"] = "sweep journal".into();
    m["rows"] = serde_json::Value::Null;
    m["sha256"] = serde_json::Value::Null;
    std::fs::write(format!("{journal}.json"), m.to_string()).unwrap();
}

#[test]
fn resume_skips_the_rows_already_written() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    sweep(&["--out", &p("full.csv")]);
    let full = std::fs::read_to_string(p("full.csv")).unwrap();
    let lines: Vec<&str> = full.lines().collect();
    // An interrupted run: a partial file with the first rows and a torn last line. One row is
    // altered, so that the resumed output shows whether it was recomputed.
    let keep = lines.len() / 2;
    let mut partial: Vec<String> = lines[..keep].iter().map(|s| s.to_string()).collect();
    // A boundary row has no end: the planted row stays one that parses.
    let mut row = TrialRow::parse(&partial[1], &[20.0, 40.0], &[0.01]).unwrap();
    (row.outcome, row.end) = (Outcome::Boundary, None);
    let planted = row.line(false);
    assert_ne!(planted, partial[1], "the first row has another outcome");
    partial[1] = planted.clone();
    let torn = &lines[keep][..lines[keep].len() / 2];
    std::fs::write(p("out.csv.partial"), format!("{}\n{torn}", partial.join("\n"))).unwrap();
    journal_manifest(&p("full.csv"), &p("out.csv.partial"));
    sweep(&["--out", &p("out.csv"), "--resume"]);
    let resumed = std::fs::read_to_string(p("out.csv")).unwrap();
    assert!(!Path::new(&p("out.csv.partial")).exists() && !Path::new(&p("out.csv.partial.json")).exists());
    // A journal made by hand has no seal (`OUT.partial.sha256`): no row of it is vouched
    // for, so every row is computed again, the planted one too (manifests.rs resumes sealed
    // journals).
    assert_eq!(resumed, full);
    // Without --resume the partial file is ignored and everything is recomputed.
    std::fs::write(p("again.csv.partial"), format!("{}\n", partial.join("\n"))).unwrap();
    sweep(&["--out", &p("again.csv")]);
    assert_eq!(std::fs::read_to_string(p("again.csv")).unwrap(), full);
}

#[test]
fn sweep_writes_its_plot_and_refuses_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let o = sweep(&["--out", &p("t.csv"), "--plot", &p("s.png")]);
    assert!(String::from_utf8_lossy(&o.stdout).contains("95% interval"));
    assert!(image::open(p("s.png")).is_ok());
    assert!(!Path::new(&p("s.svg")).exists(), "one format, one file");
    // The format follows the extension: SVG with its text as text, PDF with one page.
    sweep(&["--out", &p("t2.csv"), "--plot", &p("s.svg")]);
    let svg = std::fs::read_to_string(p("s.svg")).unwrap();
    assert!(svg.starts_with("<svg") && svg.contains("obstacles m") && svg.contains("95% Wilson interval"));
    sweep(&["--out", &p("t3.csv"), "--plot", &p("s.pdf"), "--plot-y", "full"]);
    let pdf = std::fs::read(p("s.pdf")).unwrap();
    assert!(pdf.starts_with(b"%PDF-"));
    let text = String::from_utf8_lossy(&pdf);
    assert_eq!(text.matches("/Type /Page").count() - text.matches("/Type /Pages").count(), 1);
    for (args, mention) in [
        (vec!["sweep", "--shard", "3/3", "--out", &p("x.csv")], "--shard"),
        (vec!["sweep", "--k", "0", "--out", &p("x.csv")], "--k"),
        (vec!["sweep", "--m", "two", "--out", &p("x.csv")], "--m"),
        (vec!["sweep", "--trials", "0", "--out", &p("x.csv")], "--trials"),
        (vec!["sweep", "--fields", "gradient", "--out", &p("x.csv")], "gradient"),
        (vec!["sweep", "--plot", &p("x.jpg"), "--out", &p("x.csv")], ".pdf"),
        (
            vec!["sweep", "--m", "300", "--trials", "1", "--backend", "cpu", "--out", &p("x.csv")],
            "do not fit",
        ),
    ] {
        let o = navfield(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(mention) && err.lines().count() == 1, "{err}");
        assert!(!Path::new(&p("x.csv")).exists() && !Path::new(&p("x.csv.partial")).exists());
    }
}

/// A row of a trapped or other trial, with awkward numbers.
fn row_with(outcome: Outcome, end: Option<End>, eta: f64) -> TrialRow {
    TrialRow {
        m: 3,
        k: 5.5,
        eta,
        field: SweepField::CorrectedOuter,
        trial: 17,
        outcome,
        steps: 1234,
        obstacle: None,
        start: [0.1 + 0.2, -7.25],
        target: [1.0 / 3.0, 2.5],
        lambda: 19.75,
        end,
    }
}

/// Every kind of end a trial records, at positions whose shortest forms are long.
fn every_end() -> Vec<End> {
    let stable = |kind, target, position| End::Stable { kind, target, position };
    let saddle = |kind, position| End::Saddle { kind, position };
    vec![
        stable(Kind::StableNode, false, [1.0 / 3.0, -2.5e-7, 0.0]),
        stable(Kind::StableFocus, false, [-12.125, 0.1 + 0.7, 0.0]),
        // `End::parse` reads `target` back as a node: the kind is not in the file.
        stable(Kind::StableNode, true, [1.0 / 3.0, 2.5, 0.0]),
        saddle(Kind::Saddle, [std::f64::consts::PI, -1e-300, 0.0]),
        saddle(Kind::UnstableNode, [4.0, 5.0, 0.0]),
        saddle(Kind::UnstableFocus, [-4.0, 5.5, 0.0]),
        saddle(Kind::Degenerate, [0.0, -0.0, 0.0]),
        End::Unexplained,
    ]
}

#[test]
fn trial_rows_round_trip_with_every_end() {
    let mut rows: Vec<TrialRow> = every_end()
        .into_iter()
        .enumerate()
        .map(|(i, e)| row_with(if i % 2 == 0 { Outcome::Stalled } else { Outcome::StepLimit }, Some(e), 0.01))
        .collect();
    for o in [Outcome::Converged, Outcome::Obstacle, Outcome::Boundary, Outcome::InvalidStart] {
        rows.push(TrialRow { obstacle: (o == Outcome::Obstacle).then_some(2), ..row_with(o, None, 0.01) });
    }
    for (with_eta, etas) in [(false, vec![0.01]), (true, vec![0.005, 0.01])] {
        let names: Vec<String> = header(with_eta).split(',').map(str::to_string).collect();
        assert_eq!(names.len(), 15 + usize::from(with_eta));
        for r in &rows {
            let line = r.line(with_eta);
            let column: std::collections::BTreeMap<&str, &str> =
                names.iter().map(String::as_str).zip(line.split(',')).collect();
            assert_eq!(line.split(',').count(), names.len(), "{line}");
            // Each value under its header's name.
            assert_eq!(column["outcome"], r.outcome.name());
            assert_eq!(column["end"], r.end.as_ref().map_or("", End::name), "{line}");
            let at = r.end.as_ref().and_then(End::position);
            assert_eq!(column["end_x"], at.map_or(String::new(), |p| format!("{:?}", p[0])));
            assert_eq!(column["end_y"], at.map_or(String::new(), |p| format!("{:?}", p[1])));
            assert_eq!(column.get("eta").copied(), with_eta.then_some("0.01"));
            let back = TrialRow::parse(&line, &[5.5], &etas).unwrap_or_else(|| panic!("refused {line}"));
            assert_eq!(back, *r, "{line}");
            assert_eq!(back.line(with_eta), line);
        }
    }
    let names: Vec<&str> = rows.iter().filter_map(|r| r.end.as_ref().map(End::name)).collect();
    assert_eq!(
        names,
        [
            "stable node",
            "stable focus",
            "target",
            "saddle",
            "unstable node",
            "unstable focus",
            "degenerate",
            "none"
        ]
    );
}

/// `line` with field `i` set to `value`.
fn with_field(line: &str, edits: &[(usize, &str)]) -> String {
    let mut f: Vec<&str> = line.split(',').collect();
    for &(i, v) in edits {
        f[i] = v;
    }
    f.join(",")
}

#[test]
fn trial_rows_whose_end_does_not_fit_their_outcome_are_refused() {
    let parse = |line: &str| TrialRow::parse(line, &[5.5], &[0.01]);
    let saddle = End::Saddle { kind: Kind::Saddle, position: [1.5, -2.0, 0.0] };
    let stalled = row_with(Outcome::Stalled, Some(saddle), 0.01).line(false);
    let converged = row_with(Outcome::Converged, None, 0.01).line(false);
    let unexplained = row_with(Outcome::StepLimit, Some(End::Unexplained), 0.01).line(false);
    // The rows as written parse: the refusals below are the edits'.
    for line in [&stalled, &converged, &unexplained] {
        assert!(parse(line).is_some(), "{line}");
    }
    assert!(
        stalled.ends_with(",saddle,1.5,-2.0") && converged.ends_with(",19.75,,,"),
        "{stalled} {converged}"
    );
    let refused = [
        // A trapped outcome without an end, with or without a position.
        with_field(&stalled, &[(12, ""), (13, ""), (14, "")]),
        with_field(&stalled, &[(12, "")]),
        with_field(&unexplained, &[(12, "")]),
        // An untrapped outcome with an end, or with a position.
        with_field(&converged, &[(12, "stable node"), (13, "1.5"), (14, "-2.0")]),
        with_field(&converged, &[(12, "none")]),
        with_field(&converged, &[(13, "1.5"), (14, "-2.0")]),
        with_field(&stalled, &[(4, "boundary")]),
        // A position iff the end is not none.
        with_field(&stalled, &[(12, "none")]),
        with_field(&stalled, &[(13, ""), (14, "")]),
        with_field(&stalled, &[(12, "target"), (13, ""), (14, "")]),
        with_field(&unexplained, &[(13, "1.5"), (14, "-2.0")]),
        with_field(&stalled, &[(14, "")]),
        with_field(&stalled, &[(13, "")]),
        with_field(&stalled, &[(13, "inf")]),
        // A type that is not one.
        with_field(&stalled, &[(12, "spiral")]),
        with_field(&stalled, &[(12, "Saddle")]),
        // The old header's rows, without the end columns.
        converged.trim_end_matches(",,,").to_string(),
    ];
    for line in refused {
        assert_eq!(parse(&line), None, "{line}");
    }
    // The same edits that keep a row consistent are accepted.
    let focus = with_field(&stalled, &[(4, "step-limit"), (12, "stable focus")]);
    assert!(matches!(
        parse(&focus).unwrap().end,
        Some(End::Stable { kind: Kind::StableFocus, target: false, .. })
    ));
}

/// A small study in which many agents are trapped: the navigation field at small k has
/// spurious minima in most worlds, and the corrected field with the outer barrier at small k
/// traps agents at spurious nodes and foci, some as `step-limit`.
fn trapping_plan() -> SweepPlan {
    SweepPlan {
        seed: 3,
        ms: vec![4, 7],
        trials: 20,
        fields: vec![SweepField::Navigation, SweepField::CorrectedOuter],
        ks: vec![3.0, 8.0],
        etas: vec![0.01],
        flow: FlowParams::default(),
        tol: None,
        critical_k: false,
    }
}

#[test]
fn a_sweeps_trapped_trials_record_the_equilibrium_their_agent_ends_at() {
    let plan = trapping_plan();
    let rows = run_units(&plan, &plan.units(), &|_| false, &CpuBackend::default()).unwrap();
    assert_eq!(rows.len(), 2 * 20 * 2 * 2);
    let trapped: Vec<&TrialRow> = rows.iter().filter(|r| is_trapped(r.outcome)).collect();
    let count =
        |name: &str| trapped.iter().filter(|r| r.end.as_ref().is_some_and(|e| e.name() == name)).count();
    eprintln!(
        "{} rows, {} trapped: {} stable node, {} stable focus, {} saddle, {} target, {} none",
        rows.len(),
        trapped.len(),
        count("stable node"),
        count("stable focus"),
        count("saddle"),
        count("target"),
        count("none")
    );
    // Each trapped row's end is its own agent's: the agent rerun alone from the row's start
    // on its world ends where the batch's did, and the rule attributes that end point to the
    // row's equilibrium.
    for r in &trapped {
        let world = paper_world(plan.seed, r.m, r.trial).unwrap().world;
        let (field, flow) = (r.field.field(r.k), plan.flow_for(r.eta));
        let alone = run_agent(&Scene::from_world(&world), &field, &flow, r.start);
        assert_eq!((alone.outcome, alone.steps), (r.outcome, r.steps), "{}", r.line(false));
        let end = trial_end(&world, &field, &flow, &alone.position).unwrap();
        assert_eq!(Some(&end), r.end.as_ref(), "{}", r.line(false));
    }
    // The study traps agents at spurious nodes and foci, as `stalled` and as `step-limit`.
    assert!(trapped.len() >= 40, "only {} trapped trials", trapped.len());
    assert!(
        count("stable node") > 0 && count("stable focus") > 0,
        "no trial ended at a spurious node or focus"
    );
    for o in [Outcome::Stalled, Outcome::StepLimit] {
        assert!(trapped.iter().any(|r| r.outcome == o), "no {o} trial");
    }
    for r in &rows {
        assert_eq!(r.end.is_some(), is_trapped(r.outcome), "{}", r.line(false));
    }
    // The summary counts the trapped trials by end, in its trailing columns.
    let cells = cells(&rows);
    for c in &cells {
        let of = |name: &str| {
            trapped
                .iter()
                .filter(|r| (r.m, r.k, r.field) == (c.m, c.k, c.field))
                .filter(|r| r.end.as_ref().unwrap().name() == name)
                .count()
        };
        let t = &c.trapped;
        assert_eq!(
            (t.node, t.focus, t.none, t.target),
            (of("stable node"), of("stable focus"), of("none"), of("target")),
            "{c:?}"
        );
        let unstable: usize =
            ["saddle", "unstable node", "unstable focus", "degenerate"].map(of).iter().sum();
        assert_eq!(t.saddle, unstable);
        assert_eq!(t.total(), c.counts[3] + c.counts[4], "step-limit and stalled");
    }
    let csv = summary_csv(&cells, false);
    let mut lines = csv.lines();
    let names: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(names[names.len() - 5..], TRAPPED_COLUMNS);
    for (line, c) in lines.zip(&cells) {
        let v: Vec<&str> = line.split(',').collect();
        let at = |name: &str| v[names.iter().position(|n| *n == name).unwrap()].parse::<usize>().unwrap();
        let t = &c.trapped;
        assert_eq!([t.node, t.focus, t.saddle, t.none, t.target], TRAPPED_COLUMNS.map(at), "{line}");
    }
    // And the same rows, ends included, come out of a run that skips half of them (as
    // --resume does), in the same bytes.
    let skipped: Vec<RowKey> = rows.iter().step_by(2).map(|r| r.key()).collect();
    let skip = |k: &RowKey| skipped.iter().any(|s| s.canonical_cmp(k).is_eq());
    let rest = run_units(&plan, &plan.units(), &skip, &CpuBackend::default()).unwrap();
    let expected: Vec<String> = rows.iter().skip(1).step_by(2).map(|r| r.line(false)).collect();
    assert_eq!(rest.iter().map(|r| r.line(false)).collect::<Vec<_>>(), expected);
}
