//! `navfield simulate`: run the flow from given starts in one world.

use std::io::Write;
use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::flow::TracedPath;
use navfield::{Agent, AgentResult, Batch, Error, Job, Scene};

use super::args::{BackendArgs, FIELD_SCALE, FieldScaleArgs, FlowArgs, command_line, parse_point};
use super::view::ViewArgs;
use navfield::output::OutputSet;
use navfield::provenance::run_record;
use navfield::render::colormap::FIELD_RANGE_KEY;
use navfield::render::field::{Overlays, colour_range, field_picture_in};
use navfield::render::formats::{Format, write_figure};
use navfield::render::picture_title;

/// Run the paper's discrete flow x <- x + eta g / (|g| + eps) from each start and report
/// where it ends.
#[derive(Args, Debug)]
#[command(
    allow_negative_numbers = true,
    after_help = "Examples:
  navfield simulate worlds/eight.toml --field corrected --k 15 --start -15,5 --start 12,-9
  navfield simulate world.toml --field navigation --k 20 --starts starts.csv --out results.csv
  navfield simulate worlds/flat.toml --field navigation --k 10 --start 0,-15 --trajectory traj.csv --every 10
  navfield simulate worlds/eight.toml --field navigation --k 15 --start 0.5,16 --start 16,5 --plot traj.png

The results CSV has the header index,outcome,steps,obstacle,x,y (and z in 3-D): the outcome by
name (converged, obstacle, boundary, step-limit, stalled, invalid-start), the index of the
obstacle entered (empty otherwise) and the final position."
)]
pub struct SimulateArgs {
    /// The world file (TOML)
    pub world: PathBuf,
    #[command(flatten)]
    pub flow: FlowArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    /// A start position X,Y or X,Y,Z; repeat for several [default: the world's [run] start]
    #[arg(long, value_parser = parse_point, allow_hyphen_values = true, conflicts_with = "starts")]
    pub start: Vec<Vec<f64>>,
    /// A CSV file of starts with the header x,y (or x,y,z)
    #[arg(long)]
    pub starts: Option<PathBuf>,
    /// Write the results CSV here instead of standard output
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Write every agent's path as CSV (index,step,x,y[,z])
    #[arg(long)]
    pub trajectory: Option<PathBuf>,
    /// With --trajectory: keep every N-th step (the start and the end are always kept)
    #[arg(long, default_value_t = 10, requires = "trajectory", value_parser = clap::value_parser!(u32).range(1..))]
    pub every: u32,
    /// Draw the trajectories over a picture of the field (PNG)
    #[arg(long)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub view: ViewArgs,
    #[command(flatten)]
    pub scale: FieldScaleArgs,
    #[command(flatten)]
    pub print: super::args::PrintArgs,
}

fn write_results(w: &mut dyn Write, results: &[AgentResult], dim: usize) -> std::io::Result<()> {
    let axes = &["x", "y", "z"][..dim];
    writeln!(w, "index,outcome,steps,obstacle,{}", axes.join(","))?;
    for (i, r) in results.iter().enumerate() {
        let obstacle = r.obstacle.map(|o| o.to_string()).unwrap_or_default();
        write!(w, "{i},{},{},{obstacle}", r.outcome, r.steps)?;
        for v in &r.position[..dim] {
            write!(w, ",{v:?}")?;
        }
        writeln!(w)?;
    }
    Ok(())
}

pub fn run(args: SimulateArgs) -> anyhow::Result<ExitCode> {
    let world = navfield::input::load_world(&args.world)?;
    let dim = world.dim;
    let run_defaults = world.run_defaults();
    let (field, flow) = args.flow.resolve(&run_defaults)?;

    let starts: Vec<Vec<f64>> = if let Some(path) = &args.starts {
        navfield::starts::read_starts(path, dim)?
    } else if !args.start.is_empty() {
        args.start.clone()
    } else if let Some(s) = run_defaults.start {
        vec![s]
    } else {
        return Err(Error::input("no starts: pass --start X,Y or --starts FILE.csv").into());
    };
    if let Some((i, s)) = starts.iter().enumerate().find(|(_, s)| s.len() != dim) {
        return Err(
            Error::input(format!("start {i} has {} coordinates, the world is {dim}-D", s.len())).into()
        );
    }
    let plot_grid = args.plot.as_ref().map(|_| args.view.grid(&world)).transpose()?;
    let scale = args.scale.choice()?;
    let print = args.print.print(navfield::render::print::Print::COLUMN)?;
    let mut outputs = OutputSet::new();
    outputs.input("the world file", &args.world);
    if let Some(path) = &args.starts {
        outputs.input("the starts file", path);
    }
    if let Some(path) = &args.out {
        outputs.declare_with_manifest("--out", path)?;
    }
    if let Some(path) = &args.trajectory {
        outputs.declare_with_manifest("--trajectory", path)?;
    }
    if let Some(path) = &args.plot {
        Format::of("--plot", path)?;
        outputs.declare("--plot", path)?;
    }

    let padded: Vec<[f64; 3]> = starts
        .iter()
        .map(|s| {
            let mut p = [0.0; 3];
            p[..dim].copy_from_slice(s);
            p
        })
        .collect();
    let scene = Scene::from_world(&world);
    let job = Job { field, flow };
    let agents = padded.iter().map(|&start| Agent { scene: 0, job: 0, start }).collect();
    let batch = Batch::new(vec![scene.clone()], vec![job], agents)?;
    let selected = args.backend.select()?;
    selected.announce();
    let backend = selected.backend.as_ref();
    let source = args.world.display().to_string();
    let starts_source = args.starts.as_ref().map_or("--start".to_string(), |p| p.display().to_string());
    let record = |output: &str| {
        run_record(output, Some(&command_line()), (&world, &source), &field, Some(&flow), backend)
            .with("starts", starts_source.clone())
            .with("agents", padded.len())
    };
    // Paths come from the same backend run as the results: one run, traced when asked for.
    let (results, paths): (Vec<AgentResult>, Vec<TracedPath>) =
        if args.trajectory.is_some() || args.plot.is_some() {
            let every = if args.trajectory.is_some() { args.every } else { 5 };
            let traced = backend.trace(&batch, every)?;
            (traced.iter().map(|(_, r)| *r).collect(), traced.into_iter().map(|(p, _)| p).collect())
        } else {
            (backend.run(&batch)?, Vec::new())
        };

    if let (Some(path), Some(grid)) = (&args.plot, &plot_grid) {
        let samples = backend.raster(&scene, &field, grid)?;
        let drawn: Vec<(Vec<[f64; 3]>, AgentResult)> =
            paths.iter().zip(&results).map(|(p, r)| (p.iter().map(|(_, x)| *x).collect(), *r)).collect();
        let title = picture_title("field", &field, Some(&flow), &world, grid);
        let overlays = Overlays { paths: &drawn, equilibria: None };
        let range = scale.range(&FIELD_SCALE, || colour_range(&samples, false))?;
        let picture = field_picture_in(&world, grid, &samples, false, overlays, (&title, &print), range)?;
        let record = record("trajectory picture")
            .with("grid", navfield::maps::grid_record(grid, dim))
            .with(FIELD_RANGE_KEY, vec![range.0, range.1]);
        write_figure(&mut outputs, path, &picture, &print, &record.value())?;
    }
    if let Some(path) = &args.trajectory {
        outputs.write_with_manifest(path, record("trajectories").with("every", args.every).value(), |w| {
            writeln!(w, "index,step,{}", ["x", "y", "z"][..dim].join(","))?;
            for (i, path) in paths.iter().enumerate() {
                for (t, p) in path {
                    write!(w, "{i},{t}")?;
                    for v in &p[..dim] {
                        write!(w, ",{v:?}")?;
                    }
                    writeln!(w)?;
                }
            }
            Ok(())
        })?;
    }
    if let Some(path) = &args.out {
        outputs.write_with_manifest(path, record("simulate results").value(), |w| {
            write_results(w, &results, dim)
        })?;
    }
    outputs.commit()?;
    if args.out.is_none() {
        {
            let stdout = std::io::stdout();
            let mut lock = stdout.lock();
            write_results(&mut lock, &results, dim).map_err(|e| Error::io("standard output", e))?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
