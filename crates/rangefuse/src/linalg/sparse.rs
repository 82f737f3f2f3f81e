//! Sparse symmetric positive definite systems of small dense blocks, solved by a sparse
//! Cholesky factorisation: the only `faer` user (swap the crate here and nowhere else).
//!
//! Why a sparse solver: the global registration ([`crate::register::solve_poses`]) has
//! 6 unknowns per range map and couples two range maps only when they overlap, so its
//! normal equations are a few 6x6 blocks per block row. A dense factorisation costs
//! `(6n)^3 / 3` operations whatever the overlaps (7e10 for 1,000 range maps, minutes for
//! the eigen-decomposition it replaced); the sparse one, after a fill-reducing ordering
//! (approximate minimum degree, Amestoy, Davis and Duff 1996), costs what the graph's
//! fill needs: milliseconds for a grid or a chain of 1,000 range maps.
//!
//! Why faer: a maintained pure-Rust sparse Cholesky (supernodal, with its AMD ordering)
//! that builds from crates.io without a C toolchain or BLAS; nalgebra's own sparse
//! module (`nalgebra-sparse`) has a Cholesky without a fill-reducing ordering. It is
//! built without rayon, so the factorisation is sequential and its result the same for
//! any thread count.
//!
//! The pattern is set once ([`BlockSystem::new`]: which blocks are non-zero) and its
//! symbolic factorisation (ordering, elimination tree, supernodes) is kept: each
//! Gauss-Newton iteration only refills the values and factorises them again.

use faer::linalg::solvers::Solve;
use faer::sparse::linalg::solvers::{Llt, SymbolicLlt};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMat};
use faer::{MatMut, Side};

/// A symmetric matrix of `n` by `n` blocks of `B` by `B` (`B n` unknowns), non-zero on
/// the block diagonal and on the listed off-diagonal blocks, with its right-hand side;
/// filled by [`BlockSystem::add`] and solved by [`BlockSystem::solve`]. Only the lower
/// triangle is stored.
#[derive(Debug)]
pub struct BlockSystem<const B: usize> {
    n: usize,
    /// The stored lower triangle's pattern (compressed columns, rows sorted).
    pattern: SymbolicSparseColMat<usize>,
    /// Its values, in the pattern's order.
    values: Vec<f64>,
    /// For block column `j`: its off-diagonal block rows, increasing.
    below: Vec<Vec<usize>>,
    /// The symbolic factorisation of the pattern, made at the first solve.
    symbolic: Option<SymbolicLlt<usize>>,
}

impl<const B: usize> BlockSystem<B> {
    /// The pattern of `n` diagonal blocks and the off-diagonal blocks `(i, j)` (and so
    /// `(j, i)`) of `links`; pairs with `i == j` or repeated are ignored.
    pub fn new(n: usize, links: &[(usize, usize)]) -> Self {
        let mut below = vec![Vec::new(); n];
        for &(i, j) in links {
            if i != j {
                below[i.min(j)].push(i.max(j));
            }
        }
        for rows in &mut below {
            rows.sort_unstable();
            rows.dedup();
        }
        let mut col_ptr = Vec::with_capacity(B * n + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for (j, rows) in below.iter().enumerate() {
            for c in 0..B {
                row_idx.extend(B * j + c..B * j + B);
                for &i in rows {
                    row_idx.extend(B * i..B * i + B);
                }
                col_ptr.push(row_idx.len());
            }
        }
        let values = vec![0.0; row_idx.len()];
        let pattern = SymbolicSparseColMat::new_checked(B * n, B * n, col_ptr, None, row_idx);
        Self {
            n,
            pattern,
            values,
            below,
            symbolic: None,
        }
    }

    /// The number of block rows.
    pub fn blocks(&self) -> usize {
        self.n
    }

    /// Sets every value to zero (the pattern stays).
    pub fn clear(&mut self) {
        self.values.fill(0.0);
    }

    /// Adds `m` (row-major, `B` by `B`) to block `(i, j)`, and so its transpose to
    /// `(j, i)`: for `i == j` only its lower triangle is read, which must be the
    /// transpose of its upper one. `false` when `(i, j)` is not in the pattern.
    pub fn add(&mut self, i: usize, j: usize, m: &[[f64; B]; B]) -> bool {
        let col_ptr = self.pattern.col_ptr();
        if i == j {
            for c in 0..B {
                let start = col_ptr[B * j + c];
                for r in c..B {
                    self.values[start + r - c] += m[r][c];
                }
            }
            return true;
        }
        // Stored as the lower block (row block > column block).
        let (row, col, transposed) = if i > j { (i, j, false) } else { (j, i, true) };
        let Ok(pos) = self.below[col].binary_search(&row) else {
            return false;
        };
        for c in 0..B {
            let start = col_ptr[B * col + c] + (B - c) + pos * B;
            for r in 0..B {
                self.values[start + r] += if transposed { m[c][r] } else { m[r][c] };
            }
        }
        true
    }

    /// The solution `x` of `A x = rhs` (`rhs`: `B n` values), by sparse Cholesky; `None`
    /// when `A` is not numerically positive definite or a value is not finite.
    pub fn solve(&mut self, rhs: &[f64]) -> Option<Vec<f64>> {
        let dim = B * self.n;
        if rhs.len() != dim || self.values.iter().chain(rhs).any(|v| !v.is_finite()) {
            return None;
        }
        if dim == 0 {
            return Some(Vec::new());
        }
        if self.symbolic.is_none() {
            self.symbolic = Some(SymbolicLlt::try_new(self.pattern.as_ref(), Side::Lower).ok()?);
        }
        let symbolic = self.symbolic.clone()?;
        let a = SparseColMatRef::new(self.pattern.as_ref(), &self.values);
        let llt = Llt::try_new_with_symbolic(symbolic, a, Side::Lower).ok()?;
        let mut x = rhs.to_vec();
        llt.solve_in_place(MatMut::from_column_major_slice_mut(&mut x, dim, 1));
        x.iter().all(|v| v.is_finite()).then_some(x)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The dense matrix of the same values, for the reference solve.
    fn dense<const B: usize>(s: &BlockSystem<B>) -> Vec<f64> {
        let dim = B * s.n;
        let mut a = vec![0.0; dim * dim];
        let col_ptr = s.pattern.col_ptr();
        let rows = s.pattern.row_idx();
        for c in 0..dim {
            for k in col_ptr[c]..col_ptr[c + 1] {
                a[rows[k] * dim + c] = s.values[k];
                a[c * dim + rows[k]] = s.values[k];
            }
        }
        a
    }

    #[test]
    fn block_solve_matches_the_dense_solve_and_refuses_singular_systems() {
        // A ring of 5 blocks of 2, plus a chord, with a seeded pseudo-random fill.
        let links = [(0, 1), (1, 2), (2, 3), (3, 4), (4, 0), (3, 1), (1, 3)];
        let mut s = BlockSystem::<2>::new(5, &links);
        let mut seed = 12345u64;
        let mut rnd = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for &(i, j) in &links[..6] {
            let m = [[rnd(), rnd()], [rnd(), rnd()]].map(|row| row.map(|v| 0.3 * v));
            assert!(s.add(i, j, &m));
        }
        assert!(!s.add(0, 2, &[[1.0; 2]; 2]));
        for k in 0..5 {
            s.add(k, k, &[[4.0, 0.5], [0.5, 3.0]]);
        }
        let a = dense(&s);
        let rhs: Vec<f64> = (0..10).map(|k| k as f64 - 4.5).collect();
        let x = s.solve(&rhs).unwrap();
        for r in 0..10 {
            let ax: f64 = (0..10).map(|c| a[r * 10 + c] * x[c]).sum();
            assert!(
                (ax - rhs[r]).abs() < 1e-12,
                "row {r}: {ax} against {}",
                rhs[r]
            );
        }
        // The same system again (the kept symbolic factorisation), and a singular one.
        assert_eq!(s.solve(&rhs).unwrap(), x);
        s.clear();
        assert!(s.solve(&rhs).is_none());
        assert!(s.solve(&rhs[..3]).is_none());
    }
}
