//! The rank of a set of vectors at `q` measured in an orthonormal basis of `T_q Q`.
//!
//! `T_q Q` is the kernel of the constraint Jacobian `C = dc/dq` (`k x n`). A pivoted
//! Householder QR of `C^T` gives `Q^T = H_r ... H_1` whose last `n - r` rows are an
//! orthonormal basis of `ker C` (`r` the numerical rank of `C`); applying the same
//! reflections to the fields gives their coordinates in that basis (and, in the first `r`
//! rows, their normal parts, which must vanish for fields tangent to `Q`). So a
//! knife-edge check is a `3 x p` problem in `Q`'s own metric, not `6 x p`.
//!
//! The singular values of the `d x p` coordinate matrix come from a one-sided Jacobi SVD
//! (after a QR reduction when `p > d`), which computes small singular values to high
//! relative accuracy; the rank counts those above `tolerance * s_max`, and the margin is
//! `s_d / s_1` (0 when fewer than `d` fields are given).
//!
//! ```
//! use chaplygin_lie::rank::{RankOptions, RankWorkspace};
//! use approx::assert_relative_eq;
//! // The unit circle in R^2 at (1, 0): T_q Q = span(e2). Fields e1 (normal) and e2.
//! let mut ws = RankWorkspace::default();
//! let r = ws.rank(2, &[1.0, 0.0, 0.0, 2.0], &[2.0, 0.0], &RankOptions::default());
//! assert_eq!((r.tangent_dimension, r.rank), (1, 1));
//! assert_relative_eq!(ws.singular_values()[0], 2.0);
//! assert_relative_eq!(r.margin, 1.0);
//! assert!(r.normal_residual > 0.4); // e1 is not tangent: reported, not hidden.
//! ```

use serde::{Deserialize, Serialize};

/// Tolerances of the rank computation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RankOptions {
    /// A singular value counts towards the rank when it exceeds `tolerance * s_max`.
    pub tolerance: f64,
    /// A constraint gradient counts towards the normal space when its remaining norm
    /// exceeds `constraint_tolerance` times the largest constraint gradient norm.
    pub constraint_tolerance: f64,
}

impl Default for RankOptions {
    fn default() -> Self {
        // 1e-8: far above the ~1e-15 relative rounding of the fields (the brackets are
        // evaluated exactly up to rounding), far below any genuine margin of the
        // dissertation's systems (>= 1e-3 on the built-in surfaces).
        Self {
            tolerance: 1e-8,
            constraint_tolerance: 1e-10,
        }
    }
}

/// The result of one rank computation (singular values in the workspace).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RankSummary {
    /// `dim T_q Q` found from the constraints (`n - rank C`).
    pub tangent_dimension: usize,
    /// The numerical rank of the fields in `T_q Q`.
    pub rank: usize,
    /// `s_min / s_max` over the `tangent_dimension` singular values (0 if rank-deficient
    /// by construction).
    pub margin: f64,
    /// The largest singular value.
    pub s_max: f64,
    /// `|normal parts| / |fields|` (Frobenius): 0 for fields tangent to `Q`.
    pub normal_residual: f64,
}

/// Reusable buffers (no allocation per point once warmed up).
#[derive(Debug, Clone, Default)]
pub struct RankWorkspace {
    householder: Vec<f64>,
    betas: Vec<f64>,
    cols: Vec<f64>,
    fields: Vec<f64>,
    x: Vec<f64>,
    sv: Vec<f64>,
    lanes: LaneRank<1>,
}

impl RankWorkspace {
    /// The singular values of the last computation, descending, `tangent_dimension` of
    /// them (zeros where fewer fields than dimensions were given).
    pub fn singular_values(&self) -> &[f64] {
        &self.sv
    }

    /// The tangent coordinates of the fields from the last call of
    /// [`tangent_coordinates`](Self::tangent_coordinates): field `j` is
    /// `coords[j * d..(j + 1) * d]`.
    pub fn coordinates(&self) -> &[f64] {
        &self.x
    }

    /// Projects `p` fields (`fields[j * n..(j + 1) * n]`) into an orthonormal basis of
    /// the kernel of the `k` constraint gradients (`jacobian[i * n..(i + 1) * n]`).
    /// Returns `(d, normal_residual)`; the coordinates are in [`coordinates`](Self::coordinates).
    pub fn tangent_coordinates(
        &mut self,
        n: usize,
        fields: &[f64],
        jacobian: &[f64],
        options: &RankOptions,
    ) -> (usize, f64) {
        // Fixed-size paths for the built-ins' ambient dimensions: the same algorithm with
        // loops of compile-time length (unrolled, no bounds checks); tiny dynamic loops
        // were dominated by their setup cost.
        let fixed = match n {
            3 => self.tangent_fixed::<3>(fields, jacobian, options),
            6 => self.tangent_fixed::<6>(fields, jacobian, options),
            8 => self.tangent_fixed::<8>(fields, jacobian, options),
            12 => self.tangent_fixed::<12>(fields, jacobian, options),
            18 => self.tangent_fixed::<18>(fields, jacobian, options),
            _ => None,
        };
        if let Some(result) = fixed {
            return result;
        }
        self.tangent_dynamic(n, fields, jacobian, options)
    }

    /// [`tangent_coordinates`](Self::tangent_coordinates) for ambient dimension `N`;
    /// `None` when there are more constraints than `N` (the dynamic path handles it).
    #[allow(
        clippy::indexing_slicing,
        reason = "the arrays are `[_; N]` and every index or range bound is a pivot row \
                  `r <= k <= N` (`k > N` returns early), a single index `r < k`; and \
                  `p * N <= fields.len()` as `p = fields.len() / N`"
    )]
    fn tangent_fixed<const N: usize>(
        &mut self,
        fields: &[f64],
        jacobian: &[f64],
        options: &RankOptions,
    ) -> Option<(usize, f64)> {
        let k = jacobian.len() / N;
        let p = fields.len() / N;
        if k > N {
            return None;
        }
        let mut cols = [[0.0f64; N]; N];
        for (c, src) in cols.iter_mut().zip(jacobian.chunks_exact(N)) {
            c.copy_from_slice(src);
        }
        let mut hh = [[0.0f64; N]; N];
        let mut betas = [0.0f64; N];
        let scale2 = cols[..k].iter().map(|c| dot_n(c, c)).fold(0.0, f64::max);
        let threshold2 = options.constraint_tolerance * options.constraint_tolerance * scale2;
        let mut r = 0;
        while r < k {
            let mut best = r;
            let mut best_norm = -1.0;
            for (j, c) in cols.iter().enumerate().take(k).skip(r) {
                let s: f64 = c[r..].iter().map(|x| x * x).sum();
                if s > best_norm {
                    best_norm = s;
                    best = j;
                }
            }
            if best_norm.is_nan() || best_norm <= threshold2 {
                break;
            }
            cols.swap(r, best);
            let nrm = best_norm.sqrt();
            let alpha = if cols[r][r] > 0.0 { -nrm } else { nrm };
            let mut v = [0.0f64; N];
            v[r..].copy_from_slice(&cols[r][r..]);
            v[r] -= alpha;
            let vv = dot_n(&v, &v);
            let beta = if vv > 0.0 { 2.0 / vv } else { 0.0 };
            for c in cols.iter_mut().take(k).skip(r + 1) {
                reflect_n(&v, beta, c);
            }
            hh[r] = v;
            betas[r] = beta;
            r += 1;
        }
        self.fields.clear();
        self.fields.extend_from_slice(&fields[..p * N]);
        self.x.clear();
        let (mut total, mut normal) = (0.0, 0.0);
        for f in self.fields.chunks_exact_mut(N) {
            let f: &mut [f64; N] = f.try_into().ok()?;
            total += dot_n(f, f);
            for (v, beta) in hh.iter().zip(&betas).take(r) {
                reflect_n(v, *beta, f);
            }
            normal += f[..r].iter().map(|x| x * x).sum::<f64>();
            self.x.extend_from_slice(&f[r..]);
        }
        let residual = if total > 0.0 {
            (normal / total).sqrt()
        } else {
            0.0
        };
        Some((N - r, residual))
    }

    #[allow(
        clippy::indexing_slicing,
        reason = "`k = jacobian.len() / n` and `p = fields.len() / n`, so the column `j` \
                  (`j * n..(j + 1) * n`, `j < k` or `j < p`) lies in `jacobian` (copied to \
                  `cols`) or `fields`; pivot rows `r, s < min(k, n)`; Householder vector \
                  `s` is `s * n..(s + 1) * n` of `householder`, one pushed per pivot"
    )]
    fn tangent_dynamic(
        &mut self,
        n: usize,
        fields: &[f64],
        jacobian: &[f64],
        options: &RankOptions,
    ) -> (usize, f64) {
        let k = jacobian.len() / n.max(1);
        let p = fields.len() / n.max(1);
        // Pivoted Householder QR of C^T: columns are constraint gradients.
        self.cols.clear();
        self.cols.extend_from_slice(&jacobian[..k * n]);
        self.householder.clear();
        self.betas.clear();
        let scale = (0..k)
            .map(|j| norm2(&self.cols[j * n..(j + 1) * n]))
            .fold(0.0, f64::max)
            .sqrt();
        let mut r = 0;
        while r < k.min(n) {
            // Pivot: the remaining column with the largest norm below row r.
            let (best, best_norm) = (r..k)
                .map(|j| (j, norm2(&self.cols[j * n + r..(j + 1) * n])))
                .fold((r, -1.0), |acc, c| if c.1 > acc.1 { c } else { acc });
            if best_norm.is_nan() || best_norm.sqrt() <= options.constraint_tolerance * scale {
                break;
            }
            if best != r {
                for i in 0..n {
                    self.cols.swap(r * n + i, best * n + i);
                }
            }
            // Householder vector v (length n, zeros above r), H = I - beta v v^T.
            let col = &self.cols[r * n..(r + 1) * n];
            let alpha = -col[r].signum() * best_norm.sqrt();
            let alpha = if alpha == 0.0 {
                -best_norm.sqrt()
            } else {
                alpha
            };
            let start = self.householder.len();
            self.householder
                .extend((0..n).map(|i| if i < r { 0.0 } else { col[i] }));
            self.householder[start + r] -= alpha;
            let vv = norm2(&self.householder[start..]);
            let beta = if vv > 0.0 { 2.0 / vv } else { 0.0 };
            self.betas.push(beta);
            for j in r + 1..k {
                let (v, c) = (
                    &self.householder[start..start + n],
                    &mut self.cols[j * n..(j + 1) * n],
                );
                reflect(v, beta, c, r);
            }
            r += 1;
        }
        let d = n - r;
        // Reflect the fields.
        self.fields.clear();
        self.fields.extend_from_slice(&fields[..p * n]);
        let mut total = 0.0;
        let mut normal = 0.0;
        for j in 0..p {
            let f = &mut self.fields[j * n..(j + 1) * n];
            total += norm2(f);
            for s in 0..r {
                reflect(&self.householder[s * n..(s + 1) * n], self.betas[s], f, s);
            }
            normal += norm2(&f[..r]);
        }
        self.x.clear();
        for j in 0..p {
            self.x
                .extend_from_slice(&self.fields[j * n + r..(j + 1) * n]);
        }
        let residual = if total > 0.0 {
            (normal / total).sqrt()
        } else {
            0.0
        };
        (d, residual)
    }

    /// Rank, margin and singular values of `p` fields at a point of `Q` (see
    /// [`tangent_coordinates`](Self::tangent_coordinates) for the layout).
    ///
    /// Runs the lane kernel ([`LaneRank`]) with one lane, so a point gives bitwise the
    /// same summary here as in a batch of [`LANES`](crate::tape::LANES); a point whose
    /// constraint gradients are rank-deficient (or not finite) takes the general path.
    pub fn rank(
        &mut self,
        n: usize,
        fields: &[f64],
        jacobian: &[f64],
        options: &RankOptions,
    ) -> RankSummary {
        if LaneRank::<1>::applies(n, jacobian.len() / n.max(1)) {
            let k = jacobian.len() / n;
            let p = fields.len() / n;
            let lanes = &mut self.lanes;
            lanes.load_point(n, k, p, fields, jacobian);
            let [ok] = lanes.run(options);
            if let (true, Some(&summary)) = (ok, lanes.summaries.first()) {
                lanes.singular_values_into(0, &mut self.sv);
                return summary;
            }
        }
        self.rank_general(n, fields, jacobian, options)
    }

    /// [`rank`](Self::rank) by the general scalar path (pivoted Householder that stops
    /// at the numerical rank of the constraints, then Jacobi).
    pub(crate) fn rank_general(
        &mut self,
        n: usize,
        fields: &[f64],
        jacobian: &[f64],
        options: &RankOptions,
    ) -> RankSummary {
        let (d, normal_residual) = self.tangent_coordinates(n, fields, jacobian, options);
        let p = fields.len() / n.max(1);
        let (rank, margin, s_max) = self.rank_of_coordinates(d, p, options.tolerance);
        RankSummary {
            tangent_dimension: d,
            rank,
            margin,
            s_max,
            normal_residual,
        }
    }

    /// Rank, margin and `s_max` of the `p` coordinate vectors of length `d` in
    /// [`coordinates`](Self::coordinates) (consumed).
    fn rank_of_coordinates(&mut self, d: usize, p: usize, tolerance: f64) -> (usize, f64, f64) {
        self.sv.clear();
        if d == 0 {
            return (0, 1.0, 0.0);
        }
        let (cols, len) = if p <= d {
            // Columns = the p fields (length d).
            (p, d)
        } else {
            // x holds p rows of length d (row j = field j). QR-reduce the d columns of
            // that p x d matrix to R (d x d) by Householder, then Jacobi on R's columns.
            householder_r(&mut self.x, p, d, &mut self.cols, &mut self.householder);
            (d, d)
        };
        jacobi(&mut self.x, cols, len, &mut self.betas);
        // `len = d > 0` here.
        self.sv
            .extend(self.x.chunks_exact(len).take(cols).map(|c| norm2(c).sqrt()));
        self.sv.sort_by(|a, b| b.total_cmp(a));
        self.sv.resize(d, 0.0);
        let s_max = self.sv.first().copied().unwrap_or(0.0);
        if s_max.is_nan() || s_max <= 0.0 {
            return (0, 0.0, s_max);
        }
        let rank = self.sv.iter().filter(|s| **s > tolerance * s_max).count();
        let margin = self.sv.last().copied().unwrap_or(0.0) / s_max;
        (rank, margin, s_max)
    }
}

/// The rank computation for `W` points at once, structure of arrays: every scalar of
/// the algorithm is a `[f64; W]` and every step a loop over the lanes that the compiler
/// vectorises, so the latency chains of one point (square roots and divisions of the
/// reflections and rotations) overlap with those of the other lanes.
///
/// The algorithm is the one of the general path with data-dependent branches turned into
/// per-lane selects: the pivot is chosen per lane and swapped by a select, a Jacobi
/// rotation that a lane does not need is not applied to that lane (its values are kept,
/// not multiplied by an identity rotation), and the sweeps run until no lane rotates.
/// A lane that has converged sees its unchanged columns again and rotates nothing, so
/// every lane gets bitwise the result it would get alone (`W = 1`, which
/// [`RankWorkspace::rank`] uses). It assumes full-rank constraint gradients (every
/// built-in system): a lane where a pivot falls below the constraint tolerance is
/// flagged by [`run`](Self::run) and must be recomputed by the general path.
#[derive(Debug, Clone, Default)]
pub struct LaneRank<const W: usize> {
    n: usize,
    k: usize,
    p: usize,
    /// Constraint gradients (`k x n`), reduced in place.
    cols: Vec<[f64; W]>,
    /// Householder vectors (`k x n`, zero above their row).
    hh: Vec<[f64; W]>,
    betas: Vec<[f64; W]>,
    /// The fields (`p x n`), reflected in place.
    fields: Vec<[f64; W]>,
    /// The QR work array when `p > d`.
    tmp: Vec<[f64; W]>,
    /// Jacobi columns.
    x: Vec<[f64; W]>,
    norms: Vec<[f64; W]>,
    sv: Vec<f64>,
    /// The summaries of the last [`run`](Self::run), one per lane.
    pub summaries: Vec<RankSummary>,
}

/// Descending by `total_cmp` (insertion sort: a handful of values).
#[allow(
    clippy::indexing_slicing,
    reason = "`1 <= j <= i < v.len()` in the inner loop"
)]
fn sort_descending(v: &mut [f64]) {
    for i in 1..v.len() {
        let mut j = i;
        while j > 0 && v[j - 1].total_cmp(&v[j]).is_lt() {
            v.swap(j - 1, j);
            j -= 1;
        }
    }
}

#[inline(always)]
fn lanes_map<const W: usize>(f: impl Fn(usize) -> f64) -> [f64; W] {
    let mut out = [0.0; W];
    for (l, o) in out.iter_mut().enumerate() {
        *o = f(l);
    }
    out
}

/// `sum_i a[i] * b[i]` per lane, in index order.
#[inline(always)]
fn lanes_dot<const W: usize>(a: &[[f64; W]], b: &[[f64; W]]) -> [f64; W] {
    let mut s = [0.0; W];
    for (x, y) in a.iter().zip(b) {
        for ((s, x), y) in s.iter_mut().zip(x).zip(y) {
            *s += x * y;
        }
    }
    s
}

/// `c <- c - (beta v . c) v` per lane.
#[inline(always)]
fn lanes_reflect<const W: usize>(v: &[[f64; W]], beta: &[f64; W], c: &mut [[f64; W]]) {
    let mut s = lanes_dot(v, c);
    for (s, beta) in s.iter_mut().zip(beta) {
        *s *= beta;
    }
    for (ci, vi) in c.iter_mut().zip(v) {
        for ((ci, s), vi) in ci.iter_mut().zip(&s).zip(vi) {
            *ci -= s * vi;
        }
    }
}

impl LaneRank<1> {
    /// [`load`](Self::load) of one point straight from its slices: the first `p * n`
    /// values of `fields` and `k * n` of `jacobian`.
    fn load_point(&mut self, n: usize, k: usize, p: usize, fields: &[f64], jacobian: &[f64]) {
        (self.n, self.k, self.p) = (n, k, p);
        self.fields.clear();
        self.fields.extend(fields.iter().take(p * n).map(|&x| [x]));
        self.cols.clear();
        self.cols.extend(jacobian.iter().take(k * n).map(|&x| [x]));
    }
}

impl<const W: usize> LaneRank<W> {
    /// Whether the kernel handles `n` ambient dimensions with `k` constraints
    /// (`0 < n`, `k <= n`); otherwise use the general path.
    pub fn applies(n: usize, k: usize) -> bool {
        n > 0 && k <= n
    }

    /// Loads `p` fields and `k` constraint gradients in `R^n`: `field(o)` is component
    /// `o % n` of field `o / n` for every lane, `jacobian(o)` likewise for the gradients.
    pub fn load(
        &mut self,
        n: usize,
        k: usize,
        p: usize,
        field: impl Fn(usize) -> [f64; W],
        jacobian: impl Fn(usize) -> [f64; W],
    ) {
        (self.n, self.k, self.p) = (n, k, p);
        self.fields.clear();
        self.fields.extend((0..p * n).map(field));
        self.cols.clear();
        self.cols.extend((0..k * n).map(jacobian));
    }

    /// Computes the summaries of the loaded lanes ([`summaries`](Self::summaries));
    /// returns per lane whether the result is valid (`false`: rank-deficient or
    /// non-finite constraint gradients, use the general path for that lane).
    /// Requires [`applies`](Self::applies)`(n, k)`.
    #[allow(
        clippy::indexing_slicing,
        reason = "lane indices `l < W` index `[_; W]` lane vectors; `cols` (`k * n`, from \
                  `load`) and `hh` (resized to `k * n`) are indexed at `j * n + i` with \
                  `r <= j < k`, `r <= i < n`, `betas` (resized to `k`) at `r < k`, and \
                  `k <= n` (`applies`) makes `f[..k]`, `f[k..]` fit a field of length `n`"
    )]
    pub fn run(&mut self, options: &RankOptions) -> [bool; W] {
        let (n, k, p) = (self.n, self.k, self.p);
        let mut ok = [true; W];
        if !Self::applies(n, k) {
            return [false; W];
        }
        // Pivoted Householder QR of C^T (columns = constraint gradients).
        let mut scale2 = [0.0; W];
        for c in self.cols.chunks_exact(n) {
            let s = lanes_dot(c, c);
            for l in 0..W {
                scale2[l] = f64::max(scale2[l], s[l]);
            }
        }
        let ct2 = options.constraint_tolerance * options.constraint_tolerance;
        let threshold2: [f64; W] = lanes_map(|l| ct2 * scale2[l]);
        self.hh.clear();
        self.hh.resize(k * n, [0.0; W]);
        self.betas.clear();
        self.betas.resize(k, [0.0; W]);
        for r in 0..k {
            let mut best_norm = [-1.0; W];
            let mut best = [r; W];
            for j in r..k {
                let c = &self.cols[j * n + r..(j + 1) * n];
                let s = lanes_dot(c, c);
                for l in 0..W {
                    if s[l] > best_norm[l] {
                        best_norm[l] = s[l];
                        best[l] = j;
                    }
                }
            }
            for l in 0..W {
                ok[l] &= best_norm[l] > threshold2[l];
            }
            for j in r + 1..k {
                for i in r..n {
                    let (a, b) = (self.cols[r * n + i], self.cols[j * n + i]);
                    let (na, nb) = (&mut [0.0; W], &mut [0.0; W]);
                    for l in 0..W {
                        let swap = best[l] == j;
                        na[l] = if swap { b[l] } else { a[l] };
                        nb[l] = if swap { a[l] } else { b[l] };
                    }
                    self.cols[r * n + i] = *na;
                    self.cols[j * n + i] = *nb;
                }
            }
            let head = self.cols[r * n + r];
            let alpha: [f64; W] = lanes_map(|l| {
                let nrm = best_norm[l].sqrt();
                if head[l] > 0.0 { -nrm } else { nrm }
            });
            let v = &mut self.hh[r * n + r..(r + 1) * n];
            v.copy_from_slice(&self.cols[r * n + r..(r + 1) * n]);
            for l in 0..W {
                v[0][l] -= alpha[l];
            }
            let vv = lanes_dot(v, v);
            let beta: [f64; W] = lanes_map(|l| if vv[l] > 0.0 { 2.0 / vv[l] } else { 0.0 });
            self.betas[r] = beta;
            let v = &self.hh[r * n + r..(r + 1) * n];
            for c in self.cols.chunks_exact_mut(n).skip(r + 1) {
                lanes_reflect(v, &beta, &mut c[r..]);
            }
        }
        // The fields in the basis: normal parts (first k rows), tangent coordinates.
        let d = n - k;
        let mut total = [0.0; W];
        let mut normal = [0.0; W];
        for f in self.fields.chunks_exact_mut(n) {
            let s = lanes_dot(f, f);
            for r in 0..k {
                lanes_reflect(
                    &self.hh[r * n + r..(r + 1) * n],
                    &self.betas[r],
                    &mut f[r..],
                );
            }
            let t = lanes_dot(&f[..k], &f[..k]);
            for l in 0..W {
                total[l] += s[l];
                normal[l] += t[l];
            }
        }
        let residual: [f64; W] = lanes_map(|l| {
            if total[l] > 0.0 {
                (normal[l] / total[l]).sqrt()
            } else {
                0.0
            }
        });
        self.summaries.clear();
        if d == 0 {
            self.summaries.extend((0..W).map(|l| RankSummary {
                tangent_dimension: 0,
                rank: 0,
                margin: 1.0,
                s_max: 0.0,
                normal_residual: residual[l],
            }));
            self.sv.clear();
            return ok;
        }
        // Singular values of the d x p coordinates (QR to d x d first when p > d).
        let ncols = if p <= d {
            self.x.clear();
            for f in self.fields.chunks_exact(n) {
                self.x.extend_from_slice(&f[k..]);
            }
            p
        } else {
            self.reduce_to_r(d);
            d
        };
        self.jacobi(ncols, d);
        let tol = options.tolerance;
        // Column norms for all lanes at once, then per lane: sort, count, margin.
        self.norms.clear();
        self.norms.extend(
            self.x
                .chunks_exact(d)
                .map(|c| lanes_dot(c, c).map(f64::sqrt)),
        );
        for l in 0..W {
            self.sv.clear();
            self.sv.extend(self.norms.iter().map(|s| s[l]));
            sort_descending(&mut self.sv);
            self.sv.resize(d, 0.0);
            let s_max = self.sv.first().copied().unwrap_or(0.0);
            let (rank, margin) = if s_max.is_nan() || s_max <= 0.0 {
                (0, 0.0)
            } else {
                let rank = self.sv.iter().filter(|s| **s > tol * s_max).count();
                (rank, self.sv.last().copied().unwrap_or(0.0) / s_max)
            };
            self.summaries.push(RankSummary {
                tangent_dimension: d,
                rank,
                margin,
                s_max,
                normal_residual: residual[l],
            });
        }
        ok
    }

    /// The singular values of lane `lane` of the last [`run`](Self::run), descending,
    /// `tangent_dimension` of them.
    pub fn singular_values_into(&self, lane: usize, out: &mut Vec<f64>) {
        out.clear();
        let d = self.n.saturating_sub(self.k);
        if d == 0 || lane >= W {
            return;
        }
        out.extend(self.norms.iter().filter_map(|s| s.get(lane)));
        sort_descending(out);
        out.resize(d, 0.0);
    }

    /// The `p` tangent coordinate vectors (rows of a `p x d` matrix, `p > d`) replaced
    /// by the `d x d` triangular factor of its QR, column-major in `x`.
    #[allow(
        clippy::indexing_slicing,
        reason = "lane indices `l < W` index `[_; W]` lane vectors; `fields` holds `p` \
                  fields of length `n = k + d` (from `load`), `tmp` the `d` columns of \
                  length `p` pushed here (`s * p + s..(s + 1) * p`, `s < d < p`, as \
                  `p > d`), `norms` is resized to `p` (`norms[s..]`, `s < p`)"
    )]
    fn reduce_to_r(&mut self, d: usize) {
        let (n, k, p) = (self.n, self.k, self.p);
        // Column c (length p) = component c of every field.
        self.tmp.clear();
        for c in 0..d {
            for j in 0..p {
                self.tmp.push(self.fields[j * n + k + c]);
            }
        }
        self.norms.clear();
        self.norms.resize(p, [0.0; W]);
        for s in 0..d {
            let col = &self.tmp[s * p + s..(s + 1) * p];
            let nn = lanes_dot(col, col);
            let head = col[0];
            let v = &mut self.norms[s..];
            v.copy_from_slice(col);
            for l in 0..W {
                let nrm = nn[l].sqrt();
                v[0][l] -= if head[l] > 0.0 { -nrm } else { nrm };
            }
            let vv = lanes_dot(v, v);
            let beta: [f64; W] = lanes_map(|l| if vv[l] > 0.0 { 2.0 / vv[l] } else { 0.0 });
            let v = &self.norms[s..];
            for c in self.tmp.chunks_exact_mut(p).skip(s) {
                lanes_reflect(v, &beta, &mut c[s..]);
            }
        }
        self.x.clear();
        for c in 0..d {
            for i in 0..d {
                self.x.push(if i <= c {
                    self.tmp[c * p + i]
                } else {
                    [0.0; W]
                });
            }
        }
    }

    /// One-sided Jacobi on the `cols` columns of length `len` in `x`, per lane until
    /// the lane's columns are orthogonal to `1e-13` (the general path's criterion).
    #[allow(
        clippy::indexing_slicing,
        reason = "lane indices `l < W` index `[_; W]` lane vectors; `x` holds `cols` \
                  columns of length `len` (built by `run` or `reduce_to_r`) and `norms` one \
                  entry per column, so `i < j < cols` and the ranges of columns `i` and \
                  `j` (split at `j * len`) are in range"
    )]
    fn jacobi(&mut self, cols: usize, len: usize) {
        const EPS: f64 = 1e-13;
        let x = &mut self.x;
        self.norms.clear();
        self.norms
            .extend(x.chunks_exact(len).map(|c| lanes_dot(c, c)));
        for sweep in 0..60 {
            if sweep > 0 {
                for (a, c) in self.norms.iter_mut().zip(x.chunks_exact(len)) {
                    *a = lanes_dot(c, c);
                }
            }
            let mut rotated = false;
            for i in 0..cols {
                for j in i + 1..cols {
                    let (a, b) = (self.norms[i], self.norms[j]);
                    let (lo, hi) = x.split_at_mut(j * len);
                    let ci = &mut lo[i * len..(i + 1) * len];
                    let cj = &mut hi[..len];
                    let g = lanes_dot(ci, cj);
                    let mut rot = [false; W];
                    let mut any = false;
                    for l in 0..W {
                        let gg = g[l] * g[l];
                        rot[l] = !(gg.is_nan() || gg <= EPS * EPS * (a[l] * b[l]) || g[l] == 0.0);
                        any |= rot[l];
                    }
                    // The confirming sweeps (and pairs every lane has converged on)
                    // cost only the dot products.
                    if !any {
                        continue;
                    }
                    rotated = true;
                    let mut cs = [1.0; W];
                    let mut sn = [0.0; W];
                    let mut tg = [0.0; W];
                    for l in 0..W {
                        let zeta = (b[l] - a[l]) / (2.0 * g[l]);
                        let t = if zeta == 0.0 {
                            1.0
                        } else {
                            1f64.copysign(zeta) / (zeta.abs() + (1.0 + zeta * zeta).sqrt())
                        };
                        let c = 1.0 / (1.0 + t * t).sqrt();
                        cs[l] = c;
                        sn[l] = c * t;
                        tg[l] = t * g[l];
                    }
                    for (p, q) in ci.iter_mut().zip(cj.iter_mut()) {
                        for l in 0..W {
                            let (u, w) = (p[l], q[l]);
                            let nu = cs[l] * u - sn[l] * w;
                            let nw = sn[l] * u + cs[l] * w;
                            p[l] = if rot[l] { nu } else { u };
                            q[l] = if rot[l] { nw } else { w };
                        }
                    }
                    for l in 0..W {
                        if rot[l] {
                            self.norms[i][l] = a[l] - tg[l];
                            self.norms[j][l] = b[l] + tg[l];
                        }
                    }
                }
            }
            if !rotated {
                break;
            }
        }
    }
}

#[inline(always)]
fn dot_n<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// `c <- (I - beta v v^T) c` on fixed-size vectors.
#[inline(always)]
fn reflect_n<const N: usize>(v: &[f64; N], beta: f64, c: &mut [f64; N]) {
    let s = beta * dot_n(v, c);
    for (ci, vi) in c.iter_mut().zip(v) {
        *ci -= s * vi;
    }
}

fn norm2(v: &[f64]) -> f64 {
    v.iter().map(|x| x * x).sum()
}

/// `c <- (I - beta v v^T) c`, with `v` zero above row `from`.
fn reflect(v: &[f64], beta: f64, c: &mut [f64], from: usize) {
    let dot: f64 = v.iter().zip(&*c).skip(from).map(|(a, b)| a * b).sum();
    let s = beta * dot;
    for (ci, vi) in c.iter_mut().zip(v).skip(from) {
        *ci -= s * vi;
    }
}

/// `x` holds a `p x d` matrix row-major (row j = field j). Replaces it by the `d x d`
/// triangular factor `R` of its QR, stored column-major (column c at `c * d`).
#[allow(
    clippy::indexing_slicing,
    reason = "`x` holds `p * d` values (`p` tangent coordinate vectors of length `d`), \
              `tmp` the `d` columns of length `p` built here and `v` is resized to `p`, so \
              `j * d + c`, `c * p..(c + 1) * p` (`c < d`) and `s < min(d, p)` are in range"
)]
fn householder_r(x: &mut Vec<f64>, p: usize, d: usize, tmp: &mut Vec<f64>, v: &mut Vec<f64>) {
    // Work column-major: column c (length p) = component c of every field.
    tmp.clear();
    tmp.extend(
        (0..d)
            .flat_map(|c| (0..p).map(move |j| (j, c)))
            .map(|(j, c)| x[j * d + c]),
    );
    v.clear();
    v.resize(p, 0.0);
    for s in 0..d.min(p) {
        let col = &tmp[s * p..(s + 1) * p];
        let nrm = norm2(&col[s..]).sqrt();
        if nrm == 0.0 {
            continue;
        }
        let alpha = if col[s] > 0.0 { -nrm } else { nrm };
        for i in 0..p {
            v[i] = if i < s { 0.0 } else { col[i] };
        }
        v[s] -= alpha;
        let vv = norm2(&v[s..]);
        if vv == 0.0 {
            continue;
        }
        let beta = 2.0 / vv;
        for c in s..d {
            reflect(v, beta, &mut tmp[c * p..(c + 1) * p], s);
        }
    }
    x.clear();
    for c in 0..d {
        x.extend((0..d).map(|i| if i <= c && i < p { tmp[c * p + i] } else { 0.0 }));
    }
}

/// One-sided Jacobi: rotates the `cols` columns (each of length `len`, stored
/// consecutively) until they are mutually orthogonal to rounding; their norms are then
/// the singular values.
fn jacobi(x: &mut [f64], cols: usize, len: usize, norms: &mut Vec<f64>) {
    // Constant lengths let the compiler unroll the short inner loops.
    match len {
        2 => jacobi_impl(x, cols, 2, norms),
        3 => jacobi_impl(x, cols, 3, norms),
        5 => jacobi_impl(x, cols, 5, norms),
        6 => jacobi_impl(x, cols, 6, norms),
        _ => jacobi_impl(x, cols, len, norms),
    }
}

#[inline(always)]
#[allow(
    clippy::indexing_slicing,
    reason = "`x` holds `cols` columns of length `len` (the caller's layout) and `norms` one \
              entry per column, so columns `i < j < cols` are in range"
)]
fn jacobi_impl(x: &mut [f64], cols: usize, len: usize, norms: &mut Vec<f64>) {
    // Columns whose cosine is below 1e-13 count as orthogonal: a residual cosine c
    // perturbs the singular values by at most ~c relative, far below any rank tolerance
    // (>= 1e-12 in practice), while a stricter bound can stall on rounding (rotations
    // cannot push cosines much below ~1e-15 * len). 60 sweeps is far beyond the
    // quadratic convergence (typically 3-6 sweeps).
    const EPS: f64 = 1e-13;
    // Squared column norms, updated by each rotation (a' = a - t g, b' = b + t g, the
    // eigenvalues of the 2x2 Gram block) and recomputed once per sweep against drift.
    norms.clear();
    norms.extend((0..cols).map(|j| norm2(&x[j * len..(j + 1) * len])));
    for sweep in 0..60 {
        if sweep > 0 {
            for (j, a) in norms.iter_mut().enumerate() {
                *a = norm2(&x[j * len..(j + 1) * len]);
            }
        }
        let mut rotated = false;
        for i in 0..cols {
            for j in i + 1..cols {
                let (a, b) = (norms[i], norms[j]);
                let (lo, hi) = x.split_at_mut(j * len);
                let ci = &mut lo[i * len..(i + 1) * len];
                let cj = &mut hi[..len];
                let g: f64 = ci.iter().zip(cj.iter()).map(|(p, q)| p * q).sum();
                let gg = g * g;
                if gg.is_nan() || gg <= EPS * EPS * (a * b) || g == 0.0 {
                    continue;
                }
                rotated = true;
                let zeta = (b - a) / (2.0 * g);
                let t = if zeta == 0.0 {
                    1.0
                } else {
                    zeta.signum() / (zeta.abs() + (1.0 + zeta * zeta).sqrt())
                };
                let c = 1.0 / (1.0 + t * t).sqrt();
                let s = c * t;
                for (p, q) in ci.iter_mut().zip(cj.iter_mut()) {
                    let (u, w) = (*p, *q);
                    *p = c * u - s * w;
                    *q = s * u + c * w;
                }
                norms[i] = a - t * g;
                norms[j] = b + t * g;
            }
        }
        if !rotated {
            break;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    #[test]
    fn singular_values_match_nalgebra() {
        let mut rng = StdRng::seed_from_u64(7);
        let mut ws = RankWorkspace::default();
        for (n, p) in [(3, 3), (5, 2), (5, 9), (8, 8), (12, 20)] {
            let fields: Vec<f64> = (0..n * p).map(|_| rng.random_range(-1.0..1.0)).collect();
            let r = ws.rank(n, &fields, &[], &RankOptions::default());
            assert_eq!(r.tangent_dimension, n);
            let m = DMatrix::from_column_slice(n, p, &fields);
            let mut reference: Vec<f64> = m.singular_values().iter().copied().collect();
            reference.resize(n, 0.0);
            for (a, b) in ws.singular_values().iter().zip(&reference) {
                // Two backward-stable SVDs of a well-conditioned random matrix agree
                // to a small multiple of machine precision times s_max.
                assert!((a - b).abs() < 1e-12 * reference[0], "{a} vs {b}");
            }
        }
    }

    #[test]
    fn fixed_size_path_equals_dynamic_path() {
        let mut rng = StdRng::seed_from_u64(11);
        for (n, k, p) in [(6, 3, 3), (8, 3, 13), (12, 7, 14), (18, 12, 2), (3, 1, 4)] {
            let jac: Vec<f64> = (0..k * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let fields: Vec<f64> = (0..p * n).map(|_| rng.random_range(-1.0..1.0)).collect();
            let opts = RankOptions::default();
            let mut a = RankWorkspace::default();
            let mut b = RankWorkspace::default();
            let fixed = a.rank(n, &fields, &jac, &opts);
            b.tangent_dynamic(n, &fields, &jac, &opts);
            let d = n - k;
            let (rank, margin, s_max) = b.rank_of_coordinates(d, p, opts.tolerance);
            assert_eq!((fixed.tangent_dimension, fixed.rank), (d, rank));
            for (x, y) in a.singular_values().iter().zip(b.singular_values()) {
                // Two orthonormal bases of the same kernel: equal singular values up to
                // rounding of the two reflection sequences.
                assert!((x - y).abs() < 1e-12 * s_max, "{x} vs {y}");
            }
            assert!((fixed.margin - margin).abs() < 1e-10);
            // The lane kernel on 32 different problems at once: every lane equal to the
            // general path to rounding, and bitwise equal to the same problem alone.
            let problems: Vec<(Vec<f64>, Vec<f64>)> = (0..32)
                .map(|_| {
                    let jac: Vec<f64> = (0..k * n).map(|_| rng.random_range(-1.0..1.0)).collect();
                    let f: Vec<f64> = (0..p * n).map(|_| rng.random_range(-1.0..1.0)).collect();
                    (jac, f)
                })
                .collect();
            let mut lanes = LaneRank::<32>::default();
            lanes.load(
                n,
                k,
                p,
                |o| std::array::from_fn(|l| problems[l].1[o]),
                |o| std::array::from_fn(|l| problems[l].0[o]),
            );
            let ok = lanes.run(&opts);
            let mut sv = Vec::new();
            for (l, (jac, f)) in problems.iter().enumerate() {
                assert!(ok[l]);
                let alone = a.rank(n, f, jac, &opts);
                assert_eq!(lanes.summaries[l], alone);
                lanes.singular_values_into(l, &mut sv);
                assert_eq!(sv.as_slice(), a.singular_values());
                let general = b.rank_general(n, f, jac, &opts);
                assert_eq!(
                    (alone.tangent_dimension, alone.rank),
                    (general.tangent_dimension, general.rank)
                );
                for (x, y) in sv.iter().zip(b.singular_values()) {
                    assert!((x - y).abs() < 1e-12 * general.s_max, "{x} vs {y}");
                }
                assert!((alone.margin - general.margin).abs() < 1e-10);
                assert!((alone.normal_residual - general.normal_residual).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn lane_kernel_flags_rank_deficient_constraints() {
        // The sphere's constraint written twice: the kernel declines, `rank` falls back
        // to the general path (tested above for its result).
        let jac = [0.0, 0.0, 2.0, 0.0, 0.0, 4.0];
        let fields = [1.0, 0.0, 0.0, 1.0, 1.0, 0.0];
        let mut lanes = LaneRank::<1>::default();
        lanes.load(3, 2, 2, |o| [fields[o]], |o| [jac[o]]);
        assert_eq!(lanes.run(&RankOptions::default()), [false]);
        // Tiny margins survive (no Gram matrix): diag(1, 1e-12, 1) in the plane x3 = 0
        // of R^4 minus one constraint.
        let jac = [0.0, 0.0, 0.0, 3.0];
        let fields = [1.0, 0.0, 0.0, 0.0, 0.0, 1e-12, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        let mut ws = RankWorkspace::default();
        let r = ws.rank(4, &fields, &jac, &RankOptions::default());
        assert_eq!((r.tangent_dimension, r.rank), (3, 2));
        assert!((r.margin - 1e-12).abs() < 1e-26, "{}", r.margin);
    }

    #[test]
    fn tangent_basis_of_a_sphere_and_rank_deficient_constraints() {
        // S^2 at (0, 0, 1) with the constraint written twice: still a 2-dim tangent space.
        let jac = [0.0, 0.0, 2.0, 0.0, 0.0, 4.0];
        let fields = [1.0, 0.0, 0.0, 1.0, 1.0, 0.0];
        let mut ws = RankWorkspace::default();
        let r = ws.rank(3, &fields, &jac, &RankOptions::default());
        assert_eq!((r.tangent_dimension, r.rank), (2, 2));
        // Exact orthonormal projection: normal part exactly 0.
        assert!(r.normal_residual < 1e-15);
        let s = ws.singular_values();
        // e1 and e1 + e2: singular values sqrt((3 +- sqrt 5) / 2), rounding only.
        assert!((s[0] - ((3.0 + 5f64.sqrt()) / 2.0).sqrt()).abs() < 1e-14);
        assert!((s[1] - ((3.0 - 5f64.sqrt()) / 2.0).sqrt()).abs() < 1e-14);
    }
}
