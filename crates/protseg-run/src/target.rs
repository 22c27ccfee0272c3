//! One overwrite rule for every command that writes: a target folder must be absent or empty,
//! and a target file absent, unless the user passed `--force` (or `force=True`). Nothing a
//! user had is replaced without being asked.

use protseg_voxel::Error;
use std::path::Path;

/// Checks that the folder `dir` (named on the command line by `flag`) may be written into.
pub fn folder(dir: &Path, force: bool, flag: &str) -> Result<(), Error> {
    folder_besides(dir, force, flag, &|_| false)
}

/// [`folder`], where the entries whose names `ours` accepts do not count: a command's own
/// files, which it deals with itself (a previous run, say).
pub fn folder_besides(
    dir: &Path,
    force: bool,
    flag: &str,
    ours: &dyn Fn(&str) -> bool,
) -> Result<(), Error> {
    if dir.exists() && !dir.is_dir() {
        return Err(Error::content(
            dir,
            format!("is a file, not a folder: choose another {flag}"),
        ));
    }
    let entries = match std::fs::read_dir(dir) {
        Ok(entries) => entries
            .flatten()
            .filter(|e| !e.file_name().to_str().is_some_and(ours))
            .count(),
        Err(_) => 0,
    };
    if entries > 0 && !force {
        return Err(Error::content(
            dir,
            format!(
                "the folder is not empty ({entries} entries): choose another {flag}, or pass --force to write into it (files of the same names are replaced)"
            ),
        ));
    }
    Ok(())
}

/// Checks that the file `path` (named on the command line by `flag`) may be written.
pub fn file(path: &Path, force: bool, flag: &str) -> Result<(), Error> {
    if path.is_dir() {
        return Err(Error::content(
            path,
            format!("is a folder, not a file: choose another {flag}"),
        ));
    }
    if path.exists() && !force {
        return Err(Error::content(
            path,
            format!("the file exists: choose another {flag}, or pass --force to replace it"),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_non_empty_folder_or_an_existing_file_needs_force() {
        let dir = std::env::temp_dir().join(format!("protseg-target-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        assert!(folder(&dir, false, "-o").is_ok(), "an absent folder");
        std::fs::create_dir_all(&dir).unwrap_or_default();
        assert!(folder(&dir, false, "-o").is_ok(), "an empty folder");
        let f = dir.join("a.txt");
        std::fs::write(&f, "mine").unwrap_or_default();
        let e = folder(&dir, false, "--ply").unwrap_err().to_string();
        assert!(e.contains("not empty") && e.contains("--force"), "{e}");
        assert!(folder(&dir, true, "--ply").is_ok());
        assert!(folder_besides(&dir, false, "-o", &|name| name == "a.txt").is_ok());
        assert!(file(&f, false, "-o").is_err_and(|e| e.to_string().contains("--force")));
        assert!(file(&f, true, "-o").is_ok());
        assert!(file(&dir, true, "-o").is_err_and(|e| e.to_string().contains("is a folder")));
        assert!(folder(&f, true, "-o").is_err_and(|e| e.to_string().contains("is a file")));
        let _ = std::fs::remove_dir_all(&dir);
    }
}
