//! The real meshes of `../shared/data`: voxelisation as the method needs it.
#![allow(clippy::unwrap_used)]

use protseg_tests::{components, shared_data};
use protseg_voxel::frame::{ReadOptions, read_frame};
use protseg_voxel::mesh::Fill;
use protseg_voxel::sequence::Sequence;

#[test]
fn crane_frame_voxelises_to_one_body_200_voxels_tall() {
    let Some(data) = shared_data("crane_frame_voxelises_to_one_body_200_voxels_tall") else {
        return;
    };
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
    let Some(data) = shared_data("horse_open_mesh_voxelises_by_majority_of_axes") else {
        return;
    };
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

/// The first frames of crane, segmented by `protseg segment` and scored by vertex
/// consistency. The move is slow and nothing touches in these frames, where the method keeps
/// identities (consistency near 1 in the paper): nearly every vertex keeps its cluster.
#[test]
fn crane_keeps_its_vertices_in_their_clusters() {
    let Some(data) = shared_data("crane_keeps_its_vertices_in_their_clusters") else {
        return;
    };
    let input = data.join("crane").join("mesh_000[0-4].obj");
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("crane-first-frames");
    let _ = std::fs::remove_dir_all(&out);
    let config = protseg::config::Config {
        voxel_size: Some(0.025),
        model: true,
        ..Default::default()
    };
    let outcome = protseg::segment::segment(
        &input,
        &out,
        &config.check().unwrap(),
        false,
        &mut |_, _, _| {},
    )
    .unwrap();
    assert_eq!(outcome.frames.len(), 5);
    assert!(outcome.frames.iter().all(|f| f.error.is_none()));
    // The torso and four limbs at the least (at 72 voxels of height the head may stay in
    // the torso's branch, as docs/method.md 9 says).
    assert!(
        outcome.frames.iter().all(|f| f.clusters >= 5),
        "{:?}",
        outcome.frames
    );
    let (frames, mean) = protseg::report::score_meshes(&out, &input, None).unwrap();
    assert_eq!(frames[0].vertex_consistency, Some(1.0));
    let worst = mean.vertex_consistency_min.unwrap();
    assert!(worst >= 0.9, "vertex consistency falls to {worst}");
}

/// The horse's skinning decomposition: one heaviest bone per vertex, all ten bones used.
#[test]
fn horse_bone_labels_cover_every_vertex_and_bone() {
    let Some(data) = shared_data("horse_bone_labels_cover_every_vertex_and_bone") else {
        return;
    };
    let path = data.join("horse-gallop").join("ssd-10-bones.txt");
    let bones = protseg_voxel::ssd::read_bone_labels(&path).unwrap();
    assert_eq!(bones.labels.len(), 8431);
    assert_eq!(bones.bones, 10);
    for b in 0..10 {
        assert!(bones.labels.contains(&b), "bone {b} is nobody's heaviest");
    }
    // Vertex 0's weights are 7: 0.847, 1: 0.092, 0: 0.052, 5: 0.008.
    assert_eq!(bones.labels[0], 7);
}

/// A whole real sequence segmented with the defaults at `voxel_size`, scored by vertex
/// correspondence (and against the bones when given).
fn defaults_on(
    sequence: &std::path::Path,
    voxel_size: f64,
    bones: Option<&std::path::Path>,
) -> protseg::report::MeshMeanScores {
    let input = sequence.join("*.obj");
    let name = sequence.file_name().unwrap().to_string_lossy().into_owned();
    let out = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-floors"));
    let _ = std::fs::remove_dir_all(&out);
    let config = protseg::config::Config {
        voxel_size: Some(voxel_size),
        ..Default::default()
    };
    protseg::segment::segment(
        &input,
        &out,
        &config.check().unwrap(),
        false,
        &mut |_, _, _| {},
    )
    .unwrap();
    let (_, mean) = protseg::report::score_meshes(&out, &input, bones).unwrap();
    mean
}

/// Quality floors on the real sequences, just under what the defaults measured (printed with
/// `-- --nocapture`; the same runs as `protseg segment "../shared/data/crane/*.obj"
/// --voxel-size 0.018` and `protseg eval`, and horse-gallop at 0.02 with `--bones`).
#[test]
fn crane_keeps_its_vertices_above_the_floor() {
    let Some(data) = shared_data("crane_keeps_its_vertices_above_the_floor") else {
        return;
    };
    let mean = defaults_on(&data.join("crane"), 0.018, None);
    let (c, low) = (
        mean.vertex_consistency.unwrap(),
        mean.vertex_consistency_min.unwrap(),
    );
    println!("crane: vertex consistency {c:.4} (lowest frame {low:.4})");
    // Measured 0.9629 (0.9115); 0.9655 (0.9185) before the first frame's thick core.
    assert!(c >= 0.955, "crane vertex consistency {c}");
    assert!(low >= 0.908, "crane's lowest frame {low}");
}

#[test]
fn horse_keeps_its_vertices_and_bones_above_the_floor() {
    let Some(data) = shared_data("horse_keeps_its_vertices_and_bones_above_the_floor") else {
        return;
    };
    let horse = data.join("horse-gallop");
    let mean = defaults_on(&horse, 0.02, Some(&horse.join("ssd-10-bones.txt")));
    let (c, low) = (
        mean.vertex_consistency.unwrap(),
        mean.vertex_consistency_min.unwrap(),
    );
    let bones = mean.bones.unwrap();
    let (b, b_low) = (bones.consistency.unwrap(), bones.consistency_min.unwrap());
    println!("horse: vertex consistency {c:.4} ({low:.4}), against the bones {b:.4} ({b_low:.4})");
    // Measured 0.9694 (0.9513) and 0.9604 (0.9267); 0.9600 (0.9324) and 0.9526 (0.9082)
    // before the first frame's thick core.
    assert!(c >= 0.96, "horse vertex consistency {c}");
    assert!(low >= 0.94, "horse's lowest frame {low}");
    assert!(b >= 0.95, "horse consistency against the bones {b}");
    assert!(
        b_low >= 0.915,
        "horse's lowest frame against the bones {b_low}"
    );
}

/// Every third frame of the real sequence `name`, voxelised at 64 voxels along its longest extent,
/// segmented with the defaults and scored against its bones: consistency, its lowest frame
/// and coarsening (as `cargo xtask real --heights 64 --strides 3` reports them).
#[allow(clippy::print_stdout)]
fn every_third_frame(data: &std::path::Path, name: &str) -> protseg::eval::MeanScores {
    let dir = data.join(name);
    let mut meshes: Vec<std::path::PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "obj"))
        .collect();
    meshes.sort();
    let scratch = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("{name}-every3"));
    let _ = std::fs::remove_dir_all(&scratch);
    let frames = scratch.join("frames");
    std::fs::create_dir_all(&frames).unwrap();
    for mesh in meshes.iter().step_by(3) {
        std::os::unix::fs::symlink(mesh, frames.join(mesh.file_name().unwrap())).unwrap();
    }
    let protseg_voxel::frame::Contents::Mesh(mesh, _) =
        protseg_voxel::frame::read_contents(&meshes[0], &ReadOptions::default()).unwrap()
    else {
        panic!("{}: not a mesh", meshes[0].display());
    };
    let config = protseg::config::Config {
        voxel_size: Some(mesh.longest_extent() / 64.0),
        ..Default::default()
    };
    let out = scratch.join("run");
    protseg::segment::segment(
        &frames,
        &out,
        &config.check().unwrap(),
        false,
        &mut |_, _, _| {},
    )
    .unwrap();
    let bones = dir.join("ssd-10-bones.txt");
    let (_, mean) = protseg::report::score_meshes(&out, &frames, Some(&bones)).unwrap();
    let b = mean.bones.unwrap();
    println!(
        "{name}, every 3rd frame at 64 voxels: consistency {:.4} (lowest {:.4}), coarsening {:.4}",
        b.consistency.unwrap(),
        b.consistency_min.unwrap(),
        b.coarsening.unwrap()
    );
    b
}

/// Asserts the scores of [`every_third_frame`] on `name` are at least `floors` (consistency,
/// its lowest frame, coarsening).
fn every_third_frame_above(data: &std::path::Path, name: &str, floors: [f64; 3]) {
    let b = every_third_frame(data, name);
    let measured = [b.consistency, b.consistency_min, b.coarsening].map(|x| x.unwrap());
    let what = ["consistency", "its lowest frame", "coarsening"];
    for ((m, floor), what) in measured.iter().zip(floors).zip(what) {
        assert!(*m >= floor, "{name}: {what} {m} below the floor {floor}");
    }
}

/// The cow turns far between frames: the floors of the default on every third frame
/// (`cargo xtask real --heights 64 --strides 3`: consistency 0.881, lowest frame 0.780,
/// coarsening 0.932 measured; 0.870, 0.780, 0.935 before the geodesic landmarks kept to the
/// body's main piece, docs/experiments/2026-12-23-slow-frames.md; 0.813, 0.617, 0.903 before a
/// lost id went back only to a found part at most twice its size,
/// docs/experiments/2026-12-21-restore-size.md; 0.707, 0.423, 0.849 before geodesic carrying;
/// 0.454, 0.314, 0.779 before the thick core).
#[test]
fn cow_every_third_frame_above_the_floor() {
    let Some(data) = shared_data("cow_every_third_frame_above_the_floor") else {
        return;
    };
    every_third_frame_above(&data, "cow", [0.87, 0.77, 0.92]);
}

/// The galloping horse's legs swing far between every third frame: measured consistency 0.781,
/// lowest frame 0.591, coarsening 0.809 (`cargo xtask real --heights 64 --strides 3`). Before
/// geodesic carrying 0.762, 0.615 and 0.787: the lowest frame's floor is lower by that
/// measured 0.024, for a mean and a vertex consistency that rose (0.764 to 0.806;
/// docs/experiments/2026-12-21-geodesic-carry.md).
#[test]
fn horse_gallop_every_third_frame_above_the_floor() {
    let Some(data) = shared_data("horse_gallop_every_third_frame_above_the_floor") else {
        return;
    };
    every_third_frame_above(&data, "horse-gallop", [0.77, 0.58, 0.80]);
}

/// The collapsing horse (the validation set of the real sequences): measured consistency
/// 0.890, lowest frame 0.772, coarsening 0.715 on every third frame.
#[test]
fn horse_collapse_every_third_frame_above_the_floor() {
    let Some(data) = shared_data("horse_collapse_every_third_frame_above_the_floor") else {
        return;
    };
    every_third_frame_above(&data, "horse-collapse", [0.88, 0.76, 0.705]);
}
