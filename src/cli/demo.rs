//! `navfield demo`: the paper's Figure 3 on the embedded world, and more: basin maps and
//! field pictures of both flows side by side, with a dozen trajectories each.

use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

use clap::Args;
use navfield::basin::{BasinMap, Grid};
use navfield::flow::in_free_space;
use navfield::output::{check_writable, write_json, write_png};
use navfield::render::{basin::basin_picture, compose, field::field_picture};
use navfield::world::embedded;
use navfield::{Agent, AgentResult, Batch, Error, Field, FieldKind, FlowParams, Job, Scene};

use super::args::BackendArgs;
use super::basin::print_summary;
use super::view::progress;

/// The main job, needing no file: on the embedded world of eight ellipses (worlds/eight.toml,
/// the paper's section "Correcting the Field", k = 15), compute the basin maps and field
/// pictures of the navigation and the corrected flows and write them side by side.
#[derive(Args, Debug)]
#[command(after_help = "Examples:
  navfield demo
  navfield demo --out figures --res 800

Writes DIR/figure3.png (field pictures with trajectories over basin maps, navigation left,
corrected right), the four panels alone, and DIR/basin-navigation.json, DIR/basin-corrected.json.")]
pub struct DemoArgs {
    /// Folder for the pictures (created if missing)
    #[arg(long, default_value = "navfield-demo")]
    pub out: PathBuf,
    /// Pixels per side of each panel
    #[arg(long, default_value_t = 360, value_parser = clap::value_parser!(u32).range(16..=4096))]
    pub res: u32,
    #[command(flatten)]
    pub backend: BackendArgs,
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

pub fn run(args: DemoArgs) -> anyhow::Result<ExitCode> {
    let started = Instant::now();
    std::fs::create_dir_all(&args.out).map_err(|e| Error::io(&args.out, e))?;
    let file = |name: &str| args.out.join(name);
    let names = [
        "figure3.png",
        "field-navigation.png",
        "field-corrected.png",
        "basin-navigation.png",
        "basin-corrected.png",
    ];
    for n in names {
        check_writable(&file(n))?;
    }
    let world = embedded::eight();
    let scene = Scene::from_world(&world);
    let k = 15.0;
    let r = world.radius0;
    let grid = Grid::planar(-r, r, -r, r, args.res, args.res)?;
    let backend = args.backend.select()?;
    let flow = FlowParams::default();
    let starts = starts(&scene);
    let mut fields = Vec::new();
    let mut basins = Vec::new();
    for kind in [FieldKind::Navigation, FieldKind::Corrected] {
        let field = Field::new(kind, None, k);
        let title = format!("{} field, k = {k}", kind.name());
        let bar = progress(args.quiet, grid.len(), kind.name());
        let map =
            BasinMap::compute(&world, field, flow, grid, backend.as_ref(), &|d| bar.set_position(d as u64))?;
        bar.finish_and_clear();
        let samples = backend.raster(&scene, &field, &grid)?;
        let agents = starts.iter().map(|&start| Agent { scene: 0, job: 0, start }).collect();
        let batch = Batch::new(vec![scene.clone()], vec![Job { field, flow }], agents)?;
        let paths: Vec<(Vec<[f64; 3]>, AgentResult)> = backend
            .trace(&batch, 5)?
            .into_iter()
            .map(|(p, r)| (p.into_iter().map(|(_, x)| x).collect(), r))
            .collect();
        let trapped = paths.iter().filter(|(_, r)| r.outcome != navfield::Outcome::Converged).count();
        fields.push(field_picture(&world, &grid, &samples, false, &paths, &title));
        basins.push(basin_picture(&world, &map, &title));
        write_json(&file(&format!("basin-{}.json", kind.name())), &map.summary(world.name()))?;
        print_summary(&title, &map);
        println!(
            "  trajectories: {} of {} from the ring of starts do not reach the target",
            trapped,
            paths.len()
        );
    }
    write_png(&file("field-navigation.png"), &fields[0])?;
    write_png(&file("field-corrected.png"), &fields[1])?;
    write_png(&file("basin-navigation.png"), &basins[0])?;
    write_png(&file("basin-corrected.png"), &basins[1])?;
    let figure = compose(&[fields[0].clone(), fields[1].clone(), basins[0].clone(), basins[1].clone()], 2);
    write_png(&file("figure3.png"), &figure)?;
    println!(
        "wrote {} in {:.1} s on {}",
        Path::new(&args.out).join("figure3.png").display(),
        started.elapsed().as_secs_f64(),
        backend.name()
    );
    Ok(ExitCode::SUCCESS)
}
