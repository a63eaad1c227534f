//! Reading input text files (worlds, starts) with a size limit: a file that is too large or
//! endless (`/dev/zero`, a FIFO that never closes) is refused before it fills memory.

use std::io::Read;
use std::path::Path;

use navfield_math::World;

use crate::error::{Error, Result};

/// The largest input file navfield reads: 256 MiB, far above any world or starts file a
/// person writes (a 10 000-obstacle world is about 1 MiB), far below the memory of a machine.
pub const MAX_INPUT_BYTES: u64 = 256 << 20;

/// Reads the whole of `path` as UTF-8 text, at most `MAX_INPUT_BYTES`.
pub fn read_text(path: &Path) -> Result<String> {
    read_text_limited(path, MAX_INPUT_BYTES)
}

/// Reads the whole of `path` as UTF-8 text, refusing it once it passes `limit` bytes. The
/// read itself stops there, so an endless input costs `limit` bytes, not all memory.
pub fn read_text_limited(path: &Path, limit: u64) -> Result<String> {
    let bytes = read_bytes_limited(path, limit)?;
    String::from_utf8(bytes).map_err(|e| {
        let offset = e.utf8_error().valid_up_to();
        let line = e.as_bytes()[..offset].iter().filter(|&&b| b == b'\n').count() + 1;
        Error::input(format!(
            "{}: not UTF-8 text (line {line}, byte offset {offset}); world and starts files are text",
            path.display()
        ))
    })
}

/// Reads the whole of `path` as bytes, refusing it once it passes `limit` bytes.
pub fn read_bytes_limited(path: &Path, limit: u64) -> Result<Vec<u8>> {
    let file = std::fs::File::open(path).map_err(|e| Error::io(path, e))?;
    let mut bytes = Vec::new();
    file.take(limit + 1).read_to_end(&mut bytes).map_err(|e| Error::io(path, e))?;
    if bytes.len() as u64 > limit {
        return Err(Error::input(format!(
            "{}: larger than {}; navfield reads input files up to that size",
            path.display(),
            human_size(limit)
        )));
    }
    Ok(bytes)
}

fn human_size(bytes: u64) -> String {
    if bytes >= 1 << 20 && bytes.is_multiple_of(1 << 20) {
        format!("{} MiB", bytes >> 20)
    } else {
        format!("{bytes} bytes")
    }
}

/// Reads, parses and validates a world file; errors name the file.
pub fn load_world(path: &Path) -> Result<World> {
    let file = path.display().to_string();
    let text = read_text(path)?;
    World::from_toml(&text).map_err(|error| Error::World { file, error })
}
