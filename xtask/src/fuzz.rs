//! `cargo xtask fuzz --minutes N`: the stable fuzzer of `protseg_tests::fuzz` on every reader
//! for N minutes, rounds of fresh random seeds; an input that makes a reader panic is kept in
//! `fuzz/seeds/<reader>/`, so that `cargo test` replays it from then on. The outcome goes to
//! `docs/fuzz.md`.

use anyhow::Result;
use protseg_tests::fuzz::{TARGETS, corpus, keep, run as fuzz};
use std::process::ExitCode;
use std::time::{Duration, Instant, SystemTime};

/// Mutations per reader and round.
const ROUND: usize = 200_000;

pub fn run(minutes: f64) -> Result<ExitCode> {
    anyhow::ensure!(
        minutes.is_finite() && minutes > 0.0,
        "--minutes must be positive"
    );
    let deadline = Instant::now() + Duration::from_secs_f64(minutes * 60.0);
    let mut seed = SystemTime::now()
        .duration_since(SystemTime::UNIX_EPOCH)
        .map_or(1, |d| d.as_nanos() as u64);
    std::panic::set_hook(Box::new(|_| {}));
    let (mut rounds, mut kept) = (0usize, Vec::new());
    while Instant::now() < deadline {
        for (name, target) in TARGETS {
            // Mutations of the seeds only: a kept failure would end every round at once
            // (`cargo test` replays those).
            let inputs: Vec<Vec<u8>> = corpus(name)?
                .into_iter()
                .filter(|(path, _)| {
                    !path
                        .file_name()
                        .is_some_and(|n| n.to_string_lossy().starts_with("failed-"))
                })
                .map(|c| c.1)
                .collect();
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            if let Some(bad) = fuzz(target, &inputs, ROUND, seed) {
                let path = keep(name, &bad)?;
                eprintln!(
                    "fuzz: {name} panics on {} bytes, kept as {}",
                    bad.len(),
                    path.display()
                );
                if !kept.contains(&path) {
                    kept.push(path);
                }
            }
        }
        rounds += 1;
    }
    let _ = std::panic::take_hook();
    let line = format!(
        "{rounds} rounds of {ROUND} mutations on each of the {} readers ({}) in {minutes} \
         min, {} inputs in all: {}",
        TARGETS.len(),
        TARGETS.map(|t| t.0).join(", "),
        rounds * ROUND * TARGETS.len(),
        if kept.is_empty() {
            "no panic".to_string()
        } else {
            format!(
                "{} inputs that panic, kept in fuzz/seeds (commit them)",
                kept.len()
            )
        }
    );
    println!("fuzz: {line}");
    let report = format!(
        "# Fuzzing the readers\n\nWritten by `cargo xtask fuzz --minutes {minutes}` (do not \
         edit by hand): every reader of `protseg-voxel` fed random mutations of its corpus \
         (`fuzz/seeds/<reader>/`, seeded from the clock) on the stable toolchain, panics \
         caught. `cargo test` replays the corpus and 2 million mutations per reader from a \
         fixed seed (`tests/tests/fuzz.rs`).\n\n- {line}.\n"
    );
    let path = crate::workspace_root().join("docs").join("fuzz.md");
    std::fs::write(&path, report)?;
    Ok(if kept.is_empty() {
        ExitCode::SUCCESS
    } else {
        ExitCode::from(1)
    })
}
