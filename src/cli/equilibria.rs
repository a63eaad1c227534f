//! `navfield equilibria`: every equilibrium of the field in free space, located and
//! classified, with the Poincaré–Hopf completeness check.

use std::path::PathBuf;
use std::process::ExitCode;

use clap::Args;
use navfield::Scene;
use navfield::attractors::{basin_seed_map, clusters_record, match_clusters, seed_clusters};
use navfield::equilibria::{SearchOptions, find_equilibria};
use navfield::output::OutputSet;
use navfield::provenance::run_record;
use navfield::render::colormap::FIELD_RANGE_KEY;
use navfield::render::field::{Overlays, colour_range, field_picture_in};
use navfield::render::formats::{Format, write_figure};
use navfield::render::picture_title;

use super::args::{BackendArgs, FIELD_SCALE, FieldScaleArgs, FlowArgs, command_line};
use super::view::ViewArgs;

/// Find every equilibrium of the field in free space by Newton's method from many seeds,
/// classify each by the eigenvalues of its Jacobian, and check the count against the
/// Poincaré–Hopf identity.
#[derive(Args, Debug)]
#[command(
    allow_negative_numbers = true,
    after_help = "Examples:
  navfield equilibria worlds/flat.toml --field navigation --k 10
  navfield equilibria worlds/eight.toml --field corrected --k 15 --outer-barrier on --json eq.json

Seeds: a grid over the workspace (--grid per side), rings around every obstacle and inside the
workspace boundary, the target, and the trapped clusters of a coarse basin map (--basin-res, 0 for
none; the flow flags and --backend apply to it). Each seed goes to a zero of h (g = P h) by damped
Newton steps with the analytic Jacobian; zeros in free space are kept, once each.

Types: stable node or focus, saddle, unstable node or focus (degenerate: an eigenvalue with zero
real part); u is the number of eigenvalues of the Jacobian with positive real part. Where the
field points into the free space on every boundary (either field with the outer barrier), the
sum of (-1)^u must equal the Euler characteristic of the free space, 1 - m in 2-D and 1 + m in
3-D for m obstacles; a mismatch is a warning that an equilibrium was missed. Without the outer
barrier the identity need not hold.

JSON (--json): the run's provenance, 'equilibria' (position, target, type, unstable,
eigenvalues of grad g and of grad h as [re, im] pairs, log_p, residual_h), 'counts',
'poincare_hopf' (signed_count, expected, holds, note), 'search' (seeds, converged, wall_seconds)
and 'basin_clusters' (each cluster of the seed map's trapped end points, with the equilibrium
that captures it as basin attributes them)."
)]
pub struct EquilibriaArgs {
    /// The world file (TOML)
    pub world: PathBuf,
    #[command(flatten)]
    pub flow: FlowArgs,
    #[command(flatten)]
    pub backend: BackendArgs,
    /// Seed grid points per side [default: 48 in 2-D, 16 in 3-D]
    #[arg(long)]
    pub grid: Option<u32>,
    /// Resolution of the basin map whose trapped end points (stalled or at the step limit)
    /// are seeds (in 3-D, the x-y plane through the target); 0 for none
    #[arg(long, default_value_t = 64)]
    pub basin_res: u32,
    /// Write the equilibria as JSON
    #[arg(long)]
    pub json: Option<PathBuf>,
    /// Draw the equilibria over the field picture (.png, .svg or .pdf): stable spurious ones as
    /// red squares, saddles as triangles, unstable ones as diamonds, the target as a white disc
    #[arg(long)]
    pub plot: Option<PathBuf>,
    #[command(flatten)]
    pub view: ViewArgs,
    #[command(flatten)]
    pub scale: FieldScaleArgs,
    #[command(flatten)]
    pub print: super::args::PrintArgs,
}

fn fmt_point(p: &[f64]) -> String {
    p.iter().map(|v| format!("{v:.9}")).collect::<Vec<_>>().join(", ")
}

pub fn run(args: EquilibriaArgs) -> anyhow::Result<ExitCode> {
    let world = navfield::input::load_world(&args.world)?;
    let (field, flow) = args.flow.resolve(&world.run_defaults())?;
    let mut outputs = OutputSet::new();
    outputs.input("the world file", &args.world);
    if let Some(path) = &args.json {
        outputs.declare("--json", path)?;
    }
    let plot_grid = match &args.plot {
        Some(path) => {
            Format::of("--plot", path)?;
            outputs.declare("--plot", path)?;
            Some(args.view.grid(&world)?)
        }
        None => None,
    };
    let scale = args.scale.choice()?;
    let print = args.print.print(navfield::render::print::Print::COLUMN)?;
    let mut options = SearchOptions::for_dim(world.dim);
    if let Some(g) = args.grid {
        options.grid = g as usize;
    }
    options.check(world.dim)?;
    if args.basin_res > 0 {
        navfield::attractors::check_seed_res(args.basin_res)?;
    }
    let selected = args.backend.select()?;
    let backend = selected.backend.as_ref();
    let clusters = if args.basin_res > 0 {
        selected.announce();
        seed_clusters(&basin_seed_map(&world, &field, flow, args.basin_res, backend)?)
    } else {
        Vec::new()
    };
    options.extra_seeds = clusters.iter().map(|c| c.position).collect();
    let set = find_equilibria(&world, &field, &options)?;
    let matches = match_clusters(&world, &set, &flow, &clusters);
    let dim = world.dim;
    if let Some(path) = &args.json {
        let source = args.world.display().to_string();
        let clusters = clusters_record(&clusters, &matches, dim);
        let record =
            run_record("equilibria", Some(&command_line()), (&world, &source), &field, Some(&flow), backend)
                .with("grid", options.grid)
                .with("basin_res", args.basin_res)
                .extend(set.to_json())
                .with("basin_clusters", clusters);
        outputs.write_json(path, &record.value())?;
    }
    if let (Some(path), Some(grid)) = (&args.plot, &plot_grid) {
        let samples = backend.raster(&Scene::from_world(&world), &field, grid)?;
        let title = picture_title("field and its equilibria", &field, None, &world, grid);
        let overlays = Overlays { paths: &[], equilibria: Some(&set) };
        let range = scale.range(&FIELD_SCALE, || colour_range(&samples, false))?;
        let picture = field_picture_in(&world, grid, &samples, false, overlays, (&title, &print), range)?;
        let source = args.world.display().to_string();
        let record =
            run_record("equilibria picture", Some(&command_line()), (&world, &source), &field, None, backend)
                .with("grid", navfield::maps::grid_record(grid, dim))
                .with(FIELD_RANGE_KEY, vec![range.0, range.1])
                .extend(set.to_json());
        write_figure(&mut outputs, path, &picture, &print, &record.value())?;
    }
    outputs.commit()?;

    println!(
        "{}: {} field, k = {}, outer barrier {}: {} equilibria ({} seeds, {:.2} s)",
        navfield::text::printable(world.name()),
        field.kind.name(),
        navfield::numbers::fmt(field.k),
        if field.outer_barrier { "on" } else { "off" },
        set.equilibria.len(),
        set.seeds.total(),
        set.wall_seconds
    );
    println!(
        "  {:>3}  {:<20} {:>2}  {:<w$}  eigenvalues of grad h",
        "#",
        "type",
        "u",
        "position",
        w = 15 * dim
    );
    for (i, e) in set.equilibria.iter().enumerate() {
        let kind = if e.target { format!("{} (target)", e.kind.name()) } else { e.kind.name().to_string() };
        let eig: Vec<String> = e
            .eigenvalues_h
            .iter()
            .map(
                |l| if l.im == 0.0 { format!("{:.4e}", l.re) } else { format!("{:.4e}{:+.4e}i", l.re, l.im) },
            )
            .collect();
        println!(
            "  {i:>3}  {kind:<20} {:>2}  {:<w$}  {}",
            e.unstable,
            fmt_point(&e.position[..dim]),
            eig.join(", "),
            w = 15 * dim
        );
    }
    for (n, (c, i)) in clusters.iter().zip(&matches).enumerate() {
        let p = fmt_point(&c.position[..dim]);
        match i {
            Some(i) => println!("  basin-map trapped cluster {} at ({p}) ends at equilibrium {i}", n + 1),
            None => println!("  basin-map trapped cluster {} at ({p}) ends at no equilibrium", n + 1),
        }
    }
    let check = &set.check;
    match check.expected {
        Some(expected) => {
            println!(
                "  Poincare-Hopf: sum of (-1)^u = {}, Euler characteristic of the free space = {expected}",
                check.signed_count
            );
            if check.holds() == Some(false) {
                eprintln!(
                    "warning: the signed count {} differs from the Euler characteristic {expected}: an equilibrium was missed (try a finer --grid)",
                    check.signed_count
                );
            }
        }
        None => println!("  sum of (-1)^u = {}", check.signed_count),
    }
    if let Some(note) = &check.note {
        println!("  note: {note}");
    }
    Ok(ExitCode::SUCCESS)
}
