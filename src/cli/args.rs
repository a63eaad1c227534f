//! Flags shared by the commands that integrate the flow, and their resolution against a
//! world's `[run]` table: a flag wins over the table, the table over the built-in default.

use std::path::PathBuf;

use clap::{Args, ValueEnum};
use navfield::refinement::RefineParams;
use navfield::render::colormap::{FIELD_RANGE_KEY, STEPS_RANGE_KEY, ScaleChoice, ScaleFlags, parse_ends};
use navfield::render::print::{Print, SvgText};
use navfield::stops::StopPoints;
use navfield::world::RunSpec;
use navfield::{
    Backend, BackendChoice, Error, Field, FieldKind, FlowParams, Precision, Result, World, select_backend,
};

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum FieldArg {
    Navigation,
    Corrected,
}

impl From<FieldArg> for FieldKind {
    fn from(f: FieldArg) -> FieldKind {
        match f {
            FieldArg::Navigation => FieldKind::Navigation,
            FieldArg::Corrected => FieldKind::Corrected,
        }
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum OnOff {
    On,
    Off,
}

#[derive(Args, Debug, Clone)]
pub struct FlowArgs {
    /// The field to follow [default: the world's [run] field]
    #[arg(long, value_enum)]
    pub field: Option<FieldArg>,
    /// Include the workspace barrier beta0 in the field [default: on for navigation, off for corrected]
    #[arg(long, value_enum)]
    pub outer_barrier: Option<OnOff>,
    /// The navigation parameter k [default: the world's [run] k]
    #[arg(long)]
    pub k: Option<f64>,
    /// Step size [default: 0.01]
    #[arg(long)]
    pub eta: Option<f64>,
    /// Normalization constant in g / (|g| + eps) [default: 1e-4]
    #[arg(long)]
    pub eps: Option<f64>,
    /// Step budget [default: 50000]
    #[arg(long)]
    pub max_steps: Option<u32>,
    /// Success radius around the target [default: eta]
    #[arg(long)]
    pub tol: Option<f64>,
    /// Turn off stall detection: trapped agents run to the step limit
    #[arg(long)]
    pub no_stall: bool,
}

impl FlowArgs {
    /// The flags over the world's `[run]` table (`RunSpec::resolve`).
    pub fn resolve(&self, run: &RunSpec) -> Result<(Field, FlowParams)> {
        run.resolve(&RunSpec {
            field: self.field.map(FieldKind::from),
            outer_barrier: self.outer_barrier.map(|o| matches!(o, OnOff::On)),
            k: self.k,
            eta: self.eta,
            eps: self.eps,
            max_steps: self.max_steps,
            tol: self.tol,
            stall: self.no_stall.then_some(false),
            start: None,
        })
        .map_err(Into::into)
    }
}

/// Coarse-to-fine basin maps (`navfield::refine`).
#[derive(Args, Debug, Clone)]
pub struct RefineArgs {
    /// Coarse to fine: run a coarse grid of pixels, then only the blocks near a change of label
    /// or an edge of the free space; the other pixels inherit their block's label, and an audit
    /// runs 1% of them exactly (see below)
    #[arg(long)]
    pub refine: bool,
    /// With --refine: pixels between the coarsest samples, a power of two from 2 to 256
    #[arg(long, requires = "refine", default_value_t = RefineParams::default().spacing)]
    pub refine_spacing: u32,
    /// With --refine: a block is refined when one within this many blocks (1 to 8) has
    /// another label or an edge
    #[arg(long, requires = "refine", default_value_t = RefineParams::default().margin)]
    pub refine_margin: u32,
    /// Locate the stable spurious equilibria first (as navfield equilibria does) and end an
    /// agent stalled once its stall detector's wait has begun within tol (at most 4 eta) of
    /// one: outcomes as without, fewer steps [default: on with --refine and stall detection,
    /// else off]
    #[arg(long, value_enum, num_args = 0..=1, default_missing_value = "on", value_name = "on|off")]
    pub stop_at_equilibria: Option<OnOff>,
}

impl RefineArgs {
    /// The refinement asked for, checked before any work; `None` for an exact map.
    pub fn params(&self) -> Result<Option<RefineParams>> {
        if !self.refine {
            return Ok(None);
        }
        let p = RefineParams {
            spacing: self.refine_spacing,
            margin: self.refine_margin,
            ..RefineParams::default()
        };
        p.check().map_err(|e| Error::input(format!("--refine: {e}")))?;
        Ok(Some(p))
    }

    /// The known equilibria of `field` in `world` to stop at, where asked for (by default
    /// with `--refine` only: `StopPoints::where_asked`).
    pub fn stops(&self, world: &World, field: &Field, flow: &FlowParams) -> Result<Option<StopPoints>> {
        StopPoints::where_asked(
            world,
            field,
            flow,
            self.stop_at_equilibria.map(|o| matches!(o, OnOff::On)),
            self.refine,
        )
        .map_err(Into::into)
    }
}

/// A field picture's colour scale of log10 |g|, shared with another figure: its recorded
/// range, or ends given by hand (`ScaleChoice`).
#[derive(Args, Debug, Clone)]
pub struct FieldScaleArgs {
    /// Colour log10 |g| over the range another picture recorded: the JSON `navfield field
    /// --json` wrote (its log10_g_range), so that two pictures share one scale
    #[arg(long, value_name = "OTHER.json", conflicts_with_all = ["vmin", "vmax"])]
    pub scale_from: Option<PathBuf>,
    /// The lower end of the colour range of log10 |g| [default: the picture's 2nd percentile]
    #[arg(long, value_name = "LOG10")]
    pub vmin: Option<f64>,
    /// The upper end of the colour range of log10 |g| [default: the picture's 98th percentile]
    #[arg(long, value_name = "LOG10")]
    pub vmax: Option<f64>,
}

/// The flags of `FieldScaleArgs`, for the refusals.
pub const FIELD_SCALE: ScaleFlags =
    ScaleFlags { from: "--scale-from", ends: "--vmin/--vmax", key: FIELD_RANGE_KEY, positive: false };

impl FieldScaleArgs {
    /// The scale asked for, its ends checked before any work.
    pub fn choice(&self) -> Result<ScaleChoice> {
        let choice = ScaleChoice { from: self.scale_from.clone(), lo: self.vmin, hi: self.vmax };
        choice.fixed(&FIELD_SCALE)?;
        Ok(choice)
    }
}

/// A basin map's range of steps to the target, shared with another map.
#[derive(Args, Debug, Clone)]
pub struct StepsScaleArgs {
    /// Shade the target's basin over the steps range another map recorded: the JSON summary
    /// `navfield basin --json` wrote (its steps_range), so that two maps share one scale
    #[arg(long, value_name = "OTHER.json", conflicts_with = "steps_range")]
    pub scale_from: Option<PathBuf>,
    /// Shade the target's basin over LO to HI steps (log scale) [default: the 1st to 99th
    /// percentile of the basin's computed step counts]
    #[arg(long, value_name = "LO,HI")]
    pub steps_range: Option<String>,
}

/// The flags of `StepsScaleArgs`, for the refusals.
pub const STEPS_SCALE: ScaleFlags =
    ScaleFlags { from: "--scale-from", ends: "--steps-range", key: STEPS_RANGE_KEY, positive: true };

impl StepsScaleArgs {
    /// The scale asked for, its ends checked before any work.
    pub fn choice(&self) -> Result<ScaleChoice> {
        let ends = self.steps_range.as_deref().map(|s| parse_ends("--steps-range", s)).transpose()?;
        let choice =
            ScaleChoice { from: self.scale_from.clone(), lo: ends.map(|e| e.0), hi: ends.map(|e| e.1) };
        choice.fixed(&STEPS_SCALE)?;
        Ok(choice)
    }
}

#[derive(Clone, Copy, Debug, ValueEnum)]
pub enum BackendArg {
    /// A hardware GPU if there is one, else the CPU
    Auto,
    Cpu,
    Gpu,
}

#[derive(Clone, Copy, Debug, ValueEnum, PartialEq)]
pub enum PrecisionArg {
    F32,
    F64,
}

impl From<PrecisionArg> for Precision {
    fn from(p: PrecisionArg) -> Precision {
        match p {
            PrecisionArg::F32 => Precision::F32,
            PrecisionArg::F64 => Precision::F64,
        }
    }
}

#[derive(Args, Debug, Clone)]
pub struct BackendArgs {
    /// Where to run [default: NAVFIELD_BACKEND, else auto]
    #[arg(long, value_enum)]
    pub backend: Option<BackendArg>,
    /// The GPU's arithmetic for flows: f32, or f64 on adapters with SHADER_F64 and
    /// SHADER_INT64 (`navfield devices` says): the f64 CPU path's operations in its order,
    /// slower than f32 on most GPUs; field values then come from the CPU path. The CPU is
    /// f64 always [default: f32 on the GPU]
    #[arg(long, value_enum)]
    pub precision: Option<PrecisionArg>,
}

/// A chosen backend, and the note to show (after the input is checked) when `auto` fell
/// back to the CPU.
pub struct Selected {
    pub backend: Box<dyn Backend>,
    note: Option<String>,
}

impl Selected {
    /// Shows the note: once, when the input is checked and the work is about to start.
    pub fn announce(&self) {
        if let Some(n) = &self.note {
            eprintln!("note: {n}");
        }
    }
}

impl BackendArg {
    /// The engine's name for the choice.
    pub fn choice(self) -> BackendChoice {
        match self {
            BackendArg::Auto => BackendChoice::Auto,
            BackendArg::Cpu => BackendChoice::Cpu,
            BackendArg::Gpu => BackendChoice::Gpu,
        }
    }
}

impl BackendArgs {
    pub fn select(&self) -> Result<Selected> {
        let flag = self.backend.map(BackendArg::choice);
        let precision = self.precision.map(Precision::from);
        let (backend, note) = select_backend(BackendChoice::resolve(flag)?, precision)?;
        Ok(Selected { backend, note })
    }
}

/// The command line, for the provenance of every output; the program is named `navfield`
/// wherever it was installed.
pub fn command_line() -> Vec<String> {
    let args = std::env::args_os().skip(1).map(|a| a.to_string_lossy().into_owned());
    std::iter::once("navfield".to_string()).chain(args).collect()
}

/// Parses `X,Y` or `X,Y,Z`.
pub fn parse_point(s: &str) -> std::result::Result<Vec<f64>, String> {
    let v: std::result::Result<Vec<f64>, _> = s.split(',').map(|p| p.trim().parse::<f64>()).collect();
    match v {
        Ok(v) if (v.len() == 2 || v.len() == 3) && v.iter().all(|x| x.is_finite()) => Ok(v),
        _ => Err(format!("'{s}' is not a point: expected X,Y or X,Y,Z with finite numbers")),
    }
}

/// How an SVG figure carries its text (`--svg-text`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum SvgTextArg {
    /// `<text>` in DejaVu Sans: editable; laid out as drawn where the reader has the font
    Text,
    /// Every glyph as a path: the same in every reader, no font needed
    Paths,
}

/// A figure's printed size (`--width`, `--font-pt`, `--svg-text`), independent of `--res`.
#[derive(Args, Debug, Clone)]
pub struct PrintArgs {
    /// The figure's printed width, with its unit: 3.5in, 8.9cm, 89mm or 252pt (1 to 60 in)
    /// [default: 3.5in, a column of a two-column paper, for one map; 7in, a page, for the
    /// two-panel plots of continue and sweep and for demo's figure3]
    #[arg(long, value_name = "LENGTH")]
    pub width: Option<String>,
    /// The text's size in points at that width, 7 to 72 [default: 8]
    #[arg(long, value_name = "PT")]
    pub font_pt: Option<f64>,
    /// How an SVG figure carries its text
    #[arg(long, value_enum, default_value = "text")]
    pub svg_text: SvgTextArg,
}

impl PrintArgs {
    /// The print asked for, `default`'s width and text where not given; checked before any
    /// work.
    pub fn print(&self, default: Print) -> Result<Print> {
        let svg_text = match self.svg_text {
            SvgTextArg::Text => SvgText::Text,
            SvgTextArg::Paths => SvgText::Paths,
        };
        Print::from_flags(self.width.as_deref(), self.font_pt, svg_text, default)
    }
}
