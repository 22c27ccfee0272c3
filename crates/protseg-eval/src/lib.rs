//! Scores of a segmentation against ground truth (docs/method.md 6; the paper's section 4.2).
//!
//! - The paper's scores: [`max_fraction_score`] (the *coarsening score* against the rigid
//!   links, the *segmentation score* against an a-priori segmentation) and [`consistency`]
//!   (does each link keep its cluster ids over time).
//! - Beside them, because "one cluster for everything" scores 1 on all three: [`purity`],
//!   [`adjusted_rand_index`], [`normalised_mutual_information`], and the number of clusters
//!   against the visible protrusions.
//! - [`vertex_consistency`] for data with vertex correspondence (crane, horse).
//! - [`Evaluator`] scores a sequence frame by frame, keeping only frame 0 in memory, and
//!   [`Evaluator::mean`] averages.
//!
//! Unassigned voxels (label `-1`) count as one more label everywhere; ground-truth voxels of
//! no link (`-1`, clutter) are left out.
//!
//! ```
//! use protseg_eval::{Apriori, Evaluator};
//! let links = ["torso", "arm"].map(String::from);
//! let limbs = Apriori::new("limbs", &links, &[("torso", "torso"), ("arm", "arm")]);
//! let mut eval = Evaluator::new(vec![limbs]);
//! let truth = [0, 0, 0, 1, 1];
//! let first = eval.frame("0", &[4, 4, 4, 7, 7], &truth, Some(1)).unwrap();
//! assert_eq!(first.coarsening, Some(1.0));
//! let second = eval.frame("1", &[4, 4, 4, 4, 7], &truth, Some(1)).unwrap();
//! assert!(eval.frame("2", &[4, 4], &truth, Some(1)).is_err()); // labels that cannot pair
//! assert_eq!(second.consistency, Some(0.75)); // the arm lost half its voxels to the torso
//! assert_eq!(eval.mean().consistency_min, Some(0.75));
//! ```

mod scores;

pub use scores::{
    LengthMismatch, adjusted_rand_index, consistency, max_fraction_score,
    normalised_mutual_information, purity, vertex_consistency,
};

use serde::Serialize;
use std::collections::{BTreeMap, HashSet};

/// An a-priori segmentation of the links (docs/method.md 6: `limbs`, `extremities`, `bulk`).
#[derive(Debug, Clone, PartialEq)]
pub struct Apriori {
    /// Its name.
    pub name: String,
    /// The segment of each link id, `-1` for links it does not cover.
    pub segment_of_link: Vec<i32>,
    /// The segment names, by segment index.
    pub segments: Vec<String>,
}

impl Apriori {
    /// The segmentation that maps link `links[i]` to the segment named by `map` (pairs of link
    /// name and segment name; links absent from `map` are not covered).
    pub fn new<S: AsRef<str>>(name: &str, links: &[String], map: &[(S, S)]) -> Apriori {
        let mut segments: Vec<String> = map.iter().map(|(_, s)| s.as_ref().to_owned()).collect();
        segments.sort();
        segments.dedup();
        let segment_of_link = links
            .iter()
            .map(|link| {
                map.iter()
                    .find(|(l, _)| l.as_ref() == link)
                    .and_then(|(_, s)| segments.iter().position(|x| x == s.as_ref()))
                    .map_or(-1, |s| s as i32)
            })
            .collect();
        Apriori {
            name: name.to_owned(),
            segment_of_link,
            segments,
        }
    }

    /// Every segmentation of a fixture manifest's `apriori` (name to link name to segment
    /// name), in name order.
    pub fn all(
        links: &[String],
        apriori: &BTreeMap<String, BTreeMap<String, String>>,
    ) -> Vec<Apriori> {
        apriori
            .iter()
            .map(|(name, map)| {
                let pairs: Vec<(&str, &str)> =
                    map.iter().map(|(a, b)| (a.as_str(), b.as_str())).collect();
                Apriori::new(name, links, &pairs)
            })
            .collect()
    }

    /// The segment of each voxel, given its link id.
    pub fn groups(&self, truth: &[i32]) -> Vec<i32> {
        truth
            .iter()
            .map(|&link| {
                usize::try_from(link)
                    .ok()
                    .and_then(|l| self.segment_of_link.get(l).copied())
                    .unwrap_or(-1)
            })
            .collect()
    }
}

/// The scores of one frame.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FrameScores {
    /// The frame's stem.
    pub frame: String,
    /// Coarsening score (`None` without ground-truth voxels).
    pub coarsening: Option<f64>,
    /// Consistency score against the first frame (1 at the first frame).
    pub consistency: Option<f64>,
    /// Distinct produced labels, unassigned not counted.
    pub clusters: usize,
    /// Fraction of voxels unassigned.
    pub unassigned: f64,
    /// Protrusions that touch no other part, from the ground truth.
    pub visible_protrusions: Option<u32>,
    /// Segmentation score against each a-priori segmentation.
    pub segmentation: BTreeMap<String, f64>,
    /// Purity against each a-priori segmentation.
    pub purity: BTreeMap<String, f64>,
    /// Adjusted Rand index against each a-priori segmentation.
    pub ari: BTreeMap<String, f64>,
    /// Normalised mutual information against each a-priori segmentation.
    pub nmi: BTreeMap<String, f64>,
}

/// Scores averaged over a sequence.
#[derive(Debug, Clone, PartialEq, Default, Serialize)]
pub struct MeanScores {
    /// Mean coarsening score.
    pub coarsening: Option<f64>,
    /// Mean consistency over the frames after the first (1 for a single frame).
    pub consistency: Option<f64>,
    /// The lowest consistency of a frame.
    pub consistency_min: Option<f64>,
    /// Mean number of clusters.
    pub clusters: f64,
    /// Mean fraction of unassigned voxels.
    pub unassigned: f64,
    /// Mean number of visible protrusions.
    pub visible_protrusions: Option<f64>,
    /// Fraction of frames whose number of clusters is the visible protrusions plus one (the
    /// torso).
    pub clusters_match_protrusions: Option<f64>,
    /// Mean segmentation score per a-priori segmentation.
    pub segmentation: BTreeMap<String, f64>,
    /// Mean purity per a-priori segmentation.
    pub purity: BTreeMap<String, f64>,
    /// Mean adjusted Rand index per a-priori segmentation.
    pub ari: BTreeMap<String, f64>,
    /// Mean normalised mutual information per a-priori segmentation.
    pub nmi: BTreeMap<String, f64>,
}

/// Scores a sequence frame by frame (docs/method.md 6), holding only the first frame.
#[derive(Debug, Clone)]
pub struct Evaluator {
    apriori: Vec<Apriori>,
    first: Option<(Vec<i32>, Vec<i32>)>,
    frames: Vec<FrameScores>,
}

fn mean_of(values: impl Iterator<Item = f64>) -> Option<f64> {
    let (sum, n) = values.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    (n > 0).then(|| sum / n as f64)
}

impl Evaluator {
    /// An evaluator against these a-priori segmentations.
    pub fn new(apriori: Vec<Apriori>) -> Evaluator {
        Evaluator {
            apriori,
            first: None,
            frames: Vec::new(),
        }
    }

    /// Scores the next frame: `pred` the produced labels, `truth` the link id of each voxel
    /// (same order and length, or an error), `visible` the visible protrusions.
    pub fn frame(
        &mut self,
        stem: &str,
        pred: &[i32],
        truth: &[i32],
        visible: Option<u32>,
    ) -> Result<FrameScores, LengthMismatch> {
        let coarsening = max_fraction_score(pred, truth)?;
        let consistency = match &self.first {
            None => coarsening.map(|_| 1.0),
            Some((p0, t0)) => consistency(pred, truth, p0, t0)?,
        };
        if self.first.is_none() {
            self.first = Some((pred.to_vec(), truth.to_vec()));
        }
        let clusters = pred
            .iter()
            .filter(|&&l| l >= 0)
            .collect::<HashSet<_>>()
            .len();
        let unassigned = if pred.is_empty() {
            0.0
        } else {
            pred.iter().filter(|&&l| l < 0).count() as f64 / pred.len() as f64
        };
        let mut scores = FrameScores {
            frame: stem.to_owned(),
            coarsening,
            consistency,
            clusters,
            unassigned,
            visible_protrusions: visible,
            segmentation: BTreeMap::new(),
            purity: BTreeMap::new(),
            ari: BTreeMap::new(),
            nmi: BTreeMap::new(),
        };
        for a in &self.apriori {
            let groups = a.groups(truth);
            let name = a.name.clone();
            let entries = [
                (&mut scores.segmentation, max_fraction_score(pred, &groups)?),
                (&mut scores.purity, purity(pred, &groups)?),
                (&mut scores.ari, adjusted_rand_index(pred, &groups)?),
                (
                    &mut scores.nmi,
                    normalised_mutual_information(pred, &groups)?,
                ),
            ];
            for (map, value) in entries {
                if let Some(v) = value {
                    map.insert(name.clone(), v);
                }
            }
        }
        self.frames.push(scores.clone());
        Ok(scores)
    }

    /// The frames scored so far.
    pub fn frames(&self) -> &[FrameScores] {
        &self.frames
    }

    /// The averages over the frames scored so far.
    pub fn mean(&self) -> MeanScores {
        let f = &self.frames;
        let n = f.len().max(1) as f64;
        let later: Vec<f64> = f.iter().skip(1).filter_map(|s| s.consistency).collect();
        let by_name = |pick: fn(&FrameScores) -> &BTreeMap<String, f64>| {
            let mut out = BTreeMap::new();
            for a in &self.apriori {
                if let Some(m) = mean_of(f.iter().filter_map(|s| pick(s).get(&a.name).copied())) {
                    out.insert(a.name.clone(), m);
                }
            }
            out
        };
        MeanScores {
            coarsening: mean_of(f.iter().filter_map(|s| s.coarsening)),
            consistency: if f.len() > 1 {
                mean_of(later.iter().copied())
            } else {
                f.first().and_then(|s| s.consistency)
            },
            consistency_min: f
                .iter()
                .filter_map(|s| s.consistency)
                .min_by(f64::total_cmp),
            clusters: f.iter().map(|s| s.clusters as f64).sum::<f64>() / n,
            unassigned: f.iter().map(|s| s.unassigned).sum::<f64>() / n,
            visible_protrusions: mean_of(
                f.iter()
                    .filter_map(|s| s.visible_protrusions.map(f64::from)),
            ),
            clusters_match_protrusions: mean_of(f.iter().filter_map(|s| {
                s.visible_protrusions
                    .map(|v| f64::from(u8::from(s.clusters == v as usize + 1)))
            })),
            segmentation: by_name(|s| &s.segmentation),
            purity: by_name(|s| &s.purity),
            ari: by_name(|s| &s.ari),
            nmi: by_name(|s| &s.nmi),
        }
    }
}
