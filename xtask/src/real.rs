//! `cargo xtask real`: the real sequences of `../shared/data` at several heights and frame
//! strides, the default beside time-consistent EM and the label transfer alone, scored against
//! their bones (and by vertex correspondence): `docs/real.md`.
//!
//! The sequences are split as the synthetic ones are: [`TUNING`] are those the defaults may be
//! tuned on, [`VALIDATION`] only validate. A change that helps one set and hurts the other is
//! not kept.

use anyhow::{Context, Result, bail};
use protseg::config::{Config, Method};
use protseg::report::{MeshFrameScores, MeshMeanScores, score_meshes};
use protseg::segment::segment;
use protseg_voxel::frame::{Contents, ReadOptions, read_contents};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The real sequences the defaults may be tuned on.
pub const TUNING: [&str; 3] = ["crane", "horse-gallop", "cow"];

/// The real sequences that only validate.
pub const VALIDATION: [&str; 1] = ["horse-collapse"];

/// The methods compared: the default, time-consistent EM, and the transfer alone.
const METHODS: [Method; 3] = [Method::LleTransfer, Method::Em, Method::Transfer];

/// `cargo xtask real`'s options.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Voxels along the body's longest extent (its height for a standing person).
    #[arg(long, value_delimiter = ',', default_value = "64,120")]
    heights: Vec<u32>,
    /// Every N-th frame of the sequence.
    #[arg(long, value_delimiter = ',', default_value = "1,3,5")]
    strides: Vec<usize>,
    /// Only these sequences (default: every tuning and validation sequence).
    #[arg(long, value_delimiter = ',')]
    sequences: Vec<String>,
    /// Where the report goes (default: docs/real.md).
    #[arg(long)]
    out: Option<PathBuf>,
}

/// One run's figures.
struct Row {
    set: &'static str,
    sequence: String,
    height: u32,
    stride: usize,
    method: Method,
    frames: usize,
    voxels: usize,
    mean: MeshMeanScores,
    first: Option<f64>,
    clusters: f64,
    seconds: f64,
}

impl Row {
    /// The consistency the goals are set on: against the bones, or by vertex where there are
    /// none.
    fn consistency(&self) -> Option<f64> {
        match &self.mean.bones {
            Some(b) => b.consistency,
            None => self.mean.vertex_consistency,
        }
    }
}

/// Runs the real sequences and writes the report.
pub fn run(args: &Args) -> Result<()> {
    let root = crate::workspace_root();
    let data = root.join("..").join("shared").join("data");
    if !data.is_dir() {
        bail!("{}: no real data here", data.display());
    }
    let wanted = |name: &str| args.sequences.is_empty() || args.sequences.iter().any(|s| s == name);
    let mut rows = Vec::new();
    let sets = [("tuning", &TUNING[..]), ("validation", &VALIDATION[..])];
    for (set, names) in sets {
        for name in names.iter().filter(|n| wanted(n)) {
            for &height in &args.heights {
                for &stride in &args.strides {
                    rows.extend(runs(set, &data.join(name), height, stride)?);
                }
            }
        }
    }
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("docs").join("real.md"));
    std::fs::write(&out, report(&rows, args))?;
    println!("{}", out.display());
    Ok(())
}

/// Every method on one sequence at one height and stride.
fn runs(set: &'static str, dir: &Path, height: u32, stride: usize) -> Result<Vec<Row>> {
    let name = dir
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_default();
    let meshes = meshes(dir)?;
    let pitch = pitch_for(&meshes[0], height)?;
    let scratch = crate::workspace_root().join("target").join("real");
    let frames = scratch.join("frames").join(format!("{name}-every{stride}"));
    link_frames(&meshes, stride, &frames)?;
    let bones = Some(dir.join("ssd-10-bones.txt")).filter(|b| b.is_file());
    let mut rows = Vec::new();
    for method in METHODS {
        let out = scratch
            .join("runs")
            .join(format!("{name}-h{height}-every{stride}-{}", method.name()));
        if out.exists() {
            std::fs::remove_dir_all(&out)?;
        }
        let config = Config {
            method,
            voxel_size: Some(pitch),
            ..Config::default()
        };
        let clock = Instant::now();
        let outcome = segment(&frames, &out, &config.check()?, false, &mut |_, _, _| {})
            .with_context(|| format!("segmenting {}", frames.display()))?;
        let seconds = clock.elapsed().as_secs_f64() / outcome.frames.len() as f64;
        let (scores, mean) = score_meshes(&out, &frames, bones.as_deref())?;
        println!(
            "{name} h{height} every {stride} {}: {:?} ({seconds:.2} s/frame)",
            method.name(),
            mean.bones.as_ref().and_then(|b| b.consistency)
        );
        rows.push(Row {
            set,
            sequence: name.clone(),
            height,
            stride,
            method,
            frames: outcome.frames.len(),
            voxels: outcome.frames[0].voxels,
            first: first_coarsening(&scores),
            clusters: outcome
                .frames
                .iter()
                .map(|f| f.clusters as f64)
                .sum::<f64>()
                / outcome.frames.len() as f64,
            mean,
            seconds,
        });
    }
    Ok(rows)
}

/// The meshes of a real sequence's folder, in order.
pub fn meshes(dir: &Path) -> Result<Vec<PathBuf>> {
    let mut meshes: Vec<PathBuf> = std::fs::read_dir(dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    meshes.sort();
    if meshes.is_empty() {
        bail!("{}: no meshes", dir.display());
    }
    Ok(meshes)
}

/// A folder `into` (made afresh) of links to every `stride`-th of `meshes`: a sequence of
/// frames `protseg segment` reads.
pub fn link_frames(meshes: &[PathBuf], stride: usize, into: &Path) -> Result<()> {
    if into.exists() {
        std::fs::remove_dir_all(into)?;
    }
    std::fs::create_dir_all(into)?;
    for mesh in meshes.iter().step_by(stride) {
        let file = mesh.file_name().context("a mesh without a name")?;
        std::os::unix::fs::symlink(mesh, into.join(file))?;
    }
    Ok(())
}

/// The first frame's coarsening against the bones.
fn first_coarsening(scores: &[MeshFrameScores]) -> Option<f64> {
    scores.first()?.bones.as_ref()?.coarsening
}

/// The voxel size that gives `height` voxels along the longest extent of the mesh at `path`
/// (the body's height for a standing person, its length for a quadruped): the same rule for
/// any body and any up axis.
pub fn pitch_for(path: &Path, height: u32) -> Result<f64> {
    let Contents::Mesh(mesh, _) = read_contents(path, &ReadOptions::default())? else {
        bail!("{}: not a mesh", path.display());
    };
    Ok(mesh.longest_extent() / f64::from(height))
}

/// Values joined by commas.
fn list(v: &[impl ToString]) -> String {
    v.iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join(",")
}

/// A score to three decimals, or a dash.
fn cell(x: Option<f64>) -> String {
    x.map_or("-".into(), |x| format!("{x:.3}"))
}

/// The report: a row per run, then per set how often the default is ahead.
fn report(rows: &[Row], args: &Args) -> String {
    let mut md = format!(
        "# Real sequences\n\nWritten by `cargo xtask real --heights {} --strides {}` (do not edit \
         by hand). Each real sequence of `../shared/data`, voxelised at the size given (voxels \
         along the body's longest extent), every N-th frame, under the default, time-consistent EM and the transfer \
         alone. Consistency and coarsening against the skinning decomposition's bones (the \
         heaviest bone of each voxel's nearest vertex); crane has no bones and is scored by \
         vertex consistency. Tuning set: {}; validation set: {}.\n\n",
        list(&args.heights),
        list(&args.strides),
        TUNING.join(", "),
        VALIDATION.join(", ")
    );
    md += "| set | sequence | height | every | frames | voxels (frame 0) | method | consistency | lowest frame | coarsening | first frame's coarsening | vertex consistency | lowest | clusters | s/frame |\n";
    md += "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for r in rows {
        let b = r.mean.bones.as_ref();
        let _ = writeln!(
            md,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {:.2} |",
            r.set,
            r.sequence,
            r.height,
            r.stride,
            r.frames,
            r.voxels,
            r.method.name(),
            cell(b.and_then(|b| b.consistency)),
            cell(b.and_then(|b| b.consistency_min)),
            cell(b.and_then(|b| b.coarsening)),
            cell(r.first),
            cell(r.mean.vertex_consistency),
            cell(r.mean.vertex_consistency_min),
            r.clusters,
            r.seconds
        );
    }
    md += "\n";
    for set in ["tuning", "validation"] {
        let ours: Vec<&Row> = rows
            .iter()
            .filter(|r| r.set == set && r.method == Method::LleTransfer)
            .collect();
        if ours.is_empty() {
            continue;
        }
        let other = |r: &Row, m: Method| {
            rows.iter()
                .find(|o| {
                    o.method == m
                        && o.sequence == r.sequence
                        && o.height == r.height
                        && o.stride == r.stride
                })
                .and_then(Row::consistency)
        };
        let ahead_of_em = ours
            .iter()
            .filter(|r| r.consistency() > other(r, Method::Em))
            .count();
        let as_high = ours
            .iter()
            .filter(|r| r.consistency() >= other(r, Method::Transfer))
            .count();
        let at_goal = ours
            .iter()
            .filter(|r| r.consistency().is_some_and(|c| c >= 0.9))
            .count();
        let _ = writeln!(
            md,
            "{set} set: the default ahead of EM on {ahead_of_em} of {n}, at least as high as the \
             transfer alone on {as_high} of {n}, consistency 0.9 or more on {at_goal} of {n}.\n",
            n = ours.len()
        );
    }
    md
}
