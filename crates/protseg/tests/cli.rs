//! The `protseg` command as docs/usage.md and docs/outputs.md describe it: segment, eval, demo,
//! resume, configuration files and bad input.
#![allow(clippy::unwrap_used)]

mod common;

use common::{protseg, stderr};
use std::path::{Path, PathBuf};
use std::process::Command;

fn scratch(name: &str) -> PathBuf {
    common::scratch("cli", name)
}

fn fixture(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The first `n` frames of a fixture, as a directory of its own.
fn first_frames(name: &str, n: usize, dir: &Path) -> PathBuf {
    let frames = dir.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    let m = json(&fixture(name).join("manifest.json"));
    for stem in m["frames"].as_array().unwrap().iter().take(n) {
        let stem = stem.as_str().unwrap();
        let from = fixture(name).join("frames").join(format!("{stem}.npy"));
        std::fs::copy(from, frames.join(format!("{stem}.npy"))).unwrap();
    }
    frames
}

#[test]
fn segment_then_eval_as_written_in_the_contracts() {
    let dir = scratch("segment-eval");
    let out = dir.join("out");
    let input = fixture("wave").join("frames");
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let manifest = json(&fixture("wave").join("manifest.json"));
    let stems = manifest["frames"].as_array().unwrap();
    for stem in stems {
        let p = out
            .join("labels")
            .join(format!("{}.npy", stem.as_str().unwrap()));
        assert!(p.exists(), "{}", p.display());
    }
    let csv = std::fs::read_to_string(out.join("trajectories.csv")).unwrap();
    assert!(csv.starts_with("frame,cluster,x,y,z,voxels\n"));
    assert!(csv.lines().count() > stems.len());
    assert!(json(&out.join("events.json")).is_array());
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["frames"].as_array().unwrap().len(), stems.len());
    assert!(summary["version"].is_string());
    assert!(summary["parameters"]["k"].is_u64());
    // The input's files, and no fallback on a clean fixture (but the key is there to say so).
    assert_eq!(summary["files"].as_array().unwrap().len(), stems.len());
    assert_eq!(summary["warnings"], 0);
    assert_eq!(summary["frames"][0]["warnings"], serde_json::json!([]));
    assert!(!out.join("progress.json").exists());
    assert!(!out.join("progress-frames.jsonl").exists());

    let o = protseg(&[
        "eval",
        "--pred",
        out.to_str().unwrap(),
        "--truth",
        fixture("wave").to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let scores: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(scores["frames"].as_array().unwrap().len(), stems.len());
    let first = &scores["frames"][0];
    for key in [
        "coarsening",
        "consistency",
        "clusters",
        "unassigned",
        "visible_protrusions",
    ] {
        assert!(!first[key].is_null(), "{key}");
    }
    assert!(first["segmentation"]["limbs"].is_f64());
    assert!(first["purity"]["limbs"].is_f64());
    // The paper's range for a motion where nothing touches (tests/tests/track.rs).
    assert!(scores["mean"]["consistency"].as_f64().unwrap() >= 0.95);
    assert!(scores["mean"]["consistency_min"].is_f64());

    // Several segmentations at once, drawn.
    let png = dir.join("scores.png");
    let o = protseg(&[
        "eval",
        "--pred",
        out.to_str().unwrap(),
        "--pred",
        out.to_str().unwrap(),
        "--truth",
        fixture("wave").to_str().unwrap(),
        "--plot",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let both: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(both["runs"].as_array().unwrap().len(), 2);
    assert!(std::fs::read(&png).unwrap().starts_with(b"\x89PNG"));

    // A second run into the same directory is refused, nothing is overwritten.
    let before = std::fs::read(out.join("summary.json")).unwrap();
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("previous run"), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--resume",
    ]);
    assert_eq!(o.status.code(), Some(0), "a finished run: nothing to do");
    assert!(stderr(&o).contains("finished"), "{}", stderr(&o));
    assert_eq!(std::fs::read(out.join("summary.json")).unwrap(), before);
}

fn files_of(out: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files = Vec::new();
    for name in ["trajectories.csv", "events.json", "model.json"] {
        files.push((name.to_string(), std::fs::read(out.join(name)).unwrap()));
    }
    for dir in ["labels", "ellipsoids"] {
        let mut paths: Vec<_> = std::fs::read_dir(out.join(dir))
            .unwrap()
            .map(|e| e.unwrap().path())
            .collect();
        paths.sort();
        for p in paths {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            files.push((format!("{dir}/{name}"), std::fs::read(p).unwrap()));
        }
    }
    files
}

#[test]
fn an_interrupted_run_resumes_to_the_same_outputs() {
    let dir = scratch("resume");
    let input = first_frames("clap", 6, &dir);
    let whole = dir.join("whole");
    let config = protseg::config::Config {
        model: true,
        ..Default::default()
    };
    protseg::segment::segment(
        &input,
        &whole,
        &config.check().unwrap(),
        false,
        &mut |_, _, _| {},
    )
    .unwrap();

    // Interrupted after the third frame: progress.json records it, no summary exists.
    let cut = dir.join("cut");
    let interrupted = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let _ = protseg::segment::segment(
            &input,
            &cut,
            &config.check().unwrap(),
            false,
            &mut |done, _, _| {
                assert!(done < 4, "interrupted");
            },
        );
    }));
    assert!(interrupted.is_err());
    assert!(cut.join("progress.json").exists());
    assert!(!cut.join("summary.json").exists());
    // As if killed after a frame's journal line but before progress.json counted it, and then
    // again in the middle of the next line: both lines are dropped on resume.
    let journal = cut.join("progress-frames.jsonl");
    let text = std::fs::read_to_string(&journal).unwrap();
    assert_eq!(text.lines().count(), 3, "one line per frame done");
    let last = text.lines().last().unwrap().to_string();
    std::fs::write(
        &journal,
        format!("{text}{last}\n{}", &last[..last.len() / 2]),
    )
    .unwrap();
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        cut.to_str().unwrap(),
    ]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "a new run over an interrupted one is refused"
    );
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        cut.to_str().unwrap(),
        "--resume",
        "--quiet",
        "--model",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    // Compared by name and equality only: a failure must not print megabytes of bytes.
    let (a, b) = (files_of(&cut), files_of(&whole));
    assert_eq!(a.len(), b.len());
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs after --resume");
    }
    let summary = json(&cut.join("summary.json"));
    assert_eq!(summary["frames"].as_array().unwrap().len(), 6);
}

#[test]
fn a_run_killed_at_random_moments_resumes_to_the_same_bytes() {
    let dir = scratch("kill");
    let input = first_frames("clap", 8, &dir);
    let whole = dir.join("whole");
    let run = |out: &Path, resume: bool| {
        let mut c = Command::new(env!("CARGO_BIN_EXE_protseg"));
        c.args([
            "segment",
            input.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        c.args(["--quiet", "--model"]);
        if resume {
            c.arg("--resume");
        }
        c.stdout(std::process::Stdio::null())
            .stderr(std::process::Stdio::null());
        c
    };
    assert!(run(&whole, false).status().unwrap().success());

    // SIGKILL (`Child::kill` on Unix) after a pseudo-random delay, then resume, until a run
    // ends by itself. The delays come from a fixed linear congruential sequence.
    let cut = dir.join("cut");
    let mut state: u64 = 0x9e37_79b9_7f4a_7c15;
    let (mut kills, mut finished) = (0, false);
    for attempt in 0..40 {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1);
        let delay = 50 + (state >> 33) % 400;
        // Killed after writing its summary, a run has finished: `--resume` says so and stops.
        if cut.join("summary.json").exists() {
            finished = true;
            break;
        }
        let mut child = run(&cut, attempt > 0).spawn().unwrap();
        std::thread::sleep(std::time::Duration::from_millis(delay));
        if let Some(status) = child.try_wait().unwrap() {
            assert!(status.success(), "attempt {attempt} failed: {status}");
            finished = true;
            break;
        }
        child.kill().unwrap();
        let status = child.wait().unwrap();
        if status.success() {
            finished = true;
            break;
        }
        kills += 1;
    }
    if !finished {
        assert!(run(&cut, true).status().unwrap().success());
    }
    assert!(kills >= 2, "only {kills} runs were killed before the end");
    let (a, b) = (files_of(&cut), files_of(&whole));
    let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
    assert_eq!(
        names(&a),
        names(&b),
        "the same files, no temporary one left"
    );
    for ((name, x), (_, y)) in a.iter().zip(&b) {
        assert!(x == y, "{name} differs after {kills} kills and resumes");
    }
    let leftovers: Vec<_> = std::fs::read_dir(&cut)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().ends_with(".tmp"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
}

#[test]
fn a_run_killed_before_its_first_record_starts_clean() {
    // Killed after its first journal line and a temporary file, before any progress.json
    // (the record now comes first, but an older run, or a hand, may leave this): both a new
    // run and a resume over it start from frame 0 and write what an uninterrupted run does.
    let dir = scratch("killed-first");
    let input = first_frames("clap", 3, &dir);
    let run = |out: &Path, extra: &[&str]| {
        let mut args = vec!["segment", input.to_str().unwrap(), "--out"];
        args.extend([out.to_str().unwrap(), "--quiet", "--model"]);
        args.extend(extra);
        let o = protseg(&args);
        assert!(o.status.success(), "{}", stderr(&o));
    };
    let whole = dir.join("whole");
    run(&whole, &[]);
    for extra in [&[][..], &["--resume"][..]] {
        let cut = dir.join(format!("cut{}", extra.len()));
        std::fs::create_dir_all(cut.join("labels")).unwrap();
        std::fs::write(
            cut.join("progress-frames.jsonl"),
            "{\"summary\": 1}\n{\"sum",
        )
        .unwrap();
        std::fs::write(cut.join("labels/.0000.npy.4242.tmp"), b"half").unwrap();
        run(&cut, extra);
        let (a, b) = (files_of(&cut), files_of(&whole));
        let names = |f: &[(String, Vec<u8>)]| f.iter().map(|x| x.0.clone()).collect::<Vec<_>>();
        assert_eq!(names(&a), names(&b));
        assert!(
            a.iter().zip(&b).all(|(x, y)| x.1 == y.1),
            "{extra:?}: other bytes"
        );
        assert!(!cut.join("progress-frames.jsonl").exists());
        let summary = json(&cut.join("summary.json"));
        assert_eq!(summary["frames"].as_array().unwrap().len(), 3);
    }
}

#[test]
fn resume_refuses_other_frames_and_other_options_naming_them() {
    let dir = scratch("resume-other");
    let input = first_frames("walk", 4, &dir);
    let out = dir.join("out");
    // Interrupted in its third frame: frames 0000 and 0001 are done.
    let interrupted = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let config = protseg::config::Config::default();
        let _ = protseg::segment::segment(
            &input,
            &out,
            &config.check().unwrap(),
            false,
            &mut |done, _, _| {
                assert!(done < 3, "interrupted");
            },
        );
    }));
    assert!(interrupted.is_err());
    let resume = |extra: &[&str]| {
        let mut args = vec!["segment", input.to_str().unwrap(), "--out"];
        args.extend([out.to_str().unwrap(), "--resume", "--quiet"]);
        args.extend(extra);
        protseg(&args)
    };
    let o = resume(&["--neighbors", "11"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("neighbors"), "{}", stderr(&o));

    // Another sequence under the same frame names: frame 0001 now holds wave's voxels.
    let frame = input.join("0001.npy");
    let kept = std::fs::read(&frame).unwrap();
    std::fs::copy(fixture("wave").join("frames/0001.npy"), &frame).unwrap();
    let o = resume(&[]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("frame 0001"), "{}", stderr(&o));
    assert!(stderr(&o).contains("another input"), "{}", stderr(&o));
    // The same size, other bytes.
    let mut changed = kept.clone();
    *changed.last_mut().unwrap() ^= 1;
    std::fs::write(&frame, &changed).unwrap();
    let o = resume(&[]);
    assert!(stderr(&o).contains("other content"), "{}", stderr(&o));
    // Fewer frames than were done.
    std::fs::write(&frame, &kept).unwrap();
    let moved = dir.join("moved");
    std::fs::create_dir_all(&moved).unwrap();
    for stem in ["0001", "0002", "0003"] {
        let name = format!("{stem}.npy");
        std::fs::rename(input.join(&name), moved.join(&name)).unwrap();
    }
    let o = resume(&[]);
    assert!(
        stderr(&o).contains("2 frames were segmented, and 1 are given now"),
        "{}",
        stderr(&o)
    );
    // The frames done are the same, and one not yet done is another (mended, say): only the
    // frames done are compared, so the run resumes and finishes on the frames given now.
    for stem in ["0001", "0002", "0003"] {
        let name = format!("{stem}.npy");
        std::fs::rename(moved.join(&name), input.join(&name)).unwrap();
    }
    std::fs::copy(
        fixture("walk").join("frames/0005.npy"),
        input.join("0003.npy"),
    )
    .unwrap();
    let o = resume(&[]);
    assert!(o.status.success(), "{}", stderr(&o));
    let summary = json(&out.join("summary.json"));
    assert_eq!(summary["frames"].as_array().unwrap().len(), 4);
    // Finished: a resume with the same frames and options has nothing to do (status 0); with
    // other options it says what differs (status 2).
    let o = resume(&[]);
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(stderr(&o).contains("nothing to resume"), "{}", stderr(&o));
    let o = resume(&["--neighbors", "11"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("other options"), "{}", stderr(&o));
}

#[test]
fn a_config_file_sets_every_option_and_flags_win() {
    let dir = scratch("config");
    let input = first_frames("walk", 2, &dir);
    let config = dir.join("run.toml");
    std::fs::write(
        &config,
        "neighbors = 14\ndims = 3\nseed = 7\nmethod = \"lle-klines\"\npropagation = \"extend\"\npersistence = 3\nthreads = 1\nquiet = true\nmodel = true\nmax-points = \"all\"\nextremity-reach = 0.2\n",
    )
    .unwrap();
    let out = dir.join("out");
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--dims",
        "4",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "quiet from the file: {}", stderr(&o));
    let p = &json(&out.join("summary.json"))["parameters"];
    assert_eq!(p["k"], 14);
    assert_eq!(p["eigenvectors"], serde_json::json!([1, 2, 3, 4]));
    assert_eq!(p["config"]["method"], "lle-klines");
    assert_eq!(p["config"]["propagation"], "extend");
    assert_eq!(p["config"]["persistence"], 3);
    assert_eq!(p["config"]["seed"], 7);
    assert_eq!(p["config"]["model"], true);
    assert!(out.join("model.json").exists());
    assert_eq!(p["config"]["max-points"], "all");
    assert_eq!(p["config"]["extremity-reach"], 0.2);
    let frames = json(&out.join("summary.json"))["frames"].clone();
    assert_eq!(frames[0]["sampled"], frames[0]["voxels"]);

    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        dir.join("other").to_str().unwrap(),
        "--max-points",
        "1",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--max-points"), "{}", stderr(&o));

    std::fs::write(&config, "neighbours = 14\n").unwrap();
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        dir.join("other").to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("run.toml"), "{}", stderr(&o));
    assert!(stderr(&o).contains("neighbours"), "{}", stderr(&o));
}

#[test]
fn the_printed_configuration_is_what_config_reads_back() {
    let dir = scratch("print-config");
    let file = dir.join("run.toml");
    std::fs::write(
        &file,
        "neighbors = 14\nmethod = \"lle-kwise\"\nthreads = 1\n",
    )
    .unwrap();
    let o = protseg(&[
        "segment",
        "--print-config",
        "--config",
        file.to_str().unwrap(),
        "--persistence",
        "3",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let printed = String::from_utf8(o.stdout).unwrap();
    assert!(printed.contains("neighbors = 14\n"), "{printed}");
    assert!(printed.contains("method = \"lle-kwise\"\n"), "{printed}");
    assert!(printed.contains("persistence = 3\n"), "{printed}");
    assert!(printed.contains("max-points = 25000\n"), "{printed}");
    // Read back, it prints itself.
    let again = dir.join("printed.toml");
    std::fs::write(&again, &printed).unwrap();
    let o = protseg(&[
        "segment",
        "--print-config",
        "--config",
        again.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(String::from_utf8(o.stdout).unwrap(), printed);
}

#[test]
fn old_spellings_still_work_with_a_warning() {
    let dir = scratch("aliases");
    let file = dir.join("run.toml");
    std::fs::write(&file, "clustering = \"kwise\"\n").unwrap();
    for args in [
        vec!["--clustering", "kwise"],
        vec!["--config", file.to_str().unwrap()],
    ] {
        let mut all = vec!["segment", "--print-config"];
        all.extend(args);
        let o = protseg(&all);
        assert!(o.status.success(), "{}", stderr(&o));
        assert!(String::from_utf8_lossy(&o.stdout).contains("method = \"lle-kwise\"\n"));
        assert!(stderr(&o).contains("deprecated"), "{}", stderr(&o));
    }
    let o = protseg(&[
        "segment",
        "--print-config",
        "--method",
        "em",
        "--clustering",
        "kwise",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

#[test]
fn a_run_directory_of_another_format_is_refused_with_what_to_do() {
    let dir = scratch("format");
    let input = first_frames("walk", 2, &dir);
    let out = dir.join("out");
    std::fs::create_dir_all(&out).unwrap();
    // An interrupted run written by an earlier protseg: no "format" key.
    std::fs::write(
        out.join("progress.json"),
        r#"{"config": {}, "input": "x", "stems": [], "state": {}, "frames": []}"#,
    )
    .unwrap();
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--resume",
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("format 1"), "{}", stderr(&o));
    assert!(stderr(&o).contains("new --out"), "{}", stderr(&o));
}

#[test]
fn a_closed_pipe_a_full_disk_and_an_unwritable_folder() {
    use std::io::Read;
    let dir = scratch("outputs");
    let input = fixture("wave").join("frames");
    let run = dir.join("run");
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        run.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let truth = fixture("wave");
    // Five copies of the scores: more than a pipe's buffer (64 KiB), so the writer meets the
    // closed pipe while it still has bytes to write.
    let mut args = vec!["eval", "-q", "--truth", truth.to_str().unwrap()];
    for _ in 0..5 {
        args.extend(["--pred", run.to_str().unwrap()]);
    }
    let mut child = Command::new(env!("CARGO_BIN_EXE_protseg"))
        .args(&args)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut first = [0u8; 1];
    child.stdout.take().unwrap().read_exact(&mut first).unwrap(); // then dropped: `| head -c 1`
    let o = child.wait_with_output().unwrap();
    assert_eq!(first, *b"{");
    assert_eq!(o.status.code(), Some(0), "{}", stderr(&o));
    assert!(o.stderr.is_empty(), "{}", stderr(&o));

    // A closed standard error (`2>&1 | head` once the reader is gone): the outcome's status,
    // not a panic. Here a usage error, status 2, told to nobody.
    let (reader, writer) = std::io::pipe().unwrap();
    drop(reader); // closed before the command starts: its first message meets EPIPE
    let status = Command::new(env!("CARGO_BIN_EXE_protseg"))
        .args(["eval", "--truth", truth.to_str().unwrap(), "--pred"])
        .arg(dir.join("no-such-run"))
        .stderr(writer)
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(2));

    // A full disk: one line, status 1.
    let full = std::fs::File::create("/dev/full").unwrap();
    let o = Command::new(env!("CARGO_BIN_EXE_protseg"))
        .args(&args)
        .stdout(full)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
    assert!(stderr(&o).contains("No space left"), "{}", stderr(&o));
    let o = protseg(&["eval", "--truth", truth.to_str().unwrap(), "--pred"]);
    assert_eq!(o.status.code(), Some(2), "a usage error stays status 2");

    // A folder that cannot be written (under a file: root may write anywhere else): one line,
    // status 1, and nothing of the input touched.
    let file = dir.join("a-file");
    std::fs::write(&file, "kept").unwrap();
    for out in [file.join("run"), file.join("scores.json")] {
        let o = if out.ends_with("run") {
            protseg(&[
                "segment",
                input.to_str().unwrap(),
                "--out",
                out.to_str().unwrap(),
            ])
        } else {
            let mut a = args[..6].to_vec();
            a.extend(["--out", out.to_str().unwrap()]);
            protseg(&a)
        };
        assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
        assert_eq!(stderr(&o).lines().count(), 1, "{}", stderr(&o));
        assert!(stderr(&o).contains("cannot write"), "{}", stderr(&o));
    }
    assert_eq!(std::fs::read(&file).unwrap(), b"kept");
}

#[test]
fn bad_input_is_a_clear_error() {
    let dir = scratch("bad");
    // A truncated frame file: found before the first frame runs (status 2, the file named),
    // and no run folder is left to block the retry.
    let input = first_frames("walk", 3, &dir);
    let last = input.join("0002.npy");
    let bytes = std::fs::read(&last).unwrap();
    std::fs::write(&last, &bytes[..bytes.len() / 2]).unwrap();
    let out = dir.join("out");
    let segment = |input: &Path, out: &Path| {
        protseg(&[
            "segment",
            input.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let o = segment(&input, &out);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("0002.npy"), "{}", stderr(&o));
    assert!(!out.exists(), "a run that wrote no frame leaves no folder");
    std::fs::write(&last, &bytes).unwrap();
    let o = segment(&input, &out);
    assert!(o.status.success(), "the retry: {}", stderr(&o));

    // A frame that cannot be written stops the run: the frames done are kept, the error says
    // so, and --resume continues once the cause is gone.
    let stopped = dir.join("stopped");
    std::fs::create_dir_all(stopped.join("labels/0002.npy")).unwrap();
    let o = segment(&input, &stopped);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let e = stderr(&o);
    assert!(e.contains("frames 0000 to 0001 are kept"), "{e}");
    assert!(e.contains("--resume continues from frame 0002"), "{e}");
    std::fs::remove_dir(stopped.join("labels/0002.npy")).unwrap();
    let mut args = vec!["segment", input.to_str().unwrap(), "--out"];
    args.extend([stopped.to_str().unwrap(), "--resume", "-q"]);
    let o = protseg(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(stopped.join("labels/0002.npy")).unwrap(),
        std::fs::read(out.join("labels/0002.npy")).unwrap()
    );

    // A run folder given as frames: the frames it was made from are named.
    let o = segment(&out, &dir.join("again"));
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("it was made from"), "{}", stderr(&o));

    // An empty directory.
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    let o = protseg(&[
        "segment",
        empty.to_str().unwrap(),
        "--out",
        dir.join("o2").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));

    // Frames all too small to embed: bad input (status 2) before anything is written, in the
    // user's own count.
    let tiny = dir.join("tiny");
    std::fs::create_dir_all(&tiny).unwrap();
    for i in 0..2 {
        std::fs::write(
            tiny.join(format!("f{i}.xyz")),
            "0 0 0\n1 0 0\n0 1 0\n1 1 1\n",
        )
        .unwrap();
    }
    let out = dir.join("o3");
    let o = protseg(&[
        "segment",
        tiny.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("every frame has at most 4 points, too few to segment"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());

    // Frames of points the method cannot embed (collinear) fail one by one; when all fail,
    // status 2, the reason, and nothing kept.
    let line = dir.join("line");
    std::fs::create_dir_all(&line).unwrap();
    let xyz: String = (0..40).map(|i| format!("{i} 0 0\n")).collect();
    for i in 0..2 {
        std::fs::write(line.join(format!("f{i}.xyz")), &xyz).unwrap();
    }
    let o = segment(&line, &out);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("no frame could be segmented"),
        "{}",
        stderr(&o)
    );
    assert!(stderr(&o).contains("nothing was kept"), "{}", stderr(&o));
    assert!(!out.exists());

    // Labels that do not match the truth.
    let out = dir.join("wave");
    let o = segment(&first_frames("wave", 2, &dir.join("wave-frames")), &out);
    assert!(o.status.success(), "{}", stderr(&o));
    let o = protseg(&[
        "eval",
        "--pred",
        out.to_str().unwrap(),
        "--truth",
        fixture("walk").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("missing") || stderr(&o).contains("labels for"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn demo_runs_with_no_input() {
    let dir = scratch("demo");
    let out = dir.join("demo");
    let o = protseg(&["demo", "--out", out.to_str().unwrap(), "--quiet"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(text.contains("consistency mean"), "{text}");
    // The README shows what the demo prints: its scores and counts must be today's (the
    // seconds per frame vary from machine to machine and are not compared).
    let readme =
        std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("../../README.md"))
            .unwrap();
    for line in text.lines().filter(|l| !l.contains(" s per frame")) {
        if line.starts_with("consistency") || line.starts_with("clusters") {
            assert!(
                readme.contains(line),
                "README lacks the demo's line: {line}"
            );
        }
    }
    for f in [
        "demo.png",
        "scores.json",
        "segmentation/summary.json",
        "walk/manifest.json",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let o = protseg(&["demo", "--out", out.to_str().unwrap()]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "a second demo over the first is refused"
    );
}

#[test]
fn the_competing_methods_write_the_same_outputs() {
    let dir = scratch("methods");
    let input = first_frames("wave", 3, &dir);
    for method in ["em", "isomap"] {
        let out = dir.join(method);
        let o = protseg(&[
            "segment",
            input.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
            "--method",
            method,
            "--quiet",
        ]);
        assert!(o.status.success(), "{method}: {}", stderr(&o));
        let summary = json(&out.join("summary.json"));
        assert_eq!(summary["parameters"]["config"]["method"], method);
        assert_eq!(summary["failed_frames"], 0, "{method}");
        for stem in ["0000", "0001", "0002"] {
            assert!(out.join(format!("labels/{stem}.npy")).exists());
        }
        let csv = std::fs::read_to_string(out.join("trajectories.csv")).unwrap();
        assert!(csv.lines().count() > 3, "{method}");
    }
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        dir.join("bad").to_str().unwrap(),
        "--method",
        "gmm",
    ]);
    assert_eq!(o.status.code(), Some(2));
}

#[test]
fn render_draws_every_frame_and_an_animation_without_overwriting() {
    let dir = scratch("render");
    let input = first_frames("walk", 4, &dir);
    let out = dir.join("out");
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--model",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let model = json(&out.join("model.json"));
    let frames = model["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 4);
    for f in frames {
        let parts = f["parts"].as_array().unwrap().len();
        assert!(parts >= 2, "{f}");
        assert_eq!(
            f["joints"].as_array().unwrap().len(),
            parts - 1,
            "one tree: {f}"
        );
        let stem = f["frame"].as_str().unwrap();
        let mesh =
            protseg::voxel::frame::read_mesh(&out.join("ellipsoids").join(format!("{stem}.obj")))
                .unwrap();
        assert_eq!(mesh.triangles.len(), 320 * parts);
        let ply =
            protseg::voxel::frame::read_mesh(&out.join("ellipsoids").join(format!("{stem}.ply")))
                .unwrap();
        assert_eq!(ply, mesh);
    }

    let pngs = dir.join("png");
    let gif = dir.join("walk.gif");
    let args = [
        "render",
        out.to_str().unwrap(),
        "--out",
        pngs.to_str().unwrap(),
        "--gif",
        gif.to_str().unwrap(),
        "--view",
        "30,20",
        "--trajectories",
        "--model",
        "--width",
        "200",
        "--height",
        "160",
        "--quiet",
    ];
    let o = protseg(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut names: Vec<_> = std::fs::read_dir(&pngs)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert_eq!(names, ["0000.png", "0001.png", "0002.png", "0003.png"]);
    let png = std::fs::read(pngs.join("0000.png")).unwrap();
    assert!(png.starts_with(b"\x89PNG"));
    assert_eq!(u32::from_be_bytes(png[16..20].try_into().unwrap()), 200);
    let bytes = std::fs::read(&gif).unwrap();
    assert!(bytes.starts_with(b"GIF89a"));
    assert_eq!(u16::from_le_bytes([bytes[6], bytes[7]]), 200);

    // Nothing is overwritten unless asked.
    let o = protseg(&args);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("not empty") && stderr(&o).contains("--force"),
        "{}",
        stderr(&o)
    );
    assert_eq!(std::fs::read(&gif).unwrap(), bytes);
    let mut forced = args.to_vec();
    forced.push("--force");
    let o = protseg(&forced);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(
        std::fs::read(&gif).unwrap(),
        bytes,
        "the same drawing again"
    );

    // A run without --model has no stick model to draw; bad views and axes are refused.
    let plain = dir.join("plain");
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--out",
        plain.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let other = dir.join("other.gif");
    for (extra, message) in [
        (vec!["--model"], "--model"),
        (vec!["--view", "back"], "view"),
        (vec!["--up", "w"], "--up"),
    ] {
        let mut a = vec![
            "render",
            plain.to_str().unwrap(),
            "--gif",
            other.to_str().unwrap(),
        ];
        a.extend(extra);
        let o = protseg(&a);
        assert_eq!(o.status.code(), Some(2), "{a:?}");
        assert!(stderr(&o).contains(message), "{a:?}: {}", stderr(&o));
    }
    assert!(!other.exists());
    let o = protseg(&[
        "render",
        dir.to_str().unwrap(),
        "--gif",
        other.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("summary.json"), "{}", stderr(&o));
}

#[test]
fn eval_against_meshes_with_vertex_correspondence_and_bones() {
    let Some(data) =
        protseg_tests::shared_data("eval_against_meshes_with_vertex_correspondence_and_bones")
    else {
        return;
    };
    let data = data.join("horse-gallop");
    let dir = scratch("eval-meshes");
    let input = data.join("000[1-3].obj");
    let out = dir.join("out");
    let o = protseg(&[
        "segment",
        input.to_str().unwrap(),
        "--voxel-size",
        "0.05",
        "--out",
        out.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bones = data.join("ssd-10-bones.txt");
    let scores = dir.join("scores.json");
    let plot = dir.join("scores.png");
    let o = protseg(&[
        "eval",
        "--pred",
        out.to_str().unwrap(),
        "--truth",
        input.to_str().unwrap(),
        "--bones",
        bones.to_str().unwrap(),
        "--out",
        scores.to_str().unwrap(),
        "--plot",
        plot.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let j = json(&scores);
    let frames = j["frames"].as_array().unwrap();
    assert_eq!(frames.len(), 3);
    assert_eq!(frames[0]["vertex_consistency"], 1.0);
    assert!(frames[1]["bones"]["purity"]["bones"].is_f64(), "{j}");
    assert!(j["mean"]["vertex_consistency"].is_f64());
    assert!(std::fs::read(&plot).unwrap().starts_with(b"\x89PNG"));
    // A plot needs labels to score against; a fixture needs no --bones.
    let o = protseg(&[
        "eval",
        "--pred",
        out.to_str().unwrap(),
        "--truth",
        input.to_str().unwrap(),
        "--plot",
        dir.join("x.png").to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    let o = protseg(&[
        "eval",
        "--pred",
        out.to_str().unwrap(),
        "--truth",
        fixture("wave").to_str().unwrap(),
        "--bones",
        bones.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}
