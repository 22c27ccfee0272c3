//! Contacts between labelled parts, reported as events with a first and a last frame
//! (docs/method.md 4, "contacts").
//!
//! Takes each frame's labels (one per voxel, any method's) and its touching voxels. Two parts
//! touch along pieces: the connected sets of their voxels that touch a voxel of the other. One
//! piece of a pair can be where the two are joined (a shoulder, a knuckle), the others are
//! contacts (a hand on the hip, two hands in a clap).
//!
//! - The joints are set where parts first meet: on the first frame, the pairs of the maximum
//!   spanning forest of the touching pairs (weighted by their touching voxels) are joined
//!   where they touch most, and so is a part that appears later, to the part it touches most.
//!   A joint then follows its pair's nearest piece from frame to frame.
//! - Every other piece of at least [`MIN_VOXELS`] voxels is a contact: the contact of a pair
//!   starts on the first frame it is seen, ends on the last frame before one without it, and is
//!   reported with where it was broadest (the mean of its voxels then) and how many voxels it
//!   held.
//!
//! Deliberately reads labels and changes none: the ids stay what the method made them.

use crate::{Error, distance2};
use protseg_graph::{Geometry, UnionFind};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// The fewest voxels of a piece that counts as a contact: one or two voxels touching is a
/// graze on a coarse frame.
pub const MIN_VOXELS: usize = 4;

/// One contact between two parts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Contact {
    /// The two parts' ids, ascending.
    pub parts: [u32; 2],
    /// The first frame it is seen.
    pub first: usize,
    /// The last frame it is seen.
    pub last: usize,
    /// Where it was broadest: the mean of the touching voxels.
    pub at: [f64; 3],
    /// Touching voxels (both parts) where it was broadest.
    pub voxels: usize,
}

/// The contacts of a sequence so far, and where each pair of parts is joined.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Contacts {
    /// Where each joined pair touches at its joint, by the last frame observed.
    joints: Vec<Joint>,
    /// The ids seen so far.
    seen: Vec<u32>,
    /// Contacts seen on the last frame observed.
    open: Vec<Contact>,
    /// Contacts that have ended.
    closed: Vec<Contact>,
}

/// One connected piece where two parts touch: its voxels and their mean.
struct Piece {
    voxels: Vec<u32>,
    mean: [f64; 3],
}

impl Piece {
    fn of(voxels: Vec<u32>, points: &[[f64; 3]]) -> Piece {
        let n = voxels.len().max(1) as f64;
        let mean =
            [0, 1, 2].map(|k| voxels.iter().map(|&v| points[v as usize][k]).sum::<f64>() / n);
        Piece { voxels, mean }
    }
}

/// Where a pair of parts is joined.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
struct Joint {
    parts: [u32; 2],
    /// The mean of the joint's touching voxels on the last frame.
    at: [f64; 3],
    /// The fewest touching voxels the joint has had.
    usual: usize,
}

/// For every pair of labels that touch, the connected pieces of their touching voxels.
fn pieces(frame: &Geometry, labels: &[i32]) -> Result<BTreeMap<[u32; 2], Vec<Piece>>, Error> {
    let points = frame.points();
    let touching = frame.touching()?;
    let mut sides: BTreeMap<[u32; 2], Vec<u32>> = BTreeMap::new();
    for (i, near) in touching.iter().enumerate() {
        let Ok(a) = u32::try_from(labels[i]) else {
            continue;
        };
        for &j in near {
            let Ok(b) = u32::try_from(labels[j as usize]) else {
                continue;
            };
            if a != b {
                sides
                    .entry([a.min(b), a.max(b)])
                    .or_default()
                    .push(i as u32);
            }
        }
    }
    let mut out = BTreeMap::new();
    for (pair, mut voxels) in sides {
        voxels.sort_unstable();
        voxels.dedup();
        let mut sets = UnionFind::new(voxels.len());
        for (local, &v) in voxels.iter().enumerate() {
            for &j in &touching[v as usize] {
                if let Ok(other) = voxels.binary_search(&j) {
                    sets.union(local, other);
                }
            }
        }
        let mut members: BTreeMap<usize, Vec<u32>> = BTreeMap::new();
        for (local, &v) in voxels.iter().enumerate() {
            members.entry(sets.find(local)).or_default().push(v);
        }
        let list = members
            .into_values()
            .map(|m| Piece::of(m, points))
            .collect();
        out.insert(pair, list);
    }
    Ok(out)
}

impl Contacts {
    /// Observes frame `index` with its `labels` (one per voxel of `frame`, `-1` for none).
    pub fn observe(&mut self, index: usize, frame: &Geometry, labels: &[i32]) -> Result<(), Error> {
        if labels.len() != frame.len() {
            return Err(Error::Input(format!(
                "{} labels for {} voxels",
                labels.len(),
                frame.len()
            )));
        }
        let mut pieces = pieces(frame, labels)?;
        self.join_new_parts(&pieces);
        let mut now: Vec<Contact> = Vec::new();
        let points = frame.points();
        for (pair, list) in pieces.iter_mut() {
            if let Some(joint) = self.joints.iter_mut().find(|j| j.parts == *pair) {
                let d2 = |p: &Piece| distance2(&p.mean, &joint.at);
                let nearest =
                    (0..list.len()).min_by(|&a, &b| d2(&list[a]).total_cmp(&d2(&list[b])));
                if let Some(mut piece) = nearest.map(|i| list.swap_remove(i)) {
                    // A joint grown well beyond its usual size holds a contact along it (an
                    // arm lying against the torso): its voxels nearest the joint stay the
                    // joint, the rest are the contact.
                    if piece.voxels.len() > 3 * joint.usual + MIN_VOXELS {
                        let at = joint.at;
                        let to = |v: &u32| distance2(&points[*v as usize], &at);
                        piece
                            .voxels
                            .sort_by(|a, b| to(a).total_cmp(&to(b)).then(a.cmp(b)));
                        let beyond = piece.voxels.split_off(joint.usual.max(1));
                        list.push(Piece::of(beyond, points));
                        piece = Piece::of(piece.voxels, points);
                    }
                    joint.usual = joint.usual.min(piece.voxels.len());
                    joint.at = piece.mean;
                }
            }
            let contact: Vec<&Piece> = list
                .iter()
                .filter(|p| p.voxels.len() >= MIN_VOXELS)
                .collect();
            let voxels: usize = contact.iter().map(|p| p.voxels.len()).sum();
            if voxels == 0 {
                continue;
            }
            let at = [0, 1, 2].map(|k| {
                let sum: f64 = contact
                    .iter()
                    .map(|p| p.mean[k] * p.voxels.len() as f64)
                    .sum();
                sum / voxels as f64
            });
            let mut c = Contact {
                parts: *pair,
                first: index,
                last: index,
                at,
                voxels,
            };
            if let Some(open) = self.open.iter().find(|o| o.parts == *pair) {
                c.first = open.first;
                if open.voxels >= voxels {
                    (c.at, c.voxels) = (open.at, open.voxels);
                }
            }
            now.push(c);
        }
        let ended = self
            .open
            .drain(..)
            .filter(|o| !now.iter().any(|c| c.parts == o.parts));
        self.closed.extend(ended);
        self.open = now;
        Ok(())
    }

    /// Joins each part seen for the first time: on the first frame, along the maximum spanning
    /// forest of the touching pairs; later, to the part it touches most.
    fn join_new_parts(&mut self, pieces: &BTreeMap<[u32; 2], Vec<Piece>>) {
        let mut ids: Vec<u32> = pieces.keys().flatten().copied().collect();
        ids.sort_unstable();
        ids.dedup();
        let new: Vec<u32> = ids
            .iter()
            .copied()
            .filter(|id| !self.seen.contains(id))
            .collect();
        if new.is_empty() {
            return;
        }
        let first_frame = self.seen.is_empty();
        let broadest = |list: &Vec<Piece>| {
            list.iter()
                .max_by_key(|p| p.voxels.len())
                .map(|p| (p.voxels.len(), p.mean))
        };
        let mut pairs: Vec<([u32; 2], usize, [f64; 3])> = pieces
            .iter()
            .filter(|(pair, _)| pair.iter().any(|id| new.contains(id)))
            .filter_map(|(pair, list)| broadest(list).map(|(n, at)| (*pair, n, at)))
            .collect();
        pairs.sort_by(|a, b| b.1.cmp(&a.1).then(a.0.cmp(&b.0)));
        let index = |id: u32| ids.binary_search(&id).unwrap_or(0);
        let mut forest = UnionFind::new(ids.len());
        let mut joined: Vec<u32> = Vec::new();
        for (pair, usual, at) in pairs {
            let joins = if first_frame {
                forest.union(index(pair[0]), index(pair[1]))
            } else {
                // A new part joins once, to the part it touches most.
                let id = if new.contains(&pair[0]) {
                    pair[0]
                } else {
                    pair[1]
                };
                let fresh = !joined.contains(&id);
                joined.push(id);
                fresh
            };
            if joins {
                self.joints.push(Joint {
                    parts: pair,
                    at,
                    usual,
                });
            }
        }
        self.seen.extend(new);
        self.seen.sort_unstable();
    }

    /// Every contact so far, ended or not, by first frame, then parts.
    pub fn all(&self) -> Vec<Contact> {
        let mut all: Vec<Contact> = self.closed.iter().chain(&self.open).cloned().collect();
        all.sort_by(|a, b| a.first.cmp(&b.first).then(a.parts.cmp(&b.parts)));
        all
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A body (id 0, x in 0..10) with two arms (ids 1 and 2) joined at its top, which
    /// touch each other at their far ends when `together`.
    fn frame(together: bool) -> (Vec<[f64; 3]>, Vec<i32>) {
        let mut points = Vec::new();
        let mut labels = Vec::new();
        for x in 0..10 {
            for y in 0..10 {
                points.push([x as f64, y as f64, 0.0]);
                labels.push(0);
            }
        }
        // Each arm rises from the body's top edge and, when together, bends in to meet the
        // other at x = 4 and 5.
        for (id, x0, inward) in [(1, 0, 1), (2, 9, -1)] {
            for y in 10..16 {
                points.push([x0 as f64, y as f64, 0.0]);
                labels.push(id);
            }
            let reach = if together { 5 } else { 3 };
            for s in 1..reach {
                for y in 15..17 {
                    points.push([(x0 + inward * s) as f64, y as f64, 0.0]);
                    labels.push(id);
                }
            }
        }
        (points, labels)
    }

    #[test]
    fn a_contact_is_reported_from_its_first_to_its_last_frame() {
        let mut contacts = Contacts::default();
        for (t, together) in [false, false, true, true, true, false]
            .into_iter()
            .enumerate()
        {
            let (points, labels) = frame(together);
            let geometry = Geometry::new(&points);
            contacts
                .observe(t, &geometry, &labels)
                .unwrap_or_else(|e| panic!("{e}"));
        }
        let all = contacts.all();
        assert_eq!(all.len(), 1, "{all:?}");
        let c = &all[0];
        assert_eq!(c.parts, [1, 2]);
        assert_eq!((c.first, c.last), (2, 4));
        assert!(
            (c.at[0] - 4.5).abs() < 1.0 && (c.at[1] - 15.5).abs() < 1.0,
            "{c:?}"
        );
        // The arms' joints with the body are not contacts.
        assert!(all.iter().all(|c| c.parts[0] != 0));
    }
}
