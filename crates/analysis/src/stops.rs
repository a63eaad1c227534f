//! Termination at known equilibria (`--stop-at-equilibria`), an extension off the paper's
//! path: before a map is run, the stable spurious equilibria of its field are located
//! (`equilibria::find_equilibria`, exact to about 1e-9 and classified by the Jacobian). The
//! stall detector needs `STALL_WINDOWS` quiet windows of `STALL_WINDOW` steps to call an agent
//! `stalled`, and in maps with large basins of spurious minima those windows are most of the
//! work; with the points known, an agent is `stalled` at the first stall checkpoint after one
//! quiet window that finds it within `min(tol, STALL_RADIUS_ETAS eta)` of one of them, where
//! the detector would say the same before the step limit (`flow::may_stop`). So a stop ends
//! early only runs that the detector would end `stalled`, and no outcome changes.
//!
//! The points reach a batch per job (`Batch::with_stops`): they depend on the world, the
//! field and k. A map made with them records them (`StopPoints::record`, the summary's and
//! manifests' `stop_at_equilibria`, null without), so a merge refuses to mix maps made with
//! and without, or with other points.

use serde_json::{Value, json};

use crate::equilibria::{SearchOptions, find_equilibria};
use crate::{Error, Result};
use navfield_math::field::Field;
use navfield_math::flow::FlowParams;
use navfield_math::world::World;

/// The known equilibria a map's agents stop at.
#[derive(Clone, Debug, PartialEq)]
pub struct StopPoints {
    /// Padded to 3-D.
    pub points: Vec<[f64; 3]>,
    /// How long the search for them took (0 for points given or read back).
    pub search_seconds: f64,
}

impl StopPoints {
    /// The points a map of `field` in `world` stops at: where `stop` says so, and where it
    /// leaves it open (`None`), for a refined map with the stall detector on, as `basin
    /// --refine` does (the measured default: BENCHMARKS.md, "Termination at known
    /// equilibria"). A stop shortens the stall detector's wait, so asking for one with the
    /// detector off is refused.
    pub fn where_asked(
        world: &World,
        field: &Field,
        flow: &FlowParams,
        stop: Option<bool>,
        refine: bool,
    ) -> Result<Option<StopPoints>> {
        if stop == Some(true) && !flow.stall {
            return Err(Error::Input(
                "stopping at known equilibria (--stop-at-equilibria) needs stall detection on: a stop only shortens the stall detector's wait"
                    .into(),
            ));
        }
        stop.unwrap_or(refine && flow.stall).then(|| StopPoints::find(world, field)).transpose()
    }

    /// The stable spurious equilibria of `field` in `world`, as `navfield equilibria` finds
    /// them (its default seeds), in its order: by distance to the target.
    pub fn find(world: &World, field: &Field) -> Result<StopPoints> {
        let set = find_equilibria(world, field, &SearchOptions::for_dim(world.dim))?;
        let points =
            set.equilibria.iter().filter(|e| e.kind.is_stable() && !e.target).map(|e| e.position).collect();
        Ok(StopPoints { points, search_seconds: set.wall_seconds })
    }

    /// What outputs record: the rule, the radius and the points (`dim` numbers each).
    pub fn record(&self, dim: usize, tol: f64) -> Value {
        let points: Vec<&[f64]> = self.points.iter().map(|p| &p[..dim]).collect();
        json!({
            "rule": "an agent is stalled at a stall checkpoint where its stall detector has counted a quiet window and would say stalled before the step limit, if it lies within min(tol, 4 eta) of one of these points; the points are the stable spurious equilibria of the field that navfield equilibria finds",
            "tol": tol,
            "points": points,
        })
    }

    /// The points of a `record` (`null`: none asked for), as a merge reads them back.
    pub fn from_record(record: &Value, dim: usize) -> Result<Option<StopPoints>> {
        if record.is_null() {
            return Ok(None);
        }
        let bad = || Error::Input(format!("stop_at_equilibria {record}: expected points of {dim} numbers"));
        let list = record.get("points").and_then(Value::as_array).ok_or_else(bad)?;
        let points = list
            .iter()
            .map(|p| {
                let v = p.as_array().filter(|v| v.len() == dim).ok_or_else(bad)?;
                let mut x = [0.0; 3];
                for (d, c) in v.iter().enumerate() {
                    x[d] = c.as_f64().ok_or_else(bad)?;
                }
                Ok(x)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Some(StopPoints { points, search_seconds: 0.0 }))
    }
}
