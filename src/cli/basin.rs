//! `navfield basin`: where the flow from every pixel centre ends, as a picture and arrays.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use navfield::basin::BasinMap;
use navfield::output::{check_writable, write_json, write_png};
use navfield::render::basin::basin_picture;
use navfield::{Error, World};

use super::args::{BackendArgs, FlowArgs};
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
(u32) and PREFIX.final.npy (f32, H x W x n)."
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
    /// The picture (PNG)
    #[arg(long)]
    pub out: PathBuf,
    /// Write the arrays as PREFIX.labels.npy, PREFIX.attractor.npy, PREFIX.steps.npy, PREFIX.final.npy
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
    let mut outputs: Vec<PathBuf> = vec![args.out.clone()];
    outputs.extend(args.json.clone());
    if let Some(prefix) = &args.npy {
        if prefix.is_empty() {
            return Err(Error::Input("--npy needs a prefix".into()).into());
        }
        outputs.push(PathBuf::from(format!("{prefix}.labels.npy")));
    }
    for o in &outputs {
        check_writable(o)?;
    }
    let backend = args.backend.select()?;
    let bar = progress(args.view.quiet, grid.len(), "basin");
    let map = BasinMap::compute(&world, field, flow, grid, backend.as_ref(), &|done| {
        bar.set_position(done as u64)
    })?;
    bar.finish_and_clear();
    let title = format!("{} field, k = {}", field.kind.name(), field.k);
    write_png(&args.out, &basin_picture(&world, &map, &title))?;
    if let Some(prefix) = &args.npy {
        map.write_npy(prefix)?;
    }
    if let Some(path) = &args.json {
        write_json(Path::new(path), &map.summary(world.name()))?;
    }
    print_summary(&format!("{} ({})", world.name(), title), &map);
    Ok(ExitCode::SUCCESS)
}
