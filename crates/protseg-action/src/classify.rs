//! Classifiers of feature sequences ([`crate::features`]): one [`GaussianHmm`] per action
//! ([`Classifier`]), and the baseline, the nearest training sequence by [`crate::dtw`].
//! Features are standardised by the training set's mean and spread, stored with the model.

use crate::hmm::GaussianHmm;
use crate::{Error, check, dtw};
use serde::{Deserialize, Serialize};

/// Training options.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Options {
    /// Hidden states per action.
    pub states: usize,
    /// Baum-Welch iterations at most.
    pub iterations: usize,
    /// Stop when an iteration gains less log-likelihood than this, per frame.
    pub tolerance: f64,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            states: 4,
            iterations: 30,
            tolerance: 1e-4,
        }
    }
}

/// A trained classifier: the feature standardisation and one model per action.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Classifier {
    /// The training options.
    pub options: Options,
    /// Per feature, the training mean.
    pub mean: Vec<f64>,
    /// Per feature, the training standard deviation (1 where it is zero).
    pub scale: Vec<f64>,
    /// The actions and their models, by name.
    pub actions: Vec<(String, GaussianHmm)>,
}

/// A prediction: the likeliest action and its log-likelihood per frame.
#[derive(Debug, Clone, PartialEq)]
pub struct Prediction {
    /// The action.
    pub action: String,
    /// Its model's log-likelihood of the sequence, per frame.
    pub score: f64,
}

impl Classifier {
    /// Trains one model per action on `sequences`, labelled by `actions` (one each).
    pub fn train(
        sequences: &[Vec<Vec<f64>>],
        actions: &[String],
        options: &Options,
    ) -> Result<Classifier, Error> {
        if sequences.len() != actions.len() {
            return Err(Error::Dimension(format!(
                "{} sequences for {} labels",
                sequences.len(),
                actions.len()
            )));
        }
        let views: Vec<&[Vec<f64>]> = sequences.iter().map(Vec::as_slice).collect();
        let dim = check(&views, None)?;
        let n = views.iter().map(|s| s.len()).sum::<usize>() as f64;
        let mut mean = vec![0.0; dim];
        let mut scale = vec![0.0; dim];
        for x in views.iter().flat_map(|s| s.iter()) {
            for d in 0..dim {
                mean[d] += x[d] / n;
            }
        }
        for x in views.iter().flat_map(|s| s.iter()) {
            for d in 0..dim {
                scale[d] += (x[d] - mean[d]).powi(2) / n;
            }
        }
        let scale: Vec<f64> = scale
            .iter()
            .map(|v| if *v > 1e-18 { v.sqrt() } else { 1.0 })
            .collect();
        let mut classifier = Classifier {
            options: *options,
            mean,
            scale,
            actions: Vec::new(),
        };
        let standard: Vec<Vec<Vec<f64>>> = sequences
            .iter()
            .map(|s| classifier.standardised(s))
            .collect();
        let mut names: Vec<&String> = actions.iter().collect();
        names.sort();
        names.dedup();
        for name in names {
            let mine: Vec<&[Vec<f64>]> = standard
                .iter()
                .zip(actions)
                .filter(|(_, a)| *a == name)
                .map(|(s, _)| s.as_slice())
                .collect();
            let frames = mine.iter().map(|s| s.len()).sum::<usize>() as f64;
            let mut model = GaussianHmm::initial(&mine, options.states)?;
            model.fit(&mine, options.iterations, options.tolerance * frames)?;
            classifier.actions.push((name.clone(), model));
        }
        Ok(classifier)
    }

    /// Checks a classifier read from elsewhere (a file): at least one action, every model
    /// valid ([`GaussianHmm::validate`]) and of the standardisation's dimension, every spread
    /// positive and finite.
    pub fn validate(&self) -> Result<(), Error> {
        if self.actions.is_empty() {
            return Err(Error::Empty("the classifier has no action".into()));
        }
        let dim = self.mean.len();
        if self.scale.len() != dim
            || !self.mean.iter().all(|m| m.is_finite())
            || !self.scale.iter().all(|s| s.is_finite() && *s > 0.0)
        {
            return Err(Error::NotFinite(format!(
                "the standardisation needs {dim} finite means and as many positive spreads"
            )));
        }
        for (name, model) in &self.actions {
            model
                .validate()
                .map_err(|e| Error::Dimension(format!("action {name}: {e}")))?;
            if model.dim() != dim {
                return Err(Error::Dimension(format!(
                    "action {name}: a model of {} features for {dim} standardised ones",
                    model.dim()
                )));
            }
        }
        Ok(())
    }

    /// `sequence` standardised by the training set's mean and spread.
    pub fn standardised(&self, sequence: &[Vec<f64>]) -> Vec<Vec<f64>> {
        sequence
            .iter()
            .map(|x| {
                x.iter()
                    .zip(self.mean.iter().zip(&self.scale))
                    .map(|(v, (m, s))| (v - m) / s)
                    .collect()
            })
            .collect()
    }

    /// The likeliest action for `sequence`.
    pub fn predict(&self, sequence: &[Vec<f64>]) -> Result<Prediction, Error> {
        check(&[sequence], Some(self.mean.len()))?;
        let x = self.standardised(sequence);
        let mut best: Option<Prediction> = None;
        for (name, model) in &self.actions {
            let score = model.score(&x)? / x.len() as f64;
            if best.as_ref().is_none_or(|b| score > b.score) {
                best = Some(Prediction {
                    action: name.clone(),
                    score,
                });
            }
        }
        best.ok_or_else(|| Error::Empty("the classifier has no action".into()))
    }
}

/// The baseline: the action of the training sequence nearest to `sequence` by DTW, on
/// features standardised as `classifier` does (`training` is already standardised, by
/// [`Classifier::standardised`], once for every query); the score is minus the distance.
pub fn nearest_neighbour(
    classifier: &Classifier,
    training: &[&[Vec<f64>]],
    actions: &[String],
    sequence: &[Vec<f64>],
) -> Option<Prediction> {
    let (i, distance) = dtw::nearest(&classifier.standardised(sequence), training)?;
    Some(Prediction {
        action: actions.get(i)?.clone(),
        score: -distance,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sequence(kind: usize, phase: f64, length: usize) -> Vec<Vec<f64>> {
        (0..length)
            .map(|t| {
                let x = t as f64 * 0.4 + phase;
                match kind {
                    0 => vec![x.sin(), 0.1 * x.cos()],
                    _ => vec![0.2 * x.cos(), 1.0 + x.sin().abs()],
                }
            })
            .collect()
    }

    #[test]
    fn two_actions_are_told_apart_by_both_classifiers() {
        let mut train = Vec::new();
        let mut labels = Vec::new();
        for i in 0..6 {
            for kind in 0..2 {
                train.push(sequence(kind, i as f64 * 0.7, 30 + 3 * i));
                labels.push(["swing", "lift"][kind].to_string());
            }
        }
        let c = Classifier::train(&train, &labels, &Options::default())
            .unwrap_or_else(|e| panic!("{e}"));
        for kind in 0..2 {
            let test = sequence(kind, 5.3, 40);
            let want = ["swing", "lift"][kind];
            assert_eq!(
                c.predict(&test).map(|p| p.action).ok().as_deref(),
                Some(want)
            );
            let standard: Vec<Vec<Vec<f64>>> = train.iter().map(|s| c.standardised(s)).collect();
            let views: Vec<&[Vec<f64>]> = standard.iter().map(Vec::as_slice).collect();
            let nn = nearest_neighbour(&c, &views, &labels, &test).map(|p| p.action);
            assert_eq!(nn.as_deref(), Some(want));
        }
        assert!(c.predict(&[vec![1.0]]).is_err());
        let text = serde_json::to_string(&c).unwrap_or_default();
        let back: Classifier = serde_json::from_str(&text).unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(back, c);
        assert_eq!(back.validate(), Ok(()));
        // A damaged model is refused, not scored.
        let mut short = c.clone();
        short.actions[0].1.trans.pop();
        assert!(
            short
                .validate()
                .is_err_and(|e| e.to_string().contains("transition"))
        );
        let mut flat = c.clone();
        flat.actions[1].1.vars[0][0] = 0.0;
        assert!(flat.validate().is_err());
        let mut narrow = c.clone();
        narrow.scale.pop();
        assert!(narrow.validate().is_err());
    }
}
