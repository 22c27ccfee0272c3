//! Features of a segmented sequence for action recognition: per frame, where each tracked part
//! is relative to the torso, in units of the body's size, and how fast it moves
//! ([`features`]); or the angle at each part's joint and how fast it changes
//! ([`angle_features`]); or both ([`Kind`]).
//!
//! Invariant to where the body stands (positions relative to the torso part), to its size
//! and the voxel size (divided by the body's size), and to which way it faces (for each part
//! only its height above the torso and its horizontal distance from it, which a rotation
//! about the vertical leaves unchanged). A part missing for some frames (merged, occluded)
//! is interpolated between the frames it is seen in and held before and after them. Part ids
//! differ from run to run, so parts fill [`SLOTS`] slots in a fixed order: the parts seen in
//! the most frames, by their mean height, highest first (a standing body's head, then its
//! arms, then its legs). Joint angles fill the same slots: each slot's part's angle with
//! the part it joins.

use crate::Error;

/// Parts besides the torso that get features (a human's head and four limbs).
pub const SLOTS: usize = 5;

/// Features per frame: per slot height, horizontal distance and their two velocities; then
/// the torso's horizontal and vertical speeds.
pub const DIM: usize = 4 * SLOTS + 2;

/// Features per frame of [`angle_features`]: per slot the angle and its velocity.
pub const ANGLE_DIM: usize = 2 * SLOTS;

/// Which features describe a sequence (`protseg classify` reads positions; `cargo xtask
/// actions` measures the others beside them).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Kind {
    /// The parts' positions relative to the torso and their velocities ([`features`]).
    #[default]
    Positions,
    /// The angles at the parts' joints and their velocities ([`angle_features`]).
    Angles,
    /// Both, positions first.
    Both,
}

impl Kind {
    /// Every kind, in the order reports list them.
    pub const ALL: [Kind; 3] = [Kind::Positions, Kind::Angles, Kind::Both];

    /// Features per frame.
    pub fn dim(self) -> usize {
        match self {
            Kind::Positions => DIM,
            Kind::Angles => ANGLE_DIM,
            Kind::Both => DIM + ANGLE_DIM,
        }
    }

    /// Whether the kind reads joint angles.
    pub fn needs_angles(self) -> bool {
        self != Kind::Positions
    }

    /// The kind's name, as reports spell it.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Positions => "positions",
            Kind::Angles => "angles",
            Kind::Both => "both",
        }
    }
}

/// Per part id, the angle in degrees at its joint with its parent in every frame of the
/// sequence (`None` where the part has no pose or is not yet in the skeleton).
pub type Angles = std::collections::BTreeMap<u32, Vec<Option<f64>>>;

/// One part's centroid in one frame (a row of `trajectories.csv`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Observation {
    /// Frame index.
    pub frame: usize,
    /// Part (cluster) id.
    pub part: u32,
    /// Centroid.
    pub centroid: [f64; 3],
    /// Voxels.
    pub voxels: usize,
}

/// Per part, its centroid at every frame of `0..frames`: `None` where unseen.
fn tracks(
    rows: &[Observation],
    frames: usize,
) -> std::collections::BTreeMap<u32, Vec<Option<[f64; 3]>>> {
    let mut out = std::collections::BTreeMap::new();
    for r in rows {
        out.entry(r.part).or_insert_with(|| vec![None; frames])[r.frame] = Some(r.centroid);
    }
    out
}

/// A track with its gaps filled: interpolated between seen frames, held at the ends.
fn filled(track: &[Option<[f64; 3]>]) -> Option<Vec<[f64; 3]>> {
    let seen: Vec<usize> = (0..track.len()).filter(|&t| track[t].is_some()).collect();
    let (&first, &last) = (seen.first()?, seen.last()?);
    let at = |t: usize| track[t].unwrap_or_default();
    let out = (0..track.len()).map(|t| {
        if t <= first {
            at(first)
        } else if t >= last {
            at(last)
        } else {
            let after = seen.partition_point(|&s| s < t);
            let (a, b) = (seen[after - 1], seen[after]);
            let w = (t - a) as f64 / (b - a) as f64;
            let (pa, pb) = (at(a), at(b));
            [0, 1, 2].map(|k| pa[k] + w * (pb[k] - pa[k]))
        }
    });
    Some(out.collect())
}

/// The torso's track, the body's size and the slots' parts (their ids and positions relative
/// to the torso, as height and horizontal distance, per frame), from which both kinds of
/// features are made.
struct Layout {
    torso_track: Vec<[f64; 3]>,
    across: Vec<usize>,
    up: usize,
    size: f64,
    parts: Vec<(u32, Vec<(f64, f64)>)>,
}

/// The features of a sequence of `frames` frames whose parts were seen as `rows`, with the
/// world axis `up` (0, 1, 2) vertical: `frames` vectors of [`DIM`] numbers.
pub fn features(rows: &[Observation], frames: usize, up: usize) -> Result<Vec<Vec<f64>>, Error> {
    let Layout {
        torso_track,
        across,
        up,
        size,
        parts,
    } = layout(rows, frames, up)?;
    let mut out = vec![vec![0.0; DIM]; frames];
    for (slot, (_, p)) in parts.iter().enumerate() {
        for t in 0..frames {
            let (h, r) = (p[t].0 / size, p[t].1 / size);
            let (ph, pr) = if t == 0 {
                (h, r)
            } else {
                (p[t - 1].0 / size, p[t - 1].1 / size)
            };
            out[t][4 * slot..4 * slot + 4].copy_from_slice(&[h, r, h - ph, r - pr]);
        }
    }
    for t in 1..frames {
        let d = [0, 1, 2].map(|k| (torso_track[t][k] - torso_track[t - 1][k]) / size);
        out[t][4 * SLOTS] = d[across[0]].hypot(d[across[1]]);
        out[t][4 * SLOTS + 1] = d[up];
    }
    Ok(out)
}

/// The joint-angle features of the same sequence: per slot (the slots of [`features`]) the
/// angle at its part's joint, in radians, and its change from the previous frame; `frames`
/// vectors of [`ANGLE_DIM`] numbers. A part's missing angles are interpolated and held like
/// its positions; a slot whose part has none stays zero.
pub fn angle_features(
    rows: &[Observation],
    frames: usize,
    up: usize,
    angles: &Angles,
) -> Result<Vec<Vec<f64>>, Error> {
    let parts = layout(rows, frames, up)?.parts;
    let mut out = vec![vec![0.0; ANGLE_DIM]; frames];
    for (slot, (id, _)) in parts.iter().enumerate() {
        let Some(track) = angles.get(id) else {
            continue;
        };
        if track.len() != frames {
            return Err(Error::Dimension(format!(
                "part {id}: angles for {} frames of {frames}",
                track.len()
            )));
        }
        if track.iter().flatten().any(|a| !a.is_finite()) {
            return Err(Error::NotFinite(format!(
                "part {id}: an angle is not a finite number"
            )));
        }
        let as_points: Vec<Option<[f64; 3]>> = track
            .iter()
            .map(|a| a.map(|a| [a.to_radians(), 0.0, 0.0]))
            .collect();
        let Some(filled) = filled(&as_points) else {
            continue;
        };
        for t in 0..frames {
            let previous = filled[t.saturating_sub(1)][0];
            out[t][2 * slot..2 * slot + 2]
                .copy_from_slice(&[filled[t][0], filled[t][0] - previous]);
        }
    }
    Ok(out)
}

/// The features of `kind`: [`features`], [`angle_features`] or both side by side.
pub fn features_of(
    kind: Kind,
    rows: &[Observation],
    frames: usize,
    up: usize,
    angles: &Angles,
) -> Result<Vec<Vec<f64>>, Error> {
    Ok(match kind {
        Kind::Positions => features(rows, frames, up)?,
        Kind::Angles => angle_features(rows, frames, up, angles)?,
        Kind::Both => {
            let mut out = features(rows, frames, up)?;
            for (f, a) in out
                .iter_mut()
                .zip(angle_features(rows, frames, up, angles)?)
            {
                f.extend(a);
            }
            out
        }
    })
}

fn layout(rows: &[Observation], frames: usize, up: usize) -> Result<Layout, Error> {
    if up > 2 {
        return Err(Error::Dimension(format!(
            "up axis {up}: expected 0, 1 or 2"
        )));
    }
    if frames == 0 || rows.is_empty() {
        return Err(Error::Empty("no part was seen in any frame".into()));
    }
    if let Some(r) = rows.iter().find(|r| r.frame >= frames) {
        return Err(Error::Dimension(format!(
            "a part seen at frame {} of {frames}",
            r.frame
        )));
    }
    if rows
        .iter()
        .any(|r| r.centroid.iter().any(|c| !c.is_finite()))
    {
        return Err(Error::NotFinite("a centroid is not a finite number".into()));
    }
    let mut voxels = std::collections::BTreeMap::<u32, usize>::new();
    let mut seen = std::collections::BTreeMap::<u32, usize>::new();
    for r in rows {
        *voxels.entry(r.part).or_default() += r.voxels;
        *seen.entry(r.part).or_default() += 1;
    }
    let torso = voxels
        .iter()
        .max_by(|a, b| a.1.cmp(b.1).then(b.0.cmp(a.0)))
        .map(|(&id, _)| id)
        .ok_or_else(|| Error::Empty("no part".into()))?;
    let tracks = tracks(rows, frames);
    let torso_track = tracks
        .get(&torso)
        .and_then(|t| filled(t))
        .ok_or_else(|| Error::Empty("the torso is never seen".into()))?;
    let across: Vec<usize> = (0..3).filter(|&a| a != up).collect();
    // Each part's position relative to the torso, as (height, horizontal distance).
    let relative = |c: [f64; 3], t: usize| -> (f64, f64) {
        let d = [0, 1, 2].map(|k| c[k] - torso_track[t][k]);
        (d[up], d[across[0]].hypot(d[across[1]]))
    };
    let mut parts: Vec<(u32, Vec<(f64, f64)>)> = tracks
        .iter()
        .filter(|(id, _)| **id != torso)
        .filter_map(|(&id, track)| {
            let f = filled(track)?;
            Some((id, (0..frames).map(|t| relative(f[t], t)).collect()))
        })
        .collect();
    // The body's size: the median over frames of the parts' mean distance from the torso.
    let mut sizes: Vec<f64> = (0..frames)
        .filter_map(|t| {
            let d: Vec<f64> = parts.iter().map(|(_, p)| p[t].0.hypot(p[t].1)).collect();
            (!d.is_empty()).then(|| d.iter().sum::<f64>() / d.len() as f64)
        })
        .collect();
    sizes.sort_by(f64::total_cmp);
    let size = sizes
        .get(sizes.len() / 2)
        .copied()
        .filter(|s| *s > 0.0)
        .unwrap_or(1.0);
    parts.sort_by(|a, b| seen[&b.0].cmp(&seen[&a.0]).then(a.0.cmp(&b.0)));
    parts.truncate(SLOTS);
    let mean_height = |p: &[(f64, f64)]| p.iter().map(|x| x.0).sum::<f64>() / p.len() as f64;
    parts.sort_by(|a, b| {
        mean_height(&b.1)
            .total_cmp(&mean_height(&a.1))
            .then(a.0.cmp(&b.0))
    });
    Ok(Layout {
        torso_track,
        across,
        up,
        size,
        parts,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A torso at `at` with a head above it and two arms swinging about the vertical.
    fn body(at: [f64; 3], turn: f64, scale: f64, frames: usize) -> Vec<Observation> {
        let mut rows = Vec::new();
        for t in 0..frames {
            let swing = (t as f64 * 0.5).sin();
            let parts = [
                (0u32, [0.0, 0.0, 0.0], 1000),
                (7, [0.0, 0.0, 3.0], 100),
                (3, [2.0, swing, 1.0], 150),
                (4, [-2.0, -swing, 1.0], 150),
            ];
            for (part, offset, voxels) in parts {
                let (c, s) = (turn.cos(), turn.sin());
                let o = [
                    offset[0] * c - offset[1] * s,
                    offset[0] * s + offset[1] * c,
                    offset[2],
                ];
                rows.push(Observation {
                    frame: t,
                    part,
                    centroid: [0, 1, 2].map(|k| at[k] + scale * o[k]),
                    voxels,
                });
            }
        }
        rows
    }

    fn near(a: &[Vec<f64>], b: &[Vec<f64>]) -> bool {
        a.iter()
            .flatten()
            .zip(b.iter().flatten())
            .all(|(x, y)| (x - y).abs() < 1e-9)
    }

    #[test]
    fn features_ignore_where_the_body_stands_which_way_it_faces_and_its_size() {
        let base = features(&body([0.0; 3], 0.0, 1.0, 12), 12, 2).unwrap_or_default();
        assert_eq!(base.len(), 12);
        assert_eq!(base[0].len(), DIM);
        let moved = features(&body([10.0, -4.0, 2.0], 1.1, 3.5, 12), 12, 2).unwrap_or_default();
        assert!(near(&base, &moved));
        // The head fills the first slot: the highest, right above the torso, and still.
        assert!(
            base.iter()
                .all(|f| f[0] > f[4] && f[1].abs() < 1e-12 && f[2] == 0.0)
        );
    }

    #[test]
    fn a_part_missing_for_a_few_frames_is_interpolated() {
        let full = body([0.0; 3], 0.0, 1.0, 12);
        let gap: Vec<Observation> = full
            .iter()
            .copied()
            .filter(|r| !(r.part == 7 && (4..7).contains(&r.frame)))
            .collect();
        let a = features(&full, 12, 2).unwrap_or_default();
        let b = features(&gap, 12, 2).unwrap_or_default();
        // The head does not move relative to the torso: filling the gap changes nothing.
        assert!(near(&a, &b));
        assert!(features(&[], 12, 2).is_err());
        assert!(features(&full, 12, 3).is_err());
        assert!(features(&full, 5, 2).is_err());
    }

    /// Each arm's angle swings with it; the head's stays at zero.
    fn angles(frames: usize) -> Angles {
        let swing = |t: usize| 90.0 + 20.0 * (t as f64 * 0.5).sin();
        Angles::from([
            (7, vec![Some(0.0); frames]),
            (3, (0..frames).map(|t| Some(swing(t))).collect()),
            (4, (0..frames).map(|t| Some(180.0 - swing(t))).collect()),
        ])
    }

    #[test]
    fn joint_angles_fill_the_slots_of_their_parts_whatever_their_ids() {
        let rows = body([0.0; 3], 0.0, 1.0, 12);
        let a = angle_features(&rows, 12, 2, &angles(12)).unwrap_or_default();
        assert_eq!(a.len(), 12);
        assert_eq!(a[0].len(), ANGLE_DIM);
        // Slot 0 is the head (still), slots 1 and 2 the arms, in radians.
        assert!(a.iter().all(|f| f[0] == 0.0 && f[1] == 0.0));
        assert!((a[3][2] - (90.0 + 20.0 * 1.5f64.sin()).to_radians()).abs() < 1e-12);
        assert!((a[3][3] - (a[3][2] - a[2][2])).abs() < 1e-12);
        // The same body with its parts under other ids gives the same features.
        let renamed = |id: u32| [0u32, 1, 2, 12, 13, 5, 6, 11][id as usize];
        let rows2: Vec<Observation> = rows
            .iter()
            .map(|r| Observation {
                part: renamed(r.part),
                ..*r
            })
            .collect();
        let angles2: Angles = angles(12)
            .into_iter()
            .map(|(id, a)| (renamed(id), a))
            .collect();
        let b = angle_features(&rows2, 12, 2, &angles2).unwrap_or_default();
        assert!(near(&a, &b));
        let both = features_of(Kind::Both, &rows, 12, 2, &angles(12)).unwrap_or_default();
        assert_eq!(both[5].len(), Kind::Both.dim());
        assert_eq!(both[5][DIM..], a[5][..]);
    }

    #[test]
    fn missing_angles_are_filled_and_bad_ones_refused() {
        let rows = body([0.0; 3], 0.0, 1.0, 12);
        let mut gaps = angles(12);
        let arm = gaps.get_mut(&3).map(|a| {
            a[0] = None;
            a[5] = None;
        });
        assert!(arm.is_some());
        let a = angle_features(&rows, 12, 2, &gaps).unwrap_or_default();
        let full = angle_features(&rows, 12, 2, &angles(12)).unwrap_or_default();
        // Held before the first angle, interpolated between its neighbours.
        assert_eq!(a[0][2], full[1][2]);
        assert!((a[5][2] - (full[4][2] + full[6][2]) / 2.0).abs() < 1e-12);
        let mut short = angles(12);
        short.insert(3, vec![Some(1.0); 5]);
        assert!(angle_features(&rows, 12, 2, &short).is_err());
        let mut nan = angles(12);
        nan.insert(3, vec![Some(f64::NAN); 12]);
        assert!(angle_features(&rows, 12, 2, &nan).is_err());
    }
}
