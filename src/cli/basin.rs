//! `navfield basin`: where the flow from every pixel centre ends, as a picture and arrays.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use navfield::basin::BasinMap;
use navfield::maps::npy_files;
use navfield::numbers::fmt;
use navfield::output::OutputSet;
use navfield::provenance::{Provenance, world_record};
use navfield::render::basin::{basin_picture_in, steps_range};
use navfield::render::colormap::ScaleChoice;
use navfield::render::formats::{Format, write_figure};
use navfield::render::picture_title;
use navfield::text::printable;
use navfield::tiles::{BasinTile, Tile, tile_files};
use navfield::{Error, World};

use super::args::{BackendArgs, FlowArgs, PrintArgs, RefineArgs, STEPS_SCALE, StepsScaleArgs, command_line};
use super::view::{ViewArgs, progress};
use navfield::render::print::Print;

/// Compute a basin-of-attraction map: the flow from every pixel centre of a grid, each pixel
/// coloured by where it ends (the target, a spurious attractor, a collision).
#[derive(Args, Debug)]
#[command(
    allow_negative_numbers = true,
    after_help = "Examples:
  navfield basin worlds/eight.toml --field navigation --k 15 --out basin.png
  navfield basin worlds/eight.toml --field corrected --k 15 --res 1024 --npy out/eight --json out/eight.json --out out/eight.png
  navfield basin worlds/ellipsoids3d.toml --field navigation --k 20 --slice xz@0,0,0 --out slice.png

Arrays (--npy PREFIX): PREFIX.labels.npy (u8 outcome codes, H x W, row 0 at the top),
PREFIX.attractor.npy (i32: 0 the target's basin, 1.. spurious attractors', -2, -3, ...
stalled at saddle 1, 2, ..., -1 none), PREFIX.steps.npy (u32), PREFIX.final.npy (f32,
H x W x n), PREFIX.computed.npy (u8: 1 where the pixel's flow was run) and
PREFIX.manifest.json. Every output records what made it (navfield's version, the command,
the world with its SHA-256, the parameters, the backend): the JSON files in their keys, the
PNG in an iTXt chunk 'navfield-provenance'. All outputs are written, or none.

Trapped pixels: a pixel whose flow ends stalled or at the step limit is attributed to the
nearest equilibrium of the field (located as navfield equilibria does, with the map's trapped
end points as extra seeds) whose capture radius holds its end point: 5 step sizes, and for a
stable equilibrium at least twice the radius of the orbit the discrete flow settles on around
it (agents circle a stable focus without coming to rest). Such a pixel is labelled stalled, in
the target's or a spurious attractor's basin, or stalled at a saddle. A trapped end near no
equilibrium keeps its outcome with attractor -1; the JSON's trapped.unexplained counts them
(expected 0) and a warning says so.

Basin entropy (Daza et al. 2016): the map is cut into boxes of --entropy-box pixels a side;
each box's entropy is -sum p ln p over the shares p of its free pixels in each basin (each
attractor one basin, each other outcome one more). The JSON's basin_entropy holds their mean
over boxes with free pixels, the boundary basin entropy (the mean over boxes holding two or
more basins) and the verdict boundary_basin_entropy > ln 2 (a fractal boundary).

Refined maps (--refine): the coarsest samples are pixels whose row and column are multiples of
--refine-spacing; a block of pixels is split (its samples at half the spacing run) while the
blocks within --refine-margin of it hold more than one label (outcome with its attractor or
obstacle; invalid-start counts, so obstacle and workspace edges do) or an edge of the free
space. Pixels of unsplit blocks inherit the label, attractor and obstacle of the block's
sample: their steps are 0, their final positions NaN and computed 0; the picture shades an
inherited pixel of the target's basin by the steps of its block's corners, interpolated. The audit runs a seeded 1% of
the inherited pixels exactly, and around each disagreement every pixel within one coarse
spacing, until no new one turns up; the JSON's refinement.audit records the sample and its
mismatches.

Termination at known equilibria (--stop-at-equilibria [on|off], on by default with --refine):
the stable spurious equilibria of the field are located first (as navfield equilibria does),
and an agent is stalled at the first stall checkpoint where its detector has counted a quiet
window, it lies within min(tol, 4 eta) of one of them, and the detector would say stalled
before the step limit: the outcomes of the map without, in fewer steps. It needs stall
detection (refused with --no-stall); the JSON's stop_at_equilibria records the rule, tol and
the points.

Tiles (--tile I/N, 0-based as sweep's --shard): tile I runs rows [I*H/N, (I+1)*H/N) of the
full grid and writes only arrays: PREFIX.labels.npy, PREFIX.steps.npy, PREFIX.obstacle.npy
(u32, 4294967295 for none), PREFIX.final.npy and PREFIX.manifest.json (the world, field,
flow, backend, full grid and tile, with SHA-256s). navfield merge-basin joins all N into the
one-machine map's arrays, picture and summary. --tile needs --npy, and takes no --out,
--json or --refine."
)]
pub struct BasinArgs {
    /// The world file (TOML)
    pub world: PathBuf,
    #[command(flatten)]
    pub flow: FlowArgs,
    #[command(flatten)]
    pub view: ViewArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    #[command(flatten)]
    pub refine: RefineArgs,
    /// The picture (.png, .svg or .pdf)
    #[arg(long, required_unless_present = "tile")]
    pub out: Option<PathBuf>,
    /// Write the arrays as PREFIX.labels.npy, PREFIX.attractor.npy, PREFIX.steps.npy, PREFIX.final.npy,
    /// PREFIX.computed.npy, with PREFIX.manifest.json (what made them, dtypes, shapes, SHA-256s)
    #[arg(long)]
    pub npy: Option<String>,
    /// Write a JSON summary (grid, parameters, fractions, attractors and saddles, basin
    /// entropy)
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Compute only tile I of N (0-based): a band of rows, written as arrays under --npy for
    /// navfield merge-basin, which writes the picture and summary (see below)
    #[arg(long, value_name = "I/N")]
    pub tile: Option<String>,
    #[command(flatten)]
    pub entropy: EntropyArgs,
    #[command(flatten)]
    pub scale: StepsScaleArgs,
    #[command(flatten)]
    pub print: PrintArgs,
}

/// The basin entropy's box (see basin --help).
#[derive(Args, Debug)]
pub struct EntropyArgs {
    /// The side, in pixels, of the boxes the basin entropy is measured over
    #[arg(long, value_name = "PIXELS", default_value_t = navfield::entropy::DEFAULT_BOX)]
    pub entropy_box: u32,
}

impl EntropyArgs {
    /// The box side, refused where it is 0.
    pub fn box_size(&self) -> navfield::Result<u32> {
        navfield::entropy::check_box(self.entropy_box)?;
        Ok(self.entropy_box)
    }
}

/// One line per class and attractor, for standard output.
pub fn print_summary(title: &str, map: &BasinMap) {
    print!("{}", summary_text(title, map));
}

/// What `print_summary` prints: made before `stage_map` (which frees the map), printed once
/// the outputs are in place.
pub fn summary_text(title: &str, map: &BasinMap) -> String {
    let mut lines = Vec::new();
    lines.push(format!(
        "{title}: {} pixels, {} in free space, {:.2} s on {}",
        map.labels.len(),
        map.free_pixels(),
        map.wall_seconds,
        map.backend
    ));
    let fr: Vec<String> = map
        .fractions()
        .iter()
        .filter(|(_, f)| *f > 0.0)
        .map(|(o, f)| format!("{} {:.2}%", o.name(), 100.0 * f))
        .collect();
    lines.push(format!("  fractions of free pixels: {}", fr.join(", ")));
    if let Some(r) = &map.refinement {
        let computed = r.computed_pixels();
        lines.push(format!(
            "  refined: {computed} pixels computed ({:.1}%), {} inherited; audit: {} inherited pixels run exactly, {} mismatches, {} more corrected around them",
            100.0 * computed as f64 / map.labels.len().max(1) as f64,
            map.labels.len() - computed,
            r.audit.sample,
            r.audit.mismatches,
            r.audit.corrected,
        ));
    }
    if map.relabelled > 0 {
        lines.push(format!(
            "  trapped: {} step-limit pixels ended at an equilibrium, and are counted as stalled there",
            map.relabelled
        ));
    }
    if let Some(s) = &map.stops {
        lines.push(format!(
            "  stopped at {} known stable spurious equilibri{} (within tol {})",
            s.points.len(),
            if s.points.len() == 1 { "um" } else { "a" },
            fmt(map.flow.tol)
        ));
    }
    if map.attractors.is_empty() {
        lines.push("  spurious minima: none".to_string());
    }
    let at = |a: &navfield::basin::Attractor| -> String {
        let p: Vec<String> = a.position[..map.dim].iter().map(|v| format!("{v:.3}")).collect();
        p.join(", ")
    };
    for a in &map.attractors {
        lines.push(format!(
            "  spurious minimum {} ({}) at ({}): {:.2}% of free pixels",
            a.id,
            a.kind.name(),
            at(a),
            100.0 * map.attractor_fraction(a)
        ));
    }
    for a in &map.saddles {
        lines.push(format!(
            "  stalled at {} {} at ({}): {:.2}% of free pixels",
            a.kind.name(),
            a.id,
            at(a),
            100.0 * map.attractor_fraction(a)
        ));
    }
    lines.iter().map(|l| format!("{l}\n")).collect()
}

/// Says on stderr how many trapped pixels no equilibrium explains, where there are any.
pub fn warn_unexplained(map: &BasinMap) {
    if let Some(w) = map.unexplained_warning() {
        eprintln!("warning: {w}");
    }
}

pub fn run(args: BasinArgs) -> anyhow::Result<ExitCode> {
    let world = navfield::input::load_world(&args.world)?;
    let (field, flow) = args.flow.resolve(&world.run_defaults())?;
    let grid = args.view.grid(&world)?;
    let refine = args.refine.params()?;
    let entropy_box = args.entropy.box_size()?;
    let steps = args.scale.choice()?;
    let tile = args.tile.as_deref().map(Tile::parse).transpose()?;
    if let Some(t) = tile {
        check_tile_flags(&args, refine.is_some())?;
        t.check(&grid)?;
    }
    let mut outputs = OutputSet::new();
    outputs.input("the world file", &args.world);
    let print = args.print.print(Print::COLUMN)?;
    let paths = MapOutputs {
        out: args.out.as_deref(),
        npy: args.npy.as_deref(),
        json: args.json.as_deref(),
        steps,
        print,
    };
    paths.declare(&mut outputs, &|prefix| {
        if tile.is_some() { tile_files(prefix).to_vec() } else { npy_files(prefix).to_vec() }
    })?;
    let selected = args.backend.select()?;
    selected.announce();
    let backend = selected.backend.as_ref();
    let stops = args.refine.stops(&world, &field, &flow)?;
    let command = command_line();
    let source = args.world.display().to_string();
    let record =
        |output: &str| Provenance::new(output, Some(&command)).with("world", world_record(&world, &source));
    if let (Some(t), Some(prefix)) = (tile, &args.npy) {
        let rows = t.rows(grid.height);
        let bar = progress(args.view.quiet, (rows.end - rows.start) as usize * grid.width as usize, "tile");
        let band = BasinTile::compute_with(&world, (field, flow, stops), grid, t, backend, &|done| {
            bar.set_position(done as u64)
        })?;
        bar.finish_and_clear();
        navfield::tiles::stage_tile(&band, &mut outputs, prefix, record("basin tile"), &world)?;
        outputs.commit()?;
        println!(
            "{}: tile {}/{}, rows {}..{} of {}, {} pixels, {:.2} s on {}",
            printable(world.name()),
            t.index,
            t.count,
            rows.start,
            rows.end,
            grid.height,
            band.labels.len(),
            band.wall_seconds,
            band.backend
        );
        return Ok(ExitCode::SUCCESS);
    }
    let bar = progress(args.view.quiet, grid.len(), "basin");
    let mut map =
        BasinMap::exact_or_refined(&world, (field, flow, stops), grid, refine.as_ref(), backend, &|done| {
            bar.set_position(done as u64)
        })?;
    bar.finish_and_clear();
    map.entropy_box = entropy_box;
    warn_unexplained(&map);
    let report = summary_text(&format!("{} ({})", printable(world.name()), map_title(&world, &map)), &map);
    stage_map(&mut outputs, &world, map, &paths, &record)?;
    outputs.commit()?;
    print!("{report}");
    Ok(ExitCode::SUCCESS)
}

/// What a tile may be asked for: its arrays, nothing that belongs to the whole map.
fn check_tile_flags(args: &BasinArgs, refine: bool) -> navfield::Result<()> {
    if refine {
        return Err(Error::input(
            "--tile with --refine: a refined map's blocks, margins and audit reach across the bands, so a band refined alone is not the map's; tile the exact map, or refine on one machine",
        ));
    }
    if args.npy.is_none() {
        return Err(Error::input("--tile writes the band's arrays: it needs --npy PREFIX"));
    }
    if args.out.is_some() || args.json.is_some() {
        return Err(Error::input(
            "--tile writes only the band's arrays (--npy): the picture (--out) and summary (--json) are written by navfield merge-basin from all the tiles",
        ));
    }
    if args.scale.scale_from.is_some() || args.scale.steps_range.is_some() {
        return Err(Error::input(
            "--tile writes only the band's arrays: the picture's steps range (--scale-from, --steps-range) is navfield merge-basin's to take",
        ));
    }
    Ok(())
}

/// The title of a map's picture.
pub fn map_title(world: &World, map: &BasinMap) -> String {
    picture_title("basins", &map.field, Some(&map.flow), world, &map.grid)
}

/// Where a map's outputs go; each is optional.
pub struct MapOutputs<'a> {
    pub out: Option<&'a Path>,
    pub npy: Option<&'a str>,
    pub json: Option<&'a Path>,
    /// The picture's range of steps to the target, which the summaries record.
    pub steps: ScaleChoice,
    /// The picture's printed size.
    pub print: Print,
}

impl MapOutputs<'_> {
    /// Declares the picture, the summary and the arrays (`arrays` names a prefix's files),
    /// refusing a picture format or an empty prefix before any work.
    pub fn declare(
        &self,
        outputs: &mut OutputSet,
        arrays: &dyn Fn(&str) -> Vec<PathBuf>,
    ) -> navfield::Result<()> {
        if let Some(out) = self.out {
            Format::of("--out", out)?;
            outputs.declare("--out", out)?;
        }
        if let Some(path) = self.json {
            outputs.declare("--json", path)?;
        }
        if let Some(prefix) = self.npy {
            if prefix.is_empty() {
                return Err(Error::input("--npy needs a prefix"));
            }
            for f in arrays(prefix) {
                outputs.declare("--npy", &f)?;
            }
        }
        Ok(())
    }
}

/// Stages a whole map's arrays, summary and picture (declared before), each with
/// `record(what it is)`: one code path for `basin` and `merge-basin`, so a merged map's
/// outputs are drawn and written exactly as the one-machine map's. The map is freed as its
/// arrays stop being needed: the end points and obstacles once the arrays are staged (the
/// picture uses neither), the rest once the picture is drawn as SVG, before rasterizing it,
/// which takes the most memory (an 8192² map's end points alone are 537 MB).
pub fn stage_map(
    outputs: &mut OutputSet,
    world: &World,
    mut map: BasinMap,
    paths: &MapOutputs,
    record: &dyn Fn(&str) -> Provenance,
) -> navfield::Result<()> {
    if let Some(prefix) = paths.npy {
        navfield::maps::stage_npy(&map, outputs, prefix, record("basin arrays"))?;
    }
    let steps = paths.steps.range(&STEPS_SCALE, || steps_range(&map))?;
    // The summary records the range the picture is shaded over, which --scale-from reads.
    let summary = |output: &str| navfield::maps::picture_summary(&map, record(output), steps);
    if let Some(path) = paths.json {
        outputs.write_json(path, &summary("basin summary")?)?;
    }
    let Some(out) = paths.out else { return Ok(()) };
    let summary = summary("basin picture")?;
    map.finals = Vec::new();
    map.obstacle = Vec::new();
    let figure = basin_picture_in(world, &map, &map_title(world, &map), steps, &paths.print)?;
    drop(map);
    write_figure(outputs, out, &figure, &paths.print, &summary)
}
