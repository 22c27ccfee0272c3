//! A frame's geometry, computed once and borrowed by every stage.

use crate::{Error, Neighbours, knn, spacing, within};
use std::cell::{OnceCell, RefCell};
use std::collections::BTreeMap;
use std::rc::Rc;

/// How near, in voxel spacings, two voxels touch: the 26-neighbourhood of a grid, whose
/// farthest member is at `sqrt 3 = 1.732` spacings, with room for rounding (the next shell is
/// at 2).
pub const TOUCHING: f64 = 1.75;

/// The neighbourhood structure of one frame's points. Each part is computed on first use and
/// kept, so the stages that need the same thing (the voxel spacing, the touching voxels, the
/// nearest neighbours, the mean) share one computation: the tracker's contacts and 3-D tip
/// check, and the driver's stick model.
///
/// ```
/// use protseg_graph::Geometry;
/// let points: Vec<[f64; 3]> = (0..4).map(|i| [i as f64, 0.0, 0.0]).collect();
/// let frame = Geometry::new(&points);
/// assert_eq!(frame.spacing().unwrap(), 1.0);
/// assert_eq!(frame.touching().unwrap()[1], vec![0, 2]);
/// assert_eq!(frame.mean(), [1.5, 0.0, 0.0]);
/// ```
#[derive(Debug)]
pub struct Geometry<'a> {
    points: &'a [[f64; 3]],
    spacing: OnceCell<f64>,
    touching: OnceCell<Vec<Vec<u32>>>,
    knn: RefCell<BTreeMap<usize, Rc<Neighbours>>>,
}

impl<'a> Geometry<'a> {
    /// The geometry of `points` (nothing is computed yet).
    pub fn new(points: &'a [[f64; 3]]) -> Self {
        Geometry {
            points,
            spacing: OnceCell::new(),
            touching: OnceCell::new(),
            knn: RefCell::new(BTreeMap::new()),
        }
    }

    /// The points.
    pub fn points(&self) -> &'a [[f64; 3]] {
        self.points
    }

    /// The number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// Whether there is no point.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// The `k` nearest neighbours of every point ([`knn`]).
    pub fn knn(&self, k: usize) -> Result<Rc<Neighbours>, Error> {
        if let Some(nb) = self.knn.borrow().get(&k) {
            return Ok(Rc::clone(nb));
        }
        let nb = Rc::new(knn(self.points, k)?);
        self.knn.borrow_mut().insert(k, Rc::clone(&nb));
        Ok(nb)
    }

    /// The voxel spacing: the median distance to the nearest neighbour ([`spacing`]).
    pub fn spacing(&self) -> Result<f64, Error> {
        if let Some(&h) = self.spacing.get() {
            return Ok(h);
        }
        let h = spacing(&*self.knn(1)?);
        Ok(*self.spacing.get_or_init(|| h))
    }

    /// For every point, the others within [`TOUCHING`] spacings, in increasing index order.
    pub fn touching(&self) -> Result<&[Vec<u32>], Error> {
        if let Some(near) = self.touching.get() {
            return Ok(near);
        }
        let near = within(self.points, TOUCHING * self.spacing()?)?;
        Ok(self.touching.get_or_init(|| near))
    }

    /// The mean of the points (`[0, 0, 0]` for none), summed axis by axis in input order.
    pub fn mean(&self) -> [f64; 3] {
        let n = self.points.len().max(1) as f64;
        [0, 1, 2].map(|a| self.points.iter().map(|p| p[a]).sum::<f64>() / n)
    }
}

/// Each label's id, mean and size, by ascending id; negative labels (unassigned) are left out.
/// The points are summed in input order, so the means do not depend on anything else.
pub fn label_means(points: &[[f64; 3]], labels: &[i32]) -> Vec<(u32, [f64; 3], usize)> {
    let mut by_id: BTreeMap<u32, ([f64; 3], usize)> = BTreeMap::new();
    for (p, &l) in points.iter().zip(labels) {
        let Ok(id) = u32::try_from(l) else { continue };
        let slot = by_id.entry(id).or_insert(([0.0; 3], 0));
        for (s, x) in slot.0.iter_mut().zip(p) {
            *s += x;
        }
        slot.1 += 1;
    }
    by_id
        .into_iter()
        .map(|(id, (sum, n))| (id, sum.map(|s| s / n as f64), n))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_part_is_computed_once_and_agrees_with_the_functions() {
        let points: Vec<[f64; 3]> = (0..60)
            .map(|i| [(i % 4) as f64, ((i / 4) % 5) as f64, (i / 20) as f64])
            .collect();
        let frame = Geometry::new(&points);
        let a = frame.knn(6).unwrap_or_else(|e| panic!("{e}"));
        let b = frame.knn(6).unwrap_or_else(|e| panic!("{e}"));
        assert!(Rc::ptr_eq(&a, &b));
        assert_eq!(*a, knn(&points, 6).unwrap_or_else(|e| panic!("{e}")));
        assert_eq!(frame.spacing(), Ok(1.0));
        let near = frame.touching().unwrap_or_else(|e| panic!("{e}"));
        // An inner voxel of a lattice touches its 26 neighbours.
        let inner = 4 * 5 + 4 + 1;
        assert_eq!(near[inner].len(), 26);
        assert!(
            Geometry::new(&[[f64::NAN, 0.0, 0.0], [0.0; 3]])
                .spacing()
                .is_err()
        );
    }

    #[test]
    fn label_means_leave_unassigned_points_out() {
        let points = [
            [0.0, 0.0, 0.0],
            [2.0, 0.0, 0.0],
            [5.0, 5.0, 5.0],
            [1.0, 1.0, 1.0],
        ];
        let means = label_means(&points, &[3, 3, -1, 1]);
        assert_eq!(
            means,
            vec![(1, [1.0, 1.0, 1.0], 1), (3, [1.0, 0.0, 0.0], 2)]
        );
    }
}
