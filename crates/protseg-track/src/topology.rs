//! Topology: merge and split (docs/method.md 4; the paper's section 3.4, read for robustness).
//!
//! Takes the frame's clustering from the propagated seeds, its tips and its voxels; decides
//! which clusters merge (a limb's cluster that lost its tip and touches another part beyond
//! their usual contact) and which tips seed a new cluster (a branch without a seed), each only
//! once it has been seen for [`crate::Options::persistence`] consecutive frames. Also the
//! optional 3-D check that a tip ends a protrusion of its own
//! ([`crate::Options::extremity_reach`]).
//!
//! Guarantees: a merge keeps the oldest id; a split's seed carries its parent's id and no id of
//! its own (ids are given in [`crate::ids`]). Deliberately does not cluster, embed or number
//! anything: it only reads the partition and returns seeds and groups.

use crate::birth::{Pending, persists};
use crate::ids::Seed;
use crate::{Error, Event, EventKind, Tracker, distance2};
use protseg_graph::{Geometry, UnionFind};
use protseg_kwise::{Branches, Cloud};

/// For each tip, whether it ends a protrusion of its own in 3-D ([`Options::extremity_reach`]).
/// With `g` the geodesic distance along the 8-neighbour graph from the voxel nearest the
/// centroid, and `h` the reach (`reach` times the largest finite `g`), a tip is dropped when,
/// from its voxel, the voxel of another tip more than `h` higher can be reached without
/// descending more than `h`: it lies on the way to that tip, not at an end. A tip on an
/// appended seed, or off the centre's component, is kept.
pub(crate) fn extremities(
    frame: &Geometry,
    branches: &Branches,
    input_of_row: &[usize],
    reach: f64,
) -> Result<Vec<bool>, Error> {
    let points = frame.points();
    let n = points.len();
    if branches.tips.len() < 2 || n < 9 {
        return Ok(vec![true; branches.tips.len()]);
    }
    let centroid = frame.mean();
    let centre = (0..n)
        .min_by(|&a, &b| {
            distance2(&points[a], &centroid).total_cmp(&distance2(&points[b], &centroid))
        })
        .unwrap_or(0);
    let nb = frame.knn(8)?;
    let g = protseg_graph::geodesic_distances(points, &nb, &[centre]);
    let reverse = nb.reverse();
    let h = reach
        * g.iter()
            .copied()
            .filter(|x| x.is_finite())
            .fold(0.0, f64::max);
    let voxel: Vec<Option<usize>> = branches
        .tips
        .iter()
        .map(|tip| {
            input_of_row
                .get(tip.point)
                .copied()
                .filter(|&i| i != usize::MAX && g[i].is_finite())
        })
        .collect();
    Ok(voxel
        .iter()
        .map(|&start| {
            let Some(start) = start else { return true };
            let higher: Vec<usize> = voxel
                .iter()
                .flatten()
                .copied()
                .filter(|&j| g[j] > g[start] + h)
                .collect();
            if higher.is_empty() {
                return true;
            }
            // The voxels reachable from the tip's without descending more than h below it.
            let floor = g[start] - h;
            let mut seen = vec![false; n];
            let mut stack = vec![start];
            seen[start] = true;
            while let Some(a) = stack.pop() {
                for &b in nb.of(a).iter().chain(&reverse[a]) {
                    let b = b as usize;
                    if !seen[b] && g[b] >= floor {
                        seen[b] = true;
                        stack.push(b);
                    }
                }
            }
            !higher.iter().any(|&j| seen[j])
        })
        .collect())
}

/// For each part, the distance from `end` to its nearest input point (infinite for a part
/// with none).
fn nearest_to(
    end: &[f64; 3],
    points: &[[f64; 3]],
    input_of_row: &[usize],
    part_of_row: &[u32],
    n_parts: usize,
) -> Vec<f64> {
    let mut nearest = vec![f64::INFINITY; n_parts];
    for (row, &input) in input_of_row.iter().enumerate() {
        if input != usize::MAX {
            let q = part_of_row[row] as usize;
            nearest[q] = nearest[q].min(distance2(&points[input], end).sqrt());
        }
    }
    nearest
}

/// A merge event for each group (`roots`: each part's group) of two clusters or more; the
/// oldest (lowest) id is kept.
fn merge_events(roots: &[usize], seeds: &[Seed], events: &mut Vec<Event>) {
    let n_parts = seeds.len();
    for r in 0..n_parts {
        let mut ids: Vec<u32> = (0..n_parts)
            .filter(|&p| roots[p] == r)
            .filter_map(|p| seeds[p].id)
            .collect();
        if ids.len() >= 2 {
            ids.sort_unstable();
            events.push(Event {
                kind: EventKind::Merge,
                clusters: ids.clone(),
                into: ids[0],
            });
        }
    }
}

/// Touching voxel pairs between parts: `(a, b)` with `a < b` to the number of pairs of input
/// points, one in each, that touch ([`Geometry::touching`]: the 26-neighbourhood on a grid).
pub(crate) fn touching_pairs(
    frame: &Geometry,
    input_of_row: &[usize],
    part_of_row: &[u32],
    n_parts: usize,
) -> Result<std::collections::HashMap<(usize, usize), usize>, Error> {
    let mut part_of_input = vec![usize::MAX; frame.len()];
    for (row, &input) in input_of_row.iter().enumerate() {
        if input != usize::MAX {
            part_of_input[input] = part_of_row[row] as usize;
        }
    }
    let around = frame.touching()?;
    let mut out = std::collections::HashMap::new();
    for (i, others) in around.iter().enumerate() {
        let a = part_of_input[i];
        for &j in others {
            let b = part_of_input[j as usize];
            if (j as usize) > i && a != b && a < n_parts && b < n_parts {
                *out.entry((a.min(b), a.max(b))).or_insert(0) += 1;
            }
        }
    }
    Ok(out)
}

impl Tracker {
    /// Splits (docs/method.md 4; the paper's section 3.4, read for robustness): a tip that falls in
    /// the torso's cluster, or in a cluster that already holds a nearer tip, is a branch
    /// without a seed of its own. Seen for `persistence` consecutive frames (keyed by the
    /// cluster it falls in), it becomes the seed of a new cluster.
    pub(crate) fn find_splits(
        &mut self,
        cloud: &Cloud,
        branches: &Branches,
        part_of_row: &[u32],
        seeds: &[Seed],
        torso_part: usize,
    ) -> Vec<Seed> {
        let persistence = self.options.persistence;
        let mut claimed: Vec<Option<(f64, usize)>> = vec![None; seeds.len()];
        let mut orphans = Vec::new();
        for tip in &branches.tips {
            let part = part_of_row[tip.point] as usize;
            if part == torso_part {
                orphans.push((part, tip.point));
                continue;
            }
            let d = distance2(cloud.point(tip.point), &seeds[part].position);
            match claimed[part] {
                Some((best, _)) if best <= d => orphans.push((part, tip.point)),
                Some((_, other)) => {
                    orphans.push((part, other));
                    claimed[part] = Some((d, tip.point));
                }
                None => claimed[part] = Some((d, tip.point)),
            }
        }
        let mut pending = Vec::new();
        let mut out = Vec::new();
        for (part, row) in orphans {
            let Some(parent) = seeds[part].id else {
                continue;
            };
            let streak = self.state.pending_splits.seen(&vec![parent]);
            if pending
                .iter()
                .any(|(k, _): &(Vec<u32>, usize)| k == &vec![parent])
            {
                continue; // one split per cluster and frame
            }
            pending.push((vec![parent], streak));
            if persists(streak, persistence) {
                out.push(Seed {
                    id: None,
                    parent: Some(parent),
                    position: cloud.point(row).to_vec(),
                });
            }
        }
        self.state.pending_splits = Pending(pending);
        out
    }

    /// Merges (docs/method.md 4): a limb's cluster that holds no tip has lost its branch end,
    /// because it touches another part. Seen for `persistence` consecutive frames, it joins a
    /// cluster its voxels touch over more than their usual contact (three times the least
    /// contact seen between the two, plus three voxel pairs: a limb always touches the torso
    /// at its base, two hands never do until they meet), under the older id: of those, the
    /// one touched most among the ones that come near where its branch ended. A tip that
    /// merely flickers (a hand that grazes the thigh on a coarse frame) brings no new contact
    /// and makes no merge. Returns the group (the part whose id the group keeps) of each
    /// part, and updates the least contacts.
    #[allow(clippy::too_many_arguments)]
    pub(crate) fn find_merges(
        &mut self,
        frame: &Geometry,
        input_of_row: &[usize],
        part_of_row: &[u32],
        branches: &Branches,
        seeds: &[Seed],
        torso_part: usize,
        events: &mut Vec<Event>,
    ) -> Result<Vec<usize>, Error> {
        let n_parts = seeds.len();
        let persistence = self.options.persistence;
        let points = frame.points();
        let touching = touching_pairs(frame, input_of_row, part_of_row, n_parts)?;
        let id_of = |p: usize| seeds[p].id;
        let count = |a: usize, b: usize| touching.get(&(a.min(b), a.max(b))).copied().unwrap_or(0);
        let least = |a: u32, b: u32| {
            self.state
                .least_contact
                .iter()
                .find(|(k, _)| *k == (a.min(b), a.max(b)))
                .map(|(_, c)| *c)
        };
        let mut has_tip = vec![false; n_parts];
        for tip in &branches.tips {
            has_tip[part_of_row[tip.point] as usize] = true;
        }
        let mut groups = UnionFind::new(n_parts);
        let mut pending = Vec::new();
        for (p, &tipped) in has_tip.iter().enumerate() {
            let Some(id) = id_of(p) else { continue };
            if p == torso_part || tipped {
                continue;
            }
            let streak = self.state.pending_merges.seen(&vec![id]);
            pending.push((vec![id], streak));
            if !persists(streak, persistence) {
                continue;
            }
            // The partner: of the parts it touches beyond their usual contact (three times
            // the least contact seen, plus three voxel pairs), the one it touches most. Once
            // its branch is lost, the cluster can take voxels of parts that never met the
            // limb (an arm pressed on the chest takes torso down to the thigh, and so touches
            // the leg beyond their usual nothing), so when the branch's end is known, only
            // parts that come within twice the distance to the end of the nearest one
            // compete: the one the limb met lies at its end.
            let mut touched: Vec<(usize, usize)> = (0..n_parts)
                .filter(|&q| q != p)
                .filter_map(|q| {
                    let usual = least(id, id_of(q)?)?;
                    (count(p, q) >= 3 * usual + 3).then_some((count(p, q), q))
                })
                .collect();
            if let Some(end) = self.state.ends.iter().find(|e| e.0 == id).map(|e| e.1) {
                let nearest = nearest_to(&end, points, input_of_row, part_of_row, n_parts);
                let reach = 2.0
                    * touched
                        .iter()
                        .map(|&(_, q)| nearest[q])
                        .fold(f64::INFINITY, f64::min);
                touched.retain(|&(_, q)| nearest[q] <= reach);
            }
            let partner = touched.into_iter().max().map(|(_, q)| q);
            if let Some(q) = partner {
                let (gp, gq) = (groups.find(p), groups.find(q));
                if gp != gq {
                    // The group keeps the part of the older (lower) id.
                    let (keep, gone) = if id_of(gp) < id_of(gq) {
                        (gp, gq)
                    } else {
                        (gq, gp)
                    };
                    groups.attach(gone, keep);
                }
            }
        }
        self.state.pending_merges = Pending(pending);
        let roots: Vec<usize> = (0..n_parts).map(|p| groups.find(p)).collect();
        merge_events(&roots, seeds, events);
        self.update_least_contact(seeds, &count);
        Ok(roots)
    }

    /// The least contact of every pair of clusters that exist in this frame, with `count` the
    /// touching voxel pairs between two parts.
    fn update_least_contact(&mut self, seeds: &[Seed], count: &dyn Fn(usize, usize) -> usize) {
        let n_parts = seeds.len();
        let id_of = |p: usize| seeds[p].id;
        let mut least_contact = std::mem::take(&mut self.state.least_contact);
        for a in 0..n_parts {
            for b in a + 1..n_parts {
                let (Some(ia), Some(ib)) = (id_of(a), id_of(b)) else {
                    continue;
                };
                let key = (ia.min(ib), ia.max(ib));
                let c = count(a, b);
                match least_contact.iter_mut().find(|(k, _)| *k == key) {
                    Some((_, old)) => *old = (*old).min(c),
                    None => least_contact.push((key, c)),
                }
            }
        }
        least_contact.sort_unstable();
        self.state.least_contact = least_contact;
    }
}
