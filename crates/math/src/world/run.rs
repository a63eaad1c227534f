//! A run's field and flow parameters from the values a caller gives (command-line flags, the
//! Python bindings' keywords) over a world's `[run]` table: a given value wins over the
//! table, the table over the built-in default.

use super::spec::RunSpec;
use crate::error::{InputError, Result};
use crate::field::{Field, FieldKind};
use crate::flow::FlowParams;

impl RunSpec {
    /// The field and flow for `given` over this `[run]` table; `given.start` is not used.
    /// Stall detection is on unless either turns it off.
    pub fn resolve(&self, given: &RunSpec) -> Result<(Field, FlowParams)> {
        let kind: FieldKind = given
            .field
            .or(self.field)
            .ok_or_else(|| InputError("no field: pass --field navigation|corrected".into()))?;
        let k = given.k.or(self.k).ok_or_else(|| InputError("no k: pass --k K".into()))?;
        if !(k.is_finite() && k > 0.0) {
            return Err(InputError(format!("--k must be a positive number, found {k}")));
        }
        let outer = given.outer_barrier.or(self.outer_barrier);
        let defaults = FlowParams::default();
        let eta = given.eta.or(self.eta).unwrap_or(defaults.eta);
        let flow = FlowParams {
            eta,
            eps: given.eps.or(self.eps).unwrap_or(defaults.eps),
            max_steps: given.max_steps.or(self.max_steps).unwrap_or(defaults.max_steps),
            tol: given.tol.or(self.tol).unwrap_or(eta),
            stall: given.stall.unwrap_or(true) && self.stall.unwrap_or(true),
        };
        if let Some(problem) = flow.problem() {
            return Err(InputError(problem));
        }
        Ok((Field::new(kind, outer, k), flow))
    }
}
