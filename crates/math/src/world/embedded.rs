//! The world that ships inside the binary: eight ellipses of the paper's section
//! "Correcting the Field" (also `worlds/eight.toml`).

use super::World;

/// The text of `worlds/eight.toml`, compiled in, `[run]` table included.
pub const EIGHT_TOML: &str = include_str!("../../../../worlds/eight.toml");

/// The embedded default world.
pub fn eight() -> World {
    World::from_toml(EIGHT_TOML).expect("the embedded world is valid (a test checks it)")
}
