//! The sparse symmetric matrix `M = (I - W)^T (I - W)` (docs/method.md 1.3).

use protseg_graph::Neighbours;
pub use protseg_linalg::SymMatrix;
use rayon::prelude::*;

/// Assembles `M = (I - W)^T (I - W)` from the neighbour lists and their weights.
///
/// Row `i` of `I - W` is `r_i = e_i - sum_j w_ij e_j`, so `M = sum_i r_i r_i^T`, and row `a`
/// of `M` gathers `r_i[a] r_i` over the `i` whose `r_i` touches `a`: `a` itself and the points
/// that have `a` as a neighbour. Rows are built in parallel, each summed in a fixed order, so
/// the matrix does not depend on the number of threads.
pub fn assemble(nb: &Neighbours, w: &[f64]) -> SymMatrix {
    let n = nb.len();
    let k = nb.k;
    // Reverse neighbours: for each a, the (i, slot) with nb.of(i)[slot] == a, in order of i.
    let mut rev_start = vec![0usize; n + 1];
    for &j in &nb.indices {
        rev_start[j as usize + 1] += 1;
    }
    for a in 0..n {
        rev_start[a + 1] += rev_start[a];
    }
    let mut rev = vec![(0u32, 0u32); nb.indices.len()];
    let mut next = rev_start.clone();
    for i in 0..n {
        for (slot, &j) in nb.of(i).iter().enumerate() {
            rev[next[j as usize]] = (i as u32, slot as u32);
            next[j as usize] += 1;
        }
    }
    let rows: Vec<(Vec<u32>, Vec<f64>)> = (0..n)
        .into_par_iter()
        .map(|a| {
            let mut entries: Vec<(u32, f64)> = Vec::with_capacity((k + 1) * (k + 1));
            // r_i as (index, value) pairs: (i, 1) and (j, -w_ij).
            let mut add_row = |i: usize, coefficient: f64| {
                entries.push((i as u32, coefficient));
                for (slot, &j) in nb.of(i).iter().enumerate() {
                    entries.push((j, -coefficient * w[i * k + slot]));
                }
            };
            add_row(a, 1.0); // r_a[a] = 1
            for &(i, slot) in &rev[rev_start[a]..rev_start[a + 1]] {
                add_row(i as usize, -w[i as usize * k + slot as usize]);
            }
            entries.sort_by_key(|e| e.0);
            let mut cols = Vec::with_capacity(entries.len());
            let mut vals: Vec<f64> = Vec::with_capacity(entries.len());
            for (j, v) in entries {
                if cols.last() == Some(&j) {
                    *vals.last_mut().unwrap_or(&mut 0.0) += v;
                } else {
                    cols.push(j);
                    vals.push(v);
                }
            }
            (cols, vals)
        })
        .collect();
    let mut row_ptr = Vec::with_capacity(n + 1);
    row_ptr.push(0);
    let total: usize = rows.iter().map(|r| r.0.len()).sum();
    let mut cols = Vec::with_capacity(total);
    let mut vals = Vec::with_capacity(total);
    for (c, v) in rows {
        cols.extend(c);
        vals.extend(v);
        row_ptr.push(cols.len());
    }
    SymMatrix {
        n,
        row_ptr,
        cols,
        vals,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;

    #[test]
    fn equals_the_dense_product_and_annihilates_constants() {
        let points: Vec<[f64; 3]> = (0..30)
            .map(|i| {
                [
                    (i % 5) as f64,
                    (i / 5) as f64 * 0.9,
                    (i * 7 % 3) as f64 * 0.2,
                ]
            })
            .collect();
        let nb = protseg_graph::knn(&points, 6).unwrap();
        let w = crate::weights::reconstruction_weights(&points, &nb, 1e-3);
        let m = assemble(&nb, &w);
        let n = points.len();
        let mut iw = DMatrix::<f64>::identity(n, n);
        for i in 0..n {
            for (s, &j) in nb.of(i).iter().enumerate() {
                iw[(i, j as usize)] -= w[i * 6 + s];
            }
        }
        let dense = iw.transpose() * &iw;
        let mut y = vec![0.0; n];
        for c in 0..n {
            let mut e = vec![0.0; n];
            e[c] = 1.0;
            m.mul(&e, &mut y);
            for r in 0..n {
                assert!((y[r] - dense[(r, c)]).abs() < 1e-12);
            }
        }
        m.mul(&vec![1.0; n], &mut y);
        assert!(y.iter().all(|v| v.abs() < 1e-12));
    }
}
