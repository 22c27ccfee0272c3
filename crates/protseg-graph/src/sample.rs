//! Grid sub-sampling of a voxel set (the paper's section 4.4.3: sub-sampling by a factor `s`,
//! to save time).

use crate::{Error, knn, spacing};
use std::collections::HashMap;

/// A sub-sample of a point set: one point per occupied cell of a grid whose edge is `stride`
/// times the points' spacing.
#[derive(Debug, Clone, PartialEq)]
pub struct Subsample {
    /// The grid edge in point spacings (1: every point kept).
    pub stride: usize,
    /// The kept points' indices in the input, ascending.
    pub kept: Vec<usize>,
    /// For every input point, the position in `kept` of its cell's point.
    pub cell_of: Vec<u32>,
}

impl Subsample {
    /// The kept points.
    pub fn points(&self, points: &[[f64; 3]]) -> Vec<[f64; 3]> {
        self.kept.iter().map(|&i| points[i]).collect()
    }
}

/// One point per cell of edge `stride` times the spacing (the median nearest-neighbour
/// distance), on a grid anchored at the bounding box's lower corner. In each cell the point
/// nearest the cell's lower corner is kept (ties: the lower index), so that on a voxel lattice
/// the sample is the lattice of every `stride`-th voxel, plus whatever points fill the cells
/// that lattice misses at the surface. Deterministic.
///
/// Errors: fewer than two points, a non-finite coordinate.
pub fn subsample(points: &[[f64; 3]], stride: usize) -> Result<Subsample, Error> {
    subsample_spaced(points, stride, spacing(&knn(points, 1)?))
}

/// [`subsample`] with the spacing already measured.
fn subsample_spaced(points: &[[f64; 3]], stride: usize, spacing: f64) -> Result<Subsample, Error> {
    let stride = stride.max(1);
    let edge = stride as f64 * spacing;
    let mut lo = [f64::INFINITY; 3];
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
        }
    }
    if stride == 1 || edge.is_nan() || edge <= 0.0 {
        return Ok(Subsample {
            stride: 1,
            kept: (0..points.len()).collect(),
            cell_of: (0..points.len() as u32).collect(),
        });
    }
    // Offsets within a cell are measured from a corner a quarter spacing below the cell's own,
    // so that lattice points on the corner win by a clear margin, not by rounding.
    let cell =
        |p: &[f64; 3]| [0, 1, 2].map(|a| ((p[a] - lo[a] + 0.25 * spacing) / edge).floor() as i64);
    let offset = |p: &[f64; 3], c: &[i64; 3]| -> f64 {
        (0..3)
            .map(|a| {
                let x = p[a] - lo[a] + 0.25 * spacing - c[a] as f64 * edge;
                x * x
            })
            .sum()
    };
    let mut best: HashMap<[i64; 3], (f64, usize)> =
        HashMap::with_capacity(points.len() / stride.pow(3) + 16);
    for (i, p) in points.iter().enumerate() {
        let c = cell(p);
        let d = offset(p, &c);
        best.entry(c)
            .and_modify(|b| {
                if d < b.0 {
                    *b = (d, i);
                }
            })
            .or_insert((d, i));
    }
    let mut kept: Vec<usize> = best.values().map(|b| b.1).collect();
    kept.sort_unstable();
    let mut position = HashMap::with_capacity(kept.len());
    for (k, &i) in kept.iter().enumerate() {
        position.insert(cell(&points[i]), k as u32);
    }
    let cell_of = points.iter().map(|p| position[&cell(p)]).collect();
    Ok(Subsample {
        stride,
        kept,
        cell_of,
    })
}

/// The smallest stride whose sub-sample holds at most `max_points` points (1 when the set is
/// already small enough).
pub fn subsample_to(points: &[[f64; 3]], max_points: usize) -> Result<Subsample, Error> {
    // The spacing once (a nearest-neighbour search over every point), not once per stride.
    let spacing = spacing(&knn(points, 1)?);
    let mut stride = 1;
    loop {
        let s = subsample_spaced(points, stride, spacing)?;
        if s.kept.len() <= max_points.max(1) || s.kept.len() <= 1 {
            return Ok(s);
        }
        // Jump straight to the stride the point count asks for (a solid body thins as the
        // cube of the stride), then step by one.
        let guess = (s.kept.len() as f64 / max_points.max(1) as f64).cbrt() * stride as f64;
        stride = (guess.ceil() as usize).max(stride + 1);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn block(n: i32) -> Vec<[f64; 3]> {
        let mut out = Vec::new();
        for x in 0..n {
            for y in 0..n {
                for z in 0..n {
                    out.push([x as f64, y as f64, z as f64]);
                }
            }
        }
        out
    }

    #[test]
    fn a_lattice_keeps_every_stride_th_voxel() {
        let points = block(8);
        let s = subsample(&points, 2).unwrap();
        assert_eq!(s.kept.len(), 64);
        for &i in &s.kept {
            assert!(
                points[i].iter().all(|&x| x as i32 % 2 == 0),
                "{:?}",
                points[i]
            );
        }
        // Every point maps to the kept point of its own 2x2x2 cell.
        for (i, p) in points.iter().enumerate() {
            let q = points[s.kept[s.cell_of[i] as usize]];
            assert!((0..3).all(|a| (p[a] - q[a]).abs() <= 1.0));
        }
    }

    #[test]
    fn subsample_to_stops_at_the_first_stride_small_enough() {
        let points = block(12); // 1728 points
        assert_eq!(subsample_to(&points, 5000).unwrap().stride, 1);
        let s = subsample_to(&points, 300).unwrap();
        assert_eq!(s.stride, 2);
        assert_eq!(s.kept.len(), 216);
        assert_eq!(subsample_to(&points, 100).unwrap().stride, 3);
    }

    #[test]
    fn bad_input_is_an_error() {
        assert!(subsample(&[[0.0, 0.0, 0.0]], 2).is_err());
        assert!(subsample(&[[0.0, 0.0, 0.0], [f64::NAN, 0.0, 0.0]], 2).is_err());
    }
}
