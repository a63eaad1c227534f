//! The basin-of-attraction picture: a hue per attractor (the target's basin blue, each
//! spurious attractor's its own), shaded by convergence time within the basin; collisions,
//! exits and step limits in muted greys; obstacles filled; the target and the spurious
//! minima marked; a legend with each class's fraction.

use image::RgbImage;

use super::canvas::Canvas;
use super::colormap::{EDGE, MINIMUM, attractor_colour, darken, failure_colour, lighten, quantile_range};
use crate::basin::BasinMap;
use crate::flow::Outcome;
use crate::world::World;

fn pad3(v: &nalgebra::DVector<f64>) -> [f64; 3] {
    let mut p = [0.0; 3];
    p[..v.len()].copy_from_slice(v.as_slice());
    p
}

/// `t` in [0, 1] per pixel: its log step count within its attractor's range.
fn shading(map: &BasinMap) -> Vec<f64> {
    let groups = map.attractors.len() + 1;
    let mut ranges = Vec::with_capacity(groups);
    for id in 0..groups as i32 {
        let logs: Vec<f64> = map
            .attractor
            .iter()
            .zip(&map.steps)
            .filter(|(a, _)| **a == id)
            .map(|(_, s)| f64::from((*s).max(1)).ln())
            .collect();
        ranges.push(quantile_range(&logs, 0.01, 0.99));
    }
    map.attractor
        .iter()
        .zip(&map.steps)
        .map(|(&a, &s)| {
            if a < 0 {
                return 0.0;
            }
            let (lo, hi) = ranges[a as usize];
            ((f64::from(s.max(1)).ln() - lo) / (hi - lo)).clamp(0.0, 1.0)
        })
        .collect()
}

/// Draws the map and its legend.
pub fn basin_picture(world: &World, map: &BasinMap, title: &str) -> RgbImage {
    let legend_width = (map.grid.height as f32 * 0.42).max(180.0) as u32;
    let mut canvas = Canvas::new(world, &map.grid, legend_width);
    let shade = shading(map);
    canvas.paint(|i| {
        let a = map.attractor[i];
        if a >= 0 {
            let c = attractor_colour(a as u32);
            // Fast convergence light, slow dark.
            darken(lighten(c, 0.6 * (1.0 - shade[i])), 0.25 * shade[i])
        } else {
            let o = Outcome::from_code(u32::from(map.labels[i])).unwrap_or(Outcome::StepLimit);
            failure_colour(o)
        }
    });
    let u = canvas.unit();
    for a in &map.attractors {
        canvas.square(canvas.to_px(&a.position), 3.0 * u, MINIMUM, EDGE);
    }
    canvas.disc(canvas.to_px(&pad3(&world.target)), 3.5 * u, image::Rgb([255, 255, 255]), EDGE);

    let fractions = map.fractions();
    let share = |o: Outcome| fractions.iter().find(|(x, _)| *x == o).map_or(0.0, |(_, f)| *f);
    let mut entries =
        vec![(attractor_colour(0), format!("target  {:.1}%", 100.0 * share(Outcome::Converged)))];
    const LISTED: usize = 8;
    for a in map.attractors.iter().take(LISTED) {
        let p = &a.position[..map.dim];
        let at: Vec<String> = p.iter().map(|v| format!("{v:.2}")).collect();
        entries.push((
            attractor_colour(a.id),
            format!("min {} ({})  {:.1}%", a.id, at.join(", "), 100.0 * map.attractor_fraction(a)),
        ));
    }
    if map.attractors.len() > LISTED {
        let rest: usize = map.attractors[LISTED..].iter().map(|a| a.pixels).sum();
        entries.push((
            attractor_colour(LISTED as u32 + 1),
            format!(
                "{} more minima  {:.1}%",
                map.attractors.len() - LISTED,
                100.0 * rest as f64 / map.free_pixels().max(1) as f64
            ),
        ));
    }
    for o in [Outcome::Obstacle, Outcome::Boundary, Outcome::StepLimit] {
        entries.push((failure_colour(o), format!("{}  {:.1}%", o.name(), 100.0 * share(o))));
    }
    let at_saddles = map
        .attractor
        .iter()
        .zip(&map.labels)
        .filter(|(a, l)| **a < 0 && u32::from(**l) == Outcome::Stalled.code())
        .count();
    if at_saddles > 0 {
        let f = at_saddles as f64 / map.free_pixels().max(1) as f64;
        entries.push((failure_colour(Outcome::Stalled), format!("stalled at a saddle  {:.2}%", 100.0 * f)));
    }
    canvas.legend(title, &entries);
    canvas.img
}
