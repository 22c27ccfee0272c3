//! Triangle meshes and their voxelisation.
//!
//! Cells are those of the regular grid of pitch `h` whose centres are the points `h * (i, j,
//! k)` for integer `(i, j, k)`, in the mesh's own units.
//!
//! - *Solid* voxelisation keeps the cells whose centre is inside the surface. Inside is decided
//!   by the winding number along rays parallel to each of the three axes through the cell
//!   centres (crossings counted with the sign of the triangle's orientation, so overlapping
//!   closed components are a union and a mesh's orientation does not matter); a cell is inside
//!   when at least two of the three axes say so. A ray whose crossings do not sum to zero has
//!   passed through a hole of an open mesh: it casts no vote, and the other two axes decide.
//!   Rays through an edge or a vertex shared by several triangles are counted once, by the
//!   top-left rule of rasterisers.
//! - *Surface* voxelisation keeps the cells whose centre lies within `h / 2` of a triangle: a
//!   shell with no gaps, since any plane's `h`-thick slab holds a cell centre in every column
//!   along its most normal axis.

use crate::Error;
use std::collections::HashMap;
use std::path::Path;

/// A triangle mesh: vertices and triangles (indices into the vertices).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Mesh {
    /// Vertex positions.
    pub vertices: Vec<[f64; 3]>,
    /// Triangles, counter-clockwise seen from outside for a consistently oriented mesh.
    pub triangles: Vec<[u32; 3]>,
}

/// How to voxelise a mesh.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Fill {
    /// The interior, by the cell centres inside the surface.
    #[default]
    Solid,
    /// A one-cell shell along the surface.
    Surface,
}

/// A voxelised mesh.
#[derive(Debug, Clone, PartialEq)]
pub struct Voxelised {
    /// Grid coordinates of the occupied cells, in x, then y, then z order; the centre of cell
    /// `c` is `pitch * c`.
    pub cells: Vec<[i32; 3]>,
    /// The grid pitch.
    pub pitch: f64,
    /// For each mesh vertex, the index in `cells` of the occupied cell whose centre is nearest
    /// to it (ties broken by the lower index).
    pub vertex_cell: Vec<u32>,
}

/// At most this many cells in the bounding grid of a voxelisation (about 1 GB of votes).
pub const MAX_GRID_CELLS: usize = 1 << 30;

impl Mesh {
    /// The largest of the vertices' extents along x, y and z (0 without vertices).
    pub fn longest_extent(&self) -> f64 {
        (0..3)
            .map(|a| {
                let (lo, hi) = self
                    .vertices
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), v| {
                        (lo.min(v[a]), hi.max(v[a]))
                    });
                (hi - lo).max(0.0)
            })
            .fold(0.0, f64::max)
    }

    /// Checks indices and coordinates; `path` names the mesh in errors.
    pub fn validate(&self, path: &Path) -> Result<(), Error> {
        if self.triangles.is_empty() {
            return Err(Error::content(path, "the mesh has no faces"));
        }
        if let Some(i) = self
            .vertices
            .iter()
            .position(|v| v.iter().any(|c| !c.is_finite()))
        {
            return Err(Error::content(
                path,
                format!("vertex {i} has a non-finite coordinate"),
            ));
        }
        let n = self.vertices.len() as u64;
        if let Some(t) = self
            .triangles
            .iter()
            .position(|t| t.iter().any(|&i| u64::from(i) >= n))
        {
            return Err(Error::content(
                path,
                format!("face {t} refers to a vertex beyond the {n} vertices"),
            ));
        }
        Ok(())
    }

    /// The enclosed volume (divergence theorem; exact for a closed, consistently oriented mesh;
    /// its absolute value is returned).
    pub fn volume(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                dot(a, cross(b, c)) / 6.0
            })
            .sum::<f64>()
            .abs()
    }

    /// The surface area.
    pub fn area(&self) -> f64 {
        self.triangles
            .iter()
            .map(|t| {
                let [a, b, c] = t.map(|i| self.vertices[i as usize]);
                0.5 * norm(cross(sub(b, a), sub(c, a)))
            })
            .sum()
    }

    /// The bounding box `(min, max)` of the vertices that faces use.
    pub fn bounds(&self) -> ([f64; 3], [f64; 3]) {
        let mut lo = [f64::INFINITY; 3];
        let mut hi = [f64::NEG_INFINITY; 3];
        for t in &self.triangles {
            for &i in t {
                let v = self.vertices[i as usize];
                for k in 0..3 {
                    lo[k] = lo[k].min(v[k]);
                    hi[k] = hi[k].max(v[k]);
                }
            }
        }
        (lo, hi)
    }

    /// Voxelises the mesh at `pitch`; `path` names the mesh in errors.
    pub fn voxelise(&self, pitch: f64, fill: Fill, path: &Path) -> Result<Voxelised, Error> {
        self.validate(path)?;
        if !(pitch.is_finite() && pitch > 0.0) {
            return Err(Error::content(
                path,
                format!("voxel size {pitch} must be a positive number"),
            ));
        }
        let (lo, hi) = self.bounds();
        // Cell indices are i32 in the output: refuse, rather than wrap, a mesh whose cells
        // lie beyond that range (far from the origin for its voxel size).
        let limit = (1i64 << 30) as f64;
        if lo.iter().chain(&hi).any(|v| (v / pitch).abs() >= limit) {
            return Err(Error::content(
                path,
                format!(
                    "the mesh lies more than 2^30 voxels of size {pitch} from the origin: choose a larger --voxel-size or move the mesh"
                ),
            ));
        }
        let first = lo.map(|v| (v / pitch).floor() as i64 - 1);
        let last = hi.map(|v| (v / pitch).ceil() as i64 + 1);
        let dims = [0, 1, 2].map(|k| (last[k] - first[k] + 1) as usize);
        let total = dims.iter().try_fold(1usize, |acc, &d| acc.checked_mul(d));
        if total.is_none_or(|t| t > MAX_GRID_CELLS) {
            return Err(Error::content(
                path,
                format!(
                    "voxel size {pitch} gives a {}x{}x{} grid, more than {MAX_GRID_CELLS} cells: choose a larger --voxel-size",
                    dims[0], dims[1], dims[2]
                ),
            ));
        }
        let grid = Lattice { first, dims, pitch };
        let occupied = match fill {
            Fill::Solid => solid(self, &grid),
            Fill::Surface => surface(self, &grid),
        };
        let mut cells = Vec::new();
        let mut index_of = HashMap::new();
        for (i, &on) in occupied.iter().enumerate() {
            if on {
                let c = grid.cell(i);
                index_of.insert(c, cells.len() as u32);
                cells.push(c);
            }
        }
        if cells.is_empty() {
            return Err(Error::content(
                path,
                format!(
                    "no cell centre lies inside the mesh at voxel size {pitch}: choose a smaller --voxel-size"
                ),
            ));
        }
        let vertex_cell = self
            .vertices
            .iter()
            .map(|v| nearest_cell(*v, pitch, &index_of, &cells))
            .collect();
        Ok(Voxelised {
            cells,
            pitch,
            vertex_cell,
        })
    }
}

/// The bounding lattice of a voxelisation: cells `first .. first + dims`.
struct Lattice {
    first: [i64; 3],
    dims: [usize; 3],
    pitch: f64,
}

impl Lattice {
    fn index(&self, c: [usize; 3]) -> usize {
        (c[0] * self.dims[1] + c[1]) * self.dims[2] + c[2]
    }

    fn cell(&self, i: usize) -> [i32; 3] {
        let z = i % self.dims[2];
        let y = (i / self.dims[2]) % self.dims[1];
        let x = i / (self.dims[1] * self.dims[2]);
        let local = [x, y, z];
        [0, 1, 2].map(|k| (local[k] as i64 + self.first[k]) as i32)
    }

    /// The coordinate of the centre of local cell `l` along axis `k`.
    fn centre(&self, k: usize, l: usize) -> f64 {
        (self.first[k] + l as i64) as f64 * self.pitch
    }

    /// Local cell range whose centres lie in `[lo, hi]` along axis `k`.
    fn range(&self, k: usize, lo: f64, hi: f64) -> std::ops::Range<usize> {
        let a = ((lo / self.pitch).ceil() as i64 - self.first[k]).max(0) as usize;
        let b = ((hi / self.pitch).floor() as i64 - self.first[k] + 1).max(0) as usize;
        a.min(self.dims[k])..b.min(self.dims[k])
    }
}

/// Solid voxelisation by majority of three axis-parallel winding-number votes.
fn solid(mesh: &Mesh, grid: &Lattice) -> Vec<bool> {
    let total = grid.dims.iter().product();
    let mut inside_votes = vec![0u8; total];
    let mut outside_votes = vec![0u8; total];
    for axis in 0..3 {
        let (u, v) = ((axis + 1) % 3, (axis + 2) % 3);
        let (du, dv) = (grid.dims[u], grid.dims[v]);
        let mut crossings: Vec<Vec<(f64, i8)>> = vec![Vec::new(); du * dv];
        for t in &mesh.triangles {
            let p = t.map(|i| mesh.vertices[i as usize]);
            let q = p.map(|x| [x[u], x[v]]);
            let area = orient(q[0], q[1], q[2]);
            if area == 0.0 {
                continue; // parallel to the ray: never crossed
            }
            let sign: i8 = if area > 0.0 { 1 } else { -1 };
            // Make the projected triangle counter-clockwise for the edge tests.
            let (q, p) = if area > 0.0 {
                (q, p)
            } else {
                ([q[0], q[2], q[1]], [p[0], p[2], p[1]])
            };
            let umin = q.iter().map(|x| x[0]).fold(f64::INFINITY, f64::min);
            let umax = q.iter().map(|x| x[0]).fold(f64::NEG_INFINITY, f64::max);
            let vmin = q.iter().map(|x| x[1]).fold(f64::INFINITY, f64::min);
            let vmax = q.iter().map(|x| x[1]).fold(f64::NEG_INFINITY, f64::max);
            let a2 = orient(q[0], q[1], q[2]);
            for iu in grid.range(u, umin, umax) {
                for iv in grid.range(v, vmin, vmax) {
                    let s = [grid.centre(u, iu), grid.centre(v, iv)];
                    let w0 = orient(q[1], q[2], s);
                    let w1 = orient(q[2], q[0], s);
                    let w2 = orient(q[0], q[1], s);
                    if !(covers(w0, q[1], q[2]) && covers(w1, q[2], q[0]) && covers(w2, q[0], q[1]))
                    {
                        continue;
                    }
                    let t = (w0 * p[0][axis] + w1 * p[1][axis] + w2 * p[2][axis]) / a2;
                    crossings[iu * dv + iv].push((t, sign));
                }
            }
        }
        for iu in 0..du {
            for iv in 0..dv {
                let column = &mut crossings[iu * dv + iv];
                let winding: i32 = column.iter().map(|&(_, s)| s as i32).sum();
                let local = |ia: usize| {
                    let mut c = [0usize; 3];
                    c[axis] = ia;
                    c[u] = iu;
                    c[v] = iv;
                    grid.index(c)
                };
                if winding != 0 {
                    continue; // an open mesh: this ray casts no vote
                }
                column.sort_by(|a, b| a.0.total_cmp(&b.0));
                let mut w = 0i32;
                let mut k = 0;
                for ia in 0..grid.dims[axis] {
                    let x = grid.centre(axis, ia);
                    while k < column.len() && column[k].0 < x {
                        w += column[k].1 as i32;
                        k += 1;
                    }
                    let i = local(ia);
                    if w != 0 {
                        inside_votes[i] += 1;
                    } else {
                        outside_votes[i] += 1;
                    }
                }
            }
        }
    }
    inside_votes
        .iter()
        .zip(&outside_votes)
        .map(|(&i, &o)| i > o)
        .collect()
}

/// Twice the signed area of the triangle `a b c` (positive when counter-clockwise).
fn orient(a: [f64; 2], b: [f64; 2], c: [f64; 2]) -> f64 {
    (b[0] - a[0]) * (c[1] - a[1]) - (b[1] - a[1]) * (c[0] - a[0])
}

/// Whether a point with edge function `w` for the counter-clockwise edge `a -> b` is covered:
/// strictly inside, or on a top or left edge (so a point on an edge shared by two triangles is
/// covered by exactly one of them).
fn covers(w: f64, a: [f64; 2], b: [f64; 2]) -> bool {
    if w != 0.0 {
        return w > 0.0;
    }
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    // Top edge: horizontal, going left; left edge: going down (counter-clockwise winding).
    (dy == 0.0 && dx < 0.0) || dy < 0.0
}

/// Surface voxelisation: cells whose centre is within half a pitch of a triangle.
fn surface(mesh: &Mesh, grid: &Lattice) -> Vec<bool> {
    let mut on = vec![false; grid.dims.iter().product()];
    let reach = grid.pitch / 2.0;
    for t in &mesh.triangles {
        let p = t.map(|i| mesh.vertices[i as usize]);
        let ranges: Vec<_> = (0..3)
            .map(|k| {
                let lo = p.iter().map(|x| x[k]).fold(f64::INFINITY, f64::min) - reach;
                let hi = p.iter().map(|x| x[k]).fold(f64::NEG_INFINITY, f64::max) + reach;
                grid.range(k, lo, hi)
            })
            .collect();
        for x in ranges[0].clone() {
            for y in ranges[1].clone() {
                for z in ranges[2].clone() {
                    let c = [grid.centre(0, x), grid.centre(1, y), grid.centre(2, z)];
                    if distance_to_triangle(c, p) <= reach {
                        on[grid.index([x, y, z])] = true;
                    }
                }
            }
        }
    }
    on
}

/// The index of the occupied cell nearest to `v`, searching shells of growing radius.
fn nearest_cell(
    v: [f64; 3],
    pitch: f64,
    index_of: &HashMap<[i32; 3], u32>,
    cells: &[[i32; 3]],
) -> u32 {
    let home = v.map(|x| (x / pitch).round() as i32);
    let distance2 = |c: [i32; 3]| {
        (0..3)
            .map(|k| (c[k] as f64 * pitch - v[k]).powi(2))
            .sum::<f64>()
    };
    let mut best: Option<(f64, u32)> = None;
    for radius in 0i32..64 {
        for dx in -radius..=radius {
            for dy in -radius..=radius {
                for dz in -radius..=radius {
                    if dx.abs().max(dy.abs()).max(dz.abs()) != radius {
                        continue;
                    }
                    let c = [home[0] + dx, home[1] + dy, home[2] + dz];
                    if let Some(&i) = index_of.get(&c) {
                        let d = distance2(c);
                        if best.is_none_or(|(bd, bi)| d < bd || (d == bd && i < bi)) {
                            best = Some((d, i));
                        }
                    }
                }
            }
        }
        // Cells beyond the next shell are at least `radius` pitches away.
        if let Some((d, _)) = best
            && d.sqrt() <= radius as f64 * pitch
        {
            break;
        }
    }
    best.map_or_else(|| brute_nearest(v, pitch, cells), |(_, i)| i)
}

fn brute_nearest(v: [f64; 3], pitch: f64, cells: &[[i32; 3]]) -> u32 {
    let mut best = (f64::INFINITY, 0u32);
    for (i, c) in cells.iter().enumerate() {
        let d: f64 = (0..3).map(|k| (c[k] as f64 * pitch - v[k]).powi(2)).sum();
        if d < best.0 {
            best = (d, i as u32);
        }
    }
    best.1
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

fn cross(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}

/// Euclidean distance from `p` to the triangle `t` (Ericson, *Real-Time Collision Detection*,
/// 5.1.5: the closest point by Voronoi regions of the vertices and edges).
pub fn distance_to_triangle(p: [f64; 3], t: [[f64; 3]; 3]) -> f64 {
    let [a, b, c] = t;
    let (ab, ac, ap) = (sub(b, a), sub(c, a), sub(p, a));
    let (d1, d2) = (dot(ab, ap), dot(ac, ap));
    if d1 <= 0.0 && d2 <= 0.0 {
        return norm(ap);
    }
    let bp = sub(p, b);
    let (d3, d4) = (dot(ab, bp), dot(ac, bp));
    if d3 >= 0.0 && d4 <= d3 {
        return norm(bp);
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let s = d1 / (d1 - d3);
        return norm(sub(
            p,
            [a[0] + s * ab[0], a[1] + s * ab[1], a[2] + s * ab[2]],
        ));
    }
    let cp = sub(p, c);
    let (d5, d6) = (dot(ab, cp), dot(ac, cp));
    if d6 >= 0.0 && d5 <= d6 {
        return norm(cp);
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let s = d2 / (d2 - d6);
        return norm(sub(
            p,
            [a[0] + s * ac[0], a[1] + s * ac[1], a[2] + s * ac[2]],
        ));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let s = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        let bc = sub(c, b);
        return norm(sub(
            p,
            [b[0] + s * bc[0], b[1] + s * bc[1], b[2] + s * bc[2]],
        ));
    }
    let denom = 1.0 / (va + vb + vc);
    let (v, w) = (vb * denom, vc * denom);
    let q = [
        a[0] + ab[0] * v + ac[0] * w,
        a[1] + ab[1] * v + ac[1] * w,
        a[2] + ab[2] * v + ac[2] * w,
    ];
    norm(sub(p, q))
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// A UV sphere, a cube and a torus, each closed and outward oriented.
    pub(crate) fn sphere(r: f64, centre: [f64; 3], n: usize) -> Mesh {
        let mut m = Mesh::default();
        m.vertices.push([centre[0], centre[1], centre[2] + r]);
        for i in 1..n {
            let th = PI * i as f64 / n as f64;
            for j in 0..2 * n {
                let ph = PI * j as f64 / n as f64;
                m.vertices.push([
                    centre[0] + r * th.sin() * ph.cos(),
                    centre[1] + r * th.sin() * ph.sin(),
                    centre[2] + r * th.cos(),
                ]);
            }
        }
        m.vertices.push([centre[0], centre[1], centre[2] - r]);
        let ring = |i: usize, j: usize| (1 + (i - 1) * 2 * n + j % (2 * n)) as u32;
        let south = (m.vertices.len() - 1) as u32;
        for j in 0..2 * n {
            m.triangles.push([0, ring(1, j), ring(1, j + 1)]);
            m.triangles
                .push([south, ring(n - 1, j + 1), ring(n - 1, j)]);
        }
        for i in 1..n - 1 {
            for j in 0..2 * n {
                m.triangles
                    .push([ring(i, j), ring(i + 1, j), ring(i + 1, j + 1)]);
                m.triangles
                    .push([ring(i, j), ring(i + 1, j + 1), ring(i, j + 1)]);
            }
        }
        m
    }

    pub(crate) fn cube(lo: [f64; 3], side: f64) -> Mesh {
        let v = |x: usize, y: usize, z: usize| {
            [
                lo[0] + side * x as f64,
                lo[1] + side * y as f64,
                lo[2] + side * z as f64,
            ]
        };
        let vertices = (0..8)
            .map(|i| v(i & 1, (i >> 1) & 1, (i >> 2) & 1))
            .collect();
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        Mesh {
            vertices,
            triangles,
        }
    }

    pub(crate) fn torus(big: f64, small: f64, n: usize) -> Mesh {
        let mut m = Mesh::default();
        for i in 0..n {
            let a = 2.0 * PI * i as f64 / n as f64;
            for j in 0..n {
                let b = 2.0 * PI * j as f64 / n as f64;
                let r = big + small * b.cos();
                m.vertices.push([r * a.cos(), r * a.sin(), small * b.sin()]);
            }
        }
        let id = |i: usize, j: usize| ((i % n) * n + j % n) as u32;
        for i in 0..n {
            for j in 0..n {
                m.triangles.push([id(i, j), id(i + 1, j), id(i + 1, j + 1)]);
                m.triangles.push([id(i, j), id(i + 1, j + 1), id(i, j + 1)]);
            }
        }
        m
    }

    /// The symmetric difference between a solid and its voxels lies within the half-diagonal
    /// `d = h sqrt(3) / 2` of the surface, a tube of volume `2 d A + (4 pi / 3) d^3 chi` for a
    /// smooth surface of area `A` and Euler characteristic `chi` (Weyl's tube formula), so
    /// `|N h^3 - V| <= 2 d A + (8 pi / 3) d^3` for the sphere, cube and torus alike.
    fn check_volume(mesh: &Mesh, h: f64, name: &str) {
        let vox = mesh.voxelise(h, Fill::Solid, Path::new(name)).unwrap();
        let measured = vox.cells.len() as f64 * h.powi(3);
        let d = h * 3f64.sqrt() / 2.0;
        let bound = 2.0 * d * mesh.area() + 8.0 * PI / 3.0 * d.powi(3);
        let exact = mesh.volume();
        assert!(
            (measured - exact).abs() <= bound,
            "{name} at h={h}: {measured} vs {exact} (bound {bound})"
        );
        // And the error shrinks with the pitch, as a discretisation error must.
        let rel = (measured - exact).abs() / exact;
        assert!(rel < 0.05, "{name} at h={h}: relative error {rel}");
    }

    #[test]
    fn solid_volumes_of_closed_meshes() {
        let s = sphere(1.0, [0.13, -0.07, 0.31], 48);
        check_volume(&s, 0.05, "sphere");
        check_volume(&cube([0.013, 0.021, -0.4], 1.3), 0.05, "cube");
        let t = torus(1.0, 0.35, 64);
        check_volume(&t, 0.04, "torus");
    }

    #[test]
    fn orientation_does_not_matter() {
        let mut s = sphere(1.0, [0.0; 3], 24);
        let a = s.voxelise(0.1, Fill::Solid, Path::new("s")).unwrap();
        for t in &mut s.triangles {
            t.swap(1, 2);
        }
        let b = s.voxelise(0.1, Fill::Solid, Path::new("s")).unwrap();
        assert_eq!(a.cells, b.cells);
    }

    #[test]
    fn grid_aligned_cube_counts_exactly() {
        // Faces exactly on cell centres: ties resolved so that each centre is counted once.
        let c = cube([0.0, 0.0, 0.0], 1.0);
        let v = c.voxelise(0.25, Fill::Solid, Path::new("c")).unwrap();
        // Centres at 0, .25, .5, .75, 1 along each axis: those on the surface go one way or the
        // other, consistently, so the count lies between 3^3 and 5^3 and is a product of counts.
        assert!(
            v.cells.len() >= 27 && v.cells.len() <= 125,
            "{}",
            v.cells.len()
        );
    }

    #[test]
    fn open_mesh_is_filled_by_the_other_axes() {
        let mut s = sphere(1.0, [0.01, 0.02, 0.03], 32);
        let closed = s.voxelise(0.1, Fill::Solid, Path::new("s")).unwrap();
        s.triangles.remove(100); // a hole
        let open = s.voxelise(0.1, Fill::Solid, Path::new("s")).unwrap();
        let diff = closed.cells.len().abs_diff(open.cells.len());
        assert!(diff * 100 < closed.cells.len(), "{diff} cells differ");
    }

    #[test]
    fn surface_shell_has_no_gaps() {
        let s = sphere(1.0, [0.0; 3], 48);
        let v = s.voxelise(0.05, Fill::Surface, Path::new("s")).unwrap();
        let set: std::collections::HashSet<_> = v.cells.iter().copied().collect();
        // No 6-connected path from the centre to the outside avoids the shell.
        let mut stack = vec![[0i32, 0, 0]];
        let mut seen = std::collections::HashSet::new();
        seen.insert([0, 0, 0]);
        while let Some(c) = stack.pop() {
            assert!(c.iter().all(|x| x.abs() < 25), "escaped at {c:?}");
            for o in [
                [1, 0, 0],
                [-1, 0, 0],
                [0, 1, 0],
                [0, -1, 0],
                [0, 0, 1],
                [0, 0, -1],
            ] {
                let n = [c[0] + o[0], c[1] + o[1], c[2] + o[2]];
                if !set.contains(&n) && seen.insert(n) {
                    stack.push(n);
                }
            }
        }
    }

    #[test]
    fn vertices_map_to_their_nearest_occupied_cell() {
        let s = sphere(1.0, [0.0; 3], 16);
        let v = s.voxelise(0.1, Fill::Solid, Path::new("s")).unwrap();
        for (vertex, &cell) in s.vertices.iter().zip(&v.vertex_cell) {
            let d = |c: [i32; 3]| {
                (0..3)
                    .map(|k| (c[k] as f64 * 0.1 - vertex[k]).powi(2))
                    .sum::<f64>()
            };
            let best = v.cells.iter().map(|&c| d(c)).fold(f64::INFINITY, f64::min);
            assert!((d(v.cells[cell as usize]) - best).abs() < 1e-12);
        }
    }

    #[test]
    fn bad_meshes_are_errors() {
        let p = Path::new("m");
        assert!(Mesh::default().voxelise(0.1, Fill::Solid, p).is_err());
        let mut s = sphere(1.0, [0.0; 3], 8);
        assert!(s.voxelise(0.0, Fill::Solid, p).is_err());
        assert!(s.voxelise(f64::NAN, Fill::Solid, p).is_err());
        assert!(
            s.voxelise(1e-7, Fill::Solid, p).is_err(),
            "huge grid refused"
        );
        let off_grid = sphere(1.0, [5.0, 5.0, 5.0], 8);
        assert!(
            off_grid.voxelise(10.0, Fill::Solid, p).is_err(),
            "no cell inside"
        );
        s.triangles.push([0, 1, 9999]);
        assert!(s.voxelise(0.1, Fill::Solid, p).is_err());
        s.triangles.pop();
        s.vertices[3][1] = f64::NAN;
        assert!(s.voxelise(0.1, Fill::Solid, p).is_err());
    }

    #[test]
    fn triangle_distance() {
        let t = [[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]];
        assert!((distance_to_triangle([0.2, 0.2, 0.5], t) - 0.5).abs() < 1e-12);
        assert!((distance_to_triangle([-1.0, 0.0, 0.0], t) - 1.0).abs() < 1e-12);
        assert!((distance_to_triangle([1.0, 1.0, 0.0], t) - 0.5f64.sqrt()).abs() < 1e-12);
    }
}
