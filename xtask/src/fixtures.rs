//! `cargo xtask fixtures`: the synthetic sequences, their committed subset and previews.

use anyhow::{Context, Result, bail};
use protseg_body::{Corruption, Corruptions, FIXTURES, Generated, Spec, Up, generate};
use protseg_render::{Camera, Image, View, Viewport, render};
use protseg_voxel::{fixture, palette};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Options of `cargo xtask fixtures`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Write the sequences here instead of regenerating the committed set.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Fail if `fixtures/` differs from what the generator produces now.
    #[arg(long, conflicts_with_all = ["out", "preview"])]
    check: bool,
    /// Write the validation set (sequences no default is tuned on: other heights, up axes,
    /// frame rates, corruptions and seeds) to `--out`, default `target/validation`.
    #[arg(long, conflicts_with_all = ["check", "preview"])]
    validation: bool,
    /// Draw frames of each sequence, coloured by link, to `docs/img/fixture-<name>.png`
    /// (or to `--out`).
    #[arg(long)]
    preview: bool,
    /// Fixtures to generate (repeatable; default: all).
    #[arg(long = "motion", value_name = "NAME")]
    motions: Vec<String>,
    /// Voxels along the body's largest dimension (the human's standing height).
    #[arg(long, default_value_t = 200)]
    height: u32,
    /// Number of frames (default: the motion's own length, 30 to 50, at `--every`).
    #[arg(long)]
    frames: Option<usize>,
    /// Keep one of every this many of the motion's frames (4: four times the motion between
    /// frames).
    #[arg(long, default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..))]
    every: u32,
    /// Keep only a one-voxel surface shell instead of the solid.
    #[arg(long)]
    surface: bool,
    /// The up axis of the output grid.
    #[arg(long, default_value = "z", value_parser = ["z", "y"])]
    up: String,
    /// Seed of all random corruptions (each may override it with `STRENGTH@SEED`).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Remove each voxel with this probability (`STRENGTH[@SEED]`).
    #[arg(long, value_name = "P[@SEED]")]
    dropout: Option<Corruption>,
    /// Remove boundary voxels and add voxels next to the boundary, each with this probability.
    #[arg(long, value_name = "P[@SEED]")]
    noise: Option<Corruption>,
    /// Cut a gap this many voxels wide across each wrist (fingers, forelegs).
    #[arg(long, value_name = "VOXELS[@SEED]")]
    holes: Option<Corruption>,
    /// Remove the head (thumb) for a run of frames covering this fraction of the sequence.
    #[arg(long, value_name = "FRACTION[@SEED]")]
    missing: Option<Corruption>,
    /// Add this many small disconnected blobs per frame, on average.
    #[arg(long, value_name = "COUNT[@SEED]")]
    clutter: Option<Corruption>,
    /// Bridge the legs (hind legs, two fingers) along this fraction of their length.
    #[arg(long = "fuse-legs", value_name = "FRACTION[@SEED]")]
    fuse_legs: Option<Corruption>,
}

/// The committed set: every fixture at low resolution and with few frames (the whole motion,
/// sampled more coarsely in time), plus one corrupted walk. Small enough for the repository
/// (about 10 MB) and for fast tests; anything larger is generated when needed.
const COMMITTED_HEIGHT: u32 = 64;
const COMMITTED_FRAMES: usize = 20;

fn committed_set() -> Vec<(String, Spec)> {
    let mut set: Vec<(String, Spec)> = FIXTURES
        .iter()
        .map(|(name, _, _)| {
            let mut spec = Spec::new(name);
            spec.height = COMMITTED_HEIGHT;
            spec.frames = Some(COMMITTED_FRAMES);
            (name.to_string(), spec)
        })
        .collect();
    let mut corrupted = Spec::new("walk");
    corrupted.height = COMMITTED_HEIGHT;
    corrupted.frames = Some(COMMITTED_FRAMES);
    corrupted.seed = 1;
    corrupted.corruptions = Corruptions {
        noise: Some(Corruption {
            strength: 0.05,
            seed: None,
        }),
        holes: Some(Corruption {
            strength: 1.0,
            seed: None,
        }),
        clutter: Some(Corruption {
            strength: 3.0,
            seed: None,
        }),
        ..Corruptions::default()
    };
    set.push(("walk-corrupted".to_string(), corrupted));
    set
}

impl Args {
    fn custom_options_given(&self) -> bool {
        !self.motions.is_empty()
            || self.height != 200
            || self.frames.is_some()
            || self.every != 1
            || self.surface
            || self.up != "z"
            || self.seed != 0
            || self.dropout.is_some()
            || self.noise.is_some()
            || self.holes.is_some()
            || self.missing.is_some()
            || self.clutter.is_some()
            || self.fuse_legs.is_some()
    }

    fn specs(&self) -> Result<Vec<(String, Spec)>> {
        let names: Vec<String> = if self.motions.is_empty() {
            FIXTURES.iter().map(|f| f.0.to_string()).collect()
        } else {
            self.motions.clone()
        };
        names
            .into_iter()
            .map(|name| {
                if !FIXTURES.iter().any(|f| f.0 == name) {
                    let known: Vec<&str> = FIXTURES.iter().map(|f| f.0).collect();
                    bail!("unknown motion '{name}' (known: {})", known.join(", "));
                }
                let spec = Spec {
                    fixture: name.clone(),
                    height: self.height,
                    frames: self.frames,
                    every: self.every as usize,
                    reverse: false,
                    surface: self.surface,
                    up: if self.up == "y" { Up::Y } else { Up::Z },
                    seed: self.seed,
                    corruptions: Corruptions {
                        dropout: self.dropout,
                        noise: self.noise,
                        holes: self.holes,
                        missing: self.missing,
                        clutter: self.clutter,
                        fuse: self.fuse_legs,
                    },
                    variation: Default::default(),
                };
                Ok((name, spec))
            })
            .collect()
    }
}

/// Generates the sequences on all cores, keeping their order.
fn generate_all(specs: &[(String, Spec)]) -> Result<Vec<Generated>> {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut results: Vec<Option<Result<Generated>>> = (0..specs.len()).map(|_| None).collect();
    std::thread::scope(|scope| {
        for (chunk_specs, chunk_results) in specs
            .chunks(specs.len().div_ceil(threads).max(1))
            .zip(results.chunks_mut(specs.len().div_ceil(threads).max(1)))
        {
            scope.spawn(move || {
                for ((name, spec), slot) in chunk_specs.iter().zip(chunk_results) {
                    *slot = Some(generate(spec).with_context(|| format!("fixture {name}")));
                }
            });
        }
    });
    results
        .into_iter()
        .map(|r| r.unwrap_or_else(|| bail!("a generator thread stopped early")))
        .collect()
}

pub fn run(args: Args) -> Result<ExitCode> {
    let root = crate::workspace_root();
    if args.check {
        return check(&root.join("fixtures"));
    }
    let specs = if args.validation {
        protseg_body::validation_set()
    } else if args.out.is_some() || args.preview {
        args.specs()?
    } else {
        if args.custom_options_given() {
            bail!(
                "options that choose sequences need --out DIR (or --preview); without them the committed set is regenerated"
            );
        }
        committed_set()
    };
    let sequences = generate_all(&specs)?;
    if args.preview {
        let dir = args
            .out
            .clone()
            .unwrap_or_else(|| root.join("docs").join("img"));
        std::fs::create_dir_all(&dir).with_context(|| format!("creating {}", dir.display()))?;
        for ((name, _), seq) in specs.iter().zip(&sequences) {
            let path = dir.join(format!("fixture-{name}.png"));
            let png = preview(seq)?;
            protseg_voxel::write_atomic(&path, &png)?;
            println!("{}", path.display());
        }
        return Ok(ExitCode::SUCCESS);
    }
    let out = match (&args.out, args.validation) {
        (Some(out), _) => out.clone(),
        (None, true) => root.join("target").join("validation"),
        (None, false) => root.join("fixtures"),
    };
    for ((name, _), seq) in specs.iter().zip(&sequences) {
        let dir = out.join(name);
        let files = fixture::encode_fixture(&seq.manifest, &seq.frames)?;
        let stale = not_generated(&dir, &files);
        if !stale.is_empty() && !dir.join("manifest.json").is_file() {
            bail!(
                "{} holds files of another sequence ({}, ...): remove them or choose another --out",
                dir.display(),
                stale[0].display()
            );
        }
        fixture::write_fixture(&dir, &seq.manifest, &seq.frames)?;
        // A fixture written here before, with more frames: its extra frames would be read as
        // part of this one.
        for path in stale {
            std::fs::remove_file(&path).with_context(|| format!("removing {}", path.display()))?;
        }
        let voxels: usize = seq.frames.iter().map(|f| f.points.len()).sum();
        println!(
            "{}: {} frames, {} voxels per frame on average",
            dir.display(),
            seq.frames.len(),
            voxels / seq.frames.len().max(1)
        );
    }
    Ok(ExitCode::SUCCESS)
}

/// The files in the `frames/` and `truth/` of the sequence directory `root` that are not among
/// `files` (relative paths).
fn not_generated(root: &Path, files: &[(PathBuf, Vec<u8>)]) -> Vec<PathBuf> {
    let mut out = Vec::new();
    for sub in ["frames", "truth"] {
        let Ok(entries) = std::fs::read_dir(root.join(sub)) else {
            continue;
        };
        for entry in entries.flatten() {
            let relative = Path::new(sub).join(entry.file_name());
            if !files.iter().any(|(r, _)| *r == relative) {
                out.push(entry.path());
            }
        }
    }
    out.sort();
    out
}

/// Compares `fixtures/` with the committed set, file by file.
fn check(dir: &Path) -> Result<ExitCode> {
    let specs = committed_set();
    let sequences = generate_all(&specs)?;
    let mut problems = Vec::new();
    for ((name, _), seq) in specs.iter().zip(&sequences) {
        let root = dir.join(name);
        let files = fixture::encode_fixture(&seq.manifest, &seq.frames)?;
        for (relative, bytes) in &files {
            let path = root.join(relative);
            match std::fs::read(&path) {
                Ok(on_disk) if on_disk == *bytes => {}
                Ok(_) => problems.push(format!("{} differs", path.display())),
                Err(_) => problems.push(format!("{} is missing", path.display())),
            }
        }
        for path in not_generated(&root, &files) {
            problems.push(format!("{} is not generated", path.display()));
        }
    }
    if problems.is_empty() {
        println!("fixtures: {} sequences match the generator", specs.len());
        Ok(ExitCode::SUCCESS)
    } else {
        for p in problems.iter().take(20) {
            eprintln!("fixtures: {p}");
        }
        eprintln!(
            "fixtures: {} problems; run `cargo xtask fixtures` and commit the result",
            problems.len()
        );
        Ok(ExitCode::from(1))
    }
}

/// Four evenly spaced frames, each from the front and from the side, coloured by link; every
/// panel at one scale (the one that fits the largest frame), each centred on its own frame.
fn preview(seq: &Generated) -> Result<Vec<u8>> {
    const PANEL: (u32, u32) = (240, 320);
    let n = seq.frames.len();
    let picks: Vec<usize> = (0..4).map(|k| k * (n - 1) / 3).collect();
    let up_axis = if seq.manifest.up.as_deref() == Some("y") {
        1
    } else {
        2
    };
    let points: Vec<Vec<[f64; 3]>> = picks
        .iter()
        .map(|&f| {
            seq.frames[f]
                .points
                .iter()
                .map(|p| p.map(f64::from))
                .collect()
        })
        .collect();
    let cameras = [
        Camera::new(View::FRONT, up_axis),
        Camera::new(View::SIDE, up_axis),
    ];
    let fits: Vec<Vec<Viewport>> = cameras
        .iter()
        .map(|cam| {
            points
                .iter()
                .map(|pts| Viewport::fit(cam, [pts.as_slice()], PANEL.0, PANEL.1, 1.0))
                .collect()
        })
        .collect();
    let scale = fits
        .iter()
        .flatten()
        .map(|v| v.scale)
        .fold(f64::INFINITY, f64::min);
    let mut rows = Vec::new();
    for (camera, fits) in cameras.iter().zip(&fits) {
        let images: Vec<Image> = picks
            .iter()
            .zip(&points)
            .zip(fits)
            .map(|((&f, pts), fit)| {
                let viewport = Viewport::centred(fit.centre(), scale, PANEL.0, PANEL.1, 1.0);
                let colours: Vec<_> = seq.frames[f]
                    .truth
                    .iter()
                    .map(|&l| palette::colour(l))
                    .collect();
                render(pts, &colours, camera, &viewport)
            })
            .collect();
        rows.push(Image::row(&images, 8));
    }
    Ok(Image::column(&rows, 8).to_png()?)
}
