//! Scores of segmentations on disk and their pictures: what `protseg eval` and `cargo xtask
//! experiments` report.

use plotters::prelude::*;
use plotters::style::text_anchor;
use protseg_eval::{Apriori, Evaluator, FrameScores, MeanScores, vertex_consistency};
use protseg_render::Image;
use protseg_voxel::fixture::FixtureDir;
use protseg_voxel::frame::ReadOptions;
use protseg_voxel::mesh::Fill;
use protseg_voxel::npy;
use protseg_voxel::sequence::Sequence;
use protseg_voxel::ssd::read_bone_labels;
use serde::Serialize;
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
/// `truth` (docs/method.md 6), frame by frame.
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
        evaluator
            .frame(stem, &labels, &truth, m.visible_protrusions.get(t).copied())
            .map_err(|e| Error::Mismatch(format!("{}: {e}", path.display())))?;
    }
    Ok((evaluator.frames().to_vec(), evaluator.mean()))
}

/// One frame's scores against a mesh sequence with vertex correspondence.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshFrameScores {
    /// File stem.
    pub frame: String,
    /// The fraction of mesh vertices whose label (that of the voxel nearest to the vertex) is
    /// their label of frame 0.
    pub vertex_consistency: Option<f64>,
    /// With bone labels: the scores of docs/method.md 6, each voxel's truth the bone of its nearest
    /// vertex.
    pub bones: Option<FrameScores>,
}

/// The means of [`MeshFrameScores`].
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MeshMeanScores {
    /// Mean over the frames after the first.
    pub vertex_consistency: Option<f64>,
    /// Its lowest frame.
    pub vertex_consistency_min: Option<f64>,
    /// With bone labels: the means of the scores.
    pub bones: Option<MeanScores>,
}

/// Each voxel's bone: that of largest weight at its nearest vertex of `mesh` (the frame at
/// `path`).
fn voxel_bones(
    b: &protseg_voxel::ssd::BoneLabels,
    mesh: &protseg_voxel::frame::MeshFrame,
    points: &[[f64; 3]],
    path: &Path,
) -> Result<Vec<i32>, Error> {
    if b.labels.len() != mesh.mesh.vertices.len() {
        return Err(Error::Mismatch(format!(
            "bone weights for {} vertices, {} has {}",
            b.labels.len(),
            path.display(),
            mesh.mesh.vertices.len()
        )));
    }
    let nearest = protseg_graph::knn_between(&mesh.mesh.vertices, points, 1)
        .map_err(|e| Error::Mismatch(e.to_string()))?;
    Ok((0..points.len())
        .map(|i| b.labels[nearest.of(i)[0] as usize])
        .collect())
}

/// Scores the labels in `pred/labels` against the mesh sequence `truth` (the meshes the run
/// voxelised, vertex `i` the same point of the body in every frame), and with `bones` (an
/// SSD weights file) against the bone of largest weight of each voxel's nearest vertex.
pub fn score_meshes(
    pred: &Path,
    truth: &Path,
    bones: Option<&Path>,
) -> Result<(Vec<MeshFrameScores>, MeshMeanScores), Error> {
    let run = protseg_run::run_dir::Summary::read(pred)?;
    let voxel_size = run.parameters.config.voxel_size.ok_or_else(|| {
        Error::Mismatch(format!(
            "{}: the run has no --voxel-size, so it was not made from meshes",
            pred.display()
        ))
    })?;
    let sequence = Sequence::open(truth)?;
    if sequence.stems != run.stems() {
        return Err(Error::Mismatch(format!(
            "{}: {} frames, the run in {} has {}",
            truth.display(),
            sequence.len(),
            pred.display(),
            run.frames.len()
        )));
    }
    let bone_labels = bones.map(read_bone_labels).transpose()?;
    let mut evaluator = bone_labels.as_ref().map(|b| {
        let links: Vec<String> = (0..b.bones).map(|i| format!("bone {i}")).collect();
        let map: Vec<(&str, &str)> = links.iter().map(|l| (l.as_str(), l.as_str())).collect();
        Evaluator::new(vec![Apriori::new("bones", &links, &map)])
    });
    let options = ReadOptions {
        voxel_size: Some(voxel_size),
        fill: Fill::Solid,
    };
    let mut first: Option<Vec<i32>> = None;
    let mut frames = Vec::new();
    for (t, stem) in sequence.stems.iter().enumerate() {
        let frame = sequence.read(t, &options)?;
        let Some(mesh) = &frame.mesh else {
            return Err(Error::Mismatch(format!(
                "{}: not a mesh, so there is no vertex correspondence",
                sequence.paths[t].display()
            )));
        };
        let path = pred.join("labels").join(format!("{stem}.npy"));
        let labels = npy::read_labels(&path)?;
        if labels.len() != frame.points.len() {
            return Err(Error::Mismatch(format!(
                "{}: {} labels for the {} voxels of {} at voxel size {voxel_size}",
                path.display(),
                labels.len(),
                frame.points.len(),
                sequence.paths[t].display()
            )));
        }
        let vertex_labels: Vec<i32> = mesh
            .voxels
            .vertex_cell
            .iter()
            .map(|&c| labels[c as usize])
            .collect();
        let reference = first.get_or_insert_with(|| vertex_labels.clone());
        if reference.len() != vertex_labels.len() {
            return Err(Error::Mismatch(format!(
                "{}: {} vertices, frame 0 has {}: no vertex correspondence",
                sequence.paths[t].display(),
                vertex_labels.len(),
                reference.len()
            )));
        }
        let vertex_consistency = vertex_consistency(reference, &vertex_labels)
            .map_err(|e| Error::Mismatch(format!("{}: {e}", path.display())))?;
        let mut scores = None;
        if let (Some(e), Some(b)) = (evaluator.as_mut(), &bone_labels) {
            let truth = voxel_bones(b, mesh, &frame.points, &sequence.paths[t])?;
            e.frame(stem, &labels, &truth, None)
                .map_err(|e| Error::Mismatch(format!("{}: {e}", path.display())))?;
            scores = e.frames().last().cloned();
        }
        frames.push(MeshFrameScores {
            frame: stem.clone(),
            vertex_consistency,
            bones: scores,
        });
    }
    let later: Vec<f64> = frames
        .iter()
        .skip(1)
        .filter_map(|f| f.vertex_consistency)
        .collect();
    let mean = MeshMeanScores {
        vertex_consistency: (!later.is_empty())
            .then(|| later.iter().sum::<f64>() / later.len() as f64),
        vertex_consistency_min: later.iter().copied().reduce(f64::min),
        bones: evaluator.map(|e| e.mean()),
    };
    Ok((frames, mean))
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

/// A named line: one value per frame, `None` where it is undefined.
type Series = (String, Vec<Option<f64>>);

/// A tick of the frame axis: frames are whole numbers, so a tick between two frames is left
/// unlabelled and the others read `5`, not `5.0`.
fn frame_tick(x: &f64) -> String {
    if x.fract() == 0.0 {
        format!("{x:.0}")
    } else {
        String::new()
    }
}

/// Draws `series` as lines over frames into `area`, titled `title`, the value axis from a
/// little below the lowest value to 1.
fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    series: &[Series],
) -> Result<(), Error> {
    let lowest = series
        .iter()
        .flat_map(|(_, v)| v.iter().flatten())
        .fold(1.0f64, |a, &b| a.min(b));
    panel_in(
        area,
        title,
        series,
        (lowest - 0.05).clamp(0.0, 0.9)..1.0,
        "",
    )
}

/// [`panel`] with the value axis over `values`, labelled `unit`.
fn panel_in<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    title: &str,
    series: &[Series],
    values: std::ops::Range<f64>,
    unit: &str,
) -> Result<(), Error> {
    let frames = series
        .iter()
        .map(|(_, v)| v.len())
        .max()
        .unwrap_or(1)
        .max(2);
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(36)
        .y_label_area_size(48)
        .build_cartesian_2d(0f64..(frames - 1) as f64, values)
        .map_err(failure)?;
    chart
        .configure_mesh()
        .x_desc("frame")
        .y_desc(unit)
        .x_labels(frames.min(11))
        .x_label_formatter(&frame_tick)
        .label_style(("sans-serif", 14))
        .draw()
        .map_err(failure)?;
    for (i, (name, values)) in series.iter().enumerate() {
        let colour = Palette99::pick(i).to_rgba();
        let points: Vec<(f64, f64)> = values
            .iter()
            .enumerate()
            .filter_map(|(t, v)| v.map(|v| (t as f64, v)))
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
    Ok(())
}

/// A `width` x `height` picture drawn by `draw`, written as PNG to `path`.
fn picture(
    width: u32,
    height: u32,
    path: &Path,
    draw: impl FnOnce(&DrawingArea<BitMapBackend, plotters::coord::Shift>) -> Result<(), Error>,
) -> Result<(), Error> {
    // Registering twice in one process is harmless; a bad font is a bug of ours.
    plotters::style::register_font("sans-serif", FontStyle::Normal, FONT)
        .map_err(|_| Error::Plot("the bundled font does not load".into()))?;
    let mut buffer = vec![0u8; (width * height * 3) as usize];
    {
        let root = BitMapBackend::with_buffer(&mut buffer, (width, height)).into_drawing_area();
        root.fill(&WHITE).map_err(failure)?;
        draw(&root)?;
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

/// Draws `runs` (a name and the scores of each frame) to a PNG at `path`: four panels.
pub fn plot_scores(runs: &[(String, Vec<FrameScores>)], path: &Path) -> Result<(), Error> {
    picture(1200, 800, path, |root| {
        for (area, (title, pick)) in root.split_evenly((2, 2)).iter().zip(PANELS) {
            let series: Vec<Series> = runs
                .iter()
                .map(|(name, f)| (name.clone(), f.iter().map(pick).collect()))
                .collect();
            panel(area, title, &series)?;
        }
        Ok(())
    })
}

/// Draws one score over frames (`series`: a name and one value per frame, `None` where it is
/// undefined) to a PNG at `path`, titled `title`.
pub fn plot_series(title: &str, series: &[Series], path: &Path) -> Result<(), Error> {
    picture(900, 500, path, |root| panel(root, title, series))
}

/// Draws the angle at each joint over the frames (`series`: a joint's name and its angle in
/// degrees per frame, `None` before the skeleton's first frame) to a PNG at `path`.
pub fn plot_angles(series: &[Series], path: &Path) -> Result<(), Error> {
    let (lo, hi) = series
        .iter()
        .flat_map(|(_, v)| v.iter().flatten())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| {
            (a.min(v), b.max(v))
        });
    let values = if lo <= hi {
        (lo - 5.0).max(0.0)..(hi + 5.0).min(180.0)
    } else {
        0.0..180.0
    };
    picture(900, 500, path, |root| {
        panel_in(root, "angle at each joint", series, values, "degrees")
    })
}

/// Draws confusion matrices (`panels`: a title and counts, rows the true class and columns the
/// predicted one, both in the order of `classes`) side by side, two to a row, to a PNG at
/// `path`. A cell's shade is its share of its row; its count is written in it.
pub fn plot_confusion(
    panels: &[(String, &Vec<Vec<usize>>)],
    classes: &[String],
    path: &Path,
) -> Result<(), Error> {
    let n = classes.len();
    if n == 0
        || panels
            .iter()
            .any(|(_, m)| m.len() != n || m.iter().any(|r| r.len() != n))
    {
        return Err(Error::Mismatch(format!(
            "confusion matrices must be {n} by {n}, one row and column per class"
        )));
    }
    let (cell, label, title) = (40i32, 110i32, 40i32);
    let side = label + cell * n as i32 + 20;
    let rows = panels.len().div_ceil(2).max(1);
    let width = side as u32 * panels.len().clamp(1, 2) as u32;
    let height = (title + side) as u32 * rows as u32;
    picture(width, height, path, |root| {
        let areas = root.split_evenly((rows, panels.len().clamp(1, 2)));
        for (area, (name, m)) in areas.iter().zip(panels) {
            area.draw(&Text::new(
                name.as_str(),
                (label, 10),
                ("sans-serif", 20).into_font(),
            ))
            .map_err(failure)?;
            let top = title + label;
            for (i, row) in m.iter().enumerate() {
                let total = row.iter().sum::<usize>().max(1) as f64;
                for (j, &count) in row.iter().enumerate() {
                    let share = count as f64 / total;
                    let shade = |full: u8| (255.0 - share * (255.0 - full as f64)).round() as u8;
                    let (x, y) = (label + cell * j as i32, top + cell * i as i32);
                    area.draw(&Rectangle::new(
                        [(x, y), (x + cell, y + cell)],
                        RGBColor(shade(33), shade(102), shade(172)).filled(),
                    ))
                    .map_err(failure)?;
                    area.draw(&Rectangle::new(
                        [(x, y), (x + cell, y + cell)],
                        RGBColor(200, 200, 200),
                    ))
                    .map_err(failure)?;
                    if count > 0 {
                        let ink = if share > 0.5 { WHITE } else { BLACK };
                        let style =
                            ("sans-serif", 16)
                                .into_font()
                                .color(&ink)
                                .pos(text_anchor::Pos::new(
                                    text_anchor::HPos::Center,
                                    text_anchor::VPos::Center,
                                ));
                        area.draw(&Text::new(
                            count.to_string(),
                            (x + cell / 2, y + cell / 2),
                            style,
                        ))
                        .map_err(failure)?;
                    }
                }
            }
            let font = ("sans-serif", 14).into_font();
            for (k, class) in classes.iter().enumerate() {
                let middle = cell * k as i32 + cell / 2;
                let right = font.color(&BLACK).pos(text_anchor::Pos::new(
                    text_anchor::HPos::Right,
                    text_anchor::VPos::Center,
                ));
                area.draw(&Text::new(class.as_str(), (label - 6, top + middle), right))
                    .map_err(failure)?;
                // Column names run upwards above their columns.
                let up = font.transform(FontTransform::Rotate270).color(&BLACK).pos(
                    text_anchor::Pos::new(text_anchor::HPos::Left, text_anchor::VPos::Center),
                );
                area.draw(&Text::new(class.as_str(), (label + middle, top - 6), up))
                    .map_err(failure)?;
            }
        }
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    #[test]
    fn frame_ticks_are_whole_numbers() {
        let ticks: Vec<String> = [0.0, 2.0, 2.5, 10.0]
            .iter()
            .map(super::frame_tick)
            .collect();
        assert_eq!(ticks, ["0", "2", "", "10"]);
    }
}
