//! The starts reader: any text is a list of finite starts of the world's dimension or a
//! clean error.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    for dim in [2, 3] {
        if let Ok(starts) = navfield::starts::parse_starts(text, "fuzz.csv", dim) {
            assert!(!starts.is_empty());
            assert!(starts.iter().all(|s| s.len() == dim && s.iter().all(|v| v.is_finite())));
        }
    }
});
