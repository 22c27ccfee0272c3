//! `cargo xtask wheel`: the Python package as an abi3 wheel (one file for every CPython from
//! 3.9 on this platform), built by maturin in a virtual environment of its own, so that a
//! Python user installs it with `pip install` and no Rust toolchain.

use anyhow::{Context as _, bail};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The maturin that builds it, as `scripts/requirements-python.txt` pins it.
const MATURIN: &str = "maturin==1.16.0";

/// Builds the wheel into `out` and prints its path.
pub fn run(out: &Path) -> anyhow::Result<()> {
    let root = crate::workspace_root();
    let venv = root.join("target").join("wheel-venv");
    let maturin = venv.join("bin").join("maturin");
    if !maturin.exists() {
        run_checked(Command::new("python3").arg("-m").arg("venv").arg(&venv))
            .context("python3 -m venv (on Debian: apt-get install python3-venv)")?;
        run_checked(Command::new(venv.join("bin").join("pip")).args([
            "install",
            "--quiet",
            "--disable-pip-version-check",
            MATURIN,
        ]))?;
    }
    let out = if out.is_absolute() {
        out.to_path_buf()
    } else {
        root.join(out)
    };
    // Only this build's wheel is left in `out`, so that `out/*.whl` names it.
    for old in wheels(&out)? {
        std::fs::remove_file(&old).with_context(|| format!("{}", old.display()))?;
    }
    run_checked(
        Command::new(&maturin)
            .args(["build", "--release", "--quiet", "--manifest-path"])
            .arg(root.join("crates/protseg-py/Cargo.toml"))
            .arg("--out")
            .arg(&out),
    )?;
    match wheels(&out)?.as_slice() {
        [wheel] => {
            println!("{}", wheel.display());
            Ok(())
        }
        found => bail!(
            "{}: expected one wheel, found {}",
            out.display(),
            found.len()
        ),
    }
}

/// The `.whl` files in `dir` (none if it does not exist).
fn wheels(dir: &Path) -> anyhow::Result<Vec<PathBuf>> {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return Ok(Vec::new());
    };
    let mut found: Vec<PathBuf> = entries
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|e| e == "whl"))
        .collect();
    found.sort();
    Ok(found)
}

fn run_checked(command: &mut Command) -> anyhow::Result<()> {
    let status = command
        .status()
        .with_context(|| format!("cannot run {command:?}"))?;
    if !status.success() {
        bail!("{command:?} failed: {status}");
    }
    Ok(())
}
