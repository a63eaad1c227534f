//! A basin map's files: the arrays `--npy PREFIX` writes with their manifest, and the JSON
//! summary every map command prints or writes.

use navfield_analysis::basin::{Attractor, BasinMap, saddle_code};
use navfield_engine::grid::Grid;

use crate::error::Result;
use crate::output::{OutputSet, encode_npy};
use crate::provenance::{Provenance, field_record, flow_record};
use crate::render::colormap::STEPS_RANGE_KEY;

/// The grid as outputs record it: box, resolution, axes, origin (`dim` numbers) and the
/// pixel-centre rule.
pub fn grid_record(grid: &Grid, dim: usize) -> serde_json::Value {
    let axis = |a: usize| ["x", "y", "z"][a];
    serde_json::json!({
        "box": [grid.u_range.0, grid.u_range.1, grid.v_range.0, grid.v_range.1],
        "resolution": [grid.width, grid.height],
        "axes": [axis(grid.axes.0), axis(grid.axes.1)],
        "origin": &grid.origin[..dim],
        "pixel_centers": "pixel (col, row) is the start u = umin + (col + 0.5)(umax - umin)/W, v = vmax - (row + 0.5)(vmax - vmin)/H; row 0 is the top (largest v); the other coordinates are those of origin",
    })
}

/// The files `--npy PREFIX` writes: the five arrays and their manifest.
pub fn npy_files(prefix: &str) -> [std::path::PathBuf; 6] {
    ["labels.npy", "attractor.npy", "steps.npy", "final.npy", "computed.npy", "manifest.json"]
        .map(|what| std::path::PathBuf::from(format!("{prefix}.{what}")))
}

/// The arrays of a map's `--npy PREFIX`, in the order of `npy_files`, with their dtypes.
pub const ARRAYS: [(&str, &str); 5] = [
    ("labels", "uint8"),
    ("attractor", "int32"),
    ("steps", "uint32"),
    ("final", "float32"),
    ("computed", "uint8"),
];

/// The shape of array `name` of `map`: H x W, and H x W x n for the end points.
fn array_shape(map: &BasinMap, name: &str) -> Vec<u64> {
    let (h, w) = (u64::from(map.grid.height), u64::from(map.grid.width));
    if name == "final" { vec![h, w, map.dim as u64] } else { vec![h, w] }
}

/// Writes array `name` of `map` (one of `ARRAYS`) as the `.npy` bytes `--npy` writes: the
/// one encoding of a map's arrays, for files and for the explorer's answers alike.
pub fn encode_array(map: &BasinMap, name: &str, w: &mut dyn std::io::Write) -> std::io::Result<()> {
    let shape = array_shape(map, name);
    match name {
        "labels" => encode_npy(w, map.labels.iter().copied(), &shape),
        "attractor" => encode_npy(w, map.attractor.iter().copied(), &shape),
        "steps" => encode_npy(w, map.steps.iter().copied(), &shape),
        "final" => encode_npy(w, map.finals.iter().copied(), &shape),
        "computed" => encode_npy(w, map.computed_flags(), &shape),
        _ => Err(std::io::Error::other(format!("a basin map has no array '{name}'"))),
    }
}

/// Refuses an array name that is not one of `ARRAYS`, naming those there are.
pub fn check_array_name(name: &str) -> Result<()> {
    if ARRAYS.iter().any(|(n, _)| *n == name) {
        return Ok(());
    }
    let names: Vec<&str> = ARRAYS.iter().map(|(n, _)| *n).collect();
    Err(crate::error::Error::input(format!(
        "array '{}': a basin map's arrays are {}",
        navfield_math::text::printable(name),
        names.join(", ")
    )))
}

/// Stages `PREFIX.labels.npy` (u8, H x W), `PREFIX.attractor.npy` (i32),
/// `PREFIX.steps.npy` (u32), `PREFIX.final.npy` (f32, H x W x n), `PREFIX.computed.npy`
/// (u8: 1 where the pixel's own flow was run, 0 where a refined map inherited its label;
/// see `refine`), row 0 at the top, and `PREFIX.manifest.json`: the summary (with
/// `record`, what made the map) and each array's file, dtype, shape and SHA-256. All must
/// have been declared.
pub fn stage_npy(map: &BasinMap, outputs: &mut OutputSet, prefix: &str, record: Provenance) -> Result<()> {
    let files = npy_files(prefix);
    let mut arrays = serde_json::Map::new();
    for (i, (name, dtype)) in ARRAYS.iter().enumerate() {
        let sha256 = outputs.write_hashed(&files[i], |w| encode_array(map, name, w))?;
        let file = files[i].file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
        arrays.insert(
            (*name).to_string(),
            serde_json::json!({ "file": file, "dtype": dtype, "shape": array_shape(map, name), "sha256": sha256 }),
        );
    }
    let manifest = summary(map, record.with("output", "basin arrays").with("arrays", arrays))?;
    outputs.write_json(&files[5], &manifest)
}

/// The summary of a map drawn with its target basin shaded over `steps`: `summary` with the
/// range recorded (`steps_range`, which `--scale-from` reads back).
pub fn picture_summary(map: &BasinMap, record: Provenance, steps: (f64, f64)) -> Result<serde_json::Value> {
    let mut s = summary(map, record)?;
    s[STEPS_RANGE_KEY] = serde_json::json!([steps.0, steps.1]);
    Ok(s)
}

/// The JSON summary: `record` (version, command, world: see `provenance`), the field and
/// flow parameters, the backend, the grid, timing, fractions, the attractors and saddles
/// trapped pixels are attributed to with the rule and its counts (`trapped`), the basin
/// entropy, how the map was refined (`null` when every pixel was computed) and the known
/// equilibria its agents stopped at (`null` for none).
pub fn summary(map: &BasinMap, record: Provenance) -> Result<serde_json::Value> {
    let g = &map.grid;
    let fractions: serde_json::Map<String, serde_json::Value> =
        map.fractions().into_iter().map(|(o, f)| (o.name().to_string(), f.into())).collect();
    let list = |list: &[Attractor], code: &dyn Fn(u32) -> i32| -> Vec<serde_json::Value> {
        list.iter()
            .map(|a| {
                serde_json::json!({
                    "id": a.id,
                    "code": code(a.id),
                    "position": &a.position[..map.dim],
                    "type": a.kind.name(),
                    "capture_radius": a.capture,
                    "fraction": map.attractor_fraction(a),
                    "pixels": a.pixels,
                })
            })
            .collect()
    };
    let trapped = serde_json::json!({
        "rule": TRAPPED_RULE,
        "target_basin_fraction": map.target_fraction(),
        "step_limit_relabelled_stalled": map.relabelled,
        "unexplained": map.unexplained,
        "search": map.search.as_ref().map(|s| serde_json::json!({
            "seeds": s.seeds,
            "trapped_cluster_seeds": s.cluster_seeds,
            "equilibria": s.equilibria,
        })),
    });
    let entropy = map.basin_entropy()?.record();
    Ok(record
        .extend(field_record(&map.field))
        .extend(flow_record(&map.flow))
        .extend(serde_json::json!({
            "backend": map.backend,
            "backend_identity": map.backend_identity,
            "grid": grid_record(g, map.dim),
            "wall_seconds": map.wall_seconds,
            "agent_steps": map.agent_steps(),
            "pixels": map.labels.len(),
            "free_pixels": map.free_pixels(),
            "fractions": fractions,
            "attractors": list(&map.attractors, &|id| id as i32),
            "saddles": list(&map.saddles, &saddle_code),
            "trapped": trapped,
            "basin_entropy": entropy,
            "refinement": map.refinement.as_ref().map(|r| r.record()),
            "stop_at_equilibria": map.stops.as_ref().map(|s| s.record(map.dim, map.flow.tol)),
        }))
        // The picture's shading range by its own rule; a caller that draws over another
        // range (`stage_map`) records that one in its place.
        .with(STEPS_RANGE_KEY, <[f64; 2]>::from(crate::render::basin::steps_range(map)).to_vec())
        .value())
}

/// How a map's trapped pixels are attributed, as its summary states it.
pub const TRAPPED_RULE: &str = "a pixel whose flow ends stalled or at the step limit belongs to the nearest equilibrium of the field whose capture radius holds its end point: max(5 eta, twice the radius of the discrete orbit the flow settles on around a stable one); it is then labelled stalled, with attractor code 0 (the target), the attractor's id, or the saddle's code (-1 - id); a trapped end near no equilibrium keeps its outcome with attractor -1 and counts as unexplained";
