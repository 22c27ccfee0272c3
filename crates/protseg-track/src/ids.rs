//! Identities: which seed names which part, and the ids of new parts (docs/method.md 4).
//!
//! Takes the seeds of a frame (propagated, with their ids, or new, with none) and the
//! partition the clustering made from them. Guarantees: a part takes the id of the oldest seed
//! inside it; a new part takes an id never used before ([`crate::NextId`]); a
//! propagated seed that won no voxel ends, absorbed by the nearest part, and that is recorded
//! as a merge. Deliberately does not move any voxel from one part to another.

use crate::{Cluster, Event, EventKind, FrameResult, Timings, Tracker, distance2};
use protseg_kwise::Cloud;
use protseg_lle::Embedding;

/// A seed of the frame being segmented: its id (`None` for a split not yet numbered) and
/// position in the embedding.
pub(crate) struct Seed {
    pub(crate) id: Option<u32>,
    /// For a split: the cluster it splits from.
    pub(crate) parent: Option<u32>,
    pub(crate) position: Vec<f64>,
}

pub(crate) fn positions_of(seeds: &[Seed]) -> Vec<Vec<f64>> {
    seeds.iter().map(|s| s.position.clone()).collect()
}

/// The seeds reordered so that `seeds[p]` names part `p`: a part takes the identity of the
/// oldest seed that lies inside it, because the clustering may
/// carry a part away from the seed it started from (when the embedding changes with a
/// contact, a torso started at the chest can end on the head). Parts that hold no seed keep
/// their own, or any seed left over. Only a permutation: nothing is merged or split here.
#[allow(clippy::needless_range_loop)] // parts and seeds are matched by index
pub(crate) fn follow_seeds(cloud: &Cloud, part_of_row: &[u32], seeds: Vec<Seed>) -> Vec<Seed> {
    let m = seeds.len();
    let inside = part_of_seeds(cloud, part_of_row, &seeds);
    let mut seed_of_part: Vec<Option<usize>> = vec![None; m];
    let mut taken = vec![false; m];
    let age = |j: usize| seeds[j].id.unwrap_or(u32::MAX);
    for p in 0..m {
        let oldest = (0..m)
            .filter(|&j| inside[j] == p)
            .min_by_key(|&j| (age(j), j));
        if let Some(j) = oldest {
            seed_of_part[p] = Some(j);
            taken[j] = true;
        }
    }
    for p in 0..m {
        if seed_of_part[p].is_none() {
            let j = if taken[p] {
                (0..m).find(|&j| !taken[j])
            } else {
                Some(p)
            };
            if let Some(j) = j {
                seed_of_part[p] = Some(j);
                taken[j] = true;
            }
        }
    }
    let mut slots: Vec<Option<Seed>> = seeds.into_iter().map(Some).collect();
    seed_of_part
        .into_iter()
        .map(|j| j.and_then(|j| slots[j].take()))
        .collect::<Option<Vec<Seed>>>()
        .unwrap_or_default()
}

/// The part each seed lies in: the part of the embedded row nearest to it.
pub(crate) fn part_of_seeds(cloud: &Cloud, part_of_row: &[u32], seeds: &[Seed]) -> Vec<usize> {
    seeds
        .iter()
        .map(|s| {
            let row = (0..cloud.len())
                .min_by(|&a, &b| {
                    distance2(cloud.point(a), &s.position)
                        .total_cmp(&distance2(cloud.point(b), &s.position))
                })
                .unwrap_or(0);
            part_of_row[row] as usize
        })
        .collect()
}

/// Merge events for the propagated seeds that won no voxel and were not merged: each
/// cluster ends, absorbed by the part whose mean in the embedding is nearest its seed.
fn absorb_empty_seeds(
    seeds: &[Seed],
    sizes: &[usize],
    in_group: &[bool],
    centres: &[Vec<f64>],
    id_by_part: &[Option<u32>],
    events: &mut Vec<Event>,
) {
    let n_parts = seeds.len();
    let merged: Vec<u32> = events
        .iter()
        .filter(|e| e.kind == EventKind::Merge)
        .flat_map(|e| e.clusters.clone())
        .collect();
    for (j, seed) in seeds.iter().enumerate() {
        let Some(id) = seed
            .id
            .filter(|id| sizes[j] == 0 && !in_group[j] && !merged.contains(id))
        else {
            continue;
        };
        let into = (0..n_parts).filter(|&o| sizes[o] > 0).min_by(|&a, &b| {
            distance2(&seed.position, &centres[a])
                .total_cmp(&distance2(&seed.position, &centres[b]))
        });
        if let Some(into) = into.and_then(|o| id_by_part[o]) {
            let mut ids = vec![id, into];
            ids.sort_unstable();
            events.push(Event {
                kind: EventKind::Merge,
                clusters: ids,
                into,
            });
        }
    }
}

/// Per group of embedded rows: the sum of its input points, its size, its mean in the
/// embedding, and its input point nearest that mean (with the squared distance).
struct GroupStats {
    sums: Vec<[f64; 3]>,
    sizes: Vec<usize>,
    centres: Vec<Vec<f64>>,
    best: Vec<(f64, usize)>,
}

impl GroupStats {
    fn of(
        points: &[[f64; 3]],
        embedding: &Embedding,
        input_of_row: &[usize],
        group_of_row: &[u32],
        n_parts: usize,
    ) -> GroupStats {
        let dims = embedding.dims;
        let mut sums = vec![[0.0f64; 3]; n_parts];
        let mut sizes = vec![0usize; n_parts];
        let mut centres = vec![vec![0.0; dims]; n_parts];
        for (row, &input) in input_of_row.iter().enumerate() {
            if input == usize::MAX {
                continue;
            }
            let j = group_of_row[row] as usize;
            sizes[j] += 1;
            for a in 0..3 {
                sums[j][a] += points[input][a];
            }
            for (c, x) in centres[j].iter_mut().zip(embedding.row(row)) {
                *c += x;
            }
        }
        for (c, &n) in centres.iter_mut().zip(&sizes) {
            c.iter_mut().for_each(|x| *x /= n.max(1) as f64);
        }
        let mut best = vec![(f64::INFINITY, usize::MAX); n_parts];
        for (row, &input) in input_of_row.iter().enumerate() {
            if input == usize::MAX {
                continue;
            }
            let j = group_of_row[row] as usize;
            let d = distance2(embedding.row(row), &centres[j]);
            if d < best[j].0 {
                best[j] = (d, input);
            }
        }
        GroupStats {
            sums,
            sizes,
            centres,
            best,
        }
    }
}

impl Tracker {
    /// Labels, clusters and the next state from the clustering of this frame: `group_of_row`
    /// is the group (a part index) of each embedded row.
    pub(crate) fn summarise(
        &mut self,
        points: &[[f64; 3]],
        embedding: &Embedding,
        input_of_row: &[usize],
        group_of_row: &[u32],
        seeds: &[Seed],
        events: &mut Vec<Event>,
    ) -> FrameResult {
        let n_parts = seeds.len();
        let GroupStats {
            sums,
            sizes,
            centres,
            best,
        } = GroupStats::of(points, embedding, input_of_row, group_of_row, n_parts);
        let in_group: Vec<bool> = {
            let mut seen = vec![false; n_parts];
            group_of_row.iter().for_each(|&g| seen[g as usize] = true);
            seen
        };
        let mut id_by_part: Vec<Option<u32>> = vec![None; n_parts];
        let mut clusters = Vec::new();
        for (j, seed) in seeds.iter().enumerate() {
            if sizes[j] == 0 {
                continue;
            }
            let centroid = sums[j].map(|s| s / sizes[j] as f64);
            let id = match seed.id {
                Some(id) => id,
                None => {
                    let id = self.state.next_id.take();
                    if let Some(pid) = seed.parent {
                        events.push(Event {
                            kind: EventKind::Split,
                            clusters: vec![pid, id],
                            into: id,
                        });
                    }
                    id
                }
            };
            id_by_part[j] = Some(id);
            clusters.push(Cluster {
                id,
                centroid,
                seed_point: points[best[j].1],
                voxels: sizes[j],
            });
        }
        absorb_empty_seeds(seeds, &sizes, &in_group, &centres, &id_by_part, events);
        let mut labels = vec![-1i32; points.len()];
        for (row, &input) in input_of_row.iter().enumerate() {
            if input != usize::MAX {
                labels[input] = id_by_part[group_of_row[row] as usize].map_or(-1, |id| id as i32);
            }
        }
        let unassigned = labels.iter().filter(|&&l| l < 0).count();
        clusters.sort_by_key(|c| c.id);
        self.state.live = clusters.iter().map(|c| (c.id, c.seed_point)).collect();
        FrameResult {
            labels,
            clusters,
            events: Vec::new(),
            tips: 0,
            tipped: Vec::new(),
            k: 0,
            components: 0,
            unassigned,
            sampled: 0,
            stride: 1,
            timings: Timings::default(),
            warnings: Vec::new(),
        }
    }
}
