//! `cargo xtask bench`: the speed of each stage, next to a reference measured in the same run.
//!
//! Always measured in the release profile: when started from an unoptimised build it runs
//! itself again through `cargo run --release`.

use anyhow::{Context, Result, bail};
use protseg_body::{Spec, generate};
use protseg_voxel::frame::{ReadOptions, read_frame};
use protseg_voxel::mesh::Fill;
use protseg_voxel::{npy, write};
use std::path::Path;
use std::process::{Command, ExitCode};
use std::time::Instant;

/// The median of `runs` timings of `f`, in seconds.
fn median_seconds(runs: usize, mut f: impl FnMut() -> Result<()>) -> Result<f64> {
    let mut times = Vec::with_capacity(runs);
    for _ in 0..runs {
        let start = Instant::now();
        f()?;
        times.push(start.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    Ok(times[runs / 2])
}

pub fn run() -> Result<ExitCode> {
    if std::env::var_os("PROTSEG_BENCH_CHILD").is_none() {
        // Re-run optimised, whatever profile this binary was built with.
        let status = Command::new(env!("CARGO"))
            .args([
                "run",
                "--quiet",
                "--release",
                "--package",
                "xtask",
                "--",
                "bench",
            ])
            .env("PROTSEG_BENCH_CHILD", "1")
            .current_dir(crate::workspace_root())
            .status()
            .context("starting the release build of xtask")?;
        return Ok(if status.success() {
            ExitCode::SUCCESS
        } else {
            ExitCode::from(1)
        });
    }
    println!(
        "protseg benchmarks (release profile; medians; 2-core machine figures vary by a few %)\n"
    );
    io()?;
    Ok(ExitCode::SUCCESS)
}

/// Reading 100k-voxel frames, next to `cat` reading the same file; voxelising a crane frame.
fn io() -> Result<()> {
    let dir = std::env::temp_dir().join(format!("protseg-bench-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let mut spec = Spec::new("walk");
    spec.height = 216;
    spec.frames = Some(1);
    let seq = generate(&spec)?;
    let cells = &seq.frames[0].points;
    let pitch = seq.manifest.voxel_size;
    let points: Vec<[f64; 3]> = cells.iter().map(|c| c.map(|v| v as f64 * pitch)).collect();
    let files = [
        ("npy int32", dir.join("frame_i4.npy")),
        ("npy float64", dir.join("frame_f8.npy")),
        ("binary PLY", dir.join("frame.ply")),
        ("CSV", dir.join("frame.csv")),
    ];
    npy::write_points(&files[0].1, cells)?;
    write::points_npy(&files[1].1, &points)?;
    write::labelled_ply(&files[2].1, &points, &seq.frames[0].truth)?;
    write::points_csv(&files[3].1, &points, None)?;
    println!(
        "Reading a frame of {} voxels (file in the page cache)",
        cells.len()
    );
    println!(
        "| format | size | protseg read | MB/s | fs::read | MB/s | cat (with process start) | MB/s | protseg / fs::read |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for (name, path) in &files {
        let size = std::fs::metadata(path)?.len() as f64 / 1e6;
        let ours = median_seconds(31, || {
            read_frame(path, &ReadOptions::default())?;
            Ok(())
        })?;
        let raw = median_seconds(31, || {
            std::fs::read(path)?;
            Ok(())
        })?;
        let cat = median_seconds(31, || cat(path))?;
        println!(
            "| {name} | {size:.2} MB | {:.2} ms | {:.0} | {:.2} ms | {:.0} | {:.2} ms | {:.0} | {:.1} |",
            ours * 1e3,
            size / ours,
            raw * 1e3,
            size / raw,
            cat * 1e3,
            size / cat,
            ours / raw
        );
    }
    std::fs::remove_dir_all(&dir).ok();

    let crane = crate::workspace_root().join("../shared/data/crane/mesh_0000.obj");
    if crane.is_file() {
        let options = ReadOptions {
            voxel_size: Some(0.009),
            fill: Fill::Solid,
        };
        let mut voxels = 0;
        let t = median_seconds(11, || {
            voxels = read_frame(&crane, &options)?.points.len();
            Ok(())
        })?;
        let mesh = protseg_voxel::frame::read_mesh(&crane)?;
        let v = median_seconds(11, || {
            mesh.voxelise(0.009, Fill::Solid, &crane)?;
            Ok(())
        })?;
        println!(
            "\nCrane frame 0 at pitch 0.009: {voxels} voxels; read + voxelise {:.1} ms, of which voxelising {:.1} ms",
            t * 1e3,
            v * 1e3
        );
    } else {
        println!(
            "\nCrane data not found at {}: voxelisation benchmark skipped",
            crane.display()
        );
    }
    Ok(())
}

/// Runs `cat FILE > /dev/null`.
fn cat(path: &Path) -> Result<()> {
    let status = Command::new("cat")
        .arg(path)
        .stdout(std::process::Stdio::null())
        .status()
        .context("running cat")?;
    if !status.success() {
        bail!("cat failed");
    }
    Ok(())
}
