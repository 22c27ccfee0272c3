//! Synthetic "stars": m noisy segments from a common centre in R^d, uneven lengths and
//! densities. The detector must find exactly m tips in at least 95% of random draws, and the
//! clustering (seeded by the tips) recover the segments with adjusted Rand index >= 0.95.
#![allow(clippy::unwrap_used, clippy::print_stdout)]

use protseg_kwise::{Cloud, ClusterOptions, Clustering, TipOptions, cluster, find_tips};

struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        let (u, v) = (self.uniform().max(1e-300), self.uniform());
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    }
}

/// A star: segments from near the origin along random well-separated directions.
fn star(m: usize, d: usize, rng: &mut Rng) -> (Vec<f64>, Vec<usize>) {
    dense_star(m, d, 1.0, rng)
}

/// A star with `density` times as many points per unit length.
fn dense_star(m: usize, d: usize, density: f64, rng: &mut Rng) -> (Vec<f64>, Vec<usize>) {
    let mut dirs: Vec<Vec<f64>> = Vec::new();
    while dirs.len() < m {
        let v: Vec<f64> = (0..d).map(|_| rng.normal()).collect();
        let n = v.iter().map(|x| x * x).sum::<f64>().sqrt();
        let v: Vec<f64> = v.iter().map(|x| x / n).collect();
        // Branches of an LLE embedding leave the trunk at clear angles: at least 35 degrees.
        if dirs
            .iter()
            .all(|u| u.iter().zip(&v).map(|(a, b)| a * b).sum::<f64>() < 0.82)
        {
            dirs.push(v);
        }
    }
    let mut coords = Vec::new();
    let mut truth = Vec::new();
    for (s, u) in dirs.iter().enumerate() {
        let length = 1.0 + rng.uniform(); // 1 to 2
        // Uneven densities.
        let count = (density * 150.0 * length * (0.6 + 0.8 * rng.uniform())) as usize;
        for _ in 0..count {
            let t = 0.12 + (length - 0.12) * rng.uniform();
            for x in u {
                coords.push(x * t + 0.02 * rng.normal());
            }
            truth.push(s);
        }
    }
    (coords, truth)
}

/// Adjusted Rand index (Hubert and Arabie).
fn ari(a: &[usize], b: &[usize]) -> f64 {
    let ka = a.iter().max().unwrap() + 1;
    let kb = b.iter().max().unwrap() + 1;
    let mut table = vec![vec![0f64; kb]; ka];
    for (&x, &y) in a.iter().zip(b) {
        table[x][y] += 1.0;
    }
    let c2 = |n: f64| n * (n - 1.0) / 2.0;
    let sum_cells: f64 = table.iter().flatten().map(|&n| c2(n)).sum();
    let rows: f64 = table.iter().map(|r| c2(r.iter().sum())).sum();
    let cols: f64 = (0..kb).map(|j| c2(table.iter().map(|r| r[j]).sum())).sum();
    let total = c2(a.len() as f64);
    let expected = rows * cols / total;
    (sum_cells - expected) / (0.5 * (rows + cols) - expected)
}

/// Every star of the sweep: m from 2 to 8, d from 2 to 6, three random draws each.
fn sweep() -> Vec<(usize, usize, Vec<f64>, Vec<usize>)> {
    let mut rng = Rng(7);
    let mut out = Vec::new();
    for m in 2..=8 {
        for d in 2..=6 {
            for _ in 0..3 {
                let (coords, truth) = star(m, d, &mut rng);
                out.push((m, d, coords, truth));
            }
        }
    }
    out
}

#[test]
fn star_tips_are_found() {
    let stars = sweep();
    let exact = stars
        .iter()
        .filter(|(m, d, coords, _)| {
            let cloud = Cloud::new(coords, *d).unwrap();
            let found = find_tips(&cloud, &TipOptions::default())
                .unwrap()
                .tips
                .len();
            if found != *m {
                println!("m = {m}, d = {d}: {found} tips");
            }
            found == *m
        })
        .count();
    let rate = exact as f64 / stars.len() as f64;
    println!(
        "exact tip count in {exact} of {} draws ({:.1}%)",
        stars.len(),
        100.0 * rate
    );
    assert!(rate >= 0.95, "tips exact in {:.1}% of draws", 100.0 * rate);
}

#[test]
fn star_segments_are_recovered() {
    // PROTSEG_KWISE_TUPLES sets the tuples per point, to see how the result varies with it.
    let tuples = std::env::var("PROTSEG_KWISE_TUPLES")
        .ok()
        .and_then(|t| t.parse().ok())
        .unwrap_or(ClusterOptions::default().tuples_per_point);
    let mut low = Vec::new();
    let mut totals = [(0.0, 0.0); 4];
    let mut unrefined_low = 0;
    let mut count = 0;
    for (m, d, coords, truth) in sweep() {
        let cloud = Cloud::new(&coords, d).unwrap();
        let branches = find_tips(&cloud, &TipOptions::default()).unwrap();
        if branches.tips.len() != m {
            continue;
        }
        count += 1;
        let seeds: Vec<Vec<f64>> = branches
            .tips
            .iter()
            .map(|t| cloud.point(t.point).to_vec())
            .collect();
        let mut scores = [0.0; 4];
        for (slot, (method, branch_rounds)) in [
            (Clustering::KWise, ClusterOptions::default().branch_rounds),
            (Clustering::KMeans, 0),
            (Clustering::KLines, 0),
            (Clustering::KWise, 0),
        ]
        .into_iter()
        .enumerate()
        {
            let start = std::time::Instant::now();
            let parts = cluster(
                &cloud,
                &seeds,
                &ClusterOptions {
                    clustering: method,
                    tuples_per_point: tuples,
                    branch_rounds,
                    ..ClusterOptions::default()
                },
            )
            .unwrap();
            totals[slot].1 += start.elapsed().as_secs_f64();
            scores[slot] = ari(
                &parts.labels.iter().map(|&l| l as usize).collect::<Vec<_>>(),
                &truth,
            );
            totals[slot].0 += scores[slot];
        }
        unrefined_low += usize::from(scores[3] < 0.95);
        if scores[0] < 0.95 {
            println!(
                "m = {m}, d = {d}: ARI k-wise {:.3}, k-means {:.3}, k-lines {:.3}",
                scores[0], scores[1], scores[2]
            );
            low.push((m, d, scores[0]));
        }
    }
    println!(
        "{tuples} tuples per point; {} stars below ARI 0.95 ({unrefined_low} without the branch refinement)",
        low.len()
    );
    println!("| method | mean ARI over {count} stars | mean time |");
    let names = [
        "k-wise",
        "k-means",
        "k-lines",
        "k-wise without the branch refinement",
    ];
    for (name, (a, t)) in names.iter().zip(totals) {
        println!(
            "| {name} | {:.3} | {:.1} ms |",
            a / count as f64,
            1e3 * t / count as f64
        );
    }
    assert!(low.is_empty(), "{} stars below ARI 0.95", low.len());
}

#[test]
fn k_wise_cuts_opposite_branches_that_k_lines_cannot() {
    // Two pairs of opposite branches: collinear through the centre, which k-lines cannot cut
    // but k-wise can, since its tuples are local.
    let mut rng = Rng(11);
    let dirs = [[1.0, 0.0], [-1.0, 0.0], [0.0, 1.0], [0.0, -1.0]];
    let mut coords = Vec::new();
    let mut truth = Vec::new();
    for (s, u) in dirs.iter().enumerate() {
        for _ in 0..200 {
            let t = 0.12 + 1.3 * rng.uniform();
            coords.extend([
                u[0] * t + 0.02 * rng.normal(),
                u[1] * t + 0.02 * rng.normal(),
            ]);
            truth.push(s);
        }
    }
    let cloud = Cloud::new(&coords, 2).unwrap();
    let seeds: Vec<Vec<f64>> = dirs.iter().map(|u| vec![u[0] * 1.4, u[1] * 1.4]).collect();
    let score = |method| {
        let parts = cluster(
            &cloud,
            &seeds,
            &ClusterOptions {
                clustering: method,
                ..ClusterOptions::default()
            },
        )
        .unwrap();
        ari(
            &parts.labels.iter().map(|&l| l as usize).collect::<Vec<_>>(),
            &truth,
        )
    };
    let (kwise, kmeans, klines) = (
        score(Clustering::KWise),
        score(Clustering::KMeans),
        score(Clustering::KLines),
    );
    println!("ARI: k-wise {kwise:.3}, k-means {kmeans:.3}, k-lines {klines:.3}");
    assert!(kwise >= 0.95);
    assert!(klines < kwise);
}

#[test]
fn dense_stars_are_cut_on_their_sample_as_well_as_on_every_point() {
    // Tips and k-wise clustering above `max_points` run on a uniform sample. Over stars of
    // eight times the sweep's density (2,000 to 16,000 points; m = 2..8, d = 2..5), the
    // sample finds the exact tips, and cuts the segments at ARI 0.95 or more, at least as
    // often as every point does: the radius is measured on the points it searches, and a
    // sampled point's label is its nearest sample's, which can differ only next to a cut.
    let mut rng = Rng(23);
    let (mut exact, mut good) = ([0usize; 2], [0usize; 2]);
    for i in 0..24 {
        let (m, d) = (2 + i % 7, 2 + i / 7);
        let (coords, truth) = dense_star(m, d, 8.0, &mut rng);
        let cloud = Cloud::new(&coords, d).unwrap();
        for (slot, max_points) in [ClusterOptions::default().max_points, usize::MAX]
            .into_iter()
            .enumerate()
        {
            let branches = find_tips(
                &cloud,
                &TipOptions {
                    max_points,
                    ..TipOptions::default()
                },
            )
            .unwrap();
            let seeds: Vec<Vec<f64>> = branches
                .tips
                .iter()
                .map(|t| cloud.point(t.point).to_vec())
                .collect();
            let parts = cluster(
                &cloud,
                &seeds,
                &ClusterOptions {
                    max_points,
                    ..ClusterOptions::default()
                },
            )
            .unwrap();
            let labels: Vec<usize> = parts.labels.iter().map(|&l| l as usize).collect();
            let score = ari(&labels, &truth);
            println!(
                "m = {m}, d = {d}, {} points, {}: {} tips, ARI {score:.3}",
                cloud.len(),
                ["sampled", "every point"][slot],
                branches.tips.len()
            );
            exact[slot] += usize::from(branches.tips.len() == m);
            good[slot] += usize::from(score >= 0.95);
        }
    }
    println!("exact tips: sampled {}, every point {}", exact[0], exact[1]);
    println!("ARI >= 0.95: sampled {}, every point {}", good[0], good[1]);
    assert!(exact[0] >= exact[1]);
    assert!(good[0] >= good[1]);
}

#[test]
fn a_kwise_fallback_is_told_and_kmeans_is_not_one() {
    // Two points per corner of a large triangle, 3 seeds, and a radius that joins nothing: the
    // tuples' largest component holds fewer points than seeds, so k-wise cannot run.
    let mut coords = Vec::new();
    for corner in [[0.0, 0.0, 0.0], [1000.0, 0.0, 0.0], [0.0, 1000.0, 0.0]] {
        for k in 0..2 {
            coords.extend([corner[0] + k as f64, corner[1], corner[2]]);
        }
    }
    let cloud = Cloud::new(&coords, 3).unwrap();
    let seeds = vec![
        vec![0.0, 0.0, 0.0],
        vec![1000.0, 0.0, 0.0],
        vec![0.0, 1000.0, 0.0],
    ];
    // A radius too short to reach any neighbour, never grown.
    let tight = ClusterOptions {
        radius_factor: 1e-6,
        max_growth: 0,
        ..ClusterOptions::default()
    };
    let kwise = cluster(&cloud, &seeds, &tight).unwrap();
    println!("{:?}", kwise.fallback);
    assert!(kwise.fallback.is_some());
    assert_eq!(kwise.labels, vec![0, 0, 1, 1, 2, 2]);
    let options = ClusterOptions {
        clustering: Clustering::KMeans,
        ..ClusterOptions::default()
    };
    assert_eq!(cluster(&cloud, &seeds, &options).unwrap().fallback, None);
}
