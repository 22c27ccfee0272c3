//! Writers for what users take to other tools: labels, labelled point clouds, coordinates and
//! grids. Every file is written atomically (temporary name, then rename).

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
