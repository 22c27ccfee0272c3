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

pub fn run(sections: &[String]) -> Result<ExitCode> {
    const SECTIONS: [&str; 10] = [
        "io",
        "neighbours",
        "lle",
        "factor",
        "clustering",
        "transfer",
        "pipeline",
        "frames",
        "growth",
        "render",
    ];
    if let Some(bad) = sections.iter().find(|s| !SECTIONS.contains(&s.as_str())) {
        bail!(
            "unknown section '{bad}' (sections: {})",
            SECTIONS.join(", ")
        );
    }
    if std::env::var_os("PROTSEG_BENCH_CHILD").is_none() {
        // Re-run optimised, whatever profile this binary was built with; with the ARPACK
        // backend when the system has libarpack.
        let arpack = Command::new("pkg-config")
            .args(["--exists", "arpack"])
            .status()
            .is_ok_and(|s| s.success());
        let mut args = vec!["run", "--quiet", "--release", "--package", "xtask"];
        if arpack {
            args.extend(["--features", "arpack"]);
        }
        args.extend(["--", "bench"]);
        args.extend(sections.iter().map(String::as_str));
        let status = Command::new(env!("CARGO"))
            .args(&args)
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
        "protseg benchmarks (release profile; medians; the machine's speed varies from run to run, so compare figures within one run)\n"
    );
    let wanted = |name: &str| sections.is_empty() || sections.iter().any(|s| s == name);
    if wanted("io") {
        io()?;
    }
    if wanted("neighbours") {
        neighbours()?;
    }
    let mut sklearn = Vec::new();
    if wanted("lle") {
        sklearn = lle()?;
    }
    if wanted("factor") {
        factor()?;
    }
    if wanted("clustering") {
        clustering()?;
    }
    if wanted("transfer") {
        transfer()?;
    }
    if wanted("pipeline") {
        pipeline(&sklearn)?;
    }
    if wanted("frames") {
        slowest_frames()?;
    }
    if wanted("growth") {
        growth()?;
    }
    if wanted("render") {
        render()?;
    }
    Ok(ExitCode::SUCCESS)
}

/// The first `frames` frames of the walk fixture at `height` voxels, as points.
fn walk(height: u32, frames: usize) -> Result<Vec<Vec<[f64; 3]>>> {
    let mut spec = Spec::new("walk");
    spec.height = height;
    spec.frames = Some(frames);
    Ok(generate(&spec)?
        .frames
        .iter()
        .map(|f| f.points.iter().map(|c| c.map(f64::from)).collect())
        .collect())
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

/// `cargo xtask bench-embed-peak HEIGHT` (run by the benchmark in a child process): embeds
/// frame 0 of the walk at `HEIGHT` and prints the process's peak resident memory in MiB.
pub fn embed_peak(height: u32) -> Result<ExitCode> {
    let frames = walk(height, 1)?;
    protseg_lle::embed(&frames[0], &protseg_lle::Params::default())?;
    println!("{:.0}", peak_memory_mb().context("no /proc/self/status")?);
    Ok(ExitCode::SUCCESS)
}

/// Peak resident memory of this process, in MiB (Linux `VmHWM`).
fn peak_memory_mb() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb / 1024.0)
}

/// A Python with scikit-learn: `$PROTSEG_PYTHON`, or `target/bench-venv` (created with pip on
/// first use). `None` when neither can be had.
fn sklearn_python() -> Option<std::path::PathBuf> {
    if let Some(p) = std::env::var_os("PROTSEG_PYTHON") {
        return Some(p.into());
    }
    let venv = crate::workspace_root().join("target").join("bench-venv");
    let python = venv.join("bin").join("python");
    let has_sklearn = |py: &Path| {
        Command::new(py)
            .args(["-c", "import sklearn"])
            .status()
            .is_ok_and(|s| s.success())
    };
    if python.is_file() && has_sklearn(&python) {
        return Some(python);
    }
    let made = Command::new("python3")
        .args(["-m", "venv"])
        .arg(&venv)
        .status()
        .is_ok_and(|s| s.success())
        && Command::new(venv.join("bin").join("pip"))
            .args(["install", "--quiet", "--disable-pip-version-check", "-r"])
            .arg(
                crate::workspace_root()
                    .join("scripts")
                    .join("requirements-sklearn.txt"),
            )
            .status()
            .is_ok_and(|s| s.success());
    (made && has_sklearn(&python)).then_some(python)
}

/// The LLE of bodies of 15k, 50k and 100k voxels, stage by stage, next to scikit-learn.
/// Returns scikit-learn's seconds per frame size it measured (voxels, seconds).
fn lle() -> Result<Vec<(usize, f64)>> {
    use protseg_linalg::{EigenOptions, eigen};
    use protseg_lle::{matrix, weights};
    let python = if std::env::var_os("PROTSEG_NO_SKLEARN").is_some() {
        None
    } else {
        sklearn_python()
    };
    println!("\nLLE, k = 15, d = 3 (eigenvectors 1, 2, 3), one frame of the walk fixture");
    if python.is_none() {
        println!(
            "(scikit-learn not measured: PROTSEG_NO_SKLEARN is set, or no Python venv with it could be made)"
        );
    }
    println!(
        "| voxels | neighbours | weights | M | factorise | eigensolve (Lanczos) | eigensolve (ARPACK) | total (Lanczos) | warm total | peak MiB (embedding alone, own process) | scikit-learn | ratio |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let dir = std::env::temp_dir().join(format!("protseg-bench-lle-{}", std::process::id()));
    std::fs::create_dir_all(&dir)?;
    let mut sklearn = Vec::new();
    for (label, height) in [("15k", 114u32), ("50k", 170), ("100k", 215)] {
        let frames = walk(height, 2)?;
        let points = frames[0].as_slice();
        let t = Instant::now();
        let nb = protseg_graph::knn(points, 15)?;
        let t_nb = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let w = weights::reconstruction_weights(points, &nb, 1e-3);
        let t_w = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let m = matrix::assemble(&nb, &w);
        let t_m = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let options = EigenOptions::default();
        let factor = eigen::Factor::new(&m, options.relative_shift)?;
        let t_f = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let n = points.len();
        let constant = vec![1.0 / (n as f64).sqrt(); n];
        let pairs = eigen::smallest(
            &m,
            &factor,
            3,
            std::slice::from_ref(&constant),
            None,
            &options,
        )?;
        let t_e = t.elapsed().as_secs_f64();
        #[cfg(feature = "arpack")]
        let arpack = {
            let t = Instant::now();
            let p = protseg_linalg::arpack::smallest(&m, &factor, 3, &[constant], &options)?;
            format!(
                "{:.3} s ({} solves)",
                t.elapsed().as_secs_f64(),
                p.iterations
            )
        };
        #[cfg(not(feature = "arpack"))]
        let arpack = "(not built)".to_string();
        drop((factor, m, w, nb));
        let total = t_nb + t_w + t_m + t_f + t_e;
        // A warm start: frame 1 started from frame 0's eigenvectors, matched by grid cell.
        // The peak memory of one whole embedding, in a fresh process that does nothing else.
        let params = protseg_lle::Params::default();
        let first = protseg_lle::embed(points, &params)?;
        let peak = Command::new(std::env::current_exe()?)
            .args(["bench-embed-peak", &height.to_string()])
            .output()
            .ok()
            .and_then(|o| String::from_utf8(o.stdout).ok())
            .map_or("?".to_string(), |s| s.trim().to_string());
        let next = frames[1].as_slice();
        let nearest = protseg_graph::knn_between(points, next, 1)?;
        let warm: Vec<Vec<f64>> = first
            .eigenvectors
            .iter()
            .map(|v| {
                (0..next.len())
                    .map(|i| v[nearest.of(i)[0] as usize])
                    .collect()
            })
            .collect();
        let t = Instant::now();
        protseg_lle::embed_warm(next, &params, Some(&warm))?;
        let warm_total = t.elapsed().as_secs_f64();
        let (sk, ratio) = match (&python, label) {
            (Some(py), "15k" | "50k") => {
                let file = dir.join(format!("{label}.npy"));
                write::points_npy(&file, points)?;
                let out = Command::new(py)
                    .arg(
                        crate::workspace_root()
                            .join("scripts")
                            .join("sklearn_lle_time.py"),
                    )
                    .arg(&file)
                    .output()
                    .context("running scikit-learn")?;
                let text = String::from_utf8_lossy(&out.stdout);
                match text.trim().parse::<f64>() {
                    Ok(s) => {
                        sklearn.push((n, s));
                        (format!("{s:.2} s"), format!("{:.0}x", s / total))
                    }
                    Err(_) => ("failed".to_string(), "-".to_string()),
                }
            }
            (Some(_), _) => ("(skipped: minutes)".to_string(), "-".to_string()),
            (None, _) => ("n/a".to_string(), "-".to_string()),
        };
        println!(
            "| {n} | {:.3} s | {:.3} s | {:.3} s | {:.3} s | {:.3} s ({} solves) | {arpack} | {total:.2} s | {warm_total:.2} s | {peak} | {sk} | {ratio} |",
            t_nb, t_w, t_m, t_f, t_e, pairs.iterations
        );
    }
    std::fs::remove_dir_all(&dir).ok();
    Ok(sklearn)
}

/// `cargo xtask bench factor`: the sparse Cholesky factorisation of LLE's `M` against what this
/// machine's cores do on dense kernels, in the same run: its floating-point operations (from
/// the supernodal structure, [`protseg_linalg::eigen::Factor::work`]) over its time, against a
/// dense Cholesky of the largest front and a dense product, both by faer on the same threads.
fn factor() -> Result<()> {
    use protseg_linalg::{EigenOptions, eigen};
    use protseg_lle::{matrix, weights};
    let threads = rayon::current_num_threads();
    println!("\nThe factorisation of M against the dense kernels, {threads} threads (k = 15)");
    let dense_rate = |n: usize| -> Result<(f64, f64)> {
        let spd = faer::Mat::<f64>::from_fn(n, n, |i, j| {
            if i == j {
                n as f64
            } else {
                1.0 / (1.0 + i.abs_diff(j) as f64)
            }
        });
        let t_llt = median_seconds(3, || {
            spd.as_ref()
                .llt(faer::Side::Lower)
                .map(|_| ())
                .map_err(|e| anyhow::anyhow!("{e:?}"))
        })?;
        let mut c = faer::Mat::<f64>::zeros(n, n);
        let t_mm = median_seconds(3, || {
            faer::linalg::matmul::matmul(
                c.as_mut(),
                faer::Accum::Replace,
                spd.as_ref(),
                spd.as_ref(),
                1.0,
                faer::get_global_parallelism(),
            );
            Ok(())
        })?;
        let n3 = (n as f64).powi(3);
        Ok((n3 / 3.0 / t_llt / 1e9, 2.0 * n3 / t_mm / 1e9))
    };
    println!(
        "| voxels | factor entries | supernodes | largest front | GFlop | factorise | GFlop/s | dense Cholesky of the largest front | dense product 2000 | share of the dense Cholesky's rate |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for height in [114u32, 170, 215] {
        let frames = walk(height, 1)?;
        let points = frames[0].as_slice();
        let nb = protseg_graph::knn(points, 15)?;
        let w = weights::reconstruction_weights(points, &nb, 1e-3);
        let m = matrix::assemble(&nb, &w);
        let options = EigenOptions::default();
        let mut factor = None;
        let t_f = median_seconds(3, || {
            factor = Some(eigen::Factor::new(&m, options.relative_shift)?);
            Ok(())
        })?;
        let factor = factor.context("no factor")?;
        let work = factor.work().context("a simplicial factor")?;
        let (llt, product) = (dense_rate(work.largest_front)?, dense_rate(2000)?);
        let rate = work.flops / t_f / 1e9;
        println!(
            "| {} | {:.1}M | {} | {} | {:.1} | {t_f:.2} s | {rate:.1} | {:.1} GFlop/s | {:.1} GFlop/s | {:.0}% |",
            points.len(),
            factor.factor_entries() as f64 / 1e6,
            work.supernodes,
            work.largest_front,
            work.flops / 1e9,
            llt.0,
            product.1,
            100.0 * rate / llt.0
        );
    }
    Ok(())
}

/// The `limbs` segment of each voxel of a frame of `walk` whose links are `truth`.
fn limbs_of(walk: &protseg_body::Generated, truth: &[i32]) -> Vec<i32> {
    let limbs = &walk.manifest.apriori["limbs"];
    let names: Vec<&String> = limbs.values().collect();
    truth
        .iter()
        .map(|&link| {
            let segment = &limbs[&walk.manifest.links[link as usize]];
            names.iter().position(|n| *n == segment).unwrap_or(0) as i32
        })
        .collect()
}

/// The default's stages after the embedding, on two walk frames labelled by the ground truth's
/// `limbs`: the touching voxels of the frame, the label transfer (per-part ICP, halves, nearest
/// moved voxel), the boundary refit (its sweeps per frame) and the contacts.
fn transfer() -> Result<()> {
    use protseg::carry::RigidCarry;
    use protseg::carry::refit::{SWEEPS, refit};
    use protseg::carry::rigid::on_surface;
    use protseg_graph::Geometry;
    use protseg_track::Contacts;
    println!(
        "\nAfter the embedding, per frame (walk, labels from the ground truth's limbs; medians of 5)"
    );
    println!("| voxels | touching voxels | transfer | refit | contacts |");
    println!("| --- | --- | --- | --- | --- |");
    for height in [114u32, 170, 215] {
        let mut spec = Spec::new("walk");
        spec.height = height;
        spec.frames = Some(2);
        let walk = generate(&spec)?;
        let frames: Vec<(Vec<[f64; 3]>, Vec<i32>)> = walk
            .frames
            .iter()
            .map(|f| {
                let points = f.points.iter().map(|c| c.map(f64::from)).collect();
                (points, limbs_of(&walk, &f.truth))
            })
            .collect();
        let (first, next) = (&frames[0], &frames[1].0);
        let touching = median_seconds(5, || {
            Geometry::new(next).touching()?;
            Ok(())
        })?;
        let geometry = Geometry::new(next);
        let near = geometry.touching()?;
        let spacing = geometry.spacing()?;
        let start_surface = on_surface(Geometry::new(&first.0).touching()?);
        let start = RigidCarry::start(&first.0, &first.1, &start_surface)?;
        let surface = on_surface(near);
        let mut carried = Vec::new();
        let transfer = median_seconds(5, || {
            carried = start.clone().step(next, spacing, &surface)?;
            Ok(())
        })?;
        let refitted = median_seconds(5, || {
            let mut labels = carried.clone();
            refit(next, near, spacing, &mut labels, SWEEPS)?;
            Ok(())
        })?;
        let contacts = median_seconds(5, || {
            Contacts::default().observe(0, &geometry, &carried)?;
            Ok(())
        })?;
        println!(
            "| {} | {touching:.3} s | {transfer:.3} s | {refitted:.3} s | {contacts:.3} s |",
            next.len()
        );
    }
    Ok(())
}

/// One frame through `method`: its seconds and what the method reports of it (stage figures).
fn step(
    method: &mut Box<dyn protseg::method::FrameSegmenter>,
    points: &[[f64; 3]],
) -> Result<(f64, protseg::method::Segmented)> {
    let t = Instant::now();
    let r = method
        .step(&protseg_graph::Geometry::new(points))
        .map_err(anyhow::Error::msg)?;
    Ok((t.elapsed().as_secs_f64(), r))
}

/// The whole per-frame pipeline of `protseg segment` with its defaults (k from the data,
/// eigenvectors 1..4, seeded k-means, frames above 25,000 voxels segmented on a grid
/// sub-sample) on walk frames, and again on every voxel; 60-frame sequences; next to
/// scikit-learn's LLE alone on the same frame when the LLE section measured it. Then every
/// method on one frame size. Each runs through the `FrameSegmenter` of `protseg segment`.
fn pipeline(sklearn: &[(usize, f64)]) -> Result<()> {
    use protseg::config::{Config, MaxPoints, Method};
    use protseg::method::{Snapshot, segmenter};
    println!(
        "\nWhole pipeline per frame (choose k on the first frame, embed, tips, merge/split, cluster), walk"
    );
    println!(
        "| voxels | max points | voxels segmented | first frame | later frames (mean of 2) | embed | tips | merge/split | cluster | transfer and refit | scikit-learn LLE alone |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    let every_voxel = Config {
        max_points: MaxPoints::All,
        ..Config::default()
    };
    for height in [114u32, 170, 215] {
        let frames = walk(height, 3)?;
        for config in [Config::default(), every_voxel.clone()] {
            let n = frames[0].len();
            if config.max_points.limit().is_some_and(|m| n <= m) {
                continue; // the default segments every voxel of this frame anyway
            }
            let mut method = segmenter(&config.check()?, Snapshot::default());
            let (first, r) = step(&mut method, &frames[0])?;
            let sampled = r.sampled;
            let mut later = 0.0;
            let mut stages = [0.0f64; 5];
            for f in &frames[1..] {
                let (seconds, r) = step(&mut method, f)?;
                later += seconds / 2.0;
                let s = r.seconds.stages;
                for (slot, x) in stages.iter_mut().zip([
                    s.embed,
                    s.tips,
                    s.merge_split,
                    s.cluster,
                    r.seconds.carry,
                ]) {
                    *slot += x / 2.0;
                }
            }
            let sk = sklearn
                .iter()
                .find(|(m, _)| *m == n)
                .map_or("(not measured in this run)".to_string(), |(_, s)| {
                    format!("{s:.2} s")
                });
            println!(
                "| {n} | {} | {sampled} | {first:.2} s | {later:.2} s | {:.2} s | {:.2} s | {:.2} s | {:.2} s | {:.2} s | {sk} |",
                config.max_points, stages[0], stages[1], stages[2], stages[3], stages[4]
            );
        }
    }
    for height in [114u32, 170] {
        let frames = walk(height, 60)?;
        let mut method = segmenter(&Config::default().check()?, Snapshot::default());
        let t = Instant::now();
        for f in &frames {
            step(&mut method, f)?;
        }
        let seconds = t.elapsed().as_secs_f64();
        println!(
            "\n60-frame walk at {} voxels per frame (defaults): {seconds:.1} s, {:.2} frames per second",
            frames[0].len(),
            frames.len() as f64 / seconds
        );
    }
    let frames = walk(114, 10)?;
    println!(
        "\nEvery method, 10-frame walk at {} voxels per frame: seconds per later frame (mean of the 9 after the first)\n",
        frames[0].len()
    );
    let mut rows = Vec::new();
    for m in Method::ALL {
        let config = Config {
            method: m,
            ..Config::default()
        };
        let mut method = segmenter(&config.check()?, Snapshot::default());
        let (first, _) = step(&mut method, &frames[0])?;
        let mut later = 0.0;
        for f in &frames[1..] {
            later += step(&mut method, f)?.0 / (frames.len() - 1) as f64;
        }
        rows.push((m, first, later));
    }
    // Each method's later frames against the transfer alone's, measured in the same run.
    let transfer = rows
        .iter()
        .find(|r| r.0 == Method::Transfer)
        .map_or(f64::NAN, |r| r.2);
    println!(
        "| method | first frame | later frames | later / transfer's |\n| --- | --- | --- | --- |"
    );
    for (m, first, later) in rows {
        println!(
            "| {m} | {first:.2} s | {later:.2} s | {:.1} |",
            later / transfer
        );
    }
    Ok(())
}

/// The slowest frame of a sequence against its median, for the default and the transfer alone:
/// generated walks that move far between frames (every 4th frame of the motion), clean and with
/// clutter (stray pieces beside the body, which the carry labels as the nearest part, the
/// core among them: the case that made the cow's frames blow up).
fn slowest_frames() -> Result<()> {
    use protseg::config::{Config, Method};
    use protseg::method::{Snapshot, segmenter};
    use protseg_body::corrupt::Corruption;
    println!(
        "\nThe slowest frame against the median (seconds per frame, 24 frames of the walk, every 4th of the motion)"
    );
    println!("| voxels | corruption | method | median | slowest (frame) | slowest / median |");
    println!("| --- | --- | --- | --- | --- | --- |");
    for (height, clutter) in [(114u32, None), (114, Some(3.0)), (170, Some(3.0))] {
        let mut spec = Spec::new("walk");
        spec.height = height;
        spec.every = 4;
        spec.frames = Some(24);
        spec.corruptions.clutter = clutter.map(|strength| Corruption {
            strength,
            seed: Some(7),
        });
        let frames: Vec<Vec<[f64; 3]>> = generate(&spec)?
            .frames
            .iter()
            .map(|f| f.points.iter().map(|c| c.map(f64::from)).collect())
            .collect();
        for m in [Method::LleTransfer, Method::Transfer] {
            let config = Config {
                method: m,
                ..Config::default()
            };
            let mut method = segmenter(&config.check()?, Snapshot::default());
            let mut seconds = Vec::new();
            for f in &frames {
                seconds.push(step(&mut method, f)?.0);
            }
            // The first frame embeds for every method: only the later ones are compared.
            let later = &seconds[1..];
            let mut sorted = later.to_vec();
            sorted.sort_by(f64::total_cmp);
            let median = sorted[sorted.len() / 2];
            let (at, slowest) = later
                .iter()
                .enumerate()
                .max_by(|a, b| a.1.total_cmp(b.1))
                .map_or((0, 0.0), |(i, &s)| (i + 1, s));
            let corruption = clutter.map_or("none".to_string(), |c| format!("clutter {c}"));
            println!(
                "| {} | {corruption} | {m} | {median:.2} s | {slowest:.2} s ({at}) | {:.1} |",
                frames[0].len(),
                slowest / median
            );
        }
    }
    Ok(())
}

/// How each stage of the default grows with the frame: later frames of the walk at four sizes,
/// stage by stage, with the exponent of a power law fitted to them (least squares on the logs)
/// beside the exponent N log N would show over the same sizes.
fn growth() -> Result<()> {
    use protseg::config::Config;
    use protseg::method::{Snapshot, segmenter};
    const NAMES: [&str; 7] = [
        "sub-sample",
        "embed",
        "tips",
        "merge/split",
        "cluster",
        "carry",
        "whole frame",
    ];
    let heights = [114u32, 170, 215, 270];
    let mut sizes = Vec::new();
    // Seconds per stage (rows) and size (columns), mean of the two frames after the first.
    let mut seconds = vec![Vec::new(); NAMES.len()];
    let mut peaks = Vec::new();
    for height in heights {
        let frames = walk(height, 3)?;
        sizes.push(frames[0].len() as f64);
        let mut method = segmenter(&Config::default().check()?, Snapshot::default());
        step(&mut method, &frames[0])?;
        let mut sums = [0.0f64; NAMES.len()];
        for f in &frames[1..] {
            let (whole, r) = step(&mut method, f)?;
            let st = r.seconds.stages;
            let parts = [
                st.sample,
                st.embed,
                st.tips,
                st.merge_split,
                st.cluster,
                r.seconds.carry,
                whole,
            ];
            for (sum, x) in sums.iter_mut().zip(parts) {
                *sum += x / (frames.len() - 1) as f64;
            }
        }
        for (column, x) in seconds.iter_mut().zip(sums) {
            column.push(x);
        }
        peaks.push(peak_memory_mb());
    }
    // The slope of ln(y) on ln(n).
    let slope = |ys: &[f64]| {
        let points: Vec<(f64, f64)> = sizes
            .iter()
            .zip(ys)
            .filter(|(_, y)| **y > 0.0)
            .map(|(n, y)| (n.ln(), y.ln()))
            .collect();
        let m = points.len() as f64;
        let (mx, my) = points
            .iter()
            .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / m, b + y / m));
        let (sxy, sxx) = points.iter().fold((0.0, 0.0), |(a, b), (x, y)| {
            (a + (x - mx) * (y - my), b + (x - mx) * (x - mx))
        });
        sxy / sxx
    };
    let n_log_n: Vec<f64> = sizes.iter().map(|n| n * n.ln()).collect();
    println!(
        "\nHow the default's stages grow (seconds per later frame, mean of 2, walk; default options, so the embedding runs on a sub-sample above 25,000 voxels)"
    );
    let header: Vec<String> = sizes.iter().map(|n| format!("{n} voxels")).collect();
    println!("| stage | {} | fitted exponent |", header.join(" | "));
    println!("|{}", " --- |".repeat(sizes.len() + 2));
    for (name, row) in NAMES.iter().zip(&seconds) {
        let cells: Vec<String> = row.iter().map(|s| format!("{s:.3} s")).collect();
        println!("| {name} | {} | {:.2} |", cells.join(" | "), slope(row));
    }
    let peak: Vec<String> = peaks
        .iter()
        .map(|p| p.map_or("-".into(), |mb| format!("{mb:.0} MB")))
        .collect();
    println!("| peak memory so far | {} | |", peak.join(" | "));
    println!(
        "\nN log N over the same sizes has exponent {:.2}; N squared 2.00.",
        slope(&n_log_n)
    );
    Ok(())
}

/// k nearest neighbours on voxel bodies: our bucket grid against rstar's R*-tree and kiddo's
/// k-d tree, all in parallel over the queries; the neighbour distances must agree.
fn neighbours() -> Result<()> {
    use rayon::prelude::*;
    use rstar::RTree;
    use rstar::primitives::GeomWithData;
    use std::num::NonZero;
    println!("\nk nearest neighbours (k = 15) of every voxel, all cores");
    println!(
        "| voxels | protseg grid | rstar R*-tree (build + query) | kiddo k-d tree (build + query) | distances agree |"
    );
    println!("| --- | --- | --- | --- | --- |");
    let k = 15;
    for height in [114u32, 170, 215] {
        let frames = walk(height, 1)?;
        let points = frames[0].as_slice();
        let mut ours = None;
        let t_ours = median_seconds(5, || {
            ours = Some(protseg_graph::knn(points, k)?);
            Ok(())
        })?;
        let ours = ours.context("no result")?;
        let mut r_dist: Vec<Vec<f64>> = Vec::new();
        let t_rstar = median_seconds(3, || {
            let items: Vec<GeomWithData<[f64; 3], u32>> = points
                .iter()
                .enumerate()
                .map(|(i, p)| GeomWithData::new(*p, i as u32))
                .collect();
            let tree = RTree::bulk_load(items);
            r_dist = points
                .par_iter()
                .enumerate()
                .map(|(i, p)| {
                    tree.nearest_neighbor_iter_with_distance_2(*p)
                        .filter(|(g, _)| g.data as usize != i)
                        .take(k)
                        .map(|(_, d)| d)
                        .collect()
                })
                .collect();
            Ok(())
        })?;
        let mut k_dist: Vec<Vec<f64>> = Vec::new();
        let t_kiddo = median_seconds(3, || {
            let tree: kiddo::ImmutableKdTree<f64, 3> =
                kiddo::ImmutableKdTree::new_from_slice(points)
                    .map_err(|e| anyhow::anyhow!("kiddo: {e:?}"))?;
            let n = NonZero::new(k + 1).context("k")?;
            k_dist = points
                .par_iter()
                .enumerate()
                .map(|(i, p)| {
                    tree.query(p)
                        .nearest_n::<kiddo::SquaredEuclidean<f64>>(n)
                        .execute()
                        .into_iter()
                        .filter(|r| r.item as usize != i)
                        .take(k)
                        .map(|r| r.distance)
                        .collect()
                })
                .collect();
            Ok(())
        })?;
        // kiddo may return a coincident duplicate instead of the query itself; compare the
        // first k - 1 distances, which are ties-proof.
        let agree = (0..points.len()).all(|i| {
            let a = &ours.distances2_of(i)[..k - 1];
            r_dist[i][..k - 1] == *a && k_dist[i][..k - 1] == *a
        });
        println!(
            "| {} | {:.1} ms | {:.1} ms | {:.1} ms | {} |",
            points.len(),
            t_ours * 1e3,
            t_rstar * 1e3,
            t_kiddo * 1e3,
            if agree { "yes" } else { "NO" }
        );
    }
    Ok(())
}

/// Tips and seeded clustering of the embedded walk (eigenvectors 1..4) at 15k and 50k
/// voxels: the whole k-wise stage (on its default sample of the cloud), the two simpler
/// methods beside it, and the same stage on every point, with the agreement of the two.
fn clustering() -> Result<()> {
    use protseg::eval::adjusted_rand_index;
    use protseg_kwise::{
        Cloud, ClusterOptions, Clustering, TipOptions, cluster, find_tips, torso_seed,
    };
    println!(
        "\nBranch tips and seeded clustering of an embedded walk frame (k = 15, eigenvectors 1..4)"
    );
    println!(
        "The stage samples {} points (`max_points` of the tip and cluster options); \
         the last columns run it on every point, and compare the labels with each other and with \
         the fixture's `limbs` (adjusted Rand index).",
        ClusterOptions::default().max_points
    );
    println!(
        "| voxels | tips | find tips | k-wise | stage | k-means | k-lines | \
         every point: tips, stage | ARI sampled vs every point | ARI vs limbs, sampled | \
         ARI vs limbs, every point |"
    );
    println!("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |");
    for height in [114u32, 170] {
        let mut spec = Spec::new("walk");
        spec.height = height;
        spec.frames = Some(1);
        let walk = generate(&spec)?;
        let frame = &walk.frames[0];
        let points: Vec<[f64; 3]> = frame.points.iter().map(|c| c.map(f64::from)).collect();
        let limb_of = limbs_of(&walk, &frame.truth);
        let params = protseg_lle::Params {
            eigenvectors: vec![1, 2, 3, 4],
            ..protseg_lle::Params::default()
        };
        let e = protseg_lle::embed(&points, &params)?;
        let cloud = Cloud::new(&e.coords, e.dims)?;
        // Tips, then clustering from the tips and the torso: the seeds, the times of the two,
        // and the labels.
        struct Stage {
            seeds: Vec<Vec<f64>>,
            t_tips: f64,
            t_cluster: f64,
            labels: Vec<i32>,
        }
        let stage = |tip_options: &TipOptions, options: &ClusterOptions| -> Result<Stage> {
            let t = Instant::now();
            let branches = find_tips(&cloud, tip_options)?;
            let t_tips = t.elapsed().as_secs_f64();
            let mut seeds: Vec<Vec<f64>> = branches
                .tips
                .iter()
                .map(|t| cloud.point(t.point).to_vec())
                .collect();
            seeds.push(cloud.point(torso_seed(&cloud)).to_vec());
            let t = Instant::now();
            let parts = cluster(&cloud, &seeds, options)?;
            let t_cluster = t.elapsed().as_secs_f64();
            let labels = parts.labels.iter().map(|&l| l as i32).collect();
            Ok(Stage {
                seeds,
                t_tips,
                t_cluster,
                labels,
            })
        };
        let sampled = stage(&TipOptions::default(), &ClusterOptions::default())?;
        // The simpler methods from the same seeds.
        let time = |method| -> Result<f64> {
            let t = Instant::now();
            cluster(
                &cloud,
                &sampled.seeds,
                &ClusterOptions {
                    clustering: method,
                    ..ClusterOptions::default()
                },
            )?;
            Ok(t.elapsed().as_secs_f64())
        };
        let (t_means, t_lines) = (time(Clustering::KMeans)?, time(Clustering::KLines)?);
        let every = stage(
            &TipOptions {
                max_points: usize::MAX,
                ..TipOptions::default()
            },
            &ClusterOptions {
                max_points: usize::MAX,
                ..ClusterOptions::default()
            },
        )?;
        let ari =
            |a: &[i32], b: &[i32]| adjusted_rand_index(a, b).ok().flatten().unwrap_or(f64::NAN);
        println!(
            "| {} | {} | {:.3} s | {:.3} s | {:.3} s | {t_means:.3} s | {t_lines:.3} s | \
             {}, {:.3} s | {:.3} | {:.3} | {:.3} |",
            points.len(),
            sampled.seeds.len() - 1,
            sampled.t_tips,
            sampled.t_cluster,
            sampled.t_tips + sampled.t_cluster,
            every.seeds.len() - 1,
            every.t_tips + every.t_cluster,
            ari(&sampled.labels, &every.labels),
            ari(&sampled.labels, &limb_of),
            ari(&every.labels, &limb_of),
        );
    }
    Ok(())
}

/// `protseg render` on a 200-frame, 50k-voxel run (PNG per frame and a GIF, with the
/// trajectories and the stick model drawn), next to segmenting frames of the same sequence.
fn render() -> Result<()> {
    use protseg::config::Config;
    use protseg::pictures::{Options, render_run};
    use protseg::segment::segment;
    let dir = std::env::temp_dir().join(format!("protseg-bench-render-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    let frames_dir = dir.join("frames");
    std::fs::create_dir_all(&frames_dir)?;
    // Twenty distinct frames of a 170-voxel-high walk (about 50k voxels), written 200 times.
    let mut spec = Spec::new("walk");
    spec.height = 170;
    spec.frames = Some(20);
    let walk = generate(&spec)?;
    for t in 0..200 {
        npy::write_points(
            &frames_dir.join(format!("{t:04}.npy")),
            &walk.frames[t % 20].points,
        )?;
    }
    // Segmenting the first three frames, with the stick model: the per-frame time of the later
    // two is what the other 197 would cost.
    let first = dir.join("first");
    std::fs::create_dir_all(first.join("frames"))?;
    for t in 0..3 {
        let name = format!("{t:04}.npy");
        std::fs::copy(frames_dir.join(&name), first.join("frames").join(&name))?;
    }
    let config = Config {
        model: true,
        ..Config::default()
    };
    let run = dir.join("run3");
    let outcome = segment(
        &first.join("frames"),
        &run,
        &config.check()?,
        false,
        &mut |_, _, _| {},
    )?;
    let per_frame: f64 = outcome.frames[1..]
        .iter()
        .map(|f| {
            let s = f.seconds;
            s.read + s.segmenting() + s.write
        })
        .sum::<f64>()
        / 2.0;
    // A 200-frame run directory: labels for every frame, the three frames' models and
    // trajectories repeated.
    let run200 = dir.join("run200");
    std::fs::create_dir_all(run200.join("labels"))?;
    let model: serde_json::Value = serde_json::from_slice(&std::fs::read(run.join("model.json"))?)?;
    let mut frames = Vec::new();
    let mut models = Vec::new();
    let mut csv = String::from("frame,cluster,x,y,z,voxels\n");
    let trajectories = std::fs::read_to_string(run.join("trajectories.csv"))?;
    for t in 0..200usize {
        // Frames 3 to 19 were not segmented: their ground truth stands in for labels.
        let labels = match t % 20 {
            u @ 0..3 => npy::read_labels(&run.join("labels").join(format!("{u:04}.npy")))?,
            u => walk.frames[u].truth.clone(),
        };
        npy::write_labels(&run200.join("labels").join(format!("{t:04}.npy")), &labels)?;
        frames.push(serde_json::json!({"frame": format!("{t:04}")}));
        let mut m = model["frames"][t % 3].clone();
        m["index"] = serde_json::json!(t);
        models.push(m);
        for line in trajectories.lines().skip(1) {
            if let Some((f, rest)) = line.split_once(',')
                && f.parse::<usize>().ok() == Some(t % 3)
            {
                csv += &format!("{t},{rest}\n");
            }
        }
    }
    std::fs::write(run200.join("trajectories.csv"), csv)?;
    std::fs::write(
        run200.join("model.json"),
        serde_json::to_vec(&serde_json::json!({"frames": models}))?,
    )?;
    std::fs::write(
        run200.join("summary.json"),
        serde_json::to_vec(&serde_json::json!({
            "input": frames_dir,
            "parameters": {"config": {}},
            "frames": frames,
        }))?,
    )?;
    let options = Options {
        trajectories: true,
        model: true,
        png: Some(dir.join("png")),
        gif: Some(dir.join("walk.gif")),
        ..Options::default()
    };
    let t = Instant::now();
    render_run(&run200, &options, &mut |_, _| {})?;
    let seconds = t.elapsed().as_secs_f64();
    let gif_mb = std::fs::metadata(dir.join("walk.gif"))?.len() as f64 / 1e6;
    println!(
        "\nRendering 200 frames of {} voxels (480 x 480 PNG per frame and a GIF of {gif_mb:.1} MB, trajectories and sticks drawn)",
        walk.frames[0].points.len()
    );
    println!(
        "| render, whole sequence | per frame | segmenting, per later frame (same sequence) | segmenting 200 frames at that rate | render / segment |"
    );
    println!("| --- | --- | --- | --- | --- |");
    println!(
        "| {seconds:.1} s | {:.3} s | {per_frame:.2} s | {:.0} s | {:.4} |",
        seconds / 200.0,
        per_frame * 200.0,
        seconds / (per_frame * 200.0)
    );
    std::fs::remove_dir_all(&dir)?;
    Ok(())
}
