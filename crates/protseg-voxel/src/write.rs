//! Writers for what users take to other tools: labels, labelled point clouds, coordinates,
//! grids and triangle meshes. Every file is written atomically (temporary name, then rename).

use crate::mesh::Mesh;
use crate::palette::Rgb;
use crate::{Error, binvox, npy, ply, write_atomic};
use std::fmt::Write as _;
use std::path::Path;

/// One `int32` label per point, in input order, as `.npy`.
pub fn labels_npy(path: &Path, labels: &[i32]) -> Result<(), Error> {
    npy::write_labels(path, labels)
}

/// A labelled point cloud as binary PLY with `label` and `red green blue` per point.
pub fn labelled_ply(path: &Path, points: &[[f64; 3]], labels: &[i32]) -> Result<(), Error> {
    if points.len() != labels.len() {
        return Err(Error::content(
            path,
            format!("{} labels for {} points", labels.len(), points.len()),
        ));
    }
    write_atomic(path, &ply::encode_labelled_points(points, labels))
}

/// `(N, 3)` coordinates as `.npy`, `float64`.
pub fn points_npy(path: &Path, points: &[[f64; 3]]) -> Result<(), Error> {
    write_atomic(
        path,
        &npy::encode_f64(&[points.len(), 3], points.as_flattened()),
    )
}

/// Coordinates as CSV with the header `x,y,z` (and `label` when labels are given); numbers in
/// the shortest form that reads back to the same `f64`.
pub fn points_csv(path: &Path, points: &[[f64; 3]], labels: Option<&[i32]>) -> Result<(), Error> {
    if labels.is_some_and(|l| l.len() != points.len()) {
        return Err(Error::content(path, "one label per point is needed"));
    }
    let mut out = String::with_capacity(points.len() * 24);
    out.push_str(if labels.is_some() {
        "x,y,z,label\n"
    } else {
        "x,y,z\n"
    });
    for (i, p) in points.iter().enumerate() {
        let _ = write!(out, "{},{},{}", p[0], p[1], p[2]);
        if let Some(l) = labels {
            let _ = write!(out, ",{}", l[i]);
        }
        out.push('\n');
    }
    write_atomic(path, out.as_bytes())
}

/// Grid cells (centre of cell `c` at `pitch * c`) as a binvox grid.
pub fn cells_binvox(path: &Path, cells: &[[i32; 3]], pitch: f64) -> Result<(), Error> {
    if cells.is_empty() {
        return Err(Error::content(path, "no cells to write"));
    }
    write_atomic(path, &binvox::encode(cells, pitch))
}

/// Named, coloured triangle meshes in one Wavefront OBJ file: one `o` object per mesh, its
/// colour as a comment (OBJ has no colour without a material library), faces with 1-based
/// indices, counter-clockwise seen from outside.
pub fn meshes_obj(path: &Path, meshes: &[(String, Rgb, Mesh)]) -> Result<(), Error> {
    let mut out = format!("# written by protseg {}\n", env!("CARGO_PKG_VERSION"));
    let mut base = 1usize;
    for (name, colour, mesh) in meshes {
        check_mesh(path, mesh)?;
        let _ = writeln!(
            out,
            "o {name}\n# colour {} {} {}",
            colour[0], colour[1], colour[2]
        );
        for v in &mesh.vertices {
            let _ = writeln!(out, "v {} {} {}", v[0], v[1], v[2]);
        }
        for t in &mesh.triangles {
            let [a, b, c] = t.map(|i| i as usize + base);
            let _ = writeln!(out, "f {a} {b} {c}");
        }
        base += mesh.vertices.len();
    }
    write_atomic(path, out.as_bytes())
}

/// Coloured triangle meshes in one binary PLY file (`double` coordinates, per-vertex `red
/// green blue`, faces as `vertex_indices`).
pub fn meshes_ply(path: &Path, meshes: &[(String, Rgb, Mesh)]) -> Result<(), Error> {
    let mut all = Mesh::default();
    let mut colours = Vec::new();
    for (_, colour, mesh) in meshes {
        check_mesh(path, mesh)?;
        let base = u32::try_from(all.vertices.len())
            .map_err(|_| Error::content(path, "too many vertices for PLY's int indices"))?;
        all.vertices.extend_from_slice(&mesh.vertices);
        all.triangles
            .extend(mesh.triangles.iter().map(|t| t.map(|i| i + base)));
        colours.extend(std::iter::repeat_n(*colour, mesh.vertices.len()));
    }
    write_atomic(path, &ply::encode_mesh(&all, &colours))
}

/// Refuses meshes with non-finite vertices or triangles that index past the vertices.
fn check_mesh(path: &Path, mesh: &Mesh) -> Result<(), Error> {
    if mesh.vertices.iter().flatten().any(|x| !x.is_finite()) {
        return Err(Error::content(path, "a mesh vertex is not finite"));
    }
    let n = mesh.vertices.len();
    if mesh.triangles.iter().flatten().any(|&i| i as usize >= n) {
        return Err(Error::content(
            path,
            "a triangle indexes past the mesh's vertices",
        ));
    }
    Ok(())
}
