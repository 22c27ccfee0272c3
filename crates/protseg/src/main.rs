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
    /// Describe a frame file as one line of JSON.
    Info {
        /// A frame file.
        file: PathBuf,
    },
    /// Generate a synthetic walk, segment it, score it and draw it.
    Demo {
        /// Where the outputs go.
        #[arg(long, default_value = "protseg-demo")]
        out: PathBuf,
    },
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let name = match cli.command {
        Command::Segment { .. } => "segment",
        Command::Embed { .. } => "embed",
        Command::Eval { .. } => "eval",
        Command::Info { .. } => "info",
        Command::Demo { .. } => "demo",
    };
    eprintln!(
        "protseg {name}: not implemented yet in protseg {}",
        protseg::VERSION
    );
    ExitCode::from(1)
}
