//! What the command's test files share: running the binary, a scratch folder, its stderr.
#![allow(clippy::unwrap_used, dead_code)]

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Runs `protseg` with `args` and waits for it.
pub fn protseg(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_protseg"))
        .args(args)
        .output()
        .unwrap()
}

/// An empty folder `group/name` under the target's temporary folder.
pub fn scratch(group: &str, name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(group)
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// The standard error of a finished command, as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}
