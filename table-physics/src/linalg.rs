//! Dense linear algebra the discretisations share: balancing and the matrix
//! exponential.

use nalgebra::{Const, DimMin, SMatrix};

/// Balances `m` by a diagonal similarity of powers of two (Parlett-Reinsch, as
/// LAPACK's gebal without permutations): returns (D⁻¹ M D, diag D). Exact in
/// floating point; needed because A's entries span 1e-5 .. 1e13.
pub(crate) fn balance<const K: usize>(m: &SMatrix<f64, K, K>) -> (SMatrix<f64, K, K>, SMatrix<f64, K, 1>) {
    let mut a = *m;
    let mut d = SMatrix::<f64, K, 1>::repeat(1.0);
    loop {
        let mut done = true;
        for i in 0..K {
            let mut c = 0.0;
            let mut r = 0.0;
            for j in 0..K {
                if j != i {
                    c += a[(j, i)].abs();
                    r += a[(i, j)].abs();
                }
            }
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let s = c + r;
            let mut f = 1.0;
            while c < r / 2.0 {
                f *= 2.0;
                c *= 4.0;
            }
            while c > r * 2.0 {
                f /= 2.0;
                c /= 4.0;
            }
            if (c + r) / f < 0.95 * s {
                done = false;
                d[i] *= f;
                for j in 0..K {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if done {
            return (a, d);
        }
    }
}

/// e^M via balancing and nalgebra's scaling-and-squaring Padé exponential.
pub(crate) fn expm<const K: usize>(m: &SMatrix<f64, K, K>) -> SMatrix<f64, K, K>
where
    Const<K>: DimMin<Const<K>, Output = Const<K>>,
{
    let (b, d) = balance(m);
    let mut e = b.exp();
    // e^M = D e^B D⁻¹.
    for i in 0..K {
        for j in 0..K {
            e[(i, j)] *= d[i] / d[j];
        }
    }
    e
}
