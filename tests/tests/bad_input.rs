//! Bad input gets a clear error that names the file, never a panic and never garbage.
#![allow(clippy::unwrap_used)]

use protseg_voxel::frame::{ReadOptions, read_frame};
use protseg_voxel::npy;
use protseg_voxel::sequence::Sequence;
use std::path::PathBuf;

fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("protseg-bad-input-{}-{name}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// Writes `bytes` as `name` and reads it as a frame, expecting an error mentioning `needle`.
fn refused(dir: &std::path::Path, name: &str, bytes: &[u8], needle: &str) {
    let path = dir.join(name);
    std::fs::write(&path, bytes).unwrap();
    let err = read_frame(&path, &ReadOptions::default())
        .expect_err(name)
        .to_string();
    assert!(
        err.contains(name),
        "{name}: the error does not name the file: {err}"
    );
    assert!(
        err.contains(needle),
        "{name}: expected '{needle}' in: {err}"
    );
}

#[test]
fn malformed_frames_are_refused_with_a_reason() {
    let dir = scratch("frames");
    let good = npy::encode_f64(&[2, 3], &[0.0, 1.0, 2.0, 3.0, 4.0, 5.0]);
    refused(
        &dir,
        "truncated.npy",
        &good[..good.len() - 5],
        "declares shape (2, 3)",
    );
    refused(
        &dir,
        "nan.npy",
        &npy::encode_f64(&[1, 3], &[0.0, f64::NAN, 1.0]),
        "non-finite",
    );
    refused(
        &dir,
        "inf.npy",
        &npy::encode_f64(&[1, 3], &[0.0, f64::INFINITY, 1.0]),
        "non-finite",
    );
    refused(
        &dir,
        "empty.npy",
        &npy::encode_f64(&[0, 3], &[]),
        "no points",
    );
    refused(
        &dir,
        "two_columns.npy",
        &npy::encode_f64(&[2, 2], &[0.0; 4]),
        "shape [2, 2]",
    );
    refused(
        &dir,
        "float_grid.npy",
        &npy::encode_f64(&[2, 2, 2], &[0.0; 8]),
        "occupancy grid",
    );
    refused(&dir, "zero.npy", b"", "bad magic");
    refused(&dir, "short.xyz", b"1 2 3\n4 5\n", "line 2");
    refused(&dir, "nan.csv", b"x,y,z\n1,2,3\n1,NaN,3\n", "line 3");
    refused(&dir, "empty.xyz", b"# nothing\n", "no points");
    refused(&dir, "lie.ply", b"ply\nformat binary_little_endian 1.0\nelement vertex 1000000\nproperty float x\nproperty float y\nproperty float z\nend_header\n\0\0\0\0", "declares 1000000 records");
    refused(
        &dir,
        "noxyz.ply",
        b"ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nend_header\n1\n",
        "lacks x, y or z",
    );
    refused(
        &dir,
        "truncated.binvox",
        b"#binvox 1\ndim 4 4 4\ntranslate 0 0 0\nscale 1\ndata\n\x01\x10",
        "truncated",
    );
    refused(
        &dir,
        "mesh.obj",
        b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        "--voxel-size",
    );
    refused(&dir, "frame.vtk", b"whatever", "unknown frame format");
    let missing = dir.join("absent.npy");
    let err = read_frame(&missing, &ReadOptions::default())
        .unwrap_err()
        .to_string();
    assert!(err.contains("absent.npy"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn degenerate_meshes_are_refused() {
    let dir = scratch("meshes");
    let options = ReadOptions {
        voxel_size: Some(0.1),
        ..ReadOptions::default()
    };
    for (name, bytes, needle) in [
        ("nofaces.obj", &b"v 0 0 0\nv 1 0 0\n"[..], "no faces"),
        (
            "flat.obj",
            &b"v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"[..],
            "no cell centre",
        ),
        (
            "badindex.off",
            &b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 5\n"[..],
            "line 6",
        ),
    ] {
        let path = dir.join(name);
        std::fs::write(&path, bytes).unwrap();
        let err = read_frame(&path, &options).expect_err(name).to_string();
        assert!(err.contains(name) && err.contains(needle), "{name}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn sequences_in_natural_order_from_dirs_globs_and_manifests() {
    let dir = scratch("sequence");
    for stem in ["frame10", "frame2", "frame1"] {
        npy::write_points(&dir.join(format!("{stem}.npy")), &[[0, 0, 0]]).unwrap();
    }
    std::fs::write(dir.join("notes.md"), "not a frame").unwrap();
    let seq = Sequence::open(&dir).unwrap();
    assert_eq!(seq.stems, vec!["frame1", "frame2", "frame10"]);
    let glob = Sequence::open(&dir.join("frame1*.npy")).unwrap();
    assert_eq!(glob.stems, vec!["frame1", "frame10"]);
    std::fs::write(
        dir.join("manifest.json"),
        r#"{"frames": ["frame10.npy", "frame1.npy"]}"#,
    )
    .unwrap();
    let listed = Sequence::open(&dir.join("manifest.json")).unwrap();
    assert_eq!(
        listed.stems,
        vec!["frame10", "frame1"],
        "a manifest's order is kept"
    );
    std::fs::write(
        dir.join("manifest.json"),
        r#"{"frames": ["frame1.npy", "frame1.npy"]}"#,
    )
    .unwrap();
    assert!(
        Sequence::open(&dir.join("manifest.json")).is_err(),
        "duplicate stems collide"
    );
    std::fs::write(
        dir.join("manifest.json"),
        r#"{"frames": ["frame10.npy", "frame1.npy"]}"#,
    )
    .unwrap();
    let frames: Vec<_> = listed.frames(&ReadOptions::default()).collect();
    assert!(frames.iter().all(|f| f.is_ok()));
    assert!(Sequence::open(&dir.join("nothing*.npy")).is_err());
    assert!(Sequence::open(&dir.join("absent")).is_err());
    let empty = scratch("empty");
    assert!(Sequence::open(&empty).is_err());
    std::fs::remove_dir_all(&dir).unwrap();
    std::fs::remove_dir_all(&empty).unwrap();
}

#[test]
fn fixture_frames_and_manifest_open_as_sequences() {
    let walk = protseg_tests::fixtures_dir().join("walk");
    let from_dir = Sequence::open(&walk.join("frames")).unwrap();
    let from_manifest = Sequence::open(&walk.join("manifest.json")).unwrap();
    assert_eq!(from_dir.paths, from_manifest.paths);
    assert_eq!(from_dir.len(), 20);
    assert_eq!(from_dir.stems[0], "0000");
    let frame = from_dir.read(0, &ReadOptions::default()).unwrap();
    assert!(frame.integer);
}
