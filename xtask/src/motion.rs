//! `cargo xtask motion`: the motion outputs (`protseg export --poses / --angles / --bvh`)
//! measured: the "Motion capture" section of docs/results.md, which `cargo xtask experiments`
//! writes too. The committed fixtures tune, the synthetic validation set and the real sequences
//! of `../shared/data` (when there) validate. The test suite's floors (`tests/tests/motion.rs`)
//! hold the fixtures' figures.

use anyhow::{Context, Result};
use protseg::config::Config;
use protseg::motion::Motion;
use protseg::motion_scores::{
    angle_error, contact_wander, joint_drift, true_joint_error, truth_motion,
};
use protseg_voxel::fixture::write_fixture;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The options of `cargo xtask motion`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The report whose "Motion capture" section is rewritten.
    #[arg(long, default_value = "docs/results.md")]
    report: PathBuf,
    /// Only the committed fixtures (the test suite's), not the validation set or the real
    /// sequences.
    #[arg(long)]
    fixtures_only: bool,
    /// Reads the runs an earlier call left in target/motion rather than segmenting again.
    #[arg(long)]
    reuse: bool,
}

/// The fixtures measured: a walk, a jumping-jack (limbs swung far from the body) and a
/// quadruped (another body).
const FIXTURES: [&str; 3] = ["walk", "jumping-jack", "quadruped"];

/// The voxels along a real body's longest extent.
const REAL_HEIGHT: u32 = 64;

/// The heading of the section.
pub const HEADING: &str = "## Motion capture\n";

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

fn worst(v: &[f64]) -> f64 {
    v.iter().copied().fold(0.0, f64::max)
}

/// Mean and worst, or dashes for none.
fn pair(v: &[f64]) -> String {
    if v.is_empty() {
        "- | -".into()
    } else {
        format!("{:.2} | {:.2}", mean(v), worst(v))
    }
}

fn scratch(name: &str) -> PathBuf {
    crate::workspace_root()
        .join("target")
        .join("motion")
        .join(name)
}

/// What [`section`] measures.
#[derive(Debug, Clone, Copy)]
pub struct Scope {
    /// Only the committed fixtures.
    pub fixtures_only: bool,
    /// Reads earlier runs rather than segmenting again.
    pub reuse: bool,
}

/// Segments `frames` into `out` with the defaults (at `pitch` when given; unless `reuse` and
/// a run is there) and makes its motion.
fn segmented(frames: &Path, out: &Path, pitch: Option<f64>, reuse: bool) -> Result<(Motion, f64)> {
    if !(reuse && out.join("labels").is_dir()) {
        let _ = std::fs::remove_dir_all(out);
        let config = Config {
            voxel_size: pitch,
            ..Config::default()
        };
        let plan = config.check()?;
        protseg::segment::segment(frames, out, &plan, false, &mut |_, _, _| {})
            .with_context(|| frames.display().to_string())?;
    }
    let clock = Instant::now();
    let motion = Motion::of(out, None, &mut |_, _| {})?;
    Ok((motion, clock.elapsed().as_secs_f64()))
}

/// One row of the section: a sequence's motion, and where its fixture's truth is (synthetic).
fn row(
    set: &str,
    name: &str,
    ours: &Motion,
    seconds: f64,
    fixture: Option<&Path>,
) -> Result<String> {
    let first_frame = ours.clone().first_frame_joints();
    let (mut angle, mut truth, mut truth0) = ("-".to_string(), Vec::new(), Vec::new());
    if let Some(root) = fixture {
        let stem = format!("{}.npy", ours.stems[0]);
        let labels = protseg_voxel::npy::read_labels(&motion_dir(name).join("labels").join(stem))?;
        // A body with no `limbs` grouping has no true joint angles.
        if let Ok((reference, truth_labels)) = truth_motion(root) {
            let e = angle_error(ours, &labels, &reference, &truth_labels[0]);
            angle = format!("{} of {}: {:.2}", e.matched, e.joints, e.degrees);
        }
        truth = true_joint_error(ours, &labels, root)?;
        truth0 = true_joint_error(&first_frame, &labels, root)?;
    }
    let residuals: Vec<f64> = ours.poses.iter().flatten().map(|p| p.residual).collect();
    let (drift, drift0) = (joint_drift(ours), joint_drift(&first_frame));
    let wander = contact_wander(ours);
    eprintln!(
        "motion: {set} {name}: joints vs each frame's stick model {} (the first frame's joints {}), contacts wander {}, vs the true joints {} (the first frame's joints {})",
        pair(&drift),
        pair(&drift0),
        pair(&wander),
        pair(&truth),
        pair(&truth0)
    );
    Ok(format!(
        "| {set} | {name} | {} | {angle} | {:.3} | {} | {} | {} | {seconds:.2} |\n",
        ours.stems.len(),
        mean(&residuals),
        pair(&drift),
        pair(&wander),
        pair(&truth),
    ))
}

fn motion_dir(name: &str) -> PathBuf {
    scratch(name).join("run")
}

/// Measures the sequences of `scope` and writes the section to `md`.
pub fn section(md: &mut String, scope: Scope) -> Result<()> {
    let started = Instant::now();
    let mut rows = String::new();
    for name in FIXTURES {
        let root = crate::workspace_root().join("fixtures").join(name);
        let (ours, seconds) =
            segmented(&root.join("frames"), &motion_dir(name), None, scope.reuse)?;
        rows += &row("tuning", name, &ours, seconds, Some(&root))?;
    }
    if !scope.fixtures_only {
        for (name, spec) in protseg_body::validation_set() {
            let root = scratch(&name).join("fixture");
            if !(scope.reuse && root.is_dir()) {
                let seq = protseg_body::generate(&spec)?;
                let _ = std::fs::remove_dir_all(&root);
                write_fixture(&root, &seq.manifest, &seq.frames)?;
            }
            let (ours, seconds) =
                segmented(&root.join("frames"), &motion_dir(&name), None, scope.reuse)?;
            rows += &row("validation", &name, &ours, seconds, Some(&root))?;
        }
        let data = crate::workspace_root().join("../shared/data");
        let real = [
            ("tuning", &crate::real::TUNING[..]),
            ("validation", &crate::real::VALIDATION[..]),
        ];
        for (set, names) in real.into_iter().filter(|_| data.is_dir()) {
            for name in names {
                let meshes = crate::real::meshes(&data.join(name))?;
                let pitch = crate::real::pitch_for(&meshes[0], REAL_HEIGHT)?;
                let frames = scratch(name).join("frames");
                if !(scope.reuse && frames.is_dir()) {
                    crate::real::link_frames(&meshes, 1, &frames)?;
                }
                let (ours, seconds) =
                    segmented(&frames, &motion_dir(name), Some(pitch), scope.reuse)?;
                rows += &row(&format!("{set}, real"), name, &ours, seconds, None)?;
            }
        }
    }
    writeln!(md, "{HEADING}")?;
    writeln!(
        md,
        "Beyond the paper (docs/method.md 10): each part's rigid pose per frame, the skeleton animated in BVH and the angle at each joint (`protseg export RUN --poses --angles --bvh`), on sequences segmented by the defaults (`cargo xtask motion`): the committed fixtures tune; the synthetic validation set and the real sequences of `../shared/data` (at {REAL_HEIGHT} voxels along the body's longest extent, every frame) validate.\n\n\
         - Angle error: joints matched (our joints whose two parts name a joint of the truth's skeleton) and the mean absolute difference in degrees between our joint angles and the same angles on the generator's true parts (grouped into limbs, their poses fitted the same way), over every frame.\n\
         - Pose residual: the mean distance in voxels from a part's first voxels, carried by its pose, to its voxels.\n\
         - Joints: the distance in voxels from the skeleton's forward kinematics (the BVH's joints, fitted to every frame's contacts) to each frame's own stick model (the contact centre of the two parts), and to the generator's true joint (at the base of the limb the part overlaps most), mean and worst over every joint of every frame.\n\
         - Contact wander: how far each frame's contact, carried back by its parent part's pose, lies from where it sits on average in that part, mean and worst: a skeleton whose bones are rigid follows the contacts no closer than this.\n\
         - Seconds: the motion of the run made from its frames and labels (poses, stick models, skeleton, angles).\n"
    )?;
    writeln!(
        md,
        "| set | sequence | frames | angle error (degrees) | pose residual (voxels) | joints vs stick model, mean | worst | contact wander, mean | worst | joints vs true joints, mean | worst | seconds |"
    )?;
    writeln!(md, "| {} |", ["---"; 12].join(" | "))?;
    writeln!(md, "{rows}")?;
    writeln!(
        md,
        "This section took {:.0} s.\n",
        started.elapsed().as_secs_f64()
    )?;
    Ok(())
}

/// Runs the measurement and puts its section into the report, in place of the previous one.
pub fn run(args: &Args) -> Result<()> {
    let report = crate::workspace_root().join(&args.report);
    crate::actions::rewrite_section(&report, HEADING, |md| {
        let scope = Scope {
            fixtures_only: args.fixtures_only,
            reuse: args.reuse,
        };
        section(md, scope)
    })?;
    eprintln!("motion: wrote {}", report.display());
    Ok(())
}
