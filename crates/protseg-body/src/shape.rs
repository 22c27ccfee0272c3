//! Solid primitives that make up a link: capsules and ellipsoids.

use nalgebra::{Matrix3, Vector3};

/// A rigid transform `p -> rotation * p + translation`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Transform {
    /// The rotation part (orthonormal, determinant 1).
    pub rotation: Matrix3<f64>,
    /// The translation part.
    pub translation: Vector3<f64>,
}

impl Transform {
    /// The identity.
    pub fn identity() -> Self {
        Transform {
            rotation: Matrix3::identity(),
            translation: Vector3::zeros(),
        }
    }

    /// `self` after `other`: `(self * other)(p) = self(other(p))`.
    pub fn then(&self, other: &Transform) -> Transform {
        Transform {
            rotation: self.rotation * other.rotation,
            translation: self.rotation * other.translation + self.translation,
        }
    }

    /// Applies the transform to a point.
    pub fn apply(&self, p: &Vector3<f64>) -> Vector3<f64> {
        self.rotation * p + self.translation
    }
}

/// Rotation about the x, y or z axis by `degrees` (right-handed).
pub fn axis_rotation(axis: usize, degrees: f64) -> Matrix3<f64> {
    let (s, c) = degrees.to_radians().sin_cos();
    match axis {
        0 => Matrix3::new(1.0, 0.0, 0.0, 0.0, c, -s, 0.0, s, c),
        1 => Matrix3::new(c, 0.0, s, 0.0, 1.0, 0.0, -s, 0.0, c),
        _ => Matrix3::new(c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0),
    }
}

/// A solid primitive.
#[derive(Debug, Clone, PartialEq)]
pub enum Primitive {
    /// All points within `radius` of the segment `a`–`b`.
    Capsule {
        /// One end of the axis.
        a: Vector3<f64>,
        /// The other end of the axis.
        b: Vector3<f64>,
        /// Radius around the axis.
        radius: f64,
    },
    /// The ellipsoid `|(R^T (p - centre)) / semi_axes| <= 1`.
    Ellipsoid {
        /// The centre.
        centre: Vector3<f64>,
        /// Columns are the directions of the semi-axes.
        rotation: Matrix3<f64>,
        /// Lengths of the semi-axes.
        semi_axes: Vector3<f64>,
    },
}

impl Primitive {
    /// A capsule between two points given as arrays.
    pub fn capsule(a: [f64; 3], b: [f64; 3], radius: f64) -> Self {
        Primitive::Capsule {
            a: a.into(),
            b: b.into(),
            radius,
        }
    }

    /// An axis-aligned ellipsoid (in the link's own frame).
    pub fn ellipsoid(centre: [f64; 3], semi_axes: [f64; 3]) -> Self {
        Primitive::Ellipsoid {
            centre: centre.into(),
            rotation: Matrix3::identity(),
            semi_axes: semi_axes.into(),
        }
    }

    /// The primitive moved by `t`.
    pub fn transformed(&self, t: &Transform) -> Self {
        match self {
            Primitive::Capsule { a, b, radius } => Primitive::Capsule {
                a: t.apply(a),
                b: t.apply(b),
                radius: *radius,
            },
            Primitive::Ellipsoid {
                centre,
                rotation,
                semi_axes,
            } => Primitive::Ellipsoid {
                centre: t.apply(centre),
                rotation: t.rotation * rotation,
                semi_axes: *semi_axes,
            },
        }
    }

    /// Signed distance to the surface: negative inside. Exact for capsules; for ellipsoids the
    /// first-order estimate `f / |grad f|` with `f = |q / s| - 1`, exact on the surface and on
    /// the axes, which is all the voxeliser needs (inside test and a depth to compare links).
    pub fn signed_distance(&self, p: &Vector3<f64>) -> f64 {
        match self {
            Primitive::Capsule { a, b, radius } => distance_to_segment(p, a, b) - radius,
            Primitive::Ellipsoid {
                centre,
                rotation,
                semi_axes,
            } => {
                let q = rotation.transpose() * (p - centre);
                let scaled = q.component_div(semi_axes);
                let k = scaled.norm();
                let gradient = scaled.component_div(semi_axes).norm();
                if gradient < 1e-12 {
                    return -semi_axes.min();
                }
                (k - 1.0) * k / gradient
            }
        }
    }

    /// The axis-aligned bounding box `(min, max)`.
    pub fn aabb(&self) -> (Vector3<f64>, Vector3<f64>) {
        match self {
            Primitive::Capsule { a, b, radius } => {
                let r = Vector3::repeat(*radius);
                (a.inf(b) - r, a.sup(b) + r)
            }
            Primitive::Ellipsoid {
                centre,
                rotation,
                semi_axes,
            } => {
                let half = Vector3::from_fn(|i, _| {
                    (0..3)
                        .map(|j| (rotation[(i, j)] * semi_axes[j]).powi(2))
                        .sum::<f64>()
                        .sqrt()
                });
                (centre - half, centre + half)
            }
        }
    }

    /// The volume, in closed form.
    pub fn volume(&self) -> f64 {
        use std::f64::consts::PI;
        match self {
            Primitive::Capsule { a, b, radius } => {
                PI * radius * radius * (a - b).norm() + 4.0 / 3.0 * PI * radius.powi(3)
            }
            Primitive::Ellipsoid { semi_axes, .. } => {
                4.0 / 3.0 * PI * semi_axes.x * semi_axes.y * semi_axes.z
            }
        }
    }

    /// The radius at the axis for capsules; the smallest semi-axis for ellipsoids.
    pub fn thickness(&self) -> f64 {
        match self {
            Primitive::Capsule { radius, .. } => *radius,
            Primitive::Ellipsoid { semi_axes, .. } => semi_axes.min(),
        }
    }
}

/// Euclidean distance from `p` to the segment `a`–`b`.
pub fn distance_to_segment(p: &Vector3<f64>, a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    let ab = b - a;
    let len2 = ab.norm_squared();
    let t = if len2 > 0.0 {
        ((p - a).dot(&ab) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p - (a + ab * t)).norm()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ellipsoid_distance_is_exact_on_axes() {
        let e = Primitive::ellipsoid([1.0, 2.0, 3.0], [0.5, 1.0, 2.0]);
        let d = e.signed_distance(&Vector3::new(1.0, 2.0, 3.0 + 2.5));
        assert!((d - 0.5).abs() < 1e-12);
        let d = e.signed_distance(&Vector3::new(1.2, 2.0, 3.0));
        assert!((d + 0.3).abs() < 1e-12);
        assert!(e.signed_distance(&Vector3::new(1.0, 2.0, 3.0)) < 0.0);
    }

    #[test]
    fn rotated_aabb_contains_surface() {
        let t = Transform {
            rotation: axis_rotation(2, 30.0) * axis_rotation(0, 50.0),
            translation: Vector3::new(0.1, 0.2, 0.3),
        };
        let e = Primitive::ellipsoid([0.0; 3], [0.1, 0.2, 0.4]).transformed(&t);
        let (lo, hi) = e.aabb();
        for i in 0..200 {
            let (u, v) = (i as f64 * 0.1, i as f64 * 0.37);
            let local = Vector3::new(
                0.1 * u.cos() * v.sin(),
                0.2 * u.sin() * v.sin(),
                0.4 * v.cos(),
            );
            let p = t.apply(&local);
            assert!(e.signed_distance(&p).abs() < 1e-9);
            assert!((0..3).all(|k| p[k] >= lo[k] - 1e-12 && p[k] <= hi[k] + 1e-12));
        }
    }
}
