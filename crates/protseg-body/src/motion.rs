//! Motions: keyframed poses interpolated smoothly over a number of frames.

use crate::model::{Body, Pose};
use crate::rng::Rng;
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

/// How one performance of a motion differs from its keyframes: the variety within an action
/// (people wave higher or lower, faster or slower, with either arm). The default changes
/// nothing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Style {
    /// Every key's angles away from the rest pose, times this (0.8: a smaller movement).
    pub amplitude: f64,
    /// The motion's length in frames, times this (1.25: a quarter slower); a moving body
    /// covers the same ground per cycle.
    pub tempo: f64,
    /// Randomness of each key, from 0: its time moves by up to `jitter` times half the gap
    /// to its neighbours, and every angle by up to `10 * jitter` degrees either way.
    pub jitter: f64,
    /// Left and right swapped (links named `l_*` and `r_*`): the left arm waves.
    pub mirror: bool,
    /// Where a cyclic motion starts, as a fraction of its cycle (ignored for the others).
    pub phase: f64,
}

impl Default for Style {
    fn default() -> Self {
        Style {
            amplitude: 1.0,
            tempo: 1.0,
            jitter: 0.0,
            mirror: false,
            phase: 0.0,
        }
    }
}

impl Motion {
    /// This motion performed in `style` by `model`, its randomness drawn from `seed`.
    pub fn styled(&self, model: &Body, style: &Style, seed: u64) -> Motion {
        let mut out = self.clone();
        let rest = &model.rest;
        let mut rng = Rng::keyed(seed, &[6]);
        let mut jitter = |range: f64| (2.0 * rng.uniform() - 1.0) * style.jitter * range;
        let times: Vec<f64> = self.keys.iter().map(|k| k.t).collect();
        let n = times.len();
        for (i, key) in out.keys.iter_mut().enumerate() {
            let pose = &mut key.pose;
            for (angles, rest) in pose.joints.iter_mut().zip(&rest.joints) {
                for (a, r) in angles.iter_mut().zip(rest) {
                    *a = r + style.amplitude * (*a - r) + jitter(10.0);
                }
            }
            for (a, r) in pose.root_rotation.iter_mut().zip(rest.root_rotation) {
                *a = r + style.amplitude * (*a - r) + jitter(10.0);
            }
            pose.root_shift =
                rest.root_shift + (pose.root_shift - rest.root_shift) * style.amplitude;
            if style.mirror {
                mirrored(model, pose);
            }
            // A non-cyclic motion keeps its first and last keys at its ends.
            let interior = self.cyclic || (i > 0 && i + 1 < n);
            if interior && n > 1 {
                let before = if i > 0 {
                    times[i] - times[i - 1]
                } else {
                    times[0] + 1.0 - times[n - 1]
                };
                let after = if i + 1 < n {
                    times[i + 1] - times[i]
                } else {
                    times[0] + 1.0 - times[i]
                };
                key.t = times[i] + jitter(0.5 * before.min(after));
            }
        }
        if self.cyclic {
            // Times stay in [0, 1) and in order: a key jittered across 0 or 1 wraps.
            for key in &mut out.keys {
                key.t = key.t.rem_euclid(1.0);
            }
            out.keys.sort_by(|a, b| a.t.total_cmp(&b.t));
        }
        out.frames = ((self.frames as f64 * style.tempo).round() as usize).max(2);
        out.velocity = self.velocity * (self.frames as f64 / out.frames as f64);
        if style.mirror {
            out.velocity.x = -out.velocity.x;
        }
        out
    }

    /// The pose at frame `frame` (before grounding and forward displacement).
    pub fn pose_at(&self, frame: usize) -> Pose {
        let n = self.keys.len();
        if n == 1 {
            return self.keys[0].pose.clone();
        }
        let t = if self.cyclic {
            // Past the cycle's end it starts again; before the first key (one moved off time
            // 0 by a style) lies the segment from the last key, wrapping.
            let t = (frame as f64 / self.frames as f64).fract();
            if t < self.keys[0].t { t + 1.0 } else { t }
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

/// `pose` reflected through the body's sagittal plane (`x = 0`): the angles of each `l_*`
/// link and its `r_*` twin swapped (each link's `mirror` sign turns them into a reflection),
/// and the reflection's sign change on the other links' and the root's abduction and twist.
fn mirrored(model: &Body, pose: &mut Pose) {
    let original = pose.joints.clone();
    for (i, link) in model.links.iter().enumerate() {
        let twin = ["l_", "r_"]
            .iter()
            .zip(["r_", "l_"])
            .find_map(|(from, to)| {
                link.name
                    .strip_prefix(from)
                    .map(|rest| format!("{to}{rest}"))
            })
            .and_then(|name| model.links.iter().position(|l| l.name == name));
        match twin {
            Some(j) => pose.joints[i] = original[j],
            None => {
                pose.joints[i][1] = -original[i][1];
                pose.joints[i][2] = -original[i][2];
            }
        }
    }
    pose.root_rotation[1] = -pose.root_rotation[1];
    pose.root_rotation[2] = -pose.root_rotation[2];
    pose.root_shift.x = -pose.root_shift.x;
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
