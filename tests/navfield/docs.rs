//! The README's and the guide's examples, run; their links, resolved.
//!
//! The docs' conventions: a fenced block opens with ``` at column 0. Its info string decides
//! what happens to it:
//!
//! * `console`: each line starting with `$ ` is a command (split on whitespace; no quotes,
//!   pipes, globs or variables; the first word is `navfield`, replaced by the binary), run in
//!   the page's working directory, and must exit 0. The other lines are its expected output
//!   and are not checked.
//! * `LANG file=NAME` (e.g. `toml file=wall.toml`): its body is written to NAME in the page's
//!   working directory, for the commands after it.
//! * anything else (`sh`, `text`, `python`, `python norun`, ...) is not run here
//!   (python/tests/test_docs.py runs the `python` blocks).
//!
//! Each page gets a fresh temporary directory holding a copy of the repository's `worlds/`,
//! and its blocks run in document order.

use std::collections::{BTreeMap, BTreeSet};
use std::fs;
use std::path::{Component, Path, PathBuf};
use std::process::Command;
use std::time::Instant;

/// The pages whose examples are run: the README and the guide.
fn example_pages() -> Vec<PathBuf> {
    let mut pages = vec![PathBuf::from("README.md")];
    pages.extend(guide_pages());
    pages
}

/// The pages whose links are checked.
fn linked_pages() -> Vec<PathBuf> {
    let mut pages: Vec<PathBuf> =
        ["README.md", "ARCHITECTURE.md", "BENCHMARKS.md", "REPRODUCTION.md", "TESTING.md"]
            .iter()
            .map(PathBuf::from)
            .collect();
    pages.extend(guide_pages());
    pages
}

const GUIDE_SRC: &str = "docs/guide/src";

/// Every `.md` file under docs/guide/src, sorted.
fn guide_pages() -> Vec<PathBuf> {
    fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
        for entry in fs::read_dir(dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display())) {
            let path = entry.expect("directory entry").path();
            if path.is_dir() {
                walk(&path, out);
            } else if path.extension().is_some_and(|e| e == "md") {
                out.push(path);
            }
        }
    }
    let mut out = Vec::new();
    walk(Path::new(GUIDE_SRC), &mut out);
    out.sort();
    assert!(out.len() > 10, "found only {} guide pages under {GUIDE_SRC}", out.len());
    out
}

fn read(path: &Path) -> String {
    fs::read_to_string(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

// ---------------------------------------------------------------------------------------------
// Fenced blocks.

/// One fenced block: the (1-based) line of its opening fence, its info string and its body.
#[derive(Debug)]
struct Block {
    line: usize,
    info: String,
    body: Vec<String>,
    closed: bool,
}

/// The fenced blocks of a page (fences with ``` at column 0).
fn fenced_blocks(text: &str) -> Vec<Block> {
    let mut blocks = Vec::new();
    let mut open: Option<Block> = None;
    for (i, line) in text.lines().enumerate() {
        match open.as_mut() {
            None => {
                if let Some(info) = line.strip_prefix("```") {
                    open = Some(Block {
                        line: i + 1,
                        info: info.trim().to_string(),
                        body: vec![],
                        closed: false,
                    });
                }
            }
            Some(block) => {
                if line.starts_with("```") && line.trim_end() == "```" {
                    block.closed = true;
                    blocks.push(open.take().unwrap());
                } else {
                    block.body.push(line.to_string());
                }
            }
        }
    }
    blocks.extend(open);
    blocks
}

/// What a page asks for, in document order.
#[derive(Debug, PartialEq)]
enum Step {
    /// `navfield ARGS` (the arguments after `navfield`), from this line.
    Run { line: usize, args: Vec<String> },
    /// Write `body` to `name`, from the block opening at this line.
    Write { line: usize, name: String, body: String },
}

/// The steps of a page, or where it breaks the conventions.
fn steps(text: &str) -> Result<Vec<Step>, String> {
    let mut steps = Vec::new();
    for block in fenced_blocks(text) {
        if !block.closed {
            return Err(format!("line {}: the block opened here is never closed", block.line));
        }
        if block.info == "console" {
            for (j, line) in block.body.iter().enumerate() {
                let Some(command) = line.strip_prefix("$ ") else { continue };
                let n = block.line + 1 + j;
                if let Some(c) = command.chars().find(|c| "'\"|<>*?;&$`\\".contains(*c)) {
                    return Err(format!(
                        "line {n}: `{command}` has `{c}`, which running it split on whitespace cannot honour"
                    ));
                }
                let mut words = command.split_whitespace().map(str::to_string);
                if words.next().as_deref() != Some("navfield") {
                    return Err(format!("line {n}: `{command}` does not start with `navfield`"));
                }
                steps.push(Step::Run { line: n, args: words.collect() });
            }
        } else if let Some(name) = block.info.split_whitespace().find_map(|w| w.strip_prefix("file=")) {
            let relative = Path::new(name);
            if name.is_empty() || !relative.components().all(|c| matches!(c, Component::Normal(_))) {
                return Err(format!("line {}: file={name} is not a plain relative path", block.line));
            }
            let mut body = block.body.join("\n");
            body.push('\n');
            steps.push(Step::Write { line: block.line, name: name.to_string(), body });
        }
    }
    Ok(steps)
}

/// Copies a directory tree.
fn copy_tree(from: &Path, to: &Path) {
    fs::create_dir_all(to).unwrap_or_else(|e| panic!("{}: {e}", to.display()));
    for entry in fs::read_dir(from).unwrap_or_else(|e| panic!("{}: {e}", from.display())) {
        let entry = entry.expect("directory entry");
        let (src, dst) = (entry.path(), to.join(entry.file_name()));
        if src.is_dir() {
            copy_tree(&src, &dst);
        } else {
            fs::copy(&src, &dst).unwrap_or_else(|e| panic!("{} -> {}: {e}", src.display(), dst.display()));
        }
    }
}

/// Runs a page's steps in a fresh directory holding a copy of `worlds/`; the number of
/// commands run, or the first failure: page, line, command and its stderr.
fn run_page(page: &str, text: &str, bin: &Path) -> Result<usize, String> {
    let steps = steps(text).map_err(|e| format!("{page}: {e}"))?;
    let dir = tempfile::tempdir().expect("temporary directory");
    copy_tree(Path::new("worlds"), &dir.path().join("worlds"));
    let mut commands = 0;
    for step in &steps {
        match step {
            Step::Write { name, body, line } => {
                let path = dir.path().join(name);
                if let Some(parent) = path.parent() {
                    fs::create_dir_all(parent).expect("create the file's directory");
                }
                fs::write(&path, body).map_err(|e| format!("{page}:{line}: writing {name}: {e}"))?;
            }
            Step::Run { line, args } => {
                let shown = format!("navfield {}", args.join(" "));
                let out =
                    Command::new(bin).args(args).current_dir(dir.path()).output().map_err(|e| {
                        format!("{page}:{line}: `{shown}`: cannot run {}: {e}", bin.display())
                    })?;
                commands += 1;
                if !out.status.success() {
                    let stderr = String::from_utf8_lossy(&out.stderr);
                    let stderr: Vec<&str> = stderr.lines().collect();
                    let tail = stderr[stderr.len().saturating_sub(20)..].join("\n");
                    return Err(format!(
                        "{page}:{line}: `{shown}` exited with {}; stderr:\n{tail}",
                        out.status
                    ));
                }
            }
        }
    }
    Ok(commands)
}

#[test]
fn the_block_extractor_finds_commands_and_files_and_skips_the_rest() {
    let page = "\
# A page

```toml file=w.toml
name = \"w\"
```

```console
$ navfield check w.toml
world      w (w.toml)
$ navfield basin w.toml  --res 8 --out b.png
```

```sh
navfield check not-run.toml
$ navfield check not-run-either.toml
```

```python norun
print(1)
```

   ```console
$ navfield check indented-fences-are-not-blocks.toml
   ```
";
    let steps = steps(page).expect("steps");
    assert_eq!(
        steps,
        vec![
            Step::Write { line: 3, name: "w.toml".into(), body: "name = \"w\"\n".into() },
            Step::Run { line: 8, args: vec!["check".into(), "w.toml".into()] },
            Step::Run {
                line: 10,
                args: ["basin", "w.toml", "--res", "8", "--out", "b.png"].map(String::from).to_vec()
            },
        ]
    );
    assert!(steps_error("```console\n$ ls worlds\n```\n").contains("line 2"));
    assert!(steps_error("```console\n$ navfield check 'a b.toml'\n```\n").contains("line 2"));
    assert!(steps_error("text\n```console\n$ navfield check w.toml\n").contains("line 2: the block"));
    assert!(steps_error("```toml file=../w.toml\n```\n").contains("line 1"));
}

fn steps_error(page: &str) -> String {
    match steps(page) {
        Ok(s) => panic!("{page:?} gave {s:?}, not an error"),
        Err(e) => e,
    }
}

#[test]
fn a_failing_example_is_reported_with_its_line_and_stderr() {
    let page = "\
```toml file=w.toml
not a world
```

```console
$ navfield check worlds/flat.toml
$ navfield check w.toml
$ navfield check worlds/flat.toml
```
";
    let err = run_page("inline.md", page, &crate::common::navfield_bin()).expect_err("a bad world must fail");
    assert!(err.starts_with("inline.md:7: `navfield check w.toml` exited"), "{err}");
    assert!(err.contains("error: "), "{err}");
}

#[test]
fn every_example_of_the_readme_and_the_guide_runs() {
    let bin = crate::common::navfield_bin();
    let started = Instant::now();
    let mut failures = Vec::new();
    let mut commands = 0;
    let mut report = Vec::new();
    for page in example_pages() {
        let t = Instant::now();
        match run_page(&page.display().to_string(), &read(&page), &bin) {
            Ok(n) => {
                commands += n;
                if n > 0 {
                    report.push(format!(
                        "{:6.2} s  {n:2} commands  {}",
                        t.elapsed().as_secs_f64(),
                        page.display()
                    ));
                }
            }
            Err(e) => failures.push(e),
        }
    }
    println!("{}", report.join("\n"));
    println!("{commands} commands in {:.1} s", started.elapsed().as_secs_f64());
    assert!(failures.is_empty(), "{} page(s) failed:\n\n{}", failures.len(), failures.join("\n\n"));
    assert!(commands > 50, "only {commands} commands found: are the console blocks still marked `console`?");
}

// ---------------------------------------------------------------------------------------------
// Links and anchors.

/// A page's text with its fenced blocks blanked out (line breaks kept).
fn without_blocks(text: &str) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for block in fenced_blocks(text) {
        let end = (block.line + block.body.len() + usize::from(block.closed)).min(lines.len());
        for line in &mut lines[block.line - 1..end] {
            line.clear();
        }
    }
    lines.join("\n")
}

/// A page's text with its fenced blocks and code spans blanked out (line breaks kept), so that
/// what looks like a link inside code is not taken for one.
fn prose(text: &str) -> String {
    let text = without_blocks(text);
    // Code spans: a run of n backticks up to the next run of exactly n, within a paragraph.
    let chars: Vec<char> = text.chars().collect();
    let mut out = chars.clone();
    let run_at = |i: usize| chars[i..].iter().take_while(|&&c| c == '`').count();
    let mut i = 0;
    while i < chars.len() {
        if chars[i] != '`' {
            i += 1;
            continue;
        }
        let n = run_at(i);
        let mut j = i + n;
        let mut close = None;
        while j < chars.len() {
            if chars[j] == '\n' && chars.get(j + 1) == Some(&'\n') {
                break;
            }
            if chars[j] == '`' {
                let m = run_at(j);
                if m == n {
                    close = Some(j);
                    break;
                }
                j += m;
            } else {
                j += 1;
            }
        }
        match close {
            Some(j) => {
                for c in &mut out[i..j + n] {
                    if *c != '\n' {
                        *c = ' ';
                    }
                }
                i = j + n;
            }
            None => i += n,
        }
    }
    out.into_iter().collect()
}

/// The targets of a page's inline links and images (`[text](target "title")`) and reference
/// definitions (`[label]: target`), with their lines.
fn links(text: &str) -> Vec<(usize, String)> {
    let prose = prose(text);
    let mut out = Vec::new();
    for (i, line) in prose.lines().enumerate() {
        let trimmed = line.trim_start();
        if trimmed.starts_with('[')
            && let Some(end) = trimmed.find("]: ")
            && !trimmed[..end].contains("](")
        {
            out.push((i + 1, trimmed[end + 3..].split_whitespace().next().unwrap_or("").to_string()));
        }
    }
    let mut rest = prose.as_str();
    let mut offset = 0;
    while let Some(at) = rest.find("](") {
        let start = at + 2;
        let mut depth = 0;
        let mut end = rest.len();
        for (k, c) in rest[start..].char_indices() {
            match c {
                '(' => depth += 1,
                ')' if depth == 0 => {
                    end = start + k;
                    break;
                }
                ')' => depth -= 1,
                _ => {}
            }
        }
        let inner = rest[start..end].trim_start();
        let target = match inner.strip_prefix('<') {
            Some(bracketed) => bracketed.split('>').next().unwrap_or(""),
            None => inner.split_whitespace().next().unwrap_or(""),
        };
        let line = prose[..offset + at].matches('\n').count() + 1;
        out.push((line, target.to_string()));
        offset += start;
        rest = &rest[start..];
    }
    out.sort();
    out
}

/// A heading's anchor as GitHub and mdBook make it: lowercase, whitespace to `-`, punctuation
/// but `-` and `_` dropped.
fn slug(heading: &str) -> String {
    heading
        .chars()
        .filter_map(|c| {
            if c.is_alphanumeric() || c == '-' || c == '_' {
                Some(c.to_lowercase().collect::<String>())
            } else if c.is_whitespace() {
                Some("-".to_string())
            } else {
                None
            }
        })
        .collect()
}

/// The anchors of a page's ATX headings, outside code blocks; a repeated one gets `-1`, `-2`, ...
fn anchors(text: &str) -> BTreeSet<String> {
    let mut seen: BTreeMap<String, usize> = BTreeMap::new();
    let mut out = BTreeSet::new();
    for line in without_blocks(text).lines() {
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if !(1..=6).contains(&hashes) || !line[hashes..].starts_with(' ') {
            continue;
        }
        let heading = line[hashes..].trim().trim_end_matches('#').trim();
        // A link in a heading contributes its text only.
        let mut text = String::new();
        let mut rest = heading;
        while let Some(at) = rest.find("](") {
            text.push_str(&rest[..at]);
            rest = rest[at..].find(')').map_or("", |e| &rest[at + e + 1..]);
        }
        text.push_str(rest);
        let base = slug(&text);
        let n = seen.entry(base.clone()).or_insert(0);
        out.insert(if *n == 0 { base.clone() } else { format!("{base}-{n}") });
        *n += 1;
    }
    out
}

/// `a/b/../c` to `a/c`, without touching the file system.
fn normalize(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in path.components() {
        match c {
            Component::CurDir => {}
            Component::ParentDir
                if out.components().next_back().is_some_and(|l| matches!(l, Component::Normal(_))) =>
            {
                out.pop();
            }
            c => out.push(c),
        }
    }
    out
}

/// What is wrong with one link of `page`, if anything.
fn check_link(page: &Path, target: &str) -> Option<String> {
    if target.is_empty() {
        return Some("an empty link".into());
    }
    if ["http://", "https://", "mailto:"].iter().any(|s| target.starts_with(s)) {
        return None;
    }
    if target.contains("://") {
        return Some(format!("{target}: neither relative nor http(s)"));
    }
    let (path, anchor) = match target.split_once('#') {
        Some((p, a)) => (p, Some(a)),
        None => (target, None),
    };
    let file = if path.is_empty() {
        page.to_path_buf()
    } else {
        if path.starts_with('/') {
            return Some(format!("{target}: an absolute path"));
        }
        normalize(&page.parent().unwrap_or(Path::new("")).join(path))
    };
    if !file.exists() {
        return Some(format!("{target}: {} does not exist", file.display()));
    }
    if page.starts_with(GUIDE_SRC) && !file.starts_with(GUIDE_SRC) {
        return Some(format!(
            "{target}: {} is outside {GUIDE_SRC}, so the built book has no such page",
            file.display()
        ));
    }
    if let Some(anchor) = anchor
        && file.extension().is_some_and(|e| e == "md")
    {
        let known = anchors(&read(&file));
        if !known.contains(anchor) {
            let known: Vec<&str> = known.iter().map(String::as_str).collect();
            return Some(format!(
                "{target}: {} has no heading #{anchor} (it has: {})",
                file.display(),
                known.join(", ")
            ));
        }
    }
    None
}

#[test]
fn the_link_checker_finds_links_outside_code_and_makes_github_anchors() {
    let page = "\
# The paper's condition: `k` and Poincaré–Hopf

See [a](a.md#x) and ![b](fig/b.png \"title\"); `not [a](link)` and
``also `not` [a](link)``, [c](<c d.md>) [e](f(1).md).

```sh
[not](a link)
```

## Outputs
## Outputs
[r]: ref.md
";
    assert_eq!(
        links(page),
        vec![
            (3, "a.md#x".to_string()),
            (3, "fig/b.png".to_string()),
            (4, "c d.md".to_string()),
            (4, "f(1).md".to_string()),
            (12, "ref.md".to_string())
        ]
    );
    assert_eq!(
        anchors(page),
        ["the-papers-condition-k-and-poincaréhopf", "outputs", "outputs-1"].map(String::from).into()
    );
    assert_eq!(slug("Maps in tiles"), "maps-in-tiles");
    assert_eq!(slug("The `[run]` table"), "the-run-table");
    assert_eq!(slug("sweep and merge"), "sweep-and-merge");
    assert_eq!(
        normalize(Path::new("docs/guide/src/commands/../math.md")),
        Path::new("docs/guide/src/math.md")
    );
    let readme = Path::new("README.md");
    assert!(check_link(readme, "docs/guide/src/math.md#the-discrete-flow").is_none());
    assert!(check_link(readme, "docs/guide/src/math.md#no-such-heading").is_some());
    assert!(check_link(readme, "docs/guide/src/no-such-page.md").is_some());
    assert!(check_link(readme, "#no-such-heading").is_some());
    assert!(check_link(Path::new("docs/guide/src/install.md"), "../../../README.md").is_some());
}

#[test]
fn every_relative_link_and_anchor_resolves() {
    let mut broken = Vec::new();
    let mut checked = 0;
    for page in linked_pages() {
        for (line, target) in links(&read(&page)) {
            checked += 1;
            if let Some(why) = check_link(&page, &target) {
                broken.push(format!("{}:{line}: {why}", page.display()));
            }
        }
    }
    assert!(broken.is_empty(), "{} broken link(s):\n{}", broken.len(), broken.join("\n"));
    assert!(checked > 100, "only {checked} links found");
}

#[test]
fn every_guide_page_is_in_the_summary_and_every_entry_exists() {
    let summary = Path::new(GUIDE_SRC).join("SUMMARY.md");
    let entries: BTreeSet<PathBuf> = links(&read(&summary))
        .into_iter()
        .map(|(line, target)| {
            assert!(!target.contains('#'), "SUMMARY.md:{line}: {target}: an entry is a page, not an anchor");
            let path = normalize(&Path::new(GUIDE_SRC).join(&target));
            assert!(path.is_file(), "SUMMARY.md:{line}: {target} does not exist");
            path
        })
        .collect();
    let pages: BTreeSet<PathBuf> = guide_pages().into_iter().filter(|p| *p != summary).collect();
    let missing: Vec<String> = pages.difference(&entries).map(|p| p.display().to_string()).collect();
    assert!(missing.is_empty(), "pages not in SUMMARY.md (mdbook would not build them): {missing:?}");
}
