//! Files written by other tools (NumPy, plyfile, binvox, meshio; `scripts/make_io_references.py`)
//! read back exactly by the voxel crate.
#![allow(clippy::unwrap_used)]

use protseg_tests::fixtures_dir;
use protseg_voxel::frame::{ReadOptions, read_frame, read_mesh};
use serde_json::Value;

fn as_points(v: &Value) -> Vec<[f64; 3]> {
    v.as_array()
        .unwrap()
        .iter()
        .map(|p| {
            let p = p.as_array().unwrap();
            [0, 1, 2].map(|k| p[k].as_f64().unwrap())
        })
        .collect()
}

#[test]
fn every_reference_file_reads_back_exactly() {
    let dir = fixtures_dir().join("io");
    let expected: Value =
        serde_json::from_slice(&std::fs::read(dir.join("expected.json")).unwrap()).unwrap();
    let entries = expected.as_object().unwrap();
    assert!(entries.len() >= 20);
    for (name, want) in entries {
        let path = dir.join(name);
        if let Some(vertices) = want.get("vertices") {
            let mesh = read_mesh(&path).unwrap_or_else(|e| panic!("{e}"));
            assert_eq!(mesh.vertices, as_points(vertices), "{name}");
            let triangles: Vec<[u32; 3]> = want["triangles"]
                .as_array()
                .unwrap()
                .iter()
                .map(|t| {
                    let t = t.as_array().unwrap();
                    [0, 1, 2].map(|k| t[k].as_u64().unwrap() as u32)
                })
                .collect();
            assert_eq!(mesh.triangles, triangles, "{name}");
            continue;
        }
        let frame = read_frame(&path, &ReadOptions::default()).unwrap_or_else(|e| panic!("{e}"));
        let mut got = frame.points.clone();
        let mut wanted = as_points(&want["points"]);
        if want.get("any_order").is_some() {
            let key = |p: &[f64; 3]| p.map(f64::to_bits);
            got.sort_by_key(key);
            wanted.sort_by_key(key);
        }
        assert_eq!(got, wanted, "{name}");
        if let Some(grid) = want.get("grid") {
            let dims: Vec<usize> = grid
                .as_array()
                .unwrap()
                .iter()
                .map(|d| d.as_u64().unwrap() as usize)
                .collect();
            assert_eq!(frame.grid.map(|g| g.to_vec()), Some(dims), "{name}");
        }
    }
}
