//! What made an output. Every file navfield writes records it: JSON files in their own keys,
//! CSV and `.npy` files in a JSON manifest beside them, pictures in their metadata (a PNG
//! iTXt chunk, an SVG `<metadata>` element). The record holds navfield's version, the
//! command line, the world (name, source, content hash, geometry), the field and flow
//! parameters and the backend; sweeps add theirs (`sweep::manifest`).

use serde_json::{Map, Value, json};
use sha2::{Digest, Sha256};

use navfield_math::field::Field;
use navfield_math::flow::FlowParams;
use navfield_math::world::World;

/// navfield's version, as every record states it.
pub const VERSION: &str = env!("CARGO_PKG_VERSION");

/// The SHA-256 of `bytes`, in lower-case hex.
pub fn sha256_hex(bytes: &[u8]) -> String {
    Sha256::digest(bytes).iter().map(|b| format!("{b:02x}")).collect()
}

/// The world: its name, where it was read from, the SHA-256 of its content as navfield
/// writes it back (so comments and layout do not change it) and its geometry as written.
pub fn world_record(world: &World, source: &str) -> Value {
    json!({
        "name": world.name(),
        "source": source,
        "sha256": sha256_hex(world.to_toml().as_bytes()),
        "geometry": world.spec(),
    })
}

/// The field's keys of a record, for its top level: `field` (the name), `k` and
/// `outer_barrier`.
pub fn field_record(field: &Field) -> Value {
    json!({ "field": field.kind.name(), "k": field.k, "outer_barrier": field.outer_barrier })
}

/// The flow parameters' keys of a record, for its top level: `eta`, `eps`, `max_steps`,
/// `tol` and `stall_detection`, the names merges and `--resume` compare.
pub fn flow_record(flow: &FlowParams) -> Value {
    json!({
        "eta": flow.eta,
        "eps": flow.eps,
        "max_steps": flow.max_steps,
        "tol": flow.tol,
        "stall_detection": flow.stall,
    })
}

/// A record under construction: `navfield` (the version), `output` (what the file is) and
/// `command` (the command line, when there is one) first, then whatever the command adds.
#[derive(Clone, Debug)]
pub struct Provenance {
    map: Map<String, Value>,
}

impl Provenance {
    /// A record of `output` (what the file is, e.g. `basin tile`) made by the command line
    /// `command`, as given (`None` where there is none, as for the Python package).
    pub fn new(output: &str, command: Option<&[String]>) -> Provenance {
        let mut map = Map::new();
        map.insert("navfield".into(), VERSION.into());
        map.insert("output".into(), output.into());
        if let Some(c) = command {
            map.insert("command".into(), c.into());
        }
        Provenance { map }
    }

    /// Adds `key`; a later value replaces an earlier one.
    pub fn with(mut self, key: &str, value: impl Into<Value>) -> Provenance {
        self.map.insert(key.into(), value.into());
        self
    }

    /// Adds every key of a JSON object.
    pub fn extend(mut self, object: Value) -> Provenance {
        if let Value::Object(m) = object {
            self.map.extend(m);
        }
        self
    }

    /// The record as a JSON object, its keys in the order they were first added.
    pub fn value(&self) -> Value {
        Value::Object(self.map.clone())
    }
}

/// The record of a command's run of one field over one world: version, command line, world,
/// field and flow parameters, backend.
pub fn run_record(
    output: &str,
    command: Option<&[String]>,
    world: (&World, &str),
    field: &Field,
    flow: Option<&FlowParams>,
    backend: &dyn navfield_engine::Backend,
) -> Provenance {
    let mut p = Provenance::new(output, command)
        .with("world", world_record(world.0, world.1))
        .extend(field_record(field));
    if let Some(flow) = flow {
        p = p.extend(flow_record(flow));
    }
    p.with("backend", backend.name()).with("backend_identity", backend.identity())
}

/// `svg` with `record` in a `<metadata>` element after the opening `<svg ...>` tag.
pub fn svg_with_metadata(svg: &str, record: &Value) -> String {
    let text = record.to_string().replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;");
    let Some(start) = svg.find("<svg") else { return svg.to_string() };
    let Some(end) = svg[start..].find('>') else { return svg.to_string() };
    let at = start + end + 1;
    format!("{}\n<metadata id=\"navfield-provenance\">{text}</metadata>{}", &svg[..at], &svg[at..])
}
