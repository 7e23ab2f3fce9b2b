//! Matrix–vector products into caller storage for the SQP's small dense matrices, in the order
//! of nalgebra's `gemv` (column by column, the first column setting each entry, then
//! `yᵢ ← aᵢⱼ xⱼ + yᵢ`): replacing `&a * &x` or `a.transpose() * &x` by them changes no bit, and
//! forms no transpose and no temporary. Also [`copy_into`], a copy into caller storage.

use nalgebra::allocator::Allocator;
use nalgebra::{DMatrix, DefaultAllocator, Dim, Matrix, OMatrix, Storage};

/// `dst ← src`, reusing `dst`'s storage when the shapes agree (else a fresh copy of `src`).
pub(crate) fn copy_into<R: Dim, C: Dim, S: Storage<f64, R, C>>(dst: &mut OMatrix<f64, R, C>, src: &Matrix<f64, R, C, S>)
where
    DefaultAllocator: Allocator<R, C>,
{
    if dst.shape() == src.shape() {
        dst.copy_from(src);
    } else {
        *dst = src.clone_owned();
    }
}

/// `y ← A x` (`y.len() = A.nrows()`, `x.len() = A.ncols()`); `0` for an empty `x`.
pub(crate) fn mul_into(y: &mut [f64], a: &DMatrix<f64>, x: &[f64]) {
    let n = a.nrows();
    debug_assert!(y.len() == n && x.len() == a.ncols());
    let mut cols = a.as_slice().chunks_exact(n.max(1)).zip(x);
    match cols.next() {
        Some((c, &v)) if n > 0 => {
            for (y, a) in y.iter_mut().zip(c) {
                *y = a * v;
            }
        }
        _ => y.fill(0.0),
    }
    for (c, &v) in cols {
        for (y, a) in y.iter_mut().zip(c) {
            *y += a * v; // (addition commutes exactly: nalgebra's `a v + y`)
        }
    }
}

/// `y ← Aᵀ x` (`y.len() = A.ncols()`, `x.len() = A.nrows()`), as nalgebra's
/// `a.transpose() * &x`: entry `j` is `a₀ⱼ x₀`, then `aᵢⱼ xᵢ + yⱼ` for `i = 1, 2, …`; `0` for an
/// empty `x`.
pub(crate) fn tr_mul_into(y: &mut [f64], a: &DMatrix<f64>, x: &[f64]) {
    let n = a.nrows();
    debug_assert!(y.len() == a.ncols() && x.len() == n);
    if n == 0 {
        y.fill(0.0);
        return;
    }
    for (y, c) in y.iter_mut().zip(a.as_slice().chunks_exact(n)) {
        let mut s = c[0] * x[0];
        for (a, v) in c[1..].iter().zip(&x[1..]) {
            s += a * v;
        }
        *y = s;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DVector;

    /// Bit for bit nalgebra's products, on shapes from empty to 9 × 9 with entries of every
    /// magnitude (so that a different order of the additions would show).
    #[test]
    fn products_are_nalgebras_bit_for_bit() {
        let mut state = 7u64;
        let mut rnd = || {
            state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
            let u = (state >> 11) as f64 / (1u64 << 53) as f64;
            (u - 0.5) * 10f64.powi(((state >> 3) % 17) as i32 - 8)
        };
        for r in 0..10 {
            for c in 0..10 {
                let a = DMatrix::from_fn(r, c, |_, _| rnd());
                let x = DVector::from_fn(c, |_, _| rnd());
                let xt = DVector::from_fn(r, |_, _| rnd());
                let mut y = vec![f64::NAN; r];
                mul_into(&mut y, &a, x.as_slice());
                let want = &a * &x;
                assert!(y.iter().zip(want.iter()).all(|(p, q)| p.to_bits() == q.to_bits()), "{r}×{c}: A x");
                let mut yt = vec![f64::NAN; c];
                tr_mul_into(&mut yt, &a, xt.as_slice());
                let want = a.transpose() * &xt;
                assert!(yt.iter().zip(want.iter()).all(|(p, q)| p.to_bits() == q.to_bits()), "{r}×{c}: Aᵀ x");
            }
        }
    }
}
