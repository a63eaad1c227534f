//! Merging the trials of a sharded sweep into what one unsharded run gives. Only a complete,
//! consistent set merges: all parts must come from the same sweep (version, seed, plan, flow
//! parameters, backend, shard count), every shard must be there exactly once, and each must
//! hold exactly its shard's rows. Those rules are [`merge_shards`]'s, on parts in memory (the
//! Python bindings merge their sweeps' results with it); [`merge_parts`] reads trials files,
//! each checked byte for byte against its manifest, and merges them by the same rules.

use std::collections::BTreeMap;
use std::path::PathBuf;

use super::files::{Ending, read_trials};
use super::journal::check_hash;
use super::manifest::{MergedPart, SweepManifest};
use crate::error::{Error, Result};
use navfield_analysis::sweep::trials::Row;

/// A merged sweep: its rows in canonical order and the manifest of the whole.
pub struct Merged<R> {
    /// Every part's rows, in canonical order (m, trial, field, k, eta).
    pub rows: Vec<R>,
    /// The manifest of the whole: the first part's, with no shard, the merge's command and
    /// the parts merged (`merged_from`).
    pub manifest: SweepManifest,
}

/// One part of a merge, in memory: the name messages call it by (a file, `part 0`), the
/// manifest of the sweep that made it, and its rows (in any order).
pub struct Part<R> {
    /// What messages call the part, and what the merged manifest's `merged_from` records.
    pub name: String,
    /// The manifest of the sweep (or shard) that made the rows.
    pub manifest: SweepManifest,
    /// The rows, in any order.
    pub rows: Vec<R>,
}

fn shard_name(m: &SweepManifest) -> String {
    m.shard.map_or("the whole sweep".to_string(), |s| format!("shard {}/{}", s.index, s.count))
}

const NO_PARTS: &str = "merge needs at least one trials file";

/// The manifests of `parts`, each read beside its file: what `merge` reads first, to know
/// which kind of sweep it merges.
pub fn part_manifests(parts: &[PathBuf]) -> Result<Vec<SweepManifest>> {
    if parts.is_empty() {
        return Err(Error::input(NO_PARTS));
    }
    parts.iter().map(|p| SweepManifest::read_beside(p)).collect()
}

/// Merges trials files `parts` (with their manifests, from `part_manifests`): each file must
/// be the bytes its manifest records, and the set must pass [`merge_shards`]'s rules; the
/// file and the problem are named otherwise. A file's rows are read only once every manifest
/// has passed, so a file of another kind of sweep is refused as that, not as unreadable.
pub fn merge_parts<R: Row>(
    parts: &[PathBuf],
    read: Vec<SweepManifest>,
    command: Option<Vec<String>>,
) -> Result<Merged<R>> {
    let named = parts.iter().map(|p| p.display().to_string()).zip(read).collect();
    merge(named, command, |i, m| {
        check_hash(&parts[i], m)?;
        read_trials(&parts[i], m, Ending::Whole)
    })
}

/// Merges the shards `parts` of one sweep, refusing (with the part and the problem named)
/// anything but a complete, consistent set: every part must be a sweep's finished trials
/// (output `sweep trials`), a whole sweep merges only alone, all must be of the same sweep
/// ([`SweepManifest::differences`]), every shard must be there exactly once, and each must
/// hold exactly its shard's rows, as many as its manifest says. The merged manifest records
/// `command`, no shard, and the parts merged; its row count and hash are filled in when it is
/// written.
pub fn merge_shards<R: Row>(parts: Vec<Part<R>>, command: Option<Vec<String>>) -> Result<Merged<R>> {
    let mut rows = Vec::with_capacity(parts.len());
    let mut named = Vec::with_capacity(parts.len());
    for p in parts {
        named.push((p.name, p.manifest));
        rows.push(Some(p.rows));
    }
    merge(named, command, |i, _| Ok(rows[i].take().unwrap_or_default()))
}

/// Every rule of a merge, on the parts' names and manifests; `rows(i, manifest)` gives part
/// `i`'s rows, asked for once each, in order, after every manifest has passed.
fn merge<R: Row>(
    parts: Vec<(String, SweepManifest)>,
    command: Option<Vec<String>>,
    mut rows_of: impl FnMut(usize, &SweepManifest) -> Result<Vec<R>>,
) -> Result<Merged<R>> {
    let Some((first_name, first)) = parts.first() else {
        return Err(Error::input(NO_PARTS));
    };
    for (name, m) in &parts {
        if m.output != "sweep trials" {
            let why = if m.output == "sweep journal" {
                "the journal of an unfinished sweep: finish it with --resume first"
            } else {
                "not a trials file"
            };
            return Err(Error::input(format!("{name}: {why} (its manifest says '{}')", m.output)));
        }
    }
    // A whole sweep merges only alone.
    if let Some((name, _)) = parts.iter().find(|(_, m)| m.shard.is_none())
        && parts.len() > 1
    {
        return Err(Error::input(format!(
            "{name}: holds the whole sweep, not a shard; merged with other files its rows would appear twice"
        )));
    }
    // Then one sweep, every shard of it exactly once.
    for (name, m) in parts.iter().skip(1) {
        let d = m.differences(first, true);
        if !d.is_empty() {
            return Err(Error::input(format!(
                "{name}: not from the same sweep as {first_name} ({})",
                d.join(", ")
            )));
        }
    }
    if let Some(count) = first.shard.map(|s| s.count) {
        // By index; a map, since a manifest may claim any count.
        let mut owner: BTreeMap<u32, usize> = BTreeMap::new();
        for (i, (name, m)) in parts.iter().enumerate() {
            let index = m.shard.map_or(0, |s| s.index);
            if index >= count {
                return Err(Error::input(format!("{name}: there is no shard {index}/{count}")));
            }
            if let Some(&j) = owner.get(&index) {
                return Err(Error::input(format!(
                    "{} and {name} are both shard {index}/{count}",
                    parts[j].0
                )));
            }
            owner.insert(index, i);
        }
        let absent = count as usize - owner.len();
        if absent > 0 {
            const LISTED: usize = 10;
            let mut missing: Vec<String> = (0..count)
                .filter(|i| !owner.contains_key(i))
                .take(LISTED)
                .map(|i| format!("{i}/{count}"))
                .collect();
            if absent > LISTED {
                missing.push(format!("and {} more", absent - LISTED));
            }
            return Err(Error::input(format!(
                "shard{} {} of the sweep {} missing: a merge needs all {count}",
                if absent > 1 { "s" } else { "" },
                missing.join(", "),
                if absent > 1 { "are" } else { "is" }
            )));
        }
    }
    let mut rows = Vec::new();
    let mut merged_from = Vec::with_capacity(parts.len());
    for (i, (name, m)) in parts.iter().enumerate() {
        let got = rows_of(i, m)?;
        let mut keys: Vec<_> = got.iter().map(R::key).collect();
        keys.sort_by(|a, b| a.canonical_cmp(b));
        let plan = m.plan()?;
        let expected = plan.row_keys(&plan.shard_units(m.shard_pair()));
        let same = keys.len() == expected.len()
            && keys.iter().zip(&expected).all(|(a, b)| a.canonical_cmp(b).is_eq());
        if !same {
            return Err(Error::input(format!(
                "{name}: does not hold exactly the rows of {} ({} rows, {} expected)",
                shard_name(m),
                got.len(),
                expected.len()
            )));
        }
        // The manifest's count is a fact about the rows: checked against them, never taken
        // on trust (a part in memory may carry none; the merged count is derived).
        if let Some(stated) = m.rows
            && stated != got.len() as u64
        {
            return Err(Error::input(format!(
                "{name}: its manifest says {stated} rows, but it holds {}",
                got.len()
            )));
        }
        merged_from.push(MergedPart {
            file: name.clone(),
            shard: m.shard,
            sha256: m.sha256.clone().unwrap_or_default(),
        });
        rows.extend(got);
    }
    rows.sort_by(|a, b| a.key().canonical_cmp(&b.key()));
    let mut manifest = first.clone();
    manifest.command = command;
    manifest.shard = None;
    manifest.units = manifest.plan()?.units().len() as u64;
    manifest.rows = None;
    manifest.sha256 = None;
    manifest.merged_from = merged_from;
    Ok(Merged { rows, manifest })
}
