//! Flags that place a picture over a world: resolution, box, and for 3-D worlds the slice;
//! and progress reporting for long work.

use clap::Args;
use indicatif::{ProgressBar, ProgressStyle};
use navfield::Grid;
use navfield::view::{MAX_RES, bad_res, view_grid};
use navfield::{Result, World};

#[derive(Args, Debug, Clone)]
pub struct ViewArgs {
    /// Resolution: N (N x N pixels) or WxH, up to 8192 per side
    #[arg(long, default_value = "512", value_parser = parse_res)]
    pub res: (u32, u32),
    /// The box XMIN,XMAX,YMIN,YMAX in the picture's two axes, widened about its centre to
    /// square pixels [default: the workspace's bounding square]
    #[arg(long = "box", value_parser = parse_box, allow_hyphen_values = true)]
    pub bbox: Option<[f64; 4]>,
    /// 3-D worlds: the plane, as two axes and a point, e.g. xy@0,0,2 or xz@1,0,0 [default: xy through the target]
    #[arg(long)]
    pub slice: Option<String>,
    /// No progress bar
    #[arg(long)]
    pub quiet: bool,
}

fn parse_res(s: &str) -> std::result::Result<(u32, u32), String> {
    parse_sides(s)
        .filter(|&(w, h)| (1..=MAX_RES).contains(&w) && (1..=MAX_RES).contains(&h))
        .ok_or_else(|| bad_res(s))
}

/// `N` as (N, N) or `WxH` as (W, H): the one reading of a resolution, for every flag.
fn parse_sides(s: &str) -> Option<(u32, u32)> {
    match s.trim().split_once(['x', 'X']) {
        Some((w, h)) => Some((w.trim().parse().ok()?, h.trim().parse().ok()?)),
        None => s.trim().parse().ok().map(|n| (n, n)),
    }
}

/// The value parser of a flag for square maps (N x N pixels, N in `sides`): the message of a
/// resolution it refuses says the form it takes, and a WxH that is not square is refused as
/// such.
pub fn square_res(
    sides: std::ops::RangeInclusive<u32>,
) -> impl Fn(&str) -> std::result::Result<u32, String> + Clone + Send + Sync + 'static {
    move |s: &str| {
        let expected = format!("expected N for N x N pixels, N from {} to {}", sides.start(), sides.end());
        match parse_sides(s) {
            Some((w, h)) if w != h => Err(format!("'{s}': these maps are square, {expected}")),
            Some((n, _)) if sides.contains(&n) => Ok(n),
            _ => Err(format!("'{s}' is not a resolution: {expected}")),
        }
    }
}

fn parse_box(s: &str) -> std::result::Result<[f64; 4], String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|p| p.trim().parse::<f64>())
        .collect::<std::result::Result<_, _>>()
        .map_err(|_| format!("'{s}' is not a box XMIN,XMAX,YMIN,YMAX"))?;
    match v[..] {
        [a, b, c, d] if a < b && c < d && v.iter().all(|x| x.is_finite()) => Ok([a, b, c, d]),
        _ => Err(format!("'{s}' is not a box XMIN,XMAX,YMIN,YMAX with XMIN < XMAX and YMIN < YMAX")),
    }
}

impl ViewArgs {
    pub fn grid(&self, world: &World) -> Result<Grid> {
        view_grid(world, self.res, self.bbox, self.slice.as_deref())
    }
}

/// A progress bar on a terminal; hidden when stderr is piped or with `--quiet`.
pub fn progress(quiet: bool, total: usize, what: &str) -> ProgressBar {
    progress_in(quiet, total, what, "pixels")
}

/// A progress bar counting `unit`s (e.g. "values of k").
pub fn progress_in(quiet: bool, total: usize, what: &str, unit: &str) -> ProgressBar {
    use std::io::IsTerminal;
    if quiet || !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(total as u64);
    bar.set_style(
        ProgressStyle::with_template(&format!(
            "{{msg}} [{{bar:40}}] {{pos}}/{{len}} {unit}, {{elapsed}} (eta {{eta}})"
        ))
        .unwrap_or_else(|_| ProgressStyle::default_bar())
        .progress_chars("=> "),
    );
    bar.set_message(what.to_string());
    bar
}
