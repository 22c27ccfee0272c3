//! The `protseg` command line.
#![allow(clippy::print_stderr)]

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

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
    /// Segment a sequence of frames into body parts with stable identities.
    Segment {
        /// A directory of frame files, a glob, or a manifest.json.
        input: PathBuf,
        /// Where the labels, trajectories, events and summary go.
        #[arg(long)]
        out: PathBuf,
    },
    /// The LLE embedding of one frame.
    Embed {
        /// A frame file.
        frame: PathBuf,
        /// Where embedding.npy and eigenvalues.npy go.
        #[arg(long)]
        out: PathBuf,
    },
    /// Score a segmentation against ground truth.
    Eval {
        /// The output directory of `protseg segment`.
        #[arg(long)]
        pred: PathBuf,
        /// A ground-truth sequence (a fixture directory).
        #[arg(long)]
        truth: PathBuf,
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
    /// Generate a synthetic walk, segment it, score it and draw it.
    Demo {
        /// Where the outputs go.
        #[arg(long, default_value = "protseg-demo")]
        out: PathBuf,
    },
}

/// A failure and the exit status it maps to: 2 for bad input, 1 for anything else.
struct Failure {
    status: u8,
    message: String,
}

impl From<protseg::voxel::Error> for Failure {
    fn from(e: protseg::voxel::Error) -> Self {
        Failure {
            status: 2,
            message: e.to_string(),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Info {
            file,
            voxel_size,
            surface,
        } => commands::info(&file, voxel_size, surface),
        Command::Segment { .. } => not_yet("segment"),
        Command::Embed { .. } => not_yet("embed"),
        Command::Eval { .. } => not_yet("eval"),
        Command::Demo { .. } => not_yet("demo"),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("protseg: {}", f.message);
            ExitCode::from(f.status)
        }
    }
}

fn not_yet(name: &str) -> Result<(), Failure> {
    Err(Failure {
        status: 1,
        message: format!(
            "{name}: not implemented yet in protseg {}",
            protseg::VERSION
        ),
    })
}

mod commands {
    use super::Failure;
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
        println!("{line}");
        Ok(())
    }
}
