//! A map of a world on a grid: its raster (one pixel per grid point: pixel-centre masks of
//! the workspace and obstacles, the free space coloured by the caller), and a vector overlay
//! in the map's pixel coordinates: the obstacles' and workspace's outlines, exact where the
//! plane cuts them, trajectories and markers. Text is measured in the embedded DejaVu Sans,
//! the one font every figure uses.

use ab_glyph::{Font, FontRef, ScaleFont};
use image::{Rgb, RgbImage};
use nalgebra::{DMatrix, DVector, Matrix2, Vector2};
use rayon::prelude::*;

use super::colormap::{BACKGROUND, EDGE, OBSTACLE};
use super::print::Print;
use super::svg::Svg;
use navfield_engine::Grid;
use navfield_math::field::{Scene, beta_i, beta0};
use navfield_math::geometry::Ellipsoid;
use navfield_math::world::World;

/// DejaVu Sans, embedded in the binary.
pub fn font() -> FontRef<'static> {
    FontRef::try_from_slice(dejavu::sans::regular()).expect("DejaVu Sans parses")
}

/// The margins of a map's panel, in font sizes, with its legend beside the map (the axes and
/// a legend column: 14 to 18 measured on the basin and field panels) and below it (the
/// vertical axis's labels and the padding). A canvas draws its markers and lines for the
/// text size these give at its print (`label_size`); the panel then lays its text out
/// exactly (`axes::panel`), so the estimate sets only the markers' size against the text.
const MARGIN_SIZES_BESIDE: f64 = 16.0;
const MARGIN_SIZES_BELOW: f64 = 5.0;

/// The text size on a map `width` pixels wide so that the figure prints its text at
/// `print.font_pt` at `print.width_pt` (`font_pt / width_pt` of the figure's width), with
/// the legend where `axes::panel` will put it: beside the map where that leaves it
/// `print::MAP_SHARE_BESIDE` of the width, else below.
pub fn label_size(width: u32, print: &Print) -> f32 {
    let ratio = print.font_pt / print.width_pt;
    let room = if legend_below(print) {
        1.0 - MARGIN_SIZES_BELOW * ratio
    } else {
        1.0 - MARGIN_SIZES_BESIDE * ratio
    };
    (f64::from(width.max(1)) * ratio / room.max(0.25)) as f32
}

/// Whether a map's legend is expected below it at `print`: where a legend beside it would
/// leave the map under `print::MAP_SHARE_BESIDE` of the width (a column at 8 pt). Legends are
/// made compact there (a short colour bar); `axes::panel` measures and decides.
pub fn legend_below(print: &Print) -> bool {
    1.0 - MARGIN_SIZES_BESIDE * print.font_pt / print.width_pt < super::print::MAP_SHARE_BESIDE
}

/// The width of `s` in the embedded font at font size `size` (the em, as SVG's `font-size`
/// means it), in pixels: the glyphs' advances with kerning, as a text layout places them.
pub fn text_width(size: f32, s: &str) -> f32 {
    let font = font();
    let scaled = font.as_scaled(size * font.height_unscaled() / font.units_per_em().unwrap_or(2048.0));
    let mut width = 0.0;
    let mut previous = None;
    for c in s.chars() {
        let id = scaled.glyph_id(c);
        if let Some(p) = previous {
            width += scaled.kern(p, id);
        }
        width += scaled.h_advance(id);
        previous = Some(id);
    }
    width
}

/// `s` broken at spaces into lines no wider than `max_width` at font size `size` (a word
/// wider than that stays whole on its line).
pub fn wrap(size: f32, s: &str, max_width: f64) -> Vec<String> {
    let mut lines: Vec<String> = Vec::new();
    for word in s.split(' ') {
        match lines.last_mut() {
            Some(last) if f64::from(text_width(size, &format!("{last} {word}"))) <= max_width => {
                last.push(' ');
                last.push_str(word);
            }
            _ => lines.push(word.to_string()),
        }
    }
    lines
}

/// What lies under each pixel centre.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Region {
    /// Outside the workspace (or on its boundary): left as background.
    Outside,
    /// Inside (or on) the obstacle of this index, the first that holds it: filled in the
    /// obstacle colour.
    Obstacle(u16),
    /// In free space: painted in the colour the caller gives.
    Free,
}

/// Where the picture's plane cuts an ellipsoid: `(p - centre)^T shape (p - centre) = 1` in
/// the plane's (u, v) coordinates.
#[derive(Clone, Copy, Debug)]
pub struct PlaneEllipse {
    /// The ellipse's centre, in the plane's (u, v) coordinates.
    pub centre: Vector2<f64>,
    /// The symmetric positive definite matrix of its quadratic form: its eigenvalues are
    /// the inverse squares of the semi-axes.
    pub shape: Matrix2<f64>,
}

/// The cut of `e` by the plane of `grid`, or `None` when the plane misses it. In 2-D the
/// plane is the world's, and the cut is the ellipse itself.
pub fn plane_section(e: &Ellipsoid, grid: &Grid, dim: usize) -> Option<PlaneEllipse> {
    let (a, b) = grid.axes;
    let mut origin = DVector::zeros(dim);
    for k in 0..dim {
        origin[k] = grid.origin[k];
    }
    // x = origin + u e_a + v e_b, with origin's a and b coordinates 0: Q(p) = p^T N p + 2 p.m + c.
    origin[a] = 0.0;
    origin[b] = 0.0;
    let d = &origin - &e.center;
    let md: DVector<f64> = &e.shape * &d;
    let n = Matrix2::new(e.shape[(a, a)], e.shape[(a, b)], e.shape[(b, a)], e.shape[(b, b)]);
    let m = Vector2::new(md[a], md[b]);
    let c = d.dot(&md);
    let centre = -n.try_inverse()? * m;
    let level = 1.0 - (c + centre.dot(&m));
    (level > 0.0 && level.is_finite()).then(|| PlaneEllipse { centre, shape: n / level })
}

/// The region `x` lies in.
fn region_at<const N: usize>(x: &[f64; N], scene: &Scene) -> Region {
    if beta0(x, scene) <= 0.0 {
        Region::Outside
    } else if let Some(o) = scene.obstacles.iter().position(|o| beta_i(x, o) <= 0.0) {
        Region::Obstacle(o as u16)
    } else {
        Region::Free
    }
}

/// A map being drawn: its raster, what lies under each pixel centre, and the vector overlay
/// drawn over the raster (`axes::panel` frames it into a figure).
pub struct Canvas {
    /// The map's raster, `grid.width x grid.height`.
    pub img: RgbImage,
    /// The pixels: one raster pixel per grid point, and the box that places world points on
    /// the map (`to_px`).
    pub grid: Grid,
    /// What lies under each pixel centre, row-major, as the flow's own f64 barriers decide
    /// it.
    pub regions: Vec<Region>,
    /// What is drawn over the raster, in its pixel coordinates.
    pub overlay: Svg,
    /// The workspace's and obstacles' cuts by the plane.
    sections: Vec<PlaneEllipse>,
    /// The text size its markers and lines are drawn for (`label_size`).
    text: f32,
    /// Whether its legend is expected below it (`legend_below`).
    below: bool,
    /// The printed width in font sizes.
    width_sizes: f64,
}

impl Canvas {
    /// A `grid.width x grid.height` map of `world` to print at `print`, white until painted.
    pub fn new(world: &World, grid: &Grid, print: &Print) -> Canvas {
        // The flow's own f64 barriers decide, in parallel: an 8192^2 map has 67 million
        // pixel centres.
        let scene = Scene::from_world(world);
        let regions = (0..grid.len())
            .into_par_iter()
            .map(|i| {
                let p = grid.pixel_centre(i);
                match world.dim {
                    2 => region_at(&[p[0], p[1]], &scene),
                    _ => region_at(&p, &scene),
                }
            })
            .collect();
        let workspace = Ellipsoid::new(
            world.center0.clone(),
            DMatrix::identity(world.dim, world.dim) / (world.radius0 * world.radius0),
        );
        let sections = std::iter::once(workspace)
            .chain(world.obstacles.iter().map(|o| o.ellipsoid()))
            .filter_map(|e| plane_section(&e, grid, world.dim))
            .collect();
        let img = RgbImage::from_pixel(grid.width, grid.height, BACKGROUND);
        Canvas {
            img,
            grid: *grid,
            regions,
            overlay: Svg::new(),
            sections,
            text: label_size(grid.width, print),
            below: legend_below(print),
            width_sizes: print.width_pt / print.font_pt,
        }
    }

    /// The map's width in pixels, the grid's.
    pub fn width(&self) -> u32 {
        self.grid.width
    }

    /// The map's height in pixels, the grid's.
    pub fn height(&self) -> u32 {
        self.grid.height
    }

    /// A length in pixels that scales with the text: the width of a line (0.64 pt at 8 pt).
    pub fn unit(&self) -> f32 {
        self.text / 12.5
    }

    /// Pixel coordinates (continuous, 0 at the left/top edge) of a world point. In f64: on a
    /// narrow box, points far from the view lie ~1e9 pixels or more away, and the clipping
    /// of a line toward them must still land on the right pixel.
    pub fn to_px(&self, x: &[f64; 3]) -> (f64, f64) {
        self.plane_to_px(x[self.grid.axes.0], x[self.grid.axes.1])
    }

    fn plane_to_px(&self, u: f64, v: f64) -> (f64, f64) {
        let g = &self.grid;
        let px = (u - g.u_range.0) / (g.u_range.1 - g.u_range.0) * f64::from(g.width);
        let py = (g.v_range.1 - v) / (g.v_range.1 - g.v_range.0) * f64::from(g.height);
        (px, py)
    }

    /// Paints every free pixel with `colour(i)`, obstacles filled, outside white, and outlines
    /// the obstacles and the workspace.
    pub fn paint(&mut self, colour: impl Fn(usize) -> Rgb<u8>) {
        let w = self.grid.width as usize;
        for i in 0..self.grid.len() {
            let c = match self.regions[i] {
                Region::Outside => BACKGROUND,
                Region::Obstacle(_) => OBSTACLE,
                Region::Free => colour(i),
            };
            self.img.put_pixel((i % w) as u32, (i / w) as u32, c);
        }
        let width = f64::from(self.unit());
        let runs: Vec<Vec<(f64, f64)>> =
            self.sections.clone().iter().flat_map(|s| self.section_outline(s, width)).collect();
        self.overlay.polylines(&runs, width, EDGE);
    }

    /// The visible part of a plane section's outline as runs of points, each chord within
    /// 0.05 px of the curve: the parameter interval is halved only where the arc may reach
    /// the view, so a box of 1e-12 around a point of the outline costs a few dozen levels,
    /// not 1e13 chords.
    fn section_outline(&self, s: &PlaneEllipse, margin: f64) -> Vec<Vec<(f64, f64)>> {
        let eig = s.shape.symmetric_eigen();
        let (l0, l1) = (eig.eigenvalues[0], eig.eigenvalues[1]);
        if !(l0 > 0.0 && l1 > 0.0) {
            return Vec::new();
        }
        let (r0, r1) = (1.0 / l0.sqrt(), 1.0 / l1.sqrt());
        let (e0, e1) = (eig.eigenvectors.column(0).into_owned(), eig.eigenvectors.column(1).into_owned());
        let at = |t: f64| {
            let p = s.centre + e0 * (r0 * t.cos()) + e1 * (r1 * t.sin());
            self.plane_to_px(p[0], p[1])
        };
        let g = &self.grid;
        let px_per_unit = (f64::from(g.width) / (g.u_range.1 - g.u_range.0))
            .max(f64::from(g.height) / (g.v_range.1 - g.v_range.0));
        let radius_px = r0.max(r1) * px_per_unit;
        let (lo, hi) = ((-margin, -margin), (f64::from(g.width) + margin, f64::from(g.height) + margin));
        let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut open = false;
        // Depth-first over the intervals, in order of t, so that chords that meet join a run.
        let pieces = 64;
        let mut stack: Vec<(f64, f64, u32)> = (0..pieces)
            .rev()
            .map(|k| {
                let step = std::f64::consts::TAU / f64::from(pieces);
                (f64::from(k) * step, f64::from(k + 1) * step, 0)
            })
            .collect();
        while let Some((t0, t1, depth)) = stack.pop() {
            let (a, b) = (at(t0), at(t1));
            // The arc lies within its sagitta bound of the chord.
            let sag = radius_px * (t1 - t0).powi(2) / 8.0;
            let near = a.0.min(b.0) - sag <= hi.0
                && a.0.max(b.0) + sag >= lo.0
                && a.1.min(b.1) - sag <= hi.1
                && a.1.max(b.1) + sag >= lo.1;
            if !near {
                open = false;
                continue;
            }
            if sag > 0.05 && depth < 80 {
                let mid = 0.5 * (t0 + t1);
                stack.push((mid, t1, depth + 1));
                stack.push((t0, mid, depth + 1));
                continue;
            }
            match clip_segment(a, b, lo, hi) {
                Some((p, q)) => {
                    if !(open && p == a) {
                        runs.push(vec![p]);
                    }
                    runs.last_mut().expect("a run was opened").push(q);
                    open = q == b;
                }
                None => open = false,
            }
        }
        runs
    }

    /// Whether a marker reaching `reach` pixels from its centre `at` touches the map. Markers
    /// wholly off it are skipped, so the drawing only ever sees coordinates within a marker's
    /// size of the map.
    fn touches_map(&self, at: (f64, f64), reach: f64) -> bool {
        let (w, h) = (f64::from(self.grid.width), f64::from(self.grid.height));
        at.0 + reach >= 0.0 && at.0 - reach <= w && at.1 + reach >= 0.0 && at.1 - reach <= h
    }

    /// `marker` at pixel coordinates `at`, sized to the picture.
    pub fn marker(&mut self, marker: Marker, at: (f64, f64)) {
        let u = f64::from(self.unit());
        if self.touches_map(at, 6.0 * u) {
            marker.draw(&mut self.overlay, at, u);
        }
    }

    /// A path through pixel coordinates, `width` wide, clipped to the map first: a segment
    /// toward a point far off the map is drawn as its visible part.
    pub fn path(&mut self, points: &[(f64, f64)], width: f64, colour: Rgb<u8>) {
        let margin = width + 1.0;
        let (w, h) = (f64::from(self.grid.width), f64::from(self.grid.height));
        let mut runs: Vec<Vec<(f64, f64)>> = Vec::new();
        let mut open = false;
        for seg in points.windows(2) {
            match clip_segment(seg[0], seg[1], (-margin, -margin), (w + margin, h + margin)) {
                Some((p, q)) => {
                    if !(open && p == seg[0]) {
                        runs.push(vec![p]);
                    }
                    runs.last_mut().expect("a run was opened").push(q);
                    open = q == seg[1];
                }
                None => open = false,
            }
        }
        self.overlay.polylines(&runs, width, colour);
    }

    /// The text size its markers are drawn for, for the legend beside it.
    pub fn font_size(&self) -> f32 {
        self.text
    }

    /// The printed width in font sizes.
    pub fn width_sizes(&self) -> f64 {
        self.width_sizes
    }

    /// Whether its legend is expected below the map (`legend_below`), to be laid out
    /// compactly.
    pub fn legend_below(&self) -> bool {
        self.below
    }
}

/// The markers drawn on maps and explained in legends.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Marker {
    /// The target, in the picture's plane: a white disc.
    Target,
    /// The target's projection onto the plane: a white disc with a black centre.
    TargetProjection,
    /// A stable spurious equilibrium: a red square, as in the paper, and nothing else.
    Minimum,
    /// A trajectory's end where it stalled, at a spurious minimum or elsewhere: a white star.
    Stalled,
    /// A trajectory's start: a small black dot.
    Start,
    /// A trajectory's end at the target: a small white disc.
    Reached,
    /// A trajectory's end in a collision: a black cross.
    Collision,
    /// A trajectory's end on the workspace boundary or at the step limit: a grey square.
    Stopped,
    /// A saddle: a white triangle.
    Saddle,
    /// An unstable equilibrium (a source): a white diamond.
    Source,
    /// A degenerate equilibrium (an eigenvalue with zero real part): a grey diamond.
    Degenerate,
}

impl Marker {
    /// Draws the marker centred at `at`, `u` pixels to the picture's unit length.
    pub fn draw(self, svg: &mut Svg, at: (f64, f64), u: f64) {
        let (x, y) = at;
        let white = Rgb([255, 255, 255]);
        let outline = Some((EDGE, u));
        match self {
            Marker::Target => svg.circle(at, 4.0 * u, white, outline),
            Marker::TargetProjection => {
                svg.circle(at, 4.0 * u, white, outline);
                svg.circle(at, 1.4 * u, EDGE, None);
            }
            Marker::Minimum => {
                svg.rect(x - 3.5 * u, y - 3.5 * u, 7.0 * u, 7.0 * u, Some(super::colormap::MINIMUM), outline)
            }
            Marker::Start => svg.circle(at, 2.0 * u, EDGE, None),
            Marker::Reached => svg.circle(at, 2.8 * u, white, outline),
            Marker::Stalled => {
                let points: Vec<(f64, f64)> = (0..10)
                    .map(|k| {
                        let r = if k % 2 == 0 { 5.0 * u } else { 2.0 * u };
                        let a = std::f64::consts::PI * (f64::from(k) / 5.0 - 0.5);
                        (x + r * a.cos(), y + r * a.sin())
                    })
                    .collect();
                svg.polygon(&points, white, outline)
            }
            Marker::Collision => {
                let d = 3.5 * u;
                svg.polylines(
                    &[vec![(x - d, y - d), (x + d, y + d)], vec![(x - d, y + d), (x + d, y - d)]],
                    1.8 * u,
                    EDGE,
                )
            }
            Marker::Stopped => {
                svg.rect(x - 3.0 * u, y - 3.0 * u, 6.0 * u, 6.0 * u, Some(Rgb([150, 150, 150])), outline)
            }
            Marker::Saddle => {
                let r = 4.5 * u;
                svg.polygon(
                    &[(x, y - r), (x + 0.87 * r, y + 0.5 * r), (x - 0.87 * r, y + 0.5 * r)],
                    white,
                    outline,
                )
            }
            Marker::Source | Marker::Degenerate => {
                let r = 4.5 * u;
                let fill = if self == Marker::Source { white } else { Rgb([150, 150, 150]) };
                svg.polygon(&[(x, y - r), (x + r, y), (x, y + r), (x - r, y)], fill, outline)
            }
        }
    }
}

/// The part of the segment `a`-`b` inside the box `lo`..`hi` (Liang–Barsky), or `None` when
/// it misses the box or an end is not finite.
pub fn clip_segment(
    a: (f64, f64),
    b: (f64, f64),
    lo: (f64, f64),
    hi: (f64, f64),
) -> Option<((f64, f64), (f64, f64))> {
    if ![a.0, a.1, b.0, b.1].iter().all(|v| v.is_finite()) {
        return None;
    }
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let (mut t0, mut t1) = (0.0f64, 1.0f64);
    for (p, q) in [(-dx, a.0 - lo.0), (dx, hi.0 - a.0), (-dy, a.1 - lo.1), (dy, hi.1 - a.1)] {
        if p == 0.0 {
            if q < 0.0 {
                return None;
            }
        } else {
            let r = q / p;
            if p < 0.0 {
                t0 = t0.max(r);
            } else {
                t1 = t1.min(r);
            }
        }
    }
    if t0 > t1 {
        return None;
    }
    // An end inside the box stays exactly where it was.
    let start = if t0 == 0.0 { a } else { (a.0 + t0 * dx, a.1 + t0 * dy) };
    let end = if t1 == 1.0 { b } else { (a.0 + t1 * dx, a.1 + t1 * dy) };
    Some((start, end))
}
