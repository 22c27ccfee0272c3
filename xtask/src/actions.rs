//! `cargo xtask actions`: a labelled dataset of synthetic actions, each segmented by protseg's
//! defaults, and the action classifiers cross-validated on it (docs/actions.md).
//!
//! Nine actions of the human model (its seven fixture motions, a kick and a squat), each by
//! six bodies (limbs 0.85 to 1.15 times as long, 0.9 to 1.25 times as thick), at two speeds
//! (every frame, every second frame), each twice with its own seed (light boundary noise)
//! and heading (any angle about the vertical): 24 sequences per action. The folds leave one
//! body out, so the test bodies, and every test seed, are never seen in training.

use anyhow::{Context, Result};
use protseg::action::classify::{Classifier, Options, nearest_neighbour};
use protseg_body::{Corruption, Spec, Variation, generate};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// The options of `cargo xtask actions`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Where the sequences and their runs go.
    #[arg(long, default_value = "target/actions")]
    out: PathBuf,
    /// Voxels of body height.
    #[arg(long, default_value_t = 48)]
    height: u32,
    /// The report.
    #[arg(long, default_value = "docs/actions.md")]
    report: PathBuf,
}

/// (limbs, girth) of the six bodies.
const BODIES: [(f64, f64); 6] = [
    (0.85, 0.9),
    (0.85, 1.15),
    (1.0, 1.0),
    (1.0, 1.25),
    (1.15, 0.9),
    (1.15, 1.1),
];

struct Sequence {
    action: usize,
    body: usize,
    features: Vec<Vec<f64>>,
    frames: usize,
    segment_seconds: f64,
    feature_seconds: f64,
}

/// Runs the whole experiment and writes the report.
pub fn run(args: &Args) -> Result<()> {
    let root = crate::workspace_root();
    let out = root.join(&args.out);
    let _ = std::fs::remove_dir_all(&out);
    let started = Instant::now();
    // Every motion of the human model is an action.
    let actions: Vec<&str> = protseg_body::human::motions(&protseg_body::human::model())
        .iter()
        .map(|m| m.name)
        .collect();
    let mut data = Vec::new();
    let mut seed = 1000u64;
    for (a, action) in actions.iter().enumerate() {
        for (b, &(limbs, girth)) in BODIES.iter().enumerate() {
            for every in [1usize, 2] {
                for _ in 0..2 {
                    seed += 1;
                    let facing = (seed as f64 * 137.508) % 360.0;
                    let spec = Spec {
                        height: args.height,
                        every,
                        seed,
                        variation: Variation {
                            motion: Some(action.to_string()),
                            limbs,
                            girth,
                            facing,
                        },
                        corruptions: protseg_body::Corruptions {
                            noise: Some(Corruption {
                                strength: 0.1,
                                seed: None,
                            }),
                            ..Default::default()
                        },
                        ..Spec::new("walk")
                    };
                    let name = format!("{action}-b{b}-e{every}-s{seed}");
                    let generated = generate(&spec).with_context(|| name.clone())?;
                    let input = out.join("sequences").join(&name);
                    protseg_voxel::fixture::write_fixture(
                        &input,
                        &generated.manifest,
                        &generated.frames,
                    )?;
                    let run = out.join("runs").join(&name);
                    let clock = Instant::now();
                    let config = protseg::config::Config::default();
                    protseg::segment::segment(
                        &input.join("frames"),
                        &run,
                        &config,
                        false,
                        &mut |_, _, _| {},
                    )?;
                    let segment_seconds = clock.elapsed().as_secs_f64();
                    let clock = Instant::now();
                    let features = protseg::actions::run_features(&run, Some(2))?;
                    let feature_seconds = clock.elapsed().as_secs_f64();
                    data.push(Sequence {
                        action: a,
                        body: b,
                        frames: features.len(),
                        features,
                        segment_seconds,
                        feature_seconds,
                    });
                }
            }
        }
        eprintln!(
            "actions: {action} done ({} sequences, {:.0} s)",
            data.len(),
            started.elapsed().as_secs_f64()
        );
    }
    let names: Vec<String> = actions.iter().map(|s| s.to_string()).collect();
    let options = Options::default();
    let n = actions.len();
    let mut confusion = vec![vec![0usize; n]; n];
    let mut baseline = vec![vec![0usize; n]; n];
    let mut classify_seconds = Vec::new();
    for held in 0..BODIES.len() {
        let (train, test): (Vec<&Sequence>, Vec<&Sequence>) =
            data.iter().partition(|s| s.body != held);
        let x: Vec<Vec<Vec<f64>>> = train.iter().map(|s| s.features.clone()).collect();
        let y: Vec<String> = train.iter().map(|s| names[s.action].clone()).collect();
        let classifier = Classifier::train(&x, &y, &options)?;
        let standard: Vec<Vec<Vec<f64>>> = x.iter().map(|s| classifier.standardised(s)).collect();
        let views: Vec<&[Vec<f64>]> = standard.iter().map(Vec::as_slice).collect();
        for s in test {
            let clock = Instant::now();
            let p = classifier.predict(&s.features)?;
            classify_seconds.push(clock.elapsed().as_secs_f64() + s.feature_seconds);
            let got = names.iter().position(|a| *a == p.action).unwrap_or(0);
            confusion[s.action][got] += 1;
            let nn = nearest_neighbour(&classifier, &views, &y, &s.features)
                .context("no training sequence")?;
            let got = names.iter().position(|a| *a == nn.action).unwrap_or(0);
            baseline[s.action][got] += 1;
        }
    }
    let accuracy = |m: &[Vec<usize>]| {
        let right: usize = (0..n).map(|i| m[i][i]).sum();
        right as f64 / data.len() as f64
    };
    let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
    let segment: Vec<f64> = data.iter().map(|s| s.segment_seconds).collect();
    let frames: Vec<f64> = data.iter().map(|s| s.frames as f64).collect();
    let mut md = String::new();
    writeln!(md, "# Actions recognised from the tracked parts\n")?;
    writeln!(
        md,
        "Written by `cargo xtask actions` (never edited by hand), in {:.0} s on this machine.\n",
        started.elapsed().as_secs_f64()
    )?;
    writeln!(
        md,
        "{} sequences: {n} actions of the human model ({}) by {} bodies (limbs and girth, times the model's: {}), at two speeds (every frame, every second frame), twice each with its own seed (boundary noise 0.1) and heading; {} voxels of height, {:.1} frames on average. Each is segmented by protseg's defaults; its features are the tracked parts' positions relative to the torso by body size, and their velocities (`protseg-action`). Folds leave one body out: no test body, and no test seed, is seen in training.\n",
        data.len(),
        actions.join(", "),
        BODIES.len(),
        BODIES
            .iter()
            .map(|(l, g)| format!("{l}/{g}"))
            .collect::<Vec<_>>()
            .join(", "),
        args.height,
        mean(&frames)
    )?;
    writeln!(md, "| classifier | accuracy on unseen bodies |")?;
    writeln!(md, "| --- | --- |")?;
    writeln!(
        md,
        "| a Gaussian HMM per action ({} states, Baum-Welch) | {:.3} |",
        options.states,
        accuracy(&confusion)
    )?;
    writeln!(
        md,
        "| nearest neighbour by dynamic time warping (baseline) | {:.3} |\n",
        accuracy(&baseline)
    )?;
    writeln!(
        md,
        "Time per sequence: {:.3} s to segment it, {:.5} s to classify it (features and the {n} models' scores), {:.3}% of it.\n",
        mean(&segment),
        mean(&classify_seconds),
        100.0 * mean(&classify_seconds) / mean(&segment)
    )?;
    for (title, m) in [("HMM", &confusion), ("DTW baseline", &baseline)] {
        writeln!(
            md,
            "Confusion matrix, {title} (rows: the true action; columns: the predicted one):\n"
        )?;
        writeln!(md, "| | {} |", actions.join(" | "))?;
        writeln!(md, "| --- |{}", " --- |".repeat(n))?;
        for i in 0..n {
            let row: Vec<String> = m[i].iter().map(|c| c.to_string()).collect();
            writeln!(md, "| {} | {} |", actions[i], row.join(" | "))?;
        }
        writeln!(md)?;
    }
    let report = root.join(&args.report);
    std::fs::write(&report, md)?;
    println!(
        "HMM {:.3}, DTW {:.3} on unseen bodies -> {}",
        accuracy(&confusion),
        accuracy(&baseline),
        report.display()
    );
    Ok(())
}
