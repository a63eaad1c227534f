//! A tile's manifest: `merge-basin` on a one-tile map whose manifest is any bytes, beside the
//! true arrays of `seeds/tile-arrays` (an 8 x 8 map of `worlds/flat.toml`, whose manifest is
//! `seeds/tiles/manifest.json`). Every result is a merged map of the tile's pixels or an
//! input error (exit 2; the command line prints it as one `error:` line).
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use navfield::tiles::{merge_tiles, tile_files};

/// The tile's prefix in a folder of this process, its arrays copied there once.
fn prefix() -> &'static str {
    static PREFIX: OnceLock<String> = OnceLock::new();
    PREFIX.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("navfield-fuzz-tile-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let prefix = dir.join("t").to_str().unwrap().to_string();
        let seeds = concat!(env!("CARGO_MANIFEST_DIR"), "/seeds/tile-arrays/t");
        for (to, from) in tile_files(&prefix).iter().zip(tile_files(seeds)).take(4) {
            std::fs::copy(from, to).unwrap();
        }
        prefix
    })
}

fuzz_target!(|data: &[u8]| {
    let prefix = prefix();
    std::fs::write(&tile_files(prefix)[4], data).unwrap();
    match merge_tiles(&[prefix.to_string()]) {
        Ok(merged) => assert_eq!(merged.map.labels.len(), 64),
        Err(e) => assert!(e.is_input(), "{e}"),
    }
});
