//! `protseg segment`, `protseg eval`, `protseg render` and `protseg demo`.
#![allow(clippy::print_stderr, clippy::print_stdout)]

use super::Failure;
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use protseg::cli::{
    ClassifyCommand, EvalArgs, ExportArgs, RenderArgs, SegmentArgs, Shell, ViewArgs,
};
use protseg::config::{Config, Extra, Plan};
use protseg::eval::FrameScores;
use protseg::run_dir::FrameSummary;
use protseg::voxel::{npy, write_atomic};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};

/// The plan of the run: the defaults, then the `--config` file, then the flags given on the
/// command line (`given` tells which), checked. Also returns the threads and quiet options,
/// which the file may hold too ([`Extra`]).
fn configure(
    args: &SegmentArgs,
    given: &clap::ArgMatches,
) -> Result<(Plan, Option<usize>, bool), Failure> {
    use clap::parser::ValueSource;
    let on_command_line =
        |key: &str| given.value_source(&key.replace('-', "_")) == Some(ValueSource::CommandLine);
    let (mut config, extra) = match &args.config_file {
        None => (args.config.clone(), Extra::default()),
        Some(path) => {
            let in_file =
                |e: protseg::config::Error| Failure::usage(format!("{}: {e}", path.display()));
            let text = std::fs::read_to_string(path)
                .map_err(|e| Failure::usage(format!("{}: {e}", path.display())))?;
            let file: toml::Table = text.parse().map_err(|e: toml::de::Error| {
                Failure::usage(format!("{}: {}", path.display(), e.to_string().trim()))
            })?;
            let (config, others) = args
                .config
                .overlay(&file, &Extra::KEYS, &on_command_line)
                .map_err(in_file)?;
            (config, Extra::read(others).map_err(in_file)?)
        }
    };
    if let Some(text) = args.clustering.as_ref().or(extra.clustering.as_ref()) {
        config = config
            .with_clustering(text)
            .map_err(|e| Failure::usage(e.0))?;
        note!(
            "protseg segment: warning: --clustering {text} is deprecated; it is --method {}",
            config.method
        );
    }
    let threads = args.threads.or(extra.threads.map(usize::from));
    let quiet = args.quiet || extra.quiet.unwrap_or(false);
    let plan = config.check().map_err(|e| Failure::usage(e.0))?;
    Ok((plan, threads, quiet))
}

fn progress_bar(total: usize, quiet: bool, what: &str) -> ProgressBar {
    let bar = ProgressBar::new(total as u64);
    if quiet || !std::io::stderr().is_terminal() {
        bar.set_draw_target(ProgressDrawTarget::hidden());
    }
    if let Ok(style) = ProgressStyle::with_template(&format!(
        "{what} [{{bar:30}}] {{pos}}/{{len}} frames, {{elapsed}} ({{eta}} left) {{msg}}"
    )) {
        bar.set_style(style.progress_chars("=> "));
    }
    bar
}

fn frame_message(s: &FrameSummary) -> String {
    match &s.error {
        None => format!("frame {}: {} clusters", s.stem, s.clusters),
        Some(e) => format!("frame {} failed: {e}", s.stem),
    }
}

fn report_failure(e: protseg::report::Error) -> Failure {
    match e {
        protseg::report::Error::Voxel(v) => v.into(),
        protseg::report::Error::Mismatch(m) => Failure::usage(m),
        protseg::report::Error::Plot(m) => Failure::other(m),
    }
}

/// `protseg segment`.
pub fn segment(args: &SegmentArgs, given: &clap::ArgMatches) -> Result<(), Failure> {
    let (plan, threads, quiet) = configure(args, given)?;
    if args.print_config {
        let text = plan.config().to_toml().map_err(|e| Failure::other(e.0))?;
        return super::emit(&text);
    }
    let (Some(input), Some(out)) = (&args.input, &args.out) else {
        return Err(Failure::usage("segment needs an INPUT and --out DIR"));
    };
    if !args.resume {
        protseg::target::folder_besides(out, args.force, "--out", &protseg::run_dir::is_run_entry)?;
    }
    if let Some(ply) = &args.ply {
        protseg::target::folder(ply, args.force, "--ply")?;
    }
    super::commands::set_threads(threads)?;
    // The input is opened before a previous run is cleared, so that a wrong path loses nothing.
    let sequence = protseg::voxel::sequence::Sequence::open(input)?;
    if !quiet {
        warn_left_out(input, &sequence);
    }
    if args.force && !args.resume {
        protseg::run_dir::clear(out)?;
    }
    let bar = progress_bar(0, quiet || args.verbose, "segment");
    let outcome = protseg::segment::segment(
        input,
        out,
        &plan,
        args.resume,
        &mut |done, total, summary| {
            bar.set_length(total as u64);
            bar.set_position(done as u64);
            bar.set_message(frame_message(summary));
            if args.verbose {
                note!(
                    "protseg segment: {done}/{total} {} ({:.2} s)",
                    frame_message(summary),
                    summary.seconds.read + summary.seconds.segmenting() + summary.seconds.write
                );
            }
        },
    )?;
    bar.finish_and_clear();
    if let Some(ply) = &args.ply {
        protseg::export::ply(out, None, ply, true, &mut |_, _| {})?;
    }
    if !quiet {
        let failed: Vec<&FrameSummary> = outcome
            .frames
            .iter()
            .filter(|f| f.error.is_some())
            .collect();
        for f in &failed {
            note!(
                "protseg segment: frame {} skipped: {}",
                f.stem,
                f.error.as_deref().unwrap_or("")
            );
        }
        let warned: Vec<&FrameSummary> = outcome
            .frames
            .iter()
            .filter(|f| !f.warnings.is_empty())
            .collect();
        for f in &warned {
            for w in &f.warnings {
                note!(
                    "protseg segment: frame {} ({}): {}; instead: {}",
                    f.stem,
                    w.stage,
                    w.what,
                    w.instead
                );
            }
        }
        note!(
            "protseg segment: {} frames ({} resumed, {} failed, {} with warnings), {} merge/split events -> {}",
            outcome.frames.len(),
            outcome.resumed_from,
            failed.len(),
            warned.len(),
            outcome.events.len(),
            out.display()
        );
        if let Some(ply) = &args.ply {
            note!("  PLY: {}", ply.display());
        }
    }
    Ok(())
}

/// Says which files of a folder scan were left out, and why.
fn warn_left_out(input: &Path, sequence: &protseg::voxel::sequence::Sequence) {
    if sequence.ignored.is_empty() {
        return;
    }
    let used = sequence
        .paths
        .first()
        .and_then(|p| protseg::voxel::frame::frame_extension(p))
        .unwrap_or_default();
    let shown = 10;
    let mut lines = Vec::new();
    for path in sequence.ignored.iter().take(shown) {
        let name = path.file_name().map_or_else(
            || path.display().to_string(),
            |n| n.to_string_lossy().into(),
        );
        lines.push(match protseg::voxel::frame::frame_extension(path) {
            Some(ext) => format!("  {name}: a .{ext} frame, and the folder's frames are .{used}"),
            None => format!("  {name}: not a frame format"),
        });
    }
    if sequence.ignored.len() > shown {
        lines.push(format!("  and {} more", sequence.ignored.len() - shown));
    }
    note!(
        "protseg segment: warning: {} of the files in {} are left out ({} frames of .{used} are segmented; a sequence is of one format):\n{}",
        sequence.ignored.len(),
        input.display(),
        sequence.paths.len(),
        lines.join("\n")
    );
}

/// A segmentation's name in plots: its method (from its summary), or its directory's name
/// when several share a method.
fn run_name(pred: &Path) -> String {
    let method = protseg::run_dir::Summary::read(pred)
        .ok()
        .map(|s| s.parameters.config.method.to_string());
    method.unwrap_or_else(|| {
        pred.file_name()
            .map_or("segmentation".into(), |n| n.to_string_lossy().into_owned())
    })
}

/// `protseg eval`: the scores of every `--pred` against `--truth`, as JSON of one shape
/// (`{"runs": [...], "frames", "mean"}`, the top level the first run's), and a line per run on
/// standard error.
pub fn eval(args: &EvalArgs) -> Result<(), Failure> {
    let (preds, bones) = (&args.pred, args.bones.as_deref());
    let (out, plot) = (args.out.as_deref(), args.plot.as_deref());
    if let Some(out) = out {
        protseg::target::file(out, args.force, "--out")?;
    }
    if let Some(plot) = plot {
        protseg::target::file(plot, args.force, "--plot")?;
    }
    let truth = &truth_folder(&args.truth)?;
    if !truth.join("manifest.json").exists() {
        return eval_meshes(preds, truth, bones, out, plot, args.quiet);
    }
    if bones.is_some() {
        return Err(Failure::usage(
            "--bones is for mesh ground truth; a fixture has its own labels",
        ));
    }
    let mut runs = Vec::new();
    for pred in preds {
        let (frames, mean) = protseg::report::score(pred, truth).map_err(report_failure)?;
        if !args.quiet {
            note!(
                "protseg eval: {}: {} frames, {}",
                pred.display(),
                frames.len(),
                headline(&mean)
            );
        }
        runs.push((pred.clone(), frames, mean));
    }
    if let Some(path) = plot {
        let series: Vec<(String, Vec<FrameScores>)> = line_names(preds)
            .into_iter()
            .zip(runs.iter().map(|(_, f, _)| f.clone()))
            .collect();
        protseg::report::plot_scores(&series, path).map_err(report_failure)?;
    }
    emit(&runs, out)
}

/// The ground truth at `given`: a fixture folder (also when given its `frames/` or `truth/`)
/// or a mesh sequence; anything else is refused with what a truth folder holds.
fn truth_folder(given: &Path) -> Result<PathBuf, Failure> {
    if given.join("manifest.json").is_file() {
        return Ok(given.to_path_buf());
    }
    if let Some(parent) = given.parent().filter(|p| p.join("manifest.json").is_file()) {
        return Ok(parent.to_path_buf());
    }
    let meshes = protseg::voxel::sequence::Sequence::open(given)
        .ok()
        .and_then(|s| s.paths.first().cloned())
        .and_then(|p| protseg::voxel::frame::frame_extension(&p))
        .is_some_and(|e| ["obj", "off", "ply"].contains(&e.as_str()));
    if meshes {
        return Ok(given.to_path_buf());
    }
    Err(Failure::usage(format!(
        "{}: is not ground truth: give a fixture folder (manifest.json, frames/, truth/, as `cargo xtask fixtures` writes) or the mesh sequence the run voxelised (.obj, .off or .ply meshes whose vertices correspond from frame to frame; --bones for bone labels)",
        given.display()
    )))
}

/// A run's headline scores, in one line.
fn headline(mean: &protseg::eval::MeanScores) -> String {
    let show = |x: Option<f64>| x.map_or("n/a".to_string(), |v| format!("{v:.3}"));
    let mut line = format!(
        "consistency {} (lowest frame {}), coarsening {}",
        show(mean.consistency),
        show(mean.consistency_min),
        show(mean.coarsening)
    );
    if let Some(limbs) = mean.segmentation.get("limbs") {
        line += &format!(", limbs segmentation {limbs:.3}");
    }
    line + &format!(", {:.2} clusters a frame", mean.clusters)
}

/// The names of the plot's lines: the runs' names, or their whole paths where names repeat.
fn line_names(preds: &[PathBuf]) -> Vec<String> {
    let names: Vec<String> = preds.iter().map(|p| run_name(p)).collect();
    let unique = names.iter().collect::<std::collections::HashSet<_>>().len() == names.len();
    if unique {
        names
    } else {
        preds.iter().map(|p| p.display().to_string()).collect()
    }
}

/// The scores as JSON on stdout or in `out`: `{"runs": [{"pred", "frames", "mean"}, ...],
/// "frames", "mean"}`, the top-level "frames" and "mean" being the first run's, so that a
/// script reads one shape whatever the number of runs.
fn emit<F: serde::Serialize, M: serde::Serialize>(
    runs: &[(PathBuf, F, M)],
    out: Option<&Path>,
) -> Result<(), Failure> {
    let listed: Vec<_> = runs
        .iter()
        .map(|(p, f, m)| serde_json::json!({ "pred": p, "frames": f, "mean": m }))
        .collect();
    let json = serde_json::json!({
        "frames": listed.first().map(|r| r["frames"].clone()),
        "mean": listed.first().map(|r| r["mean"].clone()),
        "runs": listed,
    });
    let mut text = serde_json::to_string_pretty(&json)
        .map_err(|e| Failure::other(format!("cannot write the scores: {e}")))?;
    text.push('\n');
    match out {
        None => super::emit(&text)?,
        Some(path) => write_atomic(path, text.as_bytes())?,
    }
    Ok(())
}

/// `protseg eval` against a mesh sequence with vertex correspondence.
fn eval_meshes(
    preds: &[PathBuf],
    truth: &Path,
    bones: Option<&Path>,
    out: Option<&Path>,
    plot: Option<&Path>,
    quiet: bool,
) -> Result<(), Failure> {
    if plot.is_some() && bones.is_none() {
        return Err(Failure::usage(
            "--plot draws the scores against labels: with mesh ground truth give --bones",
        ));
    }
    let mut runs = Vec::new();
    for pred in preds {
        let (frames, mean) =
            protseg::report::score_meshes(pred, truth, bones).map_err(report_failure)?;
        if !quiet {
            let show = |x: Option<f64>| x.map_or("n/a".to_string(), |v| format!("{v:.3}"));
            let against_bones = mean.bones.as_ref().map_or(String::new(), |b| {
                format!("; against the bones {}", headline(b))
            });
            note!(
                "protseg eval: {}: {} frames, vertex consistency {} (lowest frame {}){against_bones}",
                pred.display(),
                frames.len(),
                show(mean.vertex_consistency),
                show(mean.vertex_consistency_min)
            );
        }
        runs.push((pred.clone(), frames, mean));
    }
    if let Some(path) = plot {
        let series: Vec<(String, Vec<FrameScores>)> = line_names(preds)
            .into_iter()
            .zip(
                runs.iter()
                    .map(|(_, f, _)| f.iter().filter_map(|s| s.bones.clone()).collect()),
            )
            .collect();
        protseg::report::plot_scores(&series, path).map_err(report_failure)?;
    }
    emit(&runs, out)
}

/// `protseg demo`: a synthetic walk, segmented, scored and drawn.
pub fn demo(out: &Path, force: bool, quiet: bool) -> Result<(), Failure> {
    use protseg::body::{Spec, generate};
    protseg::target::folder(out, force, "--out")?;
    let mut spec = Spec::new("walk");
    spec.height = 80;
    spec.frames = Some(24);
    if !quiet {
        note!(
            "protseg demo: a synthetic walk, {} frames at {} voxels of height",
            24,
            spec.height
        );
    }
    let walk = generate(&spec).map_err(|e| Failure::other(e.to_string()))?;
    let input = out.join("walk");
    protseg::voxel::fixture::write_fixture(&input, &walk.manifest, &walk.frames)?;
    let segmentation = out.join("segmentation");
    if force {
        protseg::run_dir::clear(&segmentation)?;
    }
    let plan = Config::default().check().map_err(|e| Failure::other(e.0))?;
    let bar = progress_bar(walk.frames.len(), quiet, "segment");
    let outcome = protseg::segment::segment(
        &input.join("frames"),
        &segmentation,
        &plan,
        false,
        &mut |done, _, summary| {
            bar.set_position(done as u64);
            bar.set_message(frame_message(summary));
        },
    )?;
    bar.finish_and_clear();
    let (frames, mean) = protseg::report::score(&segmentation, &input).map_err(report_failure)?;
    let scores = out.join("scores.json");
    // What `protseg eval --pred segmentation --truth walk -o scores.json` writes.
    let runs = [(segmentation.clone(), frames, mean)];
    emit(&runs, Some(&scores))?;
    let mean = &runs[0].2;
    let picture = out.join("demo.png");
    draw(&walk, &segmentation, &picture)?;
    let viewer = out.join("viewer.html");
    let options = protseg::viewer::Options {
        force,
        ..protseg::viewer::Options::default()
    };
    protseg::viewer::write_page(&segmentation, &viewer, &options, &mut |_, _| {})?;
    let seconds: f64 = outcome.frames.iter().map(|f| f.seconds.segmenting()).sum();
    let show = |x: Option<f64>| x.map_or("n/a".to_string(), |v| format!("{v:.3}"));
    let mut lines = Vec::new();
    lines.push(format!(
        "input (fixture with ground truth): {}",
        input.display()
    ));
    lines.push(format!(
        "segmentation:                      {}",
        segmentation.display()
    ));
    lines.push(format!(
        "scores:                            {}",
        scores.display()
    ));
    lines.push(format!(
        "picture:                           {}",
        picture.display()
    ));
    lines.push(format!(
        "viewer (open in a browser):        {}",
        viewer.display()
    ));
    lines.push(format!(
        "{} frames, {} voxels per frame, {:.2} s per frame",
        outcome.frames.len(),
        outcome.frames.first().map_or(0, |f| f.voxels),
        seconds / outcome.frames.len().max(1) as f64
    ));
    lines.push(format!(
        "consistency mean {} (min {}), coarsening {}, limbs segmentation {}, purity {}, ARI {}",
        show(mean.consistency),
        show(mean.consistency_min),
        show(mean.coarsening),
        show(mean.segmentation.get("limbs").copied()),
        show(mean.purity.get("limbs").copied()),
        show(mean.ari.get("limbs").copied()),
    ));
    lines.push(format!(
        "clusters {:.2} per frame for {} visible protrusions plus the torso; {} merge/split events",
        mean.clusters,
        show(mean.visible_protrusions),
        outcome.events.len()
    ));
    super::emit(&(lines.join("\n") + "\n"))
}

/// `protseg render`.
pub fn render(args: &RenderArgs) -> Result<(), Failure> {
    if !(args.fps.is_finite() && args.fps > 0.0) {
        return Err(Failure::usage(format!(
            "--fps {} must be positive",
            args.fps
        )));
    }
    if args.width == 0 || args.height == 0 {
        return Err(Failure::usage("--width and --height must be at least 1"));
    }
    let up = protseg::cli::up_axis(&args.up).map_err(Failure::usage)?;
    let options = protseg::pictures::Options {
        input: args.input.clone(),
        view: args.view.parse().map_err(Failure::usage)?,
        up,
        width: args.width,
        height: args.height,
        trajectories: args.trajectories,
        model: args.model,
        png: args.out.clone(),
        gif: args.gif.clone(),
        fps: args.fps,
        force: args.force,
    };
    if options.png.is_none() && options.gif.is_none() {
        return Err(Failure::usage(
            "nothing to write: give --out PNGDIR and/or --gif FILE",
        ));
    }
    let bar = progress_bar(0, args.quiet, "render");
    let done = protseg::pictures::render_run(&args.dir, &options, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    if !args.quiet {
        let axis = ["x", "y", "z"][done.up];
        note!(
            "protseg render: {} frames drawn with {axis} up",
            done.frames
        );
        if let Some(png) = &args.out {
            note!("  PNG: {}", png.display());
        }
        if let Some(gif) = &args.gif {
            note!("  GIF: {}", gif.display());
        }
    }
    Ok(())
}

/// `protseg export`.
pub fn export(args: &ExportArgs) -> Result<(), Failure> {
    let motion = args.poses.is_some()
        || args.angles.is_some()
        || args.angles_plot.is_some()
        || args.bvh.is_some();
    // Every motion request checked before anything is written or computed.
    let bvh_fps = if motion {
        check_motion_request(args)?
    } else {
        None
    };
    if let Some(out) = &args.out {
        let bar = progress_bar(0, args.quiet, "export");
        let written = protseg::export::ply(
            &args.dir,
            args.input.as_deref(),
            out,
            args.force,
            &mut |done, total| {
                bar.set_length(total as u64);
                bar.set_position(done as u64);
            },
        )?;
        bar.finish_and_clear();
        if !args.quiet {
            note!(
                "protseg export: {} labelled PLY files -> {}",
                written.len(),
                out.display()
            );
        }
    }
    if motion {
        export_motion(args, bvh_fps)?;
    }
    Ok(())
}

/// Refuses a motion request before any work: a bad --fps, a file the user has (never
/// replaced without --force), a BVH whose frame rate neither the input nor --fps gives.
/// Returns the BVH's frames per second when --bvh is asked.
fn check_motion_request(args: &ExportArgs) -> Result<Option<f64>, Failure> {
    if let Some(fps) = args.fps.filter(|f| !(f.is_finite() && *f > 0.0)) {
        return Err(Failure::usage(format!(
            "--fps {fps} must be a positive number"
        )));
    }
    for (path, flag) in [
        (&args.poses, "--poses"),
        (&args.angles, "--angles"),
        (&args.angles_plot, "--angles-plot"),
        (&args.bvh, "--bvh"),
    ] {
        if let Some(path) = path {
            protseg::target::file(path, args.force, flag)?;
        }
    }
    if args.bvh.is_none() {
        return Ok(None);
    }
    let input = protseg::export::RunFrames::open(&args.dir, args.input.as_deref())?.input;
    match args.fps.or_else(|| protseg::motion::frame_rate(&input)) {
        Some(fps) => Ok(Some(fps)),
        None => Err(Failure::usage(
            "the input does not say its frame rate: give the BVH's with --fps".to_string(),
        )),
    }
}

/// `protseg export --poses / --angles / --bvh`, the requests checked
/// ([`check_motion_request`]); `bvh_fps` the BVH's frames per second.
fn export_motion(args: &ExportArgs, bvh_fps: Option<f64>) -> Result<(), Failure> {
    use protseg::motion::{Motion, write_text};
    let bar = progress_bar(0, args.quiet, "motion");
    let motion = Motion::of(&args.dir, args.input.as_deref(), &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    // Every text made before any is written: an error leaves no file behind.
    let mut texts = Vec::new();
    if let Some(path) = &args.poses {
        texts.push((path, motion.poses_csv(), "--poses"));
    }
    if let Some(path) = &args.angles {
        texts.push((path, motion.angles_csv()?, "--angles"));
    }
    if let (Some(path), Some(fps)) = (&args.bvh, bvh_fps) {
        texts.push((path, motion.bvh(fps)?, "--bvh"));
    }
    if args.angles_plot.is_some() {
        motion.skeleton()?;
    }
    let mut written = Vec::new();
    for (path, text, flag) in texts {
        write_text(path, &text, args.force, flag)?;
        written.push(path);
    }
    if let Some(path) = &args.angles_plot {
        motion.plot_angles(path)?;
        written.push(path);
    }
    if !args.quiet {
        let names: Vec<String> = written.iter().map(|p| p.display().to_string()).collect();
        let left = motion
            .skeleton
            .as_ref()
            .map_or(&[][..], |s| &s.left_out[..]);
        let left = if left.is_empty() {
            String::new()
        } else {
            format!(
                " ({} parts not joined to it left out of the skeleton: {left:?})",
                left.len()
            )
        };
        let skeleton = match &motion.skeleton {
            Some(s) => format!(
                ", a skeleton of {} parts rooted at part {}",
                s.joints.len(),
                s.joints[0].id
            ),
            None => String::new(),
        };
        note!(
            "protseg export: {} frames{skeleton}{left} -> {}",
            motion.stems.len(),
            names.join(", ")
        );
    }
    Ok(())
}

/// `protseg view`.
pub fn view(args: &ViewArgs) -> Result<(), Failure> {
    let options = protseg::viewer::Options {
        input: args.input.clone(),
        max_points: args.max_points,
        up: protseg::cli::up_axis(&args.up).map_err(Failure::usage)?,
        force: args.force,
    };
    let bar = progress_bar(0, args.quiet, "view");
    let page = protseg::viewer::write_page(&args.dir, &args.out, &options, &mut |done, total| {
        bar.set_length(total as u64);
        bar.set_position(done as u64);
    })?;
    bar.finish_and_clear();
    if !args.quiet {
        let thinned = if page.thinned > 0 {
            format!(
                " ({} frames thinned to at most {} points: --max-points)",
                page.thinned, options.max_points
            )
        } else {
            String::new()
        };
        note!(
            "protseg view: {} frames, {} points{thinned}, {:.1} MB -> {}",
            page.frames,
            page.points,
            page.bytes as f64 / 1e6,
            args.out.display()
        );
    }
    Ok(())
}

/// `protseg classify train` and `protseg classify predict`.
pub fn classify(command: &ClassifyCommand) -> Result<(), Failure> {
    match command {
        ClassifyCommand::Train {
            labels,
            out,
            states,
            up,
            force,
        } => {
            let up = protseg::cli::up_axis(up).map_err(Failure::usage)?;
            if *states == 0 {
                return Err(Failure::usage("--states must be at least 1"));
            }
            let labels = protseg::actions::read_labels(labels)?;
            let options = protseg::action::classify::Options {
                states: *states,
                ..Default::default()
            };
            let model = protseg::actions::train(&labels, up, &options, out, *force)?;
            note!(
                "protseg classify: {} actions from {} runs -> {}",
                model.classifier.actions.len(),
                labels.len(),
                out.display()
            );
            Ok(())
        }
        ClassifyCommand::Predict { runs, model, up } => {
            let up = protseg::cli::up_axis(up).map_err(Failure::usage)?;
            let model = protseg::actions::read_model(model)?;
            let mut csv = String::from("run,action,score\n");
            for run in runs {
                let p = protseg::actions::predict(&model, run, up)?;
                csv += &format!("{},{},{:.6}\n", run.display(), p.action, p.score);
            }
            super::emit(&csv)
        }
    }
}

/// `protseg completions`: the script on standard output.
pub fn completions(shell: Shell) -> Result<(), Failure> {
    let shell = match shell {
        Shell::Bash => clap_complete::Shell::Bash,
        Shell::Zsh => clap_complete::Shell::Zsh,
        Shell::Fish => clap_complete::Shell::Fish,
    };
    let mut script = Vec::new();
    clap_complete::generate(shell, &mut protseg::cli::command(), "protseg", &mut script);
    super::emit(&String::from_utf8_lossy(&script))
}

/// The first, middle and last frames of the demo, front and side, coloured by cluster id.
fn draw(
    walk: &protseg::body::Generated,
    segmentation: &Path,
    picture: &Path,
) -> Result<(), Failure> {
    use protseg::render::{Camera, Image, View, Viewport, render};
    let n = walk.frames.len();
    let picks = [0, n / 2, n.saturating_sub(1)];
    let mut rows = Vec::new();
    for view in [View::FRONT, View::SIDE] {
        let camera = Camera::new(view, 2);
        let mut images = Vec::new();
        for &t in &picks {
            let stem = &walk.manifest.frames[t];
            let labels =
                npy::read_labels(&segmentation.join("labels").join(format!("{stem}.npy")))?;
            let points: Vec<[f64; 3]> = walk.frames[t]
                .points
                .iter()
                .map(|p| p.map(f64::from))
                .collect();
            let colours: Vec<_> = labels
                .iter()
                .map(|&l| protseg::voxel::palette::colour(l))
                .collect();
            let viewport = Viewport::fit(&camera, [points.as_slice()], 240, 320, 1.0);
            images.push(render(&points, &colours, &camera, &viewport));
        }
        rows.push(Image::row(&images, 8));
    }
    let png = Image::column(&rows, 8)
        .to_png()
        .map_err(|e| Failure::other(e.to_string()))?;
    write_atomic(picture, &png)?;
    Ok(())
}
