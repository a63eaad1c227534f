//! `navfield sweep --critical-k`: per trial the k* that `continue_in_k` finds on the same world
//! the flow sweep draws, a bisected k* that a fine scan of the stable equilibria confirms, the
//! summary statistics on a hand-made input, shards, merge and resume, and refused input.

use std::path::Path;
use std::process::Command;

use navfield::continuation::{CriticalK, continue_in_k};
use navfield::equilibria::{SearchOptions, find_equilibria};
use navfield::sweep::critical::{CriticalRow, critical_cells, critical_summary_csv, quantile};
use navfield::sweep::manifest::SweepManifest;
use navfield::sweep::paper_world;
use navfield::sweep::plan::{SweepField, SweepPlan};
use navfield::sweep::trials::Row;
use navfield::{Field, FlowParams};

use super::sweep::journal_manifest;

fn navfield(args: &[&str]) -> std::process::Output {
    Command::new(crate::common::navfield_bin()).args(args).output().unwrap()
}

fn ok(args: &[&str]) -> String {
    let o = navfield(args);
    assert!(o.status.success(), "{args:?}: {}", String::from_utf8_lossy(&o.stderr));
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The data rows of a CSV file, split into fields.
fn rows(path: &str) -> Vec<Vec<String>> {
    let text = std::fs::read_to_string(path).unwrap();
    text.lines().skip(1).map(|l| l.split(',').map(str::to_string).collect()).collect()
}

#[test]
fn each_trial_gets_the_k_star_continue_finds_on_the_flow_sweeps_world() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let (c_csv, f_csv) = (p("c.csv"), p("f.csv"));
    let common = ["--m", "3", "--trials", "2", "--seed", "5", "--quiet"];
    let mut args = vec!["sweep", "--critical-k", "--k", "1..6:1", "--fields", "navigation,corrected"];
    args.extend(common);
    args.extend(["--out", &c_csv]);
    ok(&args);
    let mut args =
        vec!["sweep", "--k", "20", "--fields", "navigation", "--max-steps", "1000", "--backend", "cpu"];
    args.extend(common);
    args.extend(["--out", &f_csv]);
    ok(&args);
    let critical = rows(&c_csv);
    let flow = rows(&f_csv);
    assert_eq!(critical.len(), 2 * 2);
    let ks: Vec<f64> = (1..=6).map(f64::from).collect();
    for r in &critical {
        let trial: u32 = r[2].parse().unwrap();
        // The flow sweep's trial: the same target and lambda (columns 9, 10 and 11 there).
        let f = flow.iter().find(|f| f[3] == r[2]).unwrap();
        assert_eq!((&f[9], &f[10], &f[11]), (&r[6], &r[7], &r[8]), "trial {trial}");
        let field = SweepField::parse(&r[1]).unwrap();
        let world = paper_world(5, 3, trial).unwrap().world;
        let c = continue_in_k(&world, &field.field(1.0), &ks, None, &|_| {}).unwrap();
        let (status, k) = match c.critical_k {
            CriticalK::At(k) => ("found", format!("{k:?}")),
            CriticalK::AtOrBelow(k) => ("at-or-below", format!("{k:?}")),
            CriticalK::NoneUpTo(_) => ("none", String::new()),
        };
        assert_eq!((r[3].as_str(), r[4].as_str()), (status, k.as_str()), "{r:?}");
    }
}

/// The number of stable equilibria of `field` at `k`.
fn stable(world: &navfield::World, field: &Field, k: f64) -> usize {
    let set = find_equilibria(world, &Field { k, ..*field }, &SearchOptions::for_dim(2)).unwrap();
    set.equilibria.iter().filter(|e| e.kind.is_stable()).count()
}

#[test]
fn the_bisected_k_star_is_where_a_fine_scan_sees_the_last_spurious_minimum_go() {
    // Two worlds (seed 1) whose k* lies between scanned values: one per field.
    for (m, trial, kind) in [(2, 0, SweepField::Navigation), (3, 1, SweepField::Corrected)] {
        let world = paper_world(1, m, trial).unwrap().world;
        let field = kind.field(1.0);
        let ks: Vec<f64> = (1..=6).map(f64::from).collect();
        let c = continue_in_k(&world, &field, &ks, None, &|_| {}).unwrap();
        let CriticalK::At(k_star) = c.critical_k else { panic!("m {m} trial {trial}: {:?}", c.critical_k) };
        // A scan at a quarter of the bisection's tolerance across 0.5% either side of k*.
        let step = 2.5e-4 * k_star;
        let scan: Vec<(f64, usize)> = (-20..=20)
            .map(|i| k_star + f64::from(i) * step)
            .map(|k| (k, stable(&world, &field, k)))
            .collect();
        assert!(scan[0].1 > 1, "a spurious minimum 0.5% below k* ({scan:?})");
        let clear_from = scan.iter().rposition(|(_, n)| *n > 1).map(|i| scan[i + 1].0).unwrap();
        assert!(
            (clear_from - k_star).abs() <= 1e-3 * k_star + step,
            "m {m} trial {trial}: bisected {k_star}, scanned {clear_from}"
        );
        // And above it, up to k_max, the target alone.
        for k in [k_star * 1.02, 0.5 * (k_star + 6.0), 6.0] {
            assert_eq!(stable(&world, &field, k), 1, "m {m} trial {trial}: at k = {k}");
        }
    }
}

fn row(field: SweepField, trial: u32, critical: CriticalK, windows: &[[f64; 2]]) -> CriticalRow {
    let rises = windows.iter().filter(|w| w[0] > 1.0).count() as u32;
    let (windows, spurious_stable) = (windows.to_vec(), windows.len() as u32);
    // The at-or-below world fell back to the scan.
    let traced = !matches!(critical, CriticalK::AtOrBelow(_));
    CriticalRow {
        m: 2,
        field,
        trial,
        critical,
        spurious_stable,
        target: [1.0, -2.5],
        lambda: 3.0,
        traced,
        rises,
        windows,
    }
}

#[test]
fn the_summary_statistics_of_a_hand_made_input() {
    assert_eq!(quantile(&[1.0, 2.0, 3.0, 4.0], 0.5), 2.5);
    assert_eq!(quantile(&[7.0], 0.25), 7.0);
    assert_eq!(quantile(&[1.0, f64::INFINITY], 0.25), f64::INFINITY);
    assert_eq!(quantile(&[1.0, 2.0, f64::INFINITY], 0.5), 2.0);
    let nav = SweepField::Navigation;
    let ks: Vec<f64> = (1..=100).map(f64::from).collect();
    let input: Vec<CriticalRow> = [
        (CriticalK::At(30.0), vec![[1.0, 4.0], [12.0, 30.0]]),
        (CriticalK::NoneUpTo(100.0), vec![[1.0, 100.0]]),
        (CriticalK::At(5.0), vec![[2.5, 2.75], [4.25, 5.0]]),
        (CriticalK::AtOrBelow(1.0), vec![]),
        (CriticalK::At(50.0), vec![[1.0, 50.0]]),
        (CriticalK::At(10.0), vec![[1.0, 10.0]]),
    ]
    .into_iter()
    .enumerate()
    .map(|(i, (c, w))| row(nav, i as u32, c, &w))
    .collect();
    // Sorted: 1 (at or below), 5, 10, 30, 50, inf (none): numpy's quantiles are 6.25, 20, 45.
    let cells = critical_cells(&input, &ks).unwrap();
    assert_eq!(cells.len(), 1);
    let c = &cells[0];
    assert_eq!((c.trials, c.found, c.at_or_below, c.none), (6, 4, 1, 1));
    assert_eq!(c.quartiles, [6.25, 20.0, 45.0]);
    assert_eq!(c.below, [Some(0.5), Some(4.0 / 6.0), Some(5.0 / 6.0)]);
    // Two worlds whose count rises; 7 windows, 3 inside the range (lengths 0.25, 0.75 and 18),
    // two of those shorter than 1, and 2.5..2.75 holds no scanned k.
    assert_eq!(
        (c.non_monotone, c.windows, c.inside.clone(), c.between_ks),
        (2, 7, vec![0.25, 0.75, 18.0], 1)
    );
    assert_eq!(c.inside_shorter_than(1.0), 2);
    assert_eq!(
        critical_summary_csv(&cells),
        "m,field,trials,found,at_or_below,none,k_star_q1,k_star_median,k_star_q3,share_below_20,share_below_40,share_below_60,\
         non_monotone,windows,windows_inside,window_q1,window_median,window_q3,windows_below_1,windows_between_ks,scanned\n\
         2,navigation,6,4,1,1,6.250000,20.000000,45.000000,0.500000,0.666667,0.833333,2,7,3,0.500000,0.750000,9.375000,2,1,1\n"
    );
    // With k_max = 50 a none world may lie below 60: that share is undecided. A median that
    // reaches a none world is infinite, written inf.
    let short = [1.0, 50.0];
    let two = vec![
        row(nav, 0, CriticalK::At(10.0), &[[1.0, 10.0]]),
        row(nav, 1, CriticalK::NoneUpTo(50.0), &[[1.0, 50.0]]),
    ];
    let c = &critical_cells(&two, &short).unwrap()[0];
    assert_eq!(c.quartiles, [f64::INFINITY; 3]);
    assert_eq!(c.below, [Some(0.5), Some(0.5), None]);
    // No window inside the range: its quartiles are empty.
    assert!(
        critical_summary_csv(std::slice::from_ref(c))
            .ends_with(",inf,inf,inf,0.500000,0.500000,,0,2,0,,,,0,0,0\n")
    );
    // Rows read back as written; a none row takes k_max from the manifest.
    let plan = SweepPlan {
        seed: 1,
        ms: vec![2],
        trials: 6,
        fields: vec![nav],
        ks,
        etas: vec![0.01],
        flow: FlowParams::default(),
        tol: None,
        critical_k: true,
    };
    let manifest = SweepManifest::new("sweep trials", &plan, None, None, None);
    for r in &input {
        assert_eq!(CriticalRow::parse(&r.line(false), &manifest.k, &manifest.eta).as_ref(), Some(r));
    }
    assert_eq!(input[1].line(false), "2,navigation,1,none,,1,1.0,-2.5,3.0,curves,0,1.0:100.0");
    assert_eq!(input[2].line(false), "2,navigation,2,found,5.0,2,1.0,-2.5,3.0,curves,2,2.5:2.75;4.25:5.0");
    // A malformed windows column is no row.
    for bad in ["curves,0,1.0:", "curves,0,2.0:1.0", "curves,0,1.0:2.0;", "curves,0,nan:2.0", "traced,0,"] {
        let line = format!("2,navigation,1,none,,1,1.0,-2.5,3.0,{bad}");
        assert_eq!(CriticalRow::parse(&line, &manifest.k, &manifest.eta), None, "{bad}");
    }
}

const SMALL: [&str; 11] = [
    "sweep",
    "--critical-k",
    "--m",
    "2",
    "--trials",
    "3",
    "--fields",
    "navigation,corrected",
    "--k",
    "1..4:1",
    "--quiet",
];

fn small(extra: &[&str]) -> String {
    let mut args = SMALL.to_vec();
    args.extend(extra);
    ok(&args)
}

#[test]
fn shards_merge_and_resume_give_the_unsharded_output() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let read = |n: &str| std::fs::read_to_string(p(n)).unwrap();
    let printed = small(&["--out", &p("full.csv"), "--summary", &p("full-s.csv")]);
    assert!(printed.contains("median") && printed.contains("no equilibria"), "{printed}");
    let m: serde_json::Value = serde_json::from_str(&read("full.csv.json")).unwrap();
    assert_eq!((m["critical_k"].as_bool(), m["rows"].as_u64()), (Some(true), Some(6)));
    assert!(m["backend"].as_str().unwrap().starts_with("none"));
    for i in 0..2 {
        small(&["--out", &p(&format!("part{i}.csv")), "--shard", &format!("{i}/2")]);
    }
    ok(&[
        "merge",
        &p("part1.csv"),
        &p("part0.csv"),
        "--out",
        &p("merged.csv"),
        "--summary",
        &p("merged-s.csv"),
    ]);
    assert_eq!(read("full.csv"), read("merged.csv"));
    assert_eq!(read("full-s.csv"), read("merged-s.csv"));

    // An interrupted run: three rows, one altered so that the resumed file shows whether it
    // was recomputed, and a torn line.
    let full = read("full.csv");
    let lines: Vec<&str> = full.lines().collect();
    let planted = {
        let mut f: Vec<&str> = lines[1].split(',').collect();
        f[5] = "7";
        f.join(",")
    };
    let torn = &lines[4][..lines[4].len() / 2];
    std::fs::write(
        p("out.csv.partial"),
        format!("{}\n{planted}\n{}\n{}\n{torn}", lines[0], lines[2], lines[3]),
    )
    .unwrap();
    journal_manifest(&p("full.csv"), &p("out.csv.partial"));
    small(&["--out", &p("out.csv"), "--resume"]);
    // Unsealed (a journal made by hand): every row computed again, the planted one too.
    assert_eq!(read("out.csv"), full);
    assert!(!Path::new(&p("out.csv.partial")).exists());

    // A flow sweep's shard is no part of a critical-k sweep.
    ok(&[
        "sweep",
        "--m",
        "2",
        "--trials",
        "3",
        "--k",
        "20",
        "--fields",
        "navigation",
        "--max-steps",
        "500",
        "--backend",
        "cpu",
        "--quiet",
        "--shard",
        "1/2",
        "--out",
        &p("flow1.csv"),
    ]);
    let o = navfield(&["merge", &p("part0.csv"), &p("flow1.csv"), "--out", &p("bad.csv")]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("sweep kind flow against critical-k") && err.lines().count() == 1, "{err}");
    assert!(!Path::new(&p("bad.csv")).exists());
}

#[test]
fn bad_input_exits_2_with_one_line_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n).to_str().unwrap().to_string();
    let x = p("x.csv");
    ok(&[
        "sweep",
        "--critical-k",
        "--m",
        "2",
        "--trials",
        "1",
        "--fields",
        "navigation",
        "--k",
        "1..2:1",
        "--quiet",
        "--out",
        &p("ok.csv"),
    ]);
    for (args, mention) in [
        (vec!["sweep", "--critical-k", "--eta", "0.02", "--out", &x], "--eta"),
        (vec!["sweep", "--critical-k", "--plot", &p("x.png"), "--out", &x], "--plot"),
        (vec!["sweep", "--critical-k", "--backend", "cpu", "--out", &x], "--backend"),
        (vec!["sweep", "--critical-k", "--k", "0..5:1", "--out", &x], "--k"),
        (vec!["sweep", "--critical-k", "--k", "1..5:0", "--out", &x], "--k"),
        (vec!["sweep", "--critical-k", "--trials", "0", "--out", &x], "--trials"),
        (vec!["merge", &p("ok.csv"), "--plot", &p("x.png"), "--out", &x], "--plot"),
    ] {
        let o = navfield(&args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(mention) && err.lines().count() == 1, "{args:?}: {err}");
        assert!(!Path::new(&x).exists() && !Path::new(&p("x.csv.partial")).exists());
    }
}
