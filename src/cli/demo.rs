//! `navfield demo`: the paper's Figure 3 on the embedded world, and more: basin maps and
//! field pictures of both flows side by side, with a dozen trajectories each.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use navfield::Grid;
use navfield::basin::BasinMap;
use navfield::flow::in_free_space;
use navfield::output::OutputSet;
use navfield::provenance::{Provenance, run_record, world_record};
use navfield::render::basin::{basin_picture_in, steps_range};
use navfield::render::colormap::{FIELD_RANGE_KEY, STEPS_RANGE_KEY};
use navfield::render::field::{Overlays, colour_range, field_picture_in};
use navfield::render::formats::write_figure;
use navfield::render::print::Print;
use navfield::render::svg::Figure;
use navfield::render::{compose, panel_print, picture_title};
use navfield::world::embedded;
use navfield::{Agent, AgentResult, Batch, Error, Field, FieldKind, FlowParams, Job, Scene};

use super::args::{BackendArgs, PrintArgs, RefineArgs, command_line};
use super::basin::{print_summary, warn_unexplained};
use super::view::progress;

/// The main job, needing no file: on the embedded world of eight ellipses (worlds/eight.toml,
/// the paper's section "Correcting the Field", k = 15), compute the basin maps and field
/// pictures of the navigation and the corrected flows and write them side by side.
#[derive(Args, Debug)]
#[command(after_help = "Examples:
  navfield demo
  navfield demo --out figures --res 800
  navfield demo --res 2048 --refine

Writes DIR/figure3.png (field pictures with trajectories over basin maps, navigation left,
corrected right), the four panels alone, and DIR/basin-navigation.json, DIR/basin-corrected.json.
With --format svg or pdf the pictures are vector figures, the maps embedded at --res.")]
pub struct DemoArgs {
    /// Folder for the pictures (created if missing)
    #[arg(long, default_value = "navfield-demo")]
    pub out: PathBuf,
    /// Pixels per side of each panel
    #[arg(long, default_value_t = 600, value_parser = super::view::square_res(16..=4096))]
    pub res: u32,
    /// The pictures' format
    #[arg(long, value_enum, default_value_t = PictureFormat::Png)]
    pub format: PictureFormat,
    #[command(flatten)]
    pub backend: BackendArgs,
    #[command(flatten)]
    pub refine: RefineArgs,
    #[command(flatten)]
    pub print: PrintArgs,
    /// No progress bar
    #[arg(long)]
    pub quiet: bool,
}

/// A dozen starts on a ring near the workspace edge, behind the obstacles as seen from the
/// target, like the paper's figure.
fn starts(scene: &Scene) -> Vec<[f64; 3]> {
    (0..12)
        .map(|k| {
            let a = (15.0 + 30.0 * k as f64).to_radians();
            [17.5 * a.cos(), 17.5 * a.sin(), 0.0]
        })
        .filter(|p| in_free_space(&[p[0], p[1]], scene))
        .collect()
}

/// The format of the demo's pictures.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum PictureFormat {
    Png,
    Svg,
    Pdf,
}

impl PictureFormat {
    fn extension(self) -> &'static str {
        match self {
            PictureFormat::Png => "png",
            PictureFormat::Svg => "svg",
            PictureFormat::Pdf => "pdf",
        }
    }
}

pub fn run(args: DemoArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    let file = |name: &str| args.out.join(name);
    let ext = args.format.extension();
    let names = [
        format!("figure3.{ext}"),
        format!("field-navigation.{ext}"),
        format!("field-corrected.{ext}"),
        format!("basin-navigation.{ext}"),
        format!("basin-corrected.{ext}"),
        "basin-navigation.json".to_string(),
        "basin-corrected.json".to_string(),
    ];
    if args.out.exists() && !args.out.is_dir() {
        return Err(Error::input(format!("--out {}: not a folder", args.out.display())).into());
    }
    // The folder is made only when the outputs are about to be staged, so a refused or failed
    // run leaves no empty folder behind; until then its files are checked through its parent.
    let made_folder = !args.out.exists();
    if made_folder {
        let parent = args.out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
        navfield::output::check_writable(&parent.join(".navfield-demo-check"))?;
    }
    // figure3 at the page's width; each panel, alone too, at its column of it.
    let print = args.print.print(Print::PAGE)?;
    let panel = panel_print(&print, 2);
    panel.check()?;
    let world = embedded::eight();
    let scene = Scene::from_world(&world);
    let k = 15.0;
    let r = world.radius0;
    let grid = Grid::planar(-r, r, -r, r, args.res, args.res)?;
    let refine = args.refine.params()?;
    let selected = args.backend.select()?;
    selected.announce();
    let backend = selected.backend.as_ref();
    let flow = FlowParams::default();
    let starts = starts(&scene);
    let command = command_line();
    let mut field_inputs = Vec::new();
    let mut basin_inputs = Vec::new();
    let mut summaries = Vec::new();
    for kind in [FieldKind::Navigation, FieldKind::Corrected] {
        let field = Field::new(kind, None, k);
        let title = picture_title("field", &field, Some(&flow), &world, &grid);
        let basin_title = picture_title("basins", &field, Some(&flow), &world, &grid);
        let stops = args.refine.stops(&world, &field, &flow)?;
        let bar = progress(args.quiet, grid.len(), kind.name());
        let map =
            BasinMap::exact_or_refined(&world, (field, flow, stops), grid, refine.as_ref(), backend, &|d| {
                bar.set_position(d as u64)
            })?;
        bar.finish_and_clear();
        warn_unexplained(&map);
        let samples = backend.raster(&scene, &field, &grid)?;
        let agents = starts.iter().map(|&start| Agent { scene: 0, job: 0, start }).collect();
        let batch = Batch::new(vec![scene.clone()], vec![Job { field, flow }], agents)?
            .with_stops(vec![map.stops.as_ref().map_or_else(Vec::new, |s| s.points.clone())])?;
        let paths: Vec<(Vec<[f64; 3]>, AgentResult)> = backend
            .trace(&batch, 5)?
            .into_iter()
            .map(|(p, r)| (p.into_iter().map(|(_, x)| x).collect(), r))
            .collect();
        let trapped = paths.iter().filter(|(_, r)| r.outcome != navfield::Outcome::Converged).count();
        let traced = paths.len();
        let record = |output: &str| {
            run_record(output, Some(&command), (&world, "embedded: eight"), &field, Some(&flow), backend)
                .with("grid", navfield::maps::grid_record(&grid, world.dim))
        };
        field_inputs.push((samples, paths, title.clone(), record("demo field picture")));
        let summary = |output: &str| {
            navfield::maps::summary(
                &map,
                Provenance::new(output, Some(&command))
                    .with("world", world_record(&world, "embedded: eight")),
            )
        };
        summaries.push(summary("demo basin summary")?);
        let record = summary("demo basin picture")?;
        print_summary(&title, &map);
        println!("  trajectories: {} of {} from the ring of starts do not reach the target", trapped, traced);
        basin_inputs.push((map, basin_title, record));
    }
    // The two basin panels are compared, so their time shadings share one scale...
    let steps: Vec<(f64, f64)> = basin_inputs.iter().map(|(m, ..)| steps_range(m)).collect();
    let steps = (
        steps.iter().map(|r| r.0).fold(f64::INFINITY, f64::min),
        steps.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max),
    );
    // The summaries record the range the pictures are shaded over, for --scale-from.
    for s in summaries.iter_mut().chain(basin_inputs.iter_mut().map(|(_, _, record)| record)) {
        s[STEPS_RANGE_KEY] = serde_json::json!([steps.0, steps.1]);
    }
    let basins: Vec<(Figure, serde_json::Value)> = basin_inputs
        .into_iter()
        .map(|(map, title, record)| Ok((basin_picture_in(&world, &map, &title, steps, &panel)?, record)))
        .collect::<navfield::Result<_>>()?;
    // ...and so do the two field panels' colours.
    let ranges: Vec<(f64, f64)> = field_inputs.iter().map(|(s, ..)| colour_range(s, false)).collect();
    let shared = (
        ranges.iter().map(|r| r.0).fold(f64::INFINITY, f64::min),
        ranges.iter().map(|r| r.1).fold(f64::NEG_INFINITY, f64::max),
    );
    let fields: Vec<(Figure, Provenance)> = field_inputs
        .into_iter()
        .map(|(samples, paths, title, record)| {
            let picture = field_picture_in(
                &world,
                &grid,
                &samples,
                false,
                Overlays { paths: &paths, equilibria: None },
                (&title, &panel),
                shared,
            )?;
            Ok((picture, record.with(FIELD_RANGE_KEY, vec![shared.0, shared.1])))
        })
        .collect::<navfield::Result<_>>()?;
    if made_folder {
        std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    }
    let mut outputs = OutputSet::new();
    for n in &names {
        outputs.declare("--out", &file(n))?;
    }
    let panels: Vec<Figure> =
        [&fields[0].0, &fields[1].0, &basins[0].0, &basins[1].0].into_iter().cloned().collect();
    let figure = compose(&panels, 2, &print);
    let demo = Provenance::new("demo figure 3", Some(&command))
        .with("world", world_record(&world, "embedded: eight"))
        .with("k", k)
        .with(
            "panels",
            vec![fields[0].1.value(), fields[1].1.value(), basins[0].1.clone(), basins[1].1.clone()],
        );
    write_figure(&mut outputs, &file(&names[0]), &figure, &print, &demo.value())?;
    write_figure(&mut outputs, &file(&names[1]), &fields[0].0, &panel, &fields[0].1.value())?;
    write_figure(&mut outputs, &file(&names[2]), &fields[1].0, &panel, &fields[1].1.value())?;
    write_figure(&mut outputs, &file(&names[3]), &basins[0].0, &panel, &basins[0].1)?;
    write_figure(&mut outputs, &file(&names[4]), &basins[1].0, &panel, &basins[1].1)?;
    outputs.write_json(&file(&names[5]), &summaries[0])?;
    outputs.write_json(&file(&names[6]), &summaries[1])?;
    let written = match outputs.commit() {
        Ok(w) => w,
        Err(e) => {
            if made_folder {
                let _ = std::fs::remove_dir(&args.out);
            }
            return Err(e.into());
        }
    };
    for path in &written {
        println!("wrote {}", navfield::text::printable_path(path));
    }
    println!("in {:.1} s on {}", started.elapsed().as_secs_f64(), backend.name());
    Ok(ExitCode::SUCCESS)
}
