//! A dense, bounded voxel grid that carries a link id per cell: the workspace in which a
//! frame is voxelised, corrupted and finally listed as points.

use crate::shape::Primitive;
use nalgebra::Vector3;
use protseg_voxel::GridPoint;
use protseg_voxel::fixture::LabelledFrame;

/// Label of a cell that holds no voxel.
pub const EMPTY: i32 = i32::MIN;

/// A box of cells `origin .. origin + dims`; the centre of cell `c` is `c * voxel_size`.
#[derive(Debug, Clone)]
pub struct LabelGrid {
    /// Edge of a cell, metres.
    pub voxel_size: f64,
    /// LabelGrid coordinates of the first cell.
    pub origin: GridPoint,
    /// Number of cells along each axis.
    pub dims: [usize; 3],
    /// Per cell: [`EMPTY`], `-1` (clutter) or a link id.
    pub labels: Vec<i32>,
    /// Per cell: the signed distance to the surface of the labelling link (negative inside).
    depth: Vec<f32>,
}

/// The 26 neighbour offsets of a cell.
pub fn neighbours26() -> impl Iterator<Item = [i32; 3]> {
    (0..27)
        .filter(|&i| i != 13)
        .map(|i| [i / 9 - 1, (i / 3) % 3 - 1, i % 3 - 1])
}

/// The 6 face-neighbour offsets of a cell.
pub const NEIGHBOURS6: [[i32; 3]; 6] = [
    [1, 0, 0],
    [-1, 0, 0],
    [0, 1, 0],
    [0, -1, 0],
    [0, 0, 1],
    [0, 0, -1],
];

impl LabelGrid {
    /// An empty grid covering the box `lo .. hi` (metres) plus `margin` cells on every side.
    pub fn covering(lo: Vector3<f64>, hi: Vector3<f64>, voxel_size: f64, margin: i32) -> Self {
        let first = |v: f64| (v / voxel_size).ceil() as i32 - margin;
        let last = |v: f64| (v / voxel_size).floor() as i32 + margin;
        let origin = [first(lo.x), first(lo.y), first(lo.z)];
        let end = [last(hi.x), last(hi.y), last(hi.z)];
        let dims = [0, 1, 2].map(|k| (end[k] - origin[k] + 1).max(1) as usize);
        let cells = dims[0] * dims[1] * dims[2];
        LabelGrid {
            voxel_size,
            origin,
            dims,
            labels: vec![EMPTY; cells],
            depth: vec![f32::INFINITY; cells],
        }
    }

    /// The index of cell `c` in the arrays, if it is inside the grid.
    pub fn index(&self, c: GridPoint) -> Option<usize> {
        let mut local = [0usize; 3];
        for k in 0..3 {
            let d = c[k] - self.origin[k];
            if d < 0 || d as usize >= self.dims[k] {
                return None;
            }
            local[k] = d as usize;
        }
        Some((local[0] * self.dims[1] + local[1]) * self.dims[2] + local[2])
    }

    /// The grid coordinates of the cell at `index`.
    pub fn cell(&self, index: usize) -> GridPoint {
        let z = index % self.dims[2];
        let y = (index / self.dims[2]) % self.dims[1];
        let x = index / (self.dims[1] * self.dims[2]);
        [
            self.origin[0] + x as i32,
            self.origin[1] + y as i32,
            self.origin[2] + z as i32,
        ]
    }

    /// The centre of a cell, metres.
    pub fn centre(&self, c: GridPoint) -> Vector3<f64> {
        Vector3::new(c[0] as f64, c[1] as f64, c[2] as f64) * self.voxel_size
    }

    /// The label of cell `c` ([`EMPTY`] outside the grid).
    pub fn label(&self, c: GridPoint) -> i32 {
        self.index(c).map_or(EMPTY, |i| self.labels[i])
    }

    /// Calls `f(cell, centre)` for every cell whose centre lies in the bounding box of `shape`.
    fn for_cells_in(&self, shape: &Primitive, mut f: impl FnMut(usize, &Vector3<f64>)) {
        let (lo, hi) = shape.aabb();
        let h = self.voxel_size;
        let lo_c = [lo.x, lo.y, lo.z].map(|v| (v / h).ceil() as i32);
        let hi_c = [hi.x, hi.y, hi.z].map(|v| (v / h).floor() as i32);
        for x in lo_c[0]..=hi_c[0] {
            for y in lo_c[1]..=hi_c[1] {
                for z in lo_c[2]..=hi_c[2] {
                    let c = [x, y, z];
                    if let Some(i) = self.index(c) {
                        f(i, &self.centre(c));
                    }
                }
            }
        }
    }

    /// Fills the cells whose centres are inside `shape`; a cell inside several links gets the
    /// link it is deepest in (the closest generating link).
    pub fn rasterise(&mut self, link: usize, shape: &Primitive) {
        let mut updates = Vec::new();
        self.for_cells_in(shape, |i, p| {
            let d = shape.signed_distance(p) as f32;
            if d <= 0.0 && d < self.depth[i] {
                updates.push((i, d));
            }
        });
        for (i, d) in updates {
            self.depth[i] = d;
            self.labels[i] = link as i32;
        }
    }

    /// Fills the empty cells inside `shape` with the link among `candidates` whose surface is
    /// nearest (used to bridge two limbs).
    pub fn fill_between(&mut self, shape: &Primitive, candidates: &[(usize, Primitive)]) {
        let mut updates = Vec::new();
        self.for_cells_in(shape, |i, p| {
            if self.labels[i] == EMPTY && shape.signed_distance(p) <= 0.0 {
                let best = candidates
                    .iter()
                    .map(|(l, s)| (s.signed_distance(p), *l))
                    .min_by(|a, b| a.0.total_cmp(&b.0));
                if let Some((d, l)) = best {
                    updates.push((i, l, d as f32));
                }
            }
        });
        for (i, l, d) in updates {
            self.labels[i] = l as i32;
            self.depth[i] = d;
        }
    }

    /// Whether the cell at `index` has an empty face neighbour.
    pub fn on_boundary(&self, index: usize) -> bool {
        let c = self.cell(index);
        NEIGHBOURS6
            .iter()
            .any(|o| self.label([c[0] + o[0], c[1] + o[1], c[2] + o[2]]) == EMPTY)
    }

    /// Keeps only the cells that have an empty face neighbour (a one-voxel shell).
    pub fn keep_surface(&mut self) {
        let interior: Vec<usize> = (0..self.labels.len())
            .filter(|&i| self.labels[i] != EMPTY && !self.on_boundary(i))
            .collect();
        for i in interior {
            self.labels[i] = EMPTY;
        }
    }

    /// The occupied cells in grid order (x, then y, then z), with their labels.
    pub fn to_frame(&self) -> LabelledFrame {
        let mut frame = LabelledFrame::default();
        for (i, &l) in self.labels.iter().enumerate() {
            if l != EMPTY {
                frame.points.push(self.cell(i));
                frame.truth.push(l);
            }
        }
        frame
    }
}
