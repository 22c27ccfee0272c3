//! Hidden Markov models with Gaussian emissions (diagonal covariances), in log space:
//! Baum-Welch training, forward scoring and Viterbi decoding.
//!
//! The M-step is hmmlearn's `GaussianHMM(covariance_type="diag")` with its default priors
//! (means with no prior, each variance `(0.01 + Σ γ (x - μ)²) / max(Σ γ, 1e-5)`, the start and
//! transition probabilities the normalised expected counts), so that from the same start the
//! two give the same models (`fixtures/hmm/`, written by `scripts/make_hmm_goldens.py`).

use crate::{Error, check};
use serde::{Deserialize, Serialize};

/// hmmlearn's `covars_prior`: added to every variance's numerator, so that a state that
/// explains a single frame keeps a positive variance.
pub const VARIANCE_PRIOR: f64 = 1e-2;

/// A hidden Markov model with one diagonal Gaussian per state.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct GaussianHmm {
    /// The probability of starting in each state.
    pub start: Vec<f64>,
    /// `trans[i][j]`: the probability of going from state `i` to state `j`.
    pub trans: Vec<Vec<f64>>,
    /// Each state's mean.
    pub means: Vec<Vec<f64>>,
    /// Each state's variances, one per feature.
    pub vars: Vec<Vec<f64>>,
}

/// `log(Σ exp(values))`, exact for large magnitudes; `-∞` for no value or all `-∞`.
fn log_sum_exp(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let top = values.clone().fold(f64::NEG_INFINITY, f64::max);
    if top == f64::NEG_INFINITY {
        return top;
    }
    top + values.map(|v| (v - top).exp()).sum::<f64>().ln()
}

fn ln(p: f64) -> f64 {
    if p > 0.0 { p.ln() } else { f64::NEG_INFINITY }
}

impl GaussianHmm {
    /// Number of states.
    pub fn states(&self) -> usize {
        self.start.len()
    }

    /// Number of features.
    pub fn dim(&self) -> usize {
        self.means.first().map_or(0, Vec::len)
    }

    /// Checks a model read from elsewhere (a file): at least one state; `trans` square and
    /// `means`, `vars` one row of the same length per state; probabilities in `[0, 1]`, means
    /// finite, variances positive and finite. Scoring a model that fails would index out of
    /// range or give NaN.
    pub fn validate(&self) -> Result<(), Error> {
        let (s, d) = (self.states(), self.dim());
        if s == 0 || d == 0 {
            return Err(Error::Empty("a model needs a state and a feature".into()));
        }
        let shaped = self.trans.len() == s
            && self.trans.iter().all(|r| r.len() == s)
            && self.means.len() == s
            && self.vars.len() == s
            && self.means.iter().chain(&self.vars).all(|r| r.len() == d);
        if !shaped {
            return Err(Error::Dimension(format!(
                "a model of {s} states and {d} features needs a {s} by {s} transition matrix and {s} means and variances of {d} each"
            )));
        }
        let probabilities = self.start.iter().chain(self.trans.iter().flatten());
        if !probabilities.copied().all(|p| (0.0..=1.0).contains(&p))
            || !self.means.iter().flatten().all(|m| m.is_finite())
            || !self
                .vars
                .iter()
                .flatten()
                .all(|v| v.is_finite() && *v > 0.0)
        {
            return Err(Error::NotFinite(
                "a probability outside [0, 1], a mean not finite or a variance not positive".into(),
            ));
        }
        Ok(())
    }

    /// A starting model for `states` states on `sequences`: a left-to-right cut of every
    /// sequence into `states` equal runs of frames gives each state its frames' mean and
    /// variance (plus [`VARIANCE_PRIOR`]); the start favours the first state and every state
    /// favours staying (0.6) over the next (0.3) and the others.
    pub fn initial(sequences: &[&[Vec<f64>]], states: usize) -> Result<GaussianHmm, Error> {
        let dim = check(sequences, None)?;
        if states == 0 {
            return Err(Error::Empty("a model needs at least one state".into()));
        }
        let mut sum = vec![vec![0.0; dim]; states];
        let mut sum2 = vec![vec![0.0; dim]; states];
        let mut count = vec![0.0; states];
        for s in sequences {
            for (t, x) in s.iter().enumerate() {
                let k = t * states / s.len();
                count[k] += 1.0;
                for d in 0..dim {
                    sum[k][d] += x[d];
                    sum2[k][d] += x[d] * x[d];
                }
            }
        }
        let mut means = vec![vec![0.0; dim]; states];
        let mut vars = vec![vec![1.0; dim]; states];
        for k in 0..states {
            let n: f64 = count[k];
            if n > 0.0 {
                for d in 0..dim {
                    let m = sum[k][d] / n;
                    means[k][d] = m;
                    vars[k][d] = (sum2[k][d] / n - m * m).max(0.0) + VARIANCE_PRIOR;
                }
            }
        }
        let others = if states > 2 {
            0.1 / (states - 2) as f64
        } else {
            0.0
        };
        let trans = (0..states)
            .map(|i| {
                let mut row: Vec<f64> = (0..states)
                    .map(|j| match j {
                        _ if j == i => 0.6,
                        _ if j == (i + 1) % states => 0.3,
                        _ => others,
                    })
                    .collect();
                let total: f64 = row.iter().sum();
                row.iter_mut().for_each(|p| *p /= total);
                row
            })
            .collect();
        let mut start = vec![0.1 / states as f64; states];
        start[0] += 0.9;
        Ok(GaussianHmm {
            start,
            trans,
            means,
            vars,
        })
    }

    /// The transition probabilities' logarithms.
    fn log_trans(&self) -> Vec<Vec<f64>> {
        self.trans
            .iter()
            .map(|r| r.iter().map(|&p| ln(p)).collect())
            .collect()
    }

    /// `log p(x | state)` for every frame and state.
    fn emissions(&self, sequence: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let d = self.dim() as f64;
        let constant: Vec<f64> = self
            .vars
            .iter()
            .map(|v| {
                -0.5 * (d * (2.0 * std::f64::consts::PI).ln()
                    + v.iter().map(|x| x.ln()).sum::<f64>())
            })
            .collect();
        sequence
            .iter()
            .map(|x| {
                (0..self.states())
                    .map(|k| {
                        let q: f64 = x
                            .iter()
                            .zip(&self.means[k])
                            .zip(&self.vars[k])
                            .map(|((x, m), v)| (x - m) * (x - m) / v)
                            .sum();
                        constant[k] - 0.5 * q
                    })
                    .collect()
            })
            .collect()
    }

    /// The forward variables `log α` and the sequence's log-likelihood.
    fn forward(&self, b: &[Vec<f64>]) -> (Vec<Vec<f64>>, f64) {
        let s = self.states();
        let log_trans = self.log_trans();
        let mut alpha = vec![vec![0.0; s]; b.len()];
        for k in 0..s {
            alpha[0][k] = ln(self.start[k]) + b[0][k];
        }
        for t in 1..b.len() {
            for j in 0..s {
                let prev = &alpha[t - 1];
                alpha[t][j] = log_sum_exp((0..s).map(|i| prev[i] + log_trans[i][j])) + b[t][j];
            }
        }
        let total = log_sum_exp(alpha[b.len() - 1].iter().copied());
        (alpha, total)
    }

    /// The backward variables `log β`.
    fn backward(&self, b: &[Vec<f64>]) -> Vec<Vec<f64>> {
        let s = self.states();
        let log_trans = self.log_trans();
        let mut beta = vec![vec![0.0; s]; b.len()];
        for t in (0..b.len().saturating_sub(1)).rev() {
            for i in 0..s {
                let next = &beta[t + 1];
                beta[t][i] = log_sum_exp((0..s).map(|j| log_trans[i][j] + b[t + 1][j] + next[j]));
            }
        }
        beta
    }

    /// The log-likelihood of `sequence` under the model (the forward algorithm).
    pub fn score(&self, sequence: &[Vec<f64>]) -> Result<f64, Error> {
        check(&[sequence], Some(self.dim()))?;
        Ok(self.forward(&self.emissions(sequence)).1)
    }

    /// The likeliest state path of `sequence` (Viterbi) and its log-probability.
    pub fn viterbi(&self, sequence: &[Vec<f64>]) -> Result<(Vec<usize>, f64), Error> {
        check(&[sequence], Some(self.dim()))?;
        let b = self.emissions(sequence);
        let s = self.states();
        let log_trans = self.log_trans();
        let mut delta: Vec<f64> = (0..s).map(|k| ln(self.start[k]) + b[0][k]).collect();
        let mut back = vec![vec![0usize; s]; b.len()];
        for t in 1..b.len() {
            let mut next = vec![0.0; s];
            for j in 0..s {
                let (from, best) = (0..s)
                    .map(|i| (i, delta[i] + log_trans[i][j]))
                    .fold((0, f64::NEG_INFINITY), |a, c| if c.1 > a.1 { c } else { a });
                back[t][j] = from;
                next[j] = best + b[t][j];
            }
            delta = next;
        }
        let (mut state, best) = delta
            .iter()
            .copied()
            .enumerate()
            .fold((0, f64::NEG_INFINITY), |a, c| if c.1 > a.1 { c } else { a });
        let mut path = vec![0; b.len()];
        for t in (0..b.len()).rev() {
            path[t] = state;
            state = back[t][state];
        }
        Ok((path, best))
    }

    /// One Baum-Welch iteration on `sequences`: the expected counts under the current model,
    /// then hmmlearn's M-step. Returns the total log-likelihood under the model before the
    /// update.
    pub fn step(&mut self, sequences: &[&[Vec<f64>]]) -> Result<f64, Error> {
        let dim = check(sequences, Some(self.dim()))?;
        let s = self.states();
        let mut start = vec![0.0; s];
        let mut trans = vec![vec![0.0; s]; s];
        let mut post = vec![0.0; s];
        let mut obs = vec![vec![0.0; dim]; s];
        let mut obs2 = vec![vec![0.0; dim]; s];
        let mut total = 0.0;
        let log_trans = self.log_trans();
        for sequence in sequences {
            let b = self.emissions(sequence);
            let (alpha, likelihood) = self.forward(&b);
            let beta = self.backward(&b);
            total += likelihood;
            for t in 0..b.len() {
                for k in 0..s {
                    let gamma = (alpha[t][k] + beta[t][k] - likelihood).exp();
                    if t == 0 {
                        start[k] += gamma;
                    }
                    post[k] += gamma;
                    for d in 0..dim {
                        obs[k][d] += gamma * sequence[t][d];
                        obs2[k][d] += gamma * sequence[t][d] * sequence[t][d];
                    }
                }
                if t + 1 < b.len() {
                    for i in 0..s {
                        for j in 0..s {
                            trans[i][j] +=
                                (alpha[t][i] + log_trans[i][j] + b[t + 1][j] + beta[t + 1][j]
                                    - likelihood)
                                    .exp();
                        }
                    }
                }
            }
        }
        if !total.is_finite() {
            return Err(Error::NotFinite(
                "the data have zero likelihood under the model".into(),
            ));
        }
        let normalised = |row: &[f64]| -> Vec<f64> {
            let sum: f64 = row.iter().sum();
            if sum > 0.0 {
                row.iter().map(|p| p / sum).collect()
            } else {
                row.to_vec()
            }
        };
        self.start = normalised(&start);
        for (i, row) in trans.iter().enumerate() {
            if row.iter().sum::<f64>() > 0.0 {
                self.trans[i] = normalised(row);
            }
        }
        for k in 0..s {
            for d in 0..dim {
                let mean = obs[k][d] / post[k];
                if post[k] > 0.0 {
                    self.means[k][d] = mean;
                }
                let m = self.means[k][d];
                let spread = obs2[k][d] - 2.0 * m * obs[k][d] + m * m * post[k];
                self.vars[k][d] = (VARIANCE_PRIOR + spread) / post[k].max(1e-5);
            }
        }
        Ok(total)
    }

    /// Baum-Welch: up to `iterations` steps, stopping once the log-likelihood gains less than
    /// `tolerance`. Returns the log-likelihood before each step.
    pub fn fit(
        &mut self,
        sequences: &[&[Vec<f64>]],
        iterations: usize,
        tolerance: f64,
    ) -> Result<Vec<f64>, Error> {
        let mut history = Vec::with_capacity(iterations);
        for _ in 0..iterations {
            let likelihood = self.step(sequences)?;
            let gain = history.last().map(|&last| likelihood - last);
            history.push(likelihood);
            if gain.is_some_and(|g| g < tolerance) {
                break;
            }
        }
        Ok(history)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn log_sum_exp_is_exact_far_from_zero() {
        let v = [-1000.0, -1000.0];
        assert!((log_sum_exp(v.iter().copied()) - (-1000.0 + 2f64.ln())).abs() < 1e-12);
        assert_eq!(
            log_sum_exp([f64::NEG_INFINITY].iter().copied()),
            f64::NEG_INFINITY
        );
    }

    #[test]
    fn training_separates_two_regimes_and_bad_input_is_an_error() {
        let low: Vec<Vec<f64>> = (0..20).map(|t| vec![(t % 3) as f64 * 0.1]).collect();
        let high: Vec<Vec<f64>> = (0..20).map(|t| vec![5.0 + (t % 2) as f64 * 0.1]).collect();
        let both: Vec<Vec<f64>> = low.iter().chain(&high).cloned().collect();
        let mut model = GaussianHmm::initial(&[&both], 2).unwrap_or_else(|e| panic!("{e}"));
        let history = model
            .fit(&[&both], 20, 1e-6)
            .unwrap_or_else(|e| panic!("{e}"));
        assert!(
            history.windows(2).all(|w| w[1] >= w[0] - 1e-6),
            "{history:?}"
        );
        let (path, _) = model.viterbi(&both).unwrap_or_else(|e| panic!("{e}"));
        assert!(path[..20].iter().all(|&s| s == path[0]));
        assert!(path[20..].iter().all(|&s| s != path[0]));
        assert!(model.score(&[vec![1.0, 2.0]]).is_err());
        assert!(model.score(&[]).is_err());
        assert!(model.score(&[vec![f64::NAN]]).is_err());
    }
}
