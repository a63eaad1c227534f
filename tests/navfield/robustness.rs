//! Mutated worlds: numbers pushed to extremes, keys dropped or duplicated, arrays resized,
//! tables swapped. Every result is a valid world or a clean one-line error, never a panic.

use std::sync::LazyLock;

use proptest::prelude::*;
use toml::Value;

use navfield::World;
use navfield::geometry::symmetric_eigenvalues;

/// The numbers a mutation writes: zeros of both signs, the edges of f64, NaN and infinities.
const EXTREMES: &[f64] = &[
    0.0,
    -0.0,
    5e-324,
    1e-308,
    2.3e-308,
    1e-154,
    1e154,
    1e308,
    f64::MAX,
    -1.0,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
];

/// Paths to every value in the document, depth first, as (key or index) steps.
#[derive(Clone, Debug)]
enum Step {
    Key(String),
    Index(usize),
}

fn paths(v: &Value, prefix: &mut Vec<Step>, out: &mut Vec<Vec<Step>>) {
    match v {
        Value::Table(t) => {
            for (k, child) in t {
                prefix.push(Step::Key(k.clone()));
                out.push(prefix.clone());
                paths(child, prefix, out);
                prefix.pop();
            }
        }
        Value::Array(a) => {
            for (i, child) in a.iter().enumerate() {
                prefix.push(Step::Index(i));
                out.push(prefix.clone());
                paths(child, prefix, out);
                prefix.pop();
            }
        }
        _ => {}
    }
}

fn at<'a>(v: &'a mut Value, path: &[Step]) -> Option<&'a mut Value> {
    path.iter().try_fold(v, |v, s| match (v, s) {
        (Value::Table(t), Step::Key(k)) => t.get_mut(k),
        (Value::Array(a), Step::Index(i)) => a.get_mut(*i),
        _ => None,
    })
}

#[derive(Clone, Debug)]
enum Mutation {
    /// Set the `pick`-th value (a number, or anything) to an extreme number.
    Extreme { pick: usize, value: usize },
    /// Remove the `pick`-th key or array element.
    Drop { pick: usize },
    /// Append a copy of the last element to the `pick`-th array, or pop it.
    Resize { pick: usize, grow: bool },
    /// Swap the values at two paths (tables with tables, arrays with numbers, ...).
    Swap { first: usize, second: usize },
    /// Duplicate the `pick`-th line of the text (a duplicated key or table header).
    DuplicateLine { pick: usize },
}

fn mutation() -> impl Strategy<Value = Mutation> {
    // A duplicated line is nearly always a duplicated key, refused by TOML itself: rarer.
    prop_oneof![
        3 => (any::<usize>(), 0..EXTREMES.len()).prop_map(|(pick, value)| Mutation::Extreme { pick, value }),
        2 => any::<usize>().prop_map(|pick| Mutation::Drop { pick }),
        2 => (any::<usize>(), any::<bool>()).prop_map(|(pick, grow)| Mutation::Resize { pick, grow }),
        2 => (any::<usize>(), any::<usize>()).prop_map(|(first, second)| Mutation::Swap { first, second }),
        1 => any::<usize>().prop_map(|pick| Mutation::DuplicateLine { pick }),
    ]
}

/// Applies the mutations to the document and returns its text.
fn mutate(doc: &Value, mutations: &[Mutation]) -> String {
    let mut doc = doc.clone();
    let mut text = None;
    for m in mutations {
        let mut all = Vec::new();
        paths(&doc, &mut Vec::new(), &mut all);
        if all.is_empty() {
            break;
        }
        let pick = |i: usize| all[i % all.len()].clone();
        match m {
            Mutation::Extreme { pick: p, value } => {
                let path = pick(*p);
                // Prefer a number: the first number at or after the pick.
                let numeric = (0..all.len())
                    .map(|k| all[(p + k) % all.len()].clone())
                    .find(|q| matches!(at(&mut doc, q), Some(Value::Float(_) | Value::Integer(_))))
                    .unwrap_or(path);
                if let Some(v) = at(&mut doc, &numeric) {
                    *v = Value::Float(EXTREMES[*value]);
                }
            }
            Mutation::Drop { pick: p } => {
                let path = pick(*p);
                let (last, parent) = path.split_last().unwrap();
                match (at(&mut doc, parent), last) {
                    (Some(Value::Table(t)), Step::Key(k)) => {
                        t.remove(k);
                    }
                    (Some(Value::Array(a)), Step::Index(i)) => {
                        a.remove(*i);
                    }
                    _ => {}
                }
            }
            Mutation::Resize { pick: p, grow } => {
                let arrays: Vec<Vec<Step>> = all
                    .iter()
                    .filter(|q| matches!(at(&mut doc, q), Some(Value::Array(_))))
                    .cloned()
                    .collect();
                if let Some(path) = arrays.get(p % arrays.len().max(1))
                    && let Some(Value::Array(a)) = at(&mut doc, path)
                {
                    match (grow, a.last().cloned()) {
                        (true, Some(last)) => a.push(last),
                        _ => {
                            a.pop();
                        }
                    }
                }
            }
            Mutation::Swap { first, second } => {
                let (p, q) = (pick(*first), pick(*second));
                let (Some(a), Some(b)) = (at(&mut doc, &p).cloned(), at(&mut doc, &q).cloned()) else {
                    continue;
                };
                if let Some(v) = at(&mut doc, &p) {
                    *v = b;
                }
                if let Some(v) = at(&mut doc, &q) {
                    *v = a;
                }
            }
            Mutation::DuplicateLine { pick: p } => {
                let t = text.take().unwrap_or_else(|| toml::to_string(&doc).unwrap_or_default());
                let mut lines: Vec<&str> = t.lines().collect();
                if !lines.is_empty() {
                    let i = p % lines.len();
                    lines.insert(i, lines[i]);
                }
                text = Some(lines.join("\n"));
            }
        }
    }
    // A swap can put a table where TOML cannot write it; such a document has no text.
    text.unwrap_or_else(|| toml::to_string(&doc).unwrap_or_default())
}

/// The shipped worlds and the generator's, parsed once.
static BASES: LazyLock<Vec<Value>> = LazyLock::new(|| {
    let mut texts: Vec<String> =
        ["worlds/eight.toml", "worlds/flat.toml", "worlds/spheres.toml", "worlds/ellipsoids3d.toml"]
            .iter()
            .map(|f| std::fs::read_to_string(f).unwrap())
            .collect();
    texts.push(std::fs::read_to_string("tests/data/random-m4-seed7.toml").unwrap());
    texts.iter().map(|t| toml::from_str(t).unwrap()).collect()
});

/// The guide's rule (world-format.md) for the numbers of a valid world: A, r^2 and the shape A / r^2 in range,
/// beta_i and f0 finite at the workspace's extreme points.
fn in_range(w: &World) -> Result<(), TestCaseError> {
    for (i, o) in w.obstacles.iter().enumerate() {
        let r2 = o.r * o.r;
        prop_assert!(
            r2.is_normal() && o.a.iter().all(|v| v.is_finite()),
            "obstacle {}: {:?}, r {}",
            i,
            o.a,
            o.r
        );
        let shape = symmetric_eigenvalues(&(&o.a / r2));
        prop_assert!(shape.iter().all(|v| v.is_normal() && *v > 0.0), "obstacle {}: {:?}", i, shape);
    }
    for k in 0..w.dim {
        for sign in [-1.0, 1.0] {
            let mut x = w.center0.clone();
            x[k] += sign * w.radius0;
            let d = &x - &w.target;
            prop_assert!(d.dot(&(&w.q * &d)).is_finite(), "f0 at {:?}", x);
            prop_assert!(w.obstacles.iter().all(|o| o.beta(&x).is_finite()), "beta at {:?}", x);
        }
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 25000, failure_persistence: None, ..ProptestConfig::default() })]

    #[test]
    fn mutated_worlds_are_valid_or_cleanly_refused(base in 0..5usize, mutations in prop::collection::vec(mutation(), 1..5)) {
        let text = mutate(&BASES[base], &mutations);
        match World::from_toml(&text) {
            Ok(world) => {
                eprintln!("COUNT ok");
                // A valid world is whole: it writes back and reads back equal.
                let back = World::from_toml(&world.to_toml()).unwrap();
                prop_assert_eq!(back.spec(), world.spec());
                in_range(&world)?;
            }
            Err(e) => {
                let msg = e.to_string();
                eprintln!("COUNT {}", msg.split(':').take(3).collect::<Vec<_>>().join(":").chars().filter(|c| !c.is_ascii_digit()).collect::<String>());
                prop_assert!(!msg.is_empty() && !msg.contains('\n'), "{}", msg);
            }
        }
    }
}
