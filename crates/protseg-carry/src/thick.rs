//! The body's thick core, given back on the first frame.
//!
//! The embedding's clusters grow from the branches' tips until they meet, and a trunk has no
//! tip of its own: each limb's cluster takes a slab of it (on a horse, a front leg's part is
//! six parts trunk to one part leg). Carried rigidly, such a part moves as its slab does and
//! leaves the swinging leg behind. The core is the body's thick part, found from the voxels
//! alone: the opening of the body by a ball whose radius is half the body's greatest depth
//! (depth: the distance to the outside through the body, from the surface voxels), the
//! connected piece of it that holds the deepest voxel. Limbs, thinner than that ball, fall
//! out of the opening. A part mostly in the core but for a limb (a leg's part with a slab of
//! trunk) gives its share of the core to the part that holds most of the core.
//!
//! On later frames a found part mostly in the core is no protrusion ([`off_core`]): it is
//! not born, nor given a vanished part's id back.
//!
//! There is no core on a body too thin at its resolution for an opening to mean anything
//! (greatest depth under [`MIN_DEPTH`] pitches) or with no thin part to speak of (a core
//! holding more than [`MAX_SHARE`] of the voxels).

use crate::Error;
use protseg_graph::Geometry;
use std::collections::BTreeMap;

/// The least greatest depth, in voxel pitches, for which the core is looked for.
pub const MIN_DEPTH: f64 = 3.0;

/// The largest share of the voxels a core may hold.
pub const MAX_SHARE: f64 = 0.9;

/// The fewest voxels of a part outside the core for it to give its share of the core back:
/// fewer are no limb (as [`crate::rigid::PIECE_VOXELS`], the fewest that pin a rigid motion).
pub const LIMB_VOXELS: usize = crate::rigid::PIECE_VOXELS;

/// Distances through the body (steps between touching voxels, each its length) from the
/// voxels `from` gives a start for, `None` for the others; `f64::INFINITY` where unreached.
fn spread(
    points: &[[f64; 3]],
    touching: &[Vec<u32>],
    from: impl Fn(usize) -> Option<f64>,
) -> Vec<f64> {
    let starts = (0..points.len()).filter_map(|i| from(i).map(|d| (i, d)));
    protseg_graph::shortest_paths(points, |i| touching[i].iter().copied(), starts)
}

/// Which voxels form the body's thick core (see the module's text); none when the body is too
/// thin for one.
pub fn thick_core(points: &[[f64; 3]], touching: &[Vec<u32>], spacing: f64) -> Vec<bool> {
    let none = vec![false; points.len()];
    // A surface voxel lies one pitch from the outside.
    let depth = spread(points, touching, |i| {
        (touching[i].len() < 26).then_some(spacing)
    });
    let Some(deepest) = (0..points.len())
        .filter(|&i| depth[i].is_finite())
        .max_by(|&a, &b| depth[a].total_cmp(&depth[b]).then(b.cmp(&a)))
    else {
        return none;
    };
    if depth[deepest] < MIN_DEPTH * spacing {
        return none;
    }
    let radius = depth[deepest] / 2.0;
    let grown = spread(points, touching, |i| (depth[i] > radius).then_some(0.0));
    // Depth counts a surface voxel's own pitch to the outside; the ball's reach counts it too.
    let opened: Vec<bool> = grown.iter().map(|&d| d <= radius + spacing).collect();
    // The piece of the opening that holds the deepest voxel.
    let mut core = none.clone();
    let mut stack = vec![deepest];
    core[deepest] = true;
    while let Some(i) = stack.pop() {
        for &j in &touching[i] {
            let j = j as usize;
            if opened[j] && !core[j] {
                core[j] = true;
                stack.push(j);
            }
        }
    }
    let held = core.iter().filter(|&&c| c).count();
    if held as f64 > MAX_SHARE * points.len() as f64 {
        return none;
    }
    core
}

/// The parts of `tipped` (found parts holding a tip, by their labels in `found`) of which at
/// most half lies in the `core`: one mostly in the core is a piece of the trunk the embedding
/// cut off, not a protrusion, whatever tip it holds.
pub fn off_core(found: &[i32], tipped: &[u32], core: &[bool]) -> Vec<u32> {
    let mut counts = BTreeMap::<u32, (usize, usize)>::new();
    for (&f, &c) in found.iter().zip(core) {
        if let Ok(f) = u32::try_from(f) {
            let e = counts.entry(f).or_default();
            e.0 += 1;
            e.1 += usize::from(c);
        }
    }
    tipped
        .iter()
        .copied()
        .filter(|t| counts.get(t).is_none_or(|&(n, inside)| inside * 2 <= n))
        .collect()
}

/// The first frame's `labels` with the body's thick core given to the label that holds most
/// of it (ties: the lowest) by the parts that are mostly core but for a limb; unlabelled
/// voxels (`-1`) stay so.
pub fn give_core_back(frame: &Geometry, labels: &mut [i32]) -> Result<(), Error> {
    let core = thick_core(frame.points(), frame.touching()?, frame.spacing()?);
    let mut held = BTreeMap::<i32, usize>::new();
    for (&l, &c) in labels.iter().zip(&core) {
        if c && l >= 0 {
            *held.entry(l).or_default() += 1;
        }
    }
    let Some((&owner, _)) = held.iter().max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0))) else {
        return Ok(());
    };
    let mut sizes = BTreeMap::<i32, usize>::new();
    for &l in labels.iter() {
        *sizes.entry(l).or_default() += 1;
    }
    // A part gives its share of the core back when that share is most of it and a limb of it
    // stays outside: a limb's part with a slab of trunk. A part the core holds whole is a
    // thick protrusion (a head on a thick neck); one with a minority inside is a limb whose
    // root is as thick as the ball (a human arm at the shoulder): both keep their voxels.
    let gives = |l: i32| {
        let (n, inside) = (sizes[&l], held.get(&l).copied().unwrap_or(0));
        inside * 2 > n && n - inside >= LIMB_VOXELS
    };
    for (l, &c) in labels.iter_mut().zip(&core) {
        if c && *l >= 0 && gives(*l) {
            *l = owner;
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 12 x 9 x 9 block with a 3 x 3 rod 30 voxels long out of its end at x = 12.
    fn block_and_rod() -> Vec<[f64; 3]> {
        let mut points = Vec::new();
        for x in 0..12 {
            for y in 0..9 {
                for z in 0..9 {
                    points.push([x as f64, y as f64, z as f64]);
                }
            }
        }
        for x in 12..42 {
            for y in 3..6 {
                for z in 3..6 {
                    points.push([x as f64, y as f64, z as f64]);
                }
            }
        }
        points
    }

    #[test]
    fn the_block_is_the_core_and_the_rod_is_not() {
        let points = block_and_rod();
        let frame = Geometry::new(&points);
        let core = thick_core(&points, frame.touching().unwrap(), 1.0);
        let block = 12 * 9 * 9;
        // The rod's root (the voxels touching the block) may go with it; no more.
        let rod = |c: &[bool]| {
            (0..points.len())
                .filter(|&i| c[i] && points[i][0] >= 13.0)
                .count()
        };
        assert_eq!(rod(&core), 0, "no rod voxel past its root in the core");
        // The opening rounds the block's edges and corners off; its middle is all in.
        let centre = (4 * 9 + 4) * 9 + 4;
        assert!(core[centre]);
        assert!(core[..block].iter().filter(|&&c| c).count() > block / 2);
    }

    #[test]
    fn a_limb_cluster_gives_its_slab_of_the_block_back() {
        let points = block_and_rod();
        let frame = Geometry::new(&points);
        let rod = |labels: &[i32]| {
            (0..points.len())
                .filter(|&i| points[i][0] >= 13.0)
                .all(|i| labels[i] == 1)
        };
        // The rod's cluster reaches four voxels into the block: more of it is block than rod.
        let mut labels: Vec<i32> = points.iter().map(|p| i32::from(p[0] >= 8.0)).collect();
        labels[0] = -1;
        give_core_back(&frame, &mut labels).unwrap();
        assert!(rod(&labels), "the rod keeps its label");
        let centre_of_slab = (10 * 9 + 4) * 9 + 4;
        assert_eq!(labels[centre_of_slab], 0);
        assert_eq!(labels[0], -1);
        // One layer into the block: the rod's cluster is mostly rod and keeps it all.
        let mut labels: Vec<i32> = points.iter().map(|p| i32::from(p[0] >= 11.0)).collect();
        let before = labels.clone();
        give_core_back(&frame, &mut labels).unwrap();
        assert_eq!(labels, before);
        // A cluster the core holds whole (a head on a thick neck) keeps its voxels too.
        let mut labels: Vec<i32> = points
            .iter()
            .map(|p| i32::from(p[0] >= 8.0 && p[0] < 12.0) + 2 * i32::from(p[0] >= 12.0))
            .collect();
        let before = labels.clone();
        give_core_back(&frame, &mut labels).unwrap();
        assert_eq!(labels, before);
    }

    #[test]
    fn a_body_too_thin_or_all_core_keeps_its_labels() {
        // A rod alone: no depth to speak of.
        let rod: Vec<[f64; 3]> = (0..20)
            .flat_map(|x| (0..2).map(move |y| [x as f64, y as f64, 0.0]))
            .collect();
        let frame = Geometry::new(&rod);
        let mut labels: Vec<i32> = (0..rod.len() as i32).map(|i| i % 3).collect();
        let before = labels.clone();
        give_core_back(&frame, &mut labels).unwrap();
        assert_eq!(labels, before);
        // A ball alone is all core: a smaller ball rolls everywhere inside it.
        let ball: Vec<[f64; 3]> = (0..17 * 17 * 17)
            .map(|i| {
                [
                    (i % 17) as f64 - 8.0,
                    (i / 17 % 17) as f64 - 8.0,
                    (i / 289) as f64 - 8.0,
                ]
            })
            .filter(|p| p.iter().map(|c| c * c).sum::<f64>() <= 64.0)
            .collect();
        let frame = Geometry::new(&ball);
        let mut labels: Vec<i32> = ball.iter().map(|p| i32::from(p[0] >= 0.0)).collect();
        let before = labels.clone();
        give_core_back(&frame, &mut labels).unwrap();
        assert_eq!(labels, before);
    }
}
