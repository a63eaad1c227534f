//! The `.npy` reader: any bytes are an array whose values match its header's shape, or an
//! input error (exit 2; the command line prints it as one `error:` line, `text::printable`
//! escaping any line break it quotes); the points reader on top of it gives finite points of
//! the dimension.
#![no_main]

use libfuzzer_sys::fuzz_target;

/// Reads the values of an array of element type `$t`; `Ok` must hold what the shape states.
macro_rules! values {
    ($data:expr, $t:ty) => {
        if let Ok(npy) = navfield::npy::open($data, "fuzz.npy") {
            let count = npy.shape().iter().product::<u64>();
            match npy.values::<$t>(Some($data.len() as u64)) {
                Ok(v) => assert_eq!(v.len() as u64, count),
                Err(e) => assert!(e.is_input(), "{e}"),
            }
        }
    };
}

fuzz_target!(|data: &[u8]| {
    if let Err(e) = navfield::npy::open(data, "fuzz.npy") {
        assert!(e.is_input(), "{e}");
    }
    values!(data, u8);
    values!(data, u32);
    values!(data, f32);
    values!(data, f64);
    for dim in [2, 3] {
        match navfield::starts::parse_npy_points(data, "fuzz.npy", dim) {
            Ok(points) => assert!(
                !points.is_empty()
                    && points.iter().all(|p| p.len() == dim && p.iter().all(|v| v.is_finite()))
            ),
            Err(e) => assert!(e.is_input(), "{e}"),
        }
    }
});
