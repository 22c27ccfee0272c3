//! Features of a segmented sequence for action recognition: per frame, where each tracked part
//! is relative to the torso, in units of the body's size, and how fast it moves.
//!
//! Invariant to where the body stands (positions relative to the torso part), to its size
//! and the voxel size (divided by the body's size), and to which way it faces (for each part
//! only its height above the torso and its horizontal distance from it, which a rotation
//! about the vertical leaves unchanged). A part missing for some frames (merged, occluded)
//! is interpolated between the frames it is seen in and held before and after them. Part ids
//! differ from run to run, so parts fill [`SLOTS`] slots in a fixed order: the parts seen in
//! the most frames, by their mean height, highest first (a standing body's head, then its
//! arms, then its legs).

use crate::Error;

/// Parts besides the torso that get features (a human's head and four limbs).
pub const SLOTS: usize = 5;

/// Features per frame: per slot height, horizontal distance and their two velocities; then
/// the torso's horizontal and vertical speeds.
pub const DIM: usize = 4 * SLOTS + 2;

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

/// The features of a sequence of `frames` frames whose parts were seen as `rows`, with the
/// world axis `up` (0, 1, 2) vertical: `frames` vectors of [`DIM`] numbers.
pub fn features(rows: &[Observation], frames: usize, up: usize) -> Result<Vec<Vec<f64>>, Error> {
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
}
