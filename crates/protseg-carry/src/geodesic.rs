//! Geodesic carrying: the labels of a part whose rigid fit failed, carried by where its voxels
//! lie along the body instead of where they lie in space.
//!
//! A limb that swings far between frames (a galloping leg) leaves its ICP ([`crate::rigid`])
//! in a wrong minimum, and its labels go to whatever lies where the rigid limb would be. But a
//! limb that turns at its joint keeps its distances along the body. Each voxel is described
//! by its shortest-path distances, through touching voxels, to [`LANDMARKS`] voxels spread
//! over the body's core (the largest part within the largest piece of touching voxels, by
//! farthest-point sampling; moved onto the next frame's largest piece by the core's own rigid
//! motion, which a large part fits well); each voxel of the next frame then takes the label of
//! the previous frame's voxel whose distances are nearest.
//!
//! Distances along the body have their own failure: a contact (a hand on the hip, a hoof on
//! the belly) is a short cut, and the voxels past it look nearer the core than they are, where
//! rigid motion does not care. So the geodesic labels replace the rigid ones only for a part
//! that both fits the frame's surface badly (its ICP's residual, a root mean square, above
//! [`FAR`] pitches) and disagrees with its geodesic carry (the two sets' overlap below
//! [`AGREE`] of their union), and never for the core (docs/experiments/2026-12-21-geodesic-carry.md).

use crate::Error;
use crate::rigid::Rigid;
use protseg_graph::{EdgeLengths, NearestIndex, components_of, distance2};
use rayon::prelude::*;

/// Landmarks on the core: enough that two limbs joined to it side by side (two legs at the
/// hips) differ in their distances to several of them.
pub const LANDMARKS: usize = 64;

/// A part's ICP residual, in voxel pitches, above which its rigid fit no longer lies on the
/// frame's surface: a part matched to its own voxelised surface fits within about half a pitch
/// (the voxels' own steps), so beyond 0.9 a good share of it lies off the body.
pub const FAR: f64 = 0.9;

/// The overlap (intersection over union) below which a part's rigid and geodesic carries
/// disagree.
pub const AGREE: f64 = 0.8;

/// One frame as geodesic carrying reads it.
pub struct Frame<'a> {
    /// Its voxels.
    pub points: &'a [[f64; 3]],
    /// Each voxel's touching voxels ([`protseg_graph::Geometry::touching`]).
    pub touching: &'a [Vec<u32>],
}

/// `carried` (the labels rigid motion carried from `before`, labelled `labels`, onto `after`)
/// with the labels of the parts in `far` (those whose rigid fit failed: residual above
/// [`FAR`]) replaced by their geodesic carry where the two disagree; `core_motion` is the
/// rigid motion of the core (the largest part of `labels`), which is never replaced. Returns
/// the parts replaced.
pub fn rescue(
    before: &Frame,
    labels: &[i32],
    after: &Frame,
    core_motion: &Rigid,
    far: &[u32],
    carried: &mut [i32],
) -> Result<Vec<u32>, Error> {
    if before.points.len() != labels.len() || after.points.len() != carried.len() {
        return Err(Error::Fit(format!(
            "{} voxels with {} labels, {} with {}",
            before.points.len(),
            labels.len(),
            after.points.len(),
            carried.len()
        )));
    }
    let Some(core) = largest(labels) else {
        return Ok(Vec::new());
    };
    let far: Vec<u32> = far.iter().copied().filter(|&l| l != core).collect();
    if far.is_empty() {
        return Ok(Vec::new());
    }
    // Landmarks only on the body's main piece, in both frames: one on a stray piece (cow
    // frame 0141 had a 3-voxel piece of the core apart from the rest) is the same unreachable
    // distance from every voxel of the body, so every query lies about as far from every row
    // and the tree's search visits all of it (seconds instead of a tenth of one).
    let main_before = main_piece(before.touching);
    let members: Vec<usize> = (0..labels.len())
        .filter(|&i| labels[i] == core as i32 && main_before[i])
        .collect();
    if members.is_empty() {
        // The core lies wholly apart from the body's main piece: no landmark would reach the
        // body, so the rigid labels stay.
        return Ok(Vec::new());
    }
    let marks = spread(before.points, &members, LANDMARKS);
    let moved: Vec<[f64; 3]> = marks
        .iter()
        .map(|&i| core_motion.apply(before.points[i]))
        .collect();
    let main_after = main_piece(after.touching);
    let body: Vec<usize> = (0..after.points.len()).filter(|&j| main_after[j]).collect();
    let body_points: Vec<[f64; 3]> = body.iter().map(|&j| after.points[j]).collect();
    let onto: Vec<usize> = NearestIndex::new(&body_points, 1)?
        .nearest(&moved)?
        .into_iter()
        .map(|(j, _)| body[j as usize])
        .collect();
    let mut from = descriptors(before, &marks);
    let mut to = descriptors(after, &onto);
    principal_axes(&mut from, &mut to, marks.len());
    let tree = Tree::new(&from, marks.len());
    let geodesic: Vec<i32> = (0..after.points.len())
        .into_par_iter()
        .map(|q| labels[tree.nearest(&to[q * marks.len()..(q + 1) * marks.len()])])
        .collect();
    let mut replaced = Vec::new();
    for &l in &far {
        let l = l as i32;
        let (mut both, mut either) = (0usize, 0usize);
        for (&r, &g) in carried.iter().zip(&geodesic) {
            both += usize::from(r == l && g == l);
            either += usize::from(r == l || g == l);
        }
        if either > 0 && (both as f64) < AGREE * either as f64 {
            replaced.push(l as u32);
        }
    }
    let swapped = |l: i32| replaced.iter().any(|&r| r as i32 == l);
    for (r, &g) in carried.iter_mut().zip(&geodesic) {
        if swapped(*r) || swapped(g) {
            *r = g;
        }
    }
    Ok(replaced)
}

/// Whether each voxel lies in the frame's largest piece of touching voxels (of a tie, the
/// piece holding the lowest voxel).
fn main_piece(touching: &[Vec<u32>]) -> Vec<bool> {
    let (piece, sizes) = components_of(touching.len(), |i| touching[i].iter().copied());
    let biggest = (0..sizes.len())
        .max_by(|&a, &b| sizes[a].cmp(&sizes[b]).then(b.cmp(&a)))
        .unwrap_or(0) as u32;
    piece.iter().map(|&p| p == biggest).collect()
}

/// The label with the most voxels (the lowest of a tie).
pub fn largest(labels: &[i32]) -> Option<u32> {
    let mut counts = std::collections::BTreeMap::new();
    for l in labels.iter().filter_map(|&l| u32::try_from(l).ok()) {
        *counts.entry(l).or_insert(0usize) += 1;
    }
    counts
        .into_iter()
        .max_by(|a, b| a.1.cmp(&b.1).then(b.0.cmp(&a.0)))
        .map(|(l, _)| l)
}

/// `m` of `members` spread by farthest-point sampling (Euclidean), from the first member;
/// fewer when there are fewer members.
fn spread(points: &[[f64; 3]], members: &[usize], m: usize) -> Vec<usize> {
    let Some(&first) = members.first() else {
        return Vec::new();
    };
    let mut chosen = vec![first];
    let mut gap: Vec<f64> = members
        .iter()
        .map(|&i| distance2(&points[i], &points[first]))
        .collect();
    while chosen.len() < m.min(members.len()) {
        let (k, _) = gap
            .iter()
            .enumerate()
            .max_by(|a, b| a.1.total_cmp(b.1).then(b.0.cmp(&a.0)))
            .unwrap_or((0, &0.0));
        let next = members[k];
        chosen.push(next);
        for (g, &i) in gap.iter_mut().zip(members) {
            *g = g.min(distance2(&points[i], &points[next]));
        }
    }
    chosen
}

/// Each voxel's shortest-path distances through touching voxels to each of `marks`, row by
/// row (one row of `marks.len()` per voxel). A voxel no landmark reaches (a piece apart from
/// the body) gets a distance longer than any path in the frame, so that it matches only
/// voxels as far apart.
fn descriptors(frame: &Frame, marks: &[usize]) -> Vec<f64> {
    let edges = EdgeLengths::new(frame.points, |i| frame.touching[i].iter().copied());
    let columns: Vec<Vec<f64>> = marks
        .par_iter()
        .map(|&s| edges.shortest_paths([(s, 0.0)]))
        .collect();
    let apart = unreachable(frame.points);
    let n = frame.points.len();
    let mut rows = vec![0.0; n * marks.len()];
    for (c, column) in columns.iter().enumerate() {
        for (i, &d) in column.iter().enumerate() {
            rows[i * marks.len() + c] = if d.is_finite() { d } else { apart };
        }
    }
    rows
}

/// `from` and `to` (rows of `dims` numbers) turned onto the principal axes of `from`'s rows,
/// the widest first: distances between rows do not change, and the k-d tree's few levels of
/// cuts then fall along the directions the rows spread in (the descriptors' numbers are
/// strongly correlated: neighbouring landmarks give nearly the same distances). The axes come
/// from at most [`AXES_SAMPLE`] rows spread over `from`: any axes keep the distances, so a
/// sample costs nothing in exactness.
fn principal_axes(from: &mut [f64], to: &mut [f64], dims: usize) {
    let n = from.len().checked_div(dims).unwrap_or(0);
    if n < 2 {
        return;
    }
    // Row-major rows of `dims` are the columns of a column-major `dims` x n matrix.
    let step = n.div_ceil(AXES_SAMPLE);
    let sample: Vec<usize> = (0..n).step_by(step).collect();
    let mut columns =
        nalgebra::DMatrix::from_fn(dims, sample.len(), |j, c| from[sample[c] * dims + j]);
    let mean = columns.column_mean();
    for mut column in columns.column_iter_mut() {
        column -= &mean;
    }
    let eigen = (&columns * columns.transpose()).symmetric_eigen();
    let mut order: Vec<usize> = (0..dims).collect();
    order.sort_by(|&a, &b| eigen.eigenvalues[b].total_cmp(&eigen.eigenvalues[a]));
    let turn = nalgebra::DMatrix::from_fn(dims, dims, |k, j| eigen.eigenvectors[(j, order[k])]);
    for set in [from, to] {
        set.par_chunks_mut(dims * 1024).for_each(|chunk| {
            let rows = nalgebra::DMatrixView::from_slice(chunk, dims, chunk.len() / dims);
            let turned = &turn * rows;
            chunk.copy_from_slice(turned.as_slice());
        });
    }
}

/// Rows enough to find the descriptors' principal axes.
const AXES_SAMPLE: usize = 4096;

/// A distance longer than any shortest path through the frame's voxels: each step is at most
/// the bounding box's diagonal.
fn unreachable(points: &[[f64; 3]]) -> f64 {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    let diagonal = distance2(&lo, &hi).sqrt();
    2.0 * diagonal * (points.len() as f64 + 1.0)
}

/// An exact nearest-neighbour search over rows of `dims` numbers (a k-d tree, cut at the
/// median of the widest dimension): the descriptors are many numbers but lie near a
/// three-dimensional set (the body), where a k-d tree prunes well.
struct Tree<'a> {
    rows: &'a [f64],
    dims: usize,
    /// Row indices, ordered so that each node's rows are a contiguous range.
    order: Vec<usize>,
    nodes: Vec<Node>,
}

/// A node of [`Tree`]: a leaf holds `order[start..end]`; an inner node cuts on `dim` at
/// `value`, its children at `left` and `left + 1`.
struct Node {
    start: usize,
    end: usize,
    dim: usize,
    value: f64,
    left: usize,
}

/// Rows per leaf.
const LEAF: usize = 16;

impl<'a> Tree<'a> {
    fn new(rows: &'a [f64], dims: usize) -> Tree<'a> {
        let n = rows.len().checked_div(dims).unwrap_or(0);
        let mut tree = Tree {
            rows,
            dims,
            order: (0..n).collect(),
            nodes: vec![Node {
                start: 0,
                end: n,
                dim: 0,
                value: 0.0,
                left: 0,
            }],
        };
        let mut pending = vec![0];
        while let Some(node) = pending.pop() {
            let (start, end) = (tree.nodes[node].start, tree.nodes[node].end);
            if end - start <= LEAF {
                continue;
            }
            let dim = tree.widest(start, end);
            let mid = (start + end) / 2;
            let at = |i: usize| rows[i * dims + dim];
            tree.order[start..end]
                .select_nth_unstable_by(mid - start, |&a, &b| at(a).total_cmp(&at(b)));
            let left = tree.nodes.len();
            tree.nodes[node].dim = dim;
            tree.nodes[node].value = at(tree.order[mid]);
            tree.nodes[node].left = left;
            for (s, e) in [(start, mid), (mid, end)] {
                tree.nodes.push(Node {
                    start: s,
                    end: e,
                    dim: 0,
                    value: 0.0,
                    left: 0,
                });
            }
            pending.extend([left, left + 1]);
        }
        tree
    }

    /// The dimension along which the rows `order[start..end]` spread most.
    fn widest(&self, start: usize, end: usize) -> usize {
        (0..self.dims)
            .map(|d| {
                let (lo, hi) = self.order[start..end].iter().fold(
                    (f64::INFINITY, f64::NEG_INFINITY),
                    |(lo, hi), &i| {
                        let v = self.rows[i * self.dims + d];
                        (lo.min(v), hi.max(v))
                    },
                );
                (d, hi - lo)
            })
            .max_by(|a, b| a.1.total_cmp(&b.1).then(b.0.cmp(&a.0)))
            .map_or(0, |(d, _)| d)
    }

    /// The row nearest `query` (squared Euclidean; the lowest index of a tie).
    fn nearest(&self, query: &[f64]) -> usize {
        let mut best = (f64::INFINITY, usize::MAX);
        let mut offsets = vec![0.0; self.dims];
        self.search(0, 0.0, &mut offsets, query, &mut best);
        best.1
    }

    /// [`Tree::nearest`] below `node`, whose cell lies `offsets` from `query` along each
    /// dimension (zero where the query lies within the cell's range), `bound` their squares'
    /// sum: a lower bound on the distance to any of its rows, tighter than any one offset's
    /// (Arya and Mount's incremental distance).
    fn search(
        &self,
        node: usize,
        bound: f64,
        offsets: &mut [f64],
        query: &[f64],
        best: &mut (f64, usize),
    ) {
        let Node {
            start,
            end,
            dim,
            value,
            left,
        } = self.nodes[node];
        if left == 0 {
            for &i in &self.order[start..end] {
                let row = &self.rows[i * self.dims..(i + 1) * self.dims];
                if let Some(d) = within(row, query, best.0)
                    && (d < best.0 || (d == best.0 && i < best.1))
                {
                    *best = (d, i);
                }
            }
            return;
        }
        let gap = query[dim] - value;
        let (near, far) = if gap < 0.0 {
            (left, left + 1)
        } else {
            (left + 1, left)
        };
        self.search(near, bound, offsets, query, best);
        let was = offsets[dim];
        let far_bound = bound - was * was + gap * gap;
        if far_bound <= best.0 {
            offsets[dim] = gap;
            self.search(far, far_bound, offsets, query, best);
            offsets[dim] = was;
        }
    }
}

/// The squared distance between `row` and `query` if it is at most `limit`, summed in order
/// (the same bits as a whole sum) and given up after any eight numbers that pass `limit`:
/// the rows are on their principal axes, widest first, so most rows are given up early.
fn within(row: &[f64], query: &[f64], limit: f64) -> Option<f64> {
    let mut d = 0.0;
    for (a, b) in row.chunks(8).zip(query.chunks(8)) {
        for (x, y) in a.iter().zip(b) {
            d += (x - y) * (x - y);
        }
        if d > limit {
            return None;
        }
    }
    Some(d)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_tree_finds_the_nearest_row() {
        // Rows on a helix in 6 numbers; queries off it.
        let dims = 6;
        let row = |t: f64| {
            vec![
                t.cos(),
                t.sin(),
                0.1 * t,
                (2.0 * t).cos(),
                0.3 * t.sin(),
                t * t * 0.01,
            ]
        };
        let rows: Vec<f64> = (0..500).flat_map(|i| row(i as f64 * 0.05)).collect();
        let tree = Tree::new(&rows, dims);
        for k in 0..50 {
            let mut q = row(k as f64 * 0.47 + 0.013);
            q[0] += 0.01 * k as f64;
            let brute = (0..500)
                .min_by(|&a, &b| {
                    let d = |i: usize| -> f64 {
                        rows[i * dims..(i + 1) * dims]
                            .iter()
                            .zip(&q)
                            .map(|(x, y)| (x - y) * (x - y))
                            .sum()
                    };
                    d(a).total_cmp(&d(b))
                })
                .unwrap_or(0);
            assert_eq!(tree.nearest(&q), brute);
        }
    }

    /// An L of voxels: a trunk along x (label 0, 3 by 3 in section) and a leg (label 1)
    /// down from its end at x = `end`, along -y, turned by `turn` radians about z at its top.
    fn body(turn: f64) -> (Vec<[f64; 3]>, Vec<i32>) {
        let mut points = Vec::new();
        let mut labels = Vec::new();
        for x in 0..30 {
            for y in 0..3 {
                for z in 0..3 {
                    points.push([x as f64, y as f64, z as f64]);
                    labels.push(0);
                }
            }
        }
        let (c, s) = (turn.cos(), turn.sin());
        let mut seen = std::collections::BTreeSet::new();
        for step in 1..=16 {
            for w in 0..3 {
                for z in 0..3 {
                    // Along the leg's axis (down, turned), w across it.
                    let (ax, ay) = (s * step as f64, -c * step as f64);
                    let p = [(27.0 + w as f64 + ax).round(), ay.round(), z as f64];
                    if seen.insert([p[0] as i64, p[1] as i64, p[2] as i64]) && p[1] < 0.0 {
                        points.push(p);
                        labels.push(1);
                    }
                }
            }
        }
        (points, labels)
    }

    fn touching(points: &[[f64; 3]]) -> Vec<Vec<u32>> {
        protseg_graph::Geometry::new(points)
            .touching()
            .map(<[Vec<u32>]>::to_vec)
            .unwrap_or_else(|e| panic!("{e}"))
    }

    /// The leg of [`body`] carried from `before` to `after` as if it had stayed (its new place
    /// labelled trunk, nothing leg), then rescued; the parts replaced and the labels.
    fn rescue_swung_leg(
        before: &[[f64; 3]],
        labels: &[i32],
        after: &[[f64; 3]],
    ) -> (Vec<u32>, Vec<i32>) {
        let (tb, ta) = (touching(before), touching(after));
        let mut carried: Vec<i32> = after
            .iter()
            .map(|p| i32::from(p[1] < 0.0 && p[0] < 30.0 && p[0] >= 27.0 && p[1] < -8.0))
            .collect();
        let replaced = rescue(
            &Frame {
                points: before,
                touching: &tb,
            },
            labels,
            &Frame {
                points: after,
                touching: &ta,
            },
            &Rigid::IDENTITY,
            &[1],
            &mut carried,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        (replaced, carried)
    }

    fn assert_mostly_right(carried: &[i32], truth: &[i32]) {
        let right = carried.iter().zip(truth).filter(|(a, b)| a == b).count();
        assert!(
            right as f64 >= 0.95 * truth.len() as f64,
            "{right} of {}",
            truth.len()
        );
    }

    #[test]
    fn a_limb_that_swung_far_keeps_its_label() {
        let (before, labels) = body(0.0);
        let (after, truth) = body(1.0);
        let (replaced, carried) = rescue_swung_leg(&before, &labels, &after);
        assert_eq!(replaced, vec![1]);
        assert_mostly_right(&carried, &truth);
        // The core is never replaced, and a part that agrees stays as it was.
        let ta = touching(&after);
        let mut same = truth.clone();
        let none = rescue(
            &Frame {
                points: &after,
                touching: &ta,
            },
            &truth,
            &Frame {
                points: &after,
                touching: &ta,
            },
            &Rigid::IDENTITY,
            &[0, 1],
            &mut same,
        )
        .unwrap_or_else(|e| panic!("{e}"));
        assert!(none.is_empty());
        assert_eq!(same, truth);
    }

    #[test]
    fn landmarks_stay_off_a_stray_piece_of_the_core() {
        // The same swung leg, with three voxels of trunk apart from the body in both frames:
        // the main piece leaves them out, and the leg is still carried along the body.
        let stray = [[100.0, 0.0, 0.0], [101.0, 0.0, 0.0], [101.0, 1.0, 0.0]];
        let (mut before, mut labels) = body(0.0);
        let (mut after, mut truth) = body(1.0);
        for p in stray {
            before.push(p);
            labels.push(0);
            after.push(p);
            truth.push(0);
        }
        let main = main_piece(&touching(&before));
        assert_eq!(main.iter().filter(|&&m| !m).count(), 3);
        assert!(!main[before.len() - 1]);
        let (replaced, carried) = rescue_swung_leg(&before, &labels, &after);
        assert_eq!(replaced, vec![1]);
        assert_mostly_right(&carried, &truth);
    }
}
