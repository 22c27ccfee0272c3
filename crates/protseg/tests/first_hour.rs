//! What a new user meets in a first hour: the README's quick start run as written, its results
//! table checked against the reports it cites, and the rough edges of a first run (a fixture
//! folder as input, mixed folders, too few points or neighbours, eval's output, the help, the
//! licence and citation files).
#![allow(clippy::unwrap_used)]

mod common;

use common::{protseg, stderr};
use std::path::{Path, PathBuf};

fn scratch(name: &str) -> PathBuf {
    common::scratch("first-hour", name)
}

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn readme() -> String {
    std::fs::read_to_string(root().join("README.md")).unwrap()
}

/// The text of the README's section `## title`, up to the next section.
fn section(text: &str, title: &str) -> String {
    let start = text
        .find(&format!("## {title}\n"))
        .unwrap_or_else(|| panic!("README lacks '## {title}'"));
    let end = text[start + 3..]
        .find("\n## ")
        .map_or(text.len(), |e| start + 3 + e);
    text[start..end].to_string()
}

/// The lines of the first ```sh block of `text`, comments dropped.
fn sh_lines(text: &str) -> Vec<String> {
    let start = text.find("```sh\n").unwrap() + 6;
    let end = start + text[start..].find("```").unwrap();
    text[start..end]
        .lines()
        .map(|l| l.split('#').next().unwrap().trim().to_string())
        .filter(|l| !l.is_empty())
        .collect()
}

#[test]
fn the_readme_quick_start_runs_as_written() {
    let dir = scratch("quick-start");
    std::os::unix::fs::symlink(root().join("fixtures"), dir.join("fixtures")).unwrap();
    let lines = sh_lines(&section(&readme(), "Quick start on your own frames"));
    assert!(lines.len() >= 4, "segment, eval, view, export: {lines:?}");
    for line in &lines {
        let words: Vec<&str> = line.split_whitespace().collect();
        assert_eq!(words[0], "protseg", "{line}");
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_protseg"))
            .args(&words[1..])
            .current_dir(&dir)
            .output()
            .unwrap();
        assert!(o.status.success(), "{line}: {}", stderr(&o));
    }
    assert_eq!(
        std::fs::read_dir(dir.join("walk-run/labels"))
            .unwrap()
            .count(),
        20
    );
    assert_eq!(std::fs::read_dir(dir.join("walk-ply")).unwrap().count(), 20);
    assert!(dir.join("walk.html").is_file());
    let scores: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("walk-scores.json")).unwrap()).unwrap();
    assert!(scores["mean"]["consistency"].as_f64().unwrap() > 0.98);
    // The install lines are the ones the issue of a first hour asks for.
    let install = sh_lines(&section(&readme(), "Install")).join("\n");
    assert!(install.contains("cargo install --locked --path crates/protseg"));
    assert!(install.contains("pip install crates/protseg-py"));
}

/// The cells of the Markdown table rows of `text` that start with `| first`.
fn rows<'a>(text: &'a str, first: &str) -> Vec<Vec<&'a str>> {
    text.lines()
        .filter(|l| l.starts_with(&format!("| {first}")))
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .collect()
}

#[test]
fn the_readme_results_are_those_of_the_reports() {
    let text = section(&readme(), "Results");
    let results = std::fs::read_to_string(root().join("docs/results.md")).unwrap();
    let real = std::fs::read_to_string(root().join("docs/real.md")).unwrap();
    // Synthetic: "N of M" per method, from results.md's side-by-side counts, whose cells are
    // "wins (wins on coarsening)" for the tuning set, then the validation set.
    let wins = |method: &str, column: usize| -> String {
        let row = rows(&results, method)
            .into_iter()
            .find(|r| r[0] == method && r.len() == 3)
            .unwrap_or_else(|| panic!("results.md has no count for {method}"));
        row[column].split(' ').next().unwrap().to_string()
    };
    for (row, column, total) in [
        ("synthetic bodies, 9 motions", 1, 9),
        ("synthetic bodies, 11", 2, 11),
    ] {
        let cells = &rows(&text, row)[0];
        for (cell, method) in cells[2..5].iter().zip(["lle-transfer", "transfer", "em"]) {
            assert_eq!(
                *cell,
                format!("{} of {total}", wins(method, column)),
                "{row}, {method}"
            );
        }
    }
    // Real: every 3rd frame at 64 voxels, consistency against the bones (crane: vertex
    // consistency), from real.md's table.
    let mut checked = 0;
    for cells in rows(&text, "")
        .into_iter()
        .filter(|c| c[5].contains("real.md"))
    {
        let sequence = cells[0].split(' ').next().unwrap();
        for (cell, method) in cells[2..5].iter().zip(["lle-transfer", "transfer", "em"]) {
            let line = rows(&real, "")
                .into_iter()
                .find(|r| {
                    r.len() > 10
                        && r[1] == sequence
                        && r[2] == "64"
                        && r[3] == "3"
                        && r[6] == method
                })
                .unwrap_or_else(|| panic!("real.md has no {sequence} {method} row"));
            let figure = if line[7] == "-" { line[11] } else { line[7] };
            assert_eq!(*cell, figure, "{sequence}, {method}");
            checked += 1;
        }
    }
    assert_eq!(checked, 12, "four real sequences, three methods each");
}

#[test]
fn a_fixture_folder_segments_as_its_frames_do() {
    let dir = scratch("fixture-folder");
    let walk = root().join("fixtures/walk");
    for (input, out) in [(walk.clone(), "a"), (walk.join("frames"), "b")] {
        let o = protseg(&[
            "segment",
            input.to_str().unwrap(),
            "-o",
            dir.join(out).to_str().unwrap(),
            "-q",
        ]);
        assert!(o.status.success(), "{}", stderr(&o));
    }
    for stem in ["0000", "0019"] {
        let read = |run: &str| {
            std::fs::read(dir.join(run).join("labels").join(format!("{stem}.npy"))).unwrap()
        };
        assert_eq!(read("a"), read("b"), "frame {stem}");
    }
}

#[test]
fn a_folder_of_two_formats_is_refused_and_a_glob_names_one() {
    let dir = scratch("mixed");
    let mixed = dir.join("mixed");
    std::fs::create_dir_all(&mixed).unwrap();
    let frames = root().join("fixtures/walk/frames");
    for (i, stem) in ["0000", "0001"].iter().enumerate() {
        std::fs::copy(
            frames.join(format!("{stem}.npy")),
            mixed.join(format!("{stem}.npy")),
        )
        .unwrap();
        let points = protseg::voxel::npy::read_points(&frames.join(format!("{stem}.npy"))).unwrap();
        let text: String = points
            .iter()
            .map(|p| format!("{} {} {}\n", p[0], p[1], p[2]))
            .collect();
        std::fs::write(mixed.join(format!("{}.xyz", 2 + i)), &text).unwrap();
    }
    let out = dir.join("run");
    let o = protseg(&[
        "segment",
        mixed.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("2 formats (2 .npy, 2 .xyz)"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
    let glob = mixed.join("*.npy");
    let o = protseg(&[
        "segment",
        glob.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert_eq!(std::fs::read_dir(out.join("labels")).unwrap().count(), 2);
}

#[test]
fn too_few_neighbours_or_points_are_bad_input_with_the_users_counts() {
    let dir = scratch("too-few");
    let frames = root().join("fixtures/walk/frames");
    let segment = |extra: &[&str], out: &str| {
        let mut args = vec!["segment", frames.to_str().unwrap(), "-o"];
        let out = dir.join(out);
        let out = out.to_str().unwrap().to_string();
        args.push(&out);
        args.extend(extra);
        (protseg(&args), PathBuf::from(out))
    };
    for k in ["1", "2", "4"] {
        let (o, out) = segment(&["--neighbors", k], &format!("k{k}"));
        assert_eq!(o.status.code(), Some(2), "{k}: {}", stderr(&o));
        assert!(
            stderr(&o).contains("too few for an embedding of 4 dimensions"),
            "{}",
            stderr(&o)
        );
        assert!(stderr(&o).contains("at least 5"), "{}", stderr(&o));
        assert!(!out.exists());
    }
    let (o, _) = segment(
        &["--neighbors", "3", "--dims", "2", "--print-config"],
        "k3d2",
    );
    assert!(
        o.status.success(),
        "more neighbours than dimensions: {}",
        stderr(&o)
    );
    let (o, out) = segment(&["--neighbors", "5000"], "k5000");
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("at most 2659 points, too few for 5000 neighbours"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists());
}

#[test]
fn eval_has_one_shape_a_summary_line_and_says_what_truth_is() {
    let dir = scratch("eval");
    let run = dir.join("run");
    let walk = root().join("fixtures/walk");
    let o = protseg(&[
        "segment",
        walk.to_str().unwrap(),
        "-o",
        run.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let eval = |preds: usize, truth: &Path| {
        let mut args = vec![
            "eval".to_string(),
            "--truth".into(),
            truth.display().to_string(),
        ];
        for _ in 0..preds {
            args.extend(["--pred".into(), run.display().to_string()]);
        }
        let args: Vec<&str> = args.iter().map(String::as_str).collect();
        protseg(&args)
    };
    let one = eval(1, &walk);
    assert_eq!(
        eval(1, &walk).stdout,
        one.stdout,
        "the same bytes every time"
    );
    let two = eval(2, &walk.join("frames"));
    let parse = |o: &std::process::Output| -> serde_json::Value {
        serde_json::from_slice(&o.stdout).unwrap()
    };
    let (a, b) = (parse(&one), parse(&two));
    let keys = |v: &serde_json::Value| v.as_object().unwrap().keys().cloned().collect::<Vec<_>>();
    assert_eq!(keys(&a), keys(&b), "one shape for one run and for two");
    assert_eq!(a["runs"].as_array().unwrap().len(), 1);
    assert_eq!(b["runs"].as_array().unwrap().len(), 2);
    assert_eq!(
        a["mean"], a["runs"][0]["mean"],
        "the top level is the first run's"
    );
    assert_eq!(a["mean"], b["mean"], "a fixture's frames/ is the fixture");
    let line = stderr(&one);
    assert_eq!(line.lines().count(), 1, "{line}");
    assert!(line.contains("consistency 0.99"), "{line}");
    let o = eval(1, &dir);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("a fixture folder (manifest.json, frames/, truth/"),
        "{}",
        stderr(&o)
    );
    let help = String::from_utf8_lossy(&protseg(&["eval", "--help"]).stdout).into_owned();
    for score in [
        "consistency:",
        "coarsening:",
        "purity, ari, nmi",
        "vertex_consistency",
    ] {
        assert!(help.contains(score), "eval --help defines {score}");
    }
}

#[test]
fn short_help_is_one_line_per_option_and_shows_what_is_required() {
    let commands = [
        "segment", "embed", "eval", "render", "export", "view", "info", "demo",
    ];
    for command in commands {
        let help = String::from_utf8_lossy(&protseg(&[command, "-h"]).stdout).into_owned();
        let options = help.split("Options:\n").nth(1).unwrap();
        for line in options.lines().filter(|l| !l.is_empty()) {
            assert!(
                line.trim_start().starts_with('-'),
                "{command} -h: a wrapped line: {line}"
            );
        }
    }
    let segment = String::from_utf8_lossy(&protseg(&["segment", "-h"]).stdout).into_owned();
    assert!(
        segment.contains("protseg segment [OPTIONS] <INPUT> --out <DIR>"),
        "{segment}"
    );
    let export = String::from_utf8_lossy(&protseg(&["export", "-h"]).stdout).into_owned();
    assert!(export.contains("-o, --out <DIR>"), "{export}");
    let dims = |command: &str| {
        let help = String::from_utf8_lossy(&protseg(&[command, "-h"]).stdout).into_owned();
        help.lines()
            .find(|l| l.contains("--dims"))
            .map(|l| l.split("[default: ").nth(1).unwrap().to_string())
    };
    assert_eq!(dims("embed"), dims("segment"), "one default for --dims");
}

#[test]
fn the_licence_and_the_citation_are_there() {
    let read = |name: &str| std::fs::read_to_string(root().join(name)).unwrap();
    assert!(read("LICENSE-MIT").contains("Permission is hereby granted"));
    assert!(read("LICENSE-APACHE").contains("Apache License"));
    let cff = read("CITATION.cff");
    assert!(cff.starts_with("cff-version: 1.2.0"));
    assert!(cff.contains("preferred-citation:") && cff.contains("Cuzzolin"));
    let manifest = read("Cargo.toml");
    assert!(manifest.contains("license = \"MIT OR Apache-2.0\""));
}
