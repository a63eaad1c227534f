//! `navfield merge-basin`: the tiles of a basin map (`basin --tile`) joined into the map one
//! machine writes.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::Error;
use navfield::maps::npy_files;
use navfield::output::OutputSet;
use navfield::tiles::{MergedBasin, merge_tiles, merged_record, tile_files};

use super::args::{StepsScaleArgs, command_line};
use super::basin::{EntropyArgs, MapOutputs, map_title, stage_map, summary_text, warn_unexplained};

/// Join the tiles of a basin map (basin --tile I/N) into its arrays, picture and summary.
#[derive(Args, Debug)]
#[command(after_help = "Examples:
  navfield basin worlds/eight.toml --field navigation --k 15 --res 4096 --tile 0/4 --npy tiles/t0   # ... to 3/4
  navfield merge-basin tiles/t0 tiles/t1 tiles/t2 tiles/t3 --npy out/eight --out eight.png --json eight.json

Every tile must be there exactly once, all of one map (navfield version, world, field, k, flow
parameters, backend, grid, tile count), each array matching the SHA-256 its manifest records.
The trapped pixels are then attributed to the field's equilibria over the whole map exactly as
basin does (see basin --help), on the CPU in f64 whichever backend ran the tiles. The arrays
are byte for byte those of one basin run with the same flags; the picture and summary are too,
but for what records the run itself: the command, wall_seconds (the tiles' sum plus the
merge's) and merged_from (each tile's prefix, rows and manifest SHA-256).")]
pub struct MergeBasinArgs {
    /// The tiles' --npy prefixes
    #[arg(required = true)]
    pub tiles: Vec<String>,
    /// The picture (.png, .svg or .pdf)
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write the merged arrays as basin --npy does
    #[arg(long)]
    pub npy: Option<String>,
    /// Write a JSON summary, as basin --json does
    #[arg(long)]
    pub json: Option<PathBuf>,
    #[command(flatten)]
    pub entropy: EntropyArgs,
    #[command(flatten)]
    pub scale: StepsScaleArgs,
    #[command(flatten)]
    pub print: super::args::PrintArgs,
}

pub fn run(args: MergeBasinArgs) -> anyhow::Result<ExitCode> {
    if args.out.is_none() && args.npy.is_none() && args.json.is_none() {
        return Err(Error::input("merge-basin writes nothing without --npy, --out or --json").into());
    }
    let mut outputs = OutputSet::new();
    for prefix in &args.tiles {
        for f in tile_files(prefix) {
            outputs.input("a tile's file", &f);
        }
    }
    let steps = args.scale.choice()?;
    let print = args.print.print(navfield::render::print::Print::COLUMN)?;
    let paths = MapOutputs {
        out: args.out.as_deref(),
        npy: args.npy.as_deref(),
        json: args.json.as_deref(),
        steps,
        print,
    };
    paths.declare(&mut outputs, &|prefix| npy_files(prefix).to_vec())?;
    let entropy_box = args.entropy.box_size()?;
    let merged = merge_tiles(&args.tiles)?;
    let command = command_line();
    let MergedBasin { mut map, world, world_source, parts } = merged;
    map.entropy_box = entropy_box;
    warn_unexplained(&map);
    let title = format!(
        "{} ({}), merged from {} tiles",
        navfield::text::printable(world.name()),
        map_title(&world, &map),
        args.tiles.len()
    );
    let report = summary_text(&title, &map);
    let record = |what: &str| merged_record(&world, &world_source, &parts, what, &command);
    stage_map(&mut outputs, &world, map, &paths, &record)?;
    outputs.commit()?;
    print!("{report}");
    Ok(ExitCode::SUCCESS)
}
