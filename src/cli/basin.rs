//! `navfield basin`: where the flow from every pixel centre ends, as a picture and arrays.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::basin::{BasinMap, npy_files};
use navfield::equilibria::name_attractors;
use navfield::output::OutputSet;
use navfield::provenance::{Provenance, world_record};
use navfield::render::basin::basin_picture;
use navfield::render::formats::{Format, write_figure};
use navfield::render::picture_title;
use navfield::{Error, World};

use super::args::{BackendArgs, FlowArgs, RefineArgs, basin_map, command_line};
use super::view::{ViewArgs, progress};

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
PREFIX.attractor.npy (i32: 0 the target, 1.. spurious attractors, -1 none), PREFIX.steps.npy
(u32), PREFIX.final.npy (f32, H x W x n), PREFIX.computed.npy (u8: 1 where the pixel's flow
was run) and PREFIX.manifest.json. Every output records
what made it (navfield's version, the command, the world with its SHA-256, the parameters,
the backend): the JSON files in their keys, the PNG in an iTXt chunk 'navfield-provenance'.
All outputs are written, or none.

Refined maps (--refine): the coarsest samples are pixels whose row and column are multiples of
--refine-spacing; a block of pixels is split (its samples at half the spacing run) while the
blocks within --refine-margin of it hold more than one label (outcome with its attractor or
obstacle; invalid-start counts, so obstacle and workspace edges do) or an edge of the free
space. Pixels of unsplit blocks inherit the label, attractor and obstacle of the block's
sample: their steps are 0, their final positions NaN and computed 0; the picture shades an
inherited pixel of the target's basin by its source's steps. The audit runs a seeded 1% of
the inherited pixels exactly, and around each disagreement every pixel within one coarse
spacing, until no new one turns up; the JSON's refinement.audit records the sample and its
mismatches."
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
    /// The picture (PNG)
    #[arg(long)]
    pub out: PathBuf,
    /// Write the arrays as PREFIX.labels.npy, PREFIX.attractor.npy, PREFIX.steps.npy, PREFIX.final.npy,
    /// PREFIX.computed.npy, with PREFIX.manifest.json (what made them, dtypes, shapes, SHA-256s)
    #[arg(long)]
    pub npy: Option<String>,
    /// Write a JSON summary (grid, parameters, fractions, attractors)
    #[arg(long)]
    pub json: Option<PathBuf>,
}

/// One line per class and attractor, for standard output.
pub fn print_summary(title: &str, map: &BasinMap) {
    println!(
        "{title}: {} pixels, {} in free space, {:.2} s on {}",
        map.labels.len(),
        map.free_pixels(),
        map.wall_seconds,
        map.backend
    );
    let fr: Vec<String> = map
        .fractions()
        .iter()
        .filter(|(_, f)| *f > 0.0)
        .map(|(o, f)| format!("{} {:.2}%", o.name(), 100.0 * f))
        .collect();
    println!("  fractions of free pixels: {}", fr.join(", "));
    if let Some(r) = &map.refinement {
        let computed = r.computed_pixels();
        println!(
            "  refined: {computed} pixels computed ({:.1}%), {} inherited; audit: {} inherited pixels run exactly, {} mismatches, {} more corrected around them",
            100.0 * computed as f64 / map.labels.len().max(1) as f64,
            map.labels.len() - computed,
            r.audit.sample,
            r.audit.mismatches,
            r.audit.corrected,
        );
    }
    if map.attractors.is_empty() {
        println!("  spurious minima: none");
    }
    for a in &map.attractors {
        let p: Vec<String> = a.position[..map.dim].iter().map(|v| format!("{v:.3}")).collect();
        println!(
            "  spurious minimum {} at ({}): {:.2}% of free pixels",
            a.id,
            p.join(", "),
            100.0 * map.attractor_fraction(a)
        );
    }
}

pub fn run(args: BasinArgs) -> anyhow::Result<ExitCode> {
    let world = World::load(&args.world)?;
    let (field, flow) = args.flow.resolve(&world.run_defaults())?;
    let grid = args.view.grid(&world)?;
    let refine = args.refine.params()?;
    let mut outputs = OutputSet::new();
    outputs.input("the world file", &args.world);
    Format::of("--out", &args.out)?;
    outputs.declare("--out", &args.out)?;
    if let Some(path) = &args.json {
        outputs.declare("--json", path)?;
    }
    if let Some(prefix) = &args.npy {
        if prefix.is_empty() {
            return Err(Error::Input("--npy needs a prefix".into()).into());
        }
        for f in npy_files(prefix) {
            outputs.declare("--npy", &f)?;
        }
    }
    let selected = args.backend.select()?;
    selected.announce();
    let backend = selected.backend.as_ref();
    let bar = progress(args.view.quiet, grid.len(), "basin");
    let mut map = basin_map(&world, (field, flow), grid, refine.as_ref(), backend, &|done| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    let naming = name_attractors(&world, &mut map)?;
    let title = picture_title("basins", &field, Some(&flow), &world, &grid);
    let command = command_line();
    let source = args.world.display().to_string();
    let record = |output: &str| {
        Provenance::new(output, Some(&command))
            .with("world", world_record(&world, &source))
            .with("attractor_positions", naming.record(&map))
    };
    write_figure(
        &mut outputs,
        &args.out,
        &basin_picture(&world, &map, &title).svg(),
        &map.summary(record("basin picture")),
    )?;
    if let Some(prefix) = &args.npy {
        map.stage_npy(&mut outputs, prefix, record("basin arrays"))?;
    }
    if let Some(path) = &args.json {
        outputs.write_json(path, &map.summary(record("basin summary")))?;
    }
    outputs.commit()?;
    print_summary(&format!("{} ({})", world.name(), title), &map);
    Ok(ExitCode::SUCCESS)
}
