//! Start positions from a CSV file with the header `x,y` (or `x,y,z`), one start a row.

use std::path::Path;

use crate::error::{Error, Result};

/// Reads the starts of a `dim`-D world from the CSV file at `path` (size-limited, see
/// `input::read_text`); errors name the file and the line.
pub fn read_starts(path: &Path, dim: usize) -> Result<Vec<Vec<f64>>> {
    let text = crate::input::read_text(path)?;
    parse_starts(&text, &path.display().to_string(), dim)
}

/// Parses starts from CSV text; `source` names it in errors (a file name).
pub fn parse_starts(text: &str, source: &str, dim: usize) -> Result<Vec<Vec<f64>>> {
    let bad = |msg: String| Error::input(format!("{source}: {msg}"));
    let mut rdr = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(text.as_bytes());
    let header: Vec<String> =
        rdr.headers().map_err(|e| bad(e.to_string()))?.iter().map(str::to_string).collect();
    let expected: Vec<&str> = ["x", "y", "z"][..dim].to_vec();
    if header != expected {
        return Err(bad(format!(
            "the header must be {} for a {dim}-D world, found {}",
            expected.join(","),
            header.join(",")
        )));
    }
    let mut starts = Vec::new();
    for (i, rec) in rdr.records().enumerate() {
        let line = i + 2;
        let rec = rec.map_err(|e| bad(format!("line {line}: {e}")))?;
        let p: Vec<f64> = rec
            .iter()
            .map(|v| v.parse::<f64>().ok().filter(|x| x.is_finite()))
            .collect::<Option<_>>()
            .ok_or_else(|| bad(format!("line {line}: not {dim} finite numbers")))?;
        starts.push(p);
    }
    if starts.is_empty() {
        return Err(bad("no starts".into()));
    }
    Ok(starts)
}

/// Reads points of a `dim`-D world from `path`: a `.npy` file holding an N x `dim` array of
/// f64 (C or Fortran order), or else CSV as `read_starts` reads it. Errors name the file.
pub fn read_points(path: &Path, dim: usize) -> Result<Vec<Vec<f64>>> {
    if path.extension().is_some_and(|e| e.eq_ignore_ascii_case("npy")) {
        let bytes = crate::input::read_bytes_limited(path, crate::input::MAX_INPUT_BYTES)?;
        parse_npy_points(&bytes, &path.display().to_string(), dim)
    } else {
        read_starts(path, dim)
    }
}

/// Parses an N x `dim` f64 `.npy` array (C or Fortran order) into points; `source` names it
/// in errors.
pub fn parse_npy_points(bytes: &[u8], source: &str, dim: usize) -> Result<Vec<Vec<f64>>> {
    let bad = |msg: String| Error::input(format!("{source}: {msg}"));
    let npy = crate::npy::open(bytes, source)?;
    let shape = npy.shape().to_vec();
    if shape.len() != 2 || shape[1] != dim as u64 || shape[0] == 0 {
        return Err(bad(format!(
            "expected an N x {dim} array (N >= 1) for a {dim}-D world, found shape {shape:?}"
        )));
    }
    let descr = npy.descr();
    if !matches!(descr.as_str(), "<f8" | ">f8") {
        return Err(bad(format!("expected float64 values, found dtype {descr}")));
    }
    let data = npy.values::<f64>(Some(bytes.len() as u64))?;
    data.chunks(dim)
        .enumerate()
        .map(|(i, p)| {
            if p.iter().all(|v| v.is_finite()) {
                Ok(p.to_vec())
            } else {
                Err(bad(format!("row {i}: not {dim} finite numbers")))
            }
        })
        .collect()
}
