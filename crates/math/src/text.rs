//! User text (a world's name, a file name) as navfield shows it: control characters
//! escaped visibly, so a name cannot move the cursor, recolour the terminal or break a line
//! of a table.

use std::borrow::Cow;

/// `s` with every control character (C0, DEL, C1) written as an escape: `\x1b`, `\n`,
/// `\t`, `\u{9b}`; a backslash stays as it is. Borrowed when nothing needs escaping.
pub fn printable(s: &str) -> Cow<'_, str> {
    if !s.chars().any(char::is_control) {
        return Cow::Borrowed(s);
    }
    let mut out = String::with_capacity(s.len() + 8);
    for c in s.chars() {
        match c {
            '\n' => out.push_str("\\n"),
            '\r' => out.push_str("\\r"),
            '\t' => out.push_str("\\t"),
            c if (c as u32) < 0x80 && c.is_control() => out.push_str(&format!("\\x{:02x}", c as u32)),
            c if c.is_control() => out.push_str(&format!("\\u{{{:x}}}", c as u32)),
            c => out.push(c),
        }
    }
    Cow::Owned(out)
}

/// A path as [`printable`] shows text (lossy where it is not UTF-8).
pub fn printable_path(path: &std::path::Path) -> String {
    printable(&path.to_string_lossy()).into_owned()
}
