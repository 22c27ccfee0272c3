//! `cargo xtask soak`: a long generated walk through `protseg segment`'s own driver, with the
//! resident memory and the seconds of every frame sampled, written to `docs/soak.md`.

use anyhow::{Context, Result};
use std::fmt::Write as _;
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

/// The options of `cargo xtask soak`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Frames of the walk.
    #[arg(long, default_value_t = 1000)]
    frames: usize,
    /// Voxels of body height.
    #[arg(long, default_value_t = 64)]
    height: u32,
    /// The report (Markdown); `-` for standard output only.
    #[arg(long, default_value = "docs/soak.md")]
    out: String,
}

/// Memory growth allowed: the median resident memory of the last 100 frames over that of
/// frames 101-200, less one.
const GROWTH: f64 = 0.05;
/// The time per frame may rise by at most this fraction of its mean from frame 101 to the last,
/// on a least-squares line through every frame's seconds (a window's mean moves by 20% from one
/// run to the next on this machine; the line over 900 frames does not).
const SLOWDOWN: f64 = 0.25;

/// The resident memory of this process, in MiB (Linux `VmRSS`).
fn resident_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmRSS:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

pub fn run(args: &Args) -> Result<ExitCode> {
    anyhow::ensure!(args.frames >= 200, "--frames must be at least 200");
    let root = crate::workspace_root().join("target").join("soak");
    let (input, run) = (root.join("walk"), root.join("run"));
    for dir in [&input, &run] {
        if dir.exists() {
            std::fs::remove_dir_all(dir).with_context(|| dir.display().to_string())?;
        }
    }
    let mut spec = protseg_body::Spec::new("walk");
    spec.height = args.height;
    spec.frames = Some(args.frames);
    eprintln!(
        "soak: generating a {}-frame walk at {} voxels",
        args.frames, args.height
    );
    let voxels = {
        let walk = protseg_body::generate(&spec)?;
        protseg_voxel::fixture::write_fixture(&input, &walk.manifest, &walk.frames)?;
        walk.frames.first().map_or(0, |f| f.points.len())
    };
    eprintln!("soak: segmenting into {}", run.display());
    let mut samples: Vec<(f64, f64)> = Vec::with_capacity(args.frames);
    let mut clock = Instant::now();
    let started = Instant::now();
    protseg::segment::segment(
        &input.join("frames"),
        &run,
        &protseg::config::Config::default().check()?,
        false,
        &mut |done, total, _| {
            samples.push((
                clock.elapsed().as_secs_f64(),
                resident_mb().unwrap_or(f64::NAN),
            ));
            clock = Instant::now();
            if done % 100 == 0 {
                eprintln!("soak: {done}/{total} frames");
            }
        },
    )?;
    let seconds = started.elapsed().as_secs_f64();
    let report = report(args, voxels, seconds, &samples)?;
    print!("{}", report.text);
    if args.out != "-" {
        let path = PathBuf::from(&args.out);
        let path = if path.is_absolute() {
            path
        } else {
            crate::workspace_root().join(path)
        };
        std::fs::write(&path, &report.text).with_context(|| path.display().to_string())?;
        eprintln!("soak: wrote {}", path.display());
    }
    Ok(if report.held {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}

struct Report {
    text: String,
    held: bool,
}

fn report(args: &Args, voxels: usize, seconds: f64, samples: &[(f64, f64)]) -> Result<Report> {
    let mean = |s: &[(f64, f64)]| s.iter().map(|x| x.0).sum::<f64>() / s.len().max(1) as f64;
    let median = |s: &[(f64, f64)]| {
        let mut m: Vec<f64> = s.iter().map(|x| x.1).collect();
        m.sort_by(f64::total_cmp);
        m[m.len() / 2]
    };
    let highest = |s: &[(f64, f64)]| s.iter().map(|x| x.1).fold(f64::NAN, f64::max);
    let (early, late) = (
        median(&samples[100..200]),
        median(&samples[samples.len() - 100..]),
    );
    let growth = (late - early) / early;
    // The least-squares line of seconds against frame, from frame 101 on: its rise over those
    // frames, as a fraction of their mean.
    let tail = &samples[100..];
    let n = tail.len() as f64;
    let (mx, my) = ((n - 1.0) / 2.0, mean(tail));
    let (sxy, sxx) = tail.iter().enumerate().fold((0.0, 0.0), |(a, b), (i, s)| {
        let dx = i as f64 - mx;
        (a + dx * (s.0 - my), b + dx * dx)
    });
    let slowdown = sxy / sxx * (n - 1.0) / my;
    let held = growth <= GROWTH && slowdown <= SLOWDOWN;
    let mut md = String::new();
    writeln!(md, "# Soak: a long sequence through `protseg segment`\n")?;
    writeln!(
        md,
        "Written by `cargo xtask soak --frames {} --height {}` (do not edit by hand): a generated \
         walk of {} frames at {} voxels of height ({voxels} voxels in its first frame), \
         segmented with the defaults by the driver of `protseg segment` (labels, a journal line and \
         `progress.json` written after every frame), built as `cargo xtask` builds it \
         (optimised), on this machine. The resident memory (`VmRSS`) and the seconds of each \
         frame are sampled after it.\n",
        args.frames, args.height, args.frames, args.height
    )?;
    writeln!(
        md,
        "| frames | seconds per frame (mean) | resident memory (MiB, median) | (highest) |"
    )?;
    writeln!(md, "| --- | --- | --- | --- |")?;
    for (w, window) in samples.chunks(100).enumerate() {
        writeln!(
            md,
            "| {}-{} | {:.4} | {:.1} | {:.1} |",
            w * 100 + 1,
            w * 100 + window.len(),
            mean(window),
            median(window),
            highest(window)
        )?;
    }
    writeln!(md)?;
    writeln!(
        md,
        "- Whole run: {seconds:.1} s, {:.2} frames per second.",
        samples.len() as f64 / seconds
    )?;
    writeln!(
        md,
        "- Memory: median {early:.1} MiB over frames 101-200, {late:.1} MiB over the last 100: \
         growth {:.1}% (allowed {:.0}%). Medians, because a frame's transient allocations move \
         single samples by several MiB either way (highest sample {:.1} MiB).",
        100.0 * growth,
        100.0 * GROWTH,
        highest(samples)
    )?;
    writeln!(
        md,
        "- Time: the least-squares line through the seconds of frames 101-{} rises by {:+.1}% \
         of their mean ({my:.4} s) from the first to the last (allowed {:.0}%).",
        samples.len(),
        100.0 * slowdown,
        100.0 * SLOWDOWN
    )?;
    writeln!(md, "- {}", if held { "Both hold." } else { "NOT HELD." })?;
    Ok(Report { text: md, held })
}
