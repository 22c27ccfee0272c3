//! Motions: keyframed poses interpolated smoothly over a number of frames.

use crate::model::{Body, Pose};
use nalgebra::Vector3;

/// A keyframe: a time in `[0, 1]` of the motion and the pose there.
#[derive(Debug, Clone)]
pub struct Key {
    /// Time as a fraction of the motion.
    pub t: f64,
    /// The pose at that time.
    pub pose: Pose,
}

/// A motion of one model.
#[derive(Debug, Clone)]
pub struct Motion {
    /// Name used on the command line (`walk`, `clap`, ...).
    pub name: &'static str,
    /// Number of frames at the default frame rate.
    pub frames: usize,
    /// A cyclic motion wraps from its last key to its first; time 1 is time 0 again.
    pub cyclic: bool,
    /// Keys in increasing time.
    pub keys: Vec<Key>,
    /// Root displacement per frame, metres (walking forward).
    pub velocity: Vector3<f64>,
    /// Whether each frame is shifted vertically so that the lowest point touches `z = 0`.
    pub grounded: bool,
}

/// Frames per second of every motion.
pub const FRAME_RATE: f64 = 25.0;

/// Writes keyframe poses by link name, starting from a model's rest pose.
pub struct PoseEdit<'a> {
    model: &'a Body,
    /// The pose being written.
    pub pose: Pose,
}

impl PoseEdit<'_> {
    /// Sets the `[flexion, abduction, twist]` of the joint of link `name`.
    pub fn joint(&mut self, name: &str, angles: [f64; 3]) -> &mut Self {
        let id = self.model.link(name);
        self.pose.joints[id] = angles;
        self
    }

    /// Sets the same angles on the left and right links `l_<name>` and `r_<name>`.
    pub fn both(&mut self, name: &str, angles: [f64; 3]) -> &mut Self {
        self.joint(&format!("l_{name}"), angles);
        self.joint(&format!("r_{name}"), angles)
    }

    /// Sets the root's `[pitch, roll, yaw]`.
    pub fn root(&mut self, rotation: [f64; 3]) -> &mut Self {
        self.pose.root_rotation = rotation;
        self
    }

    /// Sets the root's offset from rest, metres (applied after grounding for `z`).
    pub fn shift(&mut self, shift: [f64; 3]) -> &mut Self {
        self.pose.root_shift = shift.into();
        self
    }
}

/// A keyframe at time `t`, written from the rest pose by `edit`.
pub fn key(model: &Body, t: f64, edit: impl FnOnce(&mut PoseEdit)) -> Key {
    let mut e = PoseEdit {
        model,
        pose: model.rest.clone(),
    };
    edit(&mut e);
    Key { t, pose: e.pose }
}

impl Motion {
    /// The pose at frame `frame` (before grounding and forward displacement).
    pub fn pose_at(&self, frame: usize) -> Pose {
        let n = self.keys.len();
        if n == 1 {
            return self.keys[0].pose.clone();
        }
        let t = if self.cyclic {
            frame as f64 / self.frames as f64
        } else {
            frame as f64 / (self.frames.max(2) - 1) as f64
        };
        // Segment i runs from key i to key i+1 (wrapping to key 0 at t = 1 when cyclic).
        let segments = if self.cyclic { n } else { n - 1 };
        let time = |i: isize| -> f64 {
            let wraps = i.div_euclid(n as isize) as f64;
            self.keys[i.rem_euclid(n as isize) as usize].t + wraps
        };
        let mut seg = 0;
        while seg + 1 < segments && t >= time(seg as isize + 1) {
            seg += 1;
        }
        let (t0, t1) = (time(seg as isize), time(seg as isize + 1));
        let u = if t1 > t0 {
            ((t - t0) / (t1 - t0)).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let at = |i: isize| -> Vec<f64> {
            let index = if self.cyclic {
                i.rem_euclid(n as isize)
            } else {
                i.clamp(0, n as isize - 1)
            };
            self.keys[index as usize].pose.to_vec()
        };
        let s = seg as isize;
        let (p0, p1, p2, p3) = (at(s - 1), at(s), at(s + 1), at(s + 2));
        let values: Vec<f64> = (0..p1.len())
            .map(|k| catmull_rom(p0[k], p1[k], p2[k], p3[k], u))
            .collect();
        Pose::from_slice(&values)
    }
}

/// Uniform Catmull-Rom interpolation between `b` and `c` at `u` in `[0, 1]`: passes through
/// every key with a continuous first derivative.
fn catmull_rom(a: f64, b: f64, c: f64, d: f64, u: f64) -> f64 {
    let u2 = u * u;
    let u3 = u2 * u;
    0.5 * (2.0 * b
        + (c - a) * u
        + (2.0 * a - 5.0 * b + 4.0 * c - d) * u2
        + (3.0 * b - a - 3.0 * c + d) * u3)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn catmull_rom_passes_through_keys() {
        assert_eq!(catmull_rom(0.0, 1.0, 5.0, 2.0, 0.0), 1.0);
        assert_eq!(catmull_rom(0.0, 1.0, 5.0, 2.0, 1.0), 5.0);
    }
}
