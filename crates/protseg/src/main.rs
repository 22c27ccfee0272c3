//! The `protseg` command line.
#![allow(clippy::print_stderr)]

use protseg::cli::{Cli, Command};
use std::process::ExitCode;

/// `eprintln!` that survives a closed or failing standard error: a message is a courtesy, and
/// losing it must not turn a command's outcome into a panic (status 101).
macro_rules! note {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        let _ = writeln!(std::io::stderr(), $($arg)*);
    }};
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
    use clap::FromArgMatches;
    let matches = protseg::cli::command().get_matches();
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
        Command::Embed(args) => commands::embed(&args),
        Command::Eval(args) => commands::eval(&args),
        Command::Render(args) => commands::render(&args),
        Command::Export(args) => commands::export(&args),
        Command::View(args) => commands::view(&args),
        Command::Demo { out, force, quiet } => commands::demo(&out, force, quiet),
        Command::Completions { shell } => commands::completions(shell),
        Command::Classify(command) => commands::classify(&command),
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
        Failure {
            status: run_status(&e),
            message: e.to_string(),
        }
    }
}

/// The exit status of a run's error: 2 for bad input (also when every frame failed for its
/// input), 1 for a solver or a write that failed, 0 for a finished run asked to resume.
fn run_status(e: &protseg::segment::Error) -> u8 {
    use protseg::segment::Error as E;
    match e {
        E::Voxel(protseg::voxel::Error::Write { .. }) => 1,
        E::Voxel(_) | E::Usage(_) | E::Config(_) => 2,
        E::Finished(_) => 0,
        E::AllFailed { input, .. } => 1 + u8::from(*input),
        E::Stopped { source, .. } => run_status(source),
    }
}

mod run;

mod commands {
    use super::Failure;
    pub use super::run::{classify, completions, demo, eval, export, render, segment, view};
    use protseg::cli::EmbedArgs;
    use protseg::config::{Config, Neighbors};
    use protseg::voxel::{npy, write_atomic};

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
        // The segmentation's checks of the same options, before any work.
        let plan = Config {
            lle: args.lle.clone(),
            voxel_size: args.voxel_size,
            ..Config::default()
        }
        .check()
        .map_err(|e| Failure::usage(e.0))?;
        for name in ["embedding.npy", "eigenvalues.npy"] {
            protseg::target::file(&args.out.join(name), args.force, "--out")?;
        }
        set_threads(args.threads)?;
        let options = ReadOptions {
            voxel_size: args.voxel_size,
            fill: Fill::Solid,
        };
        let frame = protseg::voxel::frame::read_frame(&args.frame, &options)?;
        protseg::segment::check_voxel_size(&args.frame, args.voxel_size, frame.format.is_mesh())?;
        let k = match args.lle.neighbors {
            Neighbors::Auto => {
                let choice = protseg::graph::choose_k_from_data(&frame.points)?;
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
            Neighbors::Fixed(k) => k,
        };
        let params = protseg::lle::Params {
            k,
            ..plan.tracker().lle.clone()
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
                let is_mesh = frame.format.is_mesh();
                protseg::segment::check_voxel_size(file, voxel_size, is_mesh)?;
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
