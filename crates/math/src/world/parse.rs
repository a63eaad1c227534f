//! TOML text to a `WorldSpec`. A type error names the table it is in (`[workspace]`,
//! `[[obstacles]] 2`) and the key, found by following the deserializer's path, and the common
//! slips (a key in the wrong case, `rotation = 30.0` for an angle) get a hint.

use serde_path_to_error::Segment;

use super::WorldError;
use super::spec::WorldSpec;

/// Parses TOML into a spec, with the error's position as line and column.
pub fn parse_spec(text: &str) -> Result<WorldSpec, WorldError> {
    let de = toml::Deserializer::parse(text).map_err(|e| syntax(text, &e, None, None))?;
    serde_path_to_error::deserialize(de).map_err(|e| {
        let inner_message = e.inner().message().to_string();
        // An unknown key ends the path; the table is the one it was found in.
        let unknown = inner_message.starts_with("unknown field");
        let segments: Vec<&Segment> = e.path().iter().collect();
        let segments = if unknown { &segments[..segments.len().saturating_sub(1)] } else { &segments[..] };
        let (table, key) = locate(segments);
        let inner = e.into_inner();
        let hint = hint(&table, key.as_deref(), inner.message());
        let message = match &key {
            Some(key) => format!("{key}: {}", inner.message().trim()),
            None => inner.message().trim().to_string(),
        };
        let message = match hint {
            Some(hint) => format!("{message} ({hint})"),
            None => message,
        };
        syntax(text, &inner, Some(table.label()), Some(message))
    })
}

fn syntax(text: &str, e: &toml::de::Error, table: Option<String>, message: Option<String>) -> WorldError {
    let (line, column) = e
        .span()
        .map(|s| {
            let before = &text[..floor_char_boundary(text, s.start)];
            let line = before.matches('\n').count() + 1;
            let line_start = before.rfind('\n').map_or(0, |p| p + 1);
            let column = before[line_start..].chars().count() + 1;
            (line, column)
        })
        .unwrap_or((0, 0));
    let message = message.unwrap_or_else(|| e.message().trim().to_string());
    WorldError::Syntax { line, column, table, message }
}

/// The largest char boundary of `text` at or before `i`.
fn floor_char_boundary(text: &str, i: usize) -> usize {
    (0..=i.min(text.len())).rev().find(|&b| text.is_char_boundary(b)).unwrap_or(0)
}

/// The table of the world file a deserializer path lies in.
#[derive(Clone, Debug, PartialEq)]
enum Table {
    Top,
    Named(String),
    Obstacle(usize),
    /// `obstacles` itself, not one of its entries (e.g. `[obstacles]` written as one table).
    Obstacles,
}

impl Table {
    fn label(&self) -> String {
        match self {
            Table::Top => "top level".into(),
            Table::Named(name) => format!("[{name}]"),
            Table::Obstacle(i) => format!("[[obstacles]] {i}"),
            Table::Obstacles => "obstacles".into(),
        }
    }

    /// The keys the table takes, for "did you mean" hints.
    fn fields(&self) -> &'static [&'static str] {
        match self {
            Table::Top => &["name", "workspace", "potential", "obstacles", "run"],
            Table::Named(name) => match name.as_str() {
                "workspace" => &["center", "radius"],
                "potential" => &["target", "Q"],
                "run" => &["field", "outer_barrier", "k", "eta", "eps", "max_steps", "tol", "stall", "start"],
                _ => &[],
            },
            Table::Obstacle(_) => &["center", "A", "r", "semi_axes", "rotation_deg", "rotation"],
            Table::Obstacles => &[],
        }
    }
}

/// Splits a path such as `obstacles[2].A[0][1]` into its table and the rest (`A[0][1]`).
fn locate(segments: &[&Segment]) -> (Table, Option<String>) {
    let (table, rest) = match segments {
        [Segment::Map { key }, Segment::Seq { index }, rest @ ..] if key == "obstacles" => {
            (Table::Obstacle(*index), rest)
        }
        [Segment::Map { key }, rest @ ..] if key == "obstacles" => (Table::Obstacles, rest),
        [Segment::Map { key }, rest @ ..] if key != "name" => (Table::Named(key.clone()), rest),
        rest => (Table::Top, rest),
    };
    let mut key = String::new();
    for s in rest {
        match s {
            Segment::Map { key: k } if key.is_empty() => key.push_str(k),
            Segment::Map { key: k } => {
                key.push('.');
                key.push_str(k);
            }
            Segment::Seq { index } => key.push_str(&format!("[{index}]")),
            Segment::Enum { .. } | Segment::Unknown => {}
        }
    }
    (table, (!key.is_empty()).then_some(key))
}

/// A hint for the slips a person makes writing a world by hand, where one is cheap.
fn hint(table: &Table, key: Option<&str>, message: &str) -> Option<String> {
    if let Some(unknown) = message.strip_prefix("unknown field `").and_then(|m| m.split('`').next()) {
        return unknown_key_hint(table, unknown);
    }
    let a_number =
        message.starts_with("invalid type: floating point") || message.starts_with("invalid type: integer");
    let head = key.map(|k| k.split('[').next().unwrap_or(k));
    match (table, head) {
        (Table::Obstacle(_), Some("rotation")) if a_number => Some(
            "an angle is written rotation_deg = <degrees> (2-D); rotation is a 3x3 matrix of orthonormal rows (3-D)"
                .into(),
        ),
        (_, Some(m @ ("A" | "Q" | "rotation"))) if a_number => {
            Some(format!("{m} is a matrix, one array per row, e.g. [[1.0, 0.0], [0.0, 1.0]]"))
        }
        (Table::Named(t), Some("max_steps")) if t == "run" && message.starts_with("invalid type: floating point") => {
            Some("max_steps is a whole number, e.g. 50000".into())
        }
        (Table::Obstacles, None) if message.starts_with("invalid type: map") => {
            Some("obstacles are an array of tables: write [[obstacles]] before each one".into())
        }
        _ => None,
    }
}

fn unknown_key_hint(table: &Table, unknown: &str) -> Option<String> {
    let fields = table.fields();
    if let Some(f) = fields.iter().find(|f| f.eq_ignore_ascii_case(unknown)) {
        return Some(format!("did you mean `{f}`? keys are case-sensitive"));
    }
    let alias = match (table, unknown) {
        (_, "centre") => "center",
        (Table::Top, "obstacle") => "[[obstacles]]",
        (Table::Named(t), "r") if t == "workspace" => "radius",
        (Table::Obstacle(_), "radius") => "r",
        (Table::Obstacle(_), "axes" | "semiaxes" | "semi-axes" | "semi_axis") => "semi_axes",
        (Table::Obstacle(_), "angle" | "theta" | "rotation_degrees" | "angle_deg") => "rotation_deg",
        (Table::Named(t), "goal" | "x_star") if t == "potential" => "target",
        _ => return None,
    };
    Some(format!("did you mean `{alias}`?"))
}
