//! `cargo xtask experiments`: the paper's experimental section (section 4) on our fixtures,
//! written to `docs/results.md` with PNG plots in `docs/results/`.
//!
//! Every number in the report comes from this run: the segmentations are made by the library
//! behind `protseg segment` and scored by the one behind `protseg eval`.

use anyhow::{Context, Result};
use protseg::config::{Config, LleOptions, Method, Neighbors};
use protseg::eval::{FrameScores, MeanScores};
use protseg::report::{plot_scores, score};
use protseg::run_dir::Summary;
use protseg::segment::segment;
use protseg_body::{Corruption, Spec, generate};
use protseg_voxel::fixture::write_fixture;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The options of the task.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// A subset (walk, wave and clap; the topology plot of clap) in a few minutes.
    #[arg(long)]
    quick: bool,
    /// Where the report goes (default: docs/results.md, plots in docs/results/; with
    /// --full-resolution, docs/full-resolution.md).
    #[arg(long)]
    out: Option<PathBuf>,
    /// Only the tracking acceptance at full resolution (walk, wave and jumping-jack at 200
    /// voxels of height, crane at pitch 0.009): 121 s in the last run (docs/full-resolution.md).
    #[arg(long)]
    full_resolution: bool,
}

/// The methods compared: ours (the default, then the seeds alone naming the parts), then the
/// competing ones, and dense label transfer alone (what the embedding adds).
const METHODS: [Method; 5] = [
    Method::LleTransfer,
    Method::LleKmeans,
    Method::Em,
    Method::Isomap,
    Method::Transfer,
];

/// Which method scored highest, sequence by sequence.
#[derive(Debug, Default, Clone)]
struct Tally {
    /// Per sequence, the methods with the highest mean consistency, and with the highest
    /// coarsening ([`highest`]).
    best: Vec<(Vec<Method>, Vec<Method>)>,
    /// Sequences on which our default's mean consistency is 0.95 or more.
    near_one: Vec<String>,
    /// Per sequence, the default's contacts (`contacts.json`) as table rows.
    contacts: Vec<String>,
}

impl Tally {
    fn consistency_wins(&self, m: Method) -> usize {
        self.best.iter().filter(|b| b.0.contains(&m)).count()
    }

    fn coarsening_wins(&self, m: Method) -> usize {
        self.best.iter().filter(|b| b.1.contains(&m)).count()
    }

    /// The "highest on N of M" lines.
    fn lines(&self, total: usize) -> String {
        let mut out = String::from("\n");
        for (what, wins) in [
            (
                "mean consistency",
                Tally::consistency_wins as fn(&Tally, Method) -> usize,
            ),
            ("coarsening", Tally::coarsening_wins),
        ] {
            let each: Vec<String> = METHODS
                .iter()
                .map(|&m| format!("{m} on {} of {total}", wins(self, m)))
                .collect();
            out += &format!(
                "Highest {what} (ties at three decimals count for each): {}.\n",
                each.join(", ")
            );
        }
        out += &format!(
            "The default's mean consistency is 0.95 or more on {} ({}).\n\n",
            self.near_one.len(),
            self.near_one.join(", ")
        );
        out += "Contacts the default reports (`contacts.json`: two parts touching away from \
                where they are joined; docs/method.md 4):\n\n\
                | sequence | parts | first frame | last frame | where (x, y, z) | voxels |\n\
                | --- | --- | --- | --- | --- | --- |\n";
        out += &self.contacts.concat();
        out += "\n";
        out
    }
}

/// The methods whose score, at the three decimals the tables show, is the highest.
fn highest(scores: &[(Method, f64)]) -> Vec<Method> {
    let shown = |x: f64| (x * 1000.0).round() as i64;
    let top = scores.iter().map(|s| shown(s.1)).max();
    scores
        .iter()
        .filter(|s| Some(shown(s.1)) == top)
        .map(|s| s.0)
        .collect()
}

/// Every method on every sequence (a fixture directory each): a row each, and the tally.
fn compare(md: &mut String, sequences: &[(String, PathBuf)], started: Instant) -> Result<Tally> {
    *md += HEADER;
    let mut tally = Tally::default();
    for (name, dir) in sequences {
        let mut scores = Vec::new();
        for method in METHODS {
            let config = Config {
                method,
                ..Config::default()
            };
            let (_, m) = run(dir, &config, &format!("{name}-{method}"))?;
            let c = m.consistency.unwrap_or(0.0);
            scores.push((method, c, m.coarsening.unwrap_or(0.0)));
            if method == Method::default() && c >= 0.95 {
                tally.near_one.push(name.clone());
            }
            if method == Method::default() {
                let out = scratch().join("runs").join(format!("{name}-{method}"));
                tally.contacts.push(contact_rows(name, &out)?);
            }
            *md += &row(name, method.name(), &m);
        }
        let consistency: Vec<(Method, f64)> = scores.iter().map(|s| (s.0, s.1)).collect();
        let coarsening: Vec<(Method, f64)> = scores.iter().map(|s| (s.0, s.2)).collect();
        tally
            .best
            .push((highest(&consistency), highest(&coarsening)));
        eprintln!(
            "experiments: {name} done ({:.0} s)",
            started.elapsed().as_secs_f64()
        );
    }
    Ok(tally)
}

/// The rows of the contacts table for the run in `out` (one saying "none" when there is none).
fn contact_rows(name: &str, out: &Path) -> Result<String> {
    let path = out.join(protseg::run_dir::CONTACTS);
    let contacts: Vec<protseg::track::Contact> = serde_json::from_slice(&std::fs::read(&path)?)
        .with_context(|| format!("reading {}", path.display()))?;
    if contacts.is_empty() {
        return Ok(format!("| {name} | none | | | | |\n"));
    }
    Ok(contacts
        .iter()
        .map(|c| {
            let [x, y, z] = c.at;
            format!(
                "| {name} | {}, {} | {} | {} | {x:.1}, {y:.1}, {z:.1} | {} |\n",
                c.parts[0], c.parts[1], c.first, c.last, c.voxels
            )
        })
        .collect())
}

/// A scratch directory under `target/`.
fn scratch() -> PathBuf {
    crate::workspace_root().join("target").join("experiments")
}

/// Segments `input` (a fixture) with `config` and scores it.
fn run(fixture: &Path, config: &Config, tag: &str) -> Result<(Vec<FrameScores>, MeanScores)> {
    let out = scratch().join("runs").join(tag);
    if out.exists() {
        std::fs::remove_dir_all(&out)?;
    }
    segment(
        &fixture.join("frames"),
        &out,
        &config.check()?,
        false,
        &mut |_, _, _| {},
    )
    .with_context(|| format!("segmenting {}", fixture.display()))?;
    Ok(score(&out, fixture)?)
}

fn cell(x: Option<f64>) -> String {
    x.map_or("-".into(), |v| format!("{v:.3}"))
}

/// One table row of mean scores.
fn row(name: &str, method: &str, m: &MeanScores) -> String {
    let get = |map: &std::collections::BTreeMap<String, f64>, k: &str| map.get(k).copied();
    format!(
        "| {name} | {method} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {} |\n",
        cell(m.consistency),
        cell(m.consistency_min),
        cell(m.coarsening),
        cell(get(&m.segmentation, "limbs")),
        cell(get(&m.segmentation, "extremities")),
        cell(get(&m.purity, "limbs")),
        cell(get(&m.ari, "limbs")),
        m.clusters,
        cell(m.clusters_match_protrusions),
    )
}

const HEADER: &str = "| sequence | method | consistency | min | coarsening | segmentation (limbs) | segmentation (extremities) | purity (limbs) | ARI (limbs) | clusters | clusters = visible + 1 |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";

/// The validation set (`cargo xtask fixtures --validation`) under every method, then side by
/// side with the tuning set's tally `tuned` (of `tuning` sequences).
fn validation_section(
    md: &mut String,
    tuned: &Tally,
    tuning: usize,
    started: Instant,
) -> Result<()> {
    writeln!(
        md,
        "## The validation set\n\nSequences nobody tunes on (`cargo xtask fixtures --validation`): \
         other heights (48 to 160 voxels), y or z up, every 2nd to 4th frame of the motion, \
         corruptions with seeds of their own, and one motion played backwards (`-reversed`: \
         the arm starts on the torso and lifts off, a part that appears after frame 0). A change is kept only when it does not help the \
         tuning set at the validation set's expense.\n"
    )?;
    let dir = scratch().join("validation");
    let mut validation = Vec::new();
    for (name, spec) in protseg_body::validation_set() {
        let seq = generate(&spec)?;
        let at = dir.join(&name);
        if at.exists() {
            std::fs::remove_dir_all(&at)?;
        }
        write_fixture(&at, &seq.manifest, &seq.frames)?;
        validation.push((name, at));
    }
    let validated = compare(md, &validation, started)?;
    *md += &validated.lines(validation.len());
    writeln!(
        md,
        "\nSide by side, sequences on which each method has the highest mean consistency \
         (coarsening):\n\n| method | tuning set ({}) | validation set ({}) |\n| --- | --- | --- |",
        tuning,
        validation.len()
    )?;
    for method in METHODS {
        writeln!(
            md,
            "| {method} | {} ({}) | {} ({}) |",
            tuned.consistency_wins(method),
            tuned.coarsening_wins(method),
            validated.consistency_wins(method),
            validated.coarsening_wins(method)
        )?;
    }
    *md += "\n";
    Ok(())
}

/// Topology changes (the paper's section 4.5): every method's scores over time on the
/// sequences whose parts touch and separate.
fn topology_section(md: &mut String, plots: &Path, fixtures: &Path, quick: bool) -> Result<()> {
    let topology: Vec<&str> = if quick {
        vec!["clap"]
    } else {
        vec!["clap", "wake-up", "arm-to-torso"]
    };
    writeln!(md, "## Topology changes\n")?;
    for name in &topology {
        let mut series = Vec::new();
        for method in METHODS {
            let label = method.name();
            let config = Config {
                method,
                ..Config::default()
            };
            let (frames, _) = run(&fixtures.join(name), &config, &format!("{name}-{label}"))?;
            series.push((label.to_string(), frames));
        }
        let png = plots.join(format!("topology-{name}.png"));
        plot_scores(&series, &png)?;
        writeln!(
            md,
            "![{name}: scores over time, all methods](results/topology-{name}.png)\n"
        )?;
    }
    Ok(())
}

pub fn run_all(args: &Args) -> Result<()> {
    let started = Instant::now();
    let root = crate::workspace_root();
    let default_name = if args.full_resolution {
        "full-resolution.md"
    } else {
        "results.md"
    };
    let report_path = args
        .out
        .clone()
        .unwrap_or_else(|| root.join("docs").join(default_name));
    let plots = report_path
        .parent()
        .unwrap_or(Path::new("."))
        .join("results");
    std::fs::create_dir_all(&plots)?;
    let fixtures = root.join("fixtures");
    let mut md = String::new();
    if args.full_resolution {
        writeln!(
            md,
            "# Full resolution\n\nWritten by `cargo xtask experiments --full-resolution` (do not edit by hand).\n"
        )?;
        full_resolution(&mut md, &plots)?;
        return finish(md, started, &report_path);
    }
    writeln!(
        md,
        "# Results\n\nWritten by `cargo xtask experiments{}` (do not edit by hand); the committed \
         fixtures (64 voxels of height, 20 frames) unless said otherwise, every method with its \
         defaults. EM and ISOMAP start from our first frame's segmentation, so all methods have \
         the same clusters at frame 0 (docs/method.md 7).\n",
        if args.quick { " --quick" } else { "" }
    )?;

    // Experiment 1 (the paper's section 4.2): every motion, every method.
    let motions: Vec<&str> = if args.quick {
        vec!["walk", "wave", "clap"]
    } else {
        vec![
            "walk",
            "wave",
            "jumping-jack",
            "surf",
            "clap",
            "arm-to-torso",
            "wake-up",
            "hand",
            "quadruped",
        ]
    };
    writeln!(
        md,
        "## Every motion, every method\n\nMeans over the frames (consistency: over the frames after the first; min: its lowest frame). The tuning set: the committed fixtures, on which the defaults were chosen.\n"
    )?;
    let tuning: Vec<(String, PathBuf)> = motions
        .iter()
        .map(|name| (name.to_string(), fixtures.join(name)))
        .collect();
    let tuned = compare(&mut md, &tuning, started)?;
    md += &tuned.lines(tuning.len());
    let near_one = tuned.near_one.clone();
    let wins = tuned.consistency_wins(Method::default());

    if !args.quick {
        validation_section(&mut md, &tuned, tuning.len(), started)?;
    }

    // Real data (section 4.1).
    real_data(&mut md, &plots, args.quick)?;

    // Topology changes (section 4.5): scores over time.
    topology_section(&mut md, &plots, &fixtures, args.quick)?;

    if !args.quick {
        let (large_wins, large_total) = large_motion(&mut md)?;
        writeln!(
            md,
            "\nWith four times the motion between frames one of our methods has the highest mean \
             consistency on {large_wins} of {large_total} sequences.\n\n\
             **Against the paper's claims.** The paper finds its method ahead of EM and ISOMAP \
             on every sequence, with consistency near 1. At the fixtures' own frame rate EM, \
             started from our first frame's segmentation, tracks these clean synthetic bodies \
             closely (a Gaussian per rigid part barely moves between frames); our default is \
             ahead of every other method on {wins} of {} sequences, and its mean consistency \
             reaches 0.95 on {} of them. When parts move farther between frames, EM's fit \
             starts far from the answer and breaks.\n",
            motions.len(),
            near_one.len()
        )?;
        writeln!(
            md,
            "At full resolution (200 voxels of height, and crane at pitch 0.009): \
             [`full-resolution.md`](full-resolution.md), `cargo xtask experiments \
             --full-resolution`.\n"
        )?;
        corrupted(&mut md)?;
        sensitivity(&mut md, &fixtures)?;
        resolution(&mut md)?;
        crate::actions::section(&mut md, &plots, None, false, protseg_body::actions::HEIGHT)?;
        crate::motion::section(
            &mut md,
            crate::motion::Scope {
                fixtures_only: false,
                reuse: false,
            },
        )?;
    }
    figures(&mut md, &plots, &fixtures, !args.quick)?;
    finish(md, started, &report_path)
}

/// Ends the report with the run's duration and writes it.
fn finish(mut md: String, started: Instant, path: &Path) -> Result<()> {
    writeln!(
        md,
        "\nThe whole run took {:.0} s on this machine.",
        started.elapsed().as_secs_f64()
    )?;
    protseg_voxel::write_atomic(path, md.as_bytes())?;
    eprintln!("experiments: wrote {}", path.display());
    Ok(())
}

/// A fixture motion generated at `height` voxels (20 frames), written to the scratch
/// directory `<name>-h<height>`.
fn fixture_at(name: &str, height: u32) -> Result<(protseg_body::Generated, PathBuf)> {
    let mut spec = Spec::new(name);
    spec.height = height;
    spec.frames = Some(20);
    let seq = generate(&spec)?;
    let dir = scratch().join("fixtures").join(format!("{name}-h{height}"));
    if dir.exists() {
        std::fs::remove_dir_all(&dir)?;
    }
    write_fixture(&dir, &seq.manifest, &seq.frames)?;
    Ok((seq, dir))
}

/// The tracking acceptance at full resolution: walk, wave and jumping-jack at 200 voxels of
/// height, and crane voxelised at pitch 0.009, all with the defaults (frames above 25,000
/// voxels segmented on a grid sub-sample, every voxel labelled).
fn full_resolution(md: &mut String, plots: &Path) -> Result<()> {
    use protseg::report::{plot_series, score_meshes};
    writeln!(
        md,
        "walk, wave and jumping-jack generated at 200 voxels of height (20 frames), our method with its defaults: frames above 25,000 voxels are segmented on a grid sub-sample (one voxel per cell of a coarser grid, as many as the table's \"voxels segmented\") and each voxel takes its cell's label (`--max-points`). The paper reports consistency between 0.95 and 1 at all times.\n"
    )?;
    *md += "| sequence | voxels (frame 0) | voxels segmented | seconds per frame | consistency | min | coarsening | purity (limbs) | clusters | clusters = visible + 1 | events |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for name in ["walk", "wave", "jumping-jack"] {
        let (seq, dir) = fixture_at(name, 200)?;
        let tag = format!("{name}-h200");
        let clock = Instant::now();
        let (_, m) = run(&dir, &Config::default(), &tag)?;
        let seconds = clock.elapsed().as_secs_f64() / seq.frames.len() as f64;
        let summary = Summary::read(&scratch().join("runs").join(&tag))?;
        writeln!(
            md,
            "| {name} | {} | {} | {seconds:.2} | {} | {} | {} | {} | {:.2} | {} | {} |",
            seq.frames[0].points.len(),
            summary.frames[0].sampled,
            cell(m.consistency),
            cell(m.consistency_min),
            cell(m.coarsening),
            cell(m.purity.get("limbs").copied()),
            m.clusters,
            cell(m.clusters_match_protrusions),
            summary.events,
        )?;
    }
    let data = crate::workspace_root()
        .join("..")
        .join("shared")
        .join("data")
        .join("crane");
    if !data.is_dir() {
        writeln!(
            md,
            "\ncrane at pitch 0.009: skipped, `../shared/data` was not found.\n"
        )?;
        return Ok(());
    }
    let input = data.join("*.obj");
    let out = scratch().join("runs").join("crane-0.009");
    if out.exists() {
        std::fs::remove_dir_all(&out)?;
    }
    let config = Config {
        voxel_size: Some(0.009),
        ..Config::default()
    };
    let clock = Instant::now();
    let outcome = segment(&input, &out, &config.check()?, false, &mut |_, _, _| {})
        .with_context(|| format!("segmenting {}", input.display()))?;
    let seconds = clock.elapsed().as_secs_f64();
    let (frames, mean) = score_meshes(&out, &input, None)?;
    let failed = outcome.frames.iter().filter(|f| f.error.is_some()).count();
    let per_frame: Vec<String> = frames.iter().map(|f| cell(f.vertex_consistency)).collect();
    writeln!(
        md,
        "\ncrane voxelised at pitch 0.009 (the mesh's own detail, 200 voxels of height), our method with its defaults: {} frames, {failed} failed, {} voxels in frame 0 segmented on {}; {:.2} s per frame in all. Mean vertex consistency {} (lowest {}), {} merge/split events. Per frame:\n\n{}\n\n![crane at pitch 0.009: vertex consistency per frame](results/crane-0.009.png)\n",
        outcome.frames.len(),
        outcome.frames[0].voxels,
        outcome.frames[0].sampled,
        seconds / outcome.frames.len().max(1) as f64,
        cell(mean.vertex_consistency),
        cell(mean.vertex_consistency_min),
        outcome.events.len(),
        per_frame.join(" "),
    )?;
    plot_series(
        "crane at pitch 0.009: vertex consistency",
        &[(
            Method::default().name().to_string(),
            frames.iter().map(|f| f.vertex_consistency).collect(),
        )],
        &plots.join("crane-0.009.png"),
    )?;
    eprintln!("experiments: full resolution done");
    Ok(())
}

/// Larger motion between frames: every fourth frame of the whole motion. Returns on how many
/// sequences our method has the highest mean consistency, and how many there are.
fn large_motion(md: &mut String) -> Result<(usize, usize)> {
    writeln!(md, "## Larger motion between frames

Every fourth frame of each motion's whole length (64 voxels of height), so that parts move four times as far between frames.
")?;
    *md += HEADER;
    let names = ["walk", "jumping-jack", "wave", "clap"];
    let mut wins = 0;
    for name in names {
        let mut scores = Vec::new();
        let mut spec = Spec::new(name);
        spec.height = 64;
        let mut seq = generate(&spec)?;
        let keep: Vec<usize> = (0..seq.frames.len()).step_by(4).collect();
        let m = &mut seq.manifest;
        m.frames = keep.iter().map(|&t| m.frames[t].clone()).collect();
        m.visible_protrusions = keep
            .iter()
            .filter_map(|&t| m.visible_protrusions.get(t).copied())
            .collect();
        m.joint_positions = keep
            .iter()
            .filter_map(|&t| m.joint_positions.get(t).cloned())
            .collect();
        let frames: Vec<_> = keep.iter().map(|&t| seq.frames[t].clone()).collect();
        let dir = scratch().join("fixtures").join(format!("{name}-every-4th"));
        if dir.exists() {
            std::fs::remove_dir_all(&dir)?;
        }
        write_fixture(&dir, &seq.manifest, &frames)?;
        for method in METHODS {
            let label = method.name();
            let config = Config {
                method,
                ..Config::default()
            };
            let (_, mean) = run(&dir, &config, &format!("{name}-every-4th-{label}"))?;
            scores.push((method, mean.consistency.unwrap_or(0.0)));
            *md += &row(&format!("{name}, every 4th frame"), label, &mean);
        }
        if highest(&scores).iter().any(|m| m.is_ours()) {
            wins += 1;
        }
    }
    Ok((wins, names.len()))
}

/// Corrupted data (section 4.3): four corruptions at two strengths each, on the walk.
fn corrupted(md: &mut String) -> Result<()> {
    writeln!(
        md,
        "## Corrupted data\n\nThe walk at 64 voxels of height with one corruption each (`cargo xtask fixtures --help` says what each strength means).\n"
    )?;
    *md += HEADER;
    let cases: [(&str, f64); 8] = [
        ("holes", 1.0),
        ("holes", 3.0),
        ("missing", 0.2),
        ("missing", 0.5),
        ("noise", 0.1),
        ("noise", 0.3),
        ("clutter", 2.0),
        ("clutter", 6.0),
    ];
    for (kind, strength) in cases {
        let mut spec = Spec::new("walk");
        spec.height = 64;
        spec.frames = Some(20);
        let c = Some(Corruption {
            strength,
            seed: Some(1),
        });
        match kind {
            "holes" => spec.corruptions.holes = c,
            "missing" => spec.corruptions.missing = c,
            "noise" => spec.corruptions.noise = c,
            _ => spec.corruptions.clutter = c,
        }
        let seq = generate(&spec)?;
        let dir = scratch()
            .join("fixtures")
            .join(format!("walk-{kind}-{strength}"));
        if dir.exists() {
            std::fs::remove_dir_all(&dir)?;
        }
        write_fixture(&dir, &seq.manifest, &seq.frames)?;
        for method in METHODS {
            let label = method.name();
            let config = Config {
                method,
                ..Config::default()
            };
            let (_, m) = run(&dir, &config, &format!("walk-{kind}-{strength}-{label}"))?;
            *md += &row(&format!("{kind} {strength}"), label, &m);
        }
    }
    Ok(())
}

/// Sensitivity (section 4.4, figure 14): k by d on walk and surf, our method.
fn sensitivity(md: &mut String, fixtures: &Path) -> Result<()> {
    writeln!(
        md,
        "\n## Sensitivity to k and d\n\nMean consistency of our method; eigenvectors 1..d.\n"
    )?;
    let ks = [14usize, 16, 18, 20, 22];
    let ds = [3usize, 4, 5, 6, 7];
    for name in ["walk", "surf"] {
        writeln!(md, "\n{name}:\n")?;
        *md += "| k \\ d |";
        for d in ds {
            *md += &format!(" {d} |");
        }
        *md += "\n| --- |";
        for _ in ds {
            *md += " --- |";
        }
        *md += "\n";
        for k in ks {
            *md += &format!("| {k} |");
            for d in ds {
                let config = Config {
                    lle: LleOptions {
                        neighbors: Neighbors::Fixed(k),
                        dims: d,
                        ..LleOptions::default()
                    },
                    ..Config::default()
                };
                let text = match run(&fixtures.join(name), &config, &format!("{name}-k{k}-d{d}")) {
                    Ok((_, m)) => cell(m.consistency),
                    Err(e) => format!("failed: {e}"),
                };
                *md += &format!(" {text} |");
            }
            *md += "\n";
        }
    }
    Ok(())
}

/// Resolution (section 4.4, figure 13): the walk at several heights with k x s held constant
/// (k proportional to the height), beside the automatic k.
fn resolution(md: &mut String) -> Result<()> {
    writeln!(
        md,
        "\n## Resolution with k x s constant\n\nThe walk (20 frames) at several voxel heights; k is 16 at 64 voxels and scales with the height so that the neighbourhood's size in the body stays the same (the paper's figure 13), beside k chosen from the data.\n"
    )?;
    *md += "| height | voxels (frame 0) | k (k x s constant) | consistency | purity (limbs) | automatic k | consistency | purity (limbs) |\n| --- | --- | --- | --- | --- | --- | --- | --- |\n";
    for height in [48u32, 64, 96, 128] {
        let (seq, dir) = fixture_at("walk", height)?;
        let k = (2.0 * (8.0 * height as f64 / 64.0).round()) as usize;
        let fixed = Config {
            lle: LleOptions {
                neighbors: Neighbors::Fixed(k),
                ..LleOptions::default()
            },
            ..Config::default()
        };
        let (_, a) = run(&dir, &fixed, &format!("walk-h{height}-k{k}"))?;
        let auto_tag = format!("walk-h{height}-auto");
        let (_, b) = run(&dir, &Config::default(), &auto_tag)?;
        let summary = Summary::read(&scratch().join("runs").join(&auto_tag))?;
        let limbs = |m: &MeanScores| m.purity.get("limbs").copied();
        writeln!(
            md,
            "| {height} | {} | {k} | {} | {} | {} | {} | {} |",
            seq.frames[0].points.len(),
            cell(a.consistency),
            cell(limbs(&a)),
            summary
                .parameters
                .k
                .map_or("none".into(), |k| k.to_string()),
            cell(b.consistency),
            cell(limbs(&b)),
        )?;
    }
    Ok(())
}

/// The pictures users look at first: walk's embedding with its tips and clusters, and
/// segmentation with centroid trajectories for our method and EM side by side.
fn figures(md: &mut String, plots: &Path, fixtures: &Path, large_motion: bool) -> Result<()> {
    use protseg::kwise::{Cloud, find_tips};
    use protseg::pictures::{Options as Draw, Scene};
    use protseg::render::{Camera, Image, View, Viewport, render, scatter};
    use protseg::track::{Options, Tracker};
    use protseg_voxel::fixture::FixtureDir;
    use protseg_voxel::palette::colour;

    writeln!(md, "\n## Pictures\n")?;
    let fx = FixtureDir::open(&fixtures.join("walk"))?;
    let frame = fx.read_frame(0)?;
    let points: Vec<[f64; 3]> = frame.points.iter().map(|p| p.map(f64::from)).collect();
    let options = Options::default();
    let r = Tracker::new(options.clone()).step(&points)?;
    let params = protseg::lle::Params {
        k: r.k,
        ..options.lle.clone()
    };
    let e = protseg::lle::embed(&points, &params)?;
    let cloud = Cloud::new(&e.coords, e.dims)?;
    let branches = find_tips(&cloud, &options.tips)?;
    let mut input_of_row = vec![0usize; e.len()];
    for (i, row) in e.row_of.iter().enumerate() {
        if let Some(r) = row {
            input_of_row[*r as usize] = i;
        }
    }
    let row_colours: Vec<_> = input_of_row.iter().map(|&i| colour(r.labels[i])).collect();
    let tips: Vec<usize> = branches.tips.iter().map(|t| t.point).collect();
    let mut panels = Vec::new();
    let camera = Camera::new(View::FRONT, 2);
    let viewport = Viewport::fit(&camera, [points.as_slice()], 300, 360, 1.0);
    let colours: Vec<_> = r.labels.iter().map(|&l| colour(l)).collect();
    let mut body = render(&points, &colours, &camera, &viewport);
    for &t in &tips {
        let p = viewport.pixel(&camera, points[input_of_row[t]]);
        body.disc(p, 6.0, [0, 0, 0]);
        body.disc(p, 4.0, colours[input_of_row[t]]);
    }
    panels.push(body);
    for (a, b) in [(0usize, 1usize), (2, 3)]
        .into_iter()
        .filter(|&(_, b)| b < e.dims)
    {
        let xy: Vec<[f64; 2]> = (0..e.len()).map(|i| [e.row(i)[a], e.row(i)[b]]).collect();
        panels.push(scatter(&xy, &row_colours, &tips, 360, 360));
    }
    let png = Image::row(&panels, 12)
        .to_png()
        .map_err(|e| anyhow::anyhow!("{e}"))?;
    protseg_voxel::write_atomic(&plots.join("embedding-walk.png"), &png)?;
    writeln!(
        md,
        "![walk, frame 0: the body coloured by cluster with the tips ringed; the embedding's coordinates 1-2 and 3-4 with the same colours and tips](results/embedding-walk.png)\n\n\
         Walk, frame 0 (k = {}, eigenvectors {:?}): {} tips, {} clusters. Left, the body from the front with the tips ringed; middle and right, the LLE embedding projected on its coordinates 1-2 and 3-4: each protrusion is a thin branch and each tip the end of one.\n",
        r.k,
        params.eigenvectors,
        tips.len(),
        r.clusters.len()
    )?;

    let mut pairs = vec![("walk", "walk")];
    if large_motion {
        pairs.push(("jumping-jack, every 4th frame", "jumping-jack-every-4th"));
    }
    for (title, tag) in pairs {
        let draw = Draw {
            trajectories: true,
            view: View {
                azimuth: 60.0,
                elevation: 20.0,
            },
            width: 320,
            height: 400,
            ..Draw::default()
        };
        let mut images = Vec::new();
        for label in [Method::default().name(), Method::Em.name()] {
            let scene = Scene::open(
                &scratch().join("runs").join(format!("{tag}-{label}")),
                &draw,
            )?;
            images.push(scene.draw(scene.len() - 1)?);
        }
        let png = Image::row(&images, 12)
            .to_png()
            .map_err(|e| anyhow::anyhow!("{e}"))?;
        protseg_voxel::write_atomic(&plots.join(format!("trajectories-{tag}.png")), &png)?;
        writeln!(
            md,
            "![{title}: last frame and centroid trajectories, ours left, EM right](results/trajectories-{tag}.png)\n\n\
             {title}: the last frame with every cluster's centroid trajectory, our method (left) and EM (right).\n"
        )?;
    }
    Ok(())
}

/// Real data (the paper's section 4.1): crane, scored by vertex consistency, and
/// horse-gallop, also scored against the heaviest bone of a skinning decomposition.
fn real_data(md: &mut String, plots: &Path, quick: bool) -> Result<()> {
    use protseg::report::{plot_series, score_meshes};
    writeln!(
        md,
        "## Real data\n\nAt each sequence's own rate below; all four real sequences (crane, horse-gallop and \
         the cow tuned on, horse-collapse only validating) every 3rd and 5th frame beside EM and the \
         transfer alone: [`real.md`](real.md), `cargo xtask real`.\n"
    )?;
    let data = crate::workspace_root()
        .join("..")
        .join("shared")
        .join("data");
    if !data.join("crane").is_dir() || !data.join("horse-gallop").is_dir() {
        eprintln!(
            "experiments: NOTICE: {} not found, the real-data experiments are skipped",
            data.display()
        );
        writeln!(md, "Skipped: `../shared/data` was not found.\n")?;
        return Ok(());
    }
    writeln!(
        md,
        "Vertex consistency: each mesh vertex takes the label of its nearest voxel; the fraction of vertices whose label is the one of frame 0 (mean over the later frames, and its lowest frame). Against the bone labels each voxel's truth is the heaviest bone of its nearest vertex.{}\n",
        if quick {
            " `--quick`: the first 5 frames of each only."
        } else {
            ""
        }
    )?;
    *md += "| sequence | method | voxels (frame 0) | vertex consistency | min | consistency (bones) | segmentation (bones) | purity (bones) | ARI (bones) | clusters | seconds |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |\n";
    let cases = [
        // 1.81 m tall: 100 voxels of height.
        (
            "crane",
            0.018,
            if quick { "mesh_000[0-4].obj" } else { "*.obj" },
            None,
        ),
        // 1.35 m tall and 2.1 m long: 67 and 105 voxels.
        (
            "horse-gallop",
            0.02,
            if quick { "000[1-5].obj" } else { "*.obj" },
            Some("ssd-10-bones.txt"),
        ),
    ];
    let mut pictures = String::new();
    let mut ahead = Vec::new();
    let mut events = Vec::new();
    for (name, pitch, pattern, bones) in cases {
        let mut scores = Vec::new();
        let input = data.join(name).join(pattern);
        let bones = bones.map(|b| data.join(name).join(b));
        let mut series = Vec::new();
        for method in METHODS {
            let label = method.name();
            let out = scratch().join("runs").join(format!("{name}-{label}"));
            if out.exists() {
                std::fs::remove_dir_all(&out)?;
            }
            let config = Config {
                method,
                voxel_size: Some(pitch),
                ..Config::default()
            };
            let clock = Instant::now();
            let outcome = segment(&input, &out, &config.check()?, false, &mut |_, _, _| {})
                .with_context(|| format!("segmenting {}", input.display()))?;
            let seconds = clock.elapsed().as_secs_f64();
            let (frames, mean) = score_meshes(&out, &input, bones.as_deref())?;
            let b = mean.bones.as_ref();
            let pick = |m: Option<&std::collections::BTreeMap<String, f64>>| {
                cell(m.and_then(|m| m.get("bones").copied()))
            };
            writeln!(
                md,
                "| {name} | {label} | {} | {} | {} | {} | {} | {} | {} | {:.2} | {seconds:.0} |",
                outcome.frames[0].voxels,
                cell(mean.vertex_consistency),
                cell(mean.vertex_consistency_min),
                cell(b.and_then(|b| b.consistency)),
                pick(b.map(|b| &b.segmentation)),
                pick(b.map(|b| &b.purity)),
                pick(b.map(|b| &b.ari)),
                outcome
                    .frames
                    .iter()
                    .map(|f| f.clusters as f64)
                    .sum::<f64>()
                    / outcome.frames.len() as f64,
            )?;
            series.push((
                label.to_string(),
                frames.iter().map(|f| f.vertex_consistency).collect(),
            ));
            scores.push((method, mean.vertex_consistency.unwrap_or(0.0)));
            if method.is_ours() {
                let first = outcome.events.first().map(|e| e.frame);
                let before = frames
                    .iter()
                    .take(first.unwrap_or(frames.len()))
                    .filter_map(|f| f.vertex_consistency)
                    .fold(1.0f64, f64::min);
                events.push(match first {
                    Some(f) => format!(
                        "{name}, {label}: {} merge/split events, the first at frame {f}; until then the vertex consistency stays at {before:.3} or above",
                        outcome.events.len()
                    ),
                    None => format!("{name}, {label}: no merge or split; lowest vertex consistency {before:.3}"),
                });
            }
        }
        if highest(&scores).contains(&Method::default()) {
            ahead.push(name);
        }
        plot_series(
            &format!("{name}: vertex consistency"),
            &series,
            &plots.join(format!("real-{name}.png")),
        )?;
        writeln!(
            pictures,
            "\n![{name}: vertex consistency over time, all methods](results/real-{name}.png)\n"
        )?;
        eprintln!("experiments: {name} done");
    }
    writeln!(
        md,
        "\nThe default ({}) has the highest mean vertex consistency (ties at three decimals \
         count) on {} of {} real sequences{}. Ours, event by event: {}. Vertices change cluster for two reasons: merges and splits \
         (a new id counts as a change for every vertex it takes), and, with no event at all, \
         ids that move to a neighbouring part when a limb travels far between frames and its \
         propagated 3-D centroid lands in the next branch (each part takes the id of the \
         oldest seed inside it). EM, started from our first frame, moves each Gaussian a \
         little per frame, never merges or splits, and keeps its ids.",
        Method::default(),
        ahead.len(),
        cases.len(),
        if ahead.is_empty() {
            String::new()
        } else {
            format!(" ({})", ahead.join(", "))
        },
        events.join("; ")
    )?;
    *md += &pictures;
    Ok(())
}
