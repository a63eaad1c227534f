//! Where basin maps and the equilibrium search meet: a coarse basin map whose stall clusters
//! seed the search, and the naming of a map's spurious attractors by the exact equilibria
//! they are. The search itself (`equilibria`) takes plain seed points and knows no maps.

use navfield_engine::grid::{MAX_RES, check_res};
use navfield_engine::{Backend, Grid};
use navfield_math::field::Field;
use navfield_math::flow::FlowParams;
use navfield_math::world::World;
use serde_json::{Value, json};

use crate::Result;
use crate::basin::BasinMap;
use crate::equilibria::{EquilibriumSet, SearchOptions, find_equilibria};

/// A basin-map stall cluster names the stable equilibrium within this many step sizes.
pub const MATCH_ETAS: f64 = 5.0;

/// Refuses a seed map's resolution outside `1..=MAX_RES`: the rule `basin_seed_map` applies,
/// for callers that check before choosing a backend.
pub fn check_seed_res(res: u32) -> Result<()> {
    check_res(res, MAX_RES, "the seed map's resolution (--basin-res, basin_res)")
}

/// A coarse basin map whose stall clusters seed the search: `res x res` pixels over the
/// workspace (in 3-D, the x-y plane through the target).
pub fn basin_seed_map(
    world: &World,
    field: &Field,
    flow: FlowParams,
    res: u32,
    backend: &dyn Backend,
) -> Result<BasinMap> {
    check_seed_res(res)?;
    let mut origin = [0.0; 3];
    if world.dim == 3 {
        origin.copy_from_slice(world.target.as_slice());
    }
    let (c, r) = (world.center0.as_slice(), world.radius0);
    let grid = Grid {
        origin,
        axes: (0, 1),
        u_range: (c[0] - r, c[0] + r),
        v_range: (c[1] - r, c[1] + r),
        width: res,
        height: res,
    };
    BasinMap::compute(world, *field, flow, grid, backend, &|_| {})
}

/// For each stall cluster of a basin map (`map.attractors`, in order), the index in
/// `set.equilibria` of the nearest stable spurious equilibrium within `MATCH_ETAS` step
/// sizes, or `None`.
pub fn match_attractors(map: &BasinMap, set: &EquilibriumSet) -> Vec<Option<usize>> {
    let radius = MATCH_ETAS * map.flow.eta;
    map.attractors
        .iter()
        .map(|a| {
            set.equilibria
                .iter()
                .enumerate()
                .filter(|(_, e)| e.kind.is_stable() && !e.target)
                .map(|(i, e)| {
                    (i, (0..3).map(|d| (e.position[d] - a.position[d]).powi(2)).sum::<f64>().sqrt())
                })
                .filter(|&(_, d)| d <= radius)
                .min_by(|a, b| a.1.total_cmp(&b.1))
                .map(|(i, _)| i)
        })
        .collect()
}

/// The `basin_clusters` record of an equilibrium search seeded from a basin map (`None`:
/// none): each stall cluster with the index in `set.equilibria` of the equilibrium it
/// matches (`match_attractors`), or null.
pub fn clusters_record(map: Option<&BasinMap>, matches: &[Option<usize>]) -> Value {
    map.iter()
        .flat_map(|m| m.attractors.iter().map(move |a| (m.dim, a)))
        .zip(matches)
        .map(|((dim, a), i)| json!({ "id": a.id, "position": &a.position[..dim], "pixels": a.pixels, "equilibrium": i }))
        .collect()
}

/// What naming a basin map's attractors by exact equilibria found.
#[derive(Clone, Debug)]
pub struct Naming {
    /// Each attractor's stall cluster (its agents' mean end point), in the map's order.
    pub clusters: Vec<[f64; 3]>,
    /// For each, the index in `set.equilibria` of the equilibrium it is, if one matched.
    pub matched: Vec<Option<usize>>,
    /// The search's equilibria; `None` when the map has no spurious attractor to name.
    pub set: Option<EquilibriumSet>,
}

impl Naming {
    /// For a summary: each attractor's id, stall cluster and exact position (or null).
    pub fn record(&self, map: &BasinMap) -> Value {
        let dim = map.dim;
        let attractors: Vec<Value> = map
            .attractors
            .iter()
            .zip(&self.clusters)
            .zip(&self.matched)
            .map(|((a, c), m)| {
                json!({
                    "id": a.id,
                    "stall_cluster": &c[..dim],
                    "equilibrium": m.and_then(|i| self.set.as_ref().map(|s| s.equilibria[i].position[..dim].to_vec())),
                })
            })
            .collect();
        json!({
            "rule": format!(
                "an attractor's position is the stable spurious equilibrium (navfield equilibria) within {MATCH_ETAS} step sizes of its stall cluster, else the cluster's mean end point"
            ),
            "attractors": attractors,
        })
    }
}

/// Names a basin map's spurious attractors by the exact equilibria they are: the search runs
/// with the map's stall clusters as extra seeds, and each cluster within `MATCH_ETAS` step
/// sizes of a stable spurious equilibrium takes that equilibrium's position (to about 1e-9,
/// where the cluster's mean end point is only within about eta). Unmatched clusters keep it.
pub fn name_attractors(world: &World, map: &mut BasinMap) -> Result<Naming> {
    let clusters: Vec<[f64; 3]> = map.attractors.iter().map(|a| a.position).collect();
    if clusters.is_empty() {
        return Ok(Naming { clusters, matched: Vec::new(), set: None });
    }
    let mut options = SearchOptions::for_dim(world.dim);
    options.extra_seeds = clusters.clone();
    let set = find_equilibria(world, &map.field, &options)?;
    let matched = match_attractors(map, &set);
    for (a, m) in map.attractors.iter_mut().zip(&matched) {
        if let Some(i) = m {
            a.position = set.equilibria[*i].position;
        }
    }
    Ok(Naming { clusters, matched, set: Some(set) })
}
