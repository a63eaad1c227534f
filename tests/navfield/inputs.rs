//! Input files: the size limit, non-UTF-8 text, and the starts reader, through the library
//! and through the binary (one `error:` line, exit status 2).

use std::path::Path;
use std::process::Command;

use navfield::Error;
use navfield::input::{MAX_INPUT_BYTES, read_text, read_text_limited};
use navfield::starts::{parse_starts, read_starts};

fn input_message(r: Result<impl std::fmt::Debug, Error>) -> String {
    match r {
        Err(e @ Error::Run(navfield::engine::Error::Input(_))) => e.to_string(),
        other => panic!("expected an input error, got {other:?}"),
    }
}

#[test]
fn files_past_the_limit_are_refused_naming_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("big.toml");
    for (len, limit) in [(101, 100), (4097, 4096), (1 << 20, (1 << 20) - 1)] {
        std::fs::write(&path, vec![b'#'; len]).unwrap();
        let msg = input_message(read_text_limited(&path, limit));
        assert!(msg.starts_with(&path.display().to_string()) && msg.contains("larger than"), "{msg}");
        // At the limit exactly, the file is read whole.
        assert_eq!(read_text_limited(&path, len as u64).unwrap().len(), len);
    }
    assert_eq!(MAX_INPUT_BYTES, 256 << 20);
}

#[test]
fn endless_inputs_are_refused_at_the_limit() {
    for endless in ["/dev/zero", "/dev/urandom"] {
        let msg = input_message(read_text(Path::new(endless)));
        assert!(msg.contains(endless) && msg.contains("256 MiB"), "{msg}");
    }
    let msg = input_message(navfield::input::load_world(Path::new("/dev/zero")));
    assert!(msg.starts_with("/dev/zero: larger than 256 MiB"), "{msg}");
    let msg = input_message(read_starts(Path::new("/dev/zero"), 2));
    assert!(msg.starts_with("/dev/zero: larger than 256 MiB"), "{msg}");
}

#[test]
fn non_utf8_text_gets_a_clear_message() {
    let dir = tempfile::tempdir().unwrap();
    for (bytes, line) in [
        (&b"\xff\xfe[workspace]"[..], 1),
        (b"[workspace]\ncenter = [0.0, \xc3]\n", 2),
        (b"x,y\n1,2\n\x80,1\n", 3),
    ] {
        let path = dir.path().join("w.toml");
        std::fs::write(&path, bytes).unwrap();
        for msg in [
            input_message(read_text(&path)),
            input_message(navfield::input::load_world(&path)),
            input_message(read_starts(&path, 2)),
        ] {
            assert!(
                msg.contains("w.toml") && msg.contains("not UTF-8") && msg.contains(&format!("line {line}")),
                "{msg}"
            );
        }
    }
}

#[test]
fn the_starts_reader_parses_and_names_the_source() {
    assert_eq!(
        parse_starts("x,y\n0.3,-15\n -1 , 2 \n", "s.csv", 2).unwrap(),
        vec![vec![0.3, -15.0], vec![-1.0, 2.0]]
    );
    assert_eq!(parse_starts("x,y,z\n1,2,3\n", "s.csv", 3).unwrap(), vec![vec![1.0, 2.0, 3.0]]);
    let cases = [
        ("a,b\n1,2\n", 2, "header must be x,y"),
        ("x,y\n1,2\n", 3, "header must be x,y,z"),
        ("x,y\n1,2\n3,oops\n", 2, "line 3: not 2 finite numbers"),
        ("x,y\n1,2\n3,inf\n", 2, "line 3"),
        ("x,y\n1,nan\n", 2, "line 2"),
        ("x,y\n1,2,3\n", 2, "line 2"),
        ("x,y\n", 2, "no starts"),
        ("", 2, "header"),
    ];
    for (text, dim, mention) in cases {
        let msg = input_message(parse_starts(text, "starts.csv", dim));
        assert!(msg.starts_with("starts.csv: ") && msg.contains(mention), "{text:?}: {msg}");
    }
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("s.csv");
    std::fs::write(&path, "x,y\n4,5\n").unwrap();
    assert_eq!(read_starts(&path, 2).unwrap(), vec![vec![4.0, 5.0]]);
    let missing = dir.path().join("missing.csv");
    assert!(read_starts(&missing, 2).unwrap_err().to_string().contains("missing.csv"));
}

#[test]
fn the_binary_refuses_endless_and_binary_inputs_in_one_line() {
    let dir = tempfile::tempdir().unwrap();
    let binary = dir.path().join("binary.csv");
    std::fs::write(&binary, b"x,y\n\xff,1\n").unwrap();
    let runs: Vec<(Vec<&str>, &str)> = vec![
        (vec!["check", "/dev/zero"], "/dev/zero: larger than 256 MiB"),
        (
            vec!["simulate", "worlds/flat.toml", "--field", "corrected", "--k", "5", "--starts", "/dev/zero"],
            "/dev/zero: larger than 256 MiB",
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
                binary.to_str().unwrap(),
            ],
            "not UTF-8",
        ),
    ];
    for (args, mention) in runs {
        let o = Command::new(crate::common::navfield_bin()).args(&args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert_eq!(err.lines().count(), 1, "{args:?}: {err}");
        assert!(err.starts_with("error: ") && err.contains(mention), "{args:?}: {err}");
    }
}

/// Issue 25: the one parser of value lists and ranges, which sweep's and continue's flags use.
mod ranges {
    use navfield::continuation::parse_k_range;
    use navfield::numbers::{MAX_VALUES, parse_values};
    use navfield::sweep::plan;

    #[test]
    fn range_values_are_the_decimals_as_typed() {
        // Each value the f64 nearest its decimal, not lo + i * step rounded at every operation.
        assert_eq!(parse_values("0.1..0.3:0.1").unwrap(), vec![0.1, 0.2, 0.3]);
        assert_eq!(parse_values("0.7..1:0.1").unwrap(), vec![0.7, 0.8, 0.9, 1.0]);
        let v = parse_values("0..1:0.01").unwrap();
        assert_eq!(v.len(), 101);
        for (i, x) in v.iter().enumerate() {
            assert_eq!(*x, format!("{i}e-2").parse::<f64>().unwrap(), "{i}");
        }
        assert_eq!(parse_values("1e-3..3e-3:1e-3").unwrap(), vec![0.001, 0.002, 0.003]);
        assert_eq!(parse_values("-0.3..0.3:0.3").unwrap(), vec![-0.3, 0.0, 0.3]);
        assert_eq!(parse_values("2..2:5").unwrap(), vec![2.0]);
        assert_eq!(plan::parse_values("k", "0.1..0.3:0.1").unwrap(), vec![0.1, 0.2, 0.3]);
        assert_eq!(parse_k_range("1.1..1.3:0.1").unwrap(), vec![1.1, 1.2, 1.3]);
    }

    #[test]
    fn a_step_that_misses_the_end_is_refused_naming_step_and_span() {
        for (s, step, span) in [("1..2:5", "5", "1"), ("1..2:0.3", "0.3", "1"), ("0.5..3", "1", "2.5")] {
            let e = parse_values(s).unwrap_err();
            assert!(
                e.contains(&format!("a step of {step} ")) && e.contains(&format!("span is {span})")),
                "{e}"
            );
        }
        let e = parse_k_range("1..2:5").unwrap_err();
        assert!(e.contains("does not land on 2 from 1"), "{e}");
        let e = plan::parse_values("k", "10,1..2:5").unwrap_err().to_string();
        assert!(e.contains("--k '10,1..2:5': in 1..2:5: a step of 5"), "{e}");
    }

    #[test]
    fn a_step_too_small_is_refused_naming_the_limit() {
        for s in ["1..2:1e-100", "1..2:1e-320", "0..1e300:1", "1..100001:1"] {
            let e = parse_values(s).unwrap_err();
            assert!(e.contains(&format!("at most {MAX_VALUES}")), "{s}: {e}");
            let e = parse_k_range(&s.replacen("0..", "1..", 1)).unwrap_err();
            assert!(e.contains(&format!("at most {MAX_VALUES}")), "{s}: {e}");
        }
        assert_eq!(parse_values("0..99999:1").unwrap().len(), MAX_VALUES);
        // A step below the spacing of f64 there: the values would repeat.
        let e = parse_values("1e17..1.0000000000000001e17:1").unwrap_err();
        assert!(e.contains("spacing of f64"), "{e}");
    }
}

/// Issue 25: numbers for people, in the shortest form that reads back, with an exponent at
/// the extremes; user text with its control characters escaped.
mod display {
    use navfield::numbers::{fmt, fmt_sig};
    use navfield::text::printable;

    #[test]
    fn numbers_print_short_and_read_back() {
        for (x, s) in [
            (1e300, "1e300"),
            (-2.5e-300, "-2.5e-300"),
            (1e16, "1e16"),
            (9999999999999998.0, "9999999999999998"),
            (1e-4, "0.0001"),
            (9e-5, "9e-5"),
            (0.30000000000000004, "0.30000000000000004"),
            (0.3, "0.3"),
            (20.0, "20"),
            (0.0, "0"),
            (f64::INFINITY, "inf"),
        ] {
            assert_eq!(fmt(x), s);
            assert_eq!(s.parse::<f64>().unwrap(), x);
        }
        for x in [f64::MAX, f64::MIN_POSITIVE, 5e-324, std::f64::consts::PI * 1e200] {
            assert_eq!(fmt(x).parse::<f64>().unwrap(), x);
            assert!(fmt(x).len() < 26, "{}", fmt(x));
        }
        assert_eq!(fmt_sig(12.3456789, 6), "12.3457");
        assert_eq!(fmt_sig(1.23456789e300, 4), "1.235e300");
    }

    #[test]
    fn control_characters_are_escaped_visibly() {
        assert_eq!(printable("eight"), "eight");
        assert_eq!(printable("a\x1b[31mred\x07\n\t\u{9b}b\\"), "a\\x1b[31mred\\x07\\n\\t\\u{9b}b\\");
        assert_eq!(printable("Poincaré–Hopf"), "Poincaré–Hopf");
    }
}

/// What people read, through the binary: ranges as typed, refusals that say what to type, no
/// 300-digit decimals, and names shown without their control characters.
#[test]
fn the_binary_prints_numbers_and_names_as_people_read_them() {
    let run = |args: &[&str]| {
        let o = Command::new(crate::common::navfield_bin()).args(args).output().unwrap();
        (
            o.status.code(),
            String::from_utf8_lossy(&o.stdout).into_owned(),
            String::from_utf8_lossy(&o.stderr).into_owned(),
        )
    };
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("c").to_str().unwrap().to_string();
    let refused = |args: &[&str], mention: &str| {
        let (code, _, err) = run(args);
        assert_eq!(code, Some(2), "{args:?}: {err}");
        assert!(err.starts_with("error: ") && err.trim_end().lines().count() == 1, "{args:?}: {err}");
        assert!(err.contains(mention), "{args:?}: {err}");
    };
    refused(&["continue", "worlds/eight.toml", "--k", "1..2:5", "--out", &out], "does not land on 2");
    refused(&["continue", "worlds/eight.toml", "--k", "1..2:1e-100", "--out", &out], "at most 100000");
    refused(&["continue", "worlds/eight.toml", "--k", "1..2:0.5", "--res", "20x10", "--out", &out], "square");
    refused(&["bench", "--res", "ten"], "expected N for N x N pixels");

    let csv = dir.path().join("s.csv").to_str().unwrap().to_string();
    let (code, text, err) = run(&[
        "sweep",
        "--m",
        "2",
        "--k",
        "0.1..0.3:0.1",
        "--trials",
        "2",
        "--max-steps",
        "500",
        "--backend",
        "cpu",
        "--quiet",
        "--out",
        &csv,
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(text.contains(" 0.3 ") && !text.contains("0.30000000000000004"), "{text}");

    let (code, text, err) = run(&["equilibria", "worlds/eight.toml", "--k", "1e300", "--backend", "cpu"]);
    assert_eq!(code, Some(0), "{err}");
    assert!(text.contains("k = 1e300") && !text.contains("000000000000"), "{text}");

    // A world whose name holds a terminal escape code and a bell.
    let evil = dir.path().join("evil.toml");
    std::fs::write(
        &evil,
        "name = \"evil\\u001b[31mred\\u0007\"\n[workspace]\ncenter = [0.0, 0.0]\nradius = 20.0\n\
         [potential]\ntarget = [0.0, 0.0]\n",
    )
    .unwrap();
    let evil = evil.to_str().unwrap();
    for args in [
        vec!["check", evil],
        vec!["equilibria", evil, "--field", "corrected", "--k", "5", "--backend", "cpu"],
    ] {
        let (code, text, err) = run(&args);
        assert_eq!(code, Some(0), "{args:?}: {err}");
        assert!(!text.contains('\x1b') && !text.contains('\x07'), "{args:?}: {text:?}");
        assert!(text.contains("evil\\x1b[31mred\\x07"), "{args:?}: {text:?}");
    }
    // And a file name in an error line.
    let missing = dir.path().join("no\x1b[2Jsuch.toml");
    refused(&["check", missing.to_str().unwrap()], "no\\x1b[2Jsuch.toml");
}
