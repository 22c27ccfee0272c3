//! Whole-pipeline tests of protseg, on the committed fixtures and on the real data in
//! `../shared/data`. The tests live in `tests/`; this library locates the data and holds the
//! stable fuzzer ([`fuzz`]) that the tests and `cargo xtask fuzz` share.

use std::path::PathBuf;

pub mod fuzz;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    dir.parent().map(PathBuf::from).unwrap_or(dir)
}

/// The committed fixtures directory.
pub fn fixtures_dir() -> PathBuf {
    workspace_root().join("fixtures")
}

/// The real data directory `../shared/data` for the test `test`, or `None` when it is absent, as
/// in a user's fresh clone, with a notice on stderr (`cargo test -- --nocapture` shows it).
///
/// For CI's accounting: with `PROTSEG_REAL_DATA_LOG` set, a test that gets the data appends
/// its name to that file, so that `.ci/run` can check that every real-data test ran; with
/// `PROTSEG_REQUIRE_DATA` set, absent data fails the test instead of skipping it.
pub fn shared_data(test: &str) -> Option<PathBuf> {
    let dir = workspace_root().join("..").join("shared").join("data");
    if !dir.is_dir() {
        assert!(
            std::env::var_os("PROTSEG_REQUIRE_DATA").is_none(),
            "{test}: {} is absent and PROTSEG_REQUIRE_DATA is set",
            dir.display()
        );
        #[allow(clippy::print_stderr)]
        {
            eprintln!("NOTICE: {test} skipped: {} is absent", dir.display());
        }
        return None;
    }
    if let Some(log) = std::env::var_os("PROTSEG_REAL_DATA_LOG") {
        use std::io::Write;
        let line = format!("{test}\n");
        let written = std::fs::OpenOptions::new()
            .create(true)
            .append(true)
            .open(&log)
            .and_then(|mut f| f.write_all(line.as_bytes()));
        assert!(written.is_ok(), "cannot log {test} to {log:?}: {written:?}");
    }
    Some(dir)
}

/// The 26-connected component id of every point of a set of grid cells, and the number of
/// components.
pub fn components(cells: &[[i32; 3]]) -> (Vec<usize>, usize) {
    let index: std::collections::HashMap<[i32; 3], usize> =
        cells.iter().enumerate().map(|(i, p)| (*p, i)).collect();
    let mut id = vec![usize::MAX; cells.len()];
    let mut next = 0;
    for start in 0..cells.len() {
        if id[start] != usize::MAX {
            continue;
        }
        id[start] = next;
        let mut stack = vec![start];
        while let Some(i) = stack.pop() {
            let c = cells[i];
            for dx in -1..=1 {
                for dy in -1..=1 {
                    for dz in -1..=1 {
                        if let Some(&j) = index.get(&[c[0] + dx, c[1] + dy, c[2] + dz])
                            && id[j] == usize::MAX
                        {
                            id[j] = next;
                            stack.push(j);
                        }
                    }
                }
            }
        }
        next += 1;
    }
    (id, next)
}
