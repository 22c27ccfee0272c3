//! Synthetic fixture sequences: `manifest.json`, `frames/<stem>.npy`, `truth/<stem>.npy`.
//!
//! The layout is the project's contract for ground-truth sequences (docs/usage.md, "Synthetic
//! bodies with ground truth"). Frames are `(N, 3)` int32 grid coordinates; multiply by
//! [`Manifest::voxel_size`] for metres. Truth files hold one int32 link id per voxel, in frame
//! order; `-1` marks a voxel that belongs to no link (clutter).

use crate::{Error, GridPoint, npy};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Link id written for voxels that belong to no generating link (clutter).
pub const NO_LINK: i32 = -1;

/// The description of a fixture sequence.
///
/// The first six fields are the contract; the rest is extra ground truth that readers may
/// ignore. Absent optional fields read as empty.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Manifest {
    /// Edge of a voxel, in metres.
    pub voxel_size: f64,
    /// Stems of the frame files, in temporal order.
    pub frames: Vec<String>,
    /// `links[i]` is the name of link id `i`.
    pub links: Vec<String>,
    /// A-priori segmentations by name (`limbs`, `extremities`, `bulk`): link name to segment.
    #[serde(default)]
    pub apriori: BTreeMap<String, BTreeMap<String, String>>,
    /// Per frame, the number of protrusions that touch no other part.
    #[serde(default)]
    pub visible_protrusions: Vec<u32>,
    /// The arguments that produced the sequence.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub generator: Option<serde_json::Value>,
    /// Which grid axis points up: `"x"`, `"y"` or `"z"`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub up: Option<String>,
    /// Frames per second of the motion.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub frame_rate: Option<f64>,
    /// The kinematic tree: `parents[i]` is the link id of link `i`'s parent (`None` at the root).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub parents: Vec<Option<usize>>,
    /// The protrusions (limbs, head, fingers, tail) as lists of link names, base link first.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub protrusions: BTreeMap<String, Vec<String>>,
    /// Names of the joints; a joint is where link `i` meets its parent, named after link `i`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub joints: Vec<String>,
    /// Per frame, the joint positions in grid units (same frame as the voxels), in the order
    /// of [`Manifest::joints`].
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub joint_positions: Vec<Vec<[f64; 3]>>,
}

impl Manifest {
    /// Checks the internal consistency a reader relies on.
    pub fn validate(&self, path: &Path) -> Result<(), Error> {
        if !(self.voxel_size.is_finite() && self.voxel_size > 0.0) {
            return Err(Error::content(path, "voxel_size must be a positive number"));
        }
        if !self.visible_protrusions.is_empty()
            && self.visible_protrusions.len() != self.frames.len()
        {
            return Err(Error::content(
                path,
                format!(
                    "visible_protrusions has {} entries for {} frames",
                    self.visible_protrusions.len(),
                    self.frames.len()
                ),
            ));
        }
        for (name, map) in &self.apriori {
            if let Some(link) = map.keys().find(|l| !self.links.contains(l)) {
                return Err(Error::content(
                    path,
                    format!("a-priori segmentation '{name}' names unknown link '{link}'"),
                ));
            }
        }
        Ok(())
    }
}

/// One frame of a fixture: voxel coordinates and the link id of each voxel.
#[derive(Debug, Clone, PartialEq, Eq, Default)]
pub struct LabelledFrame {
    /// Voxel grid coordinates.
    pub points: Vec<GridPoint>,
    /// One link id per voxel, [`NO_LINK`] for clutter.
    pub truth: Vec<i32>,
}

/// A fixture sequence on disk.
#[derive(Debug, Clone)]
pub struct FixtureDir {
    root: PathBuf,
    /// The parsed `manifest.json`.
    pub manifest: Manifest,
}

impl FixtureDir {
    /// Opens a fixture directory and reads its manifest.
    pub fn open(root: &Path) -> Result<Self, Error> {
        let path = root.join("manifest.json");
        let bytes = crate::read_file(&path)?;
        let manifest: Manifest = serde_json::from_slice(&bytes).map_err(|e| Error::Format {
            path: path.clone(),
            offset: 0,
            message: format!("line {}, column {}: {e}", e.line(), e.column()),
        })?;
        manifest.validate(&path)?;
        Ok(FixtureDir {
            root: root.to_path_buf(),
            manifest,
        })
    }

    /// The path of a frame's coordinates.
    pub fn frame_path(&self, stem: &str) -> PathBuf {
        self.root.join("frames").join(format!("{stem}.npy"))
    }

    /// The path of a frame's link ids.
    pub fn truth_path(&self, stem: &str) -> PathBuf {
        self.root.join("truth").join(format!("{stem}.npy"))
    }

    /// Reads frame `index` (coordinates and truth), checking they have the same length.
    pub fn read_frame(&self, index: usize) -> Result<LabelledFrame, Error> {
        let stem = self.manifest.frames.get(index).ok_or_else(|| {
            Error::content(&self.root, format!("no frame {index} in the manifest"))
        })?;
        let points = npy::read_points(&self.frame_path(stem))?;
        let truth_path = self.truth_path(stem);
        let truth = npy::read_labels(&truth_path)?;
        if truth.len() != points.len() {
            return Err(Error::content(
                &truth_path,
                format!("{} labels for {} voxels", truth.len(), points.len()),
            ));
        }
        Ok(LabelledFrame { points, truth })
    }
}

/// The files of a fixture sequence as (path relative to its root, bytes), manifest last.
pub fn encode_fixture(
    manifest: &Manifest,
    frames: &[LabelledFrame],
) -> Result<Vec<(PathBuf, Vec<u8>)>, Error> {
    let here = Path::new("manifest.json");
    manifest.validate(here)?;
    if frames.len() != manifest.frames.len() {
        return Err(Error::content(
            here,
            format!(
                "{} frames given for {} in the manifest",
                frames.len(),
                manifest.frames.len()
            ),
        ));
    }
    let mut files = Vec::with_capacity(2 * frames.len() + 1);
    for (stem, frame) in manifest.frames.iter().zip(frames) {
        if frame.points.len() != frame.truth.len() {
            return Err(Error::content(
                here,
                format!(
                    "frame {stem}: {} labels for {} voxels",
                    frame.truth.len(),
                    frame.points.len()
                ),
            ));
        }
        let points = npy::encode_i32(&[frame.points.len(), 3], frame.points.as_flattened());
        let truth = npy::encode_i32(&[frame.truth.len()], &frame.truth);
        files.push((Path::new("frames").join(format!("{stem}.npy")), points));
        files.push((Path::new("truth").join(format!("{stem}.npy")), truth));
    }
    let mut json =
        serde_json::to_vec_pretty(manifest).map_err(|e| Error::content(here, e.to_string()))?;
    json.push(b'\n');
    files.push((here.to_path_buf(), json));
    Ok(files)
}

/// Writes a fixture sequence to `root` (created if needed): every frame, then the manifest,
/// so that a directory with a manifest is a complete sequence. Each file is written
/// atomically.
pub fn write_fixture(
    root: &Path,
    manifest: &Manifest,
    frames: &[LabelledFrame],
) -> Result<(), Error> {
    for (relative, bytes) in encode_fixture(manifest, frames)? {
        let path = root.join(relative);
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir).map_err(|e| Error::write(dir, e))?;
        }
        crate::write_atomic(&path, &bytes)?;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest() -> Manifest {
        Manifest {
            voxel_size: 0.01,
            frames: vec!["0000".into()],
            links: vec!["a".into(), "b".into()],
            apriori: BTreeMap::new(),
            visible_protrusions: vec![1],
            generator: None,
            up: None,
            frame_rate: None,
            parents: vec![],
            protrusions: BTreeMap::new(),
            joints: vec![],
            joint_positions: vec![],
        }
    }

    #[test]
    fn write_then_read() {
        let dir = std::env::temp_dir().join(format!("protseg-fixture-{}", std::process::id()));
        let frame = LabelledFrame {
            points: vec![[1, 2, 3], [4, 5, 6]],
            truth: vec![0, 1],
        };
        write_fixture(&dir, &manifest(), std::slice::from_ref(&frame)).unwrap();
        let fx = FixtureDir::open(&dir).unwrap();
        assert_eq!(fx.manifest, manifest());
        assert_eq!(fx.read_frame(0).unwrap(), frame);
        assert!(fx.read_frame(1).is_err());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn mismatched_lengths_are_refused() {
        let frame = LabelledFrame {
            points: vec![[1, 2, 3]],
            truth: vec![],
        };
        assert!(encode_fixture(&manifest(), &[frame]).is_err());
        assert!(encode_fixture(&manifest(), &[]).is_err());
    }
}
