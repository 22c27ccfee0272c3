//! Every reader against its committed corpus and seeded mutations of it, on the stable
//! toolchain (`protseg_tests::fuzz`): a value or an error, never a panic. Also the whole
//! default pipeline on small point sets of every awkward kind.
#![allow(clippy::unwrap_used, clippy::print_stdout)]

use protseg_tests::fuzz::{Rng, TARGETS, corpus, run};

/// Mutations per reader in the default suite: 14 million inputs in all, about 15 s on this
/// machine in the test profile (400,000 per reader took 2.9 s). `cargo xtask fuzz --minutes N`
/// runs longer.
const MUTATIONS: usize = 2_000_000;

#[test]
fn no_reader_panics_on_its_corpus_or_mutations_of_it() {
    // The readers' panics are caught: keep their messages out of this test's output, and
    // only this test's (the hook is the process's, and the other test runs beside it).
    let previous = std::sync::Arc::new(std::panic::take_hook());
    let others = previous.clone();
    let fuzzing = std::thread::current().id();
    std::panic::set_hook(Box::new(move |info| {
        if std::thread::current().id() != fuzzing {
            others(info);
        }
    }));
    let mut failed = Vec::new();
    for (name, target) in TARGETS {
        let inputs: Vec<Vec<u8>> = corpus(name).unwrap().into_iter().map(|c| c.1).collect();
        assert!(!inputs.is_empty(), "{name}: no corpus");
        if let Some(bad) = run(target, &inputs, MUTATIONS, 0x5eed ^ name.len() as u64) {
            failed.push((name, bad));
        }
    }
    let _ = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| previous(info)));
    for (name, bad) in &failed {
        println!(
            "{name}: panics on {} bytes: {:?}",
            bad.len(),
            String::from_utf8_lossy(bad)
        );
    }
    assert!(
        failed.is_empty(),
        "readers that panic: {:?}",
        failed.iter().map(|f| f.0).collect::<Vec<_>>()
    );
}

/// Small point sets of every awkward kind through the default pipeline: an error or one
/// label per point, never a panic, never NaN in the labels' place.
#[test]
fn the_pipeline_answers_every_small_point_set() {
    use protseg::config::Config;
    use protseg::method::{Snapshot, segmenter};
    use protseg_graph::Geometry;
    let mut rng = Rng(11);
    let mut uniform = |n: usize, scale: f64| -> Vec<[f64; 3]> {
        (0..n)
            .map(|_| [0, 1, 2].map(|_| (rng.bits() >> 11) as f64 / (1u64 << 53) as f64 * scale))
            .collect()
    };
    let line: Vec<[f64; 3]> = (0..60).map(|i| [i as f64, 2.0 * i as f64, 0.0]).collect();
    let plane: Vec<[f64; 3]> = (0..100)
        .map(|i| [(i % 10) as f64, (i / 10) as f64, 0.0])
        .collect();
    let block: Vec<[f64; 3]> = (0..216)
        .map(|i| [(i % 6) as f64, (i / 6 % 6) as f64, (i / 36) as f64])
        .collect();
    let mut duplicated = block.clone();
    duplicated.extend(block.iter().take(50));
    let mut apart = block.clone();
    apart.extend(block.iter().map(|p| [p[0] + 1000.0, p[1], p[2]]));
    let huge: Vec<[f64; 3]> = block.iter().map(|p| p.map(|x| x * 1e150)).collect();
    let tiny: Vec<[f64; 3]> = block.iter().map(|p| p.map(|x| x * 1e-150)).collect();
    let cases: Vec<(&str, Vec<[f64; 3]>)> = vec![
        ("empty", Vec::new()),
        ("one point", vec![[1.0, 2.0, 3.0]]),
        ("five points", uniform(5, 10.0)),
        ("random 40", uniform(40, 10.0)),
        ("random 300", uniform(300, 10.0)),
        ("collinear", line),
        ("coplanar", plane),
        ("one voxel block", block),
        ("duplicated", duplicated),
        ("two blocks far apart", apart),
        ("huge coordinates", huge),
        ("tiny coordinates", tiny),
        ("all the same point", vec![[1.0, 1.0, 1.0]; 50]),
        ("a NaN", vec![[f64::NAN, 0.0, 0.0]; 30]),
        ("a span that overflows", {
            let mut far = uniform(40, 10.0);
            far.extend([[1.7e308, 0.0, 0.0], [-1.7e308, 0.0, 0.0]]);
            far
        }),
    ];
    for (what, points) in cases {
        let mut method = segmenter(&Config::default().check().unwrap(), Snapshot::default());
        for frame in 0..2 {
            let caught = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
                method.step(&Geometry::new(&points))
            }));
            match caught {
                Err(_) => panic!("{what}, frame {frame}: the pipeline panicked"),
                Ok(Err(e)) => println!("{what}, frame {frame}: error: {e}"),
                Ok(Ok(s)) => {
                    assert_eq!(s.labels.len(), points.len(), "{what}");
                    println!("{what}, frame {frame}: {} labels", s.labels.len());
                }
            }
        }
    }
}
