//! The ARPACK backend (feature `arpack`): `dsaupd`/`dseupd` in shift-invert mode (mode 3)
//! through the system's libarpack, the same operator as the Lanczos path: `(M + shift I)^-1`
//! on the complement of the deflated vectors, applied with the same Cholesky factor.
//!
//! The FFI calls are, with one call of glibc's `malloc_trim` in `eigen.rs`, the only unsafe
//! code of the project: ARPACK's reverse-communication interface reads and writes the buffers
//! passed to it, whose sizes are the ones its documentation prescribes (checked below before
//! every call).
#![allow(unsafe_code)]

use crate::Error;
use crate::SymMatrix;
use crate::eigen::{EigenOptions, Eigenpairs, Factor, accepted, residual_floor};
use arpack_ng_sys::{dsaupd_c, dseupd_c};

/// ARPACK's integer (`a_int`: a C `int` in the LP64 build Debian ships).
#[allow(non_camel_case_types)]
type a_int = std::os::raw::c_int;

fn dot(a: &[f64], b: &[f64]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

fn project(x: &mut [f64], basis: &[Vec<f64>]) {
    for q in basis {
        let c = dot(q, x);
        x.iter_mut().zip(q).for_each(|(xi, qi)| *xi -= c * qi);
    }
}

/// The `count` smallest eigenpairs of `m` orthogonal to `deflate`, by ARPACK.
pub fn smallest(
    m: &SymMatrix,
    factor: &Factor,
    count: usize,
    deflate: &[Vec<f64>],
    options: &EigenOptions,
) -> Result<Eigenpairs, Error> {
    let n = m.n;
    if count == 0 || count + 1 >= n.saturating_sub(deflate.len()) {
        return Err(Error::TooSmall(format!(
            "{count} eigenvectors asked of a matrix of order {n}"
        )));
    }
    let mut work = Workspace::new(n, count, deflate, options);
    let solves = work.iterate(factor, deflate)?;
    let z = work.extract(count, -factor.shift)?;
    let pairs = ritz_pairs(m, &z, count, deflate);
    // Accepted on the same test as the Lanczos path: finite, and each true residual
    // |M v - λ v| within 1e-3 |λ| plus the rounding floor. ARPACK's own test is on the
    // shift-inverted operator, which can pass with a vector M does not have, or with NaN.
    let floor = residual_floor(m, options);
    if !pairs
        .iter()
        .all(|(l, v, r)| accepted(*l, *r, floor) && v.iter().all(|x| x.is_finite()))
    {
        return Err(Error::NotConverged {
            iterations: solves,
            pairs: pairs.iter().map(|p| (p.0, p.2)).collect(),
            tolerance: floor,
        });
    }
    Ok(Eigenpairs {
        values: pairs.iter().map(|p| p.0).collect(),
        residuals: pairs.iter().map(|p| p.2).collect(),
        vectors: pairs.into_iter().map(|p| p.1).collect(),
        iterations: solves,
    })
}

/// ARPACK's tolerance: 0 for machine precision.
const TOL: f64 = 0.0;

/// The state of one ARPACK run (`dsaupd`, then `dseupd`): its buffers, each of the length
/// ARPACK's documentation asks for, for a matrix of order `n`, `nev` wanted pairs and `ncv`
/// Lanczos vectors.
struct Workspace {
    n: usize,
    nev: a_int,
    ncv: usize,
    lworkl: usize,
    ido: a_int,
    info: a_int,
    resid: Vec<f64>,
    v: Vec<f64>,
    iparam: [a_int; 11],
    ipntr: [a_int; 11],
    workd: Vec<f64>,
    workl: Vec<f64>,
}

impl Workspace {
    /// The buffers for the `count` smallest eigenpairs of a matrix of order `n` in
    /// shift-invert mode, at most `options.max_iter` update iterations, started from a deterministic
    /// vector orthogonal to `deflate`.
    fn new(n: usize, count: usize, deflate: &[Vec<f64>], options: &EigenOptions) -> Workspace {
        let ncv = (2 * count + 1).max(20).min(n - 1);
        let lworkl = ncv * (ncv + 8);
        let mut resid: Vec<f64> = (0..n)
            .map(|i| ((i * 7919 % 1009) as f64 / 1009.0) - 0.5)
            .collect();
        project(&mut resid, deflate);
        let mut iparam = [0 as a_int; 11];
        iparam[0] = 1; // exact shifts
        iparam[2] = options.max_iter as a_int;
        iparam[6] = 3; // shift-invert
        Workspace {
            n,
            nev: count as a_int,
            ncv,
            lworkl,
            ido: 0,
            info: 1, // start from `resid`, a deterministic vector
            resid,
            v: vec![0.0; n * ncv],
            iparam,
            ipntr: [0 as a_int; 11],
            workd: vec![0.0; 3 * n],
            workl: vec![0.0; lworkl],
        }
    }

    /// Runs `dsaupd` to its end, applying the operator `(M + shift I)^-1` of `factor` on the
    /// complement of `deflate` whenever it asks; returns the number of solves, or an error if
    /// it did not converge, asked for another operation or failed.
    fn iterate(&mut self, factor: &Factor, deflate: &[Vec<f64>]) -> Result<usize, Error> {
        let n = self.n;
        let mut solves = 0;
        loop {
            // SAFETY: every buffer has the length ARPACK's documentation asks for: resid n,
            // v n * ncv (ldv = n), workd 3n, workl lworkl = ncv (ncv + 8), iparam and ipntr 11.
            unsafe {
                dsaupd_c(
                    &mut self.ido,
                    c"I".as_ptr(),
                    n as a_int,
                    c"LM".as_ptr(),
                    self.nev,
                    TOL,
                    self.resid.as_mut_ptr(),
                    self.ncv as a_int,
                    self.v.as_mut_ptr(),
                    n as a_int,
                    self.iparam.as_mut_ptr(),
                    self.ipntr.as_mut_ptr(),
                    self.workd.as_mut_ptr(),
                    self.workl.as_mut_ptr(),
                    self.lworkl as a_int,
                    &mut self.info,
                );
            }
            match self.ido {
                -1 | 1 => {
                    let (x0, y0) = (self.ipntr[0] as usize - 1, self.ipntr[1] as usize - 1);
                    let mut x = self.workd[x0..x0 + n].to_vec();
                    project(&mut x, deflate);
                    factor.solve(&mut x);
                    project(&mut x, deflate);
                    self.workd[y0..y0 + n].copy_from_slice(&x);
                    solves += 1;
                }
                99 => break,
                other => {
                    return Err(Error::Factorisation(format!(
                        "ARPACK asked for an unsupported operation (ido {other})"
                    )));
                }
            }
        }
        if self.info == 1 {
            return Err(Error::NotConverged {
                iterations: solves,
                pairs: Vec::new(),
                tolerance: TOL,
            });
        }
        if self.info < 0 {
            return Err(Error::Factorisation(format!(
                "ARPACK dsaupd failed with info {}",
                self.info
            )));
        }
        Ok(solves)
    }

    /// After [`Workspace::iterate`], the `count` Ritz vectors by `dseupd` for the shift
    /// `sigma` (`n x count`, one vector after the other), or an error if it failed.
    fn extract(&mut self, count: usize, sigma: f64) -> Result<Vec<f64>, Error> {
        let n = self.n;
        let mut select = vec![0 as a_int; self.ncv];
        let mut d = vec![0.0; count];
        let mut z = vec![0.0; n * count];
        // SAFETY: as in `iterate`, plus select ncv, d nev, z n * nev (ldz = n).
        unsafe {
            dseupd_c(
                1,
                c"A".as_ptr(),
                select.as_mut_ptr(),
                d.as_mut_ptr(),
                z.as_mut_ptr(),
                n as a_int,
                sigma,
                c"I".as_ptr(),
                n as a_int,
                c"LM".as_ptr(),
                self.nev,
                TOL,
                self.resid.as_mut_ptr(),
                self.ncv as a_int,
                self.v.as_mut_ptr(),
                n as a_int,
                self.iparam.as_mut_ptr(),
                self.ipntr.as_mut_ptr(),
                self.workd.as_mut_ptr(),
                self.workl.as_mut_ptr(),
                self.lworkl as a_int,
                &mut self.info,
            );
        }
        if self.info != 0 {
            return Err(Error::Factorisation(format!(
                "ARPACK dseupd failed with info {}",
                self.info
            )));
        }
        Ok(z)
    }
}

/// The `count` vectors of `z` (`n x count`, one after the other) projected off `deflate` and
/// normalised, each with its Rayleigh quotient on `m` and the norm of its residual, by
/// increasing value: `(value, vector, residual)`.
fn ritz_pairs(
    m: &SymMatrix,
    z: &[f64],
    count: usize,
    deflate: &[Vec<f64>],
) -> Vec<(f64, Vec<f64>, f64)> {
    let n = m.n;
    let mut pairs: Vec<(f64, Vec<f64>, f64)> = (0..count)
        .map(|c| {
            let mut vec = z[c * n..(c + 1) * n].to_vec();
            project(&mut vec, deflate);
            let norm = dot(&vec, &vec).sqrt();
            vec.iter_mut().for_each(|x| *x /= norm);
            let mut mv = vec![0.0; n];
            m.mul(&vec, &mut mv);
            let lambda = dot(&vec, &mv);
            mv.iter_mut().zip(&vec).for_each(|(r, x)| *r -= lambda * x);
            (lambda, vec, dot(&mv, &mv).sqrt())
        })
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    pairs
}
