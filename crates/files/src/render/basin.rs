//! The basin-of-attraction picture: a hue per attractor (the target's basin blue, each
//! spurious attractor's its own), shaded by convergence time within the basin; collisions,
//! exits, saddles' stable manifolds and unexplained trapped ends in muted greys; obstacles
//! filled; the target and the spurious minima marked; a legend with each class's fraction.

use super::canvas::{Canvas, Marker};
use super::colormap::{LISTED_ATTRACTORS, attractor_colour, failure_colour, target_ramp};
use super::legend::{Key, Legend};
use super::print::Print;
use super::svg::Figure;
use crate::error::Result;
use navfield_analysis::basin::BasinMap;
use navfield_analysis::equilibria::Kind;
use navfield_math::flow::Outcome;
use navfield_math::numbers::{fmt, fmt_sig};
use navfield_math::world::World;

/// The range of the target basin's shading, in steps: the 1st to 99th percentile of the
/// step counts over its pixels. Only computed step counts enter: a refined map's inherited
/// pixel counts as its source's (the computed pixel it copies), so each computed pixel
/// weighs as the area it stands for and the percentiles are those of the exact map's rule,
/// not of the picture's interpolation between block corners (which pulls both tails in).
/// On an exact map every pixel is its own source. Panels to be compared share the union of
/// their ranges (or a range given: `ScaleChoice`).
pub fn steps_range(map: &BasinMap) -> (f64, f64) {
    let source = |i: usize| map.refinement.as_ref().map_or(i, |r| r.source_of(i));
    let mut steps: Vec<u32> = (0..map.attractor.len())
        .filter(|&i| map.attractor[i] == 0)
        .map(|i| map.steps[source(i)].max(1))
        .collect();
    if steps.is_empty() {
        return (1.0, std::f64::consts::E);
    }
    steps.sort_unstable();
    let at = |q: f64| f64::from(steps[((steps.len() - 1) as f64 * q).round() as usize]);
    let (a, b) = (at(0.01), at(0.99));
    if b > a { (a, b) } else { (a, a * std::f64::consts::E) }
}

/// `t` in [0, 1] for a pixel of the target's basin: its log step count within the range
/// `(lo, hi)` of steps. Spurious basins are not shaded: a stalled agent's step count is
/// where the stall detector's windows ended, which would draw bands, not a quantity.
fn shade(steps: u32, (lo, hi): (f64, f64)) -> f64 {
    ((f64::from(steps.max(1)).ln() - lo.ln()) / (hi.ln() - lo.ln())).clamp(0.0, 1.0)
}

/// The steps bar's caption: the quantity and the rule of its default range.
pub const STEPS_CAPTION: &str = "steps to the target (log scale)";

/// A share as a percentage to one decimal, "52%" rather than "52.0%", with "<0.1%" where
/// rounding would show a present class as 0.
fn percent(f: f64) -> String {
    if f > 0.0 && f < 0.0005 { "<0.1%".into() } else { format!("{}%", fmt((1000.0 * f).round() / 10.0)) }
}

/// Ticks of a log scale over `(lo, hi)` (both above 0), with their labels: 1, 2 and 5 times
/// the powers of ten inside it, thinned to the powers of ten where there are more than six;
/// where fewer than three fall inside, the ends and their geometric mean rounded inward to
/// as few significant digits as keep them apart.
pub fn log_ticks((lo, hi): (f64, f64)) -> Vec<(f64, String)> {
    let mut ticks = Vec::new();
    for e in lo.log10().floor() as i32..=hi.log10().ceil() as i32 {
        for m in [1.0, 2.0, 5.0] {
            // Read from its decimal form, so that 2e2 is 200 and not 200.00000000000003.
            let t: f64 = format!("{m}e{e}").parse().expect("a decimal");
            if t >= lo && t <= hi {
                ticks.push(t);
            }
        }
    }
    if ticks.len() > 6 {
        ticks.retain(|t| t.log10().fract().abs() < 1e-9);
    }
    if ticks.len() >= 3 {
        return ticks.into_iter().map(|t| (t, fmt(t))).collect();
    }
    for digits in 2..=15 {
        let round = |v: f64, f: fn(f64) -> f64| {
            let p = 10f64.powi(v.log10().floor() as i32 + 1 - digits);
            f(v / p) * p
        };
        let (a, b) = (round(lo, f64::ceil), round(hi, f64::floor));
        let mid = round((a * b).sqrt(), f64::round);
        if a < mid && mid < b {
            return [a, mid, b].into_iter().map(|t| (t, fmt_sig(t, digits as usize))).collect();
        }
    }
    vec![(lo, fmt_sig(lo, 3)), (hi, fmt_sig(hi, 3))]
}

/// The legend: only the classes present, with their shares of the free pixels, then the
/// markers.
pub fn legend_entries(world: &World, map: &BasinMap) -> Vec<(Key, String)> {
    let fractions = map.fractions();
    let share = |o: Outcome| fractions.iter().find(|(x, _)| *x == o).map_or(0.0, |(_, f)| *f);
    let free = map.free_pixels().max(1) as f64;
    let mut entries = Vec::new();
    let target = map.target_fraction();
    if target > 0.0 {
        entries.push((Key::Swatch(attractor_colour(0)), format!("target's basin  {}", percent(target))));
    }
    for a in map.attractors.iter().take(LISTED_ATTRACTORS) {
        let p = &a.position[..map.dim];
        let at: Vec<String> =
            p.iter().map(|v| fmt((100.0 * v).round() / 100.0).replacen('-', "\u{2212}", 1)).collect();
        let focus = if a.kind == Kind::StableFocus { ", focus" } else { "" };
        entries.push((
            Key::Swatch(attractor_colour(a.id)),
            format!("min {} ({}){focus}  {}", a.id, at.join(", "), percent(map.attractor_fraction(a))),
        ));
    }
    if map.attractors.len() > LISTED_ATTRACTORS {
        let rest: usize = map.attractors[LISTED_ATTRACTORS..].iter().map(|a| a.pixels).sum();
        entries.push((
            Key::Swatch(attractor_colour(LISTED_ATTRACTORS as u32 + 1)),
            format!(
                "{} more minima  {}",
                map.attractors.len() - LISTED_ATTRACTORS,
                percent(rest as f64 / map.free_pixels().max(1) as f64)
            ),
        ));
    }
    for o in [Outcome::Obstacle, Outcome::Boundary] {
        if share(o) > 0.0 {
            entries.push((Key::Swatch(failure_colour(o)), format!("{}  {}", o.name(), percent(share(o)))));
        }
    }
    let at_saddles = map.attractor.iter().filter(|&&a| a < -1).count();
    if at_saddles > 0 {
        entries.push((
            Key::Swatch(failure_colour(Outcome::Stalled)),
            format!("stalled at a saddle  {}", percent(at_saddles as f64 / free)),
        ));
    }
    // Trapped ends no equilibrium captures (`BasinMap::unexplained`), by outcome.
    for o in [Outcome::StepLimit, Outcome::Stalled] {
        let n = map
            .labels
            .iter()
            .zip(&map.attractor)
            .filter(|(l, a)| u32::from(**l) == o.code() && **a == -1)
            .count();
        if n > 0 {
            entries.push((
                Key::Swatch(failure_colour(o)),
                format!("{}, at no equilibrium  {}", o.name(), percent(n as f64 / free)),
            ));
        }
    }
    let (in_plane, meaning) = super::target_marker(world, &map.grid);
    entries.push((Key::Marker(if in_plane { Marker::Target } else { Marker::TargetProjection }), meaning));
    if !map.attractors.is_empty() {
        entries.push((Key::Marker(Marker::Minimum), "red square: a spurious stable equilibrium".into()));
    }
    entries
}

/// Draws the map and its legend, the target's basin shaded over the map's own `steps_range`.
pub fn basin_picture(world: &World, map: &BasinMap, title: &str, print: &Print) -> Result<Figure> {
    basin_picture_in(world, map, title, steps_range(map), print)
}

/// Paints each free pixel of `canvas` by where its flow ends: the target's basin on the blue
/// ramp by its steps over `steps`, each spurious attractor's in its hue, every other outcome
/// in its colour. The explorer's raster is this painting alone.
pub fn paint_basins(canvas: &mut Canvas, map: &BasinMap, steps: (f64, f64)) {
    let picture_steps = map.picture_steps();
    canvas.paint(|i| {
        let a = map.attractor[i];
        if a == 0 {
            target_ramp(shade(picture_steps[i], steps))
        } else if a > 0 {
            attractor_colour(a as u32)
        } else {
            let o = Outcome::from_code(u32::from(map.labels[i])).unwrap_or(Outcome::StepLimit);
            failure_colour(o)
        }
    });
}

/// `basin_picture` with the target basin shaded over a given range of steps, for panels
/// compared on one scale.
pub fn basin_picture_in(
    world: &World,
    map: &BasinMap,
    title: &str,
    steps: (f64, f64),
    print: &Print,
) -> Result<Figure> {
    let mut canvas = Canvas::new(world, &map.grid, print);
    paint_basins(&mut canvas, map, steps);
    for a in &map.attractors {
        canvas.marker(Marker::Minimum, canvas.to_px(&a.position));
    }
    super::draw_target(&mut canvas, world);
    let mut legend = Legend::for_canvas(&canvas);
    legend.entries(&legend_entries(world, map));
    if map.attractor.contains(&0) {
        legend.space(0.6);
        legend.line(STEPS_CAPTION);
        let (lo, hi) = (steps.0.ln(), steps.1.ln());
        let ticks: Vec<(f64, String)> =
            log_ticks(steps).into_iter().map(|(v, label)| ((v.ln() - lo) / (hi - lo), label)).collect();
        legend.horizontal_bar(&target_ramp, 14.0, &ticks);
    }
    super::axes::panel(&canvas, &legend, title, print)
}
