//! Manifests that cannot lie (issue 25, items 10 and 11): every fact a tile's manifest, a
//! `.npy` header or a sweep's journal states is checked against the data, and a file that
//! does not parse is one `error:` line. Also two small contracts of the command line: outputs
//! through symbolic links, and bare `navfield`.

use std::path::Path;
use std::process::{Command, Output};

use navfield::output::file_sha256;
use navfield::sweep::files::{Ending, read_trials};
use navfield::sweep::journal::Journal;
use navfield::sweep::manifest::SweepManifest;
use navfield::sweep::trials::{Row, TrialRow};

fn navfield(args: &[&str]) -> Output {
    Command::new(crate::common::navfield_bin()).args(args).output().expect("run navfield")
}

fn ok(o: Output) -> Output {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    o
}

/// A refused run: status 2, one `error:` line naming `mention`.
fn assert_refused(o: &Output, mention: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.lines().count(), 1, "stderr: {err}");
    assert!(err.starts_with("error: ") && err.contains(mention), "expected '{mention}' in: {err}");
}

fn json(path: &str) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn write_json(path: &str, v: &serde_json::Value) {
    std::fs::write(path, serde_json::to_string_pretty(v).unwrap()).unwrap();
}

const TILE_FILES: [&str; 5] = ["labels.npy", "steps.npy", "obstacle.npy", "final.npy", "manifest.json"];

/// Copies the tile `from` to the prefix `to`.
fn copy_tile(from: &str, to: &str) {
    for f in TILE_FILES {
        std::fs::copy(format!("{from}.{f}"), format!("{to}.{f}")).unwrap();
    }
}

/// Records the SHA-256 of `prefix`'s array `name` in its manifest, as a forger would.
fn reseal(prefix: &str, name: &str) {
    let manifest = format!("{prefix}.manifest.json");
    let mut m = json(&manifest);
    m["arrays"][name]["sha256"] = file_sha256(Path::new(&format!("{prefix}.{name}.npy"))).unwrap().into();
    write_json(&manifest, &m);
}

/// A `.npy` file's header text and the offset of its data.
fn npy_header(bytes: &[u8]) -> (String, usize) {
    assert_eq!(&bytes[..6], b"\x93NUMPY");
    let (len, start) = match bytes[6] {
        1 => (u16::from_le_bytes([bytes[8], bytes[9]]) as usize, 10),
        _ => (u32::from_le_bytes(bytes[8..12].try_into().unwrap()) as usize, 12),
    };
    (String::from_utf8(bytes[start..start + len].to_vec()).unwrap(), start + len)
}

/// A version 1.0 `.npy` file with the header `dict` (padded as numpy pads it) and `data`.
fn npy_bytes(dict: &str, data: &[u8]) -> Vec<u8> {
    let mut header = dict.to_string();
    while !(10 + header.len() + 1).is_multiple_of(64) {
        header.push(' ');
    }
    header.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend((header.len() as u16).to_le_bytes());
    out.extend(header.as_bytes());
    out.extend(data);
    out
}

/// Merges the tiles `prefixes` into `out` (arrays, picture), returning the run.
fn merge(prefixes: &[String], out: &str) -> Output {
    let mut args = vec!["merge-basin".to_string()];
    args.extend(prefixes.iter().cloned());
    args.extend(["--npy".into(), out.into(), "--out".into(), format!("{out}.png")]);
    navfield(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

/// Maps with bands of equal height (so that swapped manifests still state the arrays'
/// shapes): the eight-obstacle world, the flat world, and a box of the flat world's free
/// space above its obstacle, where every pixel converges and no band has an invalid start.
const MAPS: [&[&str]; 3] = [
    &["worlds/eight.toml", "--field", "navigation", "--k", "15", "--res", "40x36"],
    &["worlds/flat.toml", "--field", "corrected", "--k", "10", "--res", "40x36"],
    &["worlds/flat.toml", "--field", "corrected", "--k", "10", "--res", "24x24", "--box=-6,6,2,14"],
];

/// Writes the 4 tiles of `map` under `dir/name-tI`, returning their prefixes.
fn tiles(dir: &Path, name: &str, map: &[&str]) -> Vec<String> {
    (0..4)
        .map(|i| {
            let prefix = dir.join(format!("{name}-t{i}")).to_str().unwrap().to_string();
            let tile = format!("{i}/4");
            let mut args = vec!["basin"];
            args.extend(map);
            args.extend(["--backend", "cpu", "--quiet", "--tile", &tile, "--npy", &prefix]);
            ok(navfield(&args));
            prefix
        })
        .collect()
}

#[test]
fn tiles_whose_manifests_trade_their_place_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    for (n, map) in MAPS.iter().enumerate() {
        let set = tiles(dir.path(), &format!("map{n}"), map);
        ok(merge(&set, dir.path().join(format!("whole{n}")).to_str().unwrap()));
        for i in 0..4 {
            for j in i + 1..4 {
                // Tiles i and j trade index and rows; arrays, shapes and SHA-256s stay true.
                let swapped: Vec<String> = (0..4)
                    .map(|t| {
                        let to = dir.path().join(format!("s{n}-{i}{j}-t{t}")).to_str().unwrap().to_string();
                        copy_tile(&set[t], &to);
                        to
                    })
                    .collect();
                let (a, b) =
                    (format!("{}.manifest.json", swapped[i]), format!("{}.manifest.json", swapped[j]));
                let (mut ma, mut mb) = (json(&a), json(&b));
                std::mem::swap(&mut ma["tile"], &mut mb["tile"]);
                write_json(&a, &ma);
                write_json(&b, &mb);
                let out = dir.path().join(format!("m{n}-{i}{j}")).to_str().unwrap().to_string();
                let o = merge(&swapped, &out);
                assert_refused(&o, "not a pixel of rows");
                assert!(!Path::new(&format!("{out}.labels.npy")).exists());
            }
        }
    }
}

#[test]
fn tile_manifests_and_arrays_that_disagree_with_the_data_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let set = tiles(dir.path(), "t", MAPS[0]);
    let whole = dir.path().join("whole").to_str().unwrap().to_string();
    ok(merge(&set, &whole));
    let bad = dir.path().join("bad").to_str().unwrap().to_string();
    let with_bad = || vec![set[0].clone(), bad.clone(), set[2].clone(), set[3].clone()];
    let manifest = format!("{bad}.manifest.json");
    let out = dir.path().join("m").to_str().unwrap().to_string();
    type Edit<'a> = (&'a str, Box<dyn Fn(&mut serde_json::Value)>, &'a str);
    let edits: Vec<Edit> = vec![
        ("int8 labels", Box::new(|m| m["arrays"]["labels"]["dtype"] = "int8".into()), "dtype int8"),
        (
            "float64 end points",
            Box::new(|m| m["arrays"]["final"]["dtype"] = "float64".into()),
            "dtype float64",
        ),
        (
            "a shape",
            Box::new(|m| m["arrays"]["steps"]["shape"] = serde_json::json!([8, 40])),
            "shape [8, 40]",
        ),
        ("rows", Box::new(|m| m["tile"]["rows"] = serde_json::json!([8, 17])), "which holds rows 9..18"),
        ("agent steps", Box::new(|m| m["agent_steps"] = 12.into()), "agent steps"),
        ("time", Box::new(|m| m["wall_seconds"] = (-1.0).into()), "wall_seconds"),
    ];
    for (what, edit, mention) in edits {
        copy_tile(&set[1], &bad);
        let mut m = json(&manifest);
        edit(&mut m);
        write_json(&manifest, &m);
        let o = merge(&with_bad(), &out);
        assert!(o.status.code() == Some(2), "{what}: accepted");
        assert_refused(&o, mention);
    }
    // Arrays changed with their SHA-256s recomputed: each a fact the data itself refutes.
    let labels = std::fs::read(format!("{}.labels.npy", set[1])).unwrap();
    let (_, data) = npy_header(&labels);
    let code = |label: u8| labels[data..].iter().position(|&l| l == label).unwrap();
    let edits: [(usize, u8, &str); 3] = [
        (code(0), 99, "label 99 is no outcome's code"),
        // A converged pixel called invalid-start; an invalid start called converged.
        (code(0), 5, "invalid-start"),
        (code(5), 0, "converged, yet its centre is outside the free space"),
    ];
    for (at, label, mention) in edits {
        copy_tile(&set[1], &bad);
        let mut bytes = labels.clone();
        bytes[data + at] = label;
        std::fs::write(format!("{bad}.labels.npy"), bytes).unwrap();
        reseal(&bad, "labels");
        assert_refused(&merge(&with_bad(), &out), mention);
    }
    // A garbage header, resealed: one line.
    copy_tile(&set[1], &bad);
    let mut bytes = labels.clone();
    bytes[10..30].copy_from_slice(b"{'descr': <<<< ]]]\n ");
    std::fs::write(format!("{bad}.labels.npy"), bytes).unwrap();
    reseal(&bad, "labels");
    assert_refused(&merge(&with_bad(), &out), "not a .npy file");
    assert!(!Path::new(&format!("{out}.labels.npy")).exists());
}

/// `values` (C order, `shape`) rewritten in Fortran order with its header saying so.
fn fortran(bytes: &[u8], shape: &[usize], size: usize) -> Vec<u8> {
    let (header, data) = npy_header(bytes);
    let values = &bytes[data..];
    let n: usize = shape.iter().product();
    let mut out = vec![0u8; n * size];
    for i in 0..n {
        // C index i -> coordinates -> Fortran index.
        let (mut rest, mut coords) = (i, vec![0; shape.len()]);
        for a in (0..shape.len()).rev() {
            coords[a] = rest % shape[a];
            rest /= shape[a];
        }
        let (mut j, mut stride) = (0, 1);
        for a in 0..shape.len() {
            j += coords[a] * stride;
            stride *= shape[a];
        }
        out[j * size..(j + 1) * size].copy_from_slice(&values[i * size..(i + 1) * size]);
    }
    let header = header.trim_end().replace("'fortran_order': False", "'fortran_order': True");
    npy_bytes(&header, &out)
}

#[test]
fn fortran_order_arrays_are_read_in_their_order() {
    let dir = tempfile::tempdir().unwrap();
    let set = tiles(dir.path(), "t", MAPS[0]);
    let whole = dir.path().join("whole").to_str().unwrap().to_string();
    ok(merge(&set, &whole));
    // Every array of tile 1 (9 rows x 40, the end points 9 x 40 x 2) stored column-major.
    let bad = dir.path().join("f").to_str().unwrap().to_string();
    copy_tile(&set[1], &bad);
    for (name, shape, size) in [
        ("labels", vec![9, 40], 1),
        ("steps", vec![9, 40], 4),
        ("obstacle", vec![9, 40], 4),
        ("final", vec![9, 40, 2], 4),
    ] {
        let path = format!("{bad}.{name}.npy");
        let f = fortran(&std::fs::read(&path).unwrap(), &shape, size);
        assert!(npy_header(&f).0.contains("'fortran_order': True"));
        std::fs::write(&path, f).unwrap();
        reseal(&bad, name);
    }
    let out = dir.path().join("m").to_str().unwrap().to_string();
    ok(merge(&[set[0].clone(), bad, set[2].clone(), set[3].clone()], &out));
    for a in ["labels", "steps", "final", "attractor"] {
        let (want, got) = (format!("{whole}.{a}.npy"), format!("{out}.{a}.npy"));
        assert!(std::fs::read(want).unwrap() == std::fs::read(got).unwrap(), "{a} differs");
    }
}

#[test]
fn npy_files_with_garbage_headers_are_one_error_line() {
    let dir = tempfile::tempdir().unwrap();
    let values: Vec<u8> = [0.0f64, -15.0].iter().flat_map(|v| v.to_le_bytes()).collect();
    let good = npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (1, 2), }", &values);
    let mut cut_len = good.clone();
    cut_len.truncate(9);
    let mut long_len = good.clone();
    long_len[8..10].copy_from_slice(&60000u16.to_le_bytes());
    let cases: Vec<(&str, Vec<u8>)> = vec![
        ("garbage dict", npy_bytes("{'descr': <<<< ]]] 'shape': ((((", &values)),
        ("not a dict", npy_bytes("[1, 2, 3]", &values)),
        ("no shape", npy_bytes("{'descr': '<f8', 'fortran_order': False, }", &values)),
        ("bad dtype", npy_bytes("{'descr': 'zz9', 'fortran_order': False, 'shape': (1, 2), }", &values)),
        (
            "negative shape",
            npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (-1, 2), }", &values),
        ),
        (
            "huge shape",
            npy_bytes(
                "{'descr': '<f8', 'fortran_order': False, 'shape': (4294967296, 4294967296, 4294967296), }",
                &values,
            ),
        ),
        (
            "lying shape",
            npy_bytes("{'descr': '<f8', 'fortran_order': False, 'shape': (1000000000, 2), }", &values),
        ),
        ("fortran not a bool", npy_bytes("{'descr': '<f8', 'fortran_order': 7, 'shape': (1, 2), }", &values)),
        ("control characters", npy_bytes("{'descr': '\x1b[31m\r\n\x07', }", &values)),
        ("no magic", b"not numpy at all".to_vec()),
        ("cut in the length", cut_len),
        ("length past the end", long_len),
        ("bad version", [&b"\x93NUMPY\x09\x00"[..], &good[8..]].concat()),
        ("not UTF-8", npy_bytes("{'descr': '\u{fffd}'", &[0xff, 0xfe])),
        // The header parser's grammar backtracks without bound on nested brackets: 18 levels
        // took minutes before the header was checked first.
        ("nested brackets", npy_bytes(&format!("{{'descr': {}", "[{(".repeat(6)), &values)),
        ("nested dicts", npy_bytes(&"{'a':".repeat(40), &values)),
    ];
    let points = dir.path().join("p.npy");
    let out = dir.path().join("v.csv");
    std::fs::write(&points, &good).unwrap();
    // Each within seconds, or the run is stopped and the case fails.
    let eval = || {
        within(&[
            "eval",
            "worlds/flat.toml",
            "--field",
            "navigation",
            "--k",
            "10",
            "--points",
            points.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    ok(eval());
    std::fs::remove_file(&out).unwrap();
    for (what, bytes) in cases {
        std::fs::write(&points, bytes).unwrap();
        let o = eval();
        assert!(o.status.code() == Some(2), "{what}: {}", String::from_utf8_lossy(&o.stderr));
        assert_refused(&o, "p.npy");
        assert!(!out.exists(), "{what}: output written");
    }
}

/// Runs navfield with `args`, stopping it (and failing) after 20 s.
fn within(args: &[&str]) -> Output {
    let mut child = Command::new(crate::common::navfield_bin())
        .args(args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("run navfield");
    let started = std::time::Instant::now();
    while child.try_wait().unwrap().is_none() {
        if started.elapsed() > std::time::Duration::from_secs(20) {
            child.kill().unwrap();
            panic!("navfield {args:?} still running after 20 s");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    child.wait_with_output().unwrap()
}

/// A sweep small enough that a resume's rerun sample covers every row it keeps.
const SWEEP: [&str; 14] = [
    "sweep",
    "--m",
    "2",
    "--trials",
    "3",
    "--k",
    "20",
    "--fields",
    "navigation,corrected",
    "--max-steps",
    "3000",
    "--quiet",
    "--backend",
    "cpu",
];

fn sweep(extra: &[&str]) -> Output {
    navfield(&[&SWEEP[..], extra].concat())
}

/// Writes the journal an interrupted run of the sweep that wrote `full` leaves at `out`, with
/// its first `keep` rows, through the sweep's own journal writer.
fn journal_of(full: &Path, out: &Path, keep: usize) -> Vec<String> {
    let manifest = SweepManifest::read_beside(full).unwrap();
    let rows: Vec<TrialRow> = read_trials(full, &manifest, Ending::Whole).unwrap();
    let journal = Journal::start(out, &manifest, &rows[..keep]).unwrap();
    // Interrupted: the journal stays.
    drop(journal);
    rows.iter().map(|r| r.line(false)).collect()
}

#[test]
fn resume_keeps_no_row_it_cannot_vouch_for() {
    let dir = tempfile::tempdir().unwrap();
    let p = |n: &str| dir.path().join(n);
    let s = |n: &str| p(n).to_str().unwrap().to_string();
    ok(sweep(&["--out", &s("full.csv")]));
    let full = std::fs::read_to_string(p("full.csv")).unwrap();
    // An honest journal resumes into the full output.
    let (out, journal, seal) = (p("out.csv"), p("out.csv.partial"), p("out.csv.partial.sha256"));
    let lines = journal_of(&p("full.csv"), &out, 4);
    assert!(seal.exists());
    ok(sweep(&["--out", &s("out.csv"), "--resume"]));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), full);
    assert!(!journal.exists() && !seal.exists());
    // One kept row edited: a row that did not leave the workspace made a boundary row
    // (which has no end, so that it still parses).
    let edited = (0..4).find(|&i| !lines[i].contains(",boundary,")).expect("a kept row not at the boundary");
    let planted = {
        let mut row = TrialRow::parse(&lines[edited], &[20.0], &[0.01]).unwrap();
        (row.outcome, row.end) = (navfield::Outcome::Boundary, None);
        row.line(false)
    };
    assert_ne!(planted, lines[edited]);
    let plant = || {
        let text = std::fs::read_to_string(&journal).unwrap().replacen(&lines[edited], &planted, 1);
        std::fs::write(&journal, text).unwrap();
    };
    std::fs::remove_file(&out).unwrap();
    journal_of(&p("full.csv"), &out, 4);
    plant();
    assert_refused(&sweep(&["--out", &s("out.csv"), "--resume"]), "is not the row the sweep wrote");
    assert!(!out.exists() && journal.exists());
    // The same edit with the seal recomputed, as someone who read this code would: the rerun
    // of the kept rows (here all of them) finds it.
    let manifest_text = std::fs::read(p("out.csv.partial.json")).unwrap();
    let mut digest = navfield::provenance::sha256_hex(&manifest_text);
    let mut resealed = String::new();
    for line in std::fs::read_to_string(&journal).unwrap().lines().skip(1) {
        digest = navfield::provenance::sha256_hex(format!("{digest}\n{line}").as_bytes());
        resealed.push_str(&digest);
        resealed.push('\n');
    }
    std::fs::write(&seal, resealed).unwrap();
    assert_refused(&sweep(&["--out", &s("out.csv"), "--resume"]), "is not what computing it again gives");
    // That journal is gone: it was sealed anew with the edited row before the rerun.
    assert!(!out.exists() && !journal.exists() && !seal.exists());
    // A journal made by hand (no seal): its rows are computed again, never carried.
    journal_of(&p("full.csv"), &out, 4);
    plant();
    std::fs::remove_file(&seal).unwrap();
    ok(sweep(&["--out", &s("out.csv"), "--resume"]));
    assert_eq!(std::fs::read_to_string(&out).unwrap(), full);
    // A finished output edited with its manifest's SHA-256 recomputed: the rerun finds it.
    let edited = full.replacen(&lines[edited], &planted, 1);
    std::fs::write(&out, &edited).unwrap();
    let mut m = json(&s("out.csv.json"));
    m["sha256"] = file_sha256(&out).unwrap().into();
    write_json(&s("out.csv.json"), &m);
    assert_refused(&sweep(&["--out", &s("out.csv"), "--resume"]), "is not what computing it again gives");
    assert_eq!(std::fs::read_to_string(&out).unwrap(), edited);
}

#[test]
fn outputs_through_links_are_written_where_the_link_leads_dangling_or_not() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    std::fs::create_dir(d.join("sub")).unwrap();
    let random =
        |out: &Path| navfield(&["random", "--m", "1", "--seed", "3", "--out", out.to_str().unwrap()]);
    ok(random(&d.join("plain.toml")));
    let want = std::fs::read_to_string(d.join("plain.toml")).unwrap();
    // Live: the file it names is replaced; dangling, relative, through two links: created.
    std::fs::write(d.join("sub/live.toml"), "old").unwrap();
    std::os::unix::fs::symlink(d.join("sub/live.toml"), d.join("live")).unwrap();
    std::os::unix::fs::symlink("sub/new.toml", d.join("dangling")).unwrap();
    std::os::unix::fs::symlink("dangling", d.join("twice")).unwrap();
    std::os::unix::fs::symlink("sub/third.toml", d.join("third")).unwrap();
    for (link, target) in [("live", "sub/live.toml"), ("dangling", "sub/new.toml"), ("twice", "sub/new.toml")]
    {
        let _ = std::fs::remove_file(d.join("sub/new.toml"));
        ok(random(&d.join(link)));
        assert!(std::fs::symlink_metadata(d.join(link)).unwrap().file_type().is_symlink(), "{link} replaced");
        // The first line is the command that wrote it.
        let written = std::fs::read_to_string(d.join(target)).unwrap();
        assert_eq!(written.split_once('\n').unwrap().1, want.split_once('\n').unwrap().1, "{link}");
    }
    // A link into a folder that does not exist, and a loop: refused, nothing written.
    std::os::unix::fs::symlink("nowhere/x.toml", d.join("lost")).unwrap();
    std::os::unix::fs::symlink("loop", d.join("loop")).unwrap();
    for link in ["lost", "loop"] {
        let o = random(&d.join(link));
        assert_refused(&o, link);
        assert!(std::fs::symlink_metadata(d.join(link)).unwrap().file_type().is_symlink());
    }
    assert!(!d.join("nowhere").exists());
}

#[test]
fn bare_navfield_prints_its_help_on_stdout_and_succeeds() {
    let o = navfield(&[]);
    assert_eq!(o.status.code(), Some(0), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(o.stderr.is_empty(), "{}", String::from_utf8_lossy(&o.stderr));
    let help = String::from_utf8_lossy(&o.stdout);
    assert!(help.contains("Usage: navfield") && help.contains("merge-basin"), "{help}");
    // The same text as --help.
    assert_eq!(help, String::from_utf8_lossy(&navfield(&["--help"]).stdout));
}

/// `fuzz/` is its own workspace, which `cargo test` never builds: its lock file went stale
/// once (and `cargo +nightly fuzz build --locked` failed). Resolving it `--locked` fails as
/// soon as the fuzz crate's dependencies move without its lock. Not `--offline`: a fresh
/// machine has not downloaded the fuzz crate's own dependencies (libfuzzer-sys).
#[test]
fn the_fuzz_crates_lock_file_is_current() {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let o = match Command::new(&cargo)
        .args(["metadata", "--locked", "--manifest-path", "fuzz/Cargo.toml", "--format-version", "1"])
        .output()
    {
        Ok(o) => o,
        Err(e) => {
            println!("note: cargo is not available ({e}): the fuzz lock file is not checked");
            return;
        }
    };
    assert!(o.status.success(), "fuzz/Cargo.lock is stale: {}", String::from_utf8_lossy(&o.stderr));
}
