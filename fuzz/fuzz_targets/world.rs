//! The world parser and validator: any text is a valid world or a clean error, and a valid
//! world writes back to TOML that reads back equal.
#![no_main]

use libfuzzer_sys::fuzz_target;
use navfield::{Scene, World};

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let Ok(world) = World::from_toml(text) else { return };
    let back = World::from_toml(&world.to_toml()).expect("a written world reads back");
    assert_eq!(back.spec(), world.spec());
    // What `check` and every run derive from a valid world.
    for i in 0..world.obstacles.len() {
        let c = world.condition(i);
        assert!(c.lhs.is_finite() && c.rhs.is_finite(), "obstacle {i}: {c:?}");
    }
    let _ = Scene::from_world(&world);
});
