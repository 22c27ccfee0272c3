//! The project's tasks, run as `cargo xtask <task>` (an alias in `.cargo/config.toml`).
#![allow(clippy::print_stdout, clippy::print_stderr)]

mod actions;
mod bench;
mod experiments;
mod fixtures;
mod fuzz;
mod motion;
mod real;
mod samples;
mod soak;
mod wheel;

use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::process::ExitCode;

#[derive(Debug, Parser)]
#[command(name = "cargo xtask", about = "protseg's build tasks")]
struct Cli {
    #[command(subcommand)]
    task: Task,
}

#[derive(Debug, Subcommand)]
enum Task {
    /// Generate synthetic articulated-body sequences with ground truth.
    ///
    /// With no option, regenerates the committed set in `fixtures/`. With `--out`, writes the
    /// sequences asked for there. `--check` verifies that `fixtures/` is exactly what the
    /// generator produces now; `--preview` draws a few frames of each sequence as a PNG.
    Fixtures(Box<fixtures::Args>),
    /// Write a sample of every file protseg writes, for other tools to read back.
    IoSamples {
        /// Where the samples go.
        dir: PathBuf,
    },
    /// The paper's experiments on our fixtures: docs/results.md and its plots.
    Experiments(experiments::Args),
    /// Benchmarks of every stage against references.
    Bench {
        /// Sections to run (io, neighbours, lle, factor, clustering, transfer, pipeline, frames,
        /// growth, render); default: all.
        sections: Vec<String>,
    },
    /// Fuzz every reader for a while on the stable toolchain; inputs that panic are kept in
    /// fuzz/seeds.
    Fuzz {
        /// Minutes to run.
        #[arg(long, default_value_t = 10.0)]
        minutes: f64,
    },
    /// A long generated walk through `protseg segment`: memory and time per frame sampled,
    /// docs/soak.md written; fails when memory grows or frames slow down.
    Soak(soak::Args),
    /// Labelled datasets of synthetic actions (9 actions; a tuning and a validation set of 216
    /// sequences each), segmented, and the action classifiers cross-validated on unseen
    /// bodies: the "Action recognition" section of docs/results.md.
    Actions(actions::Args),
    /// The motion outputs (poses, joint angles, the skeleton's joints) on the committed
    /// fixtures against their ground truth: the "Motion capture" section of docs/results.md.
    Motion(motion::Args),
    /// The real sequences of ../shared/data at several heights and frame strides, the default
    /// beside EM and the transfer alone, tuning and validation sets apart: docs/real.md.
    Real(real::Args),
    /// The man pages of the `protseg` command (protseg.1 and protseg-COMMAND.1) and its shell
    /// completions (bash, zsh, fish), from the same definitions the binary parses with.
    Man {
        /// Where they go.
        #[arg(long, default_value = "target/man")]
        out: PathBuf,
    },
    /// The Python package as an abi3 wheel, built by maturin (installed into target/wheel-venv
    /// on first use), for `pip install` where there is no Rust toolchain; prints its path.
    Wheel {
        /// Where the wheel goes (any older wheel there is removed).
        #[arg(long, default_value = "target/wheels")]
        out: PathBuf,
    },
    /// (Used by `bench`.) Embed one walk frame and print the peak memory.
    #[command(hide = true)]
    BenchEmbedPeak {
        /// Voxels of body height.
        height: u32,
    },
}

/// `cargo xtask man`: one page for the command and one for each of its commands.
fn man(out: &std::path::Path) -> anyhow::Result<()> {
    use anyhow::Context as _;
    std::fs::create_dir_all(out).with_context(|| format!("{}", out.display()))?;
    let command = protseg::cli::command();
    let mut pages = vec![("protseg".to_string(), command.clone())];
    for sub in command.get_subcommands() {
        let name = format!("protseg-{}", sub.get_name());
        let page = sub
            .clone()
            .display_name(&name)
            .bin_name(format!("protseg {}", sub.get_name()));
        pages.push((name, page));
    }
    for (name, page) in pages {
        let mut bytes = Vec::new();
        clap_mangen::Man::new(page)
            .title(name.to_uppercase())
            .render(&mut bytes)?;
        let path = out.join(format!("{name}.1"));
        std::fs::write(&path, bytes).with_context(|| format!("{}", path.display()))?;
    }
    for (shell, file) in [
        (clap_complete::Shell::Bash, "protseg.bash"),
        (clap_complete::Shell::Zsh, "_protseg"),
        (clap_complete::Shell::Fish, "protseg.fish"),
    ] {
        let mut bytes = Vec::new();
        clap_complete::generate(shell, &mut protseg::cli::command(), "protseg", &mut bytes);
        std::fs::write(out.join(file), bytes)?;
    }
    println!("man pages and completions -> {}", out.display());
    Ok(())
}

/// The workspace root (the parent of this crate's directory).
pub fn workspace_root() -> PathBuf {
    let manifest_dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    manifest_dir
        .parent()
        .map(PathBuf::from)
        .unwrap_or(manifest_dir)
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.task {
        Task::Fixtures(args) => fixtures::run(*args),
        Task::IoSamples { dir } => samples::run(&dir).map(|()| ExitCode::SUCCESS),
        Task::Bench { sections } => bench::run(&sections),
        Task::Experiments(args) => experiments::run_all(&args).map(|()| ExitCode::SUCCESS),
        Task::BenchEmbedPeak { height } => bench::embed_peak(height),
        Task::Soak(args) => soak::run(&args),
        Task::Fuzz { minutes } => fuzz::run(minutes),
        Task::Man { out } => man(&out).map(|()| ExitCode::SUCCESS),
        Task::Actions(args) => actions::run(&args).map(|()| ExitCode::SUCCESS),
        Task::Motion(args) => motion::run(&args).map(|()| ExitCode::SUCCESS),
        Task::Real(args) => real::run(&args).map(|()| ExitCode::SUCCESS),
        Task::Wheel { out } => wheel::run(&out).map(|()| ExitCode::SUCCESS),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::from(1)
        }
    }
}
