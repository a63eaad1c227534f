//! The real binary: every command, its help, and its bad-input paths (one line on stderr,
//! exit status 2, no output file).

use std::path::Path;
use std::process::{Command, Output};

fn navfield(args: &[&str]) -> Output {
    Command::new(crate::common::navfield_bin()).args(args).output().expect("run navfield")
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A refused run: status 2, one `error:` line naming `mention`.
fn assert_refused(o: &Output, mention: &str) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.lines().count(), 1, "stderr: {err}");
    assert!(err.starts_with("error: ") && err.contains(mention), "stderr: {err}");
    assert!(!err.contains("panicked"));
}

#[test]
fn every_command_has_help_with_examples() {
    for cmd in [vec!["--help"], vec!["check", "--help"], vec!["simulate", "--help"], vec!["random", "--help"]]
    {
        let o = navfield(&cmd);
        assert!(o.status.success(), "{cmd:?}");
        assert!(stdout(&o).contains("Examples:"), "{cmd:?}: {}", stdout(&o));
    }
}

#[test]
fn check_reports_the_condition_per_obstacle() {
    let o = navfield(&["check", "worlds/eight.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("obstacles  8"));
    let rows: Vec<&str> = out.lines().filter(|l| l.ends_with(" yes") || l.ends_with(" no")).collect();
    assert_eq!(rows.len(), 8, "{out}");
    assert!(rows.iter().filter(|r| r.ends_with(" no")).count() >= 3);
    assert!(out.contains("the condition holds for 2 of 8 obstacles"), "{out}");
}

#[test]
fn check_refuses_bad_worlds_with_status_2() {
    let dir = tempfile::tempdir().unwrap();
    let good = std::fs::read_to_string("worlds/flat.toml").unwrap();
    let cases = [
        ("truncated", good[..good.find("1.5]").unwrap()].to_string(), "line"),
        (
            "not positive definite",
            good.replace("semi_axes = [6.0, 1.5]", "A = [[1.0, 0.0], [0.0, -1.0]]\nr = 2.0")
                .replace("rotation_deg = 0.0", ""),
            "obstacle 0",
        ),
        (
            "overlapping",
            format!("{good}\n[[obstacles]]\ncenter = [3.0, -6.0]\nsemi_axes = [2.0, 1.0]\n"),
            "obstacles 0 and 1 overlap",
        ),
        ("out of range", good.replace("center = [0.0, -6.0]", "center = [0.0, -19.0]"), "obstacle 0"),
        ("binary garbage", "\u{0}\u{1}\u{2}[[[".to_string(), "line"),
    ];
    for (name, text, mention) in cases {
        let path = dir.path().join(format!("{}.toml", name.replace(' ', "-")));
        std::fs::write(&path, text).unwrap();
        let o = navfield(&["check", path.to_str().unwrap()]);
        assert_refused(&o, mention);
        assert!(stderr(&o).contains(path.file_name().unwrap().to_str().unwrap()), "{name}: {}", stderr(&o));
    }
    assert_refused(&navfield(&["check", "no/such/world.toml"]), "no/such/world.toml");
}

#[test]
fn simulate_writes_the_results_csv() {
    let o = navfield(&[
        "simulate",
        "worlds/flat.toml",
        "--field",
        "corrected",
        "--k",
        "10",
        "--start",
        "0.3,-15",
        "--start",
        "0,30",
        "--start",
        "0,-6",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    let lines: Vec<&str> = out.lines().collect();
    assert_eq!(lines[0], "index,outcome,steps,obstacle,x,y");
    assert!(lines[1].starts_with("0,converged,"));
    assert_eq!(lines[2], "1,invalid-start,0,,0.0,30.0");
    assert_eq!(lines[3], "2,invalid-start,0,,0.0,-6.0");

    let dir = tempfile::tempdir().unwrap();
    let starts = dir.path().join("starts.csv");
    std::fs::write(&starts, "x,y\n0.3,-15\n-1,-12\n").unwrap();
    let results = dir.path().join("results.csv");
    let traj = dir.path().join("traj.csv");
    let o = navfield(&[
        "simulate",
        "worlds/flat.toml",
        "--field",
        "navigation",
        "--k",
        "10",
        "--starts",
        starts.to_str().unwrap(),
        "--out",
        results.to_str().unwrap(),
        "--trajectory",
        traj.to_str().unwrap(),
        "--every",
        "100",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).is_empty());
    let csv = std::fs::read_to_string(&results).unwrap();
    assert_eq!(csv.lines().filter(|l| l.contains(",stalled,")).count(), 2, "{csv}");
    let traj = std::fs::read_to_string(&traj).unwrap();
    assert!(traj.starts_with("index,step,x,y\n0,0,0.3,-15.0\n0,100,"), "{}", &traj[..100]);
    // The last row of each path is the final position of the results.
    let last0 = traj.lines().rfind(|l| l.starts_with("0,")).unwrap().to_string();
    let res0 = csv.lines().nth(1).unwrap().to_string();
    let fields: Vec<&str> = res0.split(',').collect();
    assert_eq!(last0, format!("0,{},{},{}", fields[2], fields[4], fields[5]));
}

#[test]
fn simulate_takes_defaults_from_the_run_table() {
    let dir = tempfile::tempdir().unwrap();
    let world = dir.path().join("w.toml");
    let o = navfield(&["random", "--m", "3", "--seed", "5", "--out", world.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    // The world carries a start but no field or k.
    assert_refused(&navfield(&["simulate", world.to_str().unwrap(), "--k", "20"]), "no field");
    let o = navfield(&["simulate", world.to_str().unwrap(), "--field", "corrected", "--k", "60"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(stdout(&o).lines().count(), 2);
    // eight.toml sets field and k in its [run] table.
    let o = navfield(&["simulate", "worlds/eight.toml", "--start", "0.5,16"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains(",stalled,"), "{}", stdout(&o));
}

#[test]
fn simulate_refuses_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("results.csv");
    let o = out.to_str().unwrap();
    let bad_header = dir.path().join("bad.csv");
    std::fs::write(&bad_header, "a,b\n1,2\n").unwrap();
    let bad_value = dir.path().join("bad-value.csv");
    std::fs::write(&bad_value, "x,y\n1,2\n3,oops\n").unwrap();
    let bad_world = dir.path().join("bad.toml");
    std::fs::write(&bad_world, "[workspace]\ncenter = [0.0, 0.0]\n").unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (vec!["simulate", "worlds/flat.toml", "--k", "10", "--start", "1,1"], "no field"),
        (vec!["simulate", "worlds/flat.toml", "--field", "corrected", "--start", "1,1"], "no k"),
        (vec!["simulate", "worlds/flat.toml", "--field", "corrected", "--k", "-3", "--start", "1,1"], "--k"),
        (
            vec![
                "simulate",
                "worlds/flat.toml",
                "--field",
                "corrected",
                "--k",
                "5",
                "--eta",
                "0",
                "--start",
                "1,1",
            ],
            "eta",
        ),
        (vec!["simulate", "worlds/flat.toml", "--field", "corrected", "--k", "5"], "no starts"),
        (
            vec!["simulate", "worlds/flat.toml", "--field", "corrected", "--k", "5", "--start", "1,2,3"],
            "3 coordinates",
        ),
        (
            vec!["simulate", "worlds/flat.toml", "--field", "corrected", "--k", "5", "--start", "1;2"],
            "not a point",
        ),
        (
            vec!["simulate", "worlds/flat.toml", "--field", "gradient", "--k", "5", "--start", "1,2"],
            "gradient",
        ),
        (
            vec![
                "simulate",
                "worlds/flat.toml",
                "--field",
                "corrected",
                "--k",
                "5",
                "--starts",
                bad_header.to_str().unwrap(),
            ],
            "header",
        ),
        (
            vec![
                "simulate",
                "worlds/flat.toml",
                "--field",
                "corrected",
                "--k",
                "5",
                "--starts",
                bad_value.to_str().unwrap(),
            ],
            "line 3",
        ),
        (
            vec![
                "simulate",
                "worlds/flat.toml",
                "--field",
                "corrected",
                "--k",
                "5",
                "--starts",
                "missing.csv",
            ],
            "missing.csv",
        ),
        (
            vec![
                "simulate",
                bad_world.to_str().unwrap(),
                "--field",
                "corrected",
                "--k",
                "5",
                "--start",
                "1,2",
            ],
            "bad.toml",
        ),
        (
            vec![
                "simulate",
                "worlds/flat.toml",
                "--field",
                "corrected",
                "--k",
                "5",
                "--start",
                "1,2",
                "--out",
                "/no/such/dir/r.csv",
            ],
            "/no/such/dir",
        ),
    ];
    for (mut args, mention) in cases {
        if !args.contains(&"--out") {
            args.extend(["--out", o]);
        }
        let r = navfield(&args);
        assert_refused(&r, mention);
        assert!(!out.exists(), "{args:?} wrote {o}");
    }
    // Nothing else was left behind either (no temporary files).
    let left: Vec<_> = std::fs::read_dir(dir.path()).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert_eq!(left.len(), 3, "{left:?}");
}

#[test]
fn random_is_reproducible_and_valid() {
    let o = navfield(&["random", "--m", "4", "--seed", "7"]);
    assert!(o.status.success());
    // The first line says what made the world; the rest is the world, the same on every machine.
    let out = stdout(&o);
    let (made_by, world) = out.split_once('\n').unwrap();
    assert_eq!(
        made_by,
        format!(
            "# navfield {}: the paper's random world for seed 7, m = 4, trial 0 (navfield random --m 4 --seed 7)",
            env!("CARGO_PKG_VERSION")
        )
    );
    assert_eq!(world, std::fs::read_to_string("tests/data/random-m4-seed7.toml").unwrap());
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.toml");
    let o = navfield(&["random", "--m", "7", "--seed", "3", "--trial", "9", "--out", path.to_str().unwrap()]);
    assert!(o.status.success() && stdout(&o).is_empty());
    assert!(navfield(&["check", path.to_str().unwrap()]).status.success());
    assert!(Path::new(&path).exists());
    assert_refused(
        &navfield(&[
            "random",
            "--m",
            "400",
            "--seed",
            "1",
            "--out",
            dir.path().join("x.toml").to_str().unwrap(),
        ]),
        "m = 400",
    );
    assert!(!dir.path().join("x.toml").exists());
    let o = navfield(&["random", "--m", "-1", "--seed", "1"]);
    assert_eq!(o.status.code(), Some(2));
}

fn navfield_env(args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut c = Command::new(crate::common::navfield_bin());
    c.args(args);
    for (k, v) in env {
        c.env(k, v);
    }
    c.output().expect("run navfield")
}

#[test]
fn backend_choice_is_reported_and_checked() {
    let sim = ["simulate", "worlds/flat.toml", "--field", "corrected", "--k", "10", "--start", "0.3,-15"];
    let cpu = navfield(&[&sim[..], &["--backend", "cpu"]].concat());
    assert!(cpu.status.success() && stderr(&cpu).is_empty(), "{}", stderr(&cpu));
    // auto without a usable adapter: one note on stderr, the CPU's results.
    let auto = navfield_env(&sim, &[("WGPU_ADAPTER_NAME", "no-such-adapter")]);
    assert!(auto.status.success());
    assert_eq!(stdout(&auto), stdout(&cpu));
    let note = stderr(&auto);
    assert_eq!(note.lines().count(), 1, "{note}");
    assert!(note.starts_with("note: running on the CPU"), "{note}");
    // gpu without one: an error.
    let gpu = navfield_env(
        &[&sim[..], &["--backend", "gpu"]].concat(),
        &[("WGPU_ADAPTER_NAME", "no-such-adapter")],
    );
    assert_refused(&gpu, "no GPU adapter matches");
    let env = navfield_env(&sim, &[("NAVFIELD_BACKEND", "tpu")]);
    assert_refused(&env, "NAVFIELD_BACKEND");
    let bad = navfield(&[&sim[..], &["--backend", "tpu"]].concat());
    assert_refused(&bad, "tpu");
    // The CPU is f64: f64 asked of it is itself, f32 is refused; an unknown precision too.
    let f64_cpu = navfield(&[&sim[..], &["--backend", "cpu", "--precision", "f64"]].concat());
    assert!(f64_cpu.status.success() && stdout(&f64_cpu) == stdout(&cpu), "{}", stderr(&f64_cpu));
    assert_refused(
        &navfield(&[&sim[..], &["--backend", "cpu", "--precision", "f32"]].concat()),
        "--precision f32 applies to the GPU",
    );
    assert_refused(&navfield(&[&sim[..], &["--precision", "f16"]].concat()), "f16");
}

#[test]
fn devices_and_bench_run() {
    let o = navfield(&["devices"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("adapter 0:")
            || out.contains("no GPU adapters")
            || out.contains("without the gpu feature")
    );
    let o = navfield(&["bench", "--res", "16", "--backend", "cpu", "--max-steps", "200"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains("16x16 starts") && out.contains("agent-steps/s"), "{out}");
    let row = out.lines().find(|l| l.starts_with("cpu")).unwrap();
    let cols: Vec<&str> = row.split_whitespace().collect();
    assert_eq!(cols[cols.len() - 4], "256");
    assert!(cols[cols.len() - 2].parse::<u64>().unwrap() > 0);
    assert_refused(&navfield(&["bench", "--res", "0"]), "--res");
}

fn npy(path: &Path) -> (String, Vec<u64>, npyz::NpyFile<std::io::BufReader<std::fs::File>>) {
    let f = npyz::NpyFile::new(std::io::BufReader::new(std::fs::File::open(path).unwrap())).unwrap();
    (f.dtype().descr().trim_matches('\'').to_string(), f.shape().to_vec(), f)
}

#[test]
fn basin_writes_picture_arrays_and_summary() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("b.png");
    let json = dir.path().join("b.json");
    let prefix = dir.path().join("arr").to_str().unwrap().to_string();
    let o = navfield(&[
        "basin",
        "worlds/flat.toml",
        "--field",
        "navigation",
        "--k",
        "10",
        "--res",
        "60x40",
        "--backend",
        "cpu",
        "--out",
        png.to_str().unwrap(),
        "--json",
        json.to_str().unwrap(),
        "--npy",
        &prefix,
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("spurious minimum 1"), "{}", stdout(&o));
    let img = image::open(&png).unwrap();
    // 60 x 40 pixels of map; the legend beside it is taller.
    assert!(img.height() >= 40 && img.width() > 60);
    let summary: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    for key in [
        "grid",
        "world",
        "field",
        "outer_barrier",
        "k",
        "eta",
        "eps",
        "max_steps",
        "backend",
        "wall_seconds",
        "agent_steps",
        "fractions",
        "attractors",
    ] {
        assert!(summary.get(key).is_some(), "summary lacks {key}");
    }
    for key in ["box", "resolution", "pixel_centers"] {
        assert!(summary["grid"].get(key).is_some(), "grid lacks {key}");
    }
    for o in ["converged", "obstacle", "boundary", "step-limit", "stalled", "invalid-start"] {
        assert!(summary["fractions"][o].is_f64(), "fractions lack {o}");
    }
    let (dtype, shape, labels) = npy(Path::new(&format!("{prefix}.labels.npy")));
    assert_eq!((dtype.as_str(), shape), ("|u1", vec![40, 60]));
    let labels: Vec<u8> = labels.into_vec().unwrap();
    let (dtype, shape, attractor) = npy(Path::new(&format!("{prefix}.attractor.npy")));
    assert_eq!((dtype.as_str(), shape), ("<i4", vec![40, 60]));
    let attractor: Vec<i32> = attractor.into_vec().unwrap();
    let (dtype, shape, _) = npy(Path::new(&format!("{prefix}.steps.npy")));
    assert_eq!((dtype.as_str(), shape), ("<u4", vec![40, 60]));
    let (dtype, shape, _) = npy(Path::new(&format!("{prefix}.final.npy")));
    assert_eq!((dtype.as_str(), shape), ("<f4", vec![40, 60, 2]));
    // The arrays agree with the summary's fractions and attractors.
    let free = labels.iter().filter(|&&l| l != 5).count() as f64;
    for (name, code) in [("converged", 0u8), ("stalled", 4u8)] {
        let share = labels.iter().filter(|&&l| l == code).count() as f64 / free;
        assert!((share - summary["fractions"][name].as_f64().unwrap()).abs() < 1e-12, "{name}");
    }
    let attractors = summary["attractors"].as_array().unwrap();
    assert_eq!(attractors.len(), 1);
    let in_one = attractor.iter().filter(|&&a| a == 1).count() as f64 / free;
    assert!((in_one - attractors[0]["fraction"].as_f64().unwrap()).abs() < 1e-12);
    // Row 0 is the top: the top-left corner is outside the workspace.
    assert_eq!(labels[0], 5);
}

#[test]
fn field_pictures_and_plots_are_written() {
    let dir = tempfile::tempdir().unwrap();
    for extra in [vec![], vec!["--potential"]] {
        let png = dir.path().join(format!("f{}.png", extra.len()));
        let mut args = vec![
            "field",
            "worlds/eight.toml",
            "--field",
            "navigation",
            "--k",
            "15",
            "--res",
            "64",
            "--backend",
            "cpu",
        ];
        args.extend(extra);
        args.extend(["--out", png.to_str().unwrap()]);
        let o = navfield(&args);
        assert!(o.status.success(), "{}", stderr(&o));
        // 64 pixels of map, with the axes' frame around it.
        assert!(image::open(&png).unwrap().height() > 64);
    }
    let plot = dir.path().join("traj.png");
    let o = navfield(&[
        "simulate",
        "worlds/eight.toml",
        "--start",
        "0.5,16",
        "--start",
        "9,-15",
        "--res",
        "80",
        "--backend",
        "cpu",
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(image::open(&plot).unwrap().height() > 80);
}

#[test]
fn the_demo_shows_spurious_minima_for_navigation_and_none_for_corrected() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("demo");
    let o = navfield(&["demo", "--out", out.to_str().unwrap(), "--res", "72", "--backend", "cpu", "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for f in [
        "figure3.png",
        "field-navigation.png",
        "field-corrected.png",
        "basin-navigation.png",
        "basin-corrected.png",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let summary = |name: &str| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(out.join(name)).unwrap()).unwrap()
    };
    let nav = summary("basin-navigation.json");
    assert!(nav["attractors"].as_array().unwrap().len() >= 3, "{nav}");
    let cor = summary("basin-corrected.json");
    assert!(cor["attractors"].as_array().unwrap().is_empty(), "{cor}");
    assert!(stdout(&o).contains("spurious minima: none"));
    // It names every file it wrote.
    for f in ["figure3.png", "basin-navigation.png", "field-corrected.png", "basin-corrected.json"] {
        assert!(stdout(&o).contains(&format!("wrote {}", out.join(f).display())), "{f}: {}", stdout(&o));
    }
}

#[test]
fn picture_commands_refuse_bad_input() {
    let dir = tempfile::tempdir().unwrap();
    let png = dir.path().join("x.png");
    let p = png.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["basin", "worlds/flat.toml", "--field", "corrected", "--k", "5", "--res", "0", "--out", p],
            "resolution",
        ),
        (
            vec![
                "basin",
                "worlds/flat.toml",
                "--field",
                "corrected",
                "--k",
                "5",
                "--res",
                "9000",
                "--out",
                p,
            ],
            "resolution",
        ),
        (
            vec![
                "basin",
                "worlds/flat.toml",
                "--field",
                "corrected",
                "--k",
                "5",
                "--box",
                "1,0,0,1",
                "--out",
                p,
            ],
            "box",
        ),
        (
            vec![
                "basin",
                "worlds/flat.toml",
                "--field",
                "corrected",
                "--k",
                "5",
                "--slice",
                "xy@0,0,0",
                "--out",
                p,
            ],
            "3-D",
        ),
        (
            vec![
                "basin",
                "worlds/ellipsoids3d.toml",
                "--field",
                "corrected",
                "--k",
                "5",
                "--slice",
                "xx@0,0,0",
                "--out",
                p,
            ],
            "slice",
        ),
        (
            vec![
                "basin",
                "worlds/flat.toml",
                "--field",
                "corrected",
                "--k",
                "5",
                "--out",
                "/no/such/dir/b.png",
            ],
            "/no/such/dir",
        ),
        (vec!["field", "worlds/flat.toml", "--field", "corrected", "--k", "0", "--out", p], "--k"),
        (vec!["demo", "--res", "8"], "--res"),
    ];
    for (args, mention) in cases {
        assert_refused(&navfield(&args), mention);
        assert!(!png.exists());
    }
}

#[test]
fn bench_runs_the_fast_kernel_and_the_reference_on_a_random_world() {
    let o = navfield(&["bench", "--res", "24", "--m", "5", "--backend", "reference", "--max-steps", "300"]);
    let reference = stdout(&o);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = navfield(&["bench", "--res", "24", "--m", "5", "--backend", "cpu", "--max-steps", "300"]);
    let lanes = stdout(&o);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(lanes.contains("paper-random m=5 seed=1") && lanes.contains("(5 obstacles)"), "{lanes}");
    // The agent-steps column: the two CPU kernels take exactly the same steps.
    let steps = |out: &str, prefix: &str| -> u64 {
        let row = out.lines().find(|l| l.starts_with(prefix)).unwrap_or_else(|| panic!("{out}"));
        let cols: Vec<&str> = row.split_whitespace().collect();
        cols[cols.len() - 2].parse().unwrap()
    };
    let s = steps(&reference, "cpu, f64 reference");
    assert!(s > 0);
    assert_eq!(s, steps(&lanes, "cpu, f64 lanes"));
    assert_refused(&navfield(&["bench", "--seed", "3"]), "required arguments");
}
