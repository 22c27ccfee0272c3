//! `cargo xtask motion`: the motion outputs (`protseg export --poses / --angles / --bvh`) on
//! the committed fixtures, measured against their ground truth: the "Motion capture" section
//! of docs/results.md, which `cargo xtask experiments` writes too. The test suite's floors
//! (`tests/tests/motion.rs`) hold the same figures.

use anyhow::{Context, Result};
use protseg::motion::Motion;
use protseg::motion_scores::{angle_error, joint_drift, truth_motion};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// The options of `cargo xtask motion`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The report whose "Motion capture" section is rewritten.
    #[arg(long, default_value = "docs/results.md")]
    report: PathBuf,
}

/// The fixtures measured: a walk, a jumping-jack (limbs swung far from the body) and a
/// quadruped (another body).
const FIXTURES: [&str; 3] = ["walk", "jumping-jack", "quadruped"];

/// The heading of the section.
pub const HEADING: &str = "## Motion capture\n";

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// Segments each fixture with the defaults, makes its motion and writes the section to `md`.
pub fn section(md: &mut String) -> Result<()> {
    let started = Instant::now();
    let config = protseg::config::Config::default().check()?;
    let mut rows = String::new();
    for name in FIXTURES {
        let root = crate::workspace_root().join("fixtures").join(name);
        let out = crate::workspace_root()
            .join("target")
            .join("motion")
            .join(name);
        let _ = std::fs::remove_dir_all(&out);
        protseg::segment::segment(
            &root.join("frames"),
            &out,
            &config,
            false,
            &mut |_, _, _| {},
        )
        .with_context(|| name.to_string())?;
        let clock = Instant::now();
        let ours = Motion::of(&out, None, &mut |_, _| {})?;
        let seconds = clock.elapsed().as_secs_f64();
        let (truth, truth_labels) = truth_motion(&root)?;
        let first = protseg_voxel::npy::read_labels(
            &out.join("labels").join(format!("{}.npy", ours.stems[0])),
        )?;
        let error = angle_error(&ours, &first, &truth, &truth_labels[0]);
        let run = protseg::export::RunFrames::open(&out, None)?;
        let frames = (0..run.len()).map(|t| {
            let (frame, labels) = run.labelled(t)?;
            Ok((run.stem(t).to_string(), out.clone(), frame.points, labels))
        });
        let drift = joint_drift(&ours, frames)?;
        let worst = drift.iter().copied().fold(0.0, f64::max);
        let residuals: Vec<f64> = ours.poses.iter().flatten().map(|p| p.residual).collect();
        writeln!(
            rows,
            "| {name} | {} | {} of {} | {:.2} | {:.3} | {:.2} | {worst:.2} | {seconds:.2} |",
            ours.stems.len(),
            error.matched,
            error.joints,
            error.degrees,
            mean(&residuals),
            mean(&drift),
        )?;
        eprintln!(
            "motion: {name}: angle error {:.2} degrees, joints {:.2} voxels off",
            error.degrees,
            mean(&drift)
        );
    }
    writeln!(md, "{HEADING}")?;
    writeln!(
        md,
        "Beyond the paper (docs/method.md 10): each part's rigid pose per frame, the skeleton animated in BVH and the angle at each joint (`protseg export RUN --poses --angles --bvh`), on the committed fixtures segmented by the defaults (`cargo xtask motion`). Angle error: the mean absolute difference in degrees between our joint angles and the same angles on the generator's true parts (grouped into limbs, their poses fitted the same way), over every frame of the joints whose two parts name a joint of the truth's skeleton. Pose residual: the mean distance in voxels from a part's first voxels, carried by its pose, to its voxels. Joints: the distance in voxels from the skeleton's forward kinematics (the BVH's joints) to each frame's own stick model (the contact centre of the two parts), mean and worst over every frame. Seconds: the motion of the run made from its frames and labels (poses, skeleton, angles).\n"
    )?;
    writeln!(
        md,
        "| fixture | frames | joints matched | angle error (degrees) | pose residual (voxels) | joints, mean (voxels) | joints, worst (voxels) | seconds |"
    )?;
    writeln!(md, "| --- | --- | --- | --- | --- | --- | --- | --- |")?;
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
    crate::actions::rewrite_section(&report, HEADING, section)?;
    eprintln!("motion: wrote {}", report.display());
    Ok(())
}
