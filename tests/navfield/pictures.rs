//! Basin maps and pictures: known pixels, arrays that load with their declared types and
//! agree with the JSON summary, and the paper's qualitative picture.

use std::path::Path;

use image::Rgb;
use navfield::basin::{BasinMap, Grid};
use navfield::render::basin::basin_picture;
use navfield::render::colormap::{BACKGROUND, OBSTACLE};
use navfield::{CpuBackend, Field, FieldKind, FlowParams, Outcome, World};

fn load(name: &str) -> World {
    World::load(Path::new(name)).unwrap()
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

/// The pixel whose centre is nearest to (x, y).
fn pixel_at(grid: &Grid, x: f64, y: f64) -> (u32, u32) {
    let col =
        ((x - grid.u_range.0) / (grid.u_range.1 - grid.u_range.0) * f64::from(grid.width)).floor() as u32;
    let row =
        ((grid.v_range.1 - y) / (grid.v_range.1 - grid.v_range.0) * f64::from(grid.height)).floor() as u32;
    (col, row)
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
    let img = basin_picture(&world, &m, "test");
    // The map keeps its resolution; the legend sits to its right.
    assert_eq!(img.height(), 120);
    assert!(img.width() > 120);
    // Outside the workspace (a corner of the bounding square): the background.
    assert_eq!(*img.get_pixel(0, 0), BACKGROUND);
    // Inside the obstacle: the obstacle colour.
    let (c, r) = pixel_at(&m.grid, 3.0, -6.0);
    assert_eq!(*img.get_pixel(c, r), OBSTACLE);
    // Near the target, but off its marker: the target basin's blue family.
    let (c, r) = pixel_at(&m.grid, 2.5, 2.5);
    let Rgb([red, green, blue]) = *img.get_pixel(c, r);
    assert!(blue > red && blue > green, "{:?}", img.get_pixel(c, r));
    // Behind the obstacle: a spurious basin, not blue.
    let (c, r) = pixel_at(&m.grid, 0.2, -14.0);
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
