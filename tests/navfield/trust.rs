//! Outputs users can trust: what every output records, resumes and merges that refuse rows
//! made differently, outputs that never replace an input or each other, all-or-none writes,
//! special files written into, interrupted runs that leave no temporary file, a closed
//! stdout, and whole usage errors.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};

use super::sweep::journal_manifest;

fn command(args: &[&str]) -> Command {
    let mut c = Command::new(crate::common::navfield_bin());
    c.args(args).env_remove("NAVFIELD_BACKEND");
    c
}

fn run(args: &[&str]) -> Output {
    command(args).output().expect("run navfield")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Exit status 2 and one `error:` line that mentions every one of `mentions`.
fn assert_refused(o: &Output, mentions: &[&str]) {
    let err = stderr(o);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.lines().count(), 1, "stderr: {err}");
    assert!(err.starts_with("error: "), "stderr: {err}");
    for m in mentions {
        assert!(err.contains(m), "'{m}' not in: {err}");
    }
}

fn ok(o: &Output) {
    assert!(o.status.success(), "stderr: {}", stderr(o));
}

/// The temporary files navfield left in `dir`.
fn temporaries(dir: &Path) -> Vec<PathBuf> {
    std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.file_name().unwrap().to_string_lossy().starts_with(".navfield-"))
        .collect()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn sha256(path: &Path) -> String {
    navfield::output::file_sha256(path).unwrap()
}

/// The provenance record in a PNG's iTXt chunk.
fn png_record(path: &Path) -> serde_json::Value {
    let decoder = png::Decoder::new(std::io::BufReader::new(std::fs::File::open(path).unwrap()));
    let reader = decoder.read_info().unwrap();
    let chunk = reader
        .info()
        .utf8_text
        .iter()
        .find(|c| c.keyword == "navfield-provenance")
        .expect("a navfield-provenance chunk");
    serde_json::from_str(&chunk.get_text().unwrap()).unwrap()
}

/// A small, quick sweep; a flag in `extra` replaces its default here.
fn sweep_args<'a>(extra: &[&'a str]) -> Vec<&'a str> {
    let defaults = [
        ("--m", "2..3"),
        ("--trials", "4"),
        ("--k", "20"),
        ("--fields", "navigation,corrected"),
        ("--max-steps", "3000"),
        ("--backend", "cpu"),
    ];
    let mut v = vec!["sweep", "--quiet"];
    for (flag, value) in defaults {
        if !extra.contains(&flag) {
            v.extend([flag, value]);
        }
    }
    v.extend(extra);
    v
}

fn p(dir: &Path, name: &str) -> String {
    dir.join(name).to_str().unwrap().to_string()
}

const FLAT_BASIN: [&str; 10] = [
    "basin",
    "worlds/flat.toml",
    "--field",
    "navigation",
    "--k",
    "10",
    "--max-steps",
    "3000",
    "--backend",
    "cpu",
];

fn basin(extra: &[&str]) -> Output {
    let mut args = FLAT_BASIN.to_vec();
    args.extend(extra);
    args.push("--quiet");
    run(&args)
}

#[test]
fn every_output_records_what_made_it() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let world = navfield::input::load_world(Path::new("worlds/flat.toml")).unwrap();
    let world_hash = navfield::provenance::sha256_hex(world.to_toml().as_bytes());
    ok(&basin(&["--res", "24", "--out", &p(d, "b.png"), "--json", &p(d, "b.json"), "--npy", &p(d, "arr")]));
    let check_run = |r: &serde_json::Value, output: &str| {
        assert_eq!(r["navfield"], env!("CARGO_PKG_VERSION"), "{r}");
        assert_eq!(r["output"], output, "{r}");
        assert_eq!(r["command"][1], "basin", "{r}");
        assert_eq!(r["world"]["source"], "worlds/flat.toml");
        assert_eq!(r["world"]["sha256"], world_hash.as_str());
        assert_eq!(r["world"]["geometry"]["obstacles"].as_array().unwrap().len(), 1);
        assert_eq!(r["field"], "navigation");
        assert_eq!(r["k"], 10.0);
        assert_eq!(r["outer_barrier"], true);
        assert_eq!(r["max_steps"], 3000);
        for key in ["eta", "eps", "tol", "stall_detection", "backend"] {
            assert!(r.get(key).is_some(), "{output} lacks {key}");
        }
        assert_eq!(r["backend_identity"], "cpu");
    };
    check_run(&json(&d.join("b.json")), "basin summary");
    check_run(&png_record(&d.join("b.png")), "basin picture");
    let arrays = json(&d.join("arr.manifest.json"));
    check_run(&arrays, "basin arrays");
    for (name, file) in [("labels", "arr.labels.npy"), ("final", "arr.final.npy")] {
        assert_eq!(arrays["arrays"][name]["file"], file);
        assert_eq!(arrays["arrays"][name]["sha256"], sha256(&d.join(file)).as_str(), "{name}");
    }
    assert_eq!(arrays["arrays"]["final"]["shape"], serde_json::json!([24, 24, 2]));

    // A sweep's files: every parameter, the shard, the row count and the SHA-256.
    ok(&run(&sweep_args(&[
        "--seed",
        "5",
        "--shard",
        "1/2",
        "--out",
        &p(d, "q.csv"),
        "--summary",
        &p(d, "s.csv"),
    ])));
    let m = json(&d.join("q.csv.json"));
    assert_eq!(m["navfield"], env!("CARGO_PKG_VERSION"));
    assert_eq!(m["seed"], 5);
    assert_eq!(m["m"], serde_json::json!([2, 3]));
    assert_eq!(m["trials"], 4);
    assert_eq!(m["fields"], serde_json::json!(["navigation", "corrected"]));
    assert_eq!(m["k"], serde_json::json!([20.0]));
    assert_eq!(m["max_steps"], 3000);
    assert_eq!(m["stall_detection"], true);
    assert_eq!(m["tol"], serde_json::Value::Null);
    assert_eq!(m["backend"], "cpu");
    assert_eq!(m["shard"], serde_json::json!({"index": 1, "count": 2}));
    let rows = std::fs::read_to_string(d.join("q.csv")).unwrap().lines().count() - 1;
    assert_eq!(m["rows"], rows);
    assert_eq!(m["sha256"], sha256(&d.join("q.csv")).as_str());
    let s = json(&d.join("s.csv.json"));
    assert_eq!((s["output"].as_str(), s["seed"].as_u64()), (Some("sweep summary"), Some(5)));
    assert_eq!(s["sha256"], sha256(&d.join("s.csv")).as_str());

    // simulate's results and trajectories, field pictures and random worlds.
    ok(&run(&[
        "simulate",
        "worlds/flat.toml",
        "--field",
        "corrected",
        "--k",
        "10",
        "--start",
        "0,-15",
        "--backend",
        "cpu",
        "--out",
        &p(d, "r.csv"),
        "--trajectory",
        &p(d, "t.csv"),
    ]));
    for (file, output) in [("r.csv", "simulate results"), ("t.csv", "trajectories")] {
        let r = json(&d.join(format!("{file}.json")));
        assert_eq!((r["output"].as_str(), r["field"].as_str()), (Some(output), Some("corrected")));
        assert_eq!(r["world"]["sha256"], world_hash.as_str());
        assert_eq!(r["sha256"], sha256(&d.join(file)).as_str());
    }
    ok(&run(&[
        "field",
        "worlds/flat.toml",
        "--field",
        "corrected",
        "--k",
        "10",
        "--res",
        "64",
        "--backend",
        "cpu",
        "--out",
        &p(d, "f.png"),
    ]));
    let f = png_record(&d.join("f.png"));
    assert_eq!((f["output"].as_str(), f["k"].as_f64()), (Some("field picture"), Some(10.0)));
    assert_eq!(f["grid"]["resolution"], serde_json::json!([64, 64]));
}

/// A journal as an interrupted `sweep --seed 2 --out q.csv` leaves it, in `d`.
fn interrupted_sweep(d: &Path) -> Vec<u8> {
    ok(&run(&sweep_args(&["--seed", "2", "--out", &p(d, "done.csv")])));
    let full = std::fs::read_to_string(d.join("done.csv")).unwrap();
    let keep: Vec<&str> = full.lines().take(6).collect();
    std::fs::write(d.join("q.csv.partial"), keep.join("\n") + "\n").unwrap();
    journal_manifest(&p(d, "done.csv"), &p(d, "q.csv.partial"));
    std::fs::read(d.join("q.csv.partial")).unwrap()
}

#[test]
fn resume_refuses_rows_made_with_other_parameters() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let journal = interrupted_sweep(d);
    let out = p(d, "q.csv");
    let gpu = run(&["devices"]).status.success()
        && String::from_utf8_lossy(&run(&["devices"]).stdout).contains("Vulkan");
    let mut cases: Vec<(Vec<&str>, &str)> = vec![
        (vec![], "seed 2 against 1"),
        (vec!["--seed", "2", "--max-steps", "2000"], "max-steps 3000 against 2000"),
        (vec!["--seed", "2", "--no-stall"], "stall detection on against off"),
        (vec!["--seed", "2", "--eps", "0.001"], "eps"),
        (vec!["--seed", "2", "--tol", "0.02"], "tol eta against 0.02"),
        (vec!["--seed", "2", "--shard", "0/2"], "shard none against 0/2"),
        (vec!["--seed", "2", "--k", "20,40"], "k 20.0 against 20.0,40.0"),
        (vec!["--seed", "2", "--eta", "0.02"], "eta"),
    ];
    if gpu {
        cases.push((vec!["--seed", "2", "--backend", "gpu"], "backend 'cpu' against 'gpu"));
    }
    for (extra, mention) in cases {
        let mut extra = extra;
        extra.extend(["--resume", "--out", &out]);
        let o = run(&sweep_args(&extra));
        assert_refused(&o, &["--resume", "q.csv.partial", mention]);
        assert_eq!(std::fs::read(d.join("q.csv.partial")).unwrap(), journal, "{extra:?}");
        assert!(!d.join("q.csv").exists());
    }
    // A journal without its manifest cannot be checked, so it is not kept.
    std::fs::rename(d.join("q.csv.partial.json"), d.join("saved.json")).unwrap();
    assert_refused(&run(&sweep_args(&["--seed", "2", "--resume", "--out", &out])), &["no manifest"]);
    std::fs::rename(d.join("saved.json"), d.join("q.csv.partial.json")).unwrap();
    // The same sweep resumes, and gives what one uninterrupted run gives.
    ok(&run(&sweep_args(&["--seed", "2", "--resume", "--out", &out])));
    assert_eq!(std::fs::read(d.join("q.csv")).unwrap(), std::fs::read(d.join("done.csv")).unwrap());
    // A finished file changed after it was written is not resumed from either.
    let text = std::fs::read_to_string(d.join("q.csv")).unwrap();
    std::fs::write(d.join("q.csv"), text.replacen(",converged,", ",boundary,", 1)).unwrap();
    assert_refused(&run(&sweep_args(&["--seed", "2", "--resume", "--out", &out])), &["q.csv", "SHA-256"]);
}

#[test]
fn merge_refuses_anything_but_a_complete_consistent_set() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let part = |name: &str, extra: &[&str]| {
        let mut e = extra.to_vec();
        let out = p(d, name);
        e.extend(["--out", &out]);
        ok(&run(&sweep_args(&e)));
        out
    };
    let full = part("full.csv", &[]);
    let parts: Vec<String> =
        (0..3).map(|i| part(&format!("p{i}.csv"), &["--shard", &format!("{i}/3")])).collect();
    let other = |name: &str, extra: &[&str]| {
        let mut e = extra.to_vec();
        e.extend(["--shard", "1/3"]);
        part(name, &e)
    };
    let seed = other("seed.csv", &["--seed", "2"]);
    let ks = other("ks.csv", &["--k", "20,40"]);
    let fields = other("fields.csv", &["--fields", "navigation"]);
    let trials = other("trials.csv", &["--trials", "5"]);
    let steps = other("steps.csv", &["--max-steps", "2000"]);
    let four = part("four.csv", &["--shard", "1/4"]);
    // Files cut mid-row, at a line end, and emptied, each beside its manifest.
    let text = std::fs::read_to_string(&parts[1]).unwrap();
    let cut = |name: &str, bytes: &str| {
        std::fs::write(d.join(name), bytes).unwrap();
        std::fs::copy(format!("{}.json", parts[1]), d.join(format!("{name}.json"))).unwrap();
        p(d, name)
    };
    let line_end = text[..text.len() - 1].rfind('\n').unwrap() + 1;
    let mid_row = cut("mid.csv", &text[..text.len() - 20]);
    let at_end = cut("end.csv", &text[..line_end]);
    let empty = cut("empty.csv", "");
    let [p0, p1, p2] = [&parts[0], &parts[1], &parts[2]];
    let cases: Vec<(Vec<&String>, Vec<&str>)> = vec![
        (vec![p0, p1], vec!["shard 2/3", "missing"]),
        (vec![p0, &seed, p2], vec!["seed.csv", "seed 2 against 1"]),
        (vec![p0, &ks, p2], vec!["ks.csv", "k 20.0,40.0 against 20.0"]),
        (vec![p0, &fields, p2], vec!["fields.csv", "fields navigation against navigation,corrected"]),
        (vec![p0, &trials, p2], vec!["trials.csv", "trials 5 against 4"]),
        (vec![p0, &steps, p2], vec!["steps.csv", "max-steps 2000 against 3000"]),
        (vec![p0, &four, p2], vec!["four.csv", "shard count 4 against 3"]),
        (vec![p0, &mid_row, p2], vec!["mid.csv", "SHA-256"]),
        (vec![p0, &at_end, p2], vec!["end.csv", "SHA-256"]),
        (vec![p0, &empty, p2], vec!["empty.csv", "SHA-256"]),
        (vec![p0, p1, p1, p2], vec!["both shard 1/3"]),
        (vec![&full, p0], vec!["full.csv", "whole sweep"]),
    ];
    let merged = p(d, "merged.csv");
    for (inputs, mentions) in cases {
        let mut args = vec!["merge"];
        args.extend(inputs.iter().map(|s| s.as_str()));
        args.extend(["--out", &merged]);
        assert_refused(&run(&args), &mentions);
        assert!(!Path::new(&merged).exists() && temporaries(d).is_empty());
    }
    // A journal is not a finished shard.
    std::fs::copy(p1, d.join("j.csv")).unwrap();
    journal_manifest(p1, &p(d, "j.csv"));
    assert_refused(&run(&["merge", p0, &p(d, "j.csv"), p2, "--out", &merged]), &["journal"]);
    // The complete set, in any order, merges into the unsharded file byte for byte, and its
    // plot draws every cell.
    let plot = p(d, "m.svg");
    ok(&run(&["merge", p2, p0, p1, "--out", &merged, "--plot", &plot]));
    assert_eq!(std::fs::read(&merged).unwrap(), std::fs::read(&full).unwrap());
    let svg = std::fs::read_to_string(&plot).unwrap();
    // One marker per cell: 2 fields x 2 m x 1 k.
    assert!(svg.matches("<circle").count() >= 4, "{}", svg.matches("<circle").count());
    let m = json(Path::new(&format!("{merged}.json")));
    assert_eq!(m["shard"], serde_json::Value::Null);
    assert_eq!(m["merged_from"].as_array().unwrap().len(), 3);
}

#[test]
fn outputs_never_replace_inputs_or_each_other() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::copy("worlds/flat.toml", d.join("w.toml")).unwrap();
    std::fs::write(d.join("s.csv"), "x,y\n0,-15\n").unwrap();
    std::os::unix::fs::symlink(d.join("w.toml"), d.join("link.png")).unwrap();
    std::fs::hard_link(d.join("w.toml"), d.join("hard.png")).unwrap();
    let w = p(d, "w.toml");
    let world_bytes = std::fs::read(&w).unwrap();
    let basin = |extra: &[&str]| {
        let mut a = vec!["basin", &w, "--field", "navigation", "--k", "10", "--res", "8", "--backend", "cpu"];
        a.extend(extra);
        run(&a)
    };
    let sim = |extra: &[&str]| {
        let mut a = vec!["simulate", &w, "--field", "navigation", "--k", "10", "--backend", "cpu"];
        a.extend(extra);
        run(&a)
    };
    let (b, lbl, man) = (p(d, "b.png"), p(d, "arr.labels.npy"), p(d, "arr.manifest.json"));
    let (s, r, rj) = (p(d, "s.csv"), p(d, "r.csv"), p(d, "r.csv.json"));
    let (link, hard) = (p(d, "link.png"), p(d, "hard.png"));
    let prefix = p(d, "arr");
    let cases: Vec<(Output, Vec<&str>)> = vec![
        (basin(&["--out", &b, "--json", &w]), vec!["--json", "the world file"]),
        (basin(&["--out", &link]), vec!["link.png", "the world file"]),
        (basin(&["--out", &hard]), vec!["hard.png", "the world file"]),
        (basin(&["--out", &b, "--json", &b]), vec!["--json", "same file"]),
        (basin(&["--out", &b, "--json", &lbl, "--npy", &prefix]), vec!["--npy", "same file"]),
        (basin(&["--out", &b, "--json", &man, "--npy", &prefix]), vec!["same file"]),
        (sim(&["--starts", &s, "--out", &s]), vec!["the starts file"]),
        (sim(&["--starts", &s, "--out", &r, "--trajectory", &rj]), vec!["same file"]),
        (sim(&["--starts", &s, "--out", &w]), vec!["--out", "the world file"]),
        (sim(&["--starts", &s, "--out", &r, "--trajectory", &w]), vec!["--trajectory", "the world file"]),
        (
            run(&sweep_args(&["--out", &p(d, "q.csv"), "--summary", &p(d, "q.csv.partial")])),
            vec!["same file"],
        ),
        (run(&sweep_args(&["--out", &p(d, "q.csv"), "--summary", &p(d, "q.csv.json")])), vec!["same file"]),
        (run(&sweep_args(&["--out", &p(d, "q.png"), "--plot", &p(d, "q.png")])), vec!["same file"]),
        (run(&sweep_args(&["--out", &p(d, "q.csv"), "--plot", &p(d, "q.csv")])), vec!["--plot", ".png"]),
    ];
    for (o, mentions) in cases {
        assert_refused(&o, &mentions);
        assert_eq!(std::fs::read(&w).unwrap(), world_bytes);
        assert_eq!(std::fs::read_to_string(&s).unwrap(), "x,y\n0,-15\n");
        for f in ["b.png", "r.csv", "q.csv", "q.png", "q.svg", "arr.labels.npy"] {
            assert!(!d.join(f).exists(), "{f} written");
        }
        assert!(temporaries(d).is_empty());
    }
    // merge's inputs are inputs too.
    for i in 0..2 {
        ok(&run(&sweep_args(&["--shard", &format!("{i}/2"), "--out", &p(d, &format!("p{i}.csv"))])));
    }
    let before = std::fs::read(d.join("p0.csv")).unwrap();
    assert_refused(&run(&["merge", &p(d, "p0.csv"), &p(d, "p1.csv"), "--out", &p(d, "p0.csv")]), &["p0.csv"]);
    assert_eq!(std::fs::read(d.join("p0.csv")).unwrap(), before);
}

fn is_char_device(path: &str) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::metadata(path).unwrap().file_type().is_char_device()
}

#[test]
fn a_failed_write_leaves_no_output() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // /dev/full fails every write: the picture staged before it is not put in place.
    let o = basin(&["--res", "16", "--out", &p(d, "b.png"), "--json", "/dev/full"]);
    assert!(!o.status.success() && stderr(&o).contains("/dev/full"), "{}", stderr(&o));
    assert!(is_char_device("/dev/full"));
    assert!(!d.join("b.png").exists() && temporaries(d).is_empty());
    // A file-size limit stands in for a full disk: the arrays do not fit, so nothing is written.
    let script = format!(
        "ulimit -f 40; trap '' XFSZ; exec {} {} --res 96 --out {} --npy {} --quiet",
        crate::common::navfield_bin().display(),
        FLAT_BASIN.join(" "),
        p(d, "b.png"),
        p(d, "arr")
    );
    let o = Command::new("sh").arg("-c").arg(&script).output().unwrap();
    assert!(!o.status.success(), "{}", stderr(&o));
    let left: Vec<_> = std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name()).collect();
    assert!(left.is_empty(), "{left:?}");
    // A sweep whose summary cannot be written leaves no trials file, but keeps its journal,
    // so that --resume finishes it without running the trials again.
    let out = p(d, "q.csv");
    let o = run(&sweep_args(&["--out", &out, "--summary", "/dev/full"]));
    assert!(!o.status.success());
    assert!(!d.join("q.csv").exists() && !d.join("q.csv.json").exists());
    assert!(d.join("q.csv.partial").exists() && d.join("q.csv.partial.json").exists());
    ok(&run(&sweep_args(&["--out", &out, "--resume"])));
    ok(&run(&sweep_args(&["--out", &p(d, "fresh.csv")])));
    assert_eq!(std::fs::read(&out).unwrap(), std::fs::read(d.join("fresh.csv")).unwrap());
    assert!(!d.join("q.csv.partial").exists() && temporaries(d).is_empty());
}

fn mkfifo(path: &Path) {
    let c = std::ffi::CString::new(path.to_str().unwrap()).unwrap();
    // SAFETY: a valid C string and mode.
    assert_eq!(unsafe { libc::mkfifo(c.as_ptr(), 0o644) }, 0);
}

fn is_fifo(path: &Path) -> bool {
    use std::os::unix::fs::FileTypeExt;
    std::fs::metadata(path).unwrap().file_type().is_fifo()
}

#[test]
fn special_files_are_written_into_not_replaced() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let fifo = d.join("pipe");
    mkfifo(&fifo);
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || std::fs::read(fifo).unwrap())
    };
    ok(&basin(&["--res", "16", "--out", fifo.to_str().unwrap(), "--json", "/dev/null"]));
    let bytes = reader.join().unwrap();
    assert!(bytes.starts_with(b"\x89PNG"), "{} bytes", bytes.len());
    assert!(is_fifo(&fifo) && is_char_device("/dev/null"));
    // A sweep into /dev/null has no journal or manifest to put beside it.
    ok(&run(&sweep_args(&["--out", "/dev/null", "--summary", "/dev/null"])));
    assert!(is_char_device("/dev/null") && !Path::new("/dev/null.partial").exists());
    assert_refused(&run(&sweep_args(&["--out", "/dev/null", "--resume"])), &["--resume", "regular file"]);
}

/// Waits until navfield has staged an output in `dir` (it then waits on the FIFO). A child
/// that never gets there is killed, not left behind.
fn wait_for_temporary(dir: &Path, child: &mut std::process::Child) {
    let started = std::time::Instant::now();
    while temporaries(dir).is_empty() {
        let ended = child.try_wait().unwrap().is_some();
        if ended || started.elapsed().as_secs() > 60 {
            let _ = child.kill();
            panic!("navfield {} before staging its outputs", if ended { "ended" } else { "hung" });
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

#[test]
fn an_interrupted_run_leaves_no_temporary_files() {
    for (signal, code) in [(libc::SIGTERM, 143), (libc::SIGINT, 130)] {
        let dir = tempfile::tempdir().unwrap();
        let d = dir.path();
        // Committing into a FIFO nobody reads waits: the picture's staged file exists then.
        let fifo = d.join("pipe");
        mkfifo(&fifo);
        let mut args = FLAT_BASIN.to_vec();
        let (out, json) = (p(d, "b.png"), fifo.to_str().unwrap().to_string());
        args.extend(["--res", "16", "--quiet", "--out", &out, "--json", &json]);
        let mut child = command(&args).env("TMPDIR", d).stderr(Stdio::piped()).spawn().unwrap();
        wait_for_temporary(d, &mut child);
        // SAFETY: signalling our own child.
        unsafe { libc::kill(child.id() as i32, signal) };
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(code), "signal {signal}");
        assert!(temporaries(d).is_empty(), "{:?}", temporaries(d));
        assert!(!d.join("b.png").exists() && is_fifo(&fifo));
    }
}

#[test]
fn a_closed_stdout_ends_quietly() {
    use std::os::unix::process::ExitStatusExt;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let out = p(d, "q.csv");
    for args in [sweep_args(&["--out", &out]), vec!["check", "worlds/eight.toml"]] {
        let mut child = command(&args).stdout(Stdio::piped()).stderr(Stdio::piped()).spawn().unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = stderr(&o);
        assert!(!err.contains("panicked") && err.is_empty(), "{args:?}: {err}");
        assert!(o.status.success() || o.status.signal() == Some(libc::SIGPIPE), "{:?}", o.status);
    }
    // The sweep's files were in place before it printed.
    assert!(d.join("q.csv").exists() && d.join("q.csv.json").exists());
}

#[test]
fn usage_errors_are_whole() {
    let w = "worlds/flat.toml";
    assert_refused(&run(&["basin", w, "--k", "10"]), &["required", "--out"]);
    assert_refused(&run(&["basin", "--out", "x.png"]), &["required", "<WORLD>"]);
    assert_refused(
        &run(&["basin", w, "--feild", "navigation", "--out", "x.png"]),
        &["--feild", "similar", "--field"],
    );
    assert_refused(
        &run(&["basin", w, "--field", "nav", "--out", "x.png"]),
        &["possible values: navigation, corrected"],
    );
    assert_refused(
        &run(&["basin", w, "--backend", "fast", "--out", "x.png"]),
        &["possible values: auto, cpu, gpu"],
    );
    assert_refused(
        &run(&["basin", w, "--outer-barrier", "yes", "--out", "x.png"]),
        &["possible values: on, off"],
    );
    assert_refused(&run(&["sweep", "--plot-against", "q", "--out", "x.csv"]), &["possible values: m, k"]);
    assert_refused(&run(&["simulat", w]), &["simulat", "similar", "simulate"]);
    assert!(!Path::new("x.png").exists() && !Path::new("x.csv").exists());
}

#[test]
fn input_errors_come_before_any_note() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // `auto` notes that it runs on the CPU (no hardware GPU here), but only once the input
    // has been checked: a refused input gets its error alone.
    let o = run(&["sweep", "--m", "300", "--trials", "1", "--out", &p(d, "x.csv")]);
    assert_refused(&o, &["do not fit"]);
    interrupted_sweep(d);
    let mut args = sweep_args(&["--resume", "--out"]);
    let out = p(d, "q.csv");
    args.push(&out);
    let backend = args.iter().position(|a| *a == "--backend").unwrap();
    args.drain(backend..backend + 2);
    assert_refused(&run(&args), &["--resume", "seed"]);
}

#[test]
fn pictures_are_written_in_the_format_their_extension_names() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    for (name, signature) in [("b.png", &b"\x89PNG"[..]), ("b.svg", b"<svg"), ("b.pdf", b"%PDF-")] {
        ok(&basin(&["--res", "12", "--out", &p(d, name)]));
        let bytes = std::fs::read(d.join(name)).unwrap();
        assert!(bytes.starts_with(signature), "{name}");
        if name != "b.png" {
            // The record travels in every format.
            assert!(String::from_utf8_lossy(&bytes).contains("basin picture"), "{name}");
        }
    }
    let field = |out: &str| {
        run(&[
            "field",
            "worlds/flat.toml",
            "--field",
            "corrected",
            "--k",
            "10",
            "--res",
            "12",
            "--backend",
            "cpu",
            "--out",
            out,
        ])
    };
    ok(&field(&p(d, "f.pdf")));
    assert!(std::fs::read(d.join("f.pdf")).unwrap().starts_with(b"%PDF-"));
    for bad in ["f.jpg", "f", "f.png.txt"] {
        assert_refused(&field(&p(d, bad)), &["--out", ".png, .svg or .pdf"]);
        assert_refused(&basin(&["--res", "12", "--out", &p(d, bad)]), &["--out", ".png, .svg or .pdf"]);
        assert!(!d.join(bad).exists());
    }
}
