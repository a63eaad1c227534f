//! The house rules of ARCHITECTURE.md, read off the sources: each layer crate depends only on
//! the layers below it, and within a crate no two files import each other, directly or round
//! a longer circle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};

/// The layers, bottom first, and the front ends: the navfield crates each may use.
const LAYERS: [(&str, &str, &[&str]); 6] = [
    ("navfield-math", "crates/math", &[]),
    ("navfield-engine", "crates/engine", &["navfield-math"]),
    ("navfield-analysis", "crates/analysis", &["navfield-math", "navfield-engine"]),
    ("navfield-files", "crates/files", &["navfield-math", "navfield-engine", "navfield-analysis"]),
    // The explorer's server is a front end beside the command line, which starts it.
    (
        "navfield-server",
        "crates/server",
        &["navfield-math", "navfield-engine", "navfield-analysis", "navfield-files"],
    ),
    (
        "navfield",
        ".",
        &["navfield-math", "navfield-engine", "navfield-analysis", "navfield-files", "navfield-server"],
    ),
];

#[test]
fn each_layer_depends_only_on_the_layers_below_it() {
    for (name, dir, allowed) in LAYERS {
        let manifest: toml::Table =
            std::fs::read_to_string(Path::new(dir).join("Cargo.toml")).unwrap().parse().unwrap();
        assert_eq!(manifest["package"]["name"].as_str(), Some(name));
        for table in ["dependencies", "dev-dependencies", "build-dependencies"] {
            let Some(deps) = manifest.get(table).and_then(|t| t.as_table()) else { continue };
            for dep in deps.keys().filter(|d| d.starts_with("navfield")) {
                assert!(
                    allowed.contains(&dep.as_str()),
                    "{name} ({table}) uses {dep}, which is not below it"
                );
            }
        }
    }
    // The Python bindings are a front end: they use the root's re-exports, no layer directly.
    let python: toml::Table = std::fs::read_to_string("python/Cargo.toml").unwrap().parse().unwrap();
    let deps: Vec<&String> =
        python["dependencies"].as_table().unwrap().keys().filter(|d| d.starts_with("navfield")).collect();
    assert_eq!(deps, ["navfield"]);
}

/// A crate's source files by module path (`lib.rs` and `main.rs` are the root, `a/mod.rs`
/// and `a.rs` are `a`).
fn modules(src: &Path) -> BTreeMap<Vec<String>, PathBuf> {
    let mut out = BTreeMap::new();
    let mut stack = vec![src.to_path_buf()];
    while let Some(dir) = stack.pop() {
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.is_dir() {
                stack.push(path);
                continue;
            }
            if path.extension().is_none_or(|e| e != "rs") {
                continue;
            }
            let rel = path.strip_prefix(src).unwrap().with_extension("");
            let mut parts: Vec<String> = rel.iter().map(|p| p.to_string_lossy().into_owned()).collect();
            if matches!(parts.last().map(String::as_str), Some("mod" | "lib" | "main")) {
                parts.pop();
            }
            // The binary's root (main.rs) and the library's (lib.rs) are separate crates.
            if path.file_name().is_some_and(|f| f == "main.rs") {
                parts.insert(0, "<bin>".into());
            }
            out.insert(parts, path);
        }
    }
    out
}

/// The text without comments and string literals, which may hold paths that are not imports.
fn code_only(text: &str) -> String {
    let (b, mut out, mut i) = (text.as_bytes(), String::new(), 0);
    while i < b.len() {
        if b[i..].starts_with(b"//") {
            while i < b.len() && b[i] != b'\n' {
                i += 1;
            }
        } else if b[i..].starts_with(b"/*") {
            i += 2;
            while i + 1 < b.len() && !b[i..].starts_with(b"*/") {
                i += 1;
            }
            i += 2;
        } else if b[i] == b'"' {
            i += 1;
            while i < b.len() && b[i] != b'"' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
        } else if b[i] == b'\'' && i + 2 < b.len() && (b[i + 2] == b'\'' || b[i + 1] == b'\\') {
            // A char literal ('"', '\n'); lifetimes ('a) pass through.
            i += 1;
            while i < b.len() && b[i] != b'\'' {
                i += if b[i] == b'\\' { 2 } else { 1 };
            }
            i += 1;
        } else {
            out.push(b[i] as char);
            i += 1;
        }
    }
    out
}

fn is_ident(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Every path a file names from its own crate, as segments: `crate::a::b` and `super::c`
/// (resolved against the file's module), with `use` groups `{x, y::z}` expanded.
fn paths_named(code: &str, module: &[String]) -> Vec<Vec<String>> {
    let mut found = Vec::new();
    let chars: Vec<char> = code.chars().collect();
    let mut i = 0;
    while i < chars.len() {
        let start_ok = i == 0 || !is_ident(chars[i - 1]) && chars[i - 1] != ':';
        let rest: String = chars[i..chars.len().min(i + 7)].iter().collect();
        let base: Option<(Vec<String>, usize)> = if start_ok && rest.starts_with("crate::") {
            Some((Vec::new(), 7))
        } else if start_ok && rest.starts_with("super::") {
            // `super` of `a/mod.rs` and of `a.rs` alike is the parent of module `a`.
            let mut m = module.to_vec();
            m.pop();
            Some((m, 7))
        } else {
            None
        };
        let Some((mut prefix, skip)) = base else {
            i += 1;
            continue;
        };
        i += skip;
        // Further `super::` segments.
        while chars[i..].iter().take(7).collect::<String>() == "super::" {
            prefix.pop();
            i += 7;
        }
        expand(&chars, &mut i, prefix, &mut found);
    }
    found
}

/// Reads a path tail at `chars[*i..]` (`a::b`, or a group `{a, b::{c, d}}`) onto `prefix`.
fn expand(chars: &[char], i: &mut usize, prefix: Vec<String>, found: &mut Vec<Vec<String>>) {
    let mut path = prefix;
    loop {
        while *i < chars.len() && chars[*i].is_whitespace() {
            *i += 1;
        }
        if *i < chars.len() && chars[*i] == '{' {
            *i += 1;
            loop {
                expand(chars, i, path.clone(), found);
                while *i < chars.len() && chars[*i].is_whitespace() {
                    *i += 1;
                }
                match chars.get(*i) {
                    Some(',') => *i += 1,
                    Some('}') => {
                        *i += 1;
                        return;
                    }
                    _ => return,
                }
                while *i < chars.len() && chars[*i].is_whitespace() {
                    *i += 1;
                }
                if chars.get(*i) == Some(&'}') {
                    *i += 1;
                    return;
                }
            }
        }
        let start = *i;
        while *i < chars.len() && is_ident(chars[*i]) {
            *i += 1;
        }
        if *i > start {
            path.push(chars[start..*i].iter().collect());
        }
        if chars[*i..].iter().take(2).collect::<String>() == "::" {
            *i += 2;
        } else {
            found.push(path);
            return;
        }
    }
}

/// The file a path leads into: its longest prefix that is a module of the crate.
fn target<'a>(path: &[String], modules: &'a BTreeMap<Vec<String>, PathBuf>) -> Option<&'a PathBuf> {
    (0..=path.len()).rev().find_map(|n| modules.get(&path[..n]))
}

/// Tarjan's strongly connected components with more than one file.
fn circles(graph: &BTreeMap<PathBuf, BTreeSet<PathBuf>>) -> Vec<Vec<PathBuf>> {
    struct S<'g> {
        graph: &'g BTreeMap<PathBuf, BTreeSet<PathBuf>>,
        index: BTreeMap<&'g PathBuf, usize>,
        low: BTreeMap<&'g PathBuf, usize>,
        stack: Vec<&'g PathBuf>,
        on: BTreeSet<&'g PathBuf>,
        out: Vec<Vec<PathBuf>>,
    }
    fn visit<'g>(s: &mut S<'g>, v: &'g PathBuf) {
        let n = s.index.len();
        s.index.insert(v, n);
        s.low.insert(v, n);
        s.stack.push(v);
        s.on.insert(v);
        for w in s.graph.get(v).into_iter().flatten() {
            if !s.index.contains_key(w) {
                visit(s, w);
                let lw = s.low[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(lw);
            } else if s.on.contains(w) {
                let iw = s.index[w];
                let lv = s.low.get_mut(v).unwrap();
                *lv = (*lv).min(iw);
            }
        }
        if s.low[v] == s.index[v] {
            let mut comp = Vec::new();
            while let Some(w) = s.stack.pop() {
                s.on.remove(w);
                comp.push(w.clone());
                if w == v {
                    break;
                }
            }
            if comp.len() > 1 {
                s.out.push(comp);
            }
        }
    }
    let mut s = S {
        graph,
        index: BTreeMap::new(),
        low: BTreeMap::new(),
        stack: Vec::new(),
        on: BTreeSet::new(),
        out: Vec::new(),
    };
    for v in graph.keys() {
        if !s.index.contains_key(v) {
            visit(&mut s, v);
        }
    }
    s.out
}

/// Each file's imports of other files of its crate. A module's root file that re-exports its
/// own children (`pub use child::X`) states the module's interface, as `mod child` does: that
/// is not an import of the child.
fn import_graph(src: &Path) -> BTreeMap<PathBuf, BTreeSet<PathBuf>> {
    let mods = modules(src);
    let mut graph = BTreeMap::new();
    for (module, file) in &mods {
        let code = code_only(&std::fs::read_to_string(file).unwrap());
        let is_root_file = file.file_name().is_some_and(|f| f == "mod.rs" || f == "lib.rs" || f == "main.rs");
        let mut edges = BTreeSet::new();
        // Re-exports of the module's own children, by the child they name.
        let reexported: BTreeSet<String> = if is_root_file {
            code.lines()
                .filter_map(|l| l.trim().strip_prefix("pub use "))
                .filter_map(|l| l.split("::").next().map(str::to_string))
                .collect()
        } else {
            BTreeSet::new()
        };
        let mut all = paths_named(&code, module);
        // Bare `use child::X` in a root file names a child module relative to this module.
        for line in code.lines() {
            let l = line.trim();
            let tail = l
                .strip_prefix("use ")
                .or_else(|| l.strip_prefix("pub use "))
                .or_else(|| l.strip_prefix("pub(crate) use "));
            if let Some(t) = tail
                && let Some(first) = t.split("::").next()
                && !matches!(first, "crate" | "super" | "self" | "std" | "core")
            {
                let mut p = module.to_vec();
                p.push(first.trim_end_matches(';').to_string());
                if mods.contains_key(&p)
                    && !(is_root_file && l.starts_with("pub use ") && reexported.contains(first))
                {
                    all.push(p);
                }
            }
        }
        for p in all {
            if let Some(t) = target(&p, &mods)
                && t != file
            {
                edges.insert(t.clone());
            }
        }
        graph.insert(file.clone(), edges);
    }
    graph
}

#[test]
fn no_two_files_of_a_crate_import_each_other() {
    for (_, dir, _) in LAYERS.iter().chain([&("navfield-python", "python", &[][..])]) {
        let graph = import_graph(&Path::new(dir).join("src"));
        assert!(graph.len() > 1, "{dir}: no sources found");
        let found = circles(&graph);
        assert!(found.is_empty(), "{dir}: import circles: {found:#?}");
    }
}

#[test]
fn the_circle_finder_finds_circles() {
    // The check above must be able to fail: two files that import each other, and three
    // round a circle through a use group and `super`.
    let dir = tempfile::tempdir().unwrap();
    let src = dir.path();
    std::fs::create_dir(src.join("a")).unwrap();
    std::fs::write(src.join("lib.rs"), "pub mod a;\npub mod b;\npub mod c;\n").unwrap();
    std::fs::write(src.join("a/mod.rs"), "pub mod x;\npub use x::X;\nuse crate::{b::B, c};\n").unwrap();
    std::fs::write(src.join("a/x.rs"), "// use crate::c;\nuse super::super::b::B;\n").unwrap();
    std::fs::write(src.join("b.rs"), "pub struct B;\nfn f() -> crate::c::C { todo!() }\n").unwrap();
    std::fs::write(src.join("c.rs"), "pub struct C;\nuse crate::a::x;\nconst S: &str = \"crate::b\";\n")
        .unwrap();
    let graph = import_graph(src);
    let found: Vec<BTreeSet<String>> = circles(&graph)
        .into_iter()
        .map(|c| c.iter().map(|p| p.strip_prefix(src).unwrap().display().to_string()).collect())
        .collect();
    let expected: BTreeSet<String> = ["a/x.rs", "b.rs", "c.rs"].map(String::from).into();
    assert_eq!(found, vec![expected], "{graph:#?}");
    // a/mod.rs re-exports its child x and uses b and c, but nothing imports a/mod.rs.
    assert!(graph[&src.join("a/mod.rs")].contains(&src.join("b.rs")));
    assert!(!graph[&src.join("a/mod.rs")].contains(&src.join("a/x.rs")));
}
