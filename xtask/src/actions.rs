//! `cargo xtask actions`: the action datasets ([`protseg_body::action_set`]: a tuning and a
//! validation set of 216 sequences each), segmented by protseg's defaults, and the action
//! classifiers on each kind of features (positions, joint angles, both): cross-validated on
//! each set, folds leaving one body out (so the test bodies, and every test seed, are never
//! seen in training), and trained on one set and tested on the other. The "Action
//! recognition" section of docs/results.md, which `cargo xtask experiments` writes too.

use anyhow::{Context, Result, bail};
use protseg::action::classify::{Classifier, Options, nearest_neighbour};
use protseg::action::features::{DIM, Kind, Observation, features_of};
use protseg_body::actions::HEIGHT;
use protseg_body::{ActionSpec, Generated, Set, action_set, generate};
use rayon::prelude::*;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The options of `cargo xtask actions`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The report whose "Action recognition" section is rewritten (plots beside it, in
    /// results/).
    #[arg(long, default_value = "docs/results.md")]
    report: PathBuf,
    /// Hidden states per action (the default is the classifier's).
    #[arg(long)]
    states: Option<usize>,
    /// Read the runs of a previous `cargo xtask actions` instead of segmenting again (for
    /// trying classifier options; the sequences are the same).
    #[arg(long)]
    reuse: bool,
    /// Voxels of body height.
    #[arg(long, default_value_t = HEIGHT)]
    height: u32,
}

/// Where the sequences, their runs and their labels go.
pub fn scratch() -> PathBuf {
    crate::workspace_root().join("target").join("actions")
}

/// A segmented sequence.
struct Sequence {
    action: usize,
    body: usize,
    /// The features of the segmented, tracked parts, of each [`Kind`] (in [`Kind::ALL`]'s
    /// order).
    features: Vec<Vec<Vec<f64>>>,
    /// The features of the true parts ([`truth_features`]), of each kind.
    truth: Vec<Vec<Vec<f64>>>,
    segment_seconds: Option<f64>,
    /// Seconds to make the run's features, of each kind.
    feature_seconds: Vec<f64>,
}

/// The features of each [`Kind`] of a generated sequence's true parts: each protrusion of its
/// ground truth (the head, each arm, each leg) and the rest as the torso, by their centroids
/// in every frame and, for the angles, their motion ([`protseg::motion::Motion`]) from the
/// true labels: what the classifiers reach with a perfect segmentation and ids that never
/// change.
fn truth_features(g: &Generated, name: &Path) -> Result<Vec<Vec<Vec<f64>>>> {
    let m = &g.manifest;
    // Part 0 is the torso, part i + 1 the i-th protrusion.
    let mut part = vec![0u32; m.links.len()];
    for (i, (_, links)) in m.protrusions.iter().enumerate() {
        for link in links {
            if let Some(j) = m.links.iter().position(|l| l == link) {
                part[j] = i as u32 + 1;
            }
        }
    }
    let mut rows = Vec::new();
    let mut labelled = Vec::new();
    for (f, frame) in g.frames.iter().enumerate() {
        let mut sums = std::collections::BTreeMap::<u32, ([f64; 3], usize)>::new();
        let points: Vec<[f64; 3]> = frame.points.iter().map(|p| p.map(f64::from)).collect();
        let mut labels = Vec::with_capacity(points.len());
        for (p, &link) in points.iter().zip(&frame.truth) {
            let Some(&id) = usize::try_from(link).ok().and_then(|l| part.get(l)) else {
                labels.push(-1);
                continue;
            };
            labels.push(id as i32);
            let entry = sums.entry(id).or_insert(([0.0; 3], 0));
            for (sum, &c) in entry.0.iter_mut().zip(p) {
                *sum += c;
            }
            entry.1 += 1;
        }
        for (id, (sum, voxels)) in sums {
            rows.push(Observation {
                frame: f,
                part: id,
                centroid: sum.map(|v| v / voxels as f64),
                voxels,
            });
        }
        labelled.push(Ok((format!("{f:04}"), name.to_path_buf(), points, labels)));
    }
    let angles = protseg::motion::Motion::from_frames(labelled.into_iter(), name)?.joint_angles();
    Kind::ALL
        .iter()
        .map(|&kind| Ok(features_of(kind, &rows, g.frames.len(), 2, &angles)?))
        .collect()
}

/// Generates, writes and segments one sequence (or, with `reuse`, reads its earlier run).
fn make(job: &ActionSpec, action: usize, dir: &Path, reuse: bool) -> Result<Sequence> {
    let input = dir.join("sequences").join(&job.name);
    let run = dir.join("runs").join(&job.name);
    let generated = generate(&job.spec).with_context(|| job.name.clone())?;
    let mut segment_seconds = None;
    if !reuse {
        protseg_voxel::fixture::write_fixture(&input, &generated.manifest, &generated.frames)?;
        let clock = Instant::now();
        protseg::segment::segment(
            &input.join("frames"),
            &run,
            &protseg::config::Config::default().check()?,
            false,
            &mut |_, _, _| {},
        )
        .with_context(|| job.name.clone())?;
        segment_seconds = Some(clock.elapsed().as_secs_f64());
    }
    // Positions, then both (one motion per run); the angles are both's last columns.
    let mut features = Vec::new();
    let mut feature_seconds = Vec::new();
    for kind in [Kind::Positions, Kind::Both] {
        let clock = Instant::now();
        features.push(
            protseg::actions::run_features(&run, Some(2), kind).with_context(|| {
                format!("{} (run `cargo xtask actions` without --reuse)", job.name)
            })?,
        );
        feature_seconds.push(clock.elapsed().as_secs_f64());
    }
    let angles = features[1].iter().map(|f| f[DIM..].to_vec()).collect();
    features.insert(1, angles);
    feature_seconds.insert(1, feature_seconds[1]);
    debug_assert_eq!(Kind::ALL, [Kind::Positions, Kind::Angles, Kind::Both]);
    Ok(Sequence {
        action,
        body: job.body,
        features,
        truth: truth_features(&generated, &input).with_context(|| job.name.clone())?,
        segment_seconds,
        feature_seconds,
    })
}

/// Confusion matrices (rows: true action) of the HMMs and of the DTW baseline, and the
/// seconds to classify each test sequence.
struct Scores {
    hmm: Vec<Vec<usize>>,
    dtw: Vec<Vec<usize>>,
    classify_seconds: Vec<f64>,
}

impl Scores {
    fn new(actions: usize) -> Scores {
        Scores {
            hmm: vec![vec![0; actions]; actions],
            dtw: vec![vec![0; actions]; actions],
            classify_seconds: Vec::new(),
        }
    }

    /// Trains on `train`, tests on `test`: the features `pick` gives, of the runs or of the
    /// true parts, of the kind at `kind` in [`Kind::ALL`].
    fn add(
        &mut self,
        train: &[&Sequence],
        test: &[&Sequence],
        names: &[String],
        options: &Options,
        (kind, pick): Pick,
    ) -> Result<()> {
        let x: Vec<Vec<Vec<f64>>> = train.iter().map(|s| pick(s).clone()).collect();
        let y: Vec<String> = train.iter().map(|s| names[s.action].clone()).collect();
        let classifier = Classifier::train(&x, &y, options)?;
        let standard: Vec<Vec<Vec<f64>>> = x.iter().map(|s| classifier.standardised(s)).collect();
        let views: Vec<&[Vec<f64>]> = standard.iter().map(Vec::as_slice).collect();
        for s in test {
            let clock = Instant::now();
            let p = classifier.predict(pick(s))?;
            self.classify_seconds
                .push(clock.elapsed().as_secs_f64() + s.feature_seconds[kind]);
            let index = |action: &str| names.iter().position(|a| a == action).unwrap_or(0);
            self.hmm[s.action][index(&p.action)] += 1;
            let nn = nearest_neighbour(&classifier, &views, &y, pick(s))
                .context("no training sequence")?;
            self.dtw[s.action][index(&nn.action)] += 1;
        }
        Ok(())
    }
}

/// Which features a classifier reads: the kind's index in [`Kind::ALL`], and where its
/// features are.
type Pick<'a> = (usize, &'a dyn Fn(&Sequence) -> &Vec<Vec<f64>>);

/// One set's cross-validation, folds leaving one body out.
fn cross_validate(
    data: &[Sequence],
    names: &[String],
    options: &Options,
    pick: Pick,
) -> Result<Scores> {
    let mut out = Scores::new(names.len());
    let bodies = data.iter().map(|s| s.body + 1).max().unwrap_or(0);
    for held in 0..bodies {
        let (train, test): (Vec<&Sequence>, Vec<&Sequence>) =
            data.iter().partition(|s| s.body != held);
        out.add(&train, &test, names, options, pick)?;
    }
    Ok(out)
}

/// Trained on the whole of one set, tested on the whole of the other (other bodies, seeds
/// and styles).
fn across_sets(
    train: &[Sequence],
    test: &[Sequence],
    names: &[String],
    options: &Options,
    pick: Pick,
) -> Result<Scores> {
    let mut out = Scores::new(names.len());
    let train: Vec<&Sequence> = train.iter().collect();
    let test: Vec<&Sequence> = test.iter().collect();
    out.add(&train, &test, names, options, pick)?;
    Ok(out)
}

fn accuracy(m: &[Vec<usize>]) -> f64 {
    let total: usize = m.iter().flatten().sum();
    let right: usize = (0..m.len()).map(|i| m[i][i]).sum();
    right as f64 / total.max(1) as f64
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len().max(1) as f64
}

/// The confusions of `m` that happen more than once, most frequent first: "wave as kick (3)".
fn confusions(m: &[Vec<usize>], names: &[String]) -> String {
    let mut off: Vec<(usize, usize, usize)> = (0..m.len())
        .flat_map(|i| (0..m.len()).map(move |j| (i, j)))
        .filter(|&(i, j)| i != j && m[i][j] > 1)
        .map(|(i, j)| (m[i][j], i, j))
        .collect();
    off.sort_by(|a, b| b.0.cmp(&a.0).then(a.1.cmp(&b.1)).then(a.2.cmp(&b.2)));
    if off.is_empty() {
        return "none more than once".into();
    }
    off.iter()
        .map(|&(c, i, j)| format!("{} as {} ({c})", names[i], names[j]))
        .collect::<Vec<_>>()
        .join(", ")
}

/// Makes both sets (under [`scratch`]), cross-validates the classifiers on each and writes the
/// report's section to `md`, its picture to `plots`.
pub fn section(
    md: &mut String,
    plots: &Path,
    states: Option<usize>,
    reuse: bool,
    height: u32,
) -> Result<()> {
    let started = Instant::now();
    let out = scratch().join(format!("h{height}"));
    if !reuse {
        let _ = std::fs::remove_dir_all(&out);
    }
    // Every motion of the human model is an action.
    let actions: Vec<&str> = protseg_body::human::motions(&protseg_body::human::model())
        .iter()
        .map(|m| m.name)
        .collect();
    let names: Vec<String> = actions.iter().map(|s| s.to_string()).collect();
    let mut options = Options::default();
    if let Some(s) = states {
        options.states = s;
    }
    let mut sets = Vec::new();
    for set in [Set::Tuning, Set::Validation] {
        let dir = out.join(set.name());
        let jobs = action_set(set, height);
        let index = |action: &str| names.iter().position(|a| a == action).unwrap_or(0);
        // Two sequences at a time: one small frame keeps one core busy.
        let data: Vec<Sequence> = jobs
            .par_iter()
            .map(|job| make(job, index(job.action), &dir, reuse))
            .collect::<Result<_>>()?;
        // The set's labels, for `protseg classify train --labels`.
        let mut csv = String::from("run,action\n");
        for job in &jobs {
            writeln!(csv, "runs/{},{}", job.name, job.action)?;
        }
        std::fs::write(dir.join("labels.csv"), csv)?;
        eprintln!(
            "actions: {} set segmented ({} sequences, {:.0} s)",
            set.name(),
            data.len(),
            started.elapsed().as_secs_f64()
        );
        sets.push((set, data));
    }
    // Per kind of features: each set's cross-validation on the runs and on the true parts,
    // and the runs trained on one set and tested on the other.
    struct Results {
        kind: Kind,
        runs: Vec<Scores>,
        truth: Vec<Scores>,
        across: Vec<Scores>,
    }
    let mut results = Vec::new();
    for (k, kind) in Kind::ALL.into_iter().enumerate() {
        let runs: Pick = (k, &|s| &s.features[k]);
        let truth: Pick = (k, &|s| &s.truth[k]);
        let (tuning, validation) = (&sets[0].1, &sets[1].1);
        results.push(Results {
            kind,
            runs: vec![
                cross_validate(tuning, &names, &options, runs)?,
                cross_validate(validation, &names, &options, runs)?,
            ],
            truth: vec![
                cross_validate(tuning, &names, &options, truth)?,
                cross_validate(validation, &names, &options, truth)?,
            ],
            across: vec![
                across_sets(tuning, validation, &names, &options, runs)?,
                across_sets(validation, tuning, &names, &options, runs)?,
            ],
        });
    }

    writeln!(md, "## Action recognition\n")?;
    let tuning = &sets[0].1;
    let frames: Vec<f64> = tuning.iter().map(|s| s.features[0].len() as f64).collect();
    writeln!(
        md,
        "Beyond the paper (its section 5 proposes the parts' trajectories as features): the action a body performs, told from the tracked parts alone. The dataset (`cargo xtask actions`, under `target/actions/h{height}/`, with a `labels.csv` per set for `protseg classify train`): {n} actions of the human model ({}), each by six bodies at two speeds (every frame, every second frame), twice, each time with its own seed (boundary noise 0.1), heading about the vertical and style (the movement 0.75 to 1.05 times as large, 0.8 to 1.25 times as long, every key's time and angles jittered by up to 10 degrees, left and right swapped half the time, a cycle started anywhere); {height} voxels of height, {:.1} frames on average. Two sets of {} sequences: the tuning set (bodies {}), on which the classifier's options were chosen, and the validation set (bodies {}, other seeds), which nobody tunes on. Each sequence is segmented by protseg's defaults. Its features (`protseg-action`) are the tracked parts' positions relative to the torso by body size and their velocities (positions), or the angle at each part's joint with the part it joins and its velocity (angles: the joint angles of `protseg export --angles`), or both. Cross-validation folds leave one body out: no test body, and no test seed, is seen in training; across the sets, the classifier is trained on the whole of one set and tested on the whole of the other.\n",
        actions.join(", "),
        mean(&frames),
        tuning.len(),
        bodies(Set::Tuning),
        bodies(Set::Validation),
        n = actions.len(),
    )?;
    writeln!(
        md,
        "| features | classifier | tuning set | validation set | trained on tuning, tested on validation | trained on validation, tested on tuning | tuning set, true parts | validation set, true parts |"
    )?;
    writeln!(md, "| --- | --- | --- | --- | --- | --- | --- | --- |")?;
    let row = |r: &Results, pick: fn(&Scores) -> &Vec<Vec<usize>>| -> Vec<String> {
        let all = r.runs.iter().chain(&r.across).chain(&r.truth);
        all.map(|s| format!("{:.3}", accuracy(pick(s)))).collect()
    };
    let mut summary = Vec::new();
    for r in &results {
        let hmm = row(r, |s| &s.hmm);
        let dtw = row(r, |s| &s.dtw);
        writeln!(
            md,
            "| {} | a Gaussian HMM per action ({} states, Baum-Welch) | {} |",
            r.kind.name(),
            options.states,
            hmm.join(" | ")
        )?;
        writeln!(
            md,
            "| {} | nearest neighbour by dynamic time warping (baseline) | {} |",
            r.kind.name(),
            dtw.join(" | ")
        )?;
        summary.push(format!(
            "{}: HMM {}, DTW {}",
            r.kind.name(),
            hmm.join(" / "),
            dtw.join(" / ")
        ));
    }
    writeln!(
        md,
        "\nThe true parts are the generator's: its head, arms and legs, and the rest as the torso, by their centroids and their poses fitted to the true labels (a perfect segmentation whose ids never change); the other columns are protseg's runs. The classifier (`protseg classify`) reads positions, the features that generalise best here; the rest of this section is theirs.\n"
    )?;
    let chosen = results
        .iter()
        .find(|r| r.kind == Kind::Positions)
        .context("the positions' scores")?;
    let segment: Vec<f64> = sets
        .iter()
        .flat_map(|(_, d)| d.iter().filter_map(|s| s.segment_seconds))
        .collect();
    let classify: Vec<f64> = chosen
        .runs
        .iter()
        .flat_map(|s| s.classify_seconds.iter().copied())
        .collect();
    if segment.is_empty() {
        writeln!(
            md,
            "Time per sequence: {:.5} s to classify it (features and the {} models' scores).\n",
            mean(&classify),
            actions.len()
        )?;
    } else {
        writeln!(
            md,
            "Time per sequence: {:.3} s to segment it (two at a time on two cores), {:.5} s to classify it (features and the {} models' scores), {:.3}% of it.\n",
            mean(&segment),
            mean(&classify),
            actions.len(),
            100.0 * mean(&classify) / mean(&segment)
        )?;
    }
    for ((set, _), s) in sets.iter().zip(&chosen.runs) {
        writeln!(
            md,
            "Confused more than once, {} set: HMM {}; DTW {}.\n",
            set.name(),
            confusions(&s.hmm, &names),
            confusions(&s.dtw, &names)
        )?;
    }
    let panels: Vec<(String, &Vec<Vec<usize>>)> = sets
        .iter()
        .zip(&chosen.runs)
        .flat_map(|((set, _), s)| {
            [
                (format!("HMM, {} set", set.name()), &s.hmm),
                (format!("DTW, {} set", set.name()), &s.dtw),
            ]
        })
        .collect();
    let png = plots.join("actions-confusion.png");
    protseg::report::plot_confusion(&panels, &names, &png)?;
    writeln!(
        md,
        "![Confusion matrices: rows the true action, columns the predicted one](results/actions-confusion.png)\n"
    )?;
    writeln!(
        md,
        "This section took {:.0} s{}.\n",
        started.elapsed().as_secs_f64(),
        if reuse { " (runs reused)" } else { "" }
    )?;
    eprintln!(
        "actions (tuning / validation / tuning to validation / validation to tuning / true parts tuning / validation):\n  {}",
        summary.join("\n  ")
    );
    Ok(())
}

fn bodies(set: Set) -> String {
    set.bodies()
        .iter()
        .map(|(l, g)| format!("{l}/{g}"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The heading of the section `cargo xtask actions` rewrites.
const HEADING: &str = "## Action recognition\n";

/// Runs the experiment and puts its section into the report, in place of the previous one.
pub fn run(args: &Args) -> Result<()> {
    let report = crate::workspace_root().join(&args.report);
    let plots = report.parent().unwrap_or(Path::new(".")).join("results");
    std::fs::create_dir_all(&plots)?;
    rewrite_section(&report, HEADING, |md| {
        section(md, &plots, args.states, args.reuse, args.height)
    })?;
    eprintln!("actions: wrote {}", report.display());
    Ok(())
}

/// Replaces the section under `heading` of the report at `path` by what `make` writes (the
/// report read first, so that a missing one fails before the experiment runs).
pub fn rewrite_section(
    path: &Path,
    heading: &str,
    make: impl FnOnce(&mut String) -> Result<()>,
) -> Result<()> {
    let old = std::fs::read_to_string(path).with_context(|| {
        format!(
            "reading {} (`cargo xtask experiments` writes it)",
            path.display()
        )
    })?;
    let mut md = String::new();
    make(&mut md)?;
    let new = spliced(&old, heading, &md)?;
    protseg_voxel::write_atomic(path, new.as_bytes())?;
    Ok(())
}

/// `report` with its section under `heading` replaced by `section` (or, if it has none,
/// inserted before its pictures).
pub fn spliced(report: &str, heading: &str, section: &str) -> Result<String> {
    let (before, after) = match report.find(heading) {
        Some(start) => {
            let rest = &report[start + heading.len()..];
            let end = rest
                .find("\n## ")
                .map_or(report.len(), |e| start + heading.len() + e + 1);
            (&report[..start], &report[end..])
        }
        None => match report.find("\n## Pictures") {
            Some(at) => (&report[..at + 1], &report[at + 1..]),
            None => {
                bail!(
                    "the report has no `{}` section and no pictures section to put it before",
                    heading.trim()
                )
            }
        },
    };
    Ok(format!("{before}{section}{after}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_section_replaces_the_previous_one_and_nothing_else() {
        let report = "# R\n\n## A\n\na\n\n## Action recognition\n\nold\n\n## Pictures\n\np\n";
        let new = spliced(report, HEADING, "## Action recognition\n\nnew\n\n").unwrap();
        assert_eq!(
            new,
            "# R\n\n## A\n\na\n\n## Action recognition\n\nnew\n\n## Pictures\n\np\n"
        );
        let without = "# R\n\n## A\n\na\n\n## Pictures\n\np\n";
        assert_eq!(
            spliced(without, HEADING, "## Action recognition\n\nnew\n\n").unwrap(),
            new
        );
    }
}
