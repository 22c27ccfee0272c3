//! Quality floors: the defaults on every committed fixture, the corrupted walk, the first
//! sequences of the validation set (generated here, never tuned on) and two motions with every
//! 4th frame kept, scored against their ground truth. Each floor sits just under the figure
//! measured when it was set, so a change that loses quality fails like one that breaks
//! correctness.
//!
//! The figures (mean consistency, its lowest frame, coarsening) are printed on every run:
//! `cargo test -p protseg-tests --test floors -- --nocapture`, the command that measured the
//! floors below (each the measured figure less 0.01, rounded down to the hundredth).
//!
//! A floor that went down was lowered with a measured reason, written beside it: the refit's
//! two Gaussians per part (`docs/experiments/2026-12-18-boundary-refit.md`) raised the mean
//! consistency and coarsening of both sets and cost these sequences what is noted.
#![allow(clippy::unwrap_used, clippy::print_stderr)]

use protseg::config::Config;
use protseg::eval::MeanScores;
use std::path::{Path, PathBuf};

/// A sequence's floors: mean consistency, lowest frame's consistency, mean coarsening.
struct Floor {
    name: &'static str,
    consistency: f64,
    lowest: f64,
    coarsening: f64,
}

const fn floor(name: &'static str, consistency: f64, lowest: f64, coarsening: f64) -> Floor {
    Floor {
        name,
        consistency,
        lowest,
        coarsening,
    }
}

/// The committed fixtures (64 voxels of height, 20 frames), measured with the defaults.
const COMMITTED: [Floor; 10] = [
    floor("walk", 0.98, 0.98, 0.96),
    // Consistency lowered from 0.99 and coarsening from 0.97: measured 0.996 (0.996), 0.976,
    // against 1.000 (0.999), 0.980 before the refit's two Gaussians per part (which raised
    // both sets' means: docs/experiments/2026-12-18-boundary-refit.md).
    floor("wave", 0.98, 0.98, 0.96),
    // Lowered from 0.98, 0.98: measured 0.986 (0.978), against 0.995 (0.989) before the two
    // Gaussians per part (coarsening 0.978 to 0.985).
    floor("jumping-jack", 0.97, 0.96, 0.97),
    floor("surf", 0.98, 0.98, 0.97),
    // Lowest frame and coarsening lowered from 0.96, 0.96: measured 0.959, 0.968, against
    // 0.975, 0.979 before the two Gaussians per part (the hands' contact).
    floor("clap", 0.98, 0.94, 0.95),
    floor("arm-to-torso", 0.98, 0.98, 0.96),
    floor("wake-up", 0.98, 0.98, 0.96),
    // Lowest frame lowered from 0.93: measured 0.918 (mean 0.982, coarsening 0.966) once the
    // first frame's thick core goes to one part (the palm, which the embedding cut in two),
    // which raised the real sequences' consistency by 0.06 to 0.33
    // (docs/experiments/2026-12-21-thick-core.md).
    floor("hand", 0.98, 0.91, 0.96),
    floor("quadruped", 0.98, 0.97, 0.97),
    floor("walk-corrupted", 0.97, 0.96, 0.96),
];

/// The first [`protseg_body::VALIDATION_IN_TESTS`] sequences of the validation set, in its
/// order, measured with the defaults.
const VALIDATION: [Floor; protseg_body::VALIDATION_IN_TESTS] = [
    floor("walk-h96-yup-every2", 0.98, 0.98, 0.97),
    floor("wave-h48-zup-every3", 0.98, 0.98, 0.96),
    // Lowest frame lowered from 0.90: measured 0.853, against 0.904 before the two Gaussians
    // per part (the hands' contact; the mean 0.982 to 0.980, coarsening 0.969 to 0.975).
    floor("clap-h80-yup-every2", 0.97, 0.84, 0.96),
    floor("jumping-jack-h56-yup-every3", 0.96, 0.89, 0.97),
    floor("arm-to-torso-h72-zup-every2", 0.98, 0.98, 0.97),
    floor("quadruped-h72-yup-every2", 0.98, 0.97, 0.97),
];

/// Two motions with every 4th frame kept (64 voxels of height, the motion's own length):
/// four times the motion between frames, where a swung limb lands far from where it was.
const FOUR_TIMES: [Floor; 2] = [
    floor("jumping-jack-every-4th", 0.96, 0.93, 0.96),
    floor("wave-every-4th", 0.97, 0.91, 0.96),
];

fn scratch(name: &str) -> PathBuf {
    let dir = scratch_of(name);
    let _ = std::fs::remove_dir_all(&dir);
    dir
}

/// Segments the fixture in `dir` with the defaults and scores it; the run is left in
/// `scratch(name)`.
fn measure(dir: &Path, name: &str) -> MeanScores {
    let out = scratch(name);
    protseg::segment::segment(
        &dir.join("frames"),
        &out,
        &Config::default().check().unwrap(),
        false,
        &mut |_, _, _| {},
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"));
    let (_, mean) = protseg::report::score(&out, dir).unwrap_or_else(|e| panic!("{name}: {e}"));
    mean
}

/// Checks every floor, after printing every figure, so that one run shows them all.
fn check(measured: &[(&Floor, MeanScores)]) {
    let mut failures = Vec::new();
    for (f, m) in measured {
        let (c, lowest, coarsening) = (
            m.consistency.unwrap_or(0.0),
            m.consistency_min.unwrap_or(0.0),
            m.coarsening.unwrap_or(0.0),
        );
        eprintln!(
            "floors: {:<28} consistency {c:.3} (floor {:.2}), lowest {lowest:.3} ({:.2}), coarsening {coarsening:.3} ({:.2})",
            f.name, f.consistency, f.lowest, f.coarsening
        );
        for (what, value, min) in [
            ("consistency", c, f.consistency),
            ("lowest frame", lowest, f.lowest),
            ("coarsening", coarsening, f.coarsening),
        ] {
            if value < min {
                failures.push(format!(
                    "{}: {what} {value:.3} below its floor {min:.2}",
                    f.name
                ));
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

#[test]
fn the_defaults_hold_their_floors_on_the_committed_fixtures() {
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures");
    let measured: Vec<_> = COMMITTED
        .iter()
        .map(|f| (f, measure(&fixtures.join(f.name), f.name)))
        .collect();
    check(&measured);
    for name in ["clap", "arm-to-torso"] {
        check_contacts(&fixtures.join(name), name);
    }
}

/// The frames in which the run of `name` reports a contact are those in which the ground
/// truth sees fewer protrusions than at the first frame (two hands joined, an arm against
/// the torso), to within a frame at either end.
fn check_contacts(dir: &Path, name: &str) {
    let read = |path: PathBuf| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap()
    };
    let visible: Vec<u64> = read(dir.join("manifest.json"))["visible_protrusions"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap())
        .collect();
    let truth: Vec<bool> = visible.iter().map(|&v| v < visible[0]).collect();
    let mut seen = vec![false; visible.len()];
    for c in read(scratch_of(name).join("contacts.json"))
        .as_array()
        .unwrap()
    {
        let (first, last) = (c["first"].as_u64().unwrap(), c["last"].as_u64().unwrap());
        (first..=last).for_each(|t| seen[t as usize] = true);
    }
    let frames = |v: &[bool]| (0..v.len()).filter(|&t| v[t]).collect::<Vec<_>>();
    let (want, got) = (frames(&truth), frames(&seen));
    eprintln!("contacts: {name:<28} truth in frames {want:?}, reported in {got:?}");
    let ends = |f: &[usize]| (f.first().copied(), f.last().copied());
    let ((w0, w1), (g0, g1)) = (ends(&want), ends(&got));
    let near = |a: Option<usize>, b: Option<usize>| match (a, b) {
        (Some(a), Some(b)) => a.abs_diff(b) <= 1,
        _ => false,
    };
    assert!(
        near(w0, g0) && near(w1, g1) && got.len() + 2 >= want.len(),
        "{name}: contacts reported in frames {got:?}, the truth's in {want:?}"
    );
}

/// Where [`measure`] left the run of `name`.
fn scratch_of(name: &str) -> PathBuf {
    Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("floors")
        .join(name)
}

#[test]
fn the_defaults_hold_their_floors_on_the_validation_set() {
    let set = protseg_body::validation_set();
    let mut measured = Vec::new();
    for (f, (name, spec)) in VALIDATION.iter().zip(&set) {
        assert_eq!(f.name, name, "the floors follow the validation set's order");
        let seq = protseg_body::generate(spec).unwrap_or_else(|e| panic!("{name}: {e}"));
        let dir = scratch(&format!("{name}-fixture"));
        protseg::voxel::fixture::write_fixture(&dir, &seq.manifest, &seq.frames).unwrap();
        measured.push((f, measure(&dir, name)));
    }
    check(&measured);
}

#[test]
fn the_defaults_hold_their_floors_with_four_times_the_motion() {
    let mut measured = Vec::new();
    for f in &FOUR_TIMES {
        let mut spec = protseg_body::Spec::new(f.name.trim_end_matches("-every-4th"));
        spec.height = 64;
        spec.every = 4;
        let seq = protseg_body::generate(&spec).unwrap_or_else(|e| panic!("{}: {e}", f.name));
        let dir = scratch(&format!("{}-fixture", f.name));
        protseg::voxel::fixture::write_fixture(&dir, &seq.manifest, &seq.frames).unwrap();
        measured.push((f, measure(&dir, f.name)));
    }
    check(&measured);
}
