//! The page's files, in the binary: plain ES modules and a style sheet, no build step. The
//! build script lists `page/`.

/// `(name, contents)` of every file under `/page/`.
const FILES: &[(&str, &str)] = include!(concat!(env!("OUT_DIR"), "/page_files.rs"));

/// The file `name`, with its media type.
pub fn file(name: &str) -> Option<(&'static str, &'static str)> {
    let (_, body) = FILES.iter().find(|(n, _)| *n == name)?;
    let media = match name.rsplit_once('.').map(|(_, ext)| ext) {
        Some("html") => "text/html; charset=utf-8",
        Some("js") => "text/javascript; charset=utf-8",
        Some("css") => "text/css; charset=utf-8",
        Some("svg") => "image/svg+xml",
        _ => "text/plain; charset=utf-8",
    };
    Some((media, body))
}
