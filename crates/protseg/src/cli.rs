//! The command line's grammar: every command, option and help text of the `protseg` binary.
//! It lives in the library so that `cargo xtask man` and the shell completions are made from
//! the same definitions the binary parses with.

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

/// What the exit status means, shown at the end of `--help`.
pub const EXIT_STATUS: &str = "\
Exit status: 0 done; 1 failed (a solver, a write the machine refused); 2 bad input (an option,
a file, an output folder that is not empty). Run `protseg COMMAND --help` for the details.";

/// Model-free, temporally coherent segmentation of moving 3-D articulated bodies into their
/// parts (Cuzzolin, Mateus and Horaud).
#[derive(Debug, Parser)]
#[command(name = "protseg", version, after_help = EXIT_STATUS)]
pub struct Cli {
    /// The command to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The commands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Segment a sequence of frames into body parts with stable identities.
    ///
    /// Writes `DIR/labels/<stem>.npy` (one int32 label per voxel, in the file's order; -1 for
    /// none), `DIR/trajectories.csv`, `events.json`, `contacts.json` and `summary.json`.
    #[command(
        allow_negative_numbers = true,
        override_usage = "protseg segment [OPTIONS] <INPUT> --out <DIR>\n       protseg segment [OPTIONS] --print-config"
    )]
    Segment(SegmentArgs),
    /// The LLE embedding of one frame.
    ///
    /// Writes DIR/embedding.npy ((N, D) float64, input order, unit covariance; NaN rows for
    /// points left out of the largest connected component) and DIR/eigenvalues.npy (the D
    /// selected eigenvalues of M).
    #[command(allow_negative_numbers = true)]
    Embed(EmbedArgs),
    /// Score segmentations against ground truth (`--help` defines the scores).
    ///
    /// JSON on standard output (or in --out), the same shape for one --pred or several:
    /// `{"runs": [{"pred", "frames", "mean"}, ...], "frames", "mean"}`, where the top-level
    /// "frames" and "mean" are the first run's. One line per run on standard error says the
    /// headline scores. The scores (docs/method.md, section 6; every one in [0, 1], higher
    /// is better):
    ///
    /// - consistency: per true part, one minus the total-variation distance between its
    ///   labels' shares in the frame and in the first frame, averaged; the mean is over the
    ///   frames after the first, `consistency_min` its lowest frame.
    /// - coarsening: per true part, the share of its voxels in its commonest label (1 when no
    ///   part is cut).
    /// - segmentation (limbs, extremities, bulk): the same per segment of a coarser a-priori
    ///   segmentation.
    /// - purity, ari, nmi: the clusters against that segmentation, which a single cluster
    ///   for everything does not win.
    /// - vertex_consistency (mesh truth): the share of vertices keeping their first frame's
    ///   label.
    ///
    /// Unassigned voxels (-1) count as one more label, so leaving voxels out never raises a
    /// score.
    Eval(EvalArgs),
    /// Describe a frame file as one line of JSON.
    ///
    /// Format, points, bounding box (and vertices, faces for a mesh; grid size for a grid).
    /// A mesh is described by its vertices unless --voxel-size is given, in which case it is
    /// voxelised and the points are its voxel centres.
    #[command(allow_negative_numbers = true)]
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
    /// Draw a finished segmentation as PNGs and/or a GIF.
    ///
    /// Voxels are coloured by cluster id (the same colour for the same id in every frame),
    /// optionally with centroid trajectories and the stick model drawn over them.
    #[command(allow_negative_numbers = true)]
    Render(RenderArgs),
    /// Write a finished segmentation as labelled, coloured PLY files, one per frame.
    ///
    /// Each `DIR/<stem>.ply` holds the frame's voxels with `x y z` (float), `label` (int, -1
    /// for none) and `red green blue` (uchar): the colour of an id is the same in every frame
    /// and in `protseg render` and `protseg view`. MeshLab, Blender, Open3D, trimesh and
    /// plyfile read them.
    Export(ExportArgs),
    /// Write a finished segmentation as one self-contained HTML page to look through.
    ///
    /// Points coloured by id, play/pause and a frame slider, an orbit camera (drag to turn,
    /// wheel to zoom), a legend of the ids, the merge/split events marked on the timeline,
    /// and toggles for the centroid trajectories, the skeleton of `export --bvh` and, for a
    /// run made with --model, the stick model and the ellipsoids. The page needs no network:
    /// open it in any browser.
    View(ViewArgs),
    /// Recognise actions from finished runs: train one model per action, then predict.
    ///
    /// The features are the tracked parts' centroids relative to the torso's, in units of
    /// the body's size, with their velocities (the paper's section 5); one Gaussian hidden
    /// Markov model per action is trained by Baum-Welch, and a run is given the action
    /// whose model finds it likeliest.
    #[command(subcommand)]
    Classify(ClassifyCommand),
    /// Generate a synthetic walk, segment it, score it and draw it.
    Demo {
        /// Where the outputs go.
        #[arg(short, long, default_value = "protseg-demo")]
        out: PathBuf,
        /// Write into --out even if it is not empty (files of the same names are replaced).
        #[arg(long)]
        force: bool,
        /// No progress on stderr.
        #[arg(short, long)]
        quiet: bool,
    },
    /// Print a shell completion script: `protseg completions bash > /etc/bash_completion.d/protseg`.
    Completions {
        /// The shell.
        shell: Shell,
    },
}

/// `protseg classify train` and `protseg classify predict`.
#[derive(Debug, Subcommand)]
pub enum ClassifyCommand {
    /// Train one model per action on labelled runs.
    Train {
        /// A CSV file with the header `run,action` and one line per run folder (relative to
        /// the file's folder, or absolute).
        #[arg(long)]
        labels: PathBuf,
        /// Where the model goes (JSON).
        #[arg(short, long)]
        out: PathBuf,
        /// Hidden states per action.
        #[arg(long, default_value_t = protseg_action::classify::Options::default().states)]
        states: usize,
        /// The vertical axis: x, y, z, or auto (found from each run's frames).
        #[arg(long, default_value = "auto")]
        up: String,
        /// Replace --out if it exists.
        #[arg(long)]
        force: bool,
    },
    /// The likeliest action of each run: CSV `run,action,score` on standard output (the
    /// score is the log-likelihood per frame).
    Predict {
        /// Finished runs of `protseg segment`.
        #[arg(required = true)]
        runs: Vec<PathBuf>,
        /// A model from `protseg classify train`.
        #[arg(long)]
        model: PathBuf,
        /// The vertical axis: x, y, z, or auto (found from each run's frames).
        #[arg(long, default_value = "auto")]
        up: String,
    },
}

/// The shells completions are written for.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Shell {
    /// Bash.
    Bash,
    /// Zsh.
    Zsh,
    /// Fish.
    Fish,
}

/// The options of `protseg segment`. Those of the segmentation ([`crate::config::Config`])
/// and --threads and --quiet can also be given in --config FILE.toml under the same names
/// (a flag on the command line wins over the file).
#[derive(Debug, clap::Args)]
pub struct SegmentArgs {
    /// A folder of frame files, a fixture folder, a glob, or a manifest.json (required).
    #[arg(required_unless_present = "print_config")]
    pub input: Option<PathBuf>,
    /// Where the labels, trajectories, events and summary go (required).
    #[arg(
        short,
        long,
        value_name = "DIR",
        required_unless_present = "print_config"
    )]
    pub out: Option<PathBuf>,
    /// The segmentation's options.
    #[command(flatten)]
    pub config: crate::config::Config,
    /// Deprecated: the clustering is named by --method (kmeans is lle-kmeans, kwise is
    /// lle-kwise, klines is lle-klines).
    #[arg(long, hide = true)]
    pub clustering: Option<String>,
    /// Also write the labelled PLY files here (as `protseg export RUN -o DIR`).
    #[arg(long, value_name = "DIR")]
    pub ply: Option<PathBuf>,
    /// Worker threads [default: all cores].
    #[arg(short = 'j', long, value_name = "N")]
    pub threads: Option<usize>,
    /// No progress on stderr.
    #[arg(short, long, conflicts_with = "verbose")]
    pub quiet: bool,
    /// A line on stderr for every frame as it is done.
    #[arg(short, long)]
    pub verbose: bool,
    /// A TOML file with any of these options (kebab-case names, e.g. `neighbors = 16`).
    #[arg(short, long = "config", value_name = "FILE")]
    pub config_file: Option<PathBuf>,
    /// Print the effective configuration (defaults, then --config, then the flags) as TOML
    /// that --config reads back, and exit.
    #[arg(long)]
    pub print_config: bool,
    /// Continue the interrupted run in --out from its last finished frame.
    #[arg(long, conflicts_with = "force")]
    pub resume: bool,
    /// Write into --out even if it is not empty: a previous run there is replaced.
    #[arg(long)]
    pub force: bool,
}

/// The options of `protseg embed`.
#[derive(Debug, clap::Args)]
pub struct EmbedArgs {
    /// A frame file.
    pub frame: PathBuf,
    /// Where embedding.npy and eigenvalues.npy go.
    #[arg(short, long)]
    pub out: PathBuf,
    /// The embedding's options, with `protseg segment`'s defaults.
    #[command(flatten)]
    pub lle: crate::config::LleOptions,
    /// Voxel size for mesh input (input units).
    #[arg(long, value_name = "SIZE")]
    pub voxel_size: Option<f64>,
    /// Worker threads [default: all cores].
    #[arg(short = 'j', long, value_name = "N")]
    pub threads: Option<usize>,
    /// No progress or notes on stderr.
    #[arg(short, long)]
    pub quiet: bool,
    /// Write into --out even if it already holds an embedding.
    #[arg(long)]
    pub force: bool,
}

/// The options of `protseg eval`.
#[derive(Debug, clap::Args)]
pub struct EvalArgs {
    /// The output folder of `protseg segment` (its labels/ are read); repeat to compare
    /// several segmentations of the same sequence.
    #[arg(long, required = true)]
    pub pred: Vec<PathBuf>,
    /// The ground truth: a fixture folder (manifest.json, frames/, truth/), or a mesh sequence.
    ///
    /// A mesh sequence is the one the run voxelised, when its vertices correspond from frame
    /// to frame: each vertex is labelled by its nearest voxel and scored by vertex
    /// consistency.
    #[arg(long)]
    pub truth: PathBuf,
    /// With mesh ground truth: a skinning decomposition's bone weights (SSD text file).
    ///
    /// Each voxel's truth is the heaviest bone of its nearest vertex, and the scores of a
    /// fixture are computed against it.
    #[arg(long)]
    pub bones: Option<PathBuf>,
    /// Write the JSON to this file instead of standard output.
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// Draw the scores over time to this PNG, one line per --pred.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Replace --out and --plot if they exist.
    #[arg(long)]
    pub force: bool,
    /// No summary line on standard error.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The options of `protseg render`.
#[derive(Debug, clap::Args)]
pub struct RenderArgs {
    /// The output folder of `protseg segment`.
    #[arg(value_name = "RUN")]
    pub dir: PathBuf,
    /// A folder for one `<stem>.png` per frame.
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// An animated GIF of the whole sequence.
    #[arg(long)]
    pub gif: Option<PathBuf>,
    /// The frames, if not where the run read them (summary.json's "input").
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// The camera: front, side, top, or AZIMUTH,ELEVATION in degrees.
    ///
    /// Azimuth 0 looks at the body's front, 90 at its left side; negative angles are
    /// accepted as they are (`--view -30,10`).
    #[arg(long, default_value = "front", allow_hyphen_values = true)]
    pub view: String,
    /// The axis that points up: x, y, z, or auto.
    ///
    /// auto: a fixture manifest's "up"; y for meshes; otherwise the longest axis of the
    /// first frame.
    #[arg(long, default_value = "auto")]
    pub up: String,
    /// Picture width, pixels.
    #[arg(long, default_value_t = 480)]
    pub width: u32,
    /// Picture height, pixels.
    #[arg(long, default_value_t = 480)]
    pub height: u32,
    /// Draw each cluster's centroid trajectory (trajectories.csv) up to the frame.
    #[arg(long)]
    pub trajectories: bool,
    /// Draw the stick model: sticks and joints (model.json, from `segment --model`).
    #[arg(long)]
    pub model: bool,
    /// Frames per second of the GIF.
    #[arg(long, default_value_t = 10.0)]
    pub fps: f64,
    /// Write into a non-empty --out and replace --gif if they exist.
    #[arg(long)]
    pub force: bool,
    /// No progress on stderr.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The options of `protseg export`.
#[derive(Debug, clap::Args)]
pub struct ExportArgs {
    /// The output folder of `protseg segment`.
    #[arg(value_name = "RUN")]
    pub dir: PathBuf,
    /// A folder for one `<stem>.ply` per frame (`--ply DIR`, its first spelling, also works).
    #[arg(short, long, visible_alias = "ply", value_name = "DIR", required_unless_present_any = ["poses", "angles", "angles_plot", "bvh"])]
    pub out: Option<PathBuf>,
    /// Each part's rigid pose per frame, as CSV: frame,stem,id,qw,qx,qy,qz,tx,ty,tz,residual.
    ///
    /// A part's pose maps its voxels in the frame where it was first seen onto its voxels
    /// now (trimmed ICP); the residual is the fit's root mean square distance in voxels.
    #[arg(long, value_name = "FILE")]
    pub poses: Option<PathBuf>,
    /// The angle at each joint of the skeleton per frame, as CSV: frame,stem,parent,child,degrees.
    #[arg(long, value_name = "FILE")]
    pub angles: Option<PathBuf>,
    /// The angles of --angles drawn over the frames, a line per joint, as PNG.
    #[arg(long, value_name = "FILE.png")]
    pub angles_plot: Option<PathBuf>,
    /// The skeleton animated by the parts' poses, as BVH (Blender, MotionBuilder).
    ///
    /// Rooted at the part the others join, one joint per joint of the first frame's stick
    /// model; parts born later are left out, a part lost for a while keeps its last pose.
    #[arg(long, value_name = "FILE")]
    pub bvh: Option<PathBuf>,
    /// Frames per second of the BVH, where the input (a fixture's manifest) does not say.
    #[arg(long, value_name = "F")]
    pub fps: Option<f64>,
    /// The frames, if not where the run read them (summary.json's "input").
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Write into --out even if it is not empty (files of the same names are replaced).
    #[arg(long)]
    pub force: bool,
    /// No progress on stderr.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The options of `protseg view`.
#[derive(Debug, clap::Args)]
pub struct ViewArgs {
    /// The output folder of `protseg segment`.
    #[arg(value_name = "RUN")]
    pub dir: PathBuf,
    /// The HTML file to write.
    #[arg(short, long, default_value = "viewer.html")]
    pub out: PathBuf,
    /// The frames, if not where the run read them (summary.json's "input").
    #[arg(long)]
    pub input: Option<PathBuf>,
    /// Points per frame in the page at most: larger frames are thinned evenly (the file
    /// grows by about 9 bytes a point).
    #[arg(long, default_value_t = 20_000)]
    pub max_points: usize,
    /// The axis that points up: x, y, z, or auto (as for `protseg render`).
    #[arg(long, default_value = "auto")]
    pub up: String,
    /// Replace --out if it exists.
    #[arg(long)]
    pub force: bool,
    /// No progress on stderr.
    #[arg(short, long)]
    pub quiet: bool,
}

/// The whole command line, for help, man pages and completions.
pub fn command() -> clap::Command {
    use clap::CommandFactory;
    Cli::command()
}

/// Parses `--up`: `auto` is `None`.
pub fn up_axis(text: &str) -> Result<Option<usize>, String> {
    match text {
        "auto" => Ok(None),
        "x" => Ok(Some(0)),
        "y" => Ok(Some(1)),
        "z" => Ok(Some(2)),
        other => Err(format!("--up '{other}': expected x, y, z or auto")),
    }
}
