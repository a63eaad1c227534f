//! `eval` and the analytic Jacobian: against the paper's fields in direct product form, the
//! factored reference math and central differences; and the `eval` command.

use std::path::Path;
use std::process::{Command, Output};

use nalgebra::{DMatrix, DVector};
use navfield::eval::{columns, evaluate};
use navfield::field::{field_h, log_phi};
use navfield::{Field, FieldKind, Scene, World};

use crate::common::{Draws, all_fields, direct_field, free_point, test_worlds};

fn h_at(scene: &Scene, field: &Field, x: &DVector<f64>) -> DVector<f64> {
    match x.len() {
        2 => DVector::from_column_slice(&field_h::<2>(&[x[0], x[1]], scene, field).0),
        _ => DVector::from_column_slice(&field_h::<3>(&[x[0], x[1], x[2]], scene, field).0),
    }
}

/// The Jacobian of `f` at `x` by central differences with step `delta`.
fn central(f: &dyn Fn(&DVector<f64>) -> DVector<f64>, x: &DVector<f64>, delta: f64) -> DMatrix<f64> {
    let n = x.len();
    let mut j = DMatrix::zeros(n, n);
    for k in 0..n {
        let mut e = DVector::zeros(n);
        e[k] = delta;
        let col = (f(&(x + &e)) - f(&(x - &e))) / (2.0 * delta);
        j.set_column(k, &col);
    }
    j
}

fn matrix(m: &[[f64; 3]; 3], n: usize) -> DMatrix<f64> {
    DMatrix::from_fn(n, n, |i, k| m[i][k])
}

#[test]
fn eval_matches_the_field_functions_and_central_differences() {
    let mut rng = Draws::new(12);
    let mut checked = 0;
    for world in test_worlds() {
        let scene = Scene::from_world(&world);
        let n = world.dim;
        for field in all_fields(rng.uniform(2.0, 40.0)) {
            for _ in 0..60 {
                // Away from the barriers, so that the difference step stays in free space and
                // its truncation error small.
                let x = free_point(&world, &mut rng, 1.0);
                let e = evaluate(x.as_slice(), &scene, &field).unwrap();
                assert!(e.free);
                let g = direct_field(&world, &field, &x);
                let h = h_at(&scene, &field, &x);
                let gv = DVector::from_column_slice(&e.g[..n]);
                assert!((&gv - &g).norm() <= 1e-10 * g.norm(), "{field:?} at {x}: g {gv} vs {g}");
                assert_eq!(&e.h[..n], h.as_slice());
                let p: f64 = world.obstacles.iter().map(|o| o.beta(&x)).product::<f64>()
                    * if field.outer_barrier { world.beta0(&x) } else { 1.0 };
                assert!((e.log_p - p.ln()).abs() < 1e-12 * p.ln().abs().max(1.0));
                assert!((e.log10_norm_g - g.norm().log10()).abs() < 1e-10);
                let dir = DVector::from_column_slice(&e.direction[..n]);
                assert!((&dir - &g / g.norm()).norm() < 1e-12);
                match field.kind {
                    FieldKind::Navigation => {
                        let lp = match n {
                            2 => log_phi::<2>(&[x[0], x[1]], &scene, &field),
                            _ => log_phi::<3>(&[x[0], x[1], x[2]], &scene, &field),
                        };
                        assert_eq!(e.log_phi, lp);
                    }
                    FieldKind::Corrected => assert!(e.log_phi.is_nan()),
                }
                let delta = 1e-6 * world.radius0;
                let jg = central(&|y| direct_field(&world, &field, y), &x, delta);
                let jh = central(&|y| h_at(&scene, &field, y), &x, delta);
                let (ag, ah) = (matrix(&e.jacobian_g, n), matrix(&e.jacobian_h, n));
                assert!((&ag - &jg).norm() <= 1e-6 * jg.norm(), "{field:?} at {x}: grad g {ag} vs {jg}");
                assert!((&ah - &jh).norm() <= 1e-6 * jh.norm(), "{field:?} at {x}: grad h {ah} vs {jh}");
                checked += 1;
            }
        }
    }
    // Four 2-D worlds and one 3-D world, four field variants each.
    assert_eq!(checked, 5 * 4 * 60);
}

#[test]
fn eval_marks_points_outside_the_free_space_and_keeps_h_where_p_overflows() {
    let world = navfield::input::load_world(Path::new("worlds/flat.toml")).unwrap();
    let scene = Scene::from_world(&world);
    let field = Field::new(FieldKind::Navigation, None, 10.0);
    for x in [[0.0, -6.0], [0.0, 25.0], [6.0, -6.0]] {
        let e = evaluate(&x, &scene, &field).unwrap();
        assert!(!e.free && e.h[0].is_nan() && e.log_p.is_nan(), "{x:?}: {e:?}");
    }
    assert!(evaluate(&[1.0, 2.0, 3.0], &scene, &field).is_err());
    // A world of many obstacles where P = prod beta_i overflows f64: g is NaN, h and its
    // Jacobian are not, and log10 |g| is still finite.
    let mut text =
        String::from("[workspace]\ncenter = [0.0, 0.0]\nradius = 1e6\n[potential]\ntarget = [0.0, 0.0]\n");
    for i in 0..60 {
        let a = std::f64::consts::TAU * i as f64 / 60.0;
        text += &format!(
            "[[obstacles]]\ncenter = [{}, {}]\nA = [[1.0, 0.0], [0.0, 1.0]]\nr = 1000.0\n",
            5e5 * a.cos(),
            5e5 * a.sin()
        );
    }
    let big = World::from_toml(&text).unwrap();
    let e = evaluate(&[1.0e5, 2.0e4], &Scene::from_world(&big), &field).unwrap();
    assert!(e.free && e.g[0].is_nan() && e.jacobian_g[0][0].is_nan(), "{e:?}");
    assert!(e.h.iter().take(2).all(|v| v.is_finite()) && e.jacobian_h[1][1].is_finite());
    assert!(e.log_p > 710.0 && e.log10_norm_g.is_finite(), "{e:?}");
}

#[test]
fn eval_columns_are_named_in_order() {
    assert_eq!(columns(2, false).join(","), "free,g_x,g_y,h_x,h_y,log_p,log10_norm_g,dir_x,dir_y,log_phi");
    let c3 = columns(3, true);
    assert_eq!(c3.len(), 1 + 3 + 3 + 2 + 3 + 1 + 9 + 9);
    assert_eq!(&c3[13..16], &["jg_xx", "jg_xy", "jg_xz"]);
    assert_eq!(c3.last().unwrap(), "jh_zz");
}

fn navfield(args: &[&str]) -> Output {
    Command::new(crate::common::navfield_bin()).args(args).output().expect("run navfield")
}

fn assert_refused(o: &Output, mention: &str) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "stderr: {err}");
    assert_eq!(err.lines().count(), 1, "stderr: {err}");
    assert!(err.starts_with("error: ") && err.contains(mention), "stderr: {err}");
}

fn write_npy(path: &Path, data: &[f64], shape: &[u64]) {
    use npyz::WriterBuilder;
    let f = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = npyz::WriteOptions::<f64>::new().default_dtype().shape(shape).writer(f).begin_nd().unwrap();
    w.extend(data.iter().copied()).unwrap();
    w.finish().unwrap();
}

#[test]
fn the_new_commands_have_help_with_examples_and_eval_names_its_columns() {
    for cmd in ["eval", "equilibria", "continue"] {
        let o = navfield(&[cmd, "--help"]);
        let text = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success() && text.contains("Examples:"), "{cmd}: {text}");
    }
    let help = String::from_utf8_lossy(&navfield(&["eval", "--help"]).stdout).into_owned();
    for name in columns(2, true) {
        assert!(help.contains(&name), "eval --help does not name {name}");
    }
}

#[test]
fn eval_command_writes_csv_and_npy_tables_with_manifests() {
    let dir = tempfile::tempdir().unwrap();
    let csv_in = dir.path().join("p.csv");
    std::fs::write(&csv_in, "x,y\n3.0,4.0\n0.0,-6.0\n-12.5,7.25\n").unwrap();
    let csv_out = dir.path().join("v.csv");
    let o = navfield(&[
        "eval",
        "worlds/flat.toml",
        "--field",
        "navigation",
        "--k",
        "10",
        "--points",
        csv_in.to_str().unwrap(),
        "--out",
        csv_out.to_str().unwrap(),
        "--jacobian",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv_out).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines[0], columns(2, true).join(","));
    assert_eq!(lines.len(), 4);
    // The second point is the obstacle's centre.
    assert!(lines[2].starts_with("0.0,NaN"), "{}", lines[2]);
    let world = navfield::input::load_world(Path::new("worlds/flat.toml")).unwrap();
    let field = Field::new(FieldKind::Navigation, None, 10.0);
    let expected = evaluate(&[3.0, 4.0], &Scene::from_world(&world), &field).unwrap().row(2, true);
    let got: Vec<f64> = lines[1].split(',').map(|v| v.parse().unwrap()).collect();
    assert_eq!(got, expected);
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.path().join("v.csv.json")).unwrap()).unwrap();
    assert_eq!(manifest["output"], "field values");
    assert_eq!(manifest["rows"], 3);
    assert_eq!(manifest["columns"].as_array().unwrap().len(), expected.len());

    // 3-D, npy in and out, without the Jacobian.
    let npy_in = dir.path().join("p.npy");
    write_npy(&npy_in, &[5.0, 5.0, 0.0, 1.0, -2.0, 3.0], &[2, 3]);
    let npy_out = dir.path().join("v.npy");
    let o = navfield(&[
        "eval",
        "worlds/ellipsoids3d.toml",
        "--field",
        "corrected",
        "--k",
        "7",
        "--points",
        npy_in.to_str().unwrap(),
        "--out",
        npy_out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let bytes = std::fs::read(&npy_out).unwrap();
    let f = npyz::NpyFile::new(bytes.as_slice()).unwrap();
    assert_eq!(f.shape(), &[2, columns(3, false).len() as u64]);
    let data: Vec<f64> = f.into_vec().unwrap();
    let world3 = navfield::input::load_world(Path::new("worlds/ellipsoids3d.toml")).unwrap();
    let field3 = Field::new(FieldKind::Corrected, None, 7.0);
    let row = evaluate(&[1.0, -2.0, 3.0], &Scene::from_world(&world3), &field3).unwrap().row(3, false);
    let second = &data[row.len()..];
    assert_eq!(second.len(), row.len());
    for (a, b) in second.iter().zip(&row) {
        assert!(a == b || (a.is_nan() && b.is_nan()));
    }
    assert!(dir.path().join("v.npy.json").exists());
}

#[test]
fn eval_command_refuses_bad_input_and_writes_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("v.csv");
    let good = dir.path().join("p.csv");
    std::fs::write(&good, "x,y\n1,2\n").unwrap();
    let bad_header = dir.path().join("h.csv");
    std::fs::write(&bad_header, "a,b\n1,2\n").unwrap();
    let bad_value = dir.path().join("v.csv.in");
    std::fs::write(&bad_value, "x,y\n1,2\n3,nan\n").unwrap();
    let wrong_shape = dir.path().join("s.npy");
    write_npy(&wrong_shape, &[1.0, 2.0, 3.0], &[1, 3]);
    let not_npy = dir.path().join("garbage.npy");
    std::fs::write(&not_npy, b"\x93NUMPY garbage").unwrap();
    let ints = dir.path().join("i.npy");
    {
        use npyz::WriterBuilder;
        let f = std::fs::File::create(&ints).unwrap();
        let mut w =
            npyz::WriteOptions::<i64>::new().default_dtype().shape(&[1, 2]).writer(f).begin_nd().unwrap();
        w.extend([1i64, 2]).unwrap();
        w.finish().unwrap();
    }
    let base = |points: &Path, out: &Path| -> Vec<String> {
        ["eval", "worlds/flat.toml", "--field", "navigation", "--k", "10", "--points"]
            .iter()
            .map(|s| s.to_string())
            .chain([points.display().to_string(), "--out".into(), out.display().to_string()])
            .collect()
    };
    let run = |args: Vec<String>| navfield(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert_refused(&run(base(&bad_header, &out)), "header must be x,y");
    assert_refused(&run(base(&bad_value, &out)), "line 3");
    assert_refused(&run(base(&wrong_shape, &out)), "N x 2");
    assert_refused(&run(base(&not_npy, &out)), "garbage.npy");
    assert_refused(&run(base(&ints, &out)), "float64");
    assert_refused(&run(base(&dir.path().join("none.csv"), &out)), "none.csv");
    // The points file is an input: it is never replaced.
    assert_refused(&run(base(&good, &good)), "the points file");
    assert_eq!(std::fs::read_to_string(&good).unwrap(), "x,y\n1,2\n");
    assert_refused(&run(base(&good, &dir.path().join("no/such/v.csv"))), "does not exist");
    let mut no_k = base(&good, &out);
    no_k.drain(4..6);
    assert_refused(&run(no_k), "no k");
    let leftovers: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with("v.csv") && n != "v.csv.in" || n.contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}
