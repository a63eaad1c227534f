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
