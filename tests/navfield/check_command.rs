//! `navfield check`: the `[run]` table is validated and printed, and a closed pipe ends it
//! quietly, not with a panic.

use std::io::Read;
use std::process::{Command, Output, Stdio};

fn check(path: &std::path::Path) -> Output {
    Command::new(crate::common::navfield_bin()).arg("check").arg(path).output().unwrap()
}

#[test]
fn check_prints_the_run_table() {
    let dir = tempfile::tempdir().unwrap();
    let flat = std::fs::read_to_string("worlds/flat.toml").unwrap();
    let cases = [
        ("", "run        none (every run parameter comes from the flags)"),
        ("[run]\n", "run        empty"),
        ("[run]\nk = 15.0\nfield = \"corrected\"\n", "run        field = corrected, k = 15"),
        (
            "[run]\nstart = [1.5, -15.25]\nmax_steps = 900\nouter_barrier = false\n",
            "run        outer_barrier = false, max_steps = 900, start = (1.5000, -15.2500)",
        ),
    ];
    for (run, line) in cases {
        let path = dir.path().join("w.toml");
        std::fs::write(&path, format!("{flat}\n{run}")).unwrap();
        let o = check(&path);
        let out = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(out.lines().any(|l| l == line), "{run:?}:\n{out}");
    }
}

#[test]
fn a_run_start_outside_free_space_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let flat = std::fs::read_to_string("worlds/flat.toml").unwrap();
    let spheres = std::fs::read_to_string("worlds/ellipsoids3d.toml").unwrap();
    let w3 = navfield::World::from_toml(&spheres).unwrap();
    let c3 = w3.obstacles[1].center.clone();
    let cases = [
        (flat.clone(), "[0.0, -6.0]", "inside obstacle 0"),
        (flat.clone(), "[5.9, -6.0]", "inside obstacle 0"),
        (flat.clone(), "[0.0, 20.0]", "outside the workspace"),
        (flat.clone(), "[-30.0, 1.0]", "outside the workspace"),
        (spheres.clone(), &format!("[{:?}, {:?}, {:?}]", c3[0], c3[1], c3[2]), "inside obstacle 1"),
        (spheres, "[0.0, 0.0, 1e9]", "outside the workspace"),
    ];
    for (world, start, reason) in cases {
        let path = dir.path().join("w.toml");
        std::fs::write(&path, format!("{world}\n[run]\nstart = {start}\n")).unwrap();
        let o = check(&path);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{start}: {err}");
        assert_eq!(err.lines().count(), 1, "{err}");
        assert!(err.contains("w.toml: [run] start") && err.contains(reason), "{start}: {err}");
    }
}

#[test]
fn a_closed_pipe_ends_quietly() {
    // A world with many obstacles writes more than a pipe holds; the reader goes away first.
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("many.toml");
    let mut text =
        "[workspace]\ncenter = [0.0, 0.0]\nradius = 1000.0\n[potential]\ntarget = [0.0, 0.0]\n".to_string();
    for i in 0..2000 {
        text += &format!(
            "[[obstacles]]\ncenter = [{}.0, {}.0]\nsemi_axes = [0.4, 0.2]\n",
            5 + i % 40 * 2,
            5 + i / 40 * 2
        );
    }
    std::fs::write(&path, text).unwrap();
    let mut child = Command::new(crate::common::navfield_bin())
        .arg("check")
        .arg(&path)
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let mut err = String::new();
    child.stderr.take().unwrap().read_to_string(&mut err).unwrap();
    let status = child.wait().unwrap();
    // As for other Unix tools: SIGPIPE ends it, with nothing on stderr.
    use std::os::unix::process::ExitStatusExt;
    assert!(err.is_empty(), "{err}");
    assert_eq!(status.signal(), Some(libc::SIGPIPE), "{status:?}");
}

#[test]
fn extreme_valid_worlds_print_in_exponent_form() {
    // Valid (A and r^2 scaled together, Q large), but 1e308 in fixed-point is 309 digits.
    let text = "[workspace]\ncenter = [0.0, 0.0]\nradius = 1.0\n[potential]\ntarget = [0.0, 0.0]\n\
        Q = [[1e300, 0.0], [0.0, 1e300]]\n[[obstacles]]\ncenter = [0.3, 0.0]\n\
        A = [[1e308, 5e307], [5e307, 1e308]]\nr = 1e153\n[run]\nk = 1e-9\neta = 1e-12\n";
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("w.toml");
    std::fs::write(&path, text).unwrap();
    let o = check(&path);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(out.lines().all(|l| l.len() < 160), "{out}");
    assert!(out.contains("Q eigenvalues 1.000e300 .. 1.000e300") && out.contains("1.500e308"), "{out}");
    assert!(out.contains("run        k = 1e-9, eta = 1e-12"), "{out}");
}
