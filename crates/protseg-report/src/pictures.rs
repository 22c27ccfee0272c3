//! `protseg render`: pictures of a finished `protseg segment` run, one PNG per frame and
//! optionally a GIF of the whole sequence.
//!
//! Each frame's voxels are read again from the run's input (or `input`), coloured by cluster
//! id through the fixed palette (the same id has the same colour in every frame) and splatted
//! through one camera and one viewport for the whole sequence, so that the body moves in the
//! picture as it moved in space. Centroid trajectories (from `trajectories.csv`) and the stick
//! model (from `model.json`) are drawn over the voxels, not hidden by them.

use crate::export::RunFrames;
use protseg_render::{Animation, Camera, Image, View, Viewport, render};
use protseg_run::run_dir::{FrameModel, MODEL, ModelFile};
use protseg_voxel::fixture::Manifest;
use protseg_voxel::{Error, palette, read_file, write_atomic};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// What to draw, and where.
#[derive(Debug, Clone, PartialEq)]
pub struct Options {
    /// The frames: the run's recorded input when `None`.
    pub input: Option<PathBuf>,
    /// The camera's direction.
    pub view: View,
    /// The world axis that points up (0, 1, 2); `None` chooses with [`up_axis`].
    pub up: Option<usize>,
    /// Picture width, pixels.
    pub width: u32,
    /// Picture height, pixels.
    pub height: u32,
    /// Draw each cluster's centroid trajectory up to the frame.
    pub trajectories: bool,
    /// Draw the stick model (needs a run made with `--model`).
    pub model: bool,
    /// A directory for one `<stem>.png` per frame.
    pub png: Option<PathBuf>,
    /// A GIF of the whole sequence.
    pub gif: Option<PathBuf>,
    /// Frames per second of the GIF.
    pub fps: f64,
    /// Write into a non-empty PNG folder and over an existing GIF ([`protseg_run::target`]).
    pub force: bool,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            input: None,
            view: View::FRONT,
            up: None,
            width: 480,
            height: 480,
            trajectories: false,
            model: false,
            png: None,
            gif: None,
            fps: 10.0,
            force: false,
        }
    }
}

/// What was drawn.
#[derive(Debug, Clone, PartialEq)]
pub struct Rendered {
    /// Frames drawn.
    pub frames: usize,
    /// The up axis used.
    pub up: usize,
    /// The files written.
    pub written: Vec<PathBuf>,
}

/// The axis that points up when none is given: the fixture manifest's `up` next to the input
/// when there is one; `y` for meshes (the convention of OBJ, PLY and OFF); otherwise the axis
/// along which `points` (the first frame) extend furthest.
pub fn up_axis(input: &Path, points: &[[f64; 3]], is_mesh: bool) -> usize {
    let candidates = [
        input.to_path_buf(),
        input.join("manifest.json"),
        input
            .parent()
            .map(|p| p.join("manifest.json"))
            .unwrap_or_default(),
    ];
    for path in candidates
        .iter()
        .filter(|p| p.ends_with("manifest.json") && p.is_file())
    {
        let up = read_file(path)
            .ok()
            .and_then(|b| serde_json::from_slice::<Manifest>(&b).ok())
            .and_then(|m| m.up);
        match up.as_deref() {
            Some("x") => return 0,
            Some("y") => return 1,
            Some("z") => return 2,
            _ => {}
        }
    }
    if is_mesh {
        return 1;
    }
    let mut lo = [f64::INFINITY; 3];
    let mut hi = [f64::NEG_INFINITY; 3];
    for p in points {
        for a in 0..3 {
            lo[a] = lo[a].min(p[a]);
            hi[a] = hi[a].max(p[a]);
        }
    }
    (0..3)
        .max_by(|&a, &b| (hi[a] - lo[a]).total_cmp(&(hi[b] - lo[b])))
        .unwrap_or(2)
}

/// Per cluster id, its centroid at each frame index.
pub(crate) type Trajectories = BTreeMap<u32, Vec<(usize, [f64; 3])>>;

pub(crate) fn read_trajectories(path: &Path) -> Result<Trajectories, Error> {
    let mut out = Trajectories::new();
    for r in protseg_run::run_dir::read_trajectories(path)? {
        out.entry(r.cluster)
            .or_default()
            .push((r.frame, r.centroid));
    }
    Ok(out)
}

pub(crate) fn read_models(path: &Path) -> Result<Vec<FrameModel>, Error> {
    Ok(ModelFile::read(path)?.frames)
}

/// A colour darkened by `factor` (0 black, 1 unchanged).
fn darker(c: [u8; 3], factor: f64) -> [u8; 3] {
    c.map(|v| (v as f64 * factor).round() as u8)
}

/// A run ready to draw: its frames, one camera and one viewport for all of them, and the
/// overlays asked for.
pub struct Scene {
    run: RunFrames,
    camera: Camera,
    viewport: Viewport,
    up: usize,
    trajectories: Trajectories,
    models: Vec<FrameModel>,
}

impl Scene {
    /// Prepares the run in `dir` (reads every frame once to fit the viewport).
    pub fn open(dir: &Path, options: &Options) -> Result<Scene, Error> {
        let run = RunFrames::open(dir, options.input.as_deref())?;
        let trajectories = if options.trajectories {
            read_trajectories(&dir.join("trajectories.csv"))?
        } else {
            Trajectories::new()
        };
        let models = if options.model {
            read_models(&dir.join(MODEL))?
        } else {
            Vec::new()
        };
        let first = run.frame(0)?;
        let up = options
            .up
            .unwrap_or_else(|| up_axis(&run.input, &first.points, first.format.is_mesh()));
        let point_size = protseg_model::pitch(&first.points)
            .unwrap_or(1.0)
            .max(1e-12);
        let camera = Camera::new(options.view, up);
        let mut lo = [f64::INFINITY; 2];
        let mut hi = [f64::NEG_INFINITY; 2];
        for t in 0..run.len() {
            for p in run.frame(t)?.points {
                let (x, y, _) = camera.project(p);
                lo = [lo[0].min(x), lo[1].min(y)];
                hi = [hi[0].max(x), hi[1].max(y)];
            }
        }
        let viewport = Viewport::bounding(lo, hi, options.width, options.height, point_size);
        Ok(Scene {
            run,
            camera,
            viewport,
            up,
            trajectories,
            models,
        })
    }

    /// Frames in the run.
    pub fn len(&self) -> usize {
        self.run.len()
    }

    /// Whether the run has no frames (never: [`Scene::open`] refuses such a run).
    pub fn is_empty(&self) -> bool {
        self.run.is_empty()
    }

    /// The stem of frame `t`.
    pub fn stem(&self, t: usize) -> &str {
        self.run.stem(t)
    }

    /// The up axis in use.
    pub fn up(&self) -> usize {
        self.up
    }

    /// Draws frame `t` of the run (`t < len()`).
    pub fn draw(&self, t: usize) -> Result<Image, Error> {
        let (frame, labels) = self.run.labelled(t)?;
        let colours: Vec<_> = labels.iter().map(|&l| palette::colour(l)).collect();
        let mut image = render(&frame.points, &colours, &self.camera, &self.viewport);
        let pixel = |p: [f64; 3]| self.viewport.pixel(&self.camera, p);
        for (&id, path) in &self.trajectories {
            let colour = darker(palette::colour(id as i32), 0.6);
            let seen: Vec<_> = path.iter().filter(|(f, _)| *f <= t).collect();
            for pair in seen.windows(2) {
                image.line(pixel(pair[0].1), pixel(pair[1].1), 2.0, colour);
            }
            if let Some((_, c)) = seen.last().filter(|(f, _)| *f == t) {
                image.disc(pixel(*c), 3.5, colour);
            }
        }
        if let Some(model) = self.models.iter().find(|m| m.index == t) {
            for part in &model.model.parts {
                image.line(
                    pixel(part.stick[0]),
                    pixel(part.stick[1]),
                    3.0,
                    [30, 30, 30],
                );
            }
            for joint in &model.model.joints {
                image.disc(pixel(joint.position), 4.5, [30, 30, 30]);
                image.disc(pixel(joint.position), 3.0, [255, 255, 255]);
            }
        }
        Ok(image)
    }
}

/// Draws the run in `dir` as `options` asks; `on_frame(done, total)` after each frame.
///
/// Refuses, before anything is drawn, a PNG folder that is not empty and a GIF that exists,
/// unless `options.force`.
pub fn render_run(
    dir: &Path,
    options: &Options,
    on_frame: &mut dyn FnMut(usize, usize),
) -> Result<Rendered, Error> {
    if options.png.is_none() && options.gif.is_none() {
        return Err(Error::content(
            dir,
            "nothing to write: give a PNG directory or a GIF file",
        ));
    }
    let scene = Scene::open(dir, options)?;
    if let Some(png) = &options.png {
        protseg_run::target::folder(png, options.force, "--out")?;
    }
    if let Some(gif) = &options.gif {
        protseg_run::target::file(gif, options.force, "--gif")?;
    }
    if let Some(png) = &options.png {
        std::fs::create_dir_all(png).map_err(|e| Error::write(png, e))?;
    }
    let mut animation = match &options.gif {
        Some(path) => Some(
            Animation::new(options.width, options.height, options.fps)
                .map_err(|e| Error::content(path, e.to_string()))?,
        ),
        None => None,
    };
    let mut written = Vec::new();
    for t in 0..scene.len() {
        let image = scene.draw(t)?;
        if let Some(png) = &options.png {
            let path = png.join(format!("{}.png", scene.stem(t)));
            let bytes = image
                .to_png()
                .map_err(|e| Error::content(&path, e.to_string()))?;
            write_atomic(&path, &bytes)?;
            written.push(path);
        }
        if let (Some(a), Some(path)) = (animation.as_mut(), &options.gif) {
            a.push(&image)
                .map_err(|e| Error::content(path, e.to_string()))?;
        }
        on_frame(t + 1, scene.len());
    }
    if let (Some(a), Some(path)) = (animation, &options.gif) {
        let bytes = a
            .finish()
            .map_err(|e| Error::content(path, e.to_string()))?;
        write_atomic(path, &bytes)?;
        written.push(path.clone());
    }
    Ok(Rendered {
        frames: scene.len(),
        up: scene.up(),
        written,
    })
}
