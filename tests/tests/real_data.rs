//! The real meshes of `../shared/data`: voxelisation as the method needs it.
#![allow(clippy::unwrap_used)]

use protseg_tests::{components, shared_data};
use protseg_voxel::frame::{ReadOptions, read_frame};
use protseg_voxel::mesh::Fill;
use protseg_voxel::sequence::Sequence;

#[test]
fn crane_frame_voxelises_to_one_body_200_voxels_tall() {
    let Some(data) = shared_data() else { return };
    let options = ReadOptions {
        voxel_size: Some(0.009),
        fill: Fill::Solid,
    };
    let frame = read_frame(&data.join("crane").join("mesh_0000.obj"), &options).unwrap();
    let mesh = frame.mesh.as_ref().unwrap();
    assert_eq!(mesh.mesh.vertices.len(), 10_002);
    assert_eq!(mesh.mesh.triangles.len(), 20_000);
    let (_, n) = components(&mesh.voxels.cells);
    assert_eq!(n, 1, "crane frame 0 is one connected body");
    // 1.81 m along +y at 9 mm: about 200 cells of height.
    let (lo, hi) = frame.bounds();
    let height = ((hi[1] - lo[1]) / 0.009).round() as i64 + 1;
    assert!((195..=206).contains(&height), "height {height} voxels");
    // The solid's voxel volume is the mesh volume within the discretisation error
    // (2 d A, d the half-diagonal, A the area: Weyl's tube formula).
    let volume = mesh.voxels.cells.len() as f64 * 0.009f64.powi(3);
    let d = 0.009 * 3f64.sqrt() / 2.0;
    assert!((volume - mesh.mesh.volume()).abs() <= 2.0 * d * mesh.mesh.area());
    // Every vertex maps to a voxel within one cell diagonal.
    for (v, &c) in mesh.mesh.vertices.iter().zip(&mesh.voxels.vertex_cell) {
        let cell = mesh.voxels.cells[c as usize];
        let dist: f64 = (0..3)
            .map(|k| (cell[k] as f64 * 0.009 - v[k]).powi(2))
            .sum::<f64>()
            .sqrt();
        assert!(dist <= 2.0 * d, "vertex {v:?} is {dist} from its voxel");
    }
}

#[test]
fn horse_open_mesh_voxelises_by_majority_of_axes() {
    let Some(data) = shared_data() else { return };
    let seq = Sequence::open(&data.join("horse-gallop")).unwrap();
    assert_eq!(seq.len(), 48, "the .txt beside the meshes is passed over");
    assert_eq!(seq.ignored.len(), 1);
    assert_eq!(seq.stems[0], "0001");
    let options = ReadOptions {
        voxel_size: Some(0.01),
        fill: Fill::Solid,
    };
    let frame = seq.read(0, &options).unwrap();
    let mesh = frame.mesh.as_ref().unwrap();
    let (_, n) = components(&mesh.voxels.cells);
    assert!(n <= 3, "{n} components");
    let volume = mesh.voxels.cells.len() as f64 * 1e-6;
    let d = 0.01 * 3f64.sqrt() / 2.0;
    assert!(
        (volume - mesh.mesh.volume()).abs() <= 2.0 * d * mesh.mesh.area(),
        "{volume} vs {}",
        mesh.mesh.volume()
    );
}
