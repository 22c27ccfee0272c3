//! Scores of segmentations on disk and their pictures: what `protseg eval` and `cargo xtask
//! experiments` report.

use plotters::prelude::*;
use protseg_eval::{Apriori, Evaluator, FrameScores, MeanScores};
use protseg_render::Image;
use protseg_voxel::fixture::FixtureDir;
use protseg_voxel::npy;
use std::path::Path;

/// What can go wrong.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A file could not be read or written.
    #[error(transparent)]
    Voxel(#[from] protseg_voxel::Error),
    /// Labels that do not match the ground truth.
    #[error("{0}")]
    Mismatch(String),
    /// The picture could not be drawn.
    #[error("{0}")]
    Plot(String),
}

/// Scores the labels in `pred/labels` (a `protseg segment` output) against the fixture at
/// `truth` (METHOD.md 6), frame by frame.
pub fn score(pred: &Path, truth: &Path) -> Result<(Vec<FrameScores>, MeanScores), Error> {
    let fx = FixtureDir::open(truth)?;
    let m = &fx.manifest;
    let apriori = Apriori::all(&m.links, &m.apriori);
    let mut evaluator = Evaluator::new(apriori);
    for (t, stem) in m.frames.iter().enumerate() {
        let truth_path = fx.truth_path(stem);
        let truth = npy::read_labels(&truth_path)?;
        let path = pred.join("labels").join(format!("{stem}.npy"));
        if !path.exists() {
            return Err(Error::Mismatch(format!(
                "{}: missing (the ground truth has frame {stem})",
                path.display()
            )));
        }
        let labels = npy::read_labels(&path)?;
        if labels.len() != truth.len() {
            return Err(Error::Mismatch(format!(
                "{}: {} labels for the {} voxels of {}",
                path.display(),
                labels.len(),
                truth.len(),
                truth_path.display()
            )));
        }
        evaluator.frame(stem, &labels, &truth, m.visible_protrusions.get(t).copied());
    }
    Ok((evaluator.frames().to_vec(), evaluator.mean()))
}

/// The bundled font (DejaVu Sans, its licence beside it in `assets/`): pictures need no
/// system fonts.
const FONT: &[u8] = include_bytes!("../assets/DejaVuSans.ttf");

/// The panels: a title and the score of a frame.
type Pick = fn(&FrameScores) -> Option<f64>;

const PANELS: [(&str, Pick); 4] = [
    ("consistency", |s| s.consistency),
    ("coarsening", |s| s.coarsening),
    ("segmentation (limbs)", |s| {
        s.segmentation.get("limbs").copied()
    }),
    ("purity (limbs)", |s| s.purity.get("limbs").copied()),
];

fn failure(e: impl std::fmt::Display) -> Error {
    Error::Plot(format!("drawing the plot: {e}"))
}

/// Draws `runs` (a name and the scores of each frame) to a PNG at `path`.
pub fn plot_scores(runs: &[(String, Vec<FrameScores>)], path: &Path) -> Result<(), Error> {
    // Registering twice in one process is harmless; a bad font is a bug of ours.
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| Error::Plot("the bundled font does not load".into()))?;
    let (width, height) = (1200u32, 800u32);
    let mut buffer = vec![0u8; (width * height * 3) as usize];
    let frames = runs.iter().map(|(_, f)| f.len()).max().unwrap_or(1).max(2);
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(failure)?;
        let areas = root.split_evenly((2, 2));
        for (area, (title, pick)) in areas.iter().zip(PANELS) {
            let lowest = runs
                .iter()
                .flat_map(|(_, f)| f.iter().filter_map(pick))
                .fold(1.0f64, f64::min);
            let floor = (lowest - 0.05).clamp(0.0, 0.9);
            let mut chart = ChartBuilder::on(area)
                .caption(title, ("sans-serif", 22))
                .margin(12)
                .x_label_area_size(36)
                .y_label_area_size(48)
                .build_cartesian_2d(0f64..(frames - 1) as f64, floor..1.0)
                .map_err(failure)?;
            chart
                .configure_mesh()
                .x_desc("frame")
                .label_style(("sans-serif", 14))
                .draw()
                .map_err(failure)?;
            for (i, (name, f)) in runs.iter().enumerate() {
                let colour = Palette99::pick(i).to_rgba();
                let points: Vec<(f64, f64)> = f
                    .iter()
                    .enumerate()
                    .filter_map(|(t, s)| pick(s).map(|v| (t as f64, v)))
                    .collect();
                chart
                    .draw_series(LineSeries::new(points, colour.stroke_width(2)))
                    .map_err(failure)?
                    .label(name.as_str())
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                    });
            }
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerLeft)
                .label_font(("sans-serif", 14))
                .background_style(WHITE.mix(0.85))
                .border_style(BLACK)
                .draw()
                .map_err(failure)?;
        }
        root.present().map_err(failure)?;
    }
    let image = Image {
        width,
        height,
        pixels: buffer.chunks(3).map(|c| [c[0], c[1], c[2]]).collect(),
    };
    let png = image.to_png().map_err(failure)?;
    protseg_voxel::write_atomic(path, &png)?;
    Ok(())
}
