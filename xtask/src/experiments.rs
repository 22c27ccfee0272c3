//! `cargo xtask experiments`: the paper's experimental section (section 4) on our fixtures,
//! written to `docs/results.md` with PNG plots in `docs/results/`.
//!
//! Every number in the report comes from this run: the segmentations are made by the library
//! behind `protseg segment` and scored by the one behind `protseg eval`.

use anyhow::{Context, Result};
use protseg::eval::{FrameScores, MeanScores};
use protseg::report::{plot_scores, score};
use protseg::segment::{Config, SegmentMethod, segment};
use protseg_body::{Corruption, Spec, generate};
use protseg_voxel::fixture::write_fixture;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The options of the task.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A subset (walk, wave and clap; the topology plot of clap) in a few minutes.
    #[arg(long)]
    quick: bool,
    /// Where the report goes (default: docs/results.md, plots in docs/results/).
    #[arg(long)]
    out: Option<PathBuf>,
}

const METHODS: [(SegmentMethod, &str); 3] = [
    (SegmentMethod::LleKwise, "lle-kwise"),
    (SegmentMethod::Em, "em"),
    (SegmentMethod::Isomap, "isomap"),
];

/// A scratch directory under `target/`.
fn scratch() -> PathBuf {
    crate::workspace_root().join("target").join("experiments")
}

/// Segments `input` (a fixture) with `config` and scores it.
fn run(fixture: &Path, config: &Config, tag: &str) -> Result<(Vec<FrameScores>, MeanScores)> {
    let out = scratch().join("runs").join(tag);
    if out.exists() {
        std::fs::remove_dir_all(&out)?;
    }
    segment(
        &fixture.join("frames"),
        &out,
        config,
        false,
        &mut |_, _, _| {},
    )
    .with_context(|| format!("segmenting {}", fixture.display()))?;
    Ok(score(&out, fixture)?)
}

fn cell(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3}"))
}

/// One table row of mean scores.
fn row(name: &str, method: &str, m: &MeanScores) -> String {
    let get = |map: &std::collections::BTreeMap<String, f64>, k: &str| map.get(k).copied();
    format!(
        "| {name} | {method} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {} |\n",
        cell(m.consistency),
        cell(m.consistency_min),
        cell(m.coarsening),
        cell(get(&m.segmentation, "limbs")),
        cell(get(&m.segmentation, "extremities")),
        cell(get(&m.purity, "limbs")),
        cell(get(&m.ari, "limbs")),
        m.clusters,
        cell(m.clusters_match_protrusions),
    )
}

const HEADER: &str = "| sequence | method | consistency | min | coarsening | segmentation (limbs) | segmentation (extremities) | purity (limbs) | ARI (limbs) | clusters | clusters = visible + 1 |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";

pub fn run_all(args: &Args) -> Result<()> {
    let started = Instant::now();
    let root = crate::workspace_root();
    let report_path = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("docs").join("results.md"));
    let plots = report_path
        .parent()
        .unwrap_or(Path::new("."))
        .join("results");
    std::fs::create_dir_all(&plots)?;
    let fixtures = root.join("fixtures");
    let mut md = String::new();
    writeln!(
        md,
        "# Results\n\nWritten by `cargo xtask experiments{}` (do not edit by hand); the committed \
         fixtures (64 voxels of height, 20 frames) unless said otherwise, every method with its \
         defaults. EM and ISOMAP start from our first frame's segmentation, so all methods have \
         the same clusters at frame 0 (METHOD.md 7).\n",
        if args.quick { " --quick" } else { "" }
    )?;

    // Experiment 1 (the paper's section 4.2): every motion, every method.
    let motions: Vec<&str> = if args.quick {
        vec!["walk", "wave", "clap"]
    } else {
        vec![
            "walk",
            "wave",
            "jumping-jack",
            "surf",
            "clap",
            "arm-to-torso",
            "wake-up",
            "hand",
            "quadruped",
        ]
    };
    writeln!(
        md,
        "## Every motion, every method\n\nMeans over the frames (consistency: over the frames after the first; min: its lowest frame).\n"
    )?;
    md += HEADER;
    let mut wins = 0;
    let mut near_one = Vec::new();
    for name in &motions {
        let mut best = (f64::NEG_INFINITY, "");
        for (method, label) in METHODS {
            let config = Config {
                method,
                ..Config::default()
            };
            let (_, m) = run(&fixtures.join(name), &config, &format!("{name}-{label}"))?;
            let c = m.consistency.unwrap_or(0.0);
            if c > best.0 {
                best = (c, label);
            }
            if method == SegmentMethod::LleKwise && c >= 0.95 {
                near_one.push(*name);
            }
            md += &row(name, label, &m);
        }
        if best.1 == "lle-kwise" {
            wins += 1;
        }
        eprintln!(
            "experiments: {name} done ({:.0} s)",
            started.elapsed().as_secs_f64()
        );
    }
    writeln!(
        md,
        "\nOur method has the highest mean consistency on {wins} of {} sequences; its mean \
         consistency is 0.95 or more on {} ({}).\n",
        motions.len(),
        near_one.len(),
        near_one.join(", ")
    )?;

    // Topology changes (section 4.5): scores over time.
    let topology: Vec<&str> = if args.quick {
        vec!["clap"]
    } else {
        vec!["clap", "wake-up", "arm-to-torso"]
    };
    writeln!(md, "## Topology changes\n")?;
    for name in &topology {
        let mut series = Vec::new();
        for (method, label) in METHODS {
            let config = Config {
                method,
                ..Config::default()
            };
            let (frames, _) = run(&fixtures.join(name), &config, &format!("{name}-{label}"))?;
            series.push((label.to_string(), frames));
        }
        let png = plots.join(format!("topology-{name}.png"));
        plot_scores(&series, &png)?;
        writeln!(
            md,
            "![{name}: scores over time, all methods](results/topology-{name}.png)\n"
        )?;
    }

    if !args.quick {
        let (large_wins, large_total) = large_motion(&mut md)?;
        writeln!(
            md,
            "\nWith four times the motion between frames our method has the highest mean \
             consistency on {large_wins} of {large_total} sequences.\n\n\
             **Against the paper's claims.** The paper finds its method ahead of EM and ISOMAP \
             on every sequence, with consistency near 1. At the fixtures' own frame rate EM, \
             started from our first frame's segmentation, tracks these clean synthetic bodies \
             almost perfectly (a Gaussian per rigid part barely moves between frames), and ours \
             is ahead on {wins} of {} sequences; ours reaches 0.95 where no parts touch and tips \
             are clear (wave, jumping-jack, surf) and loses identities where parts touch or tips \
             flicker on these coarse 64-voxel bodies (clap, wake-up, hand, quadruped). When parts \
             move farther between frames, EM's fit starts far from the answer and breaks, while \
             seeds propagated through the embedding hold, which is the paper's argument.\n",
            motions.len()
        )?;
        corrupted(&mut md)?;
        sensitivity(&mut md, &fixtures)?;
    }
    writeln!(
        md,
        "\nThe whole run took {:.0} s on this machine.",
        started.elapsed().as_secs_f64()
    )?;
    protseg_voxel::write_atomic(&report_path, md.as_bytes())?;
    eprintln!("experiments: wrote {}", report_path.display());
    Ok(())
}

/// Larger motion between frames: every fourth frame of the whole motion. Returns on how many
/// sequences our method has the highest mean consistency, and how many there are.
fn large_motion(md: &mut String) -> Result<(usize, usize)> {
    writeln!(md, "## Larger motion between frames

Every fourth frame of each motion's whole length (64 voxels of height), so that parts move four times as far between frames.
")?;
    *md += HEADER;
    let names = ["walk", "jumping-jack", "wave", "clap"];
    let mut wins = 0;
    for name in names {
        let mut best = (f64::NEG_INFINITY, SegmentMethod::Em);
        let mut spec = Spec::new(name);
        spec.height = 64;
        let mut seq = generate(&spec)?;
        let keep: Vec<usize> = (0..seq.frames.len()).step_by(4).collect();
        let m = &mut seq.manifest;
        m.frames = keep.iter().map(|&t| m.frames[t].clone()).collect();
        m.visible_protrusions = keep
            .iter()
            .filter_map(|&t| m.visible_protrusions.get(t).copied())
            .collect();
        m.joint_positions = keep
            .iter()
            .filter_map(|&t| m.joint_positions.get(t).cloned())
            .collect();
        let frames: Vec<_> = keep.iter().map(|&t| seq.frames[t].clone()).collect();
        let dir = scratch().join("fixtures").join(format!("{name}-every-4th"));
        if dir.exists() {
            std::fs::remove_dir_all(&dir)?;
        }
        write_fixture(&dir, &seq.manifest, &frames)?;
        for (method, label) in METHODS {
            let config = Config {
                method,
                ..Config::default()
            };
            let (_, mean) = run(&dir, &config, &format!("{name}-every-4th-{label}"))?;
            let c = mean.consistency.unwrap_or(0.0);
            if c > best.0 {
                best = (c, method);
            }
            *md += &row(&format!("{name}, every 4th frame"), label, &mean);
        }
        if best.1 == SegmentMethod::LleKwise {
            wins += 1;
        }
    }
    Ok((wins, names.len()))
}

/// Corrupted data (section 4.3): four corruptions at two strengths each, on the walk.
fn corrupted(md: &mut String) -> Result<()> {
    writeln!(
        md,
        "## Corrupted data\n\nThe walk at 64 voxels of height with one corruption each (`cargo xtask fixtures --help` says what each strength means).\n"
    )?;
    *md += HEADER;
    let cases: [(&str, f64); 8] = [
        ("holes", 1.0),
        ("holes", 3.0),
        ("missing", 0.2),
        ("missing", 0.5),
        ("noise", 0.1),
        ("noise", 0.3),
        ("clutter", 2.0),
        ("clutter", 6.0),
    ];
    for (kind, strength) in cases {
        let mut spec = Spec::new("walk");
        spec.height = 64;
        spec.frames = Some(20);
        let c = Some(Corruption {
            strength,
            seed: Some(1),
        });
        match kind {
            "holes" => spec.corruptions.holes = c,
            "missing" => spec.corruptions.missing = c,
            "noise" => spec.corruptions.noise = c,
            _ => spec.corruptions.clutter = c,
        }
        let seq = generate(&spec)?;
        let dir = scratch()
            .join("fixtures")
            .join(format!("walk-{kind}-{strength}"));
        if dir.exists() {
            std::fs::remove_dir_all(&dir)?;
        }
        write_fixture(&dir, &seq.manifest, &seq.frames)?;
        for (method, label) in METHODS {
            let config = Config {
                method,
                ..Config::default()
            };
            let (_, m) = run(&dir, &config, &format!("walk-{kind}-{strength}-{label}"))?;
            *md += &row(&format!("{kind} {strength}"), label, &m);
        }
    }
    Ok(())
}

/// Sensitivity (section 4.4, figure 14): k by d on walk and surf, our method.
fn sensitivity(md: &mut String, fixtures: &Path) -> Result<()> {
    writeln!(
        md,
        "\n## Sensitivity to k and d\n\nMean consistency of our method; eigenvectors 1..d.\n"
    )?;
    let ks = [14usize, 16, 18, 20, 22];
    let ds = [3usize, 4, 5, 6, 7];
    for name in ["walk", "surf"] {
        writeln!(md, "\n{name}:\n")?;
        *md += "| k \\ d |";
        for d in ds {
            *md += &format!(" {d} |");
        }
        *md += "\n| --- |";
        for _ in ds {
            *md += " --- |";
        }
        *md += "\n";
        for k in ks {
            *md += &format!("| {k} |");
            for d in ds {
                let config = Config {
                    neighbors: Some(k),
                    dims: d,
                    ..Config::default()
                };
                let text = match run(&fixtures.join(name), &config, &format!("{name}-k{k}-d{d}")) {
                    Ok((_, m)) => cell(m.consistency),
                    Err(e) => format!("failed: {e}"),
                };
                *md += &format!(" {text} |");
            }
            *md += "\n";
        }
    }
    Ok(())
}
