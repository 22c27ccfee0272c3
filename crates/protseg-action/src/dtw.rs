//! Dynamic time warping: the baseline classifier (the nearest training sequence).

/// The DTW distance between two sequences of feature vectors: the least sum, over a monotone
/// alignment of their frames, of the Euclidean distances between aligned frames, divided by
/// the two lengths' sum (so that long sequences are not penalised). `f64::INFINITY` if either
/// is empty.
pub fn distance(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    if a.is_empty() || b.is_empty() {
        return f64::INFINITY;
    }
    let cost = |i: usize, j: usize| -> f64 {
        a[i].iter()
            .zip(&b[j])
            .map(|(x, y)| (x - y) * (x - y))
            .sum::<f64>()
            .sqrt()
    };
    // One row at a time: row[j] is the best cost of aligning a[..=i] with b[..=j].
    let mut previous = vec![f64::INFINITY; b.len()];
    let mut row = vec![f64::INFINITY; b.len()];
    for i in 0..a.len() {
        for j in 0..b.len() {
            let best = match (i, j) {
                (0, 0) => 0.0,
                (0, _) => row[j - 1],
                (_, 0) => previous[0],
                _ => previous[j].min(previous[j - 1]).min(row[j - 1]),
            };
            row[j] = best + cost(i, j);
        }
        std::mem::swap(&mut previous, &mut row);
    }
    previous[b.len() - 1] / (a.len() + b.len()) as f64
}

/// The index of the training sequence nearest to `query` by [`distance`], and the distance.
pub fn nearest(query: &[Vec<f64>], training: &[&[Vec<f64>]]) -> Option<(usize, f64)> {
    training
        .iter()
        .enumerate()
        .map(|(i, t)| (i, distance(query, t)))
        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn seq(values: &[f64]) -> Vec<Vec<f64>> {
        values.iter().map(|&v| vec![v]).collect()
    }

    #[test]
    fn a_sequence_played_slower_is_at_distance_zero() {
        let a = seq(&[0.0, 1.0, 2.0, 1.0, 0.0]);
        let slow = seq(&[0.0, 0.0, 1.0, 1.0, 2.0, 2.0, 1.0, 0.0]);
        assert_eq!(distance(&a, &slow), 0.0);
        assert!(distance(&a, &seq(&[5.0, 5.0])) > 1.0);
        assert_eq!(distance(&a, &[]), f64::INFINITY);
    }

    #[test]
    fn the_nearest_is_the_one_of_the_same_shape() {
        let up = seq(&[0.0, 1.0, 2.0, 3.0]);
        let down = seq(&[3.0, 2.0, 1.0, 0.0]);
        let query = seq(&[0.0, 0.5, 1.0, 2.0, 3.0]);
        assert_eq!(nearest(&query, &[&down, &up]).map(|n| n.0), Some(1));
    }
}
