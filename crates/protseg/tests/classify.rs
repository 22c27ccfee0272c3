//! `protseg classify`: trained on the first half of four fixtures' runs, it names the action
//! of their second halves; bad labels and models are clear errors.
#![allow(clippy::unwrap_used)]

mod common;

use common::{protseg, stderr};
use std::path::{Path, PathBuf};

/// Segments frames `range` of fixture `name` into `dir/run-NAME-TAG`.
fn run(name: &str, range: std::ops::Range<usize>, tag: &str, dir: &Path) -> PathBuf {
    let frames = dir.join(format!("in-{name}-{tag}"));
    std::fs::create_dir_all(&frames).unwrap();
    let from = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../fixtures")
        .join(name)
        .join("frames");
    for i in range {
        let file = format!("{i:04}.npy");
        std::fs::copy(from.join(&file), frames.join(&file)).unwrap();
    }
    let out = dir.join(format!("run-{name}-{tag}"));
    let o = protseg(&[
        "segment",
        frames.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "-q",
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    out
}

#[test]
fn trained_on_first_halves_it_names_the_second_halves() {
    let dir = common::scratch("classify", "halves");
    let actions = ["walk", "wave", "clap", "jumping-jack"];
    let mut labels = String::from("run,action\n");
    let mut tests = Vec::new();
    for a in actions {
        run(a, 0..10, "a", &dir);
        labels += &format!("run-{a}-a,{a}\n");
        tests.push(run(a, 10..20, "b", &dir));
    }
    std::fs::write(dir.join("labels.csv"), labels).unwrap();
    let model = dir.join("model.json");
    let labels = dir.join("labels.csv");
    let (l, m) = (labels.to_str().unwrap(), model.to_str().unwrap());
    let o = protseg(&["classify", "train", "--labels", l, "-o", m, "--up", "z"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let mut args = vec!["classify", "predict", "--model", m, "--up", "z"];
    args.extend(tests.iter().map(|t| t.to_str().unwrap()));
    let o = protseg(&args);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = String::from_utf8_lossy(&o.stdout).into_owned();
    let mut lines = out.lines();
    assert_eq!(lines.next(), Some("run,action,score"));
    for (line, want) in lines.zip(actions) {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields.len(), 3, "{line}");
        assert_eq!(fields[1], want, "{out}");
        assert!(fields[2].parse::<f64>().is_ok_and(f64::is_finite), "{line}");
    }
    // The model is not overwritten without --force; bad files are clear errors.
    let o = protseg(&["classify", "train", "--labels", l, "-o", m, "--up", "z"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "path,label\nrun-walk-a,walk\n").unwrap();
    let b = dir.join("m2.json");
    let o = protseg(&[
        "classify",
        "train",
        "--labels",
        bad.to_str().unwrap(),
        "-o",
        b.to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("run,action"), "{}", stderr(&o));
    let o = protseg(&[
        "classify",
        "predict",
        "--model",
        l,
        tests[0].to_str().unwrap(),
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(
        stderr(&o).contains("not a protseg action model"),
        "{}",
        stderr(&o)
    );
    // A model damaged by hand (a transition row gone) is refused before any scoring.
    let mut damaged: serde_json::Value =
        serde_json::from_slice(&std::fs::read(&model).unwrap()).unwrap();
    damaged["classifier"]["actions"][0][1]["trans"]
        .as_array_mut()
        .unwrap()
        .pop();
    let d = dir.join("damaged.json");
    std::fs::write(&d, serde_json::to_vec(&damaged).unwrap()).unwrap();
    let t = tests[0].to_str().unwrap();
    let o = protseg(&["classify", "predict", "--model", d.to_str().unwrap(), t]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("damaged"), "{}", stderr(&o));
}
