//! `navfield eval`: the field at given points, as a table.

use std::path::{Path, PathBuf};
use std::process::ExitCode;

use clap::Args;
use navfield::eval::{columns, evaluate_points};
use navfield::output::OutputSet;
use navfield::provenance::run_record;
use navfield::starts::read_points;
use navfield::{CpuBackend, Scene};

use super::args::{FlowArgs, command_line};

/// Evaluate the field at given points: free or not, g, its factored form h and log P
/// (g = P h), log10 |g|, the unit direction, log phi_k, and with --jacobian the Jacobians of
/// g and of h.
#[derive(Args, Debug)]
#[command(
    allow_negative_numbers = true,
    after_help = "Examples:
  navfield eval worlds/eight.toml --field navigation --k 15 --points points.csv --out values.csv
  navfield eval worlds/flat.toml --field corrected --k 5 --points points.npy --out values.npy --jacobian

Input: an N x n float64 .npy array, or CSV with the header x,y (x,y,z in 3-D).
Output (.npy: an N x c float64 array; any other name: CSV with a header line), one row per
point, columns in this order (2-D shown; 3-D adds the z components):
  free                1 in free space, 0 outside it (every other column is then NaN)
  g_x g_y             the field g = P h (NaN where P over- or underflows f64)
  h_x h_y             the factored field h
  log_p               ln P, P = prod beta_i (times beta0 with the outer barrier)
  log10_norm_g        log10 |g|, finite where P is not
  dir_x dir_y         g / |g|
  log_phi             ln phi_k of the navigation function (NaN for the corrected field)
  with --jacobian:
  jg_xx jg_xy jg_yx jg_yy   the Jacobian of g, jg_ab = d g_a / d b (NaN where P over- or underflows)
  jh_xx jh_xy jh_yx jh_yy   the Jacobian of h, what Newton's method on g = 0 uses
The manifest OUT.json beside the output records what made it and names the columns.
Flow flags (--eta, --eps, ...) do not change the field and are ignored."
)]
pub struct EvalArgs {
    /// The world file (TOML)
    pub world: PathBuf,
    #[command(flatten)]
    pub flow: FlowArgs,
    /// The points: an N x n float64 .npy array, or CSV with the header x,y (or x,y,z)
    #[arg(long)]
    pub points: PathBuf,
    /// The table: .npy (N x c float64) or CSV (any other name)
    #[arg(long)]
    pub out: PathBuf,
    /// Add the Jacobians of g and of h (n x n each, row-major)
    #[arg(long)]
    pub jacobian: bool,
}

fn is_npy(path: &Path) -> bool {
    path.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy"))
}

pub fn run(args: EvalArgs) -> anyhow::Result<ExitCode> {
    let world = navfield::input::load_world(&args.world)?;
    let (field, _) = args.flow.resolve(&world.run_defaults())?;
    let points = read_points(&args.points, world.dim)?;
    let mut outputs = OutputSet::new();
    outputs.input("the world file", &args.world);
    outputs.input("the points file", &args.points);
    outputs.declare_with_manifest("--out", &args.out)?;
    let scene = Scene::from_world(&world);
    let values = evaluate_points(&points, &scene, &field)?;
    let names = columns(world.dim, args.jacobian);
    let source = args.world.display().to_string();
    let record = run_record(
        "field values",
        Some(&command_line()),
        (&world, &source),
        &field,
        None,
        &CpuBackend::default(),
    )
    .with("points", args.points.display().to_string())
    .with("rows", values.len())
    .with("columns", names.clone());
    let rows = values.iter().map(|v| v.row(world.dim, args.jacobian));
    if is_npy(&args.out) {
        let data: Vec<f64> = rows.flatten().collect();
        let shape = [values.len() as u64, names.len() as u64];
        let record = record.with("dtype", "float64").with("shape", shape.to_vec());
        outputs.write_with_manifest(&args.out, record.value(), |w| {
            use npyz::WriterBuilder;
            let mut npy =
                npyz::WriteOptions::<f64>::new().default_dtype().shape(&shape).writer(w).begin_nd()?;
            npy.extend(data.iter().copied())?;
            npy.finish()
        })?;
    } else {
        outputs.write_with_manifest(&args.out, record.value(), |w| {
            writeln!(w, "{}", names.join(","))?;
            for row in rows {
                let cells: Vec<String> = row.iter().map(|v| format!("{v:?}")).collect();
                writeln!(w, "{}", cells.join(","))?;
            }
            Ok(())
        })?;
    }
    outputs.commit()?;
    let free = values.iter().filter(|v| v.free).count();
    println!(
        "wrote {} ({} points, {} in free space, {} columns)",
        args.out.display(),
        values.len(),
        free,
        names.len()
    );
    if free < values.len() {
        // Said on stderr so that a table piped from standard output stays clean.
        eprintln!(
            "note: {} points are outside the free space (free = 0, NaN elsewhere)",
            values.len() - free
        );
    }
    Ok(ExitCode::SUCCESS)
}
