//! `navfield field`: a picture of the field (or of the navigation function).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::equilibria::{SearchOptions, find_equilibria};
use navfield::output::OutputSet;
use navfield::provenance::run_record;
use navfield::render::field::{Overlays, field_picture};
use navfield::render::formats::{Format, write_figure};
use navfield::render::picture_title;
use navfield::text::printable_path;
use navfield::{Error, Scene};

use super::args::{BackendArgs, FlowArgs, command_line};
use super::view::ViewArgs;

/// Draw the normalized field over the workspace as line-integral convolution coloured by
/// log |g|, or with --potential the navigation function's log phi_k with level sets.
#[derive(Args, Debug)]
#[command(
    allow_negative_numbers = true,
    after_help = "Examples:
  navfield field worlds/eight.toml --field corrected --k 15 --out field.png
  navfield field worlds/eight.toml --field navigation --k 15 --potential --res 1024 --out phi.png"
)]
pub struct FieldArgs {
    /// The world file (TOML)
    pub world: PathBuf,
    #[command(flatten)]
    pub flow: FlowArgs,
    #[command(flatten)]
    pub view: ViewArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    /// Draw log phi_k = log f0 - log (f0^k + B) / k with level sets instead of the field, its
    /// critical points marked (minima, saddles, maxima: the navigation field's equilibria)
    #[arg(long)]
    pub potential: bool,
    /// Mark the field's equilibria by type (as `navfield equilibria` finds them)
    #[arg(long)]
    pub equilibria: bool,
    /// The picture (PNG)
    #[arg(long)]
    pub out: PathBuf,
}

pub fn run(args: FieldArgs) -> anyhow::Result<ExitCode> {
    let world = navfield::input::load_world(&args.world)?;
    let (field, _) = args.flow.resolve(&world.run_defaults())?;
    if args.potential
        && let Some(why) = field.no_potential()
    {
        return Err(Error::input(format!("--potential: {why}")).into());
    }
    let grid = args.view.grid(&world)?;
    let mut outputs = OutputSet::new();
    outputs.input("the world file", &args.world);
    Format::of("--out", &args.out)?;
    outputs.declare("--out", &args.out)?;
    let selected = args.backend.select()?;
    selected.announce();
    let backend = selected.backend.as_ref();
    let samples = backend.raster(&Scene::from_world(&world), &field, &grid)?;
    let what = if args.potential { "ln phi_k" } else { "field" };
    let title = picture_title(what, &field, None, &world, &grid);
    let output = if args.potential { "potential picture" } else { "field picture" };
    let source = args.world.display().to_string();
    let record = run_record(output, Some(&command_line()), (&world, &source), &field, None, backend)
        .with("grid", navfield::maps::grid_record(&grid, world.dim));
    // The potential's critical points are the navigation field's equilibria.
    let set = if args.potential || args.equilibria {
        Some(find_equilibria(&world, &field, &SearchOptions::for_dim(world.dim))?)
    } else {
        None
    };
    let overlays = Overlays { paths: &[], equilibria: set.as_ref() };
    let picture = field_picture(&world, &grid, &samples, args.potential, overlays, &title);
    write_figure(&mut outputs, &args.out, &picture.svg(), &record.value())?;
    outputs.commit()?;
    println!("wrote {} ({title}, {} x {} pixels)", printable_path(&args.out), grid.width, grid.height);
    Ok(ExitCode::SUCCESS)
}
