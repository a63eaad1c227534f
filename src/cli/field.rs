//! `navfield field`: a picture of the field (or of the navigation function).

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::equilibria::{SearchOptions, find_equilibria};
use navfield::output::OutputSet;
use navfield::provenance::run_record;
use navfield::render::colormap::FIELD_RANGE_KEY;
use navfield::render::field::{Overlays, colour_range, field_picture_in};
use navfield::render::formats::{Format, write_figure};
use navfield::render::picture_title;
use navfield::text::printable_path;
use navfield::{Error, Scene};

use super::args::{BackendArgs, FIELD_SCALE, FieldScaleArgs, FlowArgs, command_line};
use super::view::ViewArgs;

/// Draw the normalized field over the workspace as line-integral convolution coloured by
/// log10 |g|, or with --potential the navigation function's ln φ_k with level sets.
#[derive(Args, Debug)]
#[command(
    allow_negative_numbers = true,
    after_help = "Examples:
  navfield field worlds/eight.toml --field corrected --k 15 --out field.png
  navfield field worlds/eight.toml --field navigation --k 15 --potential --res 1024 --out phi.png
  navfield field worlds/eight.toml --field navigation --k 15 --out a.png --json a.json
  navfield field worlds/eight.toml --field corrected --k 15 --out b.png --scale-from a.json

Colours: log10 |g|, the magnitude of the field g as the paper writes it, not normalised (the
flow follows g / (|g| + eps)): on the paper's worlds it is 1e20 and more, from the barriers'
product and the potential, so the bar reads 20 to 30. Its range is the 2nd to 98th
percentile of the picture's free pixels, which moves with the box (barely with the resolution); two
pictures share a scale with --scale-from (the other's --json) or --vmin/--vmax."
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
    /// The picture (.png, .svg or .pdf)
    #[arg(long)]
    pub out: PathBuf,
    /// Write the picture's record as JSON: what made it, its grid, and the colour range of
    /// log10 |g| it used (log10_g_range, which --scale-from reads)
    #[arg(long)]
    pub json: Option<PathBuf>,
    #[command(flatten)]
    pub scale: FieldScaleArgs,
    #[command(flatten)]
    pub print: super::args::PrintArgs,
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
    let scale = args.scale.choice()?;
    let print = args.print.print(navfield::render::print::Print::COLUMN)?;
    if args.potential && scale != Default::default() {
        return Err(Error::input(
            "--potential is coloured by the quantile of ln φ_k over the free space, a scale of its own: --scale-from, --vmin and --vmax set the field's log10 |g| range",
        )
        .into());
    }
    let mut outputs = OutputSet::new();
    outputs.input("the world file", &args.world);
    Format::of("--out", &args.out)?;
    outputs.declare("--out", &args.out)?;
    if let Some(path) = &args.json {
        outputs.declare("--json", path)?;
    }
    let selected = args.backend.select()?;
    selected.announce();
    let backend = selected.backend.as_ref();
    let samples = backend.raster(&Scene::from_world(&world), &field, &grid)?;
    let what = if args.potential { "ln \u{3c6}\u{2096}" } else { "field" };
    let title = picture_title(what, &field, None, &world, &grid);
    let output = if args.potential { "potential picture" } else { "field picture" };
    let source = args.world.display().to_string();
    let range = scale.range(&FIELD_SCALE, || colour_range(&samples, args.potential))?;
    let mut record = run_record(output, Some(&command_line()), (&world, &source), &field, None, backend)
        .with("grid", navfield::maps::grid_record(&grid, world.dim));
    if !args.potential {
        record = record.with(FIELD_RANGE_KEY, vec![range.0, range.1]);
    }
    // The potential's critical points are the navigation field's equilibria.
    let set = if args.potential || args.equilibria {
        Some(find_equilibria(&world, &field, &SearchOptions::for_dim(world.dim))?)
    } else {
        None
    };
    let overlays = Overlays { paths: &[], equilibria: set.as_ref() };
    let picture =
        field_picture_in(&world, &grid, &samples, args.potential, overlays, (&title, &print), range)?;
    write_figure(&mut outputs, &args.out, &picture, &print, &record.value())?;
    if let Some(path) = &args.json {
        outputs.write_json(path, &record.value())?;
    }
    outputs.commit()?;
    println!("wrote {} ({title}, {} x {} pixels)", printable_path(&args.out), grid.width, grid.height);
    Ok(ExitCode::SUCCESS)
}
