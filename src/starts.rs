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
    let bad = |msg: String| Error::Input(format!("{source}: {msg}"));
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
