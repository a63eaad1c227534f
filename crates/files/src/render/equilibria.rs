//! Equilibria over a map: the target as everywhere, stable spurious equilibria as red squares
//! (the paper's marker), saddles as triangles, unstable and degenerate ones as diamonds; in a
//! 3-D slice only those in the picture's plane.

use super::canvas::{Canvas, Marker};
use super::legend::Key;
use navfield_analysis::equilibria::{EquilibriumSet, Kind};

/// How far off the plane (relative to the workspace radius) an equilibrium still lies in it.
const IN_PLANE: f64 = 1e-9;

/// The marker an equilibrium of `kind` is drawn with (the target has its own).
fn marker(kind: Kind) -> Marker {
    match kind {
        Kind::StableNode | Kind::StableFocus => Marker::Minimum,
        Kind::Saddle => Marker::Saddle,
        Kind::UnstableNode | Kind::UnstableFocus => Marker::Source,
        Kind::Degenerate => Marker::Degenerate,
    }
}

/// Draws the non-target equilibria of `set` that lie in the canvas's plane. `potential` names
/// them as critical points of the navigation function (minima, saddles, maxima) rather than
/// as equilibria of the flow. Returns the legend's entries for the markers drawn, with counts.
pub fn draw_equilibria(
    canvas: &mut Canvas,
    set: &EquilibriumSet,
    radius: f64,
    potential: bool,
) -> Vec<(Key, String)> {
    let grid = canvas.grid;
    let fixed = (0..set.dim).find(|&a| a != grid.axes.0 && a != grid.axes.1);
    let in_plane = |p: &[f64; 3]| fixed.is_none_or(|a| (p[a] - grid.origin[a]).abs() <= IN_PLANE * radius);
    let mut drawn: Vec<(Marker, usize)> = Vec::new();
    let mut off_plane = 0;
    for e in set.equilibria.iter().filter(|e| !e.target) {
        if !in_plane(&e.position) {
            off_plane += 1;
            continue;
        }
        let m = marker(e.kind);
        canvas.marker(m, canvas.to_px(&e.position));
        match drawn.iter_mut().find(|(d, _)| *d == m) {
            Some((_, n)) => *n += 1,
            None => drawn.push((m, 1)),
        }
    }
    let name = |m: Marker| match (m, potential) {
        (Marker::Minimum, true) => "red square: a spurious minimum",
        (Marker::Minimum, false) => "red square: a stable spurious equilibrium",
        (Marker::Saddle, _) => "white triangle: a saddle",
        (Marker::Source, true) => "white diamond: a maximum",
        (Marker::Source, false) => "white diamond: an unstable equilibrium",
        _ => "grey diamond: a degenerate equilibrium",
    };
    let order = [Marker::Minimum, Marker::Saddle, Marker::Source, Marker::Degenerate];
    let mut entries: Vec<(Key, String)> = order
        .iter()
        .filter_map(|m| drawn.iter().find(|(d, _)| d == m))
        .map(|&(m, n)| (Key::Marker(m), format!("{} ({n})", name(m))))
        .collect();
    if off_plane > 0 {
        entries.push((Key::Blank, format!("{off_plane} more off this plane, not drawn")));
    }
    entries
}
