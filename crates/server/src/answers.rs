//! What each endpoint computes: the command line's analyses on the request's world and
//! parameters, answered as the command's own outputs (its JSON, its `.npy` bytes, its
//! figure), so that a script gets the numbers `navfield` would write.

use base64::Engine as _;
use navfield_analysis::attractors::{
    basin_seed_map, check_seed_res, clusters_record, match_clusters, seed_clusters,
};
use navfield_analysis::basin::BasinMap;
use navfield_analysis::continuation::{continue_in_k, parse_k_range};
use navfield_analysis::equilibria::{SearchOptions, find_equilibria};
use navfield_analysis::refinement::RefineParams;
use navfield_analysis::stops::StopPoints;
use navfield_engine::{Agent, Backend, Batch};
use navfield_files::maps::{check_array_name, encode_array, grid_record, picture_summary};
use navfield_files::provenance::{Provenance, run_record, world_record};
use navfield_files::render::basin::{basin_picture_in, paint_basins, steps_range};
use navfield_files::render::canvas::Canvas;
use navfield_files::render::colormap::{
    BACKGROUND, FIELD_RANGE_KEY, LISTED_ATTRACTORS, MINIMUM, OBSTACLE, attractor_colour, failure_colour,
    target_ramp,
};
use navfield_files::render::field::{Overlays, colour_range, field_picture_in, paint_field, paint_potential};
use navfield_files::render::formats::{Format, figure_bytes};
use navfield_files::render::picture_title;
use navfield_files::render::print::{Print, SvgText};
use navfield_files::{Error, Result};
use navfield_math::flow::Outcome;
use navfield_math::{Scene, World};
use serde_json::{Value, json};

use crate::jobs::{Answer, Job};
use crate::request::{MAX_CONTINUE_RES, MAX_K, MAX_KS, MAX_RES, MAX_SEED_GRID, MAX_STARTS, Request};

/// The keys `/api/basin` reads beyond the common ones.
pub const BASIN_KEYS: &[&str] = &[
    "res",
    "refine",
    "refine_spacing",
    "refine_margin",
    "stop_at_equilibria",
    "entropy_box",
    "raster",
    "array",
    "format",
    "width",
    "font_pt",
    "svg_text",
];
/// The keys `/api/field` reads beyond the common ones.
pub const FIELD_KEYS: &[&str] =
    &["res", "potential", "equilibria", "raster", "format", "width", "font_pt", "svg_text"];
/// The keys `/api/equilibria` reads beyond the common ones.
pub const EQUILIBRIA_KEYS: &[&str] = &["grid", "basin_res", "res", "format", "width", "font_pt", "svg_text"];
/// The keys `/api/trajectory` reads beyond the common ones.
pub const TRAJECTORY_KEYS: &[&str] = &["start", "starts", "every"];
/// The keys `/api/continue` reads beyond the common ones.
pub const CONTINUE_KEYS: &[&str] = &["ks", "res", "figure", "format", "width", "font_pt", "svg_text"];
/// `/api/check` reads only the world.
pub const CHECK_KEYS: &[&str] = &[];

/// The default side of a map or picture.
const DEFAULT_RES: u32 = 256;

/// What an answer is made of: the command's JSON, or a figure, or an array.
enum Shape {
    Json,
    Figure(Format, Print),
    Array(String),
}

/// The shape a request asks for: `format` (a figure) or `array` (a map's `.npy`), not both.
fn shape(req: &Request, default_print: Print, arrays: bool) -> Result<Shape> {
    let format = req.string("format")?;
    let array = if arrays { req.string("array")? } else { None };
    match (format, array) {
        (Some(_), Some(_)) => Err(Error::input("format and array: ask for a figure or an array, not both")),
        (Some(f), None) => {
            let format = Format::named(&f)?;
            let svg_text = match req.string("svg_text")?.as_deref() {
                None | Some("text") => SvgText::Text,
                Some("paths") => SvgText::Paths,
                Some(other) => {
                    return Err(Error::input(format!(
                        "svg_text '{}': expected text or paths",
                        navfield_math::text::printable(other)
                    )));
                }
            };
            let print = Print::from_flags(
                req.string("width")?.as_deref(),
                req.number("font_pt")?,
                svg_text,
                default_print,
            )?;
            Ok(Shape::Figure(format, print))
        }
        (None, Some(a)) => {
            check_array_name(&a)?;
            Ok(Shape::Array(a))
        }
        (None, None) => {
            for key in ["width", "font_pt", "svg_text"] {
                if req.raw(key).is_some() {
                    return Err(Error::input(format!("{key}: sets a figure's print, and needs format")));
                }
            }
            Ok(Shape::Json)
        }
    }
}

/// A figure's answer, named for download.
fn figure_answer(format: Format, stem: &str, bytes: Vec<u8>) -> Answer {
    let ext = match format {
        Format::Png => "png",
        Format::Svg => "svg",
        Format::Pdf => "pdf",
    };
    Answer::Bytes { media: format.media_type(), bytes, file: format!("{stem}.{ext}") }
}

/// A map's pixels as a PNG data URL: the raster alone, one pixel per grid point, painted
/// by `paint` as its figure paints it (the regions outside free space as figures show them).
fn raster_url(
    world: &World,
    grid: &navfield_engine::Grid,
    paint: impl FnOnce(&mut Canvas),
) -> Result<String> {
    let mut canvas = Canvas::new(world, grid, &Print::COLUMN);
    paint(&mut canvas);
    let mut png = Vec::new();
    navfield_files::output::encode_png(&mut png, &canvas.img, None, &Value::Null)
        .map_err(|e| Error::internal(format!("a PNG: {e}")))?;
    Ok(format!("data:image/png;base64,{}", base64::engine::general_purpose::STANDARD.encode(png)))
}

/// Provenance for an answer to `endpoint`: what it is, the world as sent.
fn record(output: &str, endpoint: &str, world: &World) -> Provenance {
    Provenance::new(output, None).with("request", endpoint).with("world", world_record(world, "the request"))
}

/// `/api/check`: the world as `navfield check` reads it, its canonical TOML, its obstacles
/// in the form the page edits, and the paper's condition per obstacle.
pub fn check(req: &Request) -> Result<Answer> {
    let world = req.world()?;
    let conditions: Vec<Value> = (0..world.obstacles.len())
        .map(|i| {
            let c = world.condition(i);
            json!({ "obstacle": i, "mu_min": c.mu_min, "mu_max": c.mu_max, "distance": c.distance,
                    "lhs": c.lhs, "rhs": c.rhs, "holds": c.holds })
        })
        .collect();
    Ok(Answer::Json(json!({
        "valid": true,
        "name": world.name(),
        "dim": world.dim,
        "toml": world.to_toml(),
        "world": crate::edit::edit_form(&world)?,
        "conditions": conditions,
    })))
}

/// `/api/basin`: `navfield basin`'s summary, arrays or picture.
pub fn basin(req: &Request, backend: &dyn Backend, job: &Job) -> Result<Answer> {
    let world = req.world()?;
    let (field, flow) = req.run(&world)?;
    let grid = req.grid(&world, DEFAULT_RES, MAX_RES)?;
    let refine = if req.flag("refine")?.unwrap_or(false) {
        let d = RefineParams::default();
        let p = RefineParams {
            spacing: req.whole("refine_spacing", 1, 256)?.unwrap_or(d.spacing),
            margin: req.whole("refine_margin", 0, 8)?.unwrap_or(d.margin),
            ..d
        };
        p.check().map_err(|e| Error::input(format!("refine: {e}")))?;
        Some(p)
    } else {
        for key in ["refine_spacing", "refine_margin"] {
            if req.raw(key).is_some() {
                return Err(Error::input(format!("{key}: needs refine")));
            }
        }
        None
    };
    let entropy_box =
        req.whole("entropy_box", 1, MAX_RES)?.unwrap_or(navfield_analysis::entropy::DEFAULT_BOX);
    let shape = shape(req, Print::COLUMN, true)?;
    let raster = req.flag("raster")?.unwrap_or(false);
    if raster && !matches!(shape, Shape::Json) {
        return Err(Error::input("raster: comes with the JSON summary, not with format or array"));
    }
    let stops =
        StopPoints::where_asked(&world, &field, &flow, req.flag("stop_at_equilibria")?, refine.is_some())?;
    job.total(grid.len());
    let mut map =
        BasinMap::exact_or_refined(&world, (field, flow, stops), grid, refine.as_ref(), backend, &|d| {
            job.done(d)
        })?;
    map.entropy_box = entropy_box;
    let steps = steps_range(&map);
    let summary = |output: &str| picture_summary(&map, record(output, "/api/basin", &world), steps);
    match shape {
        Shape::Array(name) => {
            let mut bytes = Vec::new();
            encode_array(&map, &name, &mut bytes).map_err(|e| Error::internal(format!("an array: {e}")))?;
            Ok(Answer::Bytes { media: "application/octet-stream", bytes, file: format!("basin.{name}.npy") })
        }
        Shape::Figure(format, print) => {
            let title = picture_title("basins", &map.field, Some(&map.flow), &world, &map.grid);
            let figure = basin_picture_in(&world, &map, &title, steps, &print)?;
            let bytes = figure_bytes(format, &figure, &print, &summary("basin picture")?)?;
            Ok(figure_answer(format, "basin", bytes))
        }
        Shape::Json => {
            let mut s = summary("basin summary")?;
            if raster {
                s["raster"] = raster_url(&world, &map.grid, |c| paint_basins(c, &map, steps))?.into();
            }
            Ok(Answer::Json(s))
        }
    }
}

/// `/api/field`: `navfield field`'s record or picture, with the raster the picture paints.
pub fn field(req: &Request, backend: &dyn Backend, job: &Job) -> Result<Answer> {
    let world = req.world()?;
    let (field, _) = req.run(&world)?;
    let potential = req.flag("potential")?.unwrap_or(false);
    if potential && let Some(why) = field.no_potential() {
        return Err(Error::input(format!("potential: {why}")));
    }
    let grid = req.grid(&world, DEFAULT_RES, MAX_RES)?;
    let shape = shape(req, Print::COLUMN, false)?;
    let raster = req.flag("raster")?.unwrap_or(false);
    if raster && !matches!(shape, Shape::Json) {
        return Err(Error::input("raster: comes with the JSON record, not with format"));
    }
    job.total(grid.len());
    let samples = backend.raster(&Scene::from_world(&world), &field, &grid)?;
    job.done(grid.len());
    let range = colour_range(&samples, potential);
    let output = if potential { "potential picture" } else { "field picture" };
    let mut rec = run_record(output, None, (&world, "the request"), &field, None, backend)
        .with("request", "/api/field")
        .with("grid", grid_record(&grid, world.dim));
    if !potential {
        rec = rec.with(FIELD_RANGE_KEY, vec![range.0, range.1]);
    }
    let set = if potential || req.flag("equilibria")?.unwrap_or(false) {
        Some(find_equilibria(&world, &field, &SearchOptions::for_dim(world.dim))?)
    } else {
        None
    };
    match shape {
        Shape::Figure(format, print) => {
            let what = if potential { "ln \u{3c6}\u{2096}" } else { "field" };
            let title = picture_title(what, &field, None, &world, &grid);
            let overlays = Overlays { paths: &[], equilibria: set.as_ref() };
            let picture =
                field_picture_in(&world, &grid, &samples, potential, overlays, (&title, &print), range)?;
            Ok(figure_answer(format, "field", figure_bytes(format, &picture, &print, &rec.value())?))
        }
        _ => {
            let mut v = rec.value();
            if raster {
                let url = raster_url(&world, &grid, |c| {
                    if potential { paint_potential(c, &samples) } else { paint_field(c, &samples, range) }
                })?;
                v["raster"] = url.into();
            }
            Ok(Answer::Json(v))
        }
    }
}

/// `/api/equilibria`: what `navfield equilibria --json` writes, or its `--plot`.
pub fn equilibria(req: &Request, backend: &dyn Backend, job: &Job) -> Result<Answer> {
    let world = req.world()?;
    let (field, flow) = req.run(&world)?;
    let mut options = SearchOptions::for_dim(world.dim);
    if let Some(g) = req.whole("grid", 1, MAX_SEED_GRID)? {
        options.grid = g as usize;
    }
    options.check(world.dim)?;
    let basin_res = req.whole("basin_res", 0, MAX_SEED_GRID)?.unwrap_or(64);
    if basin_res > 0 {
        check_seed_res(basin_res)?;
    }
    let shape = shape(req, Print::COLUMN, false)?;
    let plot_grid = match shape {
        Shape::Figure(..) => Some(req.grid(&world, DEFAULT_RES, MAX_RES)?),
        _ => {
            if req.raw("res").is_some() {
                return Err(Error::input("res: the picture's resolution, and needs format"));
            }
            None
        }
    };
    job.total(2);
    let clusters = if basin_res > 0 {
        seed_clusters(&basin_seed_map(&world, &field, flow, basin_res, backend)?)
    } else {
        Vec::new()
    };
    job.done(1);
    options.extra_seeds = clusters.iter().map(|c| c.position).collect();
    let set = find_equilibria(&world, &field, &options)?;
    job.done(2);
    let matches = match_clusters(&world, &set, &flow, &clusters);
    let rec = run_record("equilibria", None, (&world, "the request"), &field, Some(&flow), backend)
        .with("request", "/api/equilibria")
        .with("grid", options.grid)
        .with("basin_res", basin_res)
        .extend(set.to_json());
    match (shape, plot_grid) {
        (Shape::Figure(format, print), Some(grid)) => {
            let samples = backend.raster(&Scene::from_world(&world), &field, &grid)?;
            let title = picture_title("field and its equilibria", &field, None, &world, &grid);
            let overlays = Overlays { paths: &[], equilibria: Some(&set) };
            let range = colour_range(&samples, false);
            let picture =
                field_picture_in(&world, &grid, &samples, false, overlays, (&title, &print), range)?;
            let rec =
                rec.with("grid", grid_record(&grid, world.dim)).with(FIELD_RANGE_KEY, vec![range.0, range.1]);
            Ok(figure_answer(format, "equilibria", figure_bytes(format, &picture, &print, &rec.value())?))
        }
        _ => Ok(Answer::Json(
            rec.with("basin_clusters", clusters_record(&clusters, &matches, world.dim)).value(),
        )),
    }
}

/// `/api/trajectory`: where the flow from each start ends, and its path.
pub fn trajectory(req: &Request, backend: &dyn Backend, job: &Job) -> Result<Answer> {
    let world = req.world()?;
    let dim = world.dim;
    let (field, flow) = req.run(&world)?;
    let starts: Vec<Vec<f64>> = match (req.raw("start"), req.raw("starts")) {
        (Some(_), Some(_)) => return Err(Error::input("start and starts: give one of them")),
        (Some(p), None) => vec![req.point(p, "start", dim)?],
        (None, Some(Value::Array(list))) if !list.is_empty() && list.len() <= MAX_STARTS => {
            list.iter().map(|p| req.point(p, "starts", dim)).collect::<Result<_>>()?
        }
        (None, Some(_)) => {
            return Err(Error::input(format!("starts: expected a list of 1 to {MAX_STARTS} points")));
        }
        (None, None) => match world.run_defaults().start {
            Some(s) => vec![s],
            None => return Err(Error::input("no starts: give start [x, y] or starts [[x, y], ...]")),
        },
    };
    let every = req.whole("every", 1, 1_000_000)?.unwrap_or(5);
    let agents = starts
        .iter()
        .map(|s| {
            let mut p = [0.0; 3];
            p[..dim].copy_from_slice(s);
            Agent { scene: 0, job: 0, start: p }
        })
        .collect();
    let batch =
        Batch::new(vec![Scene::from_world(&world)], vec![navfield_engine::Job { field, flow }], agents)?;
    job.total(starts.len());
    let traced = backend.trace(&batch, every)?;
    job.done(starts.len());
    let results: Vec<Value> = traced
        .iter()
        .map(|(_, r)| {
            json!({ "outcome": r.outcome.name(), "steps": r.steps, "obstacle": r.obstacle,
                    "position": &r.position[..dim] })
        })
        .collect();
    let paths: Vec<Vec<&[f64]>> =
        traced.iter().map(|(path, _)| path.iter().map(|(_, x)| &x[..dim]).collect()).collect();
    let rec = run_record("trajectories", None, (&world, "the request"), &field, Some(&flow), backend)
        .with("request", "/api/trajectory")
        .with("every", every)
        .with("results", results)
        .with("paths", serde_json::to_value(paths).map_err(|e| Error::internal(e.to_string()))?);
    Ok(Answer::Json(rec.value()))
}

/// `/api/continue`: what `navfield continue --json` writes, with its `--plot` as SVG text on
/// request, or the plot alone.
pub fn continuation(req: &Request, backend: &dyn Backend, job: &Job) -> Result<Answer> {
    let world = req.world()?;
    let ks: Vec<f64> = match req.raw("ks") {
        None => return Err(Error::input("ks: missing (\"A..B:STEP\" as --k takes it, or a list of values)")),
        Some(Value::String(s)) => parse_k_range(s).map_err(|e| Error::input(format!("ks: {e}")))?,
        Some(v) => serde_json::from_value(v.clone())
            .map_err(|_| Error::input("ks: expected \"A..B:STEP\" or a list of numbers"))?,
    };
    if ks.len() > MAX_KS {
        return Err(Error::input(format!(
            "ks: {} values of k; the explorer scans at most {MAX_KS}",
            ks.len()
        )));
    }
    if req.raw("k").is_some() {
        return Err(Error::input("k: a continuation scans the values ks; it takes no k"));
    }
    if let Some(k) = ks.iter().find(|k| **k > MAX_K) {
        return Err(Error::input(format!(
            "ks: k = {}: the explorer takes k up to {MAX_K} (navfield continue takes any)",
            navfield_math::numbers::fmt(*k)
        )));
    }
    // The run's k is the scan's first, as `continue` resolves it.
    let (field, flow) = req.run_with_k(&world, ks.first().copied())?;
    let res = req.whole("res", 1, MAX_CONTINUE_RES)?;
    let figure = match req.string("figure")?.as_deref() {
        None => false,
        Some("svg") => true,
        Some(other) => {
            return Err(Error::input(format!(
                "figure '{}': the one figure format in JSON is svg",
                navfield_math::text::printable(other)
            )));
        }
    };
    let shape = shape(req, Print::PAGE, false)?;
    if figure && !matches!(shape, Shape::Json) {
        return Err(Error::input("figure: comes with the JSON, not with format"));
    }
    job.total(ks.len());
    let c = continue_in_k(&world, &field, &ks, res.map(|r| (r, flow, backend)), &|i| job.done(i))?;
    let rec = run_record("continuation", None, (&world, "the request"), &field, res.map(|_| &flow), backend)
        .with("request", "/api/continue")
        .with("res", res)
        .extend(c.to_json());
    let mut target = [0.0; 3];
    target[..world.dim].copy_from_slice(world.target.as_slice());
    let title = format!(
        "{}: {} field, outer barrier {}",
        navfield_math::text::printable(world.name()),
        field.kind.name(),
        if field.outer_barrier { "on" } else { "off" }
    );
    match shape {
        Shape::Figure(format, print) => {
            let picture = navfield_files::render::continuation::figure(&c, target, &title, &print);
            let rec = rec.with("output", "continuation plot");
            Ok(figure_answer(format, "continuation", figure_bytes(format, &picture, &print, &rec.value())?))
        }
        _ => {
            let mut v = rec.value();
            if figure {
                // The diagram alone prints at a column, as `continue --plot` is shown in the
                // guide; with the basin fractions beside it, at a page.
                let print = if res.is_some() { Print::PAGE } else { Print::COLUMN };
                let picture = navfield_files::render::continuation::figure(&c, target, &title, &print);
                v["svg"] = picture.svg_printed(&print).into();
            }
            Ok(Answer::Json(v))
        }
    }
}

/// `/api/start`: the starting world, the backend, the caps and the figures' palette.
pub fn start(toml: &str, source: &str, backend: &str) -> Value {
    let rgb = |c: image::Rgb<u8>| json!([c.0[0], c.0[1], c.0[2]]);
    let outcomes: serde_json::Map<String, Value> = Outcome::ALL
        .iter()
        .filter(|o| !matches!(o, Outcome::Converged))
        .map(|o| (o.name().to_string(), rgb(failure_colour(*o))))
        .collect();
    json!({
        "toml": toml,
        "source": source,
        "backend": backend,
        "limits": crate::request::limits(),
        "palette": {
            "target_ramp": (0..256).map(|i| rgb(target_ramp(f64::from(i) / 255.0))).collect::<Vec<_>>(),
            "attractors": (1..=LISTED_ATTRACTORS as u32).map(|i| rgb(attractor_colour(i))).collect::<Vec<_>>(),
            "other_attractors": rgb(attractor_colour(LISTED_ATTRACTORS as u32 + 1)),
            "outcomes": outcomes,
            "obstacle": rgb(OBSTACLE),
            "outside": rgb(BACKGROUND),
            "minimum": rgb(MINIMUM),
        },
    })
}
