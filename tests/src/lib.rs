//! Whole-pipeline tests of protseg, on the committed fixtures and on the real data in
//! `../shared/data`. The tests live in `tests/`; this library only locates the data.

use std::path::PathBuf;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    dir.parent().map(PathBuf::from).unwrap_or(dir)
}

/// The committed fixtures directory.
pub fn fixtures_dir() -> PathBuf {
    workspace_root().join("fixtures")
}
