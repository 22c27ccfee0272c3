//! The `protseg` command line.
#![allow(clippy::print_stderr)]

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

/// `eprintln!` that survives a closed or failing standard error: a message is a courtesy, and
/// losing it must not turn a command's outcome into a panic (status 101).
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
}

/// Model-free, temporally coherent segmentation of moving 3-D articulated bodies into their
/// parts (Cuzzolin, Mateus and Horaud).
#[derive(Debug, Parser)]
#[command(name = "protseg", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Segment a sequence of frames into body parts with stable identities: DIR/labels/<stem>.npy,
    /// DIR/trajectories.csv, DIR/events.json, DIR/contacts.json, DIR/summary.json.
    Segment(SegmentArgs),
    /// The LLE embedding of one frame: DIR/embedding.npy ((N, D) float64, input order, unit
    /// covariance; NaN rows for points left out of the largest connected component) and
    /// DIR/eigenvalues.npy (the D selected eigenvalues of M).
    Embed {
        /// A frame file.
        frame: PathBuf,
        /// Where embedding.npy and eigenvalues.npy go.
        #[arg(long)]
        out: PathBuf,
        /// Neighbours per point: a number, or "auto" for the largest of 10, 12, ..., 22 that
        /// gives no anomalous neighbourhoods (the paper's section 4.4.1).
        #[arg(long, default_value = "auto")]
        neighbors: String,
        /// Dimension of the embedding (eigenvectors 1..D) unless --eigenvectors is given.
        #[arg(long, default_value_t = 3)]
        dims: usize,
        /// Indices of the eigenvectors kept, 1 = the first after the constant one, e.g. 2,3,4.
        #[arg(long, value_delimiter = ',')]
        eigenvectors: Option<Vec<usize>>,
        /// Regularisation of the reconstruction weights (scikit-learn's convention).
        #[arg(long, default_value_t = 1e-3)]
        reg: f64,
        /// Voxel size for mesh input (input units).
        #[arg(long)]
        voxel_size: Option<f64>,
        /// Worker threads (default: all cores).
        #[arg(long)]
        threads: Option<usize>,
        /// No progress or notes on stderr.
        #[arg(long)]
        quiet: bool,
    },
    /// Score a segmentation against ground truth (docs/method.md 6): JSON with the scores of every
    /// frame and their means, on stdout or in --out.
    Eval {
        /// The output directory of `protseg segment` (its labels/ are read); repeat to compare
        /// several segmentations of the same sequence.
        #[arg(long, required = true)]
        pred: Vec<PathBuf>,
        /// The ground truth: a fixture directory (manifest.json, truth/), or the mesh sequence
        /// the run voxelised when its vertices correspond from frame to frame (each vertex
        /// labelled by its nearest voxel; scored by vertex consistency).
        #[arg(long)]
        truth: PathBuf,
        /// With mesh ground truth: a skinning decomposition's bone weights (SSD text file);
        /// each voxel's truth is the heaviest bone of its nearest vertex, and the scores of a
        /// fixture are computed against it.
        #[arg(long)]
        bones: Option<PathBuf>,
        /// Write the JSON here instead of stdout.
        #[arg(long)]
        out: Option<PathBuf>,
        /// Draw the scores over time to this PNG, one line per --pred.
        #[arg(long)]
        plot: Option<PathBuf>,
    },
    /// Describe a frame file as one line of JSON: format, points, bounding box (and vertices,
    /// faces for a mesh; grid size for a grid).
    ///
    /// A mesh is described by its vertices unless --voxel-size is given, in which case it is
    /// voxelised and the points are its voxel centres.
    Info {
        /// A frame file (.npy, .xyz, .txt, .csv, .ply, .binvox, .obj, .off).
        file: PathBuf,
        /// Voxelise a mesh at this size (input units) and describe its voxels.
        #[arg(long)]
        voxel_size: Option<f64>,
        /// With --voxel-size: keep a surface shell instead of the solid.
        #[arg(long)]
        surface: bool,
    },
    /// Draw a finished segmentation: one PNG per frame (--out) and/or a GIF (--gif), voxels
    /// coloured by cluster id (the same colour for the same id in every frame), optionally
    /// with centroid trajectories and the stick model drawn over them.
    Render(RenderArgs),
    /// Generate a synthetic walk, segment it, score it and draw it.
    Demo {
        /// Where the outputs go (must not hold a previous demo).
        #[arg(long, default_value = "protseg-demo")]
        out: PathBuf,
        /// No progress on stderr.
        #[arg(long)]
        quiet: bool,
    },
}

/// The options of `protseg segment`. Those of the segmentation ([`protseg::config::Config`])
/// and --threads and --quiet can also be given in --config FILE.toml under the same names
/// (a flag on the command line wins over the file).
#[derive(Debug, clap::Args)]
struct SegmentArgs {
    /// A directory of frame files, a glob, or a manifest.json.
    #[arg(required_unless_present = "print_config")]
    input: Option<PathBuf>,
    /// Where the labels, trajectories, events and summary go.
    #[arg(long, required_unless_present = "print_config")]
    out: Option<PathBuf>,
    #[command(flatten)]
    config: protseg::config::Config,
    /// Deprecated: the clustering is named by --method (kmeans is lle-kmeans, kwise is
    /// lle-kwise, klines is lle-klines).
    #[arg(long, hide = true)]
    clustering: Option<String>,
    /// Worker threads [default: all cores]
    #[arg(long)]
    threads: Option<usize>,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
    /// A TOML file with any of these options (kebab-case names, e.g. `neighbors = 16`).
    #[arg(long = "config")]
    config_file: Option<PathBuf>,
    /// Print the effective configuration (defaults, then --config, then the flags) as TOML
    /// that --config reads back, and exit.
    #[arg(long)]
    print_config: bool,
    /// Continue the interrupted run in --out from its last finished frame.
    #[arg(long)]
    resume: bool,
}

/// The options of `protseg render`.
#[derive(Debug, clap::Args)]
struct RenderArgs {
    /// The output directory of `protseg segment`.
    dir: PathBuf,
    /// A directory for one <stem>.png per frame.
    #[arg(long)]
    out: Option<PathBuf>,
    /// An animated GIF of the whole sequence.
    #[arg(long)]
    gif: Option<PathBuf>,
    /// The frames, if not where the run read them (summary.json's "input").
    #[arg(long)]
    input: Option<PathBuf>,
    /// The camera: front, side, top, or AZIMUTH,ELEVATION in degrees (azimuth 0 looks at the
    /// body's front, 90 at its left side).
    #[arg(long, default_value = "front")]
    view: String,
    /// The axis that points up: x, y, z, or auto (a fixture manifest's "up"; y for meshes;
    /// otherwise the longest axis of the first frame).
    #[arg(long, default_value = "auto")]
    up: String,
    /// Picture width, pixels.
    #[arg(long, default_value_t = 480)]
    width: u32,
    /// Picture height, pixels.
    #[arg(long, default_value_t = 480)]
    height: u32,
    /// Draw each cluster's centroid trajectory (trajectories.csv) up to the frame.
    #[arg(long)]
    trajectories: bool,
    /// Draw the stick model: sticks and joints (model.json, from `segment --model`).
    #[arg(long)]
    model: bool,
    /// Frames per second of the GIF.
    #[arg(long, default_value_t = 10.0)]
    fps: f64,
    /// No progress on stderr.
    #[arg(long)]
    quiet: bool,
}

/// A failure and the exit status it maps to: 2 for bad input, 1 for anything else.
struct Failure {
    status: u8,
    message: String,
}

impl Failure {
    fn usage(message: impl Into<String>) -> Self {
        Failure {
            status: 2,
            message: message.into(),
        }
    }

    fn other(message: impl Into<String>) -> Self {
        Failure {
            status: 1,
            message: message.into(),
        }
    }
}

/// Writes `text` to standard output. A reader that closed the pipe (`| head`) ends the
/// command quietly with status 0, as it asked for no more; any other failure (a full disk)
/// is a one-line error with status 1.
fn emit(text: &str) -> Result<(), Failure> {
    use std::io::Write;
    let mut stdout = std::io::stdout().lock();
    match stdout
        .write_all(text.as_bytes())
        .and_then(|()| stdout.flush())
    {
        Ok(()) => Ok(()),
        Err(e) if e.kind() == std::io::ErrorKind::BrokenPipe => Err(Failure {
            status: 0,
            message: String::new(),
        }),
        Err(e) => Err(Failure::other(format!(
            "cannot write to standard output: {e}"
        ))),
    }
}

impl From<protseg::lle::Error> for Failure {
    fn from(e: protseg::lle::Error) -> Self {
        use protseg::lle::Error as E;
        // Bad or unusable input is status 2; a solver that fails on good input is status 1.
        let status = match e {
            E::Solver(
                protseg::linalg::Error::NotConverged { .. }
                | protseg::linalg::Error::Factorisation(_),
            ) => 1,
            _ => 2,
        };
        Failure {
            status,
            message: e.to_string(),
        }
    }
}

impl From<protseg::graph::Error> for Failure {
    fn from(e: protseg::graph::Error) -> Self {
        Failure::usage(e.to_string())
    }
}

impl From<protseg::voxel::Error> for Failure {
    fn from(e: protseg::voxel::Error) -> Self {
        // Bad input is status 2; a write the machine refused is status 1.
        let status = match e {
            protseg::voxel::Error::Write { .. } => 1,
            _ => 2,
        };
        Failure {
            status,
            message: e.to_string(),
        }
    }
}

fn main() -> ExitCode {
    use clap::{CommandFactory, FromArgMatches};
    let matches = Cli::command().get_matches();
    let cli = match Cli::from_arg_matches(&matches) {
        Ok(cli) => cli,
        Err(e) => e.exit(),
    };
    let result = match cli.command {
        Command::Info {
            file,
            voxel_size,
            surface,
        } => commands::info(&file, voxel_size, surface),
        Command::Segment(args) => match matches.subcommand_matches("segment") {
            Some(given) => commands::segment(&args, given),
            None => Err(Failure::other("the segment command lost its arguments")),
        },
        Command::Embed {
            frame,
            out,
            neighbors,
            dims,
            eigenvectors,
            reg,
            voxel_size,
            threads,
            quiet,
        } => commands::embed(&commands::EmbedArgs {
            frame,
            out,
            neighbors,
            eigenvectors: eigenvectors.unwrap_or_else(|| (1..=dims).collect()),
            reg,
            voxel_size,
            threads,
            quiet,
        }),
        Command::Eval {
            pred,
            truth,
            bones,
            out,
            plot,
        } => commands::eval(
            &pred,
            &truth,
            bones.as_deref(),
            out.as_deref(),
            plot.as_deref(),
        ),
        Command::Render(args) => commands::render(&args),
        Command::Demo { out, quiet } => commands::demo(&out, quiet),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            if !f.message.is_empty() {
                note!("protseg: {}", f.message);
            }
            ExitCode::from(f.status)
        }
    }
}

impl From<protseg::segment::Error> for Failure {
    fn from(e: protseg::segment::Error) -> Self {
        use protseg::segment::Error as E;
        match e {
            E::Voxel(v) => v.into(),
            E::Usage(m) => Failure::usage(m),
            E::Config(m) => Failure::usage(m.0),
            E::AllFailed(_) => Failure::other(e.to_string()),
        }
    }
}

mod run;

mod commands {
    use super::Failure;
    pub use super::run::{demo, eval, render, segment};
    use protseg::voxel::{npy, write_atomic};
    use std::path::PathBuf;

    /// The options of `protseg embed`.
    pub struct EmbedArgs {
        pub frame: PathBuf,
        pub out: PathBuf,
        pub neighbors: String,
        pub eigenvectors: Vec<usize>,
        pub reg: f64,
        pub voxel_size: Option<f64>,
        pub threads: Option<usize>,
        pub quiet: bool,
    }

    /// Sets the number of worker threads for the whole process.
    pub fn set_threads(threads: Option<usize>) -> Result<(), Failure> {
        if let Some(t) = threads {
            if t == 0 {
                return Err(Failure::usage("--threads must be at least 1"));
            }
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build_global()
                .map_err(|e| Failure::other(format!("cannot start {t} threads: {e}")))?;
        }
        Ok(())
    }

    /// `protseg embed`.
    #[allow(clippy::print_stderr)]
    pub fn embed(args: &EmbedArgs) -> Result<(), Failure> {
        set_threads(args.threads)?;
        let options = ReadOptions {
            voxel_size: args.voxel_size,
            fill: Fill::Solid,
        };
        let frame = protseg::voxel::frame::read_frame(&args.frame, &options)?;
        let k = match args.neighbors.as_str() {
            "auto" => {
                let choice = protseg::graph::choose_k(
                    &frame.points,
                    &protseg::graph::DEFAULT_K_CANDIDATES,
                    protseg::graph::DEFAULT_JUMP,
                    protseg::graph::DEFAULT_TOLERANCE,
                )?;
                if !args.quiet {
                    let note = if choice.admissible {
                        ""
                    } else {
                        " (no candidate is free of anomalous neighbourhoods: the smallest is used)"
                    };
                    note!("protseg embed: k = {} chosen from the data{note}", choice.k);
                }
                choice.k
            }
            text => text.parse::<usize>().map_err(|_| {
                Failure::usage(format!(
                    "--neighbors '{text}' is neither a number nor 'auto'"
                ))
            })?,
        };
        let params = protseg::lle::Params {
            k,
            eigenvectors: args.eigenvectors.clone(),
            reg: args.reg,
            ..protseg::lle::Params::default()
        };
        let e = protseg::lle::embed(&frame.points, &params)?;
        let d = e.dims;
        let mut full = vec![f64::NAN; frame.points.len() * d];
        let mut left_out = frame.points.len();
        for (i, row) in e.rows() {
            full[i * d..(i + 1) * d].copy_from_slice(e.row(row));
            left_out -= 1;
        }
        std::fs::create_dir_all(&args.out)
            .map_err(|err| Failure::other(format!("{}: {err}", args.out.display())))?;
        write_atomic(
            &args.out.join("embedding.npy"),
            &npy::encode_f64(&[frame.points.len(), d], &full),
        )?;
        let mut values = e.eigenvalues.clone();
        values.sort_by(f64::total_cmp);
        write_atomic(
            &args.out.join("eigenvalues.npy"),
            &npy::encode_f64(&[d], &values),
        )?;
        if !args.quiet && left_out > 0 {
            note!(
                "protseg embed: {left_out} of {} points lie outside the largest of {} connected components: their rows are NaN",
                frame.points.len(),
                e.components
            );
        }
        Ok(())
    }
    use protseg::voxel::frame::{Contents, ReadOptions, read_contents};
    use protseg::voxel::mesh::Fill;
    use serde_json::json;
    use std::path::Path;

    /// `protseg info`: one line of JSON on stdout.
    #[allow(clippy::print_stdout)]
    pub fn info(file: &Path, voxel_size: Option<f64>, surface: bool) -> Result<(), Failure> {
        let options = ReadOptions {
            voxel_size,
            fill: if surface { Fill::Surface } else { Fill::Solid },
        };
        let line = match read_contents(file, &options)? {
            Contents::Mesh(mesh, format) => {
                let (lo, hi) = mesh.bounds();
                json!({
                    "format": format.name(),
                    "points": mesh.vertices.len(),
                    "bbox_min": lo,
                    "bbox_max": hi,
                    "vertices": mesh.vertices.len(),
                    "faces": mesh.triangles.len(),
                })
            }
            Contents::Frame(frame) => {
                let (lo, hi) = frame.bounds();
                let mut v = json!({
                    "format": frame.format.name(),
                    "points": frame.points.len(),
                    "bbox_min": lo,
                    "bbox_max": hi,
                });
                if let Some(g) = frame.grid {
                    v["grid"] = json!(g);
                }
                if let Some(m) = &frame.mesh {
                    v["vertices"] = json!(m.mesh.vertices.len());
                    v["faces"] = json!(m.mesh.triangles.len());
                    v["voxel_size"] = json!(m.voxels.pitch);
                }
                v
            }
        };
        super::emit(&format!("{line}\n"))
    }
}
