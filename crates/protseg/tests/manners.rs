//! The command's manners: short flags, negative numbers, options checked before any frame
//! runs, one overwrite rule, what a folder scan leaves out, `--voxel-size` with points, help
//! and exit codes, completions; and the two new writers, `export --ply` and `view`.
#![allow(clippy::unwrap_used)]

mod common;

use common::{protseg, stderr};
use std::path::{Path, PathBuf};
use std::process::Output;

fn scratch(name: &str) -> PathBuf {
    common::scratch("manners", name)
}

/// Runs the command, which must refuse with status 2 and a message holding `message`.
fn refused(args: &[&str], message: &str) -> Output {
    let o = protseg(args);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
    assert!(stderr(&o).contains(message), "{args:?}: {}", stderr(&o));
    o
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// The first `n` frames of the walk fixture in a folder of their own.
fn walk_frames(n: usize, dir: &Path) -> PathBuf {
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    let from = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/walk/frames");
    for i in 0..n {
        let name = format!("{i:04}.npy");
        std::fs::copy(from.join(&name), frames.join(&name)).unwrap();
    }
    frames
}

/// A finished run of the first `n` walk frames, with its stick model.
fn walk_run(n: usize, dir: &Path) -> (PathBuf, PathBuf) {
    let frames = walk_frames(n, dir);
    let run = dir.join("run");
    let o = protseg(&["segment", s(&frames), "-o", s(&run), "-q", "--model"]);
    assert!(o.status.success(), "{}", stderr(&o));
    (frames, run)
}

fn entries(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .map(|d| {
            d.map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
                .collect()
        })
        .unwrap_or_default();
    names.sort();
    names
}

#[test]
fn short_flags_negative_numbers_and_verbose_lines() {
    let dir = scratch("short");
    let frames = walk_frames(2, &dir);
    let run = dir.join("run");
    let o = protseg(&["segment", s(&frames), "-o", s(&run), "-j", "1", "-v"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("1/2 frame 0000"), "{}", stderr(&o));
    assert!(stderr(&o).contains("2/2 frame 0001"), "{}", stderr(&o));
    // A negative angle without `=`.
    let gif = dir.join("a.gif");
    let o = protseg(&[
        "render",
        s(&run),
        "--gif",
        s(&gif),
        "--view",
        "-30,10",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // A negative number reaches the check that refuses it, not clap's "unexpected argument".
    let r2 = dir.join("r2");
    refused(
        &["segment", s(&frames), "-o", s(&r2), "--reg", "-1"],
        "--reg -1 must be positive",
    );
}

#[test]
fn every_option_is_checked_before_any_frame_runs() {
    let dir = scratch("early");
    let frames = walk_frames(2, &dir);
    for (args, message) in [
        (vec!["--eigenvectors", "0"], "constant eigenvector"),
        (vec!["--eigenvectors", "2,2"], "twice"),
        (vec!["--dims", "0"], "--dims"),
        (vec!["--max-points", "1"], "--max-points"),
        (vec!["--persistence", "0"], "--persistence"),
        (vec!["--extremity-reach", "1.5"], "--extremity-reach"),
        (vec!["--threads", "0"], "--threads"),
        (vec!["--neighbors", "many"], "--neighbors"),
    ] {
        let out = dir.join("out");
        let mut a = vec!["segment", s(&frames), "-o", s(&out)];
        a.extend(&args);
        let o = protseg(&a);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {}", stderr(&o));
        assert!(stderr(&o).contains(message), "{args:?}: {}", stderr(&o));
        assert!(!out.exists(), "{args:?}: nothing may be written");
    }
    // `embed` checks the same options the same way, before reading the frame.
    let out = dir.join("embed");
    let o = protseg(&[
        "embed",
        s(&frames.join("0000.npy")),
        "-o",
        s(&out),
        "--eigenvectors",
        "0",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("constant eigenvector"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

#[test]
fn every_writer_refuses_a_non_empty_target_unless_forced() {
    let dir = scratch("overwrite");
    let frames = walk_frames(2, &dir);
    let truth = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/walk");
    // A folder with the user's own file is not a run folder.
    let mine = dir.join("mine");
    std::fs::create_dir_all(&mine).unwrap();
    std::fs::write(mine.join("notes.txt"), "mine").unwrap();
    let o = protseg(&["segment", s(&frames), "-o", s(&mine), "-q"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("not empty") && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
    // A previous run is replaced with --force, and the user's file stays.
    let o = protseg(&["segment", s(&frames), "-o", s(&mine), "-q", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = protseg(&[
        "segment",
        s(&frames),
        "-o",
        s(&mine),
        "-q",
        "--force",
        "--neighbors",
        "12",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read_to_string(mine.join("notes.txt")).unwrap(),
        "mine"
    );
    let summary = std::fs::read_to_string(mine.join("summary.json")).unwrap();
    assert!(summary.contains("\"neighbors\": 12"), "{summary}");
    // eval --out and --plot, on a run of the whole fixture.
    let run = dir.join("whole");
    let manifest = truth.join("manifest.json");
    let o = protseg(&["segment", s(&manifest), "-o", s(&run), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    for flag in ["--out", "--plot"] {
        let target = dir.join(format!("target{flag}"));
        std::fs::write(&target, "mine").unwrap();
        let mut args = vec![
            "eval",
            "--pred",
            s(&run),
            "--truth",
            s(&truth),
            flag,
            s(&target),
        ];
        refused(&args, "the file exists: choose another");
        assert_eq!(std::fs::read_to_string(&target).unwrap(), "mine");
        args.push("--force");
        let o = protseg(&args);
        assert!(o.status.success(), "{flag}: {}", stderr(&o));
        assert_ne!(std::fs::read(&target).unwrap(), b"mine");
    }
    // export, view, demo, embed.
    let cases: Vec<(Vec<String>, PathBuf)> = vec![
        (
            vec!["export".into(), s(&run).into(), "--ply".into()],
            dir.join("ply"),
        ),
        (
            vec!["view".into(), s(&run).into(), "-o".into()],
            dir.join("page.html"),
        ),
        (
            vec!["demo".into(), "-q".into(), "-o".into()],
            dir.join("demo"),
        ),
        (
            vec![
                "embed".into(),
                s(&frames.join("0000.npy")).into(),
                "-o".into(),
            ],
            dir.join("embedding"),
        ),
    ];
    for (args, target) in cases {
        let is_file = target.extension().is_some();
        if is_file {
            std::fs::write(&target, "mine").unwrap();
        } else {
            std::fs::create_dir_all(&target).unwrap();
            std::fs::write(target.join("embedding.npy"), "mine").unwrap();
        }
        let mut a: Vec<&str> = args.iter().map(String::as_str).collect();
        a.push(s(&target));
        let o = protseg(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}: {}", stderr(&o));
        assert!(stderr(&o).contains("--force"), "{a:?}: {}", stderr(&o));
        a.push("--force");
        let o = protseg(&a);
        assert!(o.status.success(), "{a:?}: {}", stderr(&o));
    }
}

#[test]
fn a_folder_scan_says_what_it_left_out_and_points_refuse_a_voxel_size() {
    let dir = scratch("scan");
    let frames = walk_frames(3, &dir);
    std::fs::write(frames.join("extra.xyz"), "0 0 0\n").unwrap();
    std::fs::write(frames.join("README"), "notes").unwrap();
    let o = protseg(&["segment", s(&frames), "-o", s(&dir.join("run"))]);
    assert!(o.status.success(), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("2 of the files"), "{e}");
    assert!(
        e.contains("extra.xyz: a .xyz frame, and the folder's frames are .npy"),
        "{e}"
    );
    assert!(e.contains("README: not a frame format"), "{e}");
    refused(
        &[
            "segment",
            s(&frames),
            "-o",
            s(&dir.join("r2")),
            "--voxel-size",
            "0.5",
        ],
        "drop --voxel-size",
    );
    assert!(!dir.join("r2").exists());
    refused(
        &[
            "embed",
            s(&frames.join("0000.npy")),
            "-o",
            s(&dir.join("e")),
            "--voxel-size",
            "0.5",
        ],
        "drop --voxel-size",
    );
    refused(
        &["info", s(&frames.join("0000.npy")), "--voxel-size", "0.5"],
        "drop --voxel-size",
    );
}

#[test]
fn errors_say_what_to_change() {
    let dir = scratch("words");
    let tiny = dir.join("tiny");
    std::fs::create_dir_all(&tiny).unwrap();
    let xyz: String = (0..9)
        .map(|i| format!("{i} {} {}\n", i % 2, i % 3))
        .collect();
    std::fs::write(tiny.join("f.xyz"), xyz).unwrap();
    let o = protseg(&[
        "segment",
        s(&tiny),
        "-o",
        s(&dir.join("o")),
        "--neighbors",
        "22",
    ]);
    assert_eq!(o.status.code(), Some(2), "bad input");
    let e = stderr(&o);
    assert!(
        e.contains("has at most 9 points") && e.contains("--neighbors, at most 8"),
        "{e}"
    );
}

#[test]
fn help_is_short_with_h_and_long_with_help_and_gives_the_exit_codes() {
    let short = stdout(&protseg(&["segment", "-h"]));
    let long = stdout(&protseg(&["segment", "--help"]));
    assert!(
        short.len() * 3 < long.len() * 2,
        "{} vs {}",
        short.len(),
        long.len()
    );
    assert!(long.contains("section 4.4.1"));
    let top = stdout(&protseg(&["--help"]));
    assert!(top.contains("Exit status: 0 done; 1 failed"), "{top}");
    for text in [&short, &long, &top] {
        assert!(!text.contains(".md") && !text.contains("docs/"), "{text}");
    }
}

#[test]
fn completions_for_bash_zsh_and_fish() {
    for shell in ["bash", "zsh", "fish"] {
        let o = protseg(&["completions", shell]);
        assert!(o.status.success(), "{shell}");
        let text = stdout(&o);
        for word in ["segment", "export", "view", "max-points"] {
            assert!(text.contains(word), "{shell}: {word}");
        }
    }
    let o = protseg(&["completions", "tcsh"]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn export_writes_a_labelled_ply_per_frame_with_one_colour_per_id() {
    let dir = scratch("export");
    let (frames, run) = walk_run(3, &dir);
    let ply = dir.join("ply");
    let o = protseg(&["export", s(&run), "-o", s(&ply), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(entries(&ply), ["0000.ply", "0001.ply", "0002.ply"]);
    // Read back with our own PLY reader: the frame's points, in order, at float precision.
    let mut colour_of = std::collections::BTreeMap::new();
    for stem in ["0000", "0001", "0002"] {
        let back = protseg::voxel::frame::read_frame(
            &ply.join(format!("{stem}.ply")),
            &protseg::voxel::frame::ReadOptions::default(),
        )
        .unwrap();
        let points = protseg::voxel::frame::read_frame(
            &frames.join(format!("{stem}.npy")),
            &protseg::voxel::frame::ReadOptions::default(),
        )
        .unwrap()
        .points;
        assert_eq!(back.points.len(), points.len());
        for (a, b) in back.points.iter().zip(&points) {
            for k in 0..3 {
                assert!((a[k] - b[k]).abs() <= 1e-5 * b[k].abs().max(1.0));
            }
        }
        let labels =
            protseg::voxel::npy::read_labels(&run.join("labels").join(format!("{stem}.npy")))
                .unwrap();
        for &l in &labels {
            let c = protseg::voxel::palette::colour(l);
            assert_eq!(*colour_of.entry(l).or_insert(c), c);
        }
    }
    // The shortcut on segment writes the same files.
    let ply2 = dir.join("ply2");
    let o = protseg(&[
        "segment",
        s(&frames),
        "-o",
        s(&dir.join("run2")),
        "-q",
        "--model",
        "--ply",
        s(&ply2),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    for stem in ["0000", "0001", "0002"] {
        let name = format!("{stem}.ply");
        assert_eq!(
            std::fs::read(ply.join(&name)).unwrap(),
            std::fs::read(ply2.join(&name)).unwrap()
        );
    }
}

#[test]
fn view_writes_one_page_with_everything_inlined() {
    let dir = scratch("view");
    let (_, run) = walk_run(3, &dir);
    let page = dir.join("viewer.html");
    let o = protseg(&["view", s(&run), "-o", s(&page)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("3 frames"), "{}", stderr(&o));
    let html = std::fs::read_to_string(&page).unwrap();
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(!html.contains("/*PROTSEG_DATA*/"));
    // No network: nothing is loaded from elsewhere.
    for word in ["http://", "https://", "src=\"", "<link"] {
        assert!(!html.contains(word), "{word}");
    }
    let start = html.find("id=\"protseg-data\">").unwrap() + "id=\"protseg-data\">".len();
    let end = start + html[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&html[start..end]).unwrap();
    assert_eq!(data["frames"].as_array().unwrap().len(), 3);
    assert_eq!(data["up"], 2, "the walk fixture is z-up");
    assert!(data["model"].as_array().is_some_and(|m| m.len() == 3));
    // Thinned on request.
    let small = dir.join("small.html");
    let o = protseg(&["view", s(&run), "-o", s(&small), "--max-points", "500"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("thinned"), "{}", stderr(&o));
    assert!(std::fs::metadata(&small).unwrap().len() < std::fs::metadata(&page).unwrap().len());
}

#[test]
fn export_of_the_motion_refuses_bad_requests_before_writing_anything() {
    let dir = scratch("export-motion");
    let (_, run) = walk_run(3, &dir);
    // Nothing asked for.
    let o = protseg(&["export", s(&run)]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    // No frame rate: the frames are a plain folder.
    let bvh = dir.join("walk.bvh");
    let poses = dir.join("poses.csv");
    let o = protseg(&["export", s(&run), "--bvh", s(&bvh), "--poses", s(&poses)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--fps"), "{}", stderr(&o));
    assert!(!bvh.exists() && !poses.exists(), "nothing written");
    let o = protseg(&["export", s(&run), "--bvh", s(&bvh), "--fps", "0"]);
    assert_eq!(o.status.code(), Some(2));
    // Given one, every file is written; an existing one is kept without --force.
    let o = protseg(&[
        "export",
        s(&run),
        "--bvh",
        s(&bvh),
        "--poses",
        s(&poses),
        "--fps",
        "25",
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = std::fs::read_to_string(&bvh).unwrap();
    assert!(text.starts_with("HIERARCHY\nROOT part_"));
    assert!(text.contains("Frames: 3\nFrame Time: 0.040000\n"));
    let plot = dir.join("angles.png");
    let o = protseg(&["export", s(&run), "--angles-plot", s(&plot), "-q"]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read(&plot).unwrap().starts_with(b"\x89PNG"));
    let before = std::fs::read(&poses).unwrap();
    let o = protseg(&["export", s(&run), "--poses", s(&poses)]);
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read(&poses).unwrap(), before);
    // The motion's requests are checked before the PLY files are written, too.
    let ply = dir.join("ply");
    let o = protseg(&["export", s(&run), "-o", s(&ply), "--poses", s(&poses)]);
    assert_eq!(o.status.code(), Some(2));
    assert!(!ply.exists(), "no PLY folder for a refused request");
    let o = protseg(&[
        "export",
        s(&run),
        "-o",
        s(&ply),
        "--bvh",
        s(&bvh),
        "--force",
    ]);
    assert_eq!(o.status.code(), Some(2), "no frame rate");
    assert!(!ply.exists(), "no PLY folder for a refused request");
}
