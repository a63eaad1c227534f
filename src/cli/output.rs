//! Every output file is written to a temporary file beside it and renamed into place, so a
//! failed run never leaves a half-written file.

use std::io::Write;
use std::path::Path;

use navfield::Error;

/// Writes `path` atomically with `fill`.
pub fn write_atomic(
    path: &Path,
    fill: impl FnOnce(&mut dyn Write) -> std::io::Result<()>,
) -> navfield::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    let mut tmp = tempfile::Builder::new()
        .prefix(".navfield-")
        .tempfile_in(dir)
        .map_err(|e| Error::io(path, format!("cannot create a file here: {e}")))?;
    {
        let mut w = std::io::BufWriter::new(tmp.as_file_mut());
        fill(&mut w).map_err(|e| Error::io(path, e))?;
        w.flush().map_err(|e| Error::io(path, e))?;
    }
    // Temporary files are private; a finished output gets the usual permissions.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let _ = tmp.as_file().set_permissions(std::fs::Permissions::from_mode(0o644));
    }
    tmp.persist(path).map_err(|e| Error::io(path, e.error))?;
    Ok(())
}

/// Checks before the work starts that `path` can be written, so a long run does not end in
/// a refused output.
pub fn check_writable(path: &Path) -> navfield::Result<()> {
    let dir = match path.parent() {
        Some(p) if !p.as_os_str().is_empty() => p,
        _ => Path::new("."),
    };
    if !dir.is_dir() {
        return Err(Error::io(path, "the folder does not exist"));
    }
    if path.is_dir() {
        return Err(Error::io(path, "is a folder"));
    }
    tempfile::Builder::new()
        .prefix(".navfield-")
        .tempfile_in(dir)
        .map(drop)
        .map_err(|e| Error::io(path, format!("cannot write here: {e}")))
}
