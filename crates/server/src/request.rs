//! A request's JSON body: the world, the run parameters and the view, read by the rules the
//! command line uses (`RunSpec::resolve`, `view_grid`), with the explorer's caps on top.

use navfield_files::{Error, Result};
use navfield_math::text::printable;
use navfield_math::world::{RunSpec, WorldSpec};
use navfield_math::{Field, FlowParams, World};
use serde_json::{Map, Value};

/// The largest request body: a world of thousands of obstacles fits many times over.
pub const MAX_BODY_BYTES: usize = 1 << 20;
/// The largest side of a map or field picture the explorer computes (the command line goes to
/// 8192, whose maps take minutes and gigabytes).
pub const MAX_RES: u32 = 1024;
/// The largest k a request may ask for: the slider ends at 200; the command line has no cap.
pub const MAX_K: f64 = 1000.0;
/// The most values of k one continuation scans.
pub const MAX_KS: usize = 400;
/// The largest side of a continuation's basin maps.
pub const MAX_CONTINUE_RES: u32 = 128;
/// The most starts of one trajectory request.
pub const MAX_STARTS: usize = 64;
/// The largest step budget of one agent.
pub const MAX_STEPS: u32 = 200_000;
/// The largest seed grid and seed map of an equilibrium search.
pub const MAX_SEED_GRID: u32 = 128;

/// The caps, as `/api/start` reports them to the page.
pub fn limits() -> Value {
    serde_json::json!({
        "body_bytes": MAX_BODY_BYTES,
        "res_max": MAX_RES,
        "k_max": MAX_K,
        "ks_max": MAX_KS,
        "continue_res_max": MAX_CONTINUE_RES,
        "starts_max": MAX_STARTS,
        "max_steps_max": MAX_STEPS,
        "grid_max": MAX_SEED_GRID,
    })
}

/// The keys every compute endpoint reads.
const COMMON: [&str; 12] = [
    "world",
    "field",
    "outer_barrier",
    "k",
    "eta",
    "eps",
    "max_steps",
    "tol",
    "stall",
    "slice",
    "box",
    "channel",
];

/// The run keys: those of a world's `[run]` table that a request may set.
const RUN: [&str; 8] = ["field", "outer_barrier", "k", "eta", "eps", "max_steps", "tol", "stall"];

/// One request's body, its keys checked against what the endpoint reads.
pub struct Request {
    body: Map<String, Value>,
}

impl Request {
    /// Parses `bytes` as a JSON object whose keys are the common ones or `own`; an unknown key
    /// is refused, naming those there are, so that a misspelt one never goes unnoticed.
    pub fn parse(bytes: &[u8], endpoint: &str, own: &[&str]) -> Result<Request> {
        let value: Value = serde_json::from_slice(bytes)
            .map_err(|e| Error::input(format!("the request body is not JSON: {e}")))?;
        let Value::Object(body) = value else {
            return Err(Error::input("the request body must be a JSON object"));
        };
        if let Some(key) = body.keys().find(|k| !COMMON.contains(&k.as_str()) && !own.contains(&k.as_str())) {
            let mut known: Vec<&str> = COMMON.iter().chain(own).copied().collect();
            known.sort_unstable();
            return Err(Error::input(format!(
                "unknown key '{}' for {endpoint} (it reads {})",
                printable(key),
                known.join(", ")
            )));
        }
        Ok(Request { body })
    }

    /// The channel whose newer requests end this one (`None`: none does).
    pub fn channel(&self) -> Result<Option<String>> {
        let Some(c) = self.string("channel")? else { return Ok(None) };
        if c.len() > 64 {
            return Err(Error::input("channel: at most 64 characters"));
        }
        Ok(Some(c))
    }

    /// The world: TOML text, or a JSON object of the world format's tables. Validated as
    /// `navfield check` validates a file, its errors naming `world`.
    pub fn world(&self) -> Result<World> {
        let world = |r: std::result::Result<World, navfield_math::world::WorldError>| {
            r.map_err(|error| Error::World { file: "world".into(), error })
        };
        match self.body.get("world") {
            Some(Value::String(text)) => world(World::from_toml(text)),
            Some(v @ Value::Object(_)) => {
                let spec: WorldSpec = serde_json::from_value(v.clone())
                    .map_err(|e| Error::input(format!("world: not a world in the world format: {e}")))?;
                world(World::from_spec(spec))
            }
            Some(_) => {
                Err(Error::input("world: expected the world's TOML text or a JSON object of its tables"))
            }
            None => {
                Err(Error::input("world: missing (the world's TOML text, or a JSON object of its tables)"))
            }
        }
    }

    /// The field and flow: the request's run keys over the world's `[run]` table, over the
    /// defaults, as the command line's flags (`RunSpec::resolve`), then the explorer's caps.
    pub fn run(&self, world: &World) -> Result<(Field, FlowParams)> {
        self.run_with_k(world, None)
    }

    /// `run` with k set to `k` where it is given (a continuation's first value).
    pub fn run_with_k(&self, world: &World, k: Option<f64>) -> Result<(Field, FlowParams)> {
        let given: Map<String, Value> =
            RUN.iter().filter_map(|&k| self.body.get(k).map(|v| (k.to_string(), v.clone()))).collect();
        let mut given: RunSpec = serde_json::from_value(Value::Object(given))
            .map_err(|e| Error::input(format!("the run parameters: {e}")))?;
        if k.is_some() {
            given.k = k;
        }
        let (field, flow) = world.run_defaults().resolve(&given)?;
        if field.k > MAX_K {
            return Err(Error::input(format!(
                "k = {}: the explorer takes k up to {MAX_K} (navfield's commands take any)",
                navfield_math::numbers::fmt(field.k)
            )));
        }
        if flow.max_steps > MAX_STEPS {
            return Err(Error::input(format!(
                "max_steps = {}: the explorer takes at most {MAX_STEPS}",
                flow.max_steps
            )));
        }
        Ok((field, flow))
    }

    /// The picture's grid: `res` x `res` pixels (`default` when absent, at most `max`) over
    /// the box and slice asked for, as `--res`, `--box` and `--slice` place it.
    pub fn grid(&self, world: &World, default: u32, max: u32) -> Result<navfield_engine::grid::Grid> {
        let res = self.whole("res", 1, max)?.unwrap_or(default);
        let bbox = match self.body.get("box") {
            None | Some(Value::Null) => None,
            Some(v) => {
                let b: [f64; 4] = serde_json::from_value(v.clone())
                    .map_err(|_| Error::input("box: expected [xmin, xmax, ymin, ymax]"))?;
                if !(b.iter().all(|x| x.is_finite()) && b[0] < b[1] && b[2] < b[3]) {
                    return Err(Error::input(
                        "box: expected [xmin, xmax, ymin, ymax] with xmin < xmax and ymin < ymax",
                    ));
                }
                Some(b)
            }
        };
        navfield_files::view::view_grid(world, (res, res), bbox, self.string("slice")?.as_deref())
    }

    /// Key `key` as a whole number in `lo..=hi`, if present.
    pub fn whole(&self, key: &str, lo: u32, hi: u32) -> Result<Option<u32>> {
        match self.body.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => match v.as_u64() {
                Some(n) if (u64::from(lo)..=u64::from(hi)).contains(&n) => Ok(Some(n as u32)),
                _ => Err(Error::input(format!("{key}: expected a whole number from {lo} to {hi}, got {v}"))),
            },
        }
    }

    /// Key `key` as true or false, if present.
    pub fn flag(&self, key: &str) -> Result<Option<bool>> {
        match self.body.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::Bool(b)) => Ok(Some(*b)),
            Some(v) => Err(Error::input(format!("{key}: expected true or false, got {v}"))),
        }
    }

    /// Key `key` as a finite number, if present.
    pub fn number(&self, key: &str) -> Result<Option<f64>> {
        match self.body.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(v) => match v.as_f64() {
                Some(x) if x.is_finite() => Ok(Some(x)),
                _ => Err(Error::input(format!("{key}: expected a number, got {v}"))),
            },
        }
    }

    /// Key `key` as a string, if present.
    pub fn string(&self, key: &str) -> Result<Option<String>> {
        match self.body.get(key) {
            None | Some(Value::Null) => Ok(None),
            Some(Value::String(s)) => Ok(Some(s.clone())),
            Some(v) => Err(Error::input(format!("{key}: expected a string, got {v}"))),
        }
    }

    /// Key `key` as it was sent.
    pub fn raw(&self, key: &str) -> Option<&Value> {
        self.body.get(key).filter(|v| !v.is_null())
    }

    /// Key `key` as a point of the world's dimension.
    pub fn point(&self, v: &Value, key: &str, dim: usize) -> Result<Vec<f64>> {
        let p: Vec<f64> = serde_json::from_value(v.clone())
            .map_err(|_| Error::input(format!("{key}: expected a point [x, y] or [x, y, z]")))?;
        if p.len() != dim || !p.iter().all(|x| x.is_finite()) {
            return Err(Error::input(format!(
                "{key}: expected {dim} finite coordinates, the world is {dim}-D"
            )));
        }
        Ok(p)
    }
}
