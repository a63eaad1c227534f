//! Colours chosen for colour-blind readers: viridis for magnitudes, the Okabe–Ito palette
//! for basins, muted greys for failures; and the colour scales two figures share
//! (`ScaleChoice`: another figure's recorded range, or ends given by hand).

use std::path::{Path, PathBuf};

use image::Rgb;

use crate::error::{Error, Result};
use navfield_math::flow::Outcome;
use navfield_math::numbers::fmt;

/// White: the figures' background, and the pixels outside the workspace.
pub const BACKGROUND: Rgb<u8> = Rgb([255, 255, 255]);
/// A dark slate for the obstacles' interiors, apart from every basin and failure colour.
pub const OBSTACLE: Rgb<u8> = Rgb([52, 56, 66]);
/// Black: outlines, text, ticks and frames.
pub const EDGE: Rgb<u8> = Rgb([0, 0, 0]);
/// The red of the paper's markers of spurious minima (`Marker::Minimum`).
pub const MINIMUM: Rgb<u8> = Rgb([214, 0, 0]);

/// The target's basin: Okabe–Ito blue.
pub const TARGET_BASIN: Rgb<u8> = Rgb([0, 114, 178]);

/// Spurious attractors' basins, in turn, one hue each for as many as a legend lists:
/// Okabe–Ito orange, vermillion, bluish green and yellow, then a dark brown, a pale yellow,
/// and Paul Tol's green and olive. No blue, sky blue or purple: the target's basin is a
/// light-to-dark ramp of blue (`target_ramp`), and a spurious basin must not read as part of
/// it, for normal vision or deuteranopia or protanopia (Okabe–Ito's reddish purple does
/// under protanopia; the tests below measure each hue against the ramp).
const SPURIOUS: [Rgb<u8>; 8] = [
    Rgb([230, 159, 0]),
    Rgb([213, 94, 0]),
    Rgb([0, 158, 115]),
    Rgb([240, 228, 66]),
    Rgb([102, 51, 0]),
    Rgb([238, 221, 136]),
    Rgb([17, 119, 51]),
    Rgb([153, 153, 51]),
];

/// The spurious attractors that get a hue of their own, and a line of a legend (the first,
/// by basin size): every one after them shares `OTHER_MINIMA`.
pub const LISTED_ATTRACTORS: usize = SPURIOUS.len();

/// The basins of the spurious attractors after the listed ones: Paul Tol's mint.
const OTHER_MINIMA: Rgb<u8> = Rgb([68, 187, 153]);

/// The target basin's colour at shade `t` in [0, 1]: fast convergence light, slow dark.
pub fn target_ramp(t: f64) -> Rgb<u8> {
    darken(lighten(TARGET_BASIN, 0.6 * (1.0 - t)), 0.25 * t)
}

/// The hue of attractor `id` (0 = the target): no two of the target and the first
/// `LISTED_ATTRACTORS` share one.
pub fn attractor_colour(id: u32) -> Rgb<u8> {
    match id as usize {
        0 => TARGET_BASIN,
        i if i <= LISTED_ATTRACTORS => SPURIOUS[i - 1],
        _ => OTHER_MINIMA,
    }
}

/// Pixels that reach no attractor, by outcome.
pub fn failure_colour(o: Outcome) -> Rgb<u8> {
    match o {
        Outcome::Obstacle => Rgb([160, 138, 116]),
        Outcome::Boundary => Rgb([200, 200, 200]),
        Outcome::StepLimit => Rgb([118, 118, 118]),
        // Stalled in no attractor's basin: on a saddle's stable manifold, or at no equilibrium.
        Outcome::Stalled => Rgb([80, 80, 80]),
        _ => BACKGROUND,
    }
}

/// `c` lightened toward white by `t` in [0, 1].
pub fn lighten(c: Rgb<u8>, t: f64) -> Rgb<u8> {
    let t = t.clamp(0.0, 1.0);
    Rgb(c.0.map(|v| (f64::from(v) + (255.0 - f64::from(v)) * t).round() as u8))
}

/// `c` scaled toward black by `t` in [0, 1].
pub fn darken(c: Rgb<u8>, t: f64) -> Rgb<u8> {
    let t = t.clamp(0.0, 1.0);
    Rgb(c.0.map(|v| (f64::from(v) * (1.0 - t)).round() as u8))
}

/// Viridis at `t` in [0, 1].
pub fn viridis(t: f64) -> Rgb<u8> {
    let c = colorous::VIRIDIS.eval_continuous(t.clamp(0.0, 1.0));
    Rgb([c.r, c.g, c.b])
}

/// The `lo` and `hi` quantiles of the finite values, for a robust colour range.
pub fn quantile_range(values: &[f64], lo: f64, hi: f64) -> (f64, f64) {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    if v.is_empty() {
        return (0.0, 1.0);
    }
    v.sort_by(f64::total_cmp);
    let at = |q: f64| v[((v.len() - 1) as f64 * q).round() as usize];
    let (a, b) = (at(lo), at(hi));
    if b > a { (a, b) } else { (a, a + 1.0) }
}

/// Where a basin map's summary records the range of steps to the target its picture shades
/// over, `[lo, hi]` in steps; `--scale-from` reads it back.
pub const STEPS_RANGE_KEY: &str = "steps_range";

/// Where a field picture's record holds its colour range of log10 |g|, `[lo, hi]`.
pub const FIELD_RANGE_KEY: &str = "log10_g_range";

/// What a recorded range is, for the refusals: the key, the quantity, who writes it.
fn recorded_by(key: &str) -> &'static str {
    if key == STEPS_RANGE_KEY {
        "the steps range that basin --json (and demo's basin-*.json) records"
    } else {
        "the log10 |g| range that field --json records"
    }
}

/// Where a figure's colour range comes from: by default its own data, by the picture's rule;
/// else the range another figure recorded (`from`), or ends given by hand (`lo`, `hi`, each
/// alone or both), so that two figures share one scale.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ScaleChoice {
    /// A JSON file a previous run wrote, holding the range under the picture's key.
    pub from: Option<PathBuf>,
    /// The range's lower end.
    pub lo: Option<f64>,
    /// The range's upper end.
    pub hi: Option<f64>,
}

/// The flags' names, for the refusals: `--scale-from` and the two ends' flags.
#[derive(Clone, Copy, Debug)]
pub struct ScaleFlags {
    /// The flag that names the file: `--scale-from`.
    pub from: &'static str,
    /// The flag (or flags) that give the ends: `--vmin/--vmax` or `--steps-range`.
    pub ends: &'static str,
    /// The key the range is recorded under.
    pub key: &'static str,
    /// Whether the ends must be above 0 (a log scale of step counts).
    pub positive: bool,
}

impl ScaleChoice {
    /// The ends fixed before any work: those recorded in `from` or given by hand, checked
    /// (finite, increasing, above 0 where `flags.positive`); `None` for an end the picture's
    /// own rule decides.
    pub fn fixed(&self, flags: &ScaleFlags) -> Result<(Option<f64>, Option<f64>)> {
        if let Some(path) = &self.from {
            if self.lo.is_some() || self.hi.is_some() {
                return Err(Error::input(format!(
                    "{} and {}: give one or the other, the range of another figure or its ends",
                    flags.from, flags.ends
                )));
            }
            let (lo, hi) = recorded_range(path, flags.key)?;
            check_ends(&format!("{} {}", flags.from, path.display()), (Some(lo), Some(hi)), flags.positive)?;
            return Ok((Some(lo), Some(hi)));
        }
        check_ends(flags.ends, (self.lo, self.hi), flags.positive)?;
        Ok((self.lo, self.hi))
    }

    /// The range to draw over: the fixed ends, each missing one from `own` (the picture's
    /// rule, called only when an end is missing); refused where they do not make a range.
    pub fn range(&self, flags: &ScaleFlags, own: impl FnOnce() -> (f64, f64)) -> Result<(f64, f64)> {
        let (lo, hi) = self.fixed(flags)?;
        let (lo, hi) = match (lo, hi) {
            (Some(lo), Some(hi)) => (lo, hi),
            _ => {
                let (a, b) = own();
                (lo.unwrap_or(a), hi.unwrap_or(b))
            }
        };
        if lo < hi {
            Ok((lo, hi))
        } else {
            Err(Error::input(format!(
                "{} gives the range {} to {} with the picture's own other end: it needs its lower end below its upper",
                flags.ends,
                fmt(lo),
                fmt(hi)
            )))
        }
    }
}

/// Refuses ends that are not finite, not increasing, or (where `positive`) not above 0.
fn check_ends(what: &str, (lo, hi): (Option<f64>, Option<f64>), positive: bool) -> Result<()> {
    for v in [lo, hi].into_iter().flatten() {
        if !v.is_finite() || (positive && v <= 0.0) {
            let need = if positive { "finite numbers above 0" } else { "finite numbers" };
            return Err(Error::input(format!(
                "{what}: {} is not a colour range's end: ends are {need}",
                fmt(v)
            )));
        }
    }
    if let (Some(lo), Some(hi)) = (lo, hi)
        && lo >= hi
    {
        return Err(Error::input(format!(
            "{what}: {} to {} is not a colour range: its lower end must be below its upper",
            fmt(lo),
            fmt(hi)
        )));
    }
    Ok(())
}

/// `LO,HI`, for `flag`: two numbers, the ends of a range.
pub fn parse_ends(flag: &str, s: &str) -> Result<(f64, f64)> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    match parts.as_slice() {
        [a, b] => match (a.parse::<f64>(), b.parse::<f64>()) {
            (Ok(a), Ok(b)) => Ok((a, b)),
            _ => Err(Error::input(format!("{flag} {s}: expected LO,HI, two numbers"))),
        },
        _ => Err(Error::input(format!("{flag} {s}: expected LO,HI, two numbers"))),
    }
}

/// The range recorded under `key` in the JSON file at `path`: `[lo, hi]` as written, read
/// back to the same f64s.
pub fn recorded_range(path: &Path, key: &str) -> Result<(f64, f64)> {
    let text = crate::input::read_text(path)?;
    let value: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| Error::input(format!("{}: not JSON ({e})", path.display())))?;
    let range = value.get(key).and_then(|r| r.as_array()).and_then(|r| match r.as_slice() {
        [a, b] => Some((a.as_f64()?, b.as_f64()?)),
        _ => None,
    });
    range.ok_or_else(|| {
        Error::input(format!("{}: holds no {key} [lo, hi], {}", path.display(), recorded_by(key)))
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// sRGB to linear light.
    fn linear(c: Rgb<u8>) -> [f64; 3] {
        c.0.map(|v| {
            let v = f64::from(v) / 255.0;
            if v <= 0.04045 { v / 12.92 } else { ((v + 0.055) / 1.055).powf(2.4) }
        })
    }

    /// CIELAB (D65) of linear RGB.
    fn lab([r, g, b]: [f64; 3]) -> [f64; 3] {
        let x = (0.4124 * r + 0.3576 * g + 0.1805 * b) / 0.95047;
        let y = 0.2126 * r + 0.7152 * g + 0.0722 * b;
        let z = (0.0193 * r + 0.1192 * g + 0.9505 * b) / 1.08883;
        let f = |t: f64| if t > 0.008856 { t.cbrt() } else { 7.787 * t + 16.0 / 116.0 };
        [116.0 * f(y) - 16.0, 500.0 * (f(x) - f(y)), 200.0 * (f(y) - f(z))]
    }

    /// Normal vision, and deuteranopia and protanopia as Machado, Oliveira and Fernandes
    /// (2009) simulate them at full severity, in linear RGB.
    const VISION: [[[f64; 3]; 3]; 3] = [
        [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]],
        [[0.367322, 0.860646, -0.227968], [0.280085, 0.672501, 0.047413], [-0.011820, 0.042940, 0.968881]],
        [[0.152286, 1.052583, -0.204868], [0.114503, 0.786281, 0.099216], [-0.003882, -0.048116, 1.051998]],
    ];

    fn seen(c: Rgb<u8>, m: &[[f64; 3]; 3]) -> [f64; 3] {
        let l = linear(c);
        lab(m.map(|row| (row[0] * l[0] + row[1] * l[1] + row[2] * l[2]).clamp(0.0, 1.0)))
    }

    /// The least CIELAB distance (ΔE 1976) between `c` and the target's ramp, over the three
    /// kinds of vision.
    fn nearest_to_ramp(c: Rgb<u8>) -> f64 {
        let mut least = f64::INFINITY;
        for m in &VISION {
            for k in 0..=100 {
                let (a, b) = (seen(c, m), seen(target_ramp(f64::from(k) / 100.0), m));
                let d = ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2) + (a[2] - b[2]).powi(2)).sqrt();
                least = least.min(d);
            }
        }
        least
    }

    #[test]
    fn no_spurious_basin_reads_as_part_of_the_target_ramp() {
        // ΔE 20 is far past "clearly different" (about 10); Okabe–Ito's sky blue, once the
        // fifth basin's hue, lies 12 from the ramp, and its reddish purple 6 under protanopia.
        for id in 1..=LISTED_ATTRACTORS as u32 + 1 {
            let c = attractor_colour(id);
            let d = nearest_to_ramp(c);
            assert!(d >= 20.0, "attractor {id} {c:?}: {d:.1} from the target's ramp");
        }
        assert!(nearest_to_ramp(Rgb([86, 180, 233])) < 20.0);
        assert!(nearest_to_ramp(Rgb([204, 121, 167])) < 20.0);
    }

    #[test]
    fn a_scale_is_its_file_s_or_its_ends_and_bad_ones_are_refused() {
        let flags =
            ScaleFlags { from: "--scale-from", ends: "--vmin/--vmax", key: FIELD_RANGE_KEY, positive: false };
        let own = || (1.0, 5.0);
        let by = |lo, hi| ScaleChoice { from: None, lo, hi };
        assert_eq!(by(None, None).range(&flags, own).unwrap(), (1.0, 5.0));
        assert_eq!(by(Some(2.0), None).range(&flags, own).unwrap(), (2.0, 5.0));
        assert_eq!(by(Some(-2.5), Some(30.0)).range(&flags, own).unwrap(), (-2.5, 30.0));
        for (lo, hi) in
            [(Some(3.0), Some(3.0)), (Some(4.0), Some(2.0)), (Some(f64::NAN), None), (Some(6.0), None)]
        {
            assert!(by(lo, hi).range(&flags, own).unwrap_err().is_input(), "{lo:?} {hi:?}");
        }
        let steps = ScaleFlags { positive: true, ends: "--steps-range", key: STEPS_RANGE_KEY, ..flags };
        assert!(by(Some(0.0), Some(100.0)).range(&steps, own).is_err());
        let file = std::env::temp_dir().join(format!("navfield-scale-{}.json", std::process::id()));
        std::fs::write(
            &file,
            r#"{"steps_range": [133, 2424.5], "log10_g_range": [0.1, 0.30000000000000004]}"#,
        )
        .unwrap();
        let from = ScaleChoice { from: Some(file.clone()), ..ScaleChoice::default() };
        assert_eq!(from.range(&steps, own).unwrap(), (133.0, 2424.5));
        assert_eq!(from.range(&flags, own).unwrap(), (0.1, 0.30000000000000004));
        let both = ScaleChoice { lo: Some(1.0), ..from.clone() };
        assert!(both.range(&flags, own).is_err());
        std::fs::write(&file, r#"{"grid": {}}"#).unwrap();
        let e = from.range(&steps, own).unwrap_err().to_string();
        assert!(e.contains("holds no steps_range") && !e.contains('\n'), "{e}");
        std::fs::remove_file(&file).unwrap();
        assert!(parse_ends("--steps-range", "10").is_err() && parse_ends("--steps-range", "a,b").is_err());
        assert_eq!(parse_ends("--steps-range", "10, 2e3").unwrap(), (10.0, 2000.0));
    }
}
