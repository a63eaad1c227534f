//! Numbers as people read and write them: the one way every front end prints an f64, and
//! the one parser of value lists and ranges (`a,b,c`, `lo..hi`, `lo..hi:step`).
//!
//! A range's values are the decimals `lo + i * step` computed exactly from the digits as
//! written, each then rounded once to the nearest f64, so `0.1..0.3:0.1` gives the f64s of
//! 0.1, 0.2 and 0.3, as typed, not 0.30000000000000004. A range whose step does not land on
//! its end is refused: scanning less than was asked (or more) without a word is the one
//! answer a user cannot see is wrong.

/// The most values one list or range may give; more is surely a mistyped step.
pub const MAX_VALUES: usize = 100_000;

/// `x` for people: the shortest decimal that reads back to the same f64, with an exponent
/// when |x| is below 1e-4 or at least 1e16 (as Python's `repr`), so 1e300 is `1e300`, not
/// 301 digits. `inf`, `-inf` and `NaN` as Rust writes them; Rust's `parse::<f64>` reads
/// back every form.
pub fn fmt(x: f64) -> String {
    let a = x.abs();
    if a == 0.0 || !a.is_finite() || (1e-4..1e16).contains(&a) { format!("{x}") } else { format!("{x:e}") }
}

/// `x` rounded to `digits` significant digits (1 to 17), printed as [`fmt`] prints: for
/// values known only so far (a k bisected to 1e-3 relative, a time).
pub fn fmt_sig(x: f64, digits: usize) -> String {
    if !x.is_finite() || x == 0.0 {
        return fmt(x);
    }
    let rounded: f64 = format!("{:.*e}", digits.clamp(1, 17) - 1, x).parse().unwrap_or(x);
    fmt(rounded)
}

/// A decimal as written: `digits * 10^-scale`, exact.
#[derive(Clone, Copy, Debug)]
struct Decimal {
    digits: i128,
    scale: i32,
}

/// The most decimal digits a range's exact arithmetic carries: lo, hi and step at a common
/// scale, and lo + n * step, all stay below 2^127.
const MAX_DIGITS: i32 = 36;

impl Decimal {
    /// `s` (an f64 literal: sign, digits, point, exponent) as an exact decimal, or `None`
    /// where it has more digits than the exact arithmetic carries.
    fn parse(s: &str) -> Option<Decimal> {
        let s = s.trim();
        let (mantissa, exp) = match s.find(['e', 'E']) {
            Some(i) => (&s[..i], s[i + 1..].parse::<i32>().ok()?),
            None => (s, 0),
        };
        let (sign, mantissa) = match mantissa.as_bytes().first()? {
            b'-' => (-1, &mantissa[1..]),
            b'+' => (1, &mantissa[1..]),
            _ => (1, mantissa),
        };
        let (int, frac) = mantissa.split_once('.').unwrap_or((mantissa, ""));
        let all = format!("{int}{frac}");
        if all.is_empty() || !all.bytes().all(|b| b.is_ascii_digit()) {
            return None;
        }
        let all = all.trim_start_matches('0');
        if all.len() > MAX_DIGITS as usize {
            return None;
        }
        let digits = if all.is_empty() { 0 } else { all.parse::<i128>().ok()? };
        Some(Decimal { digits: sign * digits, scale: (frac.len() as i32).checked_sub(exp)? })
    }

    /// The digits at a finer (or equal) `scale`, if they fit.
    fn at(self, scale: i32) -> Option<i128> {
        let up = u32::try_from(scale - self.scale).ok().filter(|&u| u <= MAX_DIGITS as u32)?;
        self.digits.checked_mul(10i128.checked_pow(up)?)
    }
}

/// The nearest f64 to `digits * 10^-scale`.
fn to_f64(digits: i128, scale: i32) -> f64 {
    format!("{digits}e{}", -i64::from(scale)).parse().unwrap_or(f64::NAN)
}

/// Parses `a,b,c`, `lo..hi` (step 1) or `lo..hi:step`, or any mix of them separated by
/// commas, into values sorted and without repeats. Ranges are inclusive, and their step must
/// land on hi exactly (as the digits are written). Messages say what is wrong, not which
/// flag: the caller names it.
pub fn parse_values(s: &str) -> Result<Vec<f64>, String> {
    let form = || FORM.to_string();
    let mut out = Vec::new();
    for part in s.split(',') {
        let part = part.trim();
        match part.split_once("..") {
            Some((lo, rest)) => {
                let (hi, step) = rest.split_once(':').unwrap_or((rest, "1"));
                // In a list, the message names the range it is about.
                let context = |e: String| if s.contains(',') { format!("in {part}: {e}") } else { e };
                let values = range(lo.trim(), hi.trim(), step.trim());
                out.extend(values.map_err(|e| e.map_or_else(form, context))?);
            }
            None => out.push(part.parse::<f64>().ok().filter(|v| v.is_finite()).ok_or_else(form)?),
        }
        if out.len() > MAX_VALUES {
            return Err(format!("more than {MAX_VALUES} values"));
        }
    }
    out.sort_by(f64::total_cmp);
    out.dedup();
    Ok(out)
}

/// The form of a value list, for messages.
pub const FORM: &str = "expected a list a,b,c or a range lo..hi or lo..hi:step";

/// The values of `lo..hi:step` (as written), or the error: `None` for a form that
/// is not a range of finite numbers with lo <= hi and step > 0, else the message.
fn range(lo: &str, hi: &str, step: &str) -> Result<Vec<f64>, Option<String>> {
    let num = |t: &str| t.parse::<f64>().ok().filter(|v| v.is_finite());
    let (Some(l), Some(h), Some(st)) = (num(lo), num(hi), num(step)) else { return Err(None) };
    if !(l <= h && st > 0.0) {
        return Err(None);
    }
    let too_many = || {
        Some(format!(
            "a step of {} over {}..{} gives {} values; at most {MAX_VALUES}",
            fmt(st),
            fmt(l),
            fmt(h),
            count(l, h, st)
        ))
    };
    // A count too large for the limit is refused before any exact arithmetic.
    if (h - l) / st >= MAX_VALUES as f64 {
        return Err(too_many());
    }
    let exact = [lo, hi, step].map(Decimal::parse);
    let scale = exact.iter().flatten().map(|d| d.scale).max().unwrap_or(0).max(0);
    let ints = exact.map(|d| d.and_then(|d| d.at(scale)));
    let [Some(li), Some(hi_i), Some(si)] = ints else {
        // Digits beyond exact arithmetic (over 36 significant ones): the f64s themselves.
        return float_range(l, h, st);
    };
    if si == 0 {
        return Err(None);
    }
    if (hi_i - li) % si != 0 {
        return Err(Some(misses(l, h, st)));
    }
    let n = (hi_i - li) / si;
    let values: Vec<f64> = (0..=n).map(|i| to_f64(li + i * si, scale)).collect();
    distinct(st, values)
}

/// A range whose digits exceed the exact arithmetic: n = (hi - lo) / step must be a whole
/// number to within rounding, and the values are lo + i * step, the last hi itself.
fn float_range(l: f64, h: f64, st: f64) -> Result<Vec<f64>, Option<String>> {
    let n = ((h - l) / st).round();
    if ((h - l) / st - n).abs() > 1e-9 * n.max(1.0) {
        return Err(Some(misses(l, h, st)));
    }
    let n = n as u64;
    let values = (0..=n).map(|i| if i == n { h } else { l + i as f64 * st }).collect();
    distinct(st, values)
}

/// The number of values of a range too long to make, for its refusal.
fn count(l: f64, h: f64, st: f64) -> String {
    let n = (h - l) / st + 1.0;
    if n.is_finite() {
        format!("about {}", fmt_sig(n, 3))
    } else {
        format!("more than {}", fmt_sig(f64::MAX, 3))
    }
}

fn misses(l: f64, h: f64, st: f64) -> String {
    format!(
        "a step of {} does not land on {} from {} (the span is {}): give a step that divides the span, or list the values",
        fmt(st),
        fmt(h),
        fmt(l),
        fmt(h - l)
    )
}

/// Refuses a range whose step is below the spacing of f64 at its values: they would repeat.
fn distinct(st: f64, values: Vec<f64>) -> Result<Vec<f64>, Option<String>> {
    if values.windows(2).any(|w| w[0] >= w[1]) {
        return Err(Some(format!(
            "a step of {} is below the spacing of f64 at these values, which would repeat",
            fmt(st)
        )));
    }
    Ok(values)
}
