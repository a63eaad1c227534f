//! Basin maps and pictures: known pixels, arrays that load with their declared types and
//! agree with the JSON summary, and the paper's qualitative picture.

use std::path::Path;

use image::Rgb;
use navfield::Grid;
use navfield::basin::BasinMap;
use navfield::render::basin::basin_picture;
use navfield::render::colormap::{BACKGROUND, OBSTACLE};
use navfield::render::field::{Overlays, field_picture};
use navfield::render::print::Print;
use navfield::render::svg::Figure;
use navfield::{
    Agent, AgentResult, Backend, Batch, CpuBackend, Field, FieldKind, FlowParams, Job, Outcome, Scene, World,
};

fn load(name: &str) -> World {
    navfield::input::load_world(Path::new(name)).unwrap()
}

fn map(world: &World, kind: FieldKind, k: f64, res: u32) -> BasinMap {
    let r = world.radius0;
    let grid = Grid::planar(-r, r, -r, r, res, res).unwrap();
    BasinMap::compute(
        world,
        Field::new(kind, None, k),
        FlowParams::default(),
        grid,
        &CpuBackend::default(),
        &|_| {},
    )
    .unwrap()
}

/// Where a figure's map lies: the top-left corner of its viewport, in whole figure pixels
/// (the panel draws the map pixel for pixel there).
pub fn map_origin(figure: &Figure) -> (u32, u32) {
    let svg = figure.svg();
    let doc = roxmltree::Document::parse(&svg).unwrap();
    let map =
        doc.root_element().descendants().skip(1).find(|n| n.has_tag_name("svg")).expect("a map viewport");
    let at = |a: &str| map.attribute(a).unwrap().parse::<f64>().unwrap();
    let (x, y) = (at("x"), at("y"));
    assert!(x.fract() == 0.0 && y.fract() == 0.0, "the map at ({x}, {y}), not whole pixels");
    (x as u32, y as u32)
}

/// The picture's pixel showing world point (x, y): the map's pixel, offset by its origin.
fn pixel_at(grid: &Grid, origin: (u32, u32), x: f64, y: f64) -> (u32, u32) {
    let col =
        ((x - grid.u_range.0) / (grid.u_range.1 - grid.u_range.0) * f64::from(grid.width)).floor() as u32;
    let row =
        ((grid.v_range.1 - y) / (grid.v_range.1 - grid.v_range.0) * f64::from(grid.height)).floor() as u32;
    (col + origin.0, row + origin.1)
}

#[test]
fn pixel_centres_run_from_the_top_left() {
    let g = Grid::planar(-2.0, 2.0, -1.0, 1.0, 4, 2).unwrap();
    assert_eq!(g.pixel_centre(0), [-1.5, 0.5, 0.0]);
    assert_eq!(g.pixel_centre(3), [1.5, 0.5, 0.0]);
    assert_eq!(g.pixel_centre(4), [-1.5, -0.5, 0.0]);
    assert!(Grid::planar(1.0, 1.0, 0.0, 1.0, 4, 4).is_err());
    assert!(Grid::planar(0.0, 1.0, 0.0, 1.0, 0, 4).is_err());
}

#[test]
fn a_flat_obstacle_gives_navigation_exactly_one_spurious_attractor_behind_it() {
    let world = load("worlds/flat.toml");
    let nav = map(&world, FieldKind::Navigation, 10.0, 96);
    assert_eq!(nav.attractors.len(), 1, "{:?}", nav.attractors);
    let a = &nav.attractors[0];
    // Behind the obstacle (centre (0, -6), thickness 1.5), on the side away from the target.
    assert!(a.position[0].abs() < 0.3 && a.position[1] < -7.5 && a.position[1] > -10.0, "{a:?}");
    assert!(nav.attractor_fraction(a) > 0.02);
    let cor = map(&world, FieldKind::Corrected, 10.0, 96);
    assert!(cor.attractors.is_empty(), "{:?}", cor.attractors);
    let converged = cor.fractions().iter().find(|(o, _)| *o == Outcome::Converged).unwrap().1;
    assert!(converged >= 0.99, "corrected converges from {converged} of free pixels");
}

#[test]
fn known_pixels_have_their_class_colours() {
    let world = load("worlds/flat.toml");
    let m = map(&world, FieldKind::Navigation, 10.0, 120);
    let figure = basin_picture(&world, &m, "test", &Print::PAGE).unwrap();
    let img = navfield::render::formats::rasterize(&figure.svg(), 1.0).unwrap();
    let at = map_origin(&figure);
    // The map keeps its resolution; the legend sits to its right (the picture grows below
    // the map where the legend is the taller).
    assert!(img.height() >= 120);
    assert!(img.width() > 120);
    // Outside the workspace (a corner of the bounding square, inside the frame): the background.
    assert_eq!(*img.get_pixel(at.0 + 2, at.1 + 2), BACKGROUND);
    // Inside the obstacle: the obstacle colour.
    let (c, r) = pixel_at(&m.grid, at, 3.0, -6.0);
    assert_eq!(*img.get_pixel(c, r), OBSTACLE);
    // Near the target, but off its marker: the target basin's blue family.
    let (c, r) = pixel_at(&m.grid, at, 2.5, 2.5);
    let Rgb([red, green, blue]) = *img.get_pixel(c, r);
    assert!(blue > red && blue > green, "{:?}", img.get_pixel(c, r));
    // Behind the obstacle: a spurious basin, not blue.
    let (c, r) = pixel_at(&m.grid, at, 0.2, -14.0);
    let Rgb([red, _, blue]) = *img.get_pixel(c, r);
    assert!(red > blue, "{:?}", img.get_pixel(c, r));
}

#[test]
fn attractor_ids_match_the_labels() {
    let world = load("worlds/eight.toml");
    let m = map(&world, FieldKind::Navigation, 15.0, 64);
    assert!(m.attractors.len() >= 3, "{:?}", m.attractors);
    for i in 0..m.labels.len() {
        let o = Outcome::from_code(u32::from(m.labels[i])).unwrap();
        match o {
            Outcome::Converged => assert_eq!(m.attractor[i], 0),
            Outcome::Stalled => assert!(m.attractor[i] >= 1),
            _ => assert_eq!(m.attractor[i], -1),
        }
    }
    let counted: usize = m.attractors.iter().map(|a| a.pixels).sum();
    assert_eq!(counted, m.labels.iter().filter(|&&l| u32::from(l) == Outcome::Stalled.code()).count());
    // Sorted by basin size.
    assert!(m.attractors.windows(2).all(|w| w[0].pixels >= w[1].pixels));
}

#[test]
fn agents_resting_on_a_saddle_make_no_attractor() {
    // An odd grid has a column on the symmetry axis x = 0: the corrected flow from there
    // stays on the axis and comes to rest at the saddle behind the obstacle.
    let world = load("worlds/flat.toml");
    let m = map(&world, FieldKind::Corrected, 10.0, 41);
    let stalled = m.labels.iter().filter(|&&l| u32::from(l) == Outcome::Stalled.code()).count();
    assert!(stalled > 0, "no agent came to rest on the axis");
    assert!(m.attractors.is_empty(), "{:?}", m.attractors);
    assert!(m.attractor.iter().all(|&a| a <= 0));
    // The navigation field's minimum on the same axis is an attractor.
    let nav = map(&world, FieldKind::Navigation, 10.0, 41);
    assert_eq!(nav.attractors.len(), 1);
}

/// Short flows: the pictures' drawing is under test here, not the flow.
fn short_flow() -> FlowParams {
    FlowParams { max_steps: 60, ..FlowParams::default() }
}

/// A basin picture and both field pictures, with trajectories that start inside and far
/// outside the view, on `grid`.
/// Each picture as its PNG rasterizes it (at 300 dpi or more), with its map's origin and the
/// raster pixels per figure pixel.
fn draw_all(world: &World, grid: Grid) -> Vec<(image::RgbImage, (u32, u32), f64)> {
    let backend = CpuBackend::default();
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let scene = Scene::from_world(world);
    let map = BasinMap::compute(world, field, short_flow(), grid, &backend, &|_| {}).unwrap();
    let samples = backend.raster(&scene, &field, &grid).unwrap();
    let starts = [[0.5, 16.0, 0.0], [16.0, 5.0, 0.0], [-12.0, -9.0, 0.0], [0.3, 0.2, 0.0]];
    let agents = starts.iter().map(|&start| Agent { scene: 0, job: 0, start }).collect();
    let batch = Batch::new(vec![scene], vec![Job { field, flow: short_flow() }], agents).unwrap();
    let paths: Vec<(Vec<[f64; 3]>, AgentResult)> = backend
        .trace(&batch, 1)
        .unwrap()
        .into_iter()
        .map(|(p, r)| (p.into_iter().map(|(_, x)| x).collect(), r))
        .collect();
    let drawn = |f: Figure| {
        let k = navfield::render::formats::png_scale(&f, &Print::PAGE);
        let (x, y) = map_origin(&f);
        let at = ((f64::from(x) * k) as u32, (f64::from(y) * k) as u32);
        (navfield::render::formats::rasterize(&f.svg(), k).unwrap(), at, k)
    };
    let mut out = vec![drawn(basin_picture(world, &map, "basin", &Print::PAGE).unwrap())];
    for potential in [false, true] {
        out.push(drawn(
            field_picture(
                world,
                &grid,
                &samples,
                potential,
                Overlays { paths: &paths, equilibria: None },
                ("field", &Print::PAGE),
            )
            .unwrap(),
        ));
    }
    // The map, with the legend beside it (and below it where the legend is the taller).
    for (img, _, k) in &out {
        assert!(f64::from(img.height()) >= f64::from(grid.height) * k);
        assert!(f64::from(img.width()) >= f64::from(grid.width) * k);
    }
    out
}

#[test]
fn pictures_of_every_size_render() {
    let world = load("worlds/eight.toml");
    let r = world.radius0;
    let mut sizes: Vec<(u32, u32)> = (1..=64).map(|n| (n, n)).collect();
    sizes.extend([
        (1, 64),
        (64, 1),
        (7, 3),
        (3, 7),
        (1, 2),
        (2, 1),
        (64, 5),
        (5, 64),
        (33, 1),
        (1, 33),
        (40, 32),
    ]);
    for (w, h) in sizes {
        let grid = Grid::planar(-r, r, -r, r, w, h).unwrap();
        draw_all(&world, grid);
    }
}

/// Runs `f` on its own thread and fails, rather than hangs, if it has not finished within
/// a minute (a generous bound: each call here takes milliseconds).
fn finishes<T: Send + 'static>(what: &str, f: impl FnOnce() -> T + Send + 'static) -> T {
    let (tx, rx) = std::sync::mpsc::channel();
    std::thread::spawn(move || tx.send(f()));
    rx.recv_timeout(std::time::Duration::from_secs(60)).unwrap_or_else(|e| panic!("{what}: {e}"))
}

#[test]
fn narrow_boxes_draw_only_what_lies_in_view() {
    let world = load("worlds/eight.toml");
    // Near the origin (the target) and away from it, down to a few dozen ulps per pixel.
    let boxes = [
        (1.0, 1.0 + 1e-9, 1.0, 1.0 + 1e-9),
        (-1e-12, 1e-12, -1e-12, 1e-12),
        (0.0, 1e-300, 0.0, 1e-300),
        (10.0, 10.0 + 1e-12, -3.0, -3.0 + 1e-12),
        (-15.0, -15.0 + 1e-12, 2.0, 2.0 + 1e-3),
    ];
    for (u0, u1, v0, v1) in boxes {
        let grid = Grid::planar(u0, u1, v0, v1, 24, 16).unwrap();
        let w = world.clone();
        let pictures = finishes(&format!("pictures of {grid:?}"), move || draw_all(&w, grid));
        // A view of the target shows its white disc; a view of nothing but free space, away
        // from the short trajectories, shows no white pixel.
        // Every raster pixel inside the map's frame.
        let white = |img: &image::RgbImage, at: (u32, u32), k: f64| {
            let (w, h) = ((f64::from(grid.width) * k) as u32, (f64::from(grid.height) * k) as u32);
            (1..h - 1).any(|y| (1..w - 1).any(|x| *img.get_pixel(x + at.0, y + at.1) == Rgb([255, 255, 255])))
        };
        let sees_target = u0 <= 0.0 && u1 >= 0.0 && v0 <= 0.0 && v1 >= 0.0;
        for (img, at, k) in &pictures {
            assert_eq!(white(img, *at, *k), sees_target, "{grid:?}");
        }
    }
}

#[test]
fn boxes_narrower_than_f64_resolves_are_refused() {
    let narrow = [
        (100.0, 100.0 + 3e-14, 5.0, 6.0, 64, 64),
        (0.0, 1.0, 1e6, 1e6 + 1e-10, 64, 64),
        (1.0, 1.0 + 4e-16, 1.0, 2.0, 1, 1),
        (0.5, 0.5 + 1e-16, 0.0, 1.0, 1, 1),
        (0.0, 1.0, -1e308, 1e308, 8, 8),
    ];
    for (u0, u1, v0, v1, w, h) in narrow {
        let e = Grid::planar(u0, u1, v0, v1, w, h).unwrap_err().to_string();
        assert!(e.contains(&format!("{u0:?},{u1:?},{v0:?},{v1:?}")), "{e}");
    }
    // The same spans pass where f64 resolves them, or with fewer pixels.
    assert!(Grid::planar(0.0, 3e-14, 5.0, 6.0, 64, 64).is_ok());
    assert!(Grid::planar(1.0, 1.0 + 4e-15, 1.0, 2.0, 1, 1).is_ok());
}

/// Every command that draws, at tiny and lopsided resolutions, and on narrow boxes: a
/// picture or a one-line refusal, never a panic or a hang.
#[test]
fn every_picture_command_draws_or_refuses_at_any_size() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("p.png");
    let out = out.to_str().unwrap();
    let demo = dir.path().join("demo");
    let demo = demo.to_str().unwrap();
    let commands: Vec<Vec<&str>> = vec![
        vec![
            "basin",
            "worlds/eight.toml",
            "--field",
            "navigation",
            "--k",
            "15",
            "--max-steps",
            "200",
            "--out",
            out,
        ],
        vec!["field", "worlds/eight.toml", "--field", "navigation", "--k", "15", "--out", out],
        vec!["field", "worlds/eight.toml", "--field", "navigation", "--k", "15", "--potential", "--out", out],
        vec![
            "equilibria",
            "worlds/eight.toml",
            "--field",
            "navigation",
            "--k",
            "15",
            "--basin-res",
            "0",
            "--plot",
            out,
        ],
        vec![
            "simulate",
            "worlds/eight.toml",
            "--field",
            "navigation",
            "--k",
            "15",
            "--start",
            "0.5,16",
            "--start",
            "16,5",
            "--max-steps",
            "300",
            "--plot",
            out,
        ],
    ];
    let run = |args: &[&str]| {
        let o = std::process::Command::new(crate::common::navfield_bin())
            .args(args)
            .args(["--quiet", "--backend", "cpu"])
            .output()
            .unwrap();
        let err = String::from_utf8_lossy(&o.stderr).into_owned();
        assert!(matches!(o.status.code(), Some(0 | 2)) && !err.contains("panicked"), "{args:?}: {err}");
        o.status.code()
    };
    for res in ["1", "2", "5", "1x9", "9x1", "7x3", "17x40"] {
        for c in &commands {
            let mut args = c.clone();
            args.extend(["--res", res]);
            assert_eq!(run(&args), Some(0), "{args:?}");
        }
    }
    for b in
        ["1,1.000000001,1,1.000000001", "-1e-12,1e-12,-1e-12,1e-12", "10,10.000000000001,-3,-2.999999999999"]
    {
        for c in &commands {
            let mut args = c.clone();
            args.extend(["--res", "24x16", "--box", b]);
            assert_eq!(run(&args), Some(0), "{args:?}");
        }
    }
    // Narrow in both directions (a box narrow in one only is widened to square pixels).
    for b in ["100,100.00000000000003,5,5.00000000000001", "1e6,1000000.0000000005,0,1e-12"] {
        for c in &commands {
            let mut args = c.clone();
            args.extend(["--res", "64", "--box", b]);
            assert_eq!(run(&args), Some(2), "{args:?}");
        }
    }
    // demo draws panels of at least 16 pixels and refuses smaller ones.
    for (res, code) in [("1", 2), ("15", 2), ("16", 0), ("17", 0), ("32", 0)] {
        assert_eq!(run(&["demo", "--out", demo, "--res", res]), Some(code), "demo --res {res}");
    }
}

#[test]
fn pixels_are_square_whatever_the_resolution_or_box() {
    use navfield::Grid;
    for (box_, w, h) in [
        ([-20.0, 20.0, -20.0, 20.0], 400, 150),
        ([-20.0, 20.0, -20.0, 20.0], 30, 200),
        ([0.0, 8.0, -8.0, -2.0], 64, 64),
        ([1e6, 1e6 + 1.0, -3.0, 5.0], 7, 3),
    ] {
        let g = Grid {
            origin: [0.0; 3],
            axes: (0, 1),
            u_range: (box_[0], box_[1]),
            v_range: (box_[2], box_[3]),
            width: w,
            height: h,
        }
        .with_square_pixels();
        let (du, dv) =
            ((g.u_range.1 - g.u_range.0) / f64::from(w), (g.v_range.1 - g.v_range.0) / f64::from(h));
        // Equal up to the rounding of the box's ends (at 1e6, about 1e-10).
        assert!((du - dv).abs() <= 1e-9 * du.max(dv), "{box_:?} {w}x{h}: {du} {dv}");
        // Widened about the centre, never cut.
        assert!(
            g.u_range.0 <= box_[0]
                && g.u_range.1 >= box_[1]
                && g.v_range.0 <= box_[2]
                && g.v_range.1 >= box_[3]
        );
        let mid = |a: f64, b: f64| 0.5 * (a + b);
        assert!(
            (mid(g.u_range.0, g.u_range.1) - mid(box_[0], box_[1])).abs() <= 1e-9 * box_[1].abs().max(1.0)
        );
        assert!((mid(g.v_range.0, g.v_range.1) - mid(box_[2], box_[3])).abs() <= 1e-9);
    }
    // Through the command: the summary's box has square pixels, and the workspace is as wide
    // as it is high in pixels.
    let dir = tempfile::tempdir().unwrap();
    let json = dir.path().join("b.json");
    let prefix = dir.path().join("arr");
    let o = std::process::Command::new(crate::common::navfield_bin())
        .args([
            "basin",
            "worlds/spheres.toml",
            "--field",
            "corrected",
            "--k",
            "10",
            "--max-steps",
            "200",
            "--res",
            "90x40",
        ])
        .args(["--backend", "cpu", "--quiet", "--out"])
        .arg(dir.path().join("b.png"))
        .arg("--json")
        .arg(&json)
        .arg("--npy")
        .arg(&prefix)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let s: serde_json::Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let b: Vec<f64> = s["grid"]["box"].as_array().unwrap().iter().map(|v| v.as_f64().unwrap()).collect();
    assert!(((b[1] - b[0]) / 90.0 - (b[3] - b[2]) / 40.0).abs() < 1e-12, "{b:?}");
    let f =
        npyz::NpyFile::new(std::fs::File::open(format!("{}.labels.npy", prefix.display())).unwrap()).unwrap();
    let labels: Vec<u8> = f.into_vec().unwrap();
    // Free pixels (not invalid-start) span as many columns as rows: the disc stays round.
    let free = |i: usize| labels[i] != 5;
    let cols = (0..90).filter(|&c| (0..40).any(|r| free(r * 90 + c))).count() as i64;
    let rows = (0..40).filter(|&r| (0..90).any(|c| free(r * 90 + c))).count() as i64;
    assert!((cols - rows).abs() <= 1, "{cols} columns, {rows} rows");
}

#[test]
fn the_corrected_field_has_no_potential_to_draw() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("phi.png");
    let o = std::process::Command::new(crate::common::navfield_bin())
        .args([
            "field",
            "worlds/eight.toml",
            "--field",
            "corrected",
            "--k",
            "15",
            "--potential",
            "--res",
            "16",
            "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(
        err.starts_with("error: --potential:")
            && err.contains("not the gradient")
            && err.lines().count() == 1,
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn legends_list_the_classes_present_and_explain_the_markers() {
    use navfield::render::basin::legend_entries;
    let world = load("worlds/eight.toml");
    for (kind, spurious) in [(FieldKind::Navigation, true), (FieldKind::Corrected, false)] {
        let m = map(&world, kind, 15.0, 48);
        let labels: Vec<String> = legend_entries(&world, &m).into_iter().map(|(_, l)| l).collect();
        let present = |o: Outcome| m.labels.iter().any(|&l| u32::from(l) == o.code());
        for (o, name) in [
            (Outcome::Obstacle, "obstacle"),
            (Outcome::Boundary, "boundary"),
            (Outcome::StepLimit, "step-limit"),
        ] {
            assert_eq!(labels.iter().any(|l| l.starts_with(name)), present(o), "{kind:?} {name}: {labels:?}");
        }
        assert_eq!(labels.iter().filter(|l| l.starts_with("min ")).count(), m.attractors.len().min(8));
        assert!(labels.iter().all(|l| !l.ends_with(" 0.0%")), "{labels:?}");
        assert!(labels.iter().any(|l| l.contains("white disc: the target")));
        assert_eq!(labels.iter().any(|l| l.contains("red square")), spurious, "{labels:?}");
    }
}

#[test]
fn titles_name_the_barrier_the_step_and_the_plane_and_off_plane_targets_are_marked_apart() {
    use navfield::render::{basin::legend_entries, picture_title, target_marker};
    let world = load("worlds/ellipsoids3d.toml");
    let field = Field::new(FieldKind::Navigation, None, 20.0);
    let slice = |z: f64| Grid {
        origin: [0.0, 0.0, z],
        axes: (0, 1),
        u_range: (-20.0, 20.0),
        v_range: (-20.0, 20.0),
        width: 16,
        height: 16,
    };
    let paper = FlowParams::default();
    let coarse = FlowParams { eta: 0.05, ..paper };
    assert_eq!(
        picture_title("field", &field, Some(&paper), &world, &slice(5.0)),
        "navigation field, k = 20, outer barrier on, plane x-y at z = 5"
    );
    let t = picture_title(
        "field",
        &Field::new(FieldKind::Corrected, None, 3.0),
        Some(&coarse),
        &world,
        &slice(0.0),
    );
    assert!(t.contains("outer barrier off") && t.contains("\u{3b7} = 0.05") && !t.contains('\u{3b5}'), "{t}");
    let (in_plane, meaning) = target_marker(&world, &slice(0.0));
    assert!(in_plane && meaning == "white disc: the target");
    let (in_plane, meaning) = target_marker(&world, &slice(5.0));
    assert!(
        !in_plane && meaning.contains("projection") && meaning.contains("5.000 off the plane"),
        "{meaning}"
    );
    let m = BasinMap::compute(
        &world,
        field,
        FlowParams { max_steps: 500, ..paper },
        slice(5.0),
        &CpuBackend::default(),
        &|_| {},
    )
    .unwrap();
    assert!(legend_entries(&world, &m).iter().any(|(_, l)| l.contains("projection")));
}

#[test]
fn colour_bar_ticks_fall_on_round_values_inside_the_range() {
    use navfield::render::axes::round_ticks;
    assert_eq!(round_ticks((54.33, 63.64)), vec![56.0, 58.0, 60.0, 62.0]);
    let mut draws = crate::common::Draws::new(3);
    for _ in 0..2000 {
        let lo = draws.uniform(-1e3, 1e3);
        let span = 10f64.powf(draws.uniform(-6.0, 6.0));
        let ticks = round_ticks((lo, lo + span));
        assert!((2..=6).contains(&ticks.len()), "{lo} {span}: {ticks:?}");
        let step = ticks[1] - ticks[0];
        // Up to the rounding of k * step.
        let mantissa = step / 10f64.powf((step.log10() + 1e-6).floor());
        assert!([1.0, 2.0, 5.0].iter().any(|m| (mantissa - m).abs() < 1e-6), "{step}");
        assert!(ticks.iter().all(|t| *t >= lo - 1e-9 * span && *t <= lo + span * (1.0 + 1e-9)), "{ticks:?}");
    }
}

#[test]
fn maps_have_world_coordinate_axes_with_round_ticks() {
    use navfield::render::axes::{frame, tick_label};
    assert_eq!(tick_label(-20.0, 10.0), "\u{2212}20");
    assert_eq!(tick_label(2.5, 0.5), "2.5");
    assert_eq!(tick_label(-1e-17, 0.1), "0.0");
    let world = load("worlds/flat.toml");
    let m = map(&world, FieldKind::Navigation, 10.0, 80);
    let print = Print::PAGE;
    let figure = basin_picture(&world, &m, "test", &print).unwrap();
    // As a PNG draws it: at 300 dpi or more, where the frame's 0.5 pt is two pixels.
    let k = navfield::render::formats::png_scale(&figure, &print);
    let img = navfield::render::formats::rasterize(&figure.svg(), k).unwrap();
    let (x0, y0) = map_origin(&figure);
    let (x0, y0, side) = ((f64::from(x0) * k) as u32, (f64::from(y0) * k) as u32, (80.0 * k) as u32);
    assert!(x0 > 0 && y0 > 0 && k >= 2.0, "{k}");
    // The frame: black just outside the map on all four sides, the map inside.
    let black = Rgb([0, 0, 0]);
    for t in [0, side / 2, side - 1] {
        assert_eq!(*img.get_pixel(x0 - 1, y0 + t), black);
        assert_eq!(*img.get_pixel(x0 + side, y0 + t), black);
        assert_eq!(*img.get_pixel(x0 + t, y0 + side), black);
    }
    // Tick marks hang below the bottom edge at round x: the map spans -20..20, so 0 is
    // a tick, at the map's middle column.
    assert_eq!(*img.get_pixel(x0 + side / 2, y0 + side + 3), black);
    assert!(frame(&m.grid, 10.0).left > 0);
}

#[test]
fn the_potential_is_coloured_by_quantile_so_its_structure_shows() {
    const N: u32 = 160;
    let world = load("worlds/eight.toml");
    let grid = Grid::planar(-20.0, 20.0, -20.0, 20.0, N, N).unwrap();
    let field = Field::new(FieldKind::Navigation, None, 15.0);
    let samples = CpuBackend::default().raster(&Scene::from_world(&world), &field, &grid).unwrap();
    let figure =
        field_picture(&world, &grid, &samples, true, Overlays::default(), ("potential", &Print::PAGE))
            .unwrap();
    let img = navfield::render::formats::rasterize(&figure.svg(), 1.0).unwrap();
    let origin = map_origin(&figure);
    // Viridis' luminance rises with its parameter: by quantile, the free pixels spread over
    // the whole scale (a linear scale of ln phi_k, near 0 almost everywhere, drew most of
    // them in one yellow). Pixels next to an outline, drawn over the map, are left out.
    let inner = |i: usize| {
        let (c, r) = ((i % N as usize) as i64, (i / N as usize) as i64);
        (-1..=1).all(|dr| {
            (-1..=1).all(|dc| {
                let (cc, rr) = (c + dc, r + dr);
                (0..N as i64).contains(&cc)
                    && (0..N as i64).contains(&rr)
                    && samples[(rr * N as i64 + cc) as usize].free
            })
        })
    };
    let mut luma: Vec<f64> = samples
        .iter()
        .enumerate()
        .filter(|(i, _)| inner(*i))
        .map(|(i, _)| {
            let Rgb([r, g, b]) =
                *img.get_pixel(origin.0 + (i % N as usize) as u32, origin.1 + (i / N as usize) as u32);
            0.2126 * f64::from(r) + 0.7152 * f64::from(g) + 0.0722 * f64::from(b)
        })
        .collect();
    luma.sort_by(f64::total_cmp);
    let at = |q: f64| luma[((luma.len() - 1) as f64 * q) as usize];
    assert!(at(0.5) - at(0.1) > 40.0 && at(0.9) - at(0.5) > 40.0, "{} {} {}", at(0.1), at(0.5), at(0.9));
}

#[test]
fn every_listed_attractor_has_a_hue_of_its_own() {
    // The target and each spurious attractor a legend lists get distinct colours, none of
    // them a failure's, the obstacles' or the background's; the ones after share one, the
    // colour of the legend's "more minima" line.
    use navfield::Outcome;
    use navfield::render::colormap::{LISTED_ATTRACTORS, attractor_colour, failure_colour};
    let listed: Vec<Rgb<u8>> = (0..=LISTED_ATTRACTORS as u32).map(attractor_colour).collect();
    let mut others: Vec<Rgb<u8>> =
        [Outcome::Obstacle, Outcome::Boundary, Outcome::StepLimit, Outcome::Stalled]
            .map(failure_colour)
            .to_vec();
    others.extend([BACKGROUND, OBSTACLE, attractor_colour(LISTED_ATTRACTORS as u32 + 1)]);
    for (i, a) in listed.iter().enumerate() {
        for b in listed[i + 1..].iter().chain(&others) {
            let far =
                a.0.iter().zip(b.0).map(|(x, y)| (f64::from(*x) - f64::from(y)).powi(2)).sum::<f64>().sqrt();
            assert!(far > 60.0, "attractor {i}: {a:?} too close to {b:?}");
        }
    }
    let rest = attractor_colour(LISTED_ATTRACTORS as u32 + 1);
    assert_eq!(attractor_colour(LISTED_ATTRACTORS as u32 + 7), rest);
}
