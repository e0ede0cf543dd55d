//! A small sparse symmetric positive-definite solver for the implicit scheme: preconditioned
//! conjugate gradients with a modified incomplete Cholesky MIC(0) preconditioner in a
//! leaf-first order.
//!
//! The unknowns are ordered by reversed breadth-first search over the matrix graph (deepest
//! first). On a tree-shaped network (a fracture, a star of fractures, a branching network)
//! eliminating in that order creates no fill, so the incomplete factor *is* the exact Cholesky
//! factor and PCG converges in one iteration: a sparse direct solve in O(n). Loops create fill
//! outside the pattern; MIC(0) adds it to the diagonals of its rows (keeping row sums), which
//! took 10–30 % fewer iterations than plain IC(0) on the benchmark lattices. If a pivot is not
//! positive (not expected for the M-matrices of the flow) the preconditioner falls back to
//! Jacobi.
//!
//! Everything is sequential with a fixed summation order, so results are bit-reproducible.

/// Drop (false: IC(0)) or row-sum-compensate (true: MIC(0)) the fill outside the pattern.
const MODIFIED: bool = true;

/// Matrix, factor and work arrays for a fixed sparsity pattern.
#[derive(Debug, Clone, Default)]
pub struct SparseSpd {
    n: usize,
    /// Old (caller) index of each new index.
    perm: Vec<u32>,
    /// New index of each old index.
    iperm: Vec<u32>,
    /// Strict lower triangle in the new numbering, CSR with ascending columns.
    row_off: Vec<u32>,
    col: Vec<u32>,
    diag: Vec<f64>,
    off: Vec<f64>,
    l_diag: Vec<f64>,
    l_off: Vec<f64>,
    jacobi: bool,
    /// Column view of the strict lower triangle: rows (ascending) and entry indices.
    col_off: Vec<u32>,
    col_row: Vec<u32>,
    col_entry: Vec<u32>,
    work_diag: Vec<f64>,
    work_off: Vec<f64>,
    r: Vec<f64>,
    z: Vec<f64>,
    p: Vec<f64>,
    q: Vec<f64>,
    x: Vec<f64>,
    w: Vec<f64>,
}

impl SparseSpd {
    /// A pattern over `n` unknowns with an off-diagonal entry for each pair (parallel pairs share
    /// one entry). Returns the solver and, for each pair, the index of its entry for
    /// [`SparseSpd::add_off`].
    pub fn new(n: usize, pairs: &[[u32; 2]]) -> (SparseSpd, Vec<u32>) {
        // Adjacency (CSR) for the ordering.
        let mut deg = vec![0u32; n + 1];
        for &[a, b] in pairs {
            deg[a as usize + 1] += 1;
            deg[b as usize + 1] += 1;
        }
        for i in 0..n {
            deg[i + 1] += deg[i];
        }
        let mut fill = deg.clone();
        let mut adj = vec![0u32; deg[n] as usize];
        for &[a, b] in pairs {
            adj[fill[a as usize] as usize] = b;
            fill[a as usize] += 1;
            adj[fill[b as usize] as usize] = a;
            fill[b as usize] += 1;
        }
        // Breadth-first order, component by component from the lowest index; then reversed.
        let mut seen = vec![false; n];
        let mut bfs: Vec<u32> = Vec::with_capacity(n);
        for root in 0..n {
            if seen[root] {
                continue;
            }
            seen[root] = true;
            let start = bfs.len();
            bfs.push(root as u32);
            let mut head = start;
            while head < bfs.len() {
                let v = bfs[head] as usize;
                head += 1;
                for &w in &adj[deg[v] as usize..deg[v + 1] as usize] {
                    if !seen[w as usize] {
                        seen[w as usize] = true;
                        bfs.push(w);
                    }
                }
            }
        }
        bfs.reverse();
        let perm = bfs;
        let mut iperm = vec![0u32; n];
        for (new, &old) in perm.iter().enumerate() {
            iperm[old as usize] = new as u32;
        }
        // Lower-triangle entries (row > col in the new numbering), deduplicated.
        let mut entries: Vec<(u32, u32, usize)> = pairs
            .iter()
            .enumerate()
            .map(|(k, &[a, b])| {
                let (i, j) = (iperm[a as usize], iperm[b as usize]);
                (i.max(j), i.min(j), k)
            })
            .collect();
        entries.sort_unstable();
        let mut row_off = vec![0u32; n + 1];
        let mut col = vec![];
        let mut entry_of_pair = vec![0u32; pairs.len()];
        let mut last: Option<(u32, u32)> = None;
        for &(i, j, k) in &entries {
            if last != Some((i, j)) {
                col.push(j);
                row_off[i as usize + 1] += 1;
                last = Some((i, j));
            }
            entry_of_pair[k] = (col.len() - 1) as u32;
        }
        for i in 0..n {
            row_off[i + 1] += row_off[i];
        }
        let nnz = col.len();
        // Column view (rows come out ascending because rows are visited in order).
        let mut col_off = vec![0u32; n + 1];
        for &j in &col {
            col_off[j as usize + 1] += 1;
        }
        for j in 0..n {
            col_off[j + 1] += col_off[j];
        }
        let mut cfill = col_off.clone();
        let (mut col_row, mut col_entry) = (vec![0u32; nnz], vec![0u32; nnz]);
        for i in 0..n {
            for k in row_off[i] as usize..row_off[i + 1] as usize {
                let j = col[k] as usize;
                col_row[cfill[j] as usize] = i as u32;
                col_entry[cfill[j] as usize] = k as u32;
                cfill[j] += 1;
            }
        }
        let s = SparseSpd {
            n,
            perm,
            iperm,
            row_off,
            col,
            diag: vec![0.0; n],
            off: vec![0.0; nnz],
            l_diag: vec![0.0; n],
            l_off: vec![0.0; nnz],
            jacobi: false,
            col_off,
            col_row,
            col_entry,
            work_diag: vec![0.0; n],
            work_off: vec![0.0; nnz],
            r: vec![0.0; n],
            z: vec![0.0; n],
            p: vec![0.0; n],
            q: vec![0.0; n],
            x: vec![0.0; n],
            w: vec![0.0; n],
        };
        (s, entry_of_pair)
    }

    pub fn n(&self) -> usize {
        self.n
    }

    /// Sets every matrix value to zero (the pattern stays).
    pub fn clear(&mut self) {
        self.diag.fill(0.0);
        self.off.fill(0.0);
    }

    /// Adds `v` to the diagonal of unknown `i` (caller numbering).
    #[inline]
    pub fn add_diag(&mut self, i: u32, v: f64) {
        self.diag[self.iperm[i as usize] as usize] += v;
    }

    /// Adds `v` to the symmetric off-diagonal entry `entry` (from [`SparseSpd::new`]).
    #[inline]
    pub fn add_off(&mut self, entry: u32, v: f64) {
        self.off[entry as usize] += v;
    }

    /// Computes the incomplete Cholesky factor on the matrix pattern (right-looking, column by
    /// column). Fill that falls outside the pattern is dropped (IC(0)) or, with `MODIFIED`,
    /// added to the diagonals of its two rows so that row sums are kept (MIC(0)). Falls back to
    /// Jacobi on a non-positive pivot.
    pub fn factor(&mut self) {
        self.jacobi = false;
        self.work_diag.clone_from(&self.diag);
        self.work_off.clone_from(&self.off);
        for j in 0..self.n {
            let d = self.work_diag[j];
            if !(d > 0.0 && d.is_finite()) {
                self.jacobi = true;
                return;
            }
            let sd = d.sqrt();
            self.l_diag[j] = sd;
            let (c0, c1) = (self.col_off[j] as usize, self.col_off[j + 1] as usize);
            for p in c0..c1 {
                let k = self.col_entry[p] as usize;
                let l = self.work_off[k] / sd;
                self.l_off[k] = l;
                self.work_diag[self.col_row[p] as usize] -= l * l;
            }
            for q in c0..c1 {
                let (iq, kq) = (self.col_row[q] as usize, self.col_entry[q] as usize);
                for p in c0..q {
                    let (ip, kp) = (self.col_row[p], self.col_entry[p] as usize);
                    let u = self.l_off[kq] * self.l_off[kp];
                    let row = &self.col[self.row_off[iq] as usize..self.row_off[iq + 1] as usize];
                    match row.binary_search(&ip) {
                        Ok(pos) => self.work_off[self.row_off[iq] as usize + pos] -= u,
                        Err(_) if MODIFIED => {
                            self.work_diag[iq] -= u;
                            self.work_diag[ip as usize] -= u;
                        }
                        Err(_) => {}
                    }
                }
            }
        }
    }

    /// y = A x (new numbering).
    fn matvec(&self, x: &[f64], y: &mut [f64]) {
        for i in 0..self.n {
            y[i] = self.diag[i] * x[i];
        }
        for i in 0..self.n {
            for k in self.row_off[i] as usize..self.row_off[i + 1] as usize {
                let j = self.col[k] as usize;
                y[i] += self.off[k] * x[j];
                y[j] += self.off[k] * x[i];
            }
        }
    }

    /// z = M⁻¹ r (a free function over the fields, so that it can borrow them apart from r, z).
    #[allow(clippy::too_many_arguments)]
    /// z = M⁻¹ r with the current preconditioner.
    fn precondition_residual(&mut self) {
        Self::precondition(
            &self.l_diag,
            &self.l_off,
            &self.diag,
            &self.row_off,
            &self.col,
            self.jacobi,
            &self.r,
            &mut self.z,
        );
    }

    fn precondition(
        l_diag: &[f64],
        l_off: &[f64],
        diag: &[f64],
        row_off: &[u32],
        col: &[u32],
        jacobi: bool,
        r: &[f64],
        z: &mut [f64],
    ) {
        let n = r.len();
        if jacobi {
            for i in 0..n {
                z[i] = r[i] / diag[i];
            }
            return;
        }
        for i in 0..n {
            let mut s = r[i];
            for k in row_off[i] as usize..row_off[i + 1] as usize {
                s -= l_off[k] * z[col[k] as usize];
            }
            z[i] = s / l_diag[i];
        }
        for i in (0..n).rev() {
            z[i] /= l_diag[i];
            let zi = z[i];
            for k in row_off[i] as usize..row_off[i + 1] as usize {
                z[col[k] as usize] -= l_off[k] * zi;
            }
        }
    }

    /// Solves A x = b (caller numbering) by PCG from the initial guess in `x`. It stops when
    /// every weighted residual is small, max_i w_i |r_i| ≤ `target` (with w_i converting a
    /// residual into the unit the caller cares about), or when the residual reaches the
    /// round-off floor ‖r‖ ≤ 1e-15 ‖b‖. Returns the iteration count, or an error message.
    pub fn solve(
        &mut self,
        b: &[f64],
        x: &mut [f64],
        weights: &[f64],
        target: f64,
        max_iter: usize,
    ) -> Result<usize, String> {
        let n = self.n;
        if n == 0 {
            return Ok(0);
        }
        self.w.resize(n, 0.0);
        for i in 0..n {
            let old = self.perm[i] as usize;
            self.x[i] = x[old];
            self.w[i] = weights[old];
            self.q[i] = 0.0;
        }
        let mut ax = std::mem::take(&mut self.q);
        self.matvec(&self.x, &mut ax);
        self.q = ax;
        let mut bnorm = 0.0;
        for i in 0..n {
            let bi = b[self.perm[i] as usize];
            self.r[i] = bi - self.q[i];
            bnorm += bi * bi;
        }
        let floor = 1e-15 * bnorm.sqrt();
        let done = |r: &[f64], w: &[f64]| {
            let weighted = r
                .iter()
                .zip(w)
                .map(|(r, w)| (r * w).abs())
                .fold(0.0, f64::max);
            let norm = r.iter().map(|v| v * v).sum::<f64>().sqrt();
            (weighted <= target || norm <= floor, weighted)
        };
        let mut iters = 0;
        let (mut converged, mut weighted) = done(&self.r, &self.w);
        if !converged {
            self.precondition_residual();
            self.p.copy_from_slice(&self.z);
            let mut rz: f64 = self.r.iter().zip(&self.z).map(|(a, b)| a * b).sum();
            while !converged {
                if iters >= max_iter {
                    return Err(format!(
                        "the implicit pressure solve did not converge in {max_iter} iterations (weighted residual {weighted:.3e}, target {target:.3e})"
                    ));
                }
                iters += 1;
                let mut q = std::mem::take(&mut self.q);
                self.matvec(&self.p, &mut q);
                self.q = q;
                let pq: f64 = self.p.iter().zip(&self.q).map(|(a, b)| a * b).sum();
                if !(pq > 0.0 && pq.is_finite()) {
                    return Err(format!(
                        "the implicit pressure matrix is not positive definite (pᵀAp = {pq:e})"
                    ));
                }
                let alpha = rz / pq;
                for i in 0..n {
                    self.x[i] += alpha * self.p[i];
                    self.r[i] -= alpha * self.q[i];
                }
                (converged, weighted) = done(&self.r, &self.w);
                if converged {
                    break;
                }
                self.precondition_residual();
                let rz_new: f64 = self.r.iter().zip(&self.z).map(|(a, b)| a * b).sum();
                let beta = rz_new / rz;
                rz = rz_new;
                for i in 0..n {
                    self.p[i] = self.z[i] + beta * self.p[i];
                }
            }
        }
        for i in 0..n {
            x[self.perm[i] as usize] = self.x[i];
        }
        Ok(iters)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A path with a mass term: the factor is exact, so PCG needs one iteration; and a loop
    /// (a cycle of 6) that the incomplete factor only approximates still solves to the tolerance.
    #[test]
    fn path_is_direct_and_loop_converges() {
        for (n, cyclic) in [(50usize, false), (6, true)] {
            let mut pairs: Vec<[u32; 2]> = (0..n as u32 - 1).map(|i| [i, i + 1]).collect();
            if cyclic {
                pairs.push([n as u32 - 1, 0]);
            }
            let (mut s, entry) = SparseSpd::new(n, &pairs);
            for i in 0..n as u32 {
                s.add_diag(i, 0.1);
            }
            for (k, &[a, b]) in pairs.iter().enumerate() {
                s.add_diag(a, 1.0);
                s.add_diag(b, 1.0);
                s.add_off(entry[k], -1.0);
            }
            s.factor();
            let x_true: Vec<f64> = (0..n).map(|i| (i as f64 * 0.37).sin()).collect();
            // b = A x_true, assembled independently.
            let mut b: Vec<f64> = x_true.iter().map(|x| 0.1 * x).collect();
            for &[a, c] in &pairs {
                let (a, c) = (a as usize, c as usize);
                b[a] += x_true[a] - x_true[c];
                b[c] += x_true[c] - x_true[a];
            }
            let mut x = vec![0.0; n];
            let it = s.solve(&b, &mut x, &vec![1.0; n], 1e-13, 100).unwrap();
            if !cyclic {
                assert_eq!(
                    it, 1,
                    "a path must be solved exactly by the incomplete factor"
                );
            }
            for i in 0..n {
                assert!(
                    (x[i] - x_true[i]).abs() < 1e-10,
                    "x[{i}] = {} vs {}",
                    x[i],
                    x_true[i]
                );
            }
        }
    }
}
