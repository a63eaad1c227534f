//! A basin map's tiles on disk (see `navfield_analysis::tiles`): the arrays and manifest a
//! tile writes, and `merge_tiles`, which joins a complete set of bands into the map one
//! machine computes, refusing anything but a complete, consistent, unaltered set.

use std::collections::BTreeMap;
use std::path::PathBuf;

use navfield_analysis::basin::BasinMap;
use navfield_analysis::stops::StopPoints;
use navfield_analysis::tiles::{BandArrays, BasinTile, Tile, check_band};
use navfield_engine::Grid;
use navfield_math::field::{Field, FieldKind};
use navfield_math::flow::FlowParams;
use navfield_math::world::World;
use serde::Deserialize;

use crate::error::{Error, Result};
use crate::maps::grid_record;
use crate::output::{OutputSet, file_sha256};
use crate::provenance::{Provenance, VERSION, field_record, flow_record, sha256_hex, world_record};

/// What a tile's manifest says it is; a merge takes only these.
const TILE_OUTPUT: &str = "basin tile";

/// The files a tile writes under `PREFIX`: its four arrays and their manifest.
pub fn tile_files(prefix: &str) -> [PathBuf; 5] {
    ["labels.npy", "steps.npy", "obstacle.npy", "final.npy", "manifest.json"]
        .map(|what| PathBuf::from(format!("{prefix}.{what}")))
}

/// The arrays of one tile, their dtypes as numpy names them, and their element types in the
/// `.npy` header.
const ARRAYS: [(&str, &str, &str); 4] = [
    ("labels", "uint8", "|u1"),
    ("steps", "uint32", "<u4"),
    ("obstacle", "uint32", "<u4"),
    ("final", "float32", "<f4"),
];

/// Stages `PREFIX.labels.npy` (u8), `PREFIX.steps.npy` (u32), `PREFIX.obstacle.npy` (u32,
/// 4294967295 for none), `PREFIX.final.npy` (f32, rows x W x n), each the band's rows x W,
/// and `PREFIX.manifest.json`: `record` (which must hold the world, as
/// `provenance::world_record`) with the world's TOML, the field, flow, backend, the full
/// grid, the tile and its rows, and each array's file, dtype, shape and SHA-256: all a
/// merge needs to refuse tiles of different maps. All must have been declared.
pub fn stage_tile(
    tile: &BasinTile,
    outputs: &mut OutputSet,
    prefix: &str,
    record: Provenance,
    world: &World,
) -> Result<()> {
    let files = tile_files(prefix);
    let (h, w) = (u64::from(tile.rows.end - tile.rows.start), u64::from(tile.grid.width));
    let shapes = [vec![h, w], vec![h, w], vec![h, w], vec![h, w, tile.dim as u64]];
    let hashes = [
        outputs.write_npy(&files[0], &tile.labels, &shapes[0])?,
        outputs.write_npy(&files[1], &tile.steps, &shapes[1])?,
        outputs.write_npy(&files[2], &tile.obstacle, &shapes[2])?,
        outputs.write_npy(&files[3], &tile.finals, &shapes[3])?,
    ];
    let arrays: serde_json::Map<String, serde_json::Value> = ARRAYS
        .iter()
        .enumerate()
        .map(|(i, (name, dtype, _))| {
            let file = files[i].file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
            (
                (*name).to_string(),
                serde_json::json!({ "file": file, "dtype": dtype, "shape": shapes[i], "sha256": hashes[i] }),
            )
        })
        .collect();
    let manifest = record
        .with("output", TILE_OUTPUT)
        .with("world_toml", world.to_toml())
        .extend(field_record(&tile.field))
        .extend(flow_record(&tile.flow))
        .extend(serde_json::json!({
            "backend": tile.backend,
            "backend_identity": tile.backend_identity,
            "grid": grid_record(&tile.grid, tile.dim),
            "tile": { "index": tile.tile.index, "count": tile.tile.count, "rows": [tile.rows.start, tile.rows.end] },
            "stop_at_equilibria": tile.stops.as_ref().map(|s| s.record(tile.dim, tile.flow.tol)),
            "wall_seconds": tile.wall_seconds,
            "agent_steps": tile.steps.iter().map(|&s| u64::from(s)).sum::<u64>(),
            "arrays": arrays,
        }))
        .value();
    outputs.write_json(&files[4], &manifest)
}

#[derive(Deserialize)]
struct WorldRef {
    source: String,
    sha256: String,
}

#[derive(Deserialize)]
struct GridRef {
    #[serde(rename = "box")]
    bounds: [f64; 4],
    resolution: [u32; 2],
    axes: [String; 2],
    origin: Vec<f64>,
}

#[derive(Deserialize)]
struct ArrayRef {
    dtype: String,
    shape: Vec<u64>,
    sha256: String,
}

#[derive(Deserialize)]
struct TileRef {
    index: u32,
    count: u32,
    rows: [u32; 2],
}

/// A tile's manifest, as far as a merge reads it.
#[derive(Deserialize)]
struct TileManifest {
    navfield: String,
    world: WorldRef,
    world_toml: String,
    field: FieldKind,
    k: f64,
    outer_barrier: bool,
    eta: f64,
    eps: f64,
    max_steps: u32,
    tol: f64,
    stall_detection: bool,
    /// `StopPoints::record`; absent or null: none.
    #[serde(default)]
    stop_at_equilibria: serde_json::Value,
    backend: String,
    backend_identity: String,
    grid: GridRef,
    tile: TileRef,
    wall_seconds: f64,
    agent_steps: u64,
    arrays: BTreeMap<String, ArrayRef>,
}

impl TileManifest {
    fn read(prefix: &str) -> Result<TileManifest> {
        let path = tile_files(prefix)[4].clone();
        if !path.exists() {
            return Err(Error::input(format!(
                "{prefix}: no tile manifest {} (made by basin --tile)",
                path.display()
            )));
        }
        let value: serde_json::Value = serde_json::from_str(&crate::input::read_text(&path)?)
            .map_err(|e| Error::input(format!("{}: not JSON ({e})", path.display())))?;
        let output = value.get("output").and_then(|o| o.as_str()).unwrap_or("");
        if output != TILE_OUTPUT {
            return Err(Error::input(format!(
                "{}: the manifest of '{output}', not of a tile: only tiles (basin --tile) merge",
                path.display()
            )));
        }
        serde_json::from_value(value)
            .map_err(|e| Error::input(format!("{}: not a basin tile manifest ({e})", path.display())))
    }

    /// What differs between the maps two manifests are tiles of, one phrase each, `self`
    /// first: everything that decides the pixels, and the tile count.
    fn differences(&self, other: &TileManifest) -> Vec<String> {
        let mut d = Vec::new();
        let mut cmp = |what: &str, a: String, b: String| {
            if a != b {
                d.push(format!("{what} {a} against {b}"));
            }
        };
        cmp("navfield version", self.navfield.clone(), other.navfield.clone());
        cmp("world sha256", self.world.sha256.clone(), other.world.sha256.clone());
        cmp("field", self.field.name().into(), other.field.name().into());
        cmp("k", format!("{:?}", self.k), format!("{:?}", other.k));
        cmp("outer barrier", self.outer_barrier.to_string(), other.outer_barrier.to_string());
        cmp("eta", format!("{:?}", self.eta), format!("{:?}", other.eta));
        cmp("eps", format!("{:?}", self.eps), format!("{:?}", other.eps));
        cmp("max-steps", self.max_steps.to_string(), other.max_steps.to_string());
        cmp("tol", format!("{:?}", self.tol), format!("{:?}", other.tol));
        cmp("stall detection", self.stall_detection.to_string(), other.stall_detection.to_string());
        cmp("stop at equilibria", self.stop_at_equilibria.to_string(), other.stop_at_equilibria.to_string());
        cmp("backend", format!("'{}'", self.backend_identity), format!("'{}'", other.backend_identity));
        cmp("box", format!("{:?}", self.grid.bounds), format!("{:?}", other.grid.bounds));
        cmp("resolution", format!("{:?}", self.grid.resolution), format!("{:?}", other.grid.resolution));
        cmp("axes", self.grid.axes.join(""), other.grid.axes.join(""));
        cmp("origin", format!("{:?}", self.grid.origin), format!("{:?}", other.grid.origin));
        cmp("tile count", self.tile.count.to_string(), other.tile.count.to_string());
        d
    }

    fn grid(&self) -> Result<Grid> {
        let axis = |a: &str| ["x", "y", "z"].iter().position(|&n| n == a);
        let (Some(a0), Some(a1)) = (axis(&self.grid.axes[0]), axis(&self.grid.axes[1])) else {
            return Err(Error::input(format!("the grid's axes {:?} are not two of x, y, z", self.grid.axes)));
        };
        let mut origin = [0.0; 3];
        for (o, v) in origin.iter_mut().zip(&self.grid.origin) {
            *o = *v;
        }
        let [u0, u1, v0, v1] = self.grid.bounds;
        let g = Grid {
            origin,
            axes: (a0, a1),
            u_range: (u0, u1),
            v_range: (v0, v1),
            width: self.grid.resolution[0],
            height: self.grid.resolution[1],
        };
        g.check()?;
        Ok(g)
    }
}

/// A merged map, with what its outputs record.
pub struct MergedBasin {
    /// The whole map, its spurious attractors numbered over every pixel as one machine's
    /// run numbers them.
    pub map: BasinMap,
    /// The world, read back from the first tile's manifest (its TOML, checked against the
    /// recorded SHA-256).
    pub world: World,
    /// Where the first tile read the world from.
    pub world_source: String,
    /// One record per tile merged: its prefix, tile and rows, and its manifest's SHA-256.
    pub parts: Vec<serde_json::Value>,
}

/// Reads one of a tile's arrays (`ARRAYS[which]`), refusing a file that is not the one its
/// manifest describes: every fact the manifest states of it (dtype, shape, SHA-256) must be
/// the file's (its name may differ: a tile's files may be renamed as a set), and the header's dtype and shape those of the band's rows.
fn read_array<T: npyz::Deserialize + Copy>(
    prefix: &str,
    which: usize,
    m: &TileManifest,
    expected: &[u64],
) -> Result<Vec<T>> {
    let (name, dtype, descr) = ARRAYS[which];
    let path = &tile_files(prefix)[which];
    let shown = path.display();
    let a = m.arrays.get(name).ok_or_else(|| {
        Error::input(format!(
            "{}: the tile's manifest lists no '{name}' array",
            tile_files(prefix)[4].display()
        ))
    })?;
    let stated = |fact: &str, said: String, is: String| {
        Error::input(format!("{shown}: the tile's manifest states {fact} {said}, the file's is {is}"))
    };
    if a.dtype != dtype {
        return Err(stated("dtype", a.dtype.clone(), dtype.to_string()));
    }
    if a.shape != expected {
        return Err(stated("shape", format!("{:?}", a.shape), format!("{expected:?} (its rows of the map)")));
    }
    if !path.exists() {
        return Err(Error::input(format!("{shown}: missing (the tile's manifest lists it)")));
    }
    if file_sha256(path)? != a.sha256 {
        return Err(Error::input(format!(
            "{shown}: its SHA-256 does not match the tile's manifest (changed since it was written)"
        )));
    }
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let size = file.metadata().map_err(|e| Error::io(path, e))?.len();
    let npy = crate::npy::open(std::io::BufReader::new(file), &shown.to_string())?;
    npy.expect(descr, expected, &format!("its rows of the map ({dtype})"))?;
    npy.values(Some(size))
}

/// Joins the tiles written under `prefixes` into the whole map, refusing (with the tile and
/// the problem named) anything but a complete, consistent, unaltered set; then attributes
/// the trapped end points over the whole map (`BasinMap::attribute`). The map's backend is
/// the tiles'.
pub fn merge_tiles(prefixes: &[String]) -> Result<MergedBasin> {
    let started = std::time::Instant::now();
    if prefixes.is_empty() {
        return Err(Error::input("merge-basin needs the prefixes of the tiles"));
    }
    let manifests = prefixes.iter().map(|p| TileManifest::read(p)).collect::<Result<Vec<_>>>()?;
    let first = &manifests[0];
    for (p, m) in prefixes.iter().zip(&manifests).skip(1) {
        let d = m.differences(first);
        if !d.is_empty() {
            return Err(Error::input(format!(
                "{p}: not a tile of the same map as {} ({})",
                prefixes[0],
                d.join(", ")
            )));
        }
    }
    let count = first.tile.count;
    let mut owner: Vec<Option<usize>> = vec![None; count as usize];
    for (i, m) in manifests.iter().enumerate() {
        let index = m.tile.index;
        let Some(slot) = owner.get_mut(index as usize) else {
            return Err(Error::input(format!("{}: tile {index}/{count} does not exist", prefixes[i])));
        };
        if let Some(j) = *slot {
            return Err(Error::input(format!(
                "{} and {} are both tile {index}/{count}",
                prefixes[j], prefixes[i]
            )));
        }
        *slot = Some(i);
    }
    let missing: Vec<String> =
        owner.iter().enumerate().filter(|(_, o)| o.is_none()).map(|(i, _)| format!("{i}/{count}")).collect();
    if !missing.is_empty() {
        return Err(Error::input(format!(
            "tile{} {} of the map {} missing: a merge needs all {count}",
            if missing.len() > 1 { "s" } else { "" },
            missing.join(", "),
            if missing.len() > 1 { "are" } else { "is" }
        )));
    }
    if first.navfield != VERSION {
        return Err(Error::input(format!(
            "{}: made by navfield {}, this is {VERSION}: merge with the version that made the tiles",
            prefixes[0], first.navfield
        )));
    }
    if sha256_hex(first.world_toml.as_bytes()) != first.world.sha256 {
        return Err(Error::input(format!("{}: the manifest's world does not match its sha256", prefixes[0])));
    }
    let world = World::from_toml(&first.world_toml)
        .map_err(|error| Error::World { file: format!("{}'s manifest", prefixes[0]), error })?;
    let grid = first.grid()?;
    let field = Field::new(first.field, Some(first.outer_barrier), first.k);
    let flow = FlowParams {
        eta: first.eta,
        eps: first.eps,
        max_steps: first.max_steps,
        tol: first.tol,
        stall: first.stall_detection,
    };
    let backend = (first.backend.clone(), first.backend_identity.clone());
    let mut map = BasinMap::empty(&world, field, flow, grid, backend)?;
    map.stops = StopPoints::from_record(&first.stop_at_equilibria, map.dim)
        .map_err(|e| Error::input(format!("{}: {e}", prefixes[0])))?;
    let (w, dim) = (u64::from(grid.width), map.dim as u64);
    let mut parts = Vec::with_capacity(prefixes.len());
    let mut wall = 0.0;
    for i in owner.into_iter().flatten() {
        let (prefix, m) = (&prefixes[i], &manifests[i]);
        let tile = Tile { index: m.tile.index, count };
        tile.check(&grid).map_err(|e| Error::input(format!("{prefix}: {e}")))?;
        // The rows are derived from the tile and the grid; the manifest's must agree.
        let rows = tile.rows(grid.height);
        if m.tile.rows != [rows.start, rows.end] {
            return Err(Error::input(format!(
                "{prefix}: records rows {:?} for tile {}/{count}, which holds rows {rows:?}",
                m.tile.rows, tile.index
            )));
        }
        let h = u64::from(rows.end - rows.start);
        let labels = read_array::<u8>(prefix, 0, m, &[h, w])?;
        let steps = read_array::<u32>(prefix, 1, m, &[h, w])?;
        let obstacle = read_array::<u32>(prefix, 2, m, &[h, w])?;
        let finals = read_array::<f32>(prefix, 3, m, &[h, w, dim])?;
        let band = BandArrays { labels: &labels, steps: &steps, obstacle: &obstacle, finals: &finals };
        let refused = |e: String| Error::input(format!("{prefix}: tile {}/{count}, {e}", tile.index));
        check_band(&world, &grid, rows.clone(), &flow, &band).map_err(refused)?;
        let total = steps.iter().map(|&s| u64::from(s)).sum::<u64>();
        if m.agent_steps != total {
            return Err(refused(format!(
                "its manifest states {} agent steps, its steps array sums to {total}",
                m.agent_steps
            )));
        }
        // A time is measured, not derived: only its form can be checked.
        if !(m.wall_seconds.is_finite() && m.wall_seconds >= 0.0) {
            return Err(refused(format!("its manifest states wall_seconds {}", m.wall_seconds)));
        }
        map.labels.extend(labels);
        map.steps.extend(steps);
        map.obstacle.extend(obstacle);
        map.finals.extend(finals);
        let files = tile_files(prefix);
        wall += m.wall_seconds;
        parts.push(serde_json::json!({
            "prefix": prefix,
            "tile": format!("{}/{count}", tile.index),
            "rows": [rows.start, rows.end],
            "manifest_sha256": file_sha256(&files[4])?,
        }));
    }
    map.attribute(&world)?;
    map.wall_seconds = wall + started.elapsed().as_secs_f64();
    Ok(MergedBasin { map, world, world_source: first.world.source.clone(), parts })
}

/// The provenance of a merged map's outputs: `output`, the merge's command line, the world
/// (`MergedBasin::world` and `world_source`) and the tiles merged (`MergedBasin::parts`).
pub fn merged_record(
    world: &World,
    world_source: &str,
    parts: &[serde_json::Value],
    output: &str,
    command: &[String],
) -> Provenance {
    Provenance::new(output, Some(command))
        .with("world", world_record(world, world_source))
        .with("merged_from", parts.to_vec())
}
