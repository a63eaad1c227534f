//! A sweep's manifest, as `merge` and `--resume` read it: any bytes are a manifest that
//! writes back and reads back equal (and plans a sweep or says why not), or an input error
//! (exit 2; the command line prints it as one `error:` line).
#![no_main]

use std::sync::OnceLock;

use libfuzzer_sys::fuzz_target;
use navfield::sweep::manifest::SweepManifest;

/// The trials file whose manifest each input is, in a folder of this process.
fn file() -> &'static std::path::Path {
    static FILE: OnceLock<std::path::PathBuf> = OnceLock::new();
    FILE.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("navfield-fuzz-sweep-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        dir.join("trials.csv")
    })
}

fuzz_target!(|data: &[u8]| {
    let file = file();
    let manifest = navfield::output::manifest_path(file);
    std::fs::write(&manifest, data).unwrap();
    let m = match SweepManifest::read_beside(file) {
        Ok(m) => m,
        Err(e) => return assert!(e.is_input(), "{e}"),
    };
    assert!(m.differences(&m, false).is_empty());
    if let Err(e) = m.plan() {
        assert!(e.is_input(), "{e}");
    }
    std::fs::write(&manifest, m.to_json().to_string()).unwrap();
    assert_eq!(SweepManifest::read_beside(file).unwrap(), m);
});
