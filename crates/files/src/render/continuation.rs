//! `navfield continue --plot`: how the equilibria and their basins move with k. Beside each
//! other: the basin fractions against k as stacked areas, one colour per stable branch (the
//! basin-fraction curves of Attractors.jl) and one per outcome of the starts in no stable
//! branch's basin, where basin maps were computed; and the bifurcation diagram, each
//! branch's distance to the target against k coloured by its type, with births and deaths
//! and the critical k marked. Drawn by `chart`, in points for the print.

use std::path::Path;

use image::Rgb;

use super::chart::{Layout, Legends, Mark, Panel, Plot, Style, dashed_line, ring};
use super::colormap::{EDGE, LISTED_ATTRACTORS, MINIMUM, attractor_colour, failure_colour};
use super::formats::write_figure;
use super::print::Print;
use super::svg::{Figure, Svg};
use crate::error::Result;
use crate::output::OutputSet;
use navfield_analysis::continuation::{Basin, Continuation, CriticalK};
use navfield_analysis::equilibria::Kind;
use navfield_math::flow::Outcome;
use navfield_math::numbers::fmt_sig;

/// The bifurcation diagram's colours by type.
fn type_colour(kind: Kind, target: bool) -> Rgb<u8> {
    match kind {
        _ if target => attractor_colour(0),
        Kind::StableNode | Kind::StableFocus => MINIMUM,
        Kind::Saddle => EDGE,
        Kind::UnstableNode | Kind::UnstableFocus => Rgb([204, 121, 167]),
        Kind::Degenerate => Rgb([150, 150, 150]),
    }
}

fn type_name(kind: Kind) -> &'static str {
    match kind {
        Kind::StableNode | Kind::StableFocus => "stable (spurious)",
        Kind::Saddle => "saddle",
        Kind::UnstableNode | Kind::UnstableFocus => "unstable",
        Kind::Degenerate => "degenerate",
    }
}

/// What an outcome's area holds, for the legend: the outcome's name as the files write it.
fn outcome_label(o: Outcome) -> String {
    let what = match o {
        Outcome::Boundary => ": left the workspace",
        Outcome::Obstacle => ": collided",
        Outcome::StepLimit => ": out of steps",
        Outcome::Stalled => ": stopped in no basin",
        _ => "",
    };
    format!("{}{what}", o.name())
}

/// One stacked area: its share of the free starts at each k, its colour and its label.
struct Band {
    fractions: Vec<f64>,
    colour: Rgb<u8>,
    label: String,
}

/// "1", "1 and 2", "1, 2 and 3".
fn listed(ids: &[u32]) -> String {
    let names: Vec<String> = ids.iter().map(u32::to_string).collect();
    match names.split_last() {
        Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
        _ => names.join(""),
    }
}

/// Each outcome's share of the free starts at each k among the starts in no stable
/// branch's basin, from the tipping counts (every free start of two consecutive maps, by
/// its basin at each): at each k but the last as a pair's lower k, at the last as the last
/// pair's higher. `None` without tipping counts (a single map).
fn outcome_fractions(c: &Continuation) -> Option<Vec<(Outcome, Vec<f64>)>> {
    let tipping = c.tipping.as_ref().filter(|t| !t.is_empty())?;
    let n = c.ks.len();
    let mut totals = vec![0usize; n];
    let mut counts: Vec<(Outcome, Vec<usize>)> = Vec::new();
    for t in tipping {
        for (k, basin) in [(t.k_index, t.from), (t.k_index + 1, t.to)] {
            // Each start counted once per k: as a lower k, or at the last k as the higher.
            if k != t.k_index && k != n - 1 {
                continue;
            }
            totals[k] += t.pixels;
            if let Basin::Outcome(o) = basin {
                let at = match counts.iter().position(|(x, _)| *x == o) {
                    Some(at) => at,
                    None => {
                        counts.push((o, vec![0; n]));
                        counts.len() - 1
                    }
                };
                counts[at].1[k] += t.pixels;
            }
        }
    }
    counts.sort_by_key(|(o, _)| Outcome::ALL.iter().position(|x| x == o));
    Some(
        counts
            .into_iter()
            .map(|(o, v)| (o, v.iter().zip(&totals).map(|(p, t)| *p as f64 / (*t).max(1) as f64).collect()))
            .collect(),
    )
}

/// The stacked areas from the bottom: the target's basin, each stable branch's in order of
/// id (those past the palette's hues in one shared area), then each outcome's.
fn bands(c: &Continuation) -> Vec<Band> {
    let n = c.ks.len();
    let fractions = |i: usize| {
        let mut f = vec![0.0; n];
        for p in &c.branches[i].points {
            f[p.k_index] = p.basin_fraction.unwrap_or(0.0);
        }
        f
    };
    let mut out = Vec::new();
    let (mut rank, mut rest, mut rest_ids) = (0u32, vec![0.0; n], Vec::new());
    for (i, b) in c.branches.iter().enumerate() {
        if !b.points.iter().any(|p| p.basin_fraction.is_some()) {
            continue;
        }
        let f = fractions(i);
        if b.target {
            out.push(Band { fractions: f, colour: attractor_colour(0), label: "target".into() });
            continue;
        }
        rank += 1;
        if rank as usize > LISTED_ATTRACTORS {
            rest.iter_mut().zip(&f).for_each(|(r, x)| *r += x);
            rest_ids.push(b.id);
            continue;
        }
        // A stable branch whose basin holds no start at this resolution is still listed.
        let empty = if f.iter().all(|x| *x == 0.0) { " (no start at this --res)" } else { "" };
        out.push(Band {
            fractions: f,
            colour: attractor_colour(rank),
            label: format!("branch {}{empty}", b.id),
        });
    }
    if !rest_ids.is_empty() {
        out.push(Band {
            fractions: rest,
            colour: attractor_colour(LISTED_ATTRACTORS as u32 + 1),
            label: format!("branches {}", listed(&rest_ids)),
        });
    }
    match outcome_fractions(c) {
        Some(outcomes) => out.extend(outcomes.into_iter().map(|(o, fractions)| Band {
            fractions,
            colour: failure_colour(o),
            label: outcome_label(o),
        })),
        None => {
            // A single map has no tipping counts: the boundary's share is known, the rest
            // only as a whole.
            let used: Vec<f64> = (0..n).map(|k| out.iter().map(|b| b.fractions[k]).sum()).collect();
            let lost = c.boundary_fractions.clone().unwrap_or_else(|| vec![0.0; n]);
            let others = used.iter().zip(&lost).map(|(u, l)| (1.0 - u - l).max(0.0)).collect();
            let rest = [
                (lost, failure_colour(Outcome::Boundary), outcome_label(Outcome::Boundary)),
                (others, failure_colour(Outcome::StepLimit), "obstacle, step-limit or stalled".into()),
            ];
            out.extend(
                rest.into_iter()
                    .filter(|(f, _, _)| f.iter().any(|x| *x > 0.0))
                    .map(|(fractions, colour, label)| Band { fractions, colour, label }),
            );
        }
    }
    out
}

/// How far `p` lies from the target, in the world's dimensions.
fn distance(c: &Continuation, target: [f64; 3], p: &[f64; 3]) -> f64 {
    (0..c.dim).map(|d| (p[d] - target[d]).powi(2)).sum::<f64>().sqrt()
}

fn k_range(c: &Continuation) -> (f64, f64) {
    let (a, b) = (c.ks[0], c.ks[c.ks.len() - 1]);
    let pad = if b > a { 0.02 * (b - a) } else { 1.0 };
    (a - pad, b + pad)
}

/// The x positions of the scanned ks: a single k gets a column of its own width.
fn area_xs(c: &Continuation) -> Vec<(f64, f64)> {
    match c.ks.as_slice() {
        [k] => vec![(k - 0.3, k + 0.3)],
        ks => ks.iter().map(|k| (*k, *k)).collect(),
    }
}

/// The stacked areas, each the band between its lower and upper sums.
fn draw_fractions(c: &Continuation, bands: &[Band], plot: &Plot, st: &Style) -> Svg {
    let mut svg = Svg::new();
    let xs = area_xs(c);
    let mut below = vec![0.0; c.ks.len()];
    for band in bands {
        let top: Vec<f64> = below.iter().zip(&band.fractions).map(|(a, b)| a + b).collect();
        if band.fractions.iter().any(|f| *f > 0.0) {
            let mut outline: Vec<(f64, f64)> = Vec::new();
            for (k, (x0, x1)) in xs.iter().enumerate() {
                outline.push(plot.at((*x0, top[k])));
                outline.push(plot.at((*x1, top[k])));
            }
            for (k, (x0, x1)) in xs.iter().enumerate().rev() {
                outline.push(plot.at((*x1, below[k])));
                outline.push(plot.at((*x0, below[k])));
            }
            // Outlined in its own colour so that no seam shows between neighbours.
            svg.polygon(&outline, band.colour, Some((band.colour, 0.3 * st.unit)));
        }
        below = top;
    }
    svg
}

/// The order of the types in the diagram's legend.
const TYPES: [Kind; 6] = [
    Kind::StableNode,
    Kind::StableFocus,
    Kind::Saddle,
    Kind::UnstableNode,
    Kind::UnstableFocus,
    Kind::Degenerate,
];

/// The diagram's legend: the target, each type drawn, births and deaths, k*.
fn branch_legend(c: &Continuation) -> Vec<(Mark, String)> {
    let mut legend: Vec<(Mark, String)> = Vec::new();
    if c.branches.iter().any(|b| b.target) {
        legend.push((
            Mark::Line { colour: type_colour(Kind::StableNode, true), dashed: false, dot: true },
            "target".into(),
        ));
    }
    for kind in TYPES {
        let name = type_name(kind);
        let drawn = c.branches.iter().any(|b| !b.target && b.points.iter().any(|p| p.kind == kind));
        if drawn && !legend.iter().any(|(_, n)| n == name) {
            legend.push((
                Mark::Line { colour: type_colour(kind, false), dashed: false, dot: true },
                name.into(),
            ));
        }
    }
    if c.branches.iter().any(|b| b.born.is_some() || b.died.is_some()) {
        legend.push((Mark::Ring(EDGE), "birth or death (bisected k)".into()));
    }
    if let CriticalK::At(k) = c.critical_k {
        legend
            .push((Mark::Line { colour: EDGE, dashed: true, dot: false }, format!("k* = {}", fmt_sig(k, 6))));
    }
    legend
}

/// The bifurcation diagram: each branch's distance to the target, births and deaths, k*.
fn draw_branches(c: &Continuation, target: [f64; 3], plot: &Plot, st: &Style) -> Svg {
    let distance = |p: &[f64; 3]| distance(c, target, p);
    let mut svg = Svg::new();
    for b in &c.branches {
        // One line per run of scanned k values of one type.
        let mut k = 0;
        while k < b.points.len() {
            let kind = b.points[k].kind;
            let mut end = k;
            while end + 1 < b.points.len() && b.points[end + 1].kind == kind {
                end += 1;
            }
            let colour = type_colour(kind, b.target);
            let run: Vec<(f64, f64)> =
                b.points[k..=end].iter().map(|p| plot.at((c.ks[p.k_index], distance(&p.position)))).collect();
            svg.polylines(std::slice::from_ref(&run), st.data_line(), colour);
            for p in &run {
                svg.circle(*p, 0.8 * st.dot_radius(), colour, None);
            }
            k = end + 1;
        }
    }
    // Births and deaths, bisected: an open circle where the branch meets its partner, over
    // the lines.
    for b in &c.branches {
        for (at, point) in [(b.born, b.points.first()), (b.died, b.points.last())] {
            if let (Some(kb), Some(p)) = (at, point) {
                ring(&mut svg, plot.at((kb, distance(&p.position))), type_colour(p.kind, b.target), st);
            }
        }
    }
    if let CriticalK::At(k) = c.critical_k {
        let (x, _) = plot.at((k, 0.0));
        dashed_line(&mut svg, (x, plot.top), (x, plot.top + plot.height), 0.8 * st.data_line(), EDGE, st);
    }
    svg
}

/// The continuation's figure for `print`: the basin fractions beside the bifurcation
/// diagram where basin maps were computed, else the diagram alone.
pub fn figure(c: &Continuation, target: [f64; 3], title: &str, print: &Print) -> Figure {
    let with_fractions = c.branches.iter().any(|b| b.points.iter().any(|p| p.basin_fraction.is_some()));
    let distance = |p: &[f64; 3]| distance(c, target, p);
    let top = c
        .branches
        .iter()
        .flat_map(|b| b.points.iter().map(|p| distance(&p.position)))
        .fold(0.0f64, f64::max)
        .max(1e-9);
    let k_axis = k_range(c);
    let diagram = Panel {
        title: "equilibria".into(),
        x_name: "k".into(),
        y_name: "distance to the target".into(),
        x: k_axis,
        // A little room below 0, so that the target's branch is not hidden by the frame.
        y: (-0.03 * top, 1.05 * top),
        whole_x: false,
    };
    let shares = Panel {
        title: "basin fractions".into(),
        x_name: "k".into(),
        y_name: "share of free starts".into(),
        x: k_axis,
        y: (0.0, 1.0),
        whole_x: false,
    };
    let st = Style::of(print);
    let bands = if with_fractions { bands(c) } else { Vec::new() };
    let (panels, legends) = if with_fractions {
        let shares_legend = bands.iter().rev().map(|b| (Mark::Area(b.colour), b.label.clone())).collect();
        (vec![shares, diagram], vec![shares_legend, branch_legend(c)])
    } else {
        (vec![diagram], vec![branch_legend(c)])
    };
    let layout = Layout::row(print, Some(title), &panels, Legends::Each(legends), 0.8);
    let mut data = Vec::new();
    if with_fractions {
        data.push(draw_fractions(c, &bands, &layout.plots[0], &st));
    }
    data.push(draw_branches(c, target, layout.plots.last().expect("a panel"), &st));
    layout.finish(data)
}

/// Stages the continuation's plot at `path` (declared before) in the format its extension
/// names, laid out for `print`, with `provenance` in its metadata. `target` is the world's
/// target, padded to 3-D.
pub fn plot_continuation(
    outputs: &mut OutputSet,
    path: &Path,
    c: &Continuation,
    target: [f64; 3],
    title: &str,
    print: &Print,
    provenance: &serde_json::Value,
) -> Result<()> {
    write_figure(outputs, path, &figure(c, target, title, print), print, provenance)
}
