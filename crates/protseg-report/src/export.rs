//! A finished run's frames read back with their labels ([`RunFrames`]), and `protseg export`:
//! one labelled, coloured PLY per frame.

use protseg_voxel::frame::{Frame, ReadOptions};
use protseg_voxel::mesh::Fill;
use protseg_voxel::sequence::Sequence;
use protseg_voxel::{Error, npy, write};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// The frames of a finished `protseg segment` run, each read again from its input together
/// with the labels the run gave it.
pub struct RunFrames {
    dir: PathBuf,
    /// Where the frames are read from.
    pub input: PathBuf,
    sequence: Sequence,
    read_options: ReadOptions,
    /// Per frame of the run, its stem and its index in the sequence.
    frames: Vec<(String, usize)>,
}

impl RunFrames {
    /// Opens the run in `dir`; its frames are read from `input`, or from where the run read
    /// them.
    pub fn open(dir: &Path, input: Option<&Path>) -> Result<RunFrames, Error> {
        let run = protseg_run::run_dir::Summary::read(dir)?;
        if input.is_none() && run.input == Path::new(protseg_run::run_dir::IN_MEMORY) {
            return Err(Error::content(
                dir,
                "the run was made from points in memory: give its frames as files with --input",
            ));
        }
        let input = input.map_or(run.input, Path::to_path_buf);
        let sequence = Sequence::open(&input)?;
        let index_of: BTreeMap<&str, usize> = sequence
            .stems
            .iter()
            .enumerate()
            .map(|(i, s)| (s.as_str(), i))
            .collect();
        let frames: Vec<(String, usize)> = run
            .frames
            .iter()
            .map(|f| &f.stem)
            .map(|s| {
                let i = index_of.get(s.as_str()).copied().ok_or_else(|| {
                    Error::content(
                        &input,
                        format!("frame {s} of the run is not in this input: give the run's frames with --input"),
                    )
                })?;
                Ok((s.clone(), i))
            })
            .collect::<Result<_, Error>>()?;
        if frames.is_empty() {
            return Err(Error::content(dir, "the run has no frames"));
        }
        Ok(RunFrames {
            dir: dir.to_path_buf(),
            input,
            sequence,
            read_options: ReadOptions {
                voxel_size: run.parameters.config.voxel_size,
                fill: Fill::Solid,
            },
            frames,
        })
    }

    /// Frames in the run.
    pub fn len(&self) -> usize {
        self.frames.len()
    }

    /// Whether the run has no frames (never: [`RunFrames::open`] refuses such a run).
    pub fn is_empty(&self) -> bool {
        self.frames.is_empty()
    }

    /// The stem of frame `t`.
    pub fn stem(&self, t: usize) -> &str {
        &self.frames[t].0
    }

    /// Frame `t` (`t < len()`) as the run read it.
    pub fn frame(&self, t: usize) -> Result<Frame, Error> {
        self.sequence.read(self.frames[t].1, &self.read_options)
    }

    /// Frame `t` and its labels, one per point, checked to match.
    pub fn labelled(&self, t: usize) -> Result<(Frame, Vec<i32>), Error> {
        let stem = self.stem(t);
        let frame = self.frame(t)?;
        let path = self.dir.join("labels").join(format!("{stem}.npy"));
        let labels = npy::read_labels(&path)?;
        if labels.len() != frame.points.len() {
            return Err(Error::content(
                &path,
                format!(
                    "{} labels for the {} voxels of frame {stem}: is this the run's input? (give it with --input)",
                    labels.len(),
                    frame.points.len()
                ),
            ));
        }
        Ok((frame, labels))
    }
}

/// `protseg export -o DIR`: writes `out/<stem>.ply` for every frame of the run in `dir` (see
/// [`protseg_voxel::ply::encode_labelled_points`]); `on_frame(done, total)` after each. `out`
/// must be empty or absent unless `force`. Returns the files written.
pub fn ply(
    dir: &Path,
    input: Option<&Path>,
    out: &Path,
    force: bool,
    on_frame: &mut dyn FnMut(usize, usize),
) -> Result<Vec<PathBuf>, Error> {
    protseg_run::target::folder(out, force, "--out")?;
    let run = RunFrames::open(dir, input)?;
    std::fs::create_dir_all(out).map_err(|e| Error::write(out, e))?;
    let mut written = Vec::with_capacity(run.len());
    for t in 0..run.len() {
        let (frame, labels) = run.labelled(t)?;
        let path = out.join(format!("{}.ply", run.stem(t)));
        write::labelled_ply(&path, &frame.points, &labels)?;
        written.push(path);
        on_frame(t + 1, run.len());
    }
    Ok(written)
}
