//! The per-frame scores of docs/method.md 6 and the clustering indices beside them.
//!
//! Conventions shared by every function here: `pred` holds one produced label per voxel, `-1`
//! for unassigned voxels, which count as one more label (so leaving voxels out never raises a
//! score); `groups` holds one ground-truth group per voxel (a link id, or a segment of an
//! a-priori segmentation), negative for voxels that belong to no group (clutter), which are
//! left out of every score.

use std::collections::BTreeMap;

/// The contingency table of `pred` against `groups` over the voxels with a group:
/// `(group, label) -> count`, plus the row (group) and column (label) sums.
struct Contingency {
    cells: BTreeMap<(i32, i32), usize>,
    groups: BTreeMap<i32, usize>,
    labels: BTreeMap<i32, usize>,
    total: usize,
}

impl Contingency {
    fn new(pred: &[i32], groups: &[i32]) -> Contingency {
        let mut c = Contingency {
            cells: BTreeMap::new(),
            groups: BTreeMap::new(),
            labels: BTreeMap::new(),
            total: 0,
        };
        for (&l, &g) in pred.iter().zip(groups) {
            if g < 0 {
                continue;
            }
            *c.cells.entry((g, l)).or_insert(0) += 1;
            *c.groups.entry(g).or_insert(0) += 1;
            *c.labels.entry(l).or_insert(0) += 1;
            c.total += 1;
        }
        c
    }

    /// For each group, the count of its most frequent label.
    fn group_maxima(&self) -> BTreeMap<i32, usize> {
        let mut best: BTreeMap<i32, usize> = BTreeMap::new();
        for (&(g, _), &n) in &self.cells {
            let slot = best.entry(g).or_insert(0);
            *slot = (*slot).max(n);
        }
        best
    }
}

/// Two per-voxel arrays of one frame whose lengths differ: no score can pair them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LengthMismatch {
    /// The labels' length.
    pub labels: usize,
    /// The other array's (ground truth, groups, or the other frame's labels).
    pub other: usize,
}

impl std::fmt::Display for LengthMismatch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} labels against {} values (ground truth, groups or frame 0's labels): they must pair one by one",
            self.labels, self.other
        )
    }
}

impl std::error::Error for LengthMismatch {}

fn check_lengths(a: &[i32], b: &[i32]) -> Result<(), LengthMismatch> {
    if a.len() == b.len() {
        return Ok(());
    }
    Err(LengthMismatch {
        labels: a.len(),
        other: b.len(),
    })
}

/// The mean over groups `g` of `max_l hist_g(l)`: the *coarsening score* when `groups` are the
/// rigid links, the *segmentation score* when they are the segments of an a-priori
/// segmentation (docs/method.md 6; the paper's section 4.2). `None` when no voxel has a group.
pub fn max_fraction_score(pred: &[i32], groups: &[i32]) -> Result<Option<f64>, LengthMismatch> {
    check_lengths(pred, groups)?;
    let c = Contingency::new(pred, groups);
    if c.groups.is_empty() {
        return Ok(None);
    }
    let maxima = c.group_maxima();
    let sum: f64 = c
        .groups
        .iter()
        .map(|(g, &size)| maxima[g] as f64 / size as f64)
        .sum();
    Ok(Some(sum / c.groups.len() as f64))
}

/// The *consistency score* of frame `t` against frame 0 (docs/method.md 6): for each group present
/// in both frames, `1 - TV(hist_g(t), hist_g(0))` with TV the total-variation distance (half
/// the L1 distance between the label histograms), averaged over those groups. Labels are
/// compared by value, so the score measures whether each link keeps its cluster ids. `None`
/// when no group is present in both frames.
pub fn consistency(
    pred_t: &[i32],
    groups_t: &[i32],
    pred_0: &[i32],
    groups_0: &[i32],
) -> Result<Option<f64>, LengthMismatch> {
    check_lengths(pred_t, groups_t)?;
    check_lengths(pred_0, groups_0)?;
    let now = Contingency::new(pred_t, groups_t);
    let first = Contingency::new(pred_0, groups_0);
    let mut scores = Vec::new();
    let mut shared: Vec<i32> = now
        .groups
        .keys()
        .copied()
        .filter(|g| first.groups.contains_key(g))
        .collect();
    shared.sort_unstable();
    for g in shared {
        let (n_t, n_0) = (now.groups[&g] as f64, first.groups[&g] as f64);
        let mut labels: Vec<i32> = now
            .cells
            .keys()
            .chain(first.cells.keys())
            .filter(|(h, _)| *h == g)
            .map(|&(_, l)| l)
            .collect();
        labels.sort_unstable();
        labels.dedup();
        let l1: f64 = labels
            .iter()
            .map(|&l| {
                let a = now.cells.get(&(g, l)).copied().unwrap_or(0) as f64 / n_t;
                let b = first.cells.get(&(g, l)).copied().unwrap_or(0) as f64 / n_0;
                (a - b).abs()
            })
            .sum();
        scores.push(1.0 - 0.5 * l1);
    }
    if scores.is_empty() {
        return Ok(None);
    }
    Ok(Some(scores.iter().sum::<f64>() / scores.len() as f64))
}

/// *Purity* (docs/method.md 6): the mean over produced clusters, weighted by size, of the fraction of
/// their voxels in their majority group; equivalently `sum_l max_g n(g, l) / N`. "One cluster
/// for everything" scores the largest group's share; one cluster per voxel scores 1. `None`
/// when no voxel has a group.
pub fn purity(pred: &[i32], groups: &[i32]) -> Result<Option<f64>, LengthMismatch> {
    check_lengths(pred, groups)?;
    let c = Contingency::new(pred, groups);
    if c.total == 0 {
        return Ok(None);
    }
    let mut best: BTreeMap<i32, usize> = BTreeMap::new();
    for (&(_, l), &n) in &c.cells {
        let slot = best.entry(l).or_insert(0);
        *slot = (*slot).max(n);
    }
    Ok(Some(best.values().sum::<usize>() as f64 / c.total as f64))
}

/// The adjusted Rand index (Hubert and Arabie 1985) of `pred` against `groups`, over the voxels
/// with a group; computed from the pair-confusion matrix as scikit-learn's
/// `adjusted_rand_score` does, with its convention that two partitions that agree on every pair
/// score 1 (also when both are a single cluster). `None` when no voxel has a group.
pub fn adjusted_rand_index(pred: &[i32], groups: &[i32]) -> Result<Option<f64>, LengthMismatch> {
    check_lengths(pred, groups)?;
    let c = Contingency::new(pred, groups);
    if c.total == 0 {
        return Ok(None);
    }
    let pairs = |n: usize| n as f64 * (n as f64 - 1.0) / 2.0;
    let n = c.total as f64;
    // Pairs together in both (tp), in groups only (fn_), in labels only (fp), in neither (tn).
    let tp: f64 = c.cells.values().map(|&x| pairs(x)).sum();
    let same_group: f64 = c.groups.values().map(|&x| pairs(x)).sum();
    let same_label: f64 = c.labels.values().map(|&x| pairs(x)).sum();
    let fn_ = same_group - tp;
    let fp = same_label - tp;
    let tn = n * (n - 1.0) / 2.0 - tp - fn_ - fp;
    if fn_ == 0.0 && fp == 0.0 {
        return Ok(Some(1.0));
    }
    Ok(Some(
        2.0 * (tp * tn - fn_ * fp) / ((tp + fn_) * (fn_ + tn) + (tp + fp) * (fp + tn)),
    ))
}

/// The normalised mutual information of `pred` and `groups` over the voxels with a group,
/// `MI / ((H(pred) + H(groups)) / 2)` (arithmetic normalisation, natural logarithms cancel),
/// with scikit-learn's conventions: 1 when both are a single cluster, 0 when the mutual
/// information is 0 otherwise. `None` when no voxel has a group.
pub fn normalised_mutual_information(
    pred: &[i32],
    groups: &[i32],
) -> Result<Option<f64>, LengthMismatch> {
    check_lengths(pred, groups)?;
    let c = Contingency::new(pred, groups);
    if c.total == 0 {
        return Ok(None);
    }
    if c.groups.len() == 1 && c.labels.len() == 1 {
        return Ok(Some(1.0));
    }
    let n = c.total as f64;
    let entropy = |counts: &BTreeMap<i32, usize>| -> f64 {
        counts
            .values()
            .map(|&x| {
                let p = x as f64 / n;
                -p * p.ln()
            })
            .sum()
    };
    let mut mi = 0.0;
    for (&(g, l), &x) in &c.cells {
        let p = x as f64 / n;
        let outer = c.groups[&g] as f64 * c.labels[&l] as f64 / (n * n);
        mi += p * (p / outer).ln();
    }
    let mi = mi.max(0.0);
    if mi == 0.0 {
        return Ok(Some(0.0));
    }
    let normaliser = (entropy(&c.groups) + entropy(&c.labels)) / 2.0;
    Ok(Some(mi / normaliser.max(f64::EPSILON)))
}

/// For data with vertex correspondence (crane, horse): the fraction of vertices whose label in
/// frame `t` equals their label in frame 0. Each vertex's label is that of its voxel, mapped by
/// the caller; a vertex unassigned (`-1`) in either frame counts as changed.
pub fn vertex_consistency(
    labels_0: &[i32],
    labels_t: &[i32],
) -> Result<Option<f64>, LengthMismatch> {
    check_lengths(labels_0, labels_t)?;
    if labels_0.is_empty() {
        return Ok(None);
    }
    let same = labels_0
        .iter()
        .zip(labels_t)
        .filter(|(a, b)| a == b && **a >= 0)
        .count();
    Ok(Some(same as f64 / labels_0.len() as f64))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TRUTH: [i32; 8] = [0, 0, 0, 0, 1, 1, 2, 2];

    #[test]
    fn one_cluster_for_everything_scores_one_but_purity_is_low() {
        let pred = [7; 8];
        assert_eq!(max_fraction_score(&pred, &TRUTH), Ok(Some(1.0)));
        assert_eq!(consistency(&pred, &TRUTH, &pred, &TRUTH), Ok(Some(1.0)));
        assert_eq!(purity(&pred, &TRUTH), Ok(Some(0.5))); // the largest link holds 4 of 8
        assert_eq!(adjusted_rand_index(&pred, &TRUTH), Ok(Some(0.0)));
        assert_eq!(normalised_mutual_information(&pred, &TRUTH), Ok(Some(0.0)));
    }

    #[test]
    fn one_cluster_per_voxel() {
        let pred: Vec<i32> = (0..8).collect();
        // Link 0: 1/4; links 1 and 2: 1/2 each.
        let expected = (0.25 + 0.5 + 0.5) / 3.0;
        assert!((max_fraction_score(&pred, &TRUTH).unwrap().unwrap() - expected).abs() < 1e-15);
        assert_eq!(purity(&pred, &TRUTH), Ok(Some(1.0)));
        // No pair is together in pred: ARI = 2 (0 - fn fp) / (...) with tp = 0.
        // Pairs: 28 in all; together in truth 6 + 1 + 1 = 8 (fn); fp = 0; tn = 20.
        // ARI = 2 (0 * 20 - 8 * 0) / ((0 + 8)(8 + 20) + (0 + 0)(0 + 20)) = 0.
        assert_eq!(adjusted_rand_index(&pred, &TRUTH), Ok(Some(0.0)));
        // MI = H(truth); H(pred) = ln 8; NMI = 2 H(truth) / (H(truth) + ln 8).
        let h = -(0.5f64 * 0.5f64.ln() + 2.0 * 0.25 * 0.25f64.ln());
        let nmi = 2.0 * h / (h + 8f64.ln());
        assert!(
            (normalised_mutual_information(&pred, &TRUTH)
                .unwrap()
                .unwrap()
                - nmi)
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn perfect_segmentation_under_any_renaming() {
        let pred = [5, 5, 5, 5, -1, -1, 9, 9];
        assert_eq!(max_fraction_score(&pred, &TRUTH), Ok(Some(1.0)));
        assert_eq!(purity(&pred, &TRUTH), Ok(Some(1.0)));
        assert_eq!(adjusted_rand_index(&pred, &TRUTH), Ok(Some(1.0)));
        assert!(
            (normalised_mutual_information(&pred, &TRUTH)
                .unwrap()
                .unwrap()
                - 1.0)
                .abs()
                < 1e-12
        );
    }

    #[test]
    fn a_link_cut_in_half() {
        // Link 0 split 2 + 2: its share is 1/2; the others are whole.
        let pred = [1, 1, 2, 2, 3, 3, 4, 4];
        let expected = (0.5 + 1.0 + 1.0) / 3.0;
        assert!((max_fraction_score(&pred, &TRUTH).unwrap().unwrap() - expected).abs() < 1e-15);
        // Hand count: tp = 1 + 1 + 1 + 1 = 4, together in truth 8 so fn = 4, fp = 0,
        // tn = 28 - 8 = 20; ARI = 2 (4 * 20 - 0) / ((4 + 4)(4 + 20) + (4 + 0)(0 + 20)) = 160/272.
        let ari = adjusted_rand_index(&pred, &TRUTH).unwrap().unwrap();
        assert!((ari - 160.0 / 272.0).abs() < 1e-15, "{ari}");
    }

    #[test]
    fn consistency_is_total_variation_per_link() {
        let pred_0 = [1, 1, 1, 1, 2, 2, 3, 3];
        // Link 0 moves half of its voxels to label 2: TV = 1/2. Links 1, 2 unchanged.
        let pred_t = [1, 1, 2, 2, 2, 2, 3, 3];
        let expected = (0.5 + 1.0 + 1.0) / 3.0;
        let s = consistency(&pred_t, &TRUTH, &pred_0, &TRUTH)
            .unwrap()
            .unwrap();
        assert!((s - expected).abs() < 1e-15);
        // Swapped ids for link 1 and 2: both fully inconsistent.
        let swapped = [1, 1, 1, 1, 3, 3, 2, 2];
        let s = consistency(&swapped, &TRUTH, &pred_0, &TRUTH)
            .unwrap()
            .unwrap();
        assert!((s - 1.0 / 3.0).abs() < 1e-15);
        // Unassigned voxels are a label of their own: no gain from leaving voxels out.
        let dropped = [1, 1, -1, -1, 2, 2, 3, 3];
        let s = consistency(&dropped, &TRUTH, &pred_0, &TRUTH)
            .unwrap()
            .unwrap();
        assert!((s - expected).abs() < 1e-15);
    }

    #[test]
    fn consistency_skips_links_missing_in_a_frame() {
        // Link 2 (the head, say) is missing at t: only links 0 and 1 count.
        let groups_t = [0, 0, 0, 0, 1, 1];
        let pred_t = [1, 1, 1, 1, 2, 2];
        let pred_0 = [1, 1, 1, 1, 2, 2, 3, 3];
        assert_eq!(
            consistency(&pred_t, &groups_t, &pred_0, &TRUTH),
            Ok(Some(1.0))
        );
        assert_eq!(consistency(&[], &[], &pred_0, &TRUTH), Ok(None));
    }

    #[test]
    fn clutter_is_left_out() {
        let groups = [0, 0, -1, -1];
        let pred = [1, 1, 2, 3];
        assert_eq!(max_fraction_score(&pred, &groups), Ok(Some(1.0)));
        assert_eq!(purity(&pred, &groups), Ok(Some(1.0)));
        assert_eq!(max_fraction_score(&pred, &[-1; 4]), Ok(None));
    }

    #[test]
    fn vertex_consistency_counts_unassigned_as_changed() {
        assert_eq!(
            vertex_consistency(&[1, 1, 2, -1], &[1, 2, 2, -1]),
            Ok(Some(0.5))
        );
        assert_eq!(vertex_consistency(&[], &[]), Ok(None));
    }

    #[test]
    fn arrays_that_cannot_pair_are_an_error() {
        let short = [0, 1];
        let mismatch = LengthMismatch {
            labels: 2,
            other: 8,
        };
        assert_eq!(max_fraction_score(&short, &TRUTH), Err(mismatch));
        assert_eq!(purity(&short, &TRUTH), Err(mismatch));
        assert_eq!(adjusted_rand_index(&short, &TRUTH), Err(mismatch));
        assert_eq!(normalised_mutual_information(&short, &TRUTH), Err(mismatch));
        assert_eq!(consistency(&short, &TRUTH, &TRUTH, &TRUTH), Err(mismatch));
        assert_eq!(vertex_consistency(&short, &TRUTH), Err(mismatch));
        assert!(mismatch.to_string().contains("2 labels against 8"));
    }
}
