//! Equilibria followed across a range of k (`navfield continue`): each equilibrium keeps one
//! id over the range, births and deaths (where a branch appears or ends, a saddle-node) are
//! located by bisection in k, and the critical k above which the target is the only stable
//! equilibrium is found by bisection between the scanned values.
//!
//! At each scanned k every branch alive at the previous k is continued by Newton's method in
//! substeps of k (each substep short enough that the zero moves little and keeps its number
//! of unstable directions, so it stays on its branch), and a full search
//! (`equilibria::find_equilibria`, seeded also with the continued points) catches new ones.
//! A zero of the search that no branch reached is a birth; a branch that cannot be continued
//! is a death.

use serde_json::{Value, json};

use crate::attractors::{basin_seed_map, seed_clusters};
use crate::basin::BasinMap;
use crate::ends::Ends;
use crate::equilibria::{
    Kind, STEP_TOL, SearchOptions, classify, eigenvalues, find_equilibria, h_and_jacobian, newton_step,
};
use crate::{Error, Result};
use navfield_engine::Backend;
use navfield_math::field::{Field, Scene};
use navfield_math::flow::{FlowParams, Outcome};
use navfield_math::numbers::{fmt, fmt_sig};
use navfield_math::run_range::k_problem;
use navfield_math::world::World;

/// Births, deaths and the critical k are located to this relative width in k.
pub const K_RTOL: f64 = 1e-3;
/// The most values of k one continuation scans.
pub const MAX_K_VALUES: usize = navfield_math::numbers::MAX_VALUES;
/// The most pixels a side of a continuation's basin maps (one per k).
pub const MAX_RES: u32 = 4096;
/// A continuation substep may move the zero at most this fraction of the workspace radius.
const MAX_JUMP: f64 = 0.02;
/// Substeps of k shorter than this fraction of k give up: the branch ends there.
const MIN_SUBSTEP: f64 = 1e-6;
/// Newton iterations per substep, at most.
const NEWTON_ITERATIONS: usize = 40;
/// A continued zero within this times the workspace radius of a searched one is the same.
const SAME_TOL: f64 = 1e-6;

/// Plain Newton from `x` (no damping: the start is next to the zero, and the nearest zero is
/// the one wanted). `None` when it leaves free space, jumps more than `jump`, or does not
/// converge.
pub(crate) fn newton_near(x: &[f64], scene: &Scene, field: &Field, jump: f64) -> Option<Vec<f64>> {
    let tol = STEP_TOL * scene.radius0_sq.sqrt().max(1.0);
    let start = nalgebra::DVector::from_column_slice(x);
    let mut y = start.clone();
    for _ in 0..NEWTON_ITERATIONS {
        let (h, j, _) = h_and_jacobian(y.as_slice(), scene, field)?;
        let step = newton_step(&h, &j)?;
        y += &step;
        if (&y - &start).norm() > jump {
            return None;
        }
        if step.norm() < tol {
            return h_and_jacobian(y.as_slice(), scene, field).map(|_| y.as_slice().to_vec());
        }
    }
    None
}

/// The number of unstable directions of the zero `x`, with its type.
pub(crate) fn kind_at(x: &[f64], scene: &Scene, field: &Field) -> Option<(Kind, usize)> {
    let (_, j, _) = h_and_jacobian(x, scene, field)?;
    Some(classify(&eigenvalues(&j)))
}

/// Follows the zero `x` (at `from.k`) to `k`, in substeps halved until each converges near
/// the previous point with the same number of unstable directions. `None` when a substep
/// below `MIN_SUBSTEP` relative fails: the branch ends before `k`.
pub fn continue_zero(x: &[f64], scene: &Scene, from: &Field, k: f64) -> Option<Vec<f64>> {
    let jump = MAX_JUMP * scene.radius0_sq.sqrt();
    let (_, u0) = kind_at(x, scene, from)?;
    let mut at = (from.k, x.to_vec());
    let mut dk = k - from.k;
    while at.0 != k {
        let next = if (k - at.0).abs() <= dk.abs() { k } else { at.0 + dk };
        let field = Field { k: next, ..*from };
        let step = newton_near(&at.1, scene, &field, jump).filter(|y| {
            kind_at(y, scene, &field).is_some_and(|(kind, u)| u == u0 && kind != Kind::Degenerate)
        });
        match step {
            Some(y) => {
                at = (next, y);
                // Grow again after a success, up to the whole way.
                dk *= 2.0;
            }
            None => {
                dk *= 0.5;
                if dk.abs() < MIN_SUBSTEP * at.0.abs().max(1e-12) {
                    return None;
                }
            }
        }
    }
    Some(at.1)
}

/// Where a branch alive at `(lo, x)` ends before `hi`, by bisection to `K_RTOL`: the last k
/// it reaches, and its position there.
fn bisect_end(x: &[f64], scene: &Scene, field: &Field, lo: f64, hi: f64) -> (f64, Vec<f64>) {
    let (mut lo, mut hi, mut x) = (lo, hi, x.to_vec());
    while (hi - lo).abs() > K_RTOL * lo.abs().min(hi.abs()) {
        let mid = 0.5 * (lo + hi);
        match continue_zero(&x, scene, &Field { k: lo, ..*field }, mid) {
            Some(y) => {
                lo = mid;
                x = y;
            }
            None => hi = mid,
        }
    }
    (lo, x)
}

/// One equilibrium branch, followed over k.
#[derive(Clone, Debug, PartialEq)]
pub struct Branch {
    /// 0 for the target, 1, 2, ... in order of appearance.
    pub id: u32,
    /// Whether this is the target's branch (id 0): the target is an equilibrium at every k.
    pub target: bool,
    /// Where the branch begins: `None` when it exists at the first scanned k, else the
    /// bisected k of its birth.
    pub born: Option<f64>,
    /// Where it ends: `None` when it reaches the last scanned k, else the bisected k of its
    /// death.
    pub died: Option<f64>,
    /// Its number of unstable directions, the same all along (a branch whose `u` would change
    /// ends there): 0 for a stable equilibrium.
    pub unstable: usize,
    /// Its position, type and `u` at each scanned k where it exists: (index into `ks`, ...).
    pub points: Vec<BranchPoint>,
}

/// A branch at one of the scanned values of k where it exists.
#[derive(Clone, Debug, PartialEq)]
pub struct BranchPoint {
    /// The k, as an index into `Continuation::ks`.
    pub k_index: usize,
    /// The zero of the field there, padded to 3-D.
    pub position: [f64; 3],
    /// Its type there, from the Jacobian's eigenvalues; `Kind::Degenerate` also where they
    /// could not be computed.
    pub kind: Kind,
    /// `u`, its number of unstable directions (eigenvalues with positive real part).
    /// Continuation keeps it from one scanned k to the next: a branch whose `u` would
    /// change ends there.
    pub unstable: usize,
    /// With a basin map: the fraction of free pixels in this equilibrium's basin, its
    /// trapped pixels attributed by `ends` (stable equilibria only).
    pub basin_fraction: Option<f64>,
}

/// The critical k: the smallest k above which the only stable equilibrium in free space is
/// the target, within the scanned range.
#[derive(Clone, Debug, PartialEq)]
pub enum CriticalK {
    /// Bisected between two scanned values.
    At(f64),
    /// Already at the first scanned k.
    AtOrBelow(f64),
    /// A spurious stable equilibrium remains at the last scanned k.
    NoneUpTo(f64),
}

/// The result of a continuation.
#[derive(Clone, Debug)]
pub struct Continuation {
    /// The world's dimension: how many coordinates of each position count.
    pub dim: usize,
    /// The scanned values of k, positive and increasing, as given.
    pub ks: Vec<f64>,
    /// Every branch met over the range, indexed by id: the target's first, then the others
    /// in order of appearance.
    pub branches: Vec<Branch>,
    /// k*, the smallest k above which the target is the only stable equilibrium, as far as
    /// the scanned range tells.
    pub critical_k: CriticalK,
    /// With a basin map per k: the fraction of free pixels lost through the workspace
    /// boundary at each k.
    pub boundary_fractions: Option<Vec<f64>>,
    /// The fraction lost through the boundary on a basin map at the critical k (where one was
    /// computed: the corrected field without the outer barrier).
    pub boundary_at_critical: Option<f64>,
    /// With a basin map per k: for each pair of consecutive scanned values, where the starts
    /// of each basin at the lower k lie at the higher.
    pub tipping: Option<Vec<Tipping>>,
    /// How the branches were found.
    pub method: Method,
    /// Wall-clock seconds of the whole continuation: searches, continuation, bisections and
    /// basin maps.
    pub wall_seconds: f64,
}

/// How a continuation found its branches.
#[derive(Clone, Debug, PartialEq)]
pub enum Method {
    /// Read off the equilibrium curves traced over every k at once (`curves`), checked
    /// against full searches at the first and the last k.
    Curves,
    /// A full search at every scanned k, branches continued between them; with why the
    /// curves were not used.
    Scan(String),
}

impl Method {
    /// As the JSON writes it.
    pub fn name(&self) -> &'static str {
        match self {
            Method::Curves => "traced curves",
            Method::Scan(_) => "search at every k",
        }
    }
}

/// A basin of a continuation's maps: a stable branch's, or an outcome's for the pixels in
/// no attractor's basin (a collision, a saddle's stable manifold, an unexplained trap).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Basin {
    /// The basin of the stable equilibrium on this branch (its id).
    Branch(u32),
    /// The pixels with this outcome that lie in no attractor's basin.
    Outcome(Outcome),
}

impl Basin {
    /// As the CSV and JSON write it: the branch id, or the outcome's name.
    pub fn name(&self) -> String {
        match self {
            Basin::Branch(id) => id.to_string(),
            Basin::Outcome(o) => o.name().to_string(),
        }
    }

    /// As the JSON writes it: the branch id as a number, the outcome's name as a string.
    pub fn to_json(&self) -> Value {
        match self {
            Basin::Branch(id) => json!(id),
            Basin::Outcome(o) => json!(o.name()),
        }
    }
}

/// Tipping between two consecutive scanned values of k: of the starts in basin `from` at
/// the lower, the share that lie in basin `to` at the higher.
#[derive(Clone, Debug, PartialEq)]
pub struct Tipping {
    /// The lower k, as an index into `Continuation::ks`; the higher is the next.
    pub k_index: usize,
    /// The basin at the lower k.
    pub from: Basin,
    /// The basin at the higher k.
    pub to: Basin,
    /// Starts (pixels) in `from` at the lower k and in `to` at the higher.
    pub pixels: usize,
    /// `pixels` over the starts in `from` at the lower k: each `from`'s shares sum to 1.
    pub probability: f64,
}

/// Each free pixel's basin (`Basin`, as a key: a branch's index in `branches` before the
/// final numbering, else `-1 - outcome code`), `None` outside the free space, on a map
/// attributed by the equilibria `zeros` (branch index, position) stand for.
fn basin_keys(map: &BasinMap, zeros: &[(usize, Vec<f64>)], target: usize, same: f64) -> Vec<Option<i64>> {
    let dim = map.dim;
    let branch_of: Vec<Option<i64>> = map
        .attractors
        .iter()
        .map(|a| zeros.iter().find(|(_, z)| dist(z, &a.position[..dim]) < same).map(|(b, _)| *b as i64))
        .collect();
    (0..map.labels.len())
        .map(|i| {
            let key = map.basin_key(i)?;
            Some(match map.attractor[i] {
                0 => target as i64,
                a if a > 0 => branch_of[a as usize - 1].unwrap_or(key),
                _ => key,
            })
        })
        .collect()
}

/// Parses `A..B:S`: k from A to B in steps of S, the steps landing on B (the one range
/// parser, `navfield_math::numbers::parse_values`, with its limit on the count).
pub fn parse_k_range(s: &str) -> std::result::Result<Vec<f64>, String> {
    let bad =
        || format!("'{s}' is not a k range: expected A..B:STEP with 0 < A < B and STEP > 0, e.g. 1..100:1");
    let (range, _) = s.split_once(':').ok_or_else(bad)?;
    let (a, b) = range.split_once("..").ok_or_else(bad)?;
    let [a, b] = [a, b].map(|v| v.trim().parse::<f64>().unwrap_or(f64::NAN));
    if s.contains(',') || !(a > 0.0 && b > a) {
        return Err(bad());
    }
    navfield_math::numbers::parse_values(s).map_err(
        |e| {
            if e == navfield_math::numbers::FORM { bad() } else { e }
        },
    )
}

fn spurious_stable_exists(world: &World, field: &Field, options: &SearchOptions) -> Result<bool> {
    let set = find_equilibria(world, field, options)?;
    Ok(set.equilibria.iter().any(|e| e.kind.is_stable() && !e.target))
}

fn boundary_fraction(map: &BasinMap) -> f64 {
    map.fractions().iter().find(|(o, _)| *o == Outcome::Boundary).map_or(0.0, |(_, f)| *f)
}

/// Refuses a resolution for a continuation's basin maps outside `1..=MAX_RES`: the rule
/// `continue_in_k` applies, for callers that check before choosing a backend.
pub fn check_res(res: u32) -> Result<()> {
    navfield_engine::grid::check_res(res, MAX_RES, "the basin maps' resolution (--res, res)")
}

/// Follows the equilibria of `field` (its k ignored) over `ks` (increasing). With `basin`,
/// a basin map per k (`res` pixels a side, the flow parameters, the backend) gives each
/// stable equilibrium's basin fraction, its trapped pixels attributed (`ends`) to the
/// equilibria found at that k, and the tipping between consecutive values of k.
pub fn continue_in_k(
    world: &World,
    field: &Field,
    ks: &[f64],
    basin: Option<(u32, FlowParams, &dyn Backend)>,
    progress: &dyn Fn(usize),
) -> Result<Continuation> {
    continue_with(world, field, ks, basin, false, progress)
}

/// `continue_in_k`, with `force_scan` making it search at every k even where the curves could
/// be traced: the reference the traced curves are tested and timed against.
pub fn continue_with(
    world: &World,
    field: &Field,
    ks: &[f64],
    basin: Option<(u32, FlowParams, &dyn Backend)>,
    force_scan: bool,
    progress: &dyn Fn(usize),
) -> Result<Continuation> {
    let started = std::time::Instant::now();
    // Finite first, so that the order test compares numbers.
    if ks.is_empty() || ks.iter().any(|k| !(k.is_finite() && *k > 0.0)) || ks.windows(2).any(|w| w[0] >= w[1])
    {
        return Err(Error::Input("the values of k must be positive and increasing".into()));
    }
    if ks.len() > MAX_K_VALUES {
        return Err(Error::Input(format!("{} values of k; at most {MAX_K_VALUES}", ks.len())));
    }
    if let Some((res, ..)) = basin {
        check_res(res)?;
    }
    let scene = Scene::from_world(world);
    // Every k before any work. The bisections for births, deaths and the critical k run
    // between scanned values, and the range rule's bound on k is a lower one, so they stay
    // inside it.
    if let Some(why) = ks.iter().find_map(|&k| k_problem(&scene, &Field { k, ..*field })) {
        return Err(Error::Input(why));
    }
    let method = match (world.dim, basin) {
        (3, _) => Method::Scan("curves are traced in 2-D only".into()),
        (_, Some(_)) => {
            Method::Scan("basin maps need a full search at every k to attribute their trapped pixels".into())
        }
        _ if force_scan => Method::Scan("asked for".into()),
        _ => match continue_by_curves(world, field, ks, &scene)? {
            Ok(mut c) => {
                c.wall_seconds = started.elapsed().as_secs_f64();
                progress(ks.len());
                return Ok(c);
            }
            Err(why) => Method::Scan(format!("the curves could not be trusted: {why}")),
        },
    };
    let dim = world.dim;
    let same = SAME_TOL * world.radius0.max(1.0);
    let options = SearchOptions::for_dim(dim);
    let mut branches: Vec<Branch> = Vec::new();
    // Alive branches: (index into `branches`, position at the previous k).
    let mut alive: Vec<(usize, Vec<f64>)> = Vec::new();
    let mut boundary = basin.map(|_| Vec::with_capacity(ks.len()));
    // (k index, from key, to key, pixels), keys as `basin_keys` makes them.
    let mut tipping: Vec<(usize, i64, i64, usize)> = Vec::new();
    let mut previous_keys: Option<Vec<Option<i64>>> = None;
    for (i, &k) in ks.iter().enumerate() {
        // A caller that can be interrupted (Ctrl-C in Python, a newer request in the
        // explorer) is asked once per k, where no backend runs to ask for it.
        navfield_engine::interrupt::check()?;
        let f = Field { k, ..*field };
        // Continue every live branch from the previous k.
        let mut continued: Vec<(usize, Vec<f64>)> = Vec::new();
        for (b, x) in &alive {
            let prev = Field { k: ks[i - 1], ..*field };
            match continue_zero(x, &scene, &prev, k) {
                Some(y) => continued.push((*b, y)),
                None => {
                    let (end, _) = bisect_end(x, &scene, &prev, ks[i - 1], k);
                    branches[*b].died = Some(end);
                }
            }
        }
        // Two branches continued onto one zero: the later one ends here.
        let mut kept: Vec<(usize, Vec<f64>)> = Vec::new();
        for (b, y) in continued {
            if kept.iter().any(|(_, z)| dist(z, &y) < same) {
                branches[b].died = Some(k);
            } else {
                kept.push((b, y));
            }
        }
        // The map first: its trapped end points seed the search, which then attributes them.
        let mut map = match basin {
            Some((res, flow, backend)) => Some(basin_seed_map(world, &f, flow, res, backend)?),
            None => None,
        };
        let mut opts = options.clone();
        opts.extra_seeds = kept.iter().map(|(_, y)| pad(y)).collect();
        if let Some(m) = &map {
            opts.extra_seeds.extend(seed_clusters(m).iter().map(|c| c.position));
        }
        let set = find_equilibria(world, &f, &opts)?;
        let mut zeros: Vec<(usize, Vec<f64>)> = kept;
        for e in &set.equilibria {
            let p = e.position[..dim].to_vec();
            if zeros.iter().any(|(_, z)| dist(z, &p) < same) {
                continue;
            }
            let id = branches.len() as u32;
            let born = if i == 0 {
                None
            } else {
                // Followed backwards, the new branch ends at its birth.
                let (start, _) = bisect_end(&p, &scene, &f, k, ks[i - 1]);
                Some(start)
            };
            branches.push(Branch {
                id,
                target: e.target,
                born,
                died: None,
                unstable: e.unstable,
                points: Vec::new(),
            });
            zeros.push((branches.len() - 1, p));
        }
        if let (Some(m), Some((_, flow, _))) = (&mut map, basin) {
            m.attribute_with(&Ends::of(world, &set, &flow));
        }
        for (b, z) in &zeros {
            let (kind, unstable) = kind_at(z, &scene, &f).unwrap_or((Kind::Degenerate, 0));
            let basin_fraction = map.as_ref().filter(|_| kind.is_stable()).map(|m| {
                if branches[*b].target {
                    return m.target_fraction();
                }
                m.attractors
                    .iter()
                    .find(|a| dist(&a.position[..dim], z) < same)
                    .map_or(0.0, |a| m.attractor_fraction(a))
            });
            branches[*b].points.push(BranchPoint {
                k_index: i,
                position: pad(z),
                kind,
                unstable,
                basin_fraction,
            });
        }
        if let (Some(list), Some(m)) = (&mut boundary, &map) {
            list.push(boundary_fraction(m));
        }
        if let Some(m) = &map {
            let target = zeros.iter().find(|(b, _)| branches[*b].target).map_or(0, |(b, _)| *b);
            let keys = basin_keys(m, &zeros, target, same);
            if let Some(prev) = &previous_keys {
                let mut counts: std::collections::BTreeMap<(i64, i64), usize> = Default::default();
                for (a, b) in prev.iter().zip(&keys) {
                    if let (Some(a), Some(b)) = (a, b) {
                        *counts.entry((*a, *b)).or_default() += 1;
                    }
                }
                tipping.extend(counts.into_iter().map(|((a, b), n)| (i - 1, a, b, n)));
            }
            previous_keys = Some(keys);
        }
        alive = zeros;
        progress(i + 1);
    }
    // The target is branch 0 whichever order the first search gave.
    branches.sort_by_key(|b| (!b.target, b.id));
    let mut id_of = vec![0u32; branches.len()];
    for (n, b) in branches.iter_mut().enumerate() {
        id_of[b.id as usize] = n as u32;
        b.id = n as u32;
    }
    let basin_of = |key: i64| -> Result<Basin> {
        if key >= 0 {
            return Ok(Basin::Branch(id_of[key as usize]));
        }
        Outcome::from_code((-1 - key) as u32)
            .map(Basin::Outcome)
            .ok_or_else(|| Error::Internal(format!("a basin key {key} of no outcome")))
    };
    let tipping = match basin {
        None => None,
        Some(_) => {
            let mut totals: std::collections::BTreeMap<(usize, i64), usize> = Default::default();
            for &(k_index, from, _, pixels) in &tipping {
                *totals.entry((k_index, from)).or_default() += pixels;
            }
            let mut rows = Vec::with_capacity(tipping.len());
            for &(k_index, from, to, pixels) in &tipping {
                let total = totals[&(k_index, from)];
                rows.push(Tipping {
                    k_index,
                    from: basin_of(from)?,
                    to: basin_of(to)?,
                    pixels,
                    probability: pixels as f64 / total as f64,
                });
            }
            rows.sort_by_key(|r| (r.k_index, r.from, r.to));
            Some(rows)
        }
    };
    let spurious_at = |i: usize| {
        branches.iter().any(|b| !b.target && b.points.iter().any(|p| p.k_index == i && p.kind.is_stable()))
    };
    let last = ks.len() - 1;
    let critical_k = if spurious_at(last) {
        CriticalK::NoneUpTo(ks[last])
    } else {
        let first_clear = (0..=last).rev().take_while(|&i| !spurious_at(i)).last().unwrap_or(last);
        if first_clear == 0 {
            CriticalK::AtOrBelow(ks[0])
        } else {
            let (mut lo, mut hi) = (ks[first_clear - 1], ks[first_clear]);
            while hi - lo > K_RTOL * lo {
                let mid = 0.5 * (lo + hi);
                if spurious_stable_exists(world, &Field { k: mid, ..*field }, &options)? {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            CriticalK::At(hi)
        }
    };
    let boundary_at_critical = match (&critical_k, basin, field.kind, field.outer_barrier) {
        (
            CriticalK::At(k) | CriticalK::AtOrBelow(k),
            Some((res, flow, backend)),
            navfield_math::FieldKind::Corrected,
            false,
        ) => Some(boundary_fraction(&basin_seed_map(world, &Field { k: *k, ..*field }, flow, res, backend)?)),
        _ => None,
    };
    Ok(Continuation {
        dim,
        ks: ks.to_vec(),
        branches,
        critical_k,
        boundary_fractions: boundary,
        boundary_at_critical,
        tipping,
        method,
        wall_seconds: started.elapsed().as_secs_f64(),
    })
}

/// The continuation read off the traced equilibrium curves (`curves`): 2-D, no basin maps.
/// The inner `Err` says why the curves cannot be trusted, and the caller scans instead.
fn continue_by_curves(
    world: &World,
    field: &Field,
    ks: &[f64],
    scene: &Scene,
) -> Result<std::result::Result<Continuation, String>> {
    let (k_first, k_last) = (ks[0], ks[ks.len() - 1]);
    let same = SAME_TOL * world.radius0.max(1.0);
    let jump = MAX_JUMP * world.radius0;
    let options = SearchOptions::for_dim(2);
    // Full searches at both ends of the range: their zeros seed the curves, and every one of
    // them must lie on a traced branch.
    let mut checks = Vec::new();
    for k in [k_first, k_last] {
        navfield_engine::interrupt::check()?;
        let set = find_equilibria(world, &Field { k, ..*field }, &options)?;
        checks.push((k, set));
    }
    let extra: Vec<[f64; 2]> = checks
        .iter()
        .flat_map(|(_, set)| {
            set.equilibria.iter().filter(|e| !e.target).map(|e| [e.position[0], e.position[1]])
        })
        .collect();
    navfield_engine::interrupt::check()?;
    let traced = match crate::curves::trace_branches(world, field, k_last, &extra) {
        Ok(b) => b,
        Err(why) => return Ok(Err(why.0)),
    };
    let target = pad(world.target.as_slice());
    let mut branches = vec![Branch {
        id: 0,
        target: true,
        born: None,
        died: None,
        unstable: 0,
        points: (0..ks.len())
            .map(|i| BranchPoint {
                k_index: i,
                position: target,
                kind: Kind::StableNode,
                unstable: 0,
                basin_fraction: None,
            })
            .collect(),
    }];
    // Each traced branch in the range, with its points at the scanned values of k inside its
    // interval, polished by Newton's method on h and keeping its u.
    let mut found: Vec<(f64, Branch)> = Vec::new();
    for b in traced.iter().filter(|b| b.k_hi > k_first && b.k_lo < k_last) {
        let mut points = Vec::new();
        for (i, &k) in ks.iter().enumerate().filter(|(_, k)| b.k_lo < **k && **k < b.k_hi) {
            let f = Field { k, ..*field };
            let Some(guess) = b.at(k, scene, field) else {
                return Ok(Err(format!("a traced branch has no point at k = {}", fmt(k))));
            };
            let Some(z) = newton_near(&guess, scene, &f, jump) else {
                return Ok(Err(format!(
                    "the point at k = {} of the traced branch over k = {}..{} (u = {}) did not converge from ({}, {})",
                    fmt(k),
                    fmt(b.k_lo),
                    fmt(b.k_hi),
                    b.unstable,
                    guess[0],
                    guess[1]
                )));
            };
            let Some((kind, unstable)) = kind_at(&z, scene, &f) else {
                return Ok(Err(format!("a traced branch's point at k = {} left free space", fmt(k))));
            };
            if unstable != b.unstable {
                return Ok(Err(format!(
                    "a traced branch's point at k = {} changed its number of unstable directions",
                    fmt(k)
                )));
            }
            points.push(BranchPoint { k_index: i, position: pad(&z), kind, unstable, basin_fraction: None });
        }
        let born = (b.k_lo > k_first).then_some(b.k_lo);
        let died = (b.k_hi < k_last).then_some(b.k_hi);
        found.push((b.k_lo, Branch { id: 0, target: false, born, died, unstable: b.unstable, points }));
    }
    // No two branches at one zero, and every zero of the checking searches on a branch.
    for (i, &k) in ks.iter().enumerate() {
        let at: Vec<&[f64; 3]> = found
            .iter()
            .flat_map(|(_, b)| b.points.iter().filter(|p| p.k_index == i).map(|p| &p.position))
            .collect();
        for (n, p) in at.iter().enumerate() {
            if let Some(q) = at[..n].iter().find(|q| dist(&p[..2], &q[..2]) < same) {
                return Ok(Err(format!(
                    "two traced branches meet at k = {}, at ({}, {}) and ({}, {})",
                    fmt(k),
                    p[0],
                    p[1],
                    q[0],
                    q[1]
                )));
            }
        }
    }
    for (k, set) in &checks {
        let i = ks.iter().position(|v| v == k).unwrap_or(0);
        for e in set.equilibria.iter().filter(|e| !e.target && e.kind != Kind::Degenerate) {
            let on_branch = found.iter().any(|(_, b)| {
                b.points.iter().any(|p| p.k_index == i && dist(&p.position[..2], &e.position[..2]) < same)
            });
            if !on_branch {
                return Ok(Err(format!(
                    "the search at k = {} found an equilibrium at ({}, {}) on no traced branch",
                    fmt(*k),
                    e.position[0],
                    e.position[1]
                )));
            }
        }
    }
    // Ids in order of appearance: first scanned k, then as a search orders equilibria (stable,
    // saddles by u, unstable), then by distance to the target there.
    let rank = |b: &Branch| {
        let first = b.points.first();
        let index = first.map_or(ks.partition_point(|k| *k < b.born.unwrap_or(0.0)), |p| p.k_index);
        let (stable, unstable, distance) = first.map_or((true, 0, 0.0), |p| {
            (p.kind.is_stable(), p.unstable, dist(&p.position[..2], &target[..2]))
        });
        (index, !stable, unstable, distance)
    };
    found.sort_by(|(ka, a), (kb, b)| {
        let (ra, rb) = (rank(a), rank(b));
        (ra.0, ra.1, ra.2).cmp(&(rb.0, rb.1, rb.2)).then(ra.3.total_cmp(&rb.3)).then(ka.total_cmp(kb))
    });
    for (n, (_, mut b)) in found.into_iter().enumerate() {
        b.id = n as u32 + 1;
        branches.push(b);
    }
    // k*: the largest k at which a spurious stable branch exists in the range.
    let stable_ends: Vec<f64> = traced
        .iter()
        .filter(|b| b.unstable == 0 && b.k_hi > k_first && b.k_lo < k_last)
        .map(|b| b.k_hi)
        .collect();
    let critical_k =
        match stable_ends.iter().copied().fold(None, |m: Option<f64>, k| Some(m.map_or(k, |m| m.max(k)))) {
            None => CriticalK::AtOrBelow(k_first),
            Some(k) if k >= k_last => CriticalK::NoneUpTo(k_last),
            Some(k) => CriticalK::At(k),
        };
    Ok(Ok(Continuation {
        dim: 2,
        ks: ks.to_vec(),
        branches,
        critical_k,
        boundary_fractions: None,
        boundary_at_critical: None,
        tipping: None,
        method: Method::Curves,
        wall_seconds: 0.0,
    }))
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).powi(2)).sum::<f64>().sqrt()
}

fn pad(x: &[f64]) -> [f64; 3] {
    let mut p = [0.0; 3];
    p[..x.len()].copy_from_slice(x);
    p
}

impl CriticalK {
    /// One line for people.
    pub fn describe(&self) -> String {
        match self {
            CriticalK::At(k) => format!("k* = {} (to {K_RTOL} relative or better)", fmt_sig(*k, 6)),
            CriticalK::AtOrBelow(k) => {
                format!("k* <= {}: the target is the only stable equilibrium over the whole range", fmt(*k))
            }
            CriticalK::NoneUpTo(k) => {
                format!("none up to k_max = {}: a spurious stable equilibrium remains there", fmt(*k))
            }
        }
    }

    fn to_json(&self) -> Value {
        match self {
            CriticalK::At(k) => json!({ "k_star": k, "status": "found" }),
            CriticalK::AtOrBelow(k) => json!({ "k_star": k, "status": "at or below the first k" }),
            CriticalK::NoneUpTo(k) => {
                json!({ "k_star": null, "status": format!("none up to k_max = {}", fmt(*k)) })
            }
        }
    }
}

impl Continuation {
    /// The windows of spurious stability: the maximal intervals of k, within the scanned
    /// range, where some stable equilibrium other than the target exists, from the births and
    /// deaths of the stable branches. A window open at the first or the last scanned k is cut
    /// there. k* is the end of the last window (`critical_k`).
    pub fn spurious_windows(&self) -> Vec<[f64; 2]> {
        let mut windows: Vec<[f64; 2]> = Vec::new();
        for (k, before, after) in self.spurious_counts() {
            if before == 0 && after > 0 {
                windows.push([k, f64::NAN]);
            } else if before > 0 && after == 0 {
                windows.last_mut().expect("a window is open")[1] = k;
            }
        }
        windows
    }

    /// The values of k, above the first scanned one, where the number of spurious stable
    /// equilibria rises: a birth, or a branch that turns stable, not matched by a death at the
    /// same k. The count is monotone in k (it never rises) exactly where this is empty.
    pub fn spurious_rises(&self) -> Vec<f64> {
        self.spurious_counts()
            .into_iter()
            .filter(|&(k, b, a)| a > b && k > self.ks[0])
            .map(|(k, ..)| k)
            .collect()
    }

    /// The number of spurious stable branches just before and just after each k, within the
    /// scanned range, where a branch begins or ends, in order of k: the births and deaths at
    /// one k taken together, so that a death and a birth there change nothing.
    fn spurious_counts(&self) -> Vec<(f64, isize, isize)> {
        let (first, last) = (self.ks[0], self.ks[self.ks.len() - 1]);
        let mut events: Vec<(f64, isize)> = Vec::new();
        for b in self.branches.iter().filter(|b| !b.target && b.unstable == 0) {
            let (lo, hi) = (b.born.unwrap_or(first).max(first), b.died.unwrap_or(last).min(last));
            if lo < hi {
                events.push((lo, 1));
                events.push((hi, -1));
            }
        }
        events.sort_by(|a, b| a.0.total_cmp(&b.0));
        let mut counts: Vec<(f64, isize, isize)> = Vec::new();
        let mut count = 0;
        for (k, step) in events {
            match counts.last_mut() {
                Some(c) if c.0 == k => c.2 += step,
                _ => counts.push((k, count, count + step)),
            }
            count = counts.last().expect("just pushed").2;
        }
        counts
    }

    /// CSV rows `k,id,type,unstable,target,x,y[,z],basin_fraction` with their header.
    pub fn write_csv(&self, w: &mut dyn std::io::Write) -> std::io::Result<()> {
        let axes = ["x", "y", "z"][..self.dim].join(",");
        writeln!(w, "k,id,type,unstable,target,{axes},basin_fraction")?;
        for (i, k) in self.ks.iter().enumerate() {
            for b in &self.branches {
                for p in b.points.iter().filter(|p| p.k_index == i) {
                    let pos: Vec<String> = p.position[..self.dim].iter().map(|v| format!("{v:?}")).collect();
                    let frac = p.basin_fraction.map(|f| format!("{f:?}")).unwrap_or_default();
                    writeln!(
                        w,
                        "{k:?},{},{},{},{},{},{frac}",
                        b.id,
                        p.kind.name(),
                        p.unstable,
                        b.target,
                        pos.join(",")
                    )?;
                }
            }
        }
        Ok(())
    }

    /// CSV rows `k_from,k_to,from,to,pixels,probability` of the tipping between consecutive
    /// values of k (`tipping`), with their header; `None` without basin maps.
    pub fn write_tipping_csv(&self, w: &mut dyn std::io::Write) -> Option<std::io::Result<()>> {
        let rows = self.tipping.as_ref()?;
        let write = |w: &mut dyn std::io::Write| -> std::io::Result<()> {
            writeln!(w, "k_from,k_to,from,to,pixels,probability")?;
            for r in rows {
                writeln!(
                    w,
                    "{:?},{:?},{},{},{},{:?}",
                    self.ks[r.k_index],
                    self.ks[r.k_index + 1],
                    r.from.name(),
                    r.to.name(),
                    r.pixels,
                    r.probability
                )?;
            }
            Ok(())
        };
        Some(write(w))
    }

    /// The JSON record: the ks, each branch (id, target, born, died, its type at each k it
    /// exists), the critical k, the windows of spurious stability and the rises of their
    /// count, and, where basin maps were computed, the boundary losses and
    /// the tipping between consecutive values of k.
    pub fn to_json(&self) -> Value {
        let branches: Vec<Value> = self
            .branches
            .iter()
            .map(|b| {
                json!({
                    "id": b.id,
                    "target": b.target,
                    "born": b.born,
                    "died": b.died,
                    "unstable": b.unstable,
                    "first_k": b.points.first().map(|p| self.ks[p.k_index]),
                    "last_k": b.points.last().map(|p| self.ks[p.k_index]),
                    "types": b.points.iter().map(|p| p.kind.name()).collect::<std::collections::BTreeSet<_>>(),
                })
            })
            .collect();
        json!({
            "ks": self.ks,
            "branches": branches,
            "critical_k": self.critical_k.to_json(),
            "spurious_windows": self.spurious_windows(),
            "spurious_rises": self.spurious_rises(),
            "boundary_fractions": self.boundary_fractions,
            "boundary_fraction_at_critical_k": self.boundary_at_critical,
            "tipping": self.tipping.as_ref().map(|rows| rows.iter().map(|r| json!({
                "k_from": self.ks[r.k_index],
                "k_to": self.ks[r.k_index + 1],
                "from": r.from.to_json(),
                "to": r.to.to_json(),
                "pixels": r.pixels,
                "probability": r.probability,
            })).collect::<Vec<_>>()),
            "method": self.method.name(),
            "method_note": match &self.method { Method::Scan(why) => Some(why.as_str()), Method::Curves => None },
            "wall_seconds": self.wall_seconds,
        })
    }
}
