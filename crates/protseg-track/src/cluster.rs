//! Partition from the seeds (docs/method.md 3 and 4).
//!
//! Takes the embedded cloud and the frame's seeds; clusters it with [`protseg_kwise::cluster`]
//! (seeded k-means, k-wise or k-lines) and reorders the seeds so that `seeds[p]` names part `p`
//! ([`crate::ids`]). Under seeded k-means, a propagated seed that Lloyd's iterations carried off
//! its part gets a provisional seed at the torso's nearest tip, and the frame is clustered
//! again; the provisional part goes back to the torso.
//!
//! Deliberately decides no merge and no split, and gives no ids.

use crate::ids::{Seed, follow_seeds, part_of_seeds, positions_of};
use crate::{Error, distance2};
use protseg_kwise::{Branches, Cloud, ClusterOptions, Clustering, Partition, cluster};

/// Clusters the cloud from `seeds` and reorders the seeds to name the parts.
pub(crate) fn from_seeds(
    cloud: &Cloud,
    seeds: Vec<Seed>,
    options: &ClusterOptions,
) -> Result<(Partition, Vec<Seed>), Error> {
    let parts = cluster(cloud, &positions_of(&seeds), options)?;
    let seeds = follow_seeds(cloud, &parts.labels, seeds);
    Ok((parts, seeds))
}

/// The first clustering of a frame: from the seeds, then, under seeded k-means with
/// propagated seeds, again with provisional seeds for the seeds carried off their parts.
/// Not under k-wise, whose spectral step carries seeds off for other reasons: there the
/// quadruped's legs traded ids (docs/experiments/2026-12-18-provisional-seeds.md).
pub(crate) fn first_pass(
    cloud: &Cloud,
    branches: &Branches,
    seeds: Vec<Seed>,
    torso_row: usize,
    propagated: bool,
    options: &ClusterOptions,
) -> Result<(Partition, Vec<Seed>), Error> {
    let (mut parts, mut seeds) = from_seeds(cloud, seeds, options)?;
    if options.clustering == Clustering::KMeans && propagated {
        let torso_part = parts.labels[torso_row] as usize;
        let anchors = anchors_of_carried(cloud, branches, &parts.labels, &seeds, torso_part);
        if !anchors.is_empty() {
            seeds.extend(anchors);
            (parts, seeds) = from_seeds(cloud, seeds, options)?;
            fold_anchors(&mut parts.labels, &mut seeds);
        }
    }
    Ok((parts, seeds))
}

/// Provisional seeds for the parts that seeded k-means carried off (docs/method.md 4). When a
/// branch comes back (an arm leaving the chest) with no seed on it, Lloyd's iterations can
/// move a seed's cluster onto it: the torso's cluster moves onto the arm, the head's onto
/// the torso, and the part left without a seed of its own takes the head's
/// ([`follow_seeds`]). For each seed whose part does not hold it, the tip of the torso's part
/// nearest to the seed anchors a provisional seed, whose part [`fold_anchors`] gives back
/// to the torso once the frame is clustered again.
fn anchors_of_carried(
    cloud: &Cloud,
    branches: &Branches,
    part_of_row: &[u32],
    seeds: &[Seed],
    torso_part: usize,
) -> Vec<Seed> {
    let Some(torso_id) = seeds.get(torso_part).and_then(|s| s.id) else {
        return Vec::new();
    };
    let inside = part_of_seeds(cloud, part_of_row, seeds);
    let mut rows: Vec<usize> = Vec::new();
    for (p, seed) in seeds.iter().enumerate() {
        if inside[p] == p {
            continue;
        }
        let nearest = branches
            .tips
            .iter()
            .map(|t| t.point)
            .filter(|&r| part_of_row[r] as usize == torso_part)
            .min_by(|&a, &b| {
                distance2(cloud.point(a), &seed.position)
                    .total_cmp(&distance2(cloud.point(b), &seed.position))
            });
        if let Some(r) = nearest.filter(|r| !rows.contains(r)) {
            rows.push(r);
        }
    }
    rows.into_iter()
        .map(|r| Seed {
            id: None,
            parent: Some(torso_id),
            position: cloud.point(r).to_vec(),
        })
        .collect()
}

/// Gives the parts of the provisional seeds of [`anchors_of_carried`] back to their parent's
/// part, and drops those seeds.
fn fold_anchors(part_of_row: &mut [u32], seeds: &mut Vec<Seed>) {
    let m = seeds.len();
    let mut target: Vec<usize> = (0..m).collect();
    for (q, seed) in seeds.iter().enumerate() {
        let parent = seed.parent.filter(|_| seed.id.is_none());
        if let Some(p) = parent.and_then(|pid| seeds.iter().position(|s| s.id == Some(pid))) {
            target[q] = p;
        }
    }
    let kept: Vec<usize> = (0..m).filter(|&q| target[q] == q).collect();
    let mut new_index = vec![0u32; m];
    for (i, &q) in kept.iter().enumerate() {
        new_index[q] = i as u32;
    }
    for l in part_of_row.iter_mut() {
        *l = new_index[target[*l as usize]];
    }
    *seeds = std::mem::take(seeds)
        .into_iter()
        .enumerate()
        .filter_map(|(q, seed)| (target[q] == q).then_some(seed))
        .collect();
}
