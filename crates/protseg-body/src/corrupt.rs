//! Corruptions that imitate real multi-camera reconstructions (the paper's section 4.3).
//!
//! Each acts on a voxelised frame with a strength and a seed; the same strength, seed and
//! frame always give the same result.

use crate::grid::{EMPTY, LabelGrid, NEIGHBOURS6};
use crate::model::Body;
use crate::rng::Rng;
use crate::shape::{Primitive, Transform};
use nalgebra::Vector3;

/// A corruption's strength and, optionally, its own seed (else the sequence's seed).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corruption {
    /// What the strength means depends on the corruption (see [`Corruptions`]).
    pub strength: f64,
    /// Seed of this corruption's random choices.
    pub seed: Option<u64>,
}

impl std::str::FromStr for Corruption {
    type Err = String;

    /// Parses `STRENGTH` or `STRENGTH@SEED`.
    fn from_str(s: &str) -> Result<Self, String> {
        let (strength, seed) = match s.split_once('@') {
            Some((a, b)) => (a, Some(b)),
            None => (s, None),
        };
        let strength: f64 = strength
            .trim()
            .parse()
            .map_err(|_| format!("'{strength}' is not a number (expected STRENGTH[@SEED])"))?;
        if !strength.is_finite() || strength < 0.0 {
            return Err(format!("strength {strength} must be a finite number >= 0"));
        }
        let seed = seed
            .map(|t| {
                t.trim()
                    .parse::<u64>()
                    .map_err(|_| format!("'{t}' is not a seed (a non-negative integer)"))
            })
            .transpose()?;
        Ok(Corruption { strength, seed })
    }
}

/// The corruptions applied to a sequence; `None` means off.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Corruptions {
    /// Each voxel is removed with probability `strength` (0 to 1).
    pub dropout: Option<Corruption>,
    /// Boundary voxels are removed, and empty cells next to the boundary filled, each with
    /// probability `strength` (0 to 1).
    pub noise: Option<Corruption>,
    /// A gap `strength` voxels wide is cut across each of the model's hole sites (the wrists
    /// of the human), at a position that moves a little from frame to frame.
    pub holes: Option<Corruption>,
    /// The model's missing part (the human's head) is absent for a run of consecutive frames,
    /// `strength` of the sequence long (0 to 1).
    pub missing: Option<Corruption>,
    /// `strength` small blobs per frame (on average), disconnected from the body, labelled -1.
    pub clutter: Option<Corruption>,
    /// The model's two fuse chains (the legs) are bridged along `strength` of their length
    /// (0 to 1), as loose trousers or a skirt would join them.
    pub fuse: Option<Corruption>,
}

impl Corruptions {
    /// The corruptions that are on, by name and value, for the manifest.
    pub fn describe(&self) -> Vec<(&'static str, Corruption)> {
        [
            ("dropout", self.dropout),
            ("noise", self.noise),
            ("holes", self.holes),
            ("missing", self.missing),
            ("clutter", self.clutter),
            ("fuse-legs", self.fuse),
        ]
        .into_iter()
        .filter_map(|(n, c)| c.map(|c| (n, c)))
        .collect()
    }
}

/// Removes each occupied cell with probability `p`.
pub fn dropout(grid: &mut LabelGrid, p: f64, rng: &mut Rng) {
    for label in grid.labels.iter_mut() {
        if *label != EMPTY && rng.uniform() < p {
            *label = EMPTY;
        }
    }
}

/// Removes boundary cells and fills empty cells next to the boundary, each with probability
/// `p`; decisions are taken on the frame as it was, so the order of cells does not matter.
pub fn surface_noise(grid: &mut LabelGrid, p: f64, rng: &mut Rng) {
    let mut changes = Vec::new();
    for i in 0..grid.labels.len() {
        let c = grid.cell(i);
        if grid.labels[i] != EMPTY {
            if grid.on_boundary(i) && rng.uniform() < p {
                changes.push((i, EMPTY));
            }
        } else {
            let touching = NEIGHBOURS6
                .iter()
                .map(|o| grid.label([c[0] + o[0], c[1] + o[1], c[2] + o[2]]))
                .find(|&l| l != EMPTY);
            if let Some(l) = touching
                && rng.uniform() < p
            {
                changes.push((i, l));
            }
        }
    }
    for (i, l) in changes {
        grid.labels[i] = l;
    }
}

/// Cuts a slab `width` voxels thick across the first primitive of `link`, at position `u`
/// along its axis, removing the cells within 1.5 radii of the axis.
pub fn cut_hole(
    grid: &mut LabelGrid,
    model: &Body,
    world: &[Transform],
    link: usize,
    u: f64,
    width: f64,
) {
    let Some(Primitive::Capsule { a, b, radius }) = model.links[link]
        .shapes
        .first()
        .map(|s| s.transformed(&world[link]))
    else {
        return;
    };
    let axis = (b - a).normalize();
    let centre = a + (b - a) * u;
    let half = 0.5 * width * grid.voxel_size;
    let reach = 1.5 * radius;
    let slab = Primitive::Capsule {
        a: centre - axis * half,
        b: centre + axis * half,
        radius: reach,
    };
    let (lo, hi) = slab.aabb();
    let h = grid.voxel_size;
    for x in (lo.x / h).ceil() as i32..=(hi.x / h).floor() as i32 {
        for y in (lo.y / h).ceil() as i32..=(hi.y / h).floor() as i32 {
            for z in (lo.z / h).ceil() as i32..=(hi.z / h).floor() as i32 {
                let c = [x, y, z];
                let p = grid.centre(c);
                let along = (p - centre).dot(&axis);
                let off_axis = (p - centre - axis * along).norm();
                if along.abs() <= half
                    && off_axis <= reach
                    && let Some(i) = grid.index(c)
                {
                    grid.labels[i] = EMPTY;
                }
            }
        }
    }
}

/// Removes every cell labelled with one of `links`.
pub fn remove_links(grid: &mut LabelGrid, links: &[usize]) {
    for label in grid.labels.iter_mut() {
        if *label >= 0 && links.contains(&(*label as usize)) {
            *label = EMPTY;
        }
    }
}

/// Adds about `mean` blobs (balls of radius 1 to 3 voxels, label -1) at random places in
/// the grid that are at least three voxels from any occupied cell.
pub fn clutter(grid: &mut LabelGrid, mean: f64, rng: &mut Rng) {
    let mut count = mean.floor() as usize;
    if rng.uniform() < mean.fract() {
        count += 1;
    }
    let occupied = |grid: &LabelGrid, c: [i32; 3], reach: i32| {
        for dx in -reach..=reach {
            for dy in -reach..=reach {
                for dz in -reach..=reach {
                    let l = grid.label([c[0] + dx, c[1] + dy, c[2] + dz]);
                    if l != EMPTY {
                        return true;
                    }
                }
            }
        }
        false
    };
    for _ in 0..count {
        for _attempt in 0..64 {
            let c = [0, 1, 2].map(|k| grid.origin[k] + rng.below(grid.dims[k] as u64) as i32);
            let r = 1 + rng.below(3) as i32;
            if occupied(grid, c, r + 3) {
                continue;
            }
            for dx in -r..=r {
                for dy in -r..=r {
                    for dz in -r..=r {
                        if dx * dx + dy * dy + dz * dz <= r * r
                            && let Some(i) = grid.index([c[0] + dx, c[1] + dy, c[2] + dz])
                        {
                            grid.labels[i] = -1;
                        }
                    }
                }
            }
            break;
        }
    }
}

/// Bridges two chains of capsule links along `fraction` of their length, from their bases.
pub fn fuse(
    grid: &mut LabelGrid,
    model: &Body,
    world: &[Transform],
    chains: &(Vec<usize>, Vec<usize>),
    fraction: f64,
) {
    let axis = |chain: &[usize]| -> Vec<(usize, Vector3<f64>, Vector3<f64>, f64)> {
        chain
            .iter()
            .filter_map(
                |&l| match model.links[l].shapes.first()?.transformed(&world[l]) {
                    Primitive::Capsule { a, b, radius } => Some((l, a, b, radius)),
                    Primitive::Ellipsoid { .. } => None,
                },
            )
            .collect()
    };
    let (left, right) = (axis(&chains.0), axis(&chains.1));
    let length = |c: &[(usize, Vector3<f64>, Vector3<f64>, f64)]| {
        c.iter().map(|s| (s.2 - s.1).norm()).sum::<f64>()
    };
    let point_at = |c: &[(usize, Vector3<f64>, Vector3<f64>, f64)], mut s: f64| {
        for seg in c {
            let l = (seg.2 - seg.1).norm();
            if s <= l {
                return (seg.1 + (seg.2 - seg.1) * (s / l), seg.3);
            }
            s -= l;
        }
        let last = c[c.len() - 1];
        (last.2, last.3)
    };
    if left.is_empty() || right.is_empty() {
        return;
    }
    let candidates: Vec<(usize, Primitive)> = left
        .iter()
        .chain(&right)
        .map(|&(l, a, b, radius)| (l, Primitive::Capsule { a, b, radius }))
        .collect();
    let reach = fraction.clamp(0.0, 1.0) * length(&left).min(length(&right));
    let step = 0.5 * grid.voxel_size;
    let mut s = 0.0;
    while s <= reach {
        let (pa, ra) = point_at(&left, s);
        let (pb, rb) = point_at(&right, s);
        let bridge = Primitive::Capsule {
            a: pa,
            b: pb,
            radius: 0.75 * ra.min(rb),
        };
        grid.fill_between(&bridge, &candidates);
        s += step;
    }
}
