//! Embeds every file of `page/` in the binary: the list is the folder, so a page file added
//! or removed needs no edit here.

use std::fmt::Write as _;

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("page");
    println!("cargo:rerun-if-changed={}", dir.display());
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .expect("crates/server/page")
        .map(|e| e.expect("a page file").file_name().into_string().expect("a UTF-8 page file name"))
        .filter(|n| !n.starts_with('.'))
        .collect();
    names.sort();
    let mut code = String::from("&[\n");
    for n in &names {
        println!("cargo:rerun-if-changed={}", dir.join(n).display());
        writeln!(code, "    ({n:?}, include_str!({:?})),", dir.join(n).display().to_string()).unwrap();
    }
    code.push(']');
    let out = std::path::Path::new(&std::env::var("OUT_DIR").unwrap()).join("page_files.rs");
    std::fs::write(out, code).unwrap();
}
