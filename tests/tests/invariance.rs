//! The default method's labels as properties of the voxels alone: the same voxels in another
//! order, moved, scaled, on other thread counts or segmented again get the same labels.
#![allow(clippy::unwrap_used, clippy::print_stdout)]

use protseg::config::Config;
use protseg::method::{Snapshot, segmenter};
use protseg_graph::Geometry;
use protseg_voxel::fixture::FixtureDir;

/// The first `n` frames of a committed fixture, as points.
fn frames(name: &str, n: usize) -> Vec<Vec<[f64; 3]>> {
    let fx = FixtureDir::open(&protseg_tests::fixtures_dir().join(name)).unwrap();
    (0..n)
        .map(|t| {
            let frame = fx.read_frame(t).unwrap();
            frame.points.iter().map(|p| p.map(f64::from)).collect()
        })
        .collect()
}

/// The default's labels of every frame.
fn labels(frames: &[Vec<[f64; 3]>]) -> Vec<Vec<i32>> {
    let mut method = segmenter(&Config::default().check().unwrap(), Snapshot::default());
    frames
        .iter()
        .map(|f| method.step(&Geometry::new(f)).unwrap().labels)
        .collect()
}

/// A fixed pseudo-random permutation of `0..n` (a linear congruential sequence's shuffle).
fn shuffle(n: usize, seed: u64) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    let mut state = seed;
    for i in (1..n).rev() {
        state = state
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        order.swap(i, (state >> 33) as usize % (i + 1));
    }
    order
}

fn moved(frames: &[Vec<[f64; 3]>], f: impl Fn([f64; 3]) -> [f64; 3]) -> Vec<Vec<[f64; 3]>> {
    frames
        .iter()
        .map(|p| p.iter().map(|&q| f(q)).collect())
        .collect()
}

#[test]
fn another_input_order_permutes_the_labels_alike() {
    for name in ["wave", "clap"] {
        let frames = frames(name, 6);
        let before = labels(&frames);
        let orders: Vec<Vec<usize>> = frames
            .iter()
            .enumerate()
            .map(|(t, f)| shuffle(f.len(), 7 + t as u64))
            .collect();
        let shuffled: Vec<Vec<[f64; 3]>> = frames
            .iter()
            .zip(&orders)
            .map(|(f, o)| o.iter().map(|&i| f[i]).collect())
            .collect();
        let after = labels(&shuffled);
        for (t, (o, (a, b))) in orders.iter().zip(before.iter().zip(&after)).enumerate() {
            let changed = o.iter().zip(b).filter(|&(&i, l)| a[i] != *l).count();
            assert_eq!(
                changed, 0,
                "{name} frame {t}: {changed} voxels changed label"
            );
        }
    }
}

#[test]
fn segment_writes_the_labels_of_shuffled_files_in_their_order() {
    use protseg_voxel::npy;
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR")).join("invariance-files");
    let _ = std::fs::remove_dir_all(&dir);
    let (plain, shuffled) = (dir.join("plain"), dir.join("shuffled"));
    let fx = FixtureDir::open(&protseg_tests::fixtures_dir().join("wave")).unwrap();
    let mut orders = Vec::new();
    for t in 0..4 {
        let points = fx.read_frame(t).unwrap().points;
        let order = shuffle(points.len(), 100 + t as u64);
        let mixed: Vec<[i32; 3]> = order.iter().map(|&i| points[i]).collect();
        for (folder, p) in [(&plain, &points), (&shuffled, &mixed)] {
            std::fs::create_dir_all(folder).unwrap();
            let bytes = npy::encode_i32(&[p.len(), 3], p.as_flattened());
            std::fs::write(folder.join(format!("{t:04}.npy")), bytes).unwrap();
        }
        orders.push(order);
    }
    let config = Config::default();
    for folder in [&plain, &shuffled] {
        let out = folder.with_extension("run");
        protseg::segment::segment(
            folder,
            &out,
            &config.check().unwrap(),
            false,
            &mut |_, _, _| {},
        )
        .unwrap();
    }
    for (t, order) in orders.iter().enumerate() {
        let read = |run: &str| {
            npy::read_labels(&dir.join(run).join("labels").join(format!("{t:04}.npy"))).unwrap()
        };
        let (a, b) = (read("plain.run"), read("shuffled.run"));
        assert!(order.iter().zip(&b).all(|(&i, l)| a[i] == *l), "frame {t}");
    }
}

#[test]
fn a_shift_and_a_scale_by_two_with_the_pitch_change_nothing() {
    // Exact in floating point: integer shifts of integer coordinates, and powers of two.
    let frames = frames("wave", 6);
    let before = labels(&frames);
    let cases = [
        (
            "shifted by (1000, -37, 512)",
            moved(&frames, |p| [p[0] + 1000.0, p[1] - 37.0, p[2] + 512.0]),
        ),
        ("scaled by 2", moved(&frames, |p| p.map(|x| 2.0 * x))),
        ("scaled by 1/8", moved(&frames, |p| p.map(|x| x / 8.0))),
    ];
    for (what, frames) in cases {
        assert!(labels(&frames) == before, "{what}: other labels");
    }
}

#[test]
fn a_rotation_keeps_nearly_every_label() {
    // A turn about the vertical axis (z in the fixtures) by 90 degrees maps the grid onto
    // itself, but the voxels come in another order of coordinates, and equal neighbour
    // distances are broken by that order: a few boundary voxels may change, no more.
    // Also an arbitrary turn (0.3 rad), whose rounding moves every distance by an ulp.
    // Measured (`-- --nocapture` prints it): at most 0.0121 and 0.0000 of a frame's voxels.
    let frames = frames("wave", 6);
    let before = labels(&frames);
    let (c, s) = (0.3f64.cos(), 0.3f64.sin());
    let cases = [
        (
            "turned 90 degrees",
            moved(&frames, |p| [-p[1], p[0], p[2]]),
            0.02,
        ),
        (
            "turned 0.3 rad",
            moved(&frames, |p| {
                [c * p[0] - s * p[1], s * p[0] + c * p[1], p[2]]
            }),
            0.005,
        ),
    ];
    for (what, frames, bound) in cases {
        let after = renamed(&before, &labels(&frames));
        for (t, (a, b)) in before.iter().zip(&after).enumerate() {
            let changed = a.iter().zip(b).filter(|(x, y)| x != y).count() as f64 / a.len() as f64;
            println!("{what}, frame {t}: {changed:.4} of the voxels changed label");
            assert!(changed <= bound, "{what}, frame {t}: {changed:.4} changed");
        }
    }
}

/// `after`'s ids renamed to `before`'s: each id of `after` to the id of `before` it shares
/// the most voxels with over the whole sequence (ids are names given in the order parts are
/// found, which a turn of the body may change; what must hold is the partition).
fn renamed(before: &[Vec<i32>], after: &[Vec<i32>]) -> Vec<Vec<i32>> {
    let mut overlap = std::collections::BTreeMap::<(i32, i32), usize>::new();
    for (a, b) in before.iter().zip(after) {
        for (&x, &y) in a.iter().zip(b) {
            *overlap.entry((y, x)).or_default() += 1;
        }
    }
    let mut name = std::collections::BTreeMap::<i32, (usize, i32)>::new();
    for (&(y, x), &n) in &overlap {
        let best = name.entry(y).or_insert((0, x));
        if n > best.0 {
            *best = (n, x);
        }
    }
    after
        .iter()
        .map(|b| b.iter().map(|y| name[y].1).collect())
        .collect()
}

#[test]
fn threads_and_repeated_runs_give_the_same_labels() {
    let frames = frames("clap", 6);
    let on = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| labels(&frames))
    };
    let one = on(1);
    for threads in [2, 8, 2] {
        assert!(on(threads) == one, "{threads} threads: other labels");
    }
}
