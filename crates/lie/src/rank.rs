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
//! There is one implementation of each kernel, [`LaneRank`], written for `W` points at
//! once; a single point ([`RankWorkspace`]) runs it with one lane.
//!
//! * **Pivoted Householder QR** (Golub & Van Loan, *Matrix Computations*, 4th ed.,
//!   §5.1.2-5.1.3 for the reflection, §5.4.2 Algorithm 5.4.1 for the column pivoting):
//!   at step `r` the remaining column with the largest norm below row `r` is swapped in
//!   (the first one on ties); the factorisation stops at the numerical rank, when that
//!   norm is at most `constraint_tolerance` times the largest gradient norm (or NaN).
//!   *Sign rule*, the same for every reflection here (the constraints' QR and the
//!   reduction to `d x d`): the column `x` is mapped to `alpha e_1` with
//!   `alpha = -|x|` when the head entry `x_0 > 0` and `alpha = +|x|` otherwise (both
//!   zeros and NaN included), so `v_0 = x_0 - alpha` adds two numbers of the same sign
//!   and never cancels. The basis of `T_q Q`, and so the tangent coordinates, depend
//!   only on the data, not on the dimension or on the width of the kernel.
//! * **One-sided Jacobi SVD** (Hestenes 1958; Demmel & Veselić, "Jacobi's method is
//!   more accurate than QR", SIAM J. Matrix Anal. Appl. 13 (1992) §4; GVL §8.6.3): the
//!   columns are rotated pairwise, cyclically by rows, with the rotation of the 2x2
//!   symmetric Schur decomposition of their Gram block (GVL Algorithm 8.5.1, the
//!   smaller root `t`), until every pair has cosine at most `1e-13`; the column norms
//!   are then the singular values. A pair below that cosine is not rotated, and a sweep
//!   without a rotation ends the iteration. After [`RankOptions::max_sweeps`] sweeps with
//!   rotations left, the point is [`RankError::NotConverged`] with the largest remaining
//!   cosine: never a silent stop.
//!
//! ```
//! use chaplygin_lie::rank::{RankOptions, RankWorkspace};
//! use approx::assert_relative_eq;
//! // The unit circle in R^2 at (1, 0): T_q Q = span(e2). Fields e1 (normal) and e2.
//! let mut ws = RankWorkspace::default();
//! let r = ws.rank(2, &[1.0, 0.0, 0.0, 2.0], &[2.0, 0.0], &RankOptions::default()).unwrap();
//! assert_eq!((r.tangent_dimension, r.rank), (1, 1));
//! assert_relative_eq!(ws.singular_values()[0], 2.0);
//! assert_relative_eq!(r.margin, 1.0);
//! assert!(r.normal_residual > 0.4); // e1 is not tangent: reported, not hidden.
//! ```

use serde::{Deserialize, Serialize};
use std::cmp::Ordering;
use thiserror::Error;

/// Tolerances and limits of the rank computation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RankOptions {
    /// A singular value counts towards the rank when it exceeds `tolerance * s_max`.
    pub tolerance: f64,
    /// A constraint gradient counts towards the normal space when its remaining norm
    /// exceeds `constraint_tolerance` times the largest constraint gradient norm.
    pub constraint_tolerance: f64,
    /// Jacobi sweeps before a point is [`RankError::NotConverged`] (default 60).
    #[serde(default = "default_max_sweeps")]
    pub max_sweeps: usize,
    /// A field whose tangent part has a norm at most this is zero (up to rounding) and
    /// stays zero when the fields are scaled to unit norm (default `1e-13`).
    #[serde(default = "default_zero_floor")]
    pub zero_floor: f64,
    /// A rank-deficient point whose equilibrated margin exceeds
    /// `tolerance / ambiguity_band` is [`RankVerdict::Ambiguous`], below it
    /// [`RankVerdict::Deficient`] (default `1e6`: down to `1e-14`, ~45 units of rounding).
    #[serde(default = "default_ambiguity_band")]
    pub ambiguity_band: f64,
}

fn default_zero_floor() -> f64 {
    1e-13
}

fn default_ambiguity_band() -> f64 {
    1e6
}

/// One-sided Jacobi converges quadratically once the cosines are small: 3-6 sweeps for
/// the built-in systems' matrices, about 10 for random `30 x 30` ones; 60 is far beyond.
const DEFAULT_MAX_SWEEPS: usize = 60;

fn default_max_sweeps() -> usize {
    DEFAULT_MAX_SWEEPS
}

impl Default for RankOptions {
    fn default() -> Self {
        // 1e-8: far above the ~1e-15 relative rounding of the fields (the brackets are
        // evaluated exactly up to rounding), far below any genuine margin of the
        // dissertation's systems (>= 1e-3 on the built-in surfaces).
        Self {
            tolerance: 1e-8,
            constraint_tolerance: 1e-10,
            max_sweeps: DEFAULT_MAX_SWEEPS,
            zero_floor: default_zero_floor(),
            ambiguity_band: default_ambiguity_band(),
        }
    }
}

/// Why a rank could not be computed.
#[derive(Debug, Clone, Copy, PartialEq, Error)]
#[non_exhaustive]
pub enum RankError {
    /// The one-sided Jacobi SVD still had to rotate after its sweep limit.
    #[error(
        "one-sided Jacobi SVD not converged after {sweeps} sweeps: largest cosine between \
         columns {off_diagonal:e} (> {JACOBI_COSINE:e})"
    )]
    NotConverged {
        /// The sweeps done ([`RankOptions::max_sweeps`]).
        sweeps: usize,
        /// The off-diagonal residual: the largest `|c_i . c_j| / (|c_i| |c_j|)` over the
        /// column pairs after the last sweep.
        off_diagonal: f64,
    },
}

/// Columns whose cosine is at most this count as orthogonal: a residual cosine `c`
/// perturbs the singular values by at most ~`c` relative, far below any rank tolerance
/// (>= 1e-12 in practice), while a stricter bound can stall on rounding (rotations cannot
/// push cosines much below ~`1e-15 len`).
pub const JACOBI_COSINE: f64 = 1e-13;

/// A scalar the rank kernel runs on: `f64`, or a wider one
/// ([`DoubleDouble`](crate::double_double::DoubleDouble)) to re-decide ambiguous points.
/// The kernel's tolerances ([`RankOptions`] and [`JACOBI_COSINE`]) are stated for `f64`
/// and scaled by `EPSILON / f64::EPSILON`.
pub trait KernelScalar:
    Copy
    + PartialOrd
    + std::fmt::Debug
    + Send
    + Sync
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::Div<Output = Self>
    + std::ops::Neg<Output = Self>
    + std::ops::AddAssign
    + std::ops::SubAssign
    + std::ops::MulAssign
    + 'static
{
    /// 0.
    const ZERO: Self;
    /// 1.
    const ONE: Self;
    /// The unit roundoff times two (`f64::EPSILON` for `f64`).
    const EPSILON: f64;
    /// The constant `v`.
    fn from_f64(v: f64) -> Self;
    /// The nearest `f64`.
    fn to_f64(self) -> f64;
    /// Square root.
    fn sqrt(self) -> Self;
    /// Absolute value.
    fn abs(self) -> Self;
    /// Whether the value is NaN.
    fn is_nan(self) -> bool;
    /// `a` where `mask` is all ones, `b` where it is zero (the only two masks used): for
    /// `f64` a bitwise select, with no branch on the data.
    #[inline(always)]
    fn select(mask: u64, a: Self, b: Self) -> Self {
        if mask != 0 { a } else { b }
    }
    /// Whether [`LaneRank::run`] takes the fixed-size kernel for [`FIXED_SHAPES`] (`f64`
    /// only: the wider scalars re-decide single points, where the general kernel serves).
    const FIXED_SHAPES: bool = false;
}

impl KernelScalar for f64 {
    const FIXED_SHAPES: bool = true;
    const ZERO: Self = 0.0;
    const ONE: Self = 1.0;
    const EPSILON: f64 = f64::EPSILON;
    #[inline(always)]
    fn from_f64(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn to_f64(self) -> f64 {
        self
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn is_nan(self) -> bool {
        f64::is_nan(self)
    }
    #[inline(always)]
    fn select(mask: u64, a: Self, b: Self) -> Self {
        f64::from_bits((a.to_bits() & mask) | (b.to_bits() & !mask))
    }
}

/// What a rank computation says about `rank == dim T_q Q`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum RankVerdict {
    /// The equilibrated margin is above the tolerance: full rank.
    Full,
    /// Below the tolerance but above `tolerance / ambiguity_band`: the precision used
    /// cannot tell (re-decide it in a wider scalar).
    Ambiguous,
    /// At or below `tolerance / ambiguity_band` (or fewer fields than dimensions).
    #[default]
    Deficient,
}

/// The result of one rank computation (singular values in the workspace).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize, Deserialize)]
pub struct RankSummary {
    /// `dim T_q Q` found from the constraints (`n - rank C`).
    pub tangent_dimension: usize,
    /// The numerical rank of the fields in `T_q Q`: the singular values of the
    /// equilibrated fields above `tolerance` times the largest.
    pub rank: usize,
    /// `s_min / s_max` over the `tangent_dimension` singular values of the fields as
    /// given (0 if rank-deficient by construction).
    pub margin: f64,
    /// The same ratio for the fields scaled to unit tangent norm (the rank of their span
    /// does not depend on that scaling, the margin does): what the rank is decided on.
    pub margin_equilibrated: f64,
    /// Full, ambiguous or deficient.
    pub verdict: RankVerdict,
    /// The largest singular value.
    pub s_max: f64,
    /// `|normal parts| / |fields|` (Frobenius): 0 for fields tangent to `Q`.
    pub normal_residual: f64,
}

/// Reusable buffers for one point at a time (no allocation per point once warmed up).
#[derive(Debug, Clone)]
pub struct RankWorkspace<T = f64> {
    x: Vec<T>,
    sv: Vec<f64>,
    lanes: LaneRank<1, T>,
}

impl<T: KernelScalar> Default for RankWorkspace<T> {
    fn default() -> Self {
        Self {
            x: Vec::new(),
            sv: Vec::new(),
            lanes: LaneRank::default(),
        }
    }
}

impl<T: KernelScalar> RankWorkspace<T> {
    /// The singular values of the last computation, descending, `tangent_dimension` of
    /// them (zeros where fewer fields than dimensions were given).
    pub fn singular_values(&self) -> &[f64] {
        &self.sv
    }

    /// The tangent coordinates of the fields from the last call of
    /// [`tangent_coordinates`](Self::tangent_coordinates): field `j` is
    /// `coords[j * d..(j + 1) * d]`.
    pub fn coordinates(&self) -> &[T] {
        &self.x
    }

    /// Projects `p` fields (`fields[j * n..(j + 1) * n]`) into an orthonormal basis of
    /// the kernel of the `k` constraint gradients (`jacobian[i * n..(i + 1) * n]`).
    /// Returns `(d, normal_residual)`; the coordinates are in [`coordinates`](Self::coordinates).
    pub fn tangent_coordinates(
        &mut self,
        n: usize,
        fields: &[T],
        jacobian: &[T],
        options: &RankOptions,
    ) -> (usize, f64) {
        let lanes = &mut self.lanes;
        lanes.load_point(n, fields, jacobian);
        // One lane: the factorisation stops at its own numerical rank, never flagged.
        let _ = lanes.reduce_constraints(options);
        let [residual] = lanes.reflect_fields();
        let rc = lanes.rc;
        self.x.clear();
        for f in lanes.fields.chunks_exact(n.max(1)) {
            self.x.extend(f.iter().skip(rc).map(|[v]| *v));
        }
        (n - rc, residual.to_f64())
    }

    /// Rank, margin and singular values of `p` fields at a point of `Q` (see
    /// [`tangent_coordinates`](Self::tangent_coordinates) for the layout).
    ///
    /// Runs the lane kernel ([`LaneRank`]) with one lane, so a point gives bitwise the
    /// same summary here as in a batch of [`LANES`](crate::tape::LANES).
    ///
    /// # Errors
    ///
    /// [`RankError::NotConverged`] when the Jacobi SVD needs more than
    /// [`RankOptions::max_sweeps`] sweeps.
    pub fn rank(
        &mut self,
        n: usize,
        fields: &[T],
        jacobian: &[T],
        options: &RankOptions,
    ) -> Result<RankSummary, RankError> {
        let lanes = &mut self.lanes;
        lanes.load_point(n, fields, jacobian);
        // One lane is never flagged (it sets the group's constraint rank itself), and
        // `run` leaves one summary per lane.
        let _ = lanes.run(options);
        let summary = lanes
            .summaries
            .first()
            .copied()
            .unwrap_or(Ok(RankSummary::default()))?;
        lanes.singular_values_into(0, &mut self.sv);
        Ok(summary)
    }
}

/// The rank computation for `W` points at once, structure of arrays: every scalar of
/// the algorithm is a `[T; W]` and every step a loop over the lanes that the compiler
/// vectorises, so the latency chains of one point (square roots and divisions of the
/// reflections and rotations) overlap with those of the other lanes.
///
/// Data-dependent branches are per-lane selects: the pivot is chosen per lane and
/// swapped by a select, a Jacobi rotation that a lane does not need is not applied to
/// that lane (its values are kept, not multiplied by an identity rotation), and the
/// sweeps run until no lane rotates. A lane that has converged sees its unchanged
/// columns again and rotates nothing, so every lane gets bitwise the result it gets
/// alone (`W = 1`, which [`RankWorkspace::rank`] uses). The constraints' QR stops at the
/// numerical rank when it is reached in every lane at once; a lane that reaches it while
/// another does not (a lane with rank-deficient constraint gradients in a group of
/// full-rank ones) is flagged by [`run`](Self::run) and must be recomputed alone.
#[derive(Debug, Clone)]
pub struct LaneRank<const W: usize, T = f64> {
    n: usize,
    k: usize,
    p: usize,
    /// The numerical rank of the constraint gradients (common to the lanes).
    rc: usize,
    /// Constraint gradients (`k x n`), reduced in place.
    cols: Vec<[T; W]>,
    /// Householder vectors (`rc x n`, zero above their row).
    hh: Vec<[T; W]>,
    betas: Vec<[T; W]>,
    /// The fields (`p x n`), reflected in place.
    fields: Vec<[T; W]>,
    /// The QR work array when `p > d`.
    tmp: Vec<[T; W]>,
    /// Jacobi columns.
    x: Vec<[T; W]>,
    norms: Vec<[T; W]>,
    /// The singular values (column norms after Jacobi) of the fields as given.
    raw: Vec<[T; W]>,
    sv: Vec<f64>,
    /// [`load_and_run`](Self::load_and_run)'s constraint gradients and fields of the
    /// fixed-size kernel's shape, read straight into its arrays (allocated once).
    fixed: Option<Box<FixedBuffers<W, T>>>,
    /// The tangent coordinates of [`CHUNK`] lanes, as given and equilibrated, and a
    /// Householder vector, for the passes with the tangent dimension known
    /// ([`TANGENT_DIMENSIONS`]).
    chunk: Vec<[T; CHUNK]>,
    /// The results of the last [`run`](Self::run), one per lane.
    pub summaries: Vec<Result<RankSummary, RankError>>,
}

impl<const W: usize, T: KernelScalar> Default for LaneRank<W, T> {
    fn default() -> Self {
        Self {
            n: 0,
            k: 0,
            p: 0,
            rc: 0,
            cols: Vec::new(),
            hh: Vec::new(),
            betas: Vec::new(),
            fields: Vec::new(),
            tmp: Vec::new(),
            x: Vec::new(),
            norms: Vec::new(),
            raw: Vec::new(),
            sv: Vec::new(),
            fixed: None,
            chunk: Vec::new(),
            summaries: Vec::new(),
        }
    }
}

/// The constraint gradients and the fields of the `(6, 3, 3)` shape, as arrays.
type FixedBuffers<const W: usize, T> = ([Lanes<W, T, 6>; 3], [Lanes<W, T, 6>; 3]);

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
fn lanes_map<const W: usize, T: KernelScalar>(f: impl Fn(usize) -> T) -> [T; W] {
    let mut out = [T::ZERO; W];
    for (l, o) in out.iter_mut().enumerate() {
        *o = f(l);
    }
    out
}

/// `sum_i a[i] * b[i]` per lane, in index order.
#[inline(always)]
fn lanes_dot<const W: usize, T: KernelScalar>(a: &[[T; W]], b: &[[T; W]]) -> [T; W] {
    let mut s = [T::ZERO; W];
    for (x, y) in a.iter().zip(b) {
        for ((s, x), y) in s.iter_mut().zip(x).zip(y) {
            *s += *x * *y;
        }
    }
    s
}

/// `c <- c - (beta v . c) v` per lane.
#[inline(always)]
fn lanes_reflect<const W: usize, T: KernelScalar>(v: &[[T; W]], beta: &[T; W], c: &mut [[T; W]]) {
    let mut s = lanes_dot(v, c);
    for (s, beta) in s.iter_mut().zip(beta) {
        *s *= *beta;
    }
    // The whole lane vector read, then written (a store between the reads would keep
    // the compiler from proving they do not alias, and the loop would be scalar).
    for (ci, vi) in c.iter_mut().zip(v) {
        let (mut x, y) = (*ci, *vi);
        for ((x, s), y) in x.iter_mut().zip(&s).zip(&y) {
            *x -= *s * *y;
        }
        *ci = x;
    }
}

/// The Householder vector of the column `x` in place (`x <- x - alpha e_1`, with the
/// module's sign rule) and its `beta = 2 / |v|^2` (0 for `v = 0`), per lane; `norm2` is
/// `|x|^2`.
#[inline(always)]
fn lanes_householder<const W: usize, T: KernelScalar>(x: &mut [[T; W]], norm2: &[T; W]) -> [T; W] {
    if let Some(head) = x.first_mut() {
        for (h, nn) in head.iter_mut().zip(norm2) {
            let nrm = nn.sqrt();
            *h -= if *h > T::ZERO { -nrm } else { nrm };
        }
    }
    let vv = lanes_dot(x, x);
    lanes_map(|l| {
        let vv = vv.get(l).copied().unwrap_or(T::ZERO);
        if vv > T::ZERO {
            T::from_f64(2.0) / vv
        } else {
            T::ZERO
        }
    })
}

/// The factor that scales a column of squared norm `norm2` to unit norm: `1 / |x|`, or 0
/// for a column at or below `floor` (the equilibration of every kernel's second pass).
#[inline(always)]
fn unit_scale<T: KernelScalar>(norm2: T, floor: T) -> T {
    let norm = norm2.sqrt();
    if norm > floor { T::ONE / norm } else { T::ZERO }
}

/// [`jacobi_pair`] with the squared norms updated in place and the lanes chosen by
/// masks (no branch per lane; every lane's rotation computed, a kept lane's not used),
/// for the fixed-size kernel; the same results bit for bit. Returns whether a lane
/// rotated (`false`: columns and norms untouched). In the general kernel, whose columns
/// and norms live in `Vec`s, this form costs about 10% more instructions in its Jacobi
/// sweeps than [`jacobi_pair`]'s (the rolling disk), in the fixed kernel about 7% fewer.
#[inline(always)]
#[allow(
    clippy::indexing_slicing,
    reason = "lane indices `l < W` index `[_; W]` lane vectors"
)]
fn jacobi_pair_masked<const W: usize, T: KernelScalar>(
    ci: &mut [[T; W]],
    cj: &mut [[T; W]],
    a: &mut [T; W],
    b: &mut [T; W],
    eps: T,
) -> bool {
    let g = lanes_dot(ci, cj);
    // Which lanes rotate, as masks, without a branch per lane.
    let mut rot = [0_u64; W];
    let (mut any, mut all) = (0_u64, u64::MAX);
    for l in 0..W {
        let gg = g[l] * g[l];
        let keep = gg.is_nan() | (gg <= eps * eps * (a[l] * b[l])) | (g[l] == T::ZERO);
        rot[l] = if keep { 0 } else { u64::MAX };
        any |= rot[l];
        all &= rot[l];
    }
    // The confirming sweep (and pairs every lane has converged on) costs only the dot
    // products.
    if any == 0 {
        return false;
    }
    // Every lane's rotation (those of the lanes kept are not used), without a branch on
    // the data so that the lanes' divisions and roots run side by side.
    let mut cs = [T::ONE; W];
    let mut sn = [T::ZERO; W];
    let mut tg = [T::ZERO; W];
    for l in 0..W {
        let zeta = (b[l] - a[l]) / (T::from_f64(2.0) * g[l]);
        let sign = if zeta < T::ZERO { -T::ONE } else { T::ONE };
        // `sqrt(1 + zeta^2)` without overflow: a column far smaller than the other (a
        // dependent field's rounding-level remainder) gives |zeta| beyond 1e154, and
        // `t = 0` would never rotate it.
        let z = zeta.abs();
        let root = if z > T::from_f64(1e100) {
            z
        } else {
            (T::ONE + zeta * zeta).sqrt()
        };
        let ratio = sign / (z + root);
        let t = if zeta == T::ZERO { T::ONE } else { ratio };
        let c = T::ONE / (T::ONE + t * t).sqrt();
        cs[l] = c;
        sn[l] = c * t;
        tg[l] = t * g[l];
    }
    if all != 0 {
        for (p, q) in ci.iter_mut().zip(cj.iter_mut()) {
            for l in 0..W {
                let (u, w) = (p[l], q[l]);
                p[l] = cs[l] * u - sn[l] * w;
                q[l] = sn[l] * u + cs[l] * w;
            }
        }
        for l in 0..W {
            a[l] -= tg[l];
            b[l] += tg[l];
        }
        return true;
    }
    for (p, q) in ci.iter_mut().zip(cj.iter_mut()) {
        for l in 0..W {
            let (u, w) = (p[l], q[l]);
            let nu = cs[l] * u - sn[l] * w;
            let nw = sn[l] * u + cs[l] * w;
            p[l] = T::select(rot[l], nu, u);
            q[l] = T::select(rot[l], nw, w);
        }
    }
    for l in 0..W {
        a[l] = T::select(rot[l], a[l] - tg[l], a[l]);
        b[l] = T::select(rot[l], b[l] + tg[l], b[l]);
    }
    true
}

/// One Jacobi step on the column pair `(ci, cj)` with squared norms `a`, `b`, per lane:
/// the lanes whose cosine exceeds `eps` are rotated by the 2x2 symmetric Schur rotation
/// of their Gram block (GVL Algorithm 8.5.1, the smaller root `t`), the others kept as
/// they are. Returns the updated squared norms (`a - t g`, `b + t g` where rotated), or
/// `None` when no lane rotated (the columns untouched).
#[inline(always)]
#[allow(
    clippy::indexing_slicing,
    reason = "lane indices `l < W` index `[_; W]` lane vectors"
)]
fn jacobi_pair<const W: usize, T: KernelScalar>(
    ci: &mut [[T; W]],
    cj: &mut [[T; W]],
    a: &[T; W],
    b: &[T; W],
    eps: T,
) -> Option<([T; W], [T; W])> {
    let g = lanes_dot(ci, cj);
    let mut rot = [false; W];
    let mut any = false;
    for l in 0..W {
        let gg = g[l] * g[l];
        rot[l] = !(gg.is_nan() || gg <= eps * eps * (a[l] * b[l]) || g[l] == T::ZERO);
        any |= rot[l];
    }
    // The confirming sweep (and pairs every lane has converged on) costs only the dot
    // products.
    if !any {
        return None;
    }
    let mut cs = [T::ONE; W];
    let mut sn = [T::ZERO; W];
    let mut tg = [T::ZERO; W];
    for l in 0..W {
        let zeta = (b[l] - a[l]) / (T::from_f64(2.0) * g[l]);
        let t = if zeta == T::ZERO {
            T::ONE
        } else {
            let sign = if zeta < T::ZERO { -T::ONE } else { T::ONE };
            // `sqrt(1 + zeta^2)` without overflow: a column far smaller than the other (a
            // dependent field's rounding-level remainder) gives |zeta| beyond 1e154, and
            // `t = 0` would never rotate it.
            let z = zeta.abs();
            let root = if z > T::from_f64(1e100) {
                z
            } else {
                (T::ONE + zeta * zeta).sqrt()
            };
            sign / (z + root)
        };
        let c = T::ONE / (T::ONE + t * t).sqrt();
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
    let (mut na, mut nb) = (*a, *b);
    for l in 0..W {
        if rot[l] {
            na[l] = a[l] - tg[l];
            nb[l] = b[l] + tg[l];
        }
    }
    Some((na, nb))
}

/// After the sweep limit: per lane `Err` with the largest cosine between the `columns`
/// where one still exceeds `eps`.
#[allow(
    clippy::indexing_slicing,
    reason = "lane indices `l < W` index `[_; W]` lane vectors"
)]
fn jacobi_residuals<const W: usize, T: KernelScalar>(
    columns: &[&[[T; W]]],
    eps: T,
    max_sweeps: usize,
) -> [Result<(), RankError>; W] {
    let mut worst = [None::<f64>; W];
    let norms: Vec<[T; W]> = columns.iter().map(|c| lanes_dot(c, c)).collect();
    for (i, (ci, a)) in columns.iter().zip(&norms).enumerate() {
        for (cj, b) in columns.iter().zip(&norms).skip(i + 1) {
            let g = lanes_dot(ci, cj);
            for l in 0..W {
                let gg = g[l] * g[l];
                if !(gg.is_nan() || gg <= eps * eps * (a[l] * b[l]) || g[l] == T::ZERO) {
                    let cosine = (g[l].abs() / (a[l] * b[l]).sqrt()).to_f64();
                    worst[l] = Some(worst[l].map_or(cosine, |w| w.max(cosine)));
                }
            }
        }
    }
    worst.map(|w| match w {
        Some(off_diagonal) => Err(RankError::NotConverged {
            sweeps: max_sweeps,
            off_diagonal,
        }),
        None => Ok(()),
    })
}

/// Full at rank `d`, else ambiguous or deficient by the equilibrated margin against the
/// tolerance (scaled by `unit`, the scalar's precision relative to `f64`).
fn verdict_of(
    rank: usize,
    d: usize,
    margin_equilibrated: f64,
    options: &RankOptions,
    unit: f64,
) -> RankVerdict {
    if rank == d {
        RankVerdict::Full
    } else if margin_equilibrated > options.tolerance * unit / options.ambiguity_band.max(1.0) {
        RankVerdict::Ambiguous
    } else {
        RankVerdict::Deficient
    }
}

/// The summary of lane `l` from the column norms after Jacobi of the fields as given
/// (`raw`) and equilibrated (`equilibrated`), `d = sv.len()` tangent dimensions (`sv`
/// is scratch; fewer norms than `d`: the missing singular values are zero).
fn lane_summary<const W: usize, T: KernelScalar>(
    l: usize,
    raw: &[[T; W]],
    equilibrated: &[[T; W]],
    normal_residual: f64,
    options: &RankOptions,
    sv: &mut [f64],
) -> RankSummary {
    let d = sv.len();
    let unit = T::EPSILON / f64::EPSILON;
    let tol = options.tolerance * unit;
    let sorted = |sv: &mut [f64], norms: &[[T; W]]| {
        for (i, s) in sv.iter_mut().enumerate() {
            *s = norms
                .get(i)
                .and_then(|n| n.get(l))
                .map_or(0.0, |v| v.to_f64());
        }
        if let Some(given) = sv.get_mut(..norms.len()) {
            sort_descending(given);
        } else {
            sort_descending(sv);
        }
        let s_max = sv.first().copied().unwrap_or(0.0);
        let margin = if s_max.is_nan() || s_max <= 0.0 {
            0.0
        } else {
            sv.last().copied().unwrap_or(0.0) / s_max
        };
        (s_max, margin)
    };
    let (eq_max, margin_equilibrated) = sorted(sv, equilibrated);
    let rank = if eq_max.is_nan() || eq_max <= 0.0 {
        0
    } else {
        sv.iter().filter(|s| **s > tol * eq_max).count()
    };
    let (s_max, margin) = sorted(sv, raw);
    RankSummary {
        tangent_dimension: d,
        rank,
        margin,
        margin_equilibrated,
        verdict: verdict_of(rank, d, margin_equilibrated, options, unit),
        s_max,
        normal_residual,
    }
}

impl<T: KernelScalar> LaneRank<1, T> {
    /// [`load`](Self::load) of one point straight from its slices: `p = fields.len() / n`
    /// fields and `k = jacobian.len() / n` constraint gradients.
    fn load_point(&mut self, n: usize, fields: &[T], jacobian: &[T]) {
        let (k, p) = (jacobian.len() / n.max(1), fields.len() / n.max(1));
        (self.n, self.k, self.p) = (n, k, p);
        self.fields.clear();
        self.fields.extend(fields.iter().take(p * n).map(|&x| [x]));
        self.cols.clear();
        self.cols.extend(jacobian.iter().take(k * n).map(|&x| [x]));
    }
}

impl<const W: usize, T: KernelScalar> LaneRank<W, T> {
    /// Loads `p` fields and `k` constraint gradients in `R^n`: `field(o)` is component
    /// `o % n` of field `o / n` for every lane, `jacobian(o)` likewise for the gradients.
    pub fn load(
        &mut self,
        n: usize,
        k: usize,
        p: usize,
        field: impl Fn(usize) -> [T; W],
        jacobian: impl Fn(usize) -> [T; W],
    ) {
        (self.n, self.k, self.p) = (n, k, p);
        self.fields.clear();
        self.fields.extend((0..p * n).map(field));
        self.cols.clear();
        self.cols.extend((0..k * n).map(jacobian));
    }

    /// Computes the results of the loaded lanes ([`summaries`](Self::summaries));
    /// returns per lane whether it is valid (`false`: the lane's constraint gradients
    /// reached their numerical rank before the other lanes' did; recompute it alone,
    /// with [`RankWorkspace::rank`]). With one lane every lane is valid.
    ///
    /// The shapes of the small built-in systems ([`FIXED_SHAPES`]) run the fixed-size
    /// kernel (the same steps with the sizes known at compile time) when every lane's
    /// constraint gradients have full rank; every other case runs the general one.
    pub fn run(&mut self, options: &RankOptions) -> [bool; W] {
        if T::FIXED_SHAPES && self.run_fixed_shape(options) {
            return [true; W];
        }
        self.run_general(options)
    }

    /// [`run`](Self::run) without the fixed-size kernel.
    #[allow(
        clippy::indexing_slicing,
        reason = "lane indices `l < W` index `[_; W]` lane vectors"
    )]
    pub(crate) fn run_general(&mut self, options: &RankOptions) -> [bool; W] {
        let ok = self.reduce_constraints(options);
        let residual = self.reflect_fields();
        let (n, rc) = (self.n, self.rc);
        let d = n - rc;
        self.summaries.clear();
        if d == 0 {
            self.summaries.extend((0..W).map(|l| {
                Ok(RankSummary {
                    tangent_dimension: 0,
                    rank: 0,
                    margin: 1.0,
                    margin_equilibrated: 1.0,
                    verdict: RankVerdict::Full,
                    s_max: 0.0,
                    normal_residual: residual[l].to_f64(),
                })
            }));
            return ok;
        }
        let chunked = W % CHUNK == 0 && self.p > d;
        let (raw_converged, converged) = match d {
            5 if chunked => self.singular_values_by_chunks::<5>(options),
            6 if chunked => self.singular_values_by_chunks::<6>(options),
            8 if chunked => self.singular_values_by_chunks::<8>(options),
            _ => self.singular_values(d, options),
        };
        self.sv.resize(d, 0.0);
        for l in 0..W {
            self.summaries
                .push(raw_converged[l].and(converged[l]).map(|()| {
                    lane_summary(
                        l,
                        &self.raw,
                        &self.norms,
                        residual[l].to_f64(),
                        options,
                        &mut self.sv,
                    )
                }));
        }
        ok
    }

    /// The singular values of the fields as given (unsorted, in `raw`), then of the fields
    /// scaled to unit tangent norm (those below the floor set to zero; in `norms`), on
    /// which the rank is decided; per lane whether each Jacobi converged.
    #[allow(
        clippy::indexing_slicing,
        reason = "lane indices `l < W` index `[_; W]` lane vectors"
    )]
    fn singular_values(&mut self, d: usize, options: &RankOptions) -> (Converged<W>, Converged<W>) {
        let (n, rc) = (self.n, self.rc);
        let raw_converged = self.singular_values_pass(d, options.max_sweeps);
        std::mem::swap(&mut self.raw, &mut self.norms);
        let unit = T::EPSILON / f64::EPSILON;
        let floor = T::from_f64(options.zero_floor * unit);
        for f in self.fields.chunks_exact_mut(n) {
            let t = &mut f[rc..];
            let norm2 = lanes_dot(t, t);
            let inverse: [T; W] = lanes_map(|l| unit_scale(norm2[l], floor));
            for c in t.iter_mut() {
                for l in 0..W {
                    c[l] *= inverse[l];
                }
            }
        }
        let converged = self.singular_values_pass(d, options.max_sweeps);
        (raw_converged, converged)
    }

    /// [`singular_values`](Self::singular_values) for `p > D` fields, `D` the tangent
    /// dimension, [`CHUNK`] lanes at a time (`W` a multiple of it), on the fields' tangent
    /// coordinates copied per chunk (the fields are left as they are): the same
    /// operations on each lane in the same order (`reduce_to_r`, then the fixed-size
    /// kernel's Jacobi on the `D x D` triangular factor, whose rotations and sweeps are
    /// `jacobi`'s), so the same results bit for bit. A lane's result does not depend on
    /// the lanes beside it (a converged lane rotates nothing in further sweeps), so a
    /// chunk's sweeps stop when its own lanes have converged, not the slowest lane of the
    /// group; and with `D` and the chunk known to the compiler, the Jacobi sweeps'
    /// loops are unrolled on lane vectors held in registers.
    #[allow(
        clippy::indexing_slicing,
        reason = "lane indices `base + q < W` (`base + CHUNK <= W`, `W % CHUNK == 0`) index \
                  `[_; W]` lane vectors, `q < CHUNK` `[_; CHUNK]` ones; `fields` holds `p` \
                  fields of length `n = rc + D` (`D = n - rc`, from `run_general`); `chunk` \
                  is resized to `2 D p + p` (two blocks of `p` rows of `D` and a vector of \
                  `p`, split there); `raw` and `norms` are resized to `D`"
    )]
    fn singular_values_by_chunks<const D: usize>(
        &mut self,
        options: &RankOptions,
    ) -> (Converged<W>, Converged<W>) {
        let (n, rc, p) = (self.n, self.rc, self.p);
        let unit = T::EPSILON / f64::EPSILON;
        let floor = T::from_f64(options.zero_floor * unit);
        self.chunk.clear();
        self.chunk.resize(2 * D * p + p, [T::ZERO; CHUNK]);
        self.raw.clear();
        self.raw.resize(D, [T::ZERO; W]);
        self.norms.clear();
        self.norms.resize(D, [T::ZERO; W]);
        let mut raw_converged = [Ok(()); W];
        let mut converged = [Ok(()); W];
        for base in (0..W).step_by(CHUNK) {
            let (rows, v) = self.chunk.split_at_mut(2 * D * p);
            let (raw, eq) = rows.split_at_mut(D * p);
            // Row j = the tangent coordinates of field j, as given and scaled to unit
            // tangent norm (`singular_values`' equilibration, lane by lane).
            for ((f, raw), eq) in self
                .fields
                .chunks_exact(n)
                .zip(rows_mut::<CHUNK, T, D>(raw))
                .zip(rows_mut::<CHUNK, T, D>(eq))
            {
                let t = &f[rc..];
                let mut norm2 = [T::ZERO; CHUNK];
                for x in t {
                    for q in 0..CHUNK {
                        norm2[q] += x[base + q] * x[base + q];
                    }
                }
                let inverse: [T; CHUNK] = lanes_map(|q| unit_scale(norm2[q], floor));
                for ((x, r), e) in t.iter().zip(raw.iter_mut()).zip(eq.iter_mut()) {
                    for q in 0..CHUNK {
                        r[q] = x[base + q];
                        e[q] = x[base + q] * inverse[q];
                    }
                }
            }
            let mut results = [[Ok(()); CHUNK]; 2];
            let mut norms = [[[T::ZERO; CHUNK]; D]; 2];
            for ((a, result), norms) in [raw, eq].into_iter().zip(&mut results).zip(&mut norms) {
                let mut x = reduce_to_triangle::<CHUNK, T, D>(a, v);
                *result = fixed_singular_values::<CHUNK, T, D, 0, D, D>(
                    &mut x,
                    norms,
                    options.max_sweeps,
                );
            }
            raw_converged[base..base + CHUNK].copy_from_slice(&results[0]);
            converged[base..base + CHUNK].copy_from_slice(&results[1]);
            for (to, from) in self.raw.iter_mut().zip(&norms[0]) {
                to[base..base + CHUNK].copy_from_slice(from);
            }
            for (to, from) in self.norms.iter_mut().zip(&norms[1]) {
                to[base..base + CHUNK].copy_from_slice(from);
            }
        }
        (raw_converged, converged)
    }

    /// The singular values (unsorted, in `norms`) of the `d x p` tangent coordinates of
    /// the fields: one-sided Jacobi on them, or on the triangular factor of their QR when
    /// `p > d`.
    #[allow(
        clippy::indexing_slicing,
        reason = "the fields hold `p` vectors of length `n = rc + d` (from `load`)"
    )]
    fn singular_values_pass(&mut self, d: usize, max_sweeps: usize) -> [Result<(), RankError>; W] {
        let (n, p, rc) = (self.n, self.p, self.rc);
        let ncols = if p <= d {
            self.x.clear();
            for f in self.fields.chunks_exact(n) {
                self.x.extend_from_slice(&f[rc..]);
            }
            p
        } else {
            self.reduce_to_r(d);
            d
        };
        let converged = self.jacobi(ncols, d, max_sweeps);
        self.norms.clear();
        self.norms.extend(
            self.x
                .chunks_exact(d)
                .map(|c| lanes_dot(c, c).map(KernelScalar::sqrt)),
        );
        converged
    }

    /// The singular values of lane `lane` of the last [`run`](Self::run), descending,
    /// `tangent_dimension` of them.
    pub fn singular_values_into(&self, lane: usize, out: &mut Vec<f64>) {
        out.clear();
        let d = self.n - self.rc;
        if d == 0 || lane >= W {
            return;
        }
        out.extend(
            self.raw
                .iter()
                .filter_map(|s| s.get(lane))
                .map(|s| s.to_f64()),
        );
        sort_descending(out);
        out.resize(d, 0.0);
    }

    /// Pivoted Householder QR of `C^T` (columns = the constraint gradients), up to the
    /// numerical rank `rc` common to the lanes; returns per lane whether that is its own
    /// numerical rank.
    #[allow(
        clippy::indexing_slicing,
        reason = "lane indices `l < W` index `[_; W]` lane vectors; `cols` (`k * n`, from \
                  `load`) and `hh` (resized to `k * n`) are indexed at `j * n + i` with \
                  `r <= j < k`, `r <= i < n` (`r < min(k, n)`), `betas` (resized to `k`) at \
                  `r < k`"
    )]
    fn reduce_constraints(&mut self, options: &RankOptions) -> [bool; W] {
        let (n, k) = (self.n, self.k);
        let mut ok = [true; W];
        let mut scale2 = [T::ZERO; W];
        for c in self.cols.chunks_exact(n.max(1)) {
            let s = lanes_dot(c, c);
            for l in 0..W {
                if s[l] > scale2[l] {
                    scale2[l] = s[l];
                }
            }
        }
        let ct2 = T::from_f64(options.constraint_tolerance * options.constraint_tolerance);
        let threshold2: [T; W] = lanes_map(|l| ct2 * scale2[l]);
        self.hh.clear();
        self.hh.resize(k * n, [T::ZERO; W]);
        self.betas.clear();
        self.betas.resize(k, [T::ZERO; W]);
        self.rc = 0;
        for r in 0..k.min(n) {
            let mut best_norm = [T::from_f64(-1.0); W];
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
            // At the numerical rank (or NaN): not `norm > threshold`.
            let mut done = [false; W];
            for l in 0..W {
                done[l] = best_norm[l].partial_cmp(&threshold2[l]) != Some(Ordering::Greater);
            }
            if done.iter().all(|d| *d) {
                break;
            }
            for l in 0..W {
                ok[l] &= !done[l];
            }
            for j in r + 1..k {
                let swap: [bool; W] = lanes_map_bool(|l| best[l] == j);
                if !swap.iter().any(|s| *s) {
                    continue;
                }
                let (head, tail) = self.cols.split_at_mut(j * n);
                // Lane by lane (a copy of the rows would be a `memcpy` call each).
                for (x, y) in head[r * n + r..(r + 1) * n].iter_mut().zip(&mut tail[r..n]) {
                    for l in 0..W {
                        let (u, w) = (x[l], y[l]);
                        x[l] = if swap[l] { w } else { u };
                        y[l] = if swap[l] { u } else { w };
                    }
                }
            }
            let v = &mut self.hh[r * n + r..(r + 1) * n];
            v.copy_from_slice(&self.cols[r * n + r..(r + 1) * n]);
            let beta = lanes_householder(v, &best_norm);
            self.betas[r] = beta;
            let v = &self.hh[r * n + r..(r + 1) * n];
            for c in self.cols.chunks_exact_mut(n).skip(r + 1) {
                lanes_reflect(v, &beta, &mut c[r..]);
            }
            self.rc = r + 1;
        }
        ok
    }

    /// Applies the constraints' reflections to the fields: normal parts in the first
    /// `rc` rows, tangent coordinates below. Returns the normal residual per lane.
    #[allow(
        clippy::indexing_slicing,
        reason = "lane indices `l < W` index `[_; W]` lane vectors; `hh` holds `k * n >= \
                  rc * n` vectors and `betas` `k >= rc` (`reduce_constraints`), `rc <= n` \
                  fits a field of length `n`"
    )]
    fn reflect_fields(&mut self) -> [T; W] {
        let (n, rc) = (self.n, self.rc);
        let mut total = [T::ZERO; W];
        let mut normal = [T::ZERO; W];
        for f in self.fields.chunks_exact_mut(n.max(1)) {
            let s = lanes_dot(f, f);
            for r in 0..rc {
                lanes_reflect(
                    &self.hh[r * n + r..(r + 1) * n],
                    &self.betas[r],
                    &mut f[r..],
                );
            }
            let t = lanes_dot(&f[..rc], &f[..rc]);
            for l in 0..W {
                total[l] += s[l];
                normal[l] += t[l];
            }
        }
        lanes_map(|l| {
            if total[l] > T::ZERO {
                (normal[l] / total[l]).sqrt()
            } else {
                T::ZERO
            }
        })
    }

    /// The `p` tangent coordinate vectors (rows of a `p x d` matrix, `p > d`) replaced
    /// by the `d x d` triangular factor of its Householder QR (GVL §5.2.1, the module's
    /// sign rule), column-major in `x`.
    #[allow(
        clippy::indexing_slicing,
        reason = "`fields` holds `p` fields of length `n = rc + d` (from `load`), `tmp` \
                  the `d` columns of length `p` pushed here (`s * p + s..(s + 1) * p`, \
                  `s < d < p`, as `p > d`), `norms` is resized to `p` (`norms[s..]`, `s < p`)"
    )]
    fn reduce_to_r(&mut self, d: usize) {
        let (n, rc, p) = (self.n, self.rc, self.p);
        // Column c (length p) = component c of every field.
        self.tmp.clear();
        for c in 0..d {
            for j in 0..p {
                self.tmp.push(self.fields[j * n + rc + c]);
            }
        }
        self.norms.clear();
        self.norms.resize(p, [T::ZERO; W]);
        for s in 0..d {
            let col = &self.tmp[s * p + s..(s + 1) * p];
            let nn = lanes_dot(col, col);
            let v = &mut self.norms[s..];
            v.copy_from_slice(col);
            let beta = lanes_householder(v, &nn);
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
                    [T::ZERO; W]
                });
            }
        }
    }

    /// One-sided Jacobi on the `cols` columns of length `len` in `x`, per lane until
    /// the lane's columns are orthogonal to [`JACOBI_COSINE`], at most `max_sweeps`
    /// sweeps; per lane `Err` when the limit was reached first.
    #[allow(
        clippy::indexing_slicing,
        reason = "lane indices `l < W` index `[_; W]` lane vectors; `x` holds `cols` \
                  columns of length `len` (built by `run` or `reduce_to_r`) and `norms` one \
                  entry per column, so `i < j < cols` and the ranges of columns `i` and \
                  `j` (split at `j * len`) are in range"
    )]
    fn jacobi(&mut self, cols: usize, len: usize, max_sweeps: usize) -> [Result<(), RankError>; W] {
        let eps = T::from_f64(JACOBI_COSINE * T::EPSILON / f64::EPSILON);
        let x = &mut self.x;
        // Squared column norms, updated by each rotation (a' = a - t g, b' = b + t g, the
        // eigenvalues of the 2x2 Gram block) and recomputed once per sweep against drift.
        self.norms.clear();
        self.norms
            .extend(x.chunks_exact(len).map(|c| lanes_dot(c, c)));
        let mut rotated = true;
        for sweep in 0..max_sweeps {
            if sweep > 0 {
                for (a, c) in self.norms.iter_mut().zip(x.chunks_exact(len)) {
                    *a = lanes_dot(c, c);
                }
            }
            rotated = false;
            for i in 0..cols {
                for j in i + 1..cols {
                    let (a, b) = (self.norms[i], self.norms[j]);
                    let (lo, hi) = x.split_at_mut(j * len);
                    let ci = &mut lo[i * len..(i + 1) * len];
                    let cj = &mut hi[..len];
                    if let Some((na, nb)) = jacobi_pair(ci, cj, &a, &b, eps) {
                        rotated = true;
                        self.norms[i] = na;
                        self.norms[j] = nb;
                    }
                }
            }
            if !rotated {
                break;
            }
        }
        if !rotated {
            return [Ok(()); W];
        }
        // The sweep limit with rotations in the last sweep: the lanes whose columns are
        // still not orthogonal have not converged.
        jacobi_residuals(&x.chunks_exact(len).collect::<Vec<_>>(), eps, max_sweeps)
    }
}

/// Per lane whether a Jacobi SVD converged.
type Converged<const W: usize> = [Result<(), RankError>; W];

/// Lanes per chunk of [`LaneRank`]'s singular value passes with the tangent dimension
/// known ([`TANGENT_DIMENSIONS`]). Measured (`bench-lie`, one thread, groups of 16
/// lanes): 8 lanes give the rolling disk 4 % fewer instructions a sample than 4 and the
/// ball 3 % more samples a second; 16 lanes lose 8 % on the disk.
pub const CHUNK: usize = 8;

/// The tangent dimensions for which groups of more fields than dimensions run their
/// singular value passes in chunks of [`CHUNK`] lanes with the dimension known to the
/// compiler: the rolling disk's and the ball's 5, the framed ball's 6 and the dynamic
/// ball's 8.
pub const TANGENT_DIMENSIONS: [usize; 3] = [5, 6, 8];

/// The `(n, k, p)` shapes (state length, constraints, fields) that [`LaneRank::run`]
/// computes with the fixed-size kernel: the knife edge and its sigma form, `(6, 3, 3)`
/// (a `3 x 3` problem in the tangent basis). The kernel takes any shape with at most as
/// many fields as tangent dimensions; written for more fields (the QR reduction to
/// `d x d`), it measured slower than the general kernel at the rolling disk's
/// `(8, 3, 13)` and no faster at the rolling sphere's `(12, 7, 14)` (docs/performance.md),
/// so those run the general kernel.
pub const FIXED_SHAPES: [(usize, usize, usize); 1] = [(6, 3, 3)];

/// A lane vector per entry of an `R`-vector.
type Lanes<const W: usize, T, const R: usize> = [[T; W]; R];

/// Copies `src` (`C` vectors of length `R`, consecutively) into arrays; `None` unless it
/// holds exactly that many.
fn to_arrays<const W: usize, T: KernelScalar, const R: usize, const C: usize>(
    src: &[[T; W]],
) -> Option<[Lanes<W, T, R>; C]> {
    if src.len() != R * C {
        return None;
    }
    let mut chunks = src.chunks_exact(R);
    Some(std::array::from_fn(|_| {
        chunks
            .next()
            .and_then(|c| <Lanes<W, T, R>>::try_from(c).ok())
            .unwrap_or([[T::ZERO; W]; R])
    }))
}

impl<const W: usize, T: KernelScalar> LaneRank<W, T> {
    /// The fixed-size kernel on the loaded lanes when their shape is one of
    /// [`FIXED_SHAPES`]; `false` (nothing computed) for another shape or when a lane's
    /// constraint gradients do not have full rank.
    fn run_fixed_shape(&mut self, options: &RankOptions) -> bool {
        match (self.n, self.k, self.p) {
            (6, 3, 3) => match (
                to_arrays::<W, T, 6, 3>(&self.cols),
                to_arrays::<W, T, 6, 3>(&self.fields),
            ) {
                (Some(mut cols), Some(mut fields)) => {
                    self.run_fixed::<6, 3, 3, 3>(&mut cols, &mut fields, options)
                }
                _ => false,
            },
            _ => false,
        }
    }

    /// [`load`](Self::load) and [`run`](Self::run) in one, with the same results: the
    /// shapes of the fixed-size kernel ([`FIXED_SHAPES`]) are read straight into its
    /// arrays (no copy from the general kernel's buffers), which are loaded only when
    /// the fixed kernel declines (a lane's constraint gradients below full rank).
    pub fn load_and_run(
        &mut self,
        (n, k, p): (usize, usize, usize),
        field: impl Fn(usize) -> [T; W],
        jacobian: impl Fn(usize) -> [T; W],
        options: &RankOptions,
    ) -> [bool; W] {
        if T::FIXED_SHAPES && (n, k, p) == (6, 3, 3) {
            let mut buffers = self.fixed.take().unwrap_or_else(|| {
                let zero = [[[T::ZERO; W]; 6]; 3];
                Box::new((zero, zero))
            });
            let (cols, fields) = &mut *buffers;
            for (o, c) in cols.as_flattened_mut().iter_mut().enumerate() {
                *c = jacobian(o);
            }
            for (o, f) in fields.as_flattened_mut().iter_mut().enumerate() {
                *f = field(o);
            }
            (self.n, self.k, self.p) = (n, k, p);
            let ran = self.run_fixed::<6, 3, 3, 3>(cols, fields, options);
            self.fixed = Some(buffers);
            if ran {
                return [true; W];
            }
        }
        self.load(n, k, p, field, jacobian);
        self.run_general(options)
    }

    /// [`run_general`](Self::run_general)'s steps for `N` states, `K` constraint
    /// gradients of full rank and `P <= D` fields (`D = N - K` tangent dimensions), on
    /// arrays: the same operations in the same order, so the same results, with every
    /// loop bound known to the compiler. Leaves the summaries, the raw singular values
    /// and `rc = K` as `run_general` does; `false` (nothing left) when a lane's
    /// constraint gradients reach their numerical rank before `K`.
    #[allow(
        clippy::indexing_slicing,
        reason = "every index is below the const length of the array it indexes: lanes \
                  `l < W`, rows `i < N`, `r < K`, fields `j < P`, tangent rows `< D` \
                  (`D = N - K`, checked first), `P <= D`"
    )]
    fn run_fixed<const N: usize, const K: usize, const P: usize, const D: usize>(
        &mut self,
        cols: &mut [Lanes<W, T, N>; K],
        fields: &mut [Lanes<W, T, N>; P],
        options: &RankOptions,
    ) -> bool {
        if N.checked_sub(K) != Some(D) || D == 0 || K == 0 || P > D {
            return false;
        }
        // The constraints' pivoted QR (`reduce_constraints`), to rank K in every lane.
        let mut scale2 = [T::ZERO; W];
        for c in cols.iter() {
            let s = lanes_dot(c, c);
            for l in 0..W {
                if s[l] > scale2[l] {
                    scale2[l] = s[l];
                }
            }
        }
        let ct2 = T::from_f64(options.constraint_tolerance * options.constraint_tolerance);
        let threshold2: [T; W] = lanes_map(|l| ct2 * scale2[l]);
        // The Householder vector of step r replaces column r from row r on (the column
        // is not read again); `reflect_fields` reads it there.
        let mut betas = [[T::ZERO; W]; K];
        for r in 0..K {
            let mut best_norm = [T::from_f64(-1.0); W];
            let mut best = [r; W];
            for (j, c) in cols.iter().enumerate().skip(r) {
                let s = lanes_dot(&c[r..], &c[r..]);
                for l in 0..W {
                    let larger = s[l] > best_norm[l];
                    best_norm[l] = if larger { s[l] } else { best_norm[l] };
                    best[l] = if larger { j } else { best[l] };
                }
            }
            // A lane at its numerical rank (or NaN) before K: the general kernel decides.
            for l in 0..W {
                if best_norm[l].partial_cmp(&threshold2[l]) != Some(Ordering::Greater) {
                    return false;
                }
            }
            for j in r + 1..K {
                let swap: [bool; W] = lanes_map_bool(|l| best[l] == j);
                if !swap.iter().any(|s| *s) {
                    continue;
                }
                let (head, tail) = cols.split_at_mut(j);
                let (a, b) = (&mut head[r], &mut tail[0]);
                // Lane by lane (a copy of the rows would be a `memcpy` call each).
                for (x, y) in a[r..].iter_mut().zip(&mut b[r..]) {
                    for l in 0..W {
                        let (u, w) = (x[l], y[l]);
                        x[l] = if swap[l] { w } else { u };
                        y[l] = if swap[l] { u } else { w };
                    }
                }
            }
            let (head, tail) = cols.split_at_mut(r + 1);
            let v = &mut head[r][r..];
            let beta = lanes_householder(v, &best_norm);
            for c in tail {
                lanes_reflect(v, &beta, &mut c[r..]);
            }
            betas[r] = beta;
        }
        // The fields' normal parts and tangent coordinates (`reflect_fields`).
        let mut total = [T::ZERO; W];
        let mut normal = [T::ZERO; W];
        for f in fields.iter_mut() {
            let s = lanes_dot(f, f);
            for r in 0..K {
                lanes_reflect(&cols[r][r..], &betas[r], &mut f[r..]);
            }
            let t = lanes_dot(&f[..K], &f[..K]);
            for l in 0..W {
                total[l] += s[l];
                normal[l] += t[l];
            }
        }
        let residual: [T; W] = lanes_map(|l| {
            if total[l] > T::ZERO {
                (normal[l] / total[l]).sqrt()
            } else {
                T::ZERO
            }
        });
        // The singular values of the equilibrated fields (`run_general`'s second pass) on
        // a scaled copy of the tangent coordinates, then those of the fields as given in
        // place (the two passes do not depend on each other).
        let unit = T::EPSILON / f64::EPSILON;
        let floor = T::from_f64(options.zero_floor * unit);
        let mut x: [Lanes<W, T, D>; P] = std::array::from_fn(|j| {
            let t = &fields[j][K..];
            let norm2 = lanes_dot(t, t);
            let inverse: [T; W] = lanes_map(|l| unit_scale(norm2[l], floor));
            std::array::from_fn(|i| lanes_map(|l| t[i][l] * inverse[l]))
        });
        let mut eq_norms = [[T::ZERO; W]; P];
        let converged =
            fixed_singular_values::<W, T, D, 0, D, P>(&mut x, &mut eq_norms, options.max_sweeps);
        let mut raw_norms = [[T::ZERO; W]; P];
        let raw_converged =
            fixed_singular_values::<W, T, N, K, D, P>(fields, &mut raw_norms, options.max_sweeps);
        self.summaries.clear();
        let mut sv = [0.0; D];
        let unit = T::EPSILON / f64::EPSILON;
        let tol = options.tolerance * unit;
        for l in 0..W {
            let summary = raw_converged[l].and(converged[l]).map(|()| {
                // Finite singular values: the largest, the smallest (0 when fewer fields
                // than dimensions) and the count above the tolerance are what
                // `lane_summary`'s sort gives, without sorting.
                let lane = |norms: &[[T; W]; P]| -> [f64; P] {
                    std::array::from_fn(|j| norms[j][l].to_f64())
                };
                let (raw, eq) = (lane(&raw_norms), lane(&eq_norms));
                let finite = raw.iter().chain(&eq).all(|s| s.is_finite());
                if !finite {
                    return lane_summary(
                        l,
                        &raw_norms,
                        &eq_norms,
                        residual[l].to_f64(),
                        options,
                        &mut sv,
                    );
                }
                let extremes = |s: &[f64; P]| {
                    let max = s.iter().fold(0.0_f64, |m, &v| m.max(v));
                    let min = if P < D {
                        0.0
                    } else {
                        s.iter().fold(f64::INFINITY, |m, &v| m.min(v))
                    };
                    (max, if max > 0.0 { min / max } else { 0.0 })
                };
                let (eq_max, margin_equilibrated) = extremes(&eq);
                let rank = if eq_max > 0.0 {
                    // The missing singular values are zeros (counted as `lane_summary` does).
                    let zeros = if 0.0 > tol * eq_max { D - P } else { 0 };
                    eq.iter().filter(|s| **s > tol * eq_max).count() + zeros
                } else {
                    0
                };
                let (s_max, margin) = extremes(&raw);
                RankSummary {
                    tangent_dimension: D,
                    rank,
                    margin,
                    margin_equilibrated,
                    verdict: verdict_of(rank, D, margin_equilibrated, options, unit),
                    s_max,
                    normal_residual: residual[l].to_f64(),
                }
            });
            self.summaries.push(summary);
        }
        self.rc = K;
        self.raw.clear();
        self.raw.extend_from_slice(&raw_norms);
        true
    }
}

/// `reduce_to_r` on `C` lanes with `D` known: the `D x D` triangular factor (columns,
/// zeros below the diagonal) of the Householder QR of the `p x D` matrix `a` (`p > D`
/// rows, reflected in place; `v` of length `p` is scratch). The same operations on each
/// lane in the same order: every column's dot product with the Householder vector is
/// taken before any column is reflected, as each column's reflection reads only the
/// vector and that column; a row's `D` columns are updated together.
#[allow(
    clippy::indexing_slicing,
    reason = "`a` holds `p > D` rows of `D` lane vectors and `v` `p` entries (the caller's \
              `singular_values_by_chunks`), `v` sliced at `s..p`, `s < D`; columns `c < D` \
              of `[_; D]` rows"
)]
fn reduce_to_triangle<const C: usize, T: KernelScalar, const D: usize>(
    a: &mut [[T; C]],
    v: &mut [[T; C]],
) -> [Lanes<C, T, D>; D] {
    let p = a.len() / D;
    for s in 0..D {
        let mut nn = [T::ZERO; C];
        for (vi, row) in v[s..p].iter_mut().zip(rows_mut::<C, T, D>(a).skip(s)) {
            *vi = row[s];
            for q in 0..C {
                nn[q] += row[s][q] * row[s][q];
            }
        }
        let beta = lanes_householder(&mut v[s..p], &nn);
        let mut dots = [[T::ZERO; C]; D];
        // Whole lane vectors read, then written (a store between the reads would keep
        // the compiler from proving they do not alias, and the loops would be scalar).
        for (vi, row) in v[s..p].iter().zip(rows_mut::<C, T, D>(a).skip(s)) {
            for c in s..D {
                let (x, mut dot) = (row[c], dots[c]);
                for q in 0..C {
                    dot[q] += vi[q] * x[q];
                }
                dots[c] = dot;
            }
        }
        for d in &mut dots[s..] {
            for q in 0..C {
                d[q] *= beta[q];
            }
        }
        for (vi, row) in v[s..p].iter().zip(rows_mut::<C, T, D>(a).skip(s)) {
            for c in s..D {
                let (mut x, dot) = (row[c], dots[c]);
                for q in 0..C {
                    x[q] -= dot[q] * vi[q];
                }
                row[c] = x;
            }
        }
    }
    let mut r = [[[T::ZERO; C]; D]; D];
    for (i, row) in rows_mut::<C, T, D>(a).take(D).enumerate() {
        for (c, x) in row.iter().enumerate().skip(i) {
            r[c][i] = *x;
        }
    }
    r
}

/// The rows of `D` lane vectors of `a` (a trailing partial row left out).
#[inline(always)]
fn rows_mut<const C: usize, T: KernelScalar, const D: usize>(
    a: &mut [[T; C]],
) -> impl Iterator<Item = &mut Lanes<C, T, D>> {
    a.chunks_exact_mut(D)
        .filter_map(|row| <&mut Lanes<C, T, D>>::try_from(row).ok())
}

#[inline(always)]
fn lanes_map_bool<const W: usize>(f: impl Fn(usize) -> bool) -> [bool; W] {
    let mut out = [false; W];
    for (l, o) in out.iter_mut().enumerate() {
        *o = f(l);
    }
    out
}

/// `singular_values_pass` of the fixed-size kernel (`P <= D`): the column norms (into
/// `norms`) after one-sided Jacobi, in place, on the `D x P` matrix of rows `O..O + D` of
/// the `P` columns of `x`; per lane whether Jacobi converged.
#[allow(
    clippy::indexing_slicing,
    reason = "columns `< P` of a `[_; P]` array, rows `O..O + D` of `[_; R]` columns \
              (`O + D <= R`: the caller's `K + D = N` or `0 + D = D`)"
)]
fn fixed_singular_values<
    const W: usize,
    T: KernelScalar,
    const R: usize,
    const O: usize,
    const D: usize,
    const P: usize,
>(
    x: &mut [Lanes<W, T, R>; P],
    norms: &mut [[T; W]; P],
    max_sweeps: usize,
) -> [Result<(), RankError>; W] {
    let converged = fixed_jacobi::<W, T, R, O, D, P>(x, max_sweeps);
    for (s, c) in norms.iter_mut().zip(x.iter()) {
        let c = &c[O..O + D];
        let n2 = lanes_dot(c, c);
        for (s, n2) in s.iter_mut().zip(n2) {
            *s = n2.sqrt();
        }
    }
    converged
}

/// `LaneRank::jacobi` on rows `O..O + D` of the `P` columns of `x`.
#[allow(
    clippy::indexing_slicing,
    reason = "lanes `l < W`, columns `i < j < P` of a `[_; P]` array, rows `O..O + D` of \
              `[_; R]` columns (`O + D <= R`, from `fixed_singular_values`)"
)]
fn fixed_jacobi<
    const W: usize,
    T: KernelScalar,
    const R: usize,
    const O: usize,
    const D: usize,
    const P: usize,
>(
    x: &mut [Lanes<W, T, R>; P],
    max_sweeps: usize,
) -> [Result<(), RankError>; W] {
    let eps = T::from_f64(JACOBI_COSINE * T::EPSILON / f64::EPSILON);
    let mut norms = [[T::ZERO; W]; P];
    for (a, c) in norms.iter_mut().zip(x.iter()) {
        *a = lanes_dot(&c[O..O + D], &c[O..O + D]);
    }
    let mut rotated = true;
    for sweep in 0..max_sweeps {
        if sweep > 0 {
            for (a, c) in norms.iter_mut().zip(x.iter()) {
                *a = lanes_dot(&c[O..O + D], &c[O..O + D]);
            }
        }
        rotated = false;
        for i in 0..P {
            for j in i + 1..P {
                let (lo, hi) = x.split_at_mut(j);
                let (ci, cj) = (&mut lo[i][O..O + D], &mut hi[0][O..O + D]);
                let (lo, hi) = norms.split_at_mut(j);
                rotated |= jacobi_pair_masked(ci, cj, &mut lo[i], &mut hi[0], eps);
            }
        }
        if !rotated {
            break;
        }
    }
    if !rotated {
        return [Ok(()); W];
    }
    let columns: Vec<&[[T; W]]> = x.iter().map(|c| &c[O..O + D]).collect();
    jacobi_residuals(&columns, eps, max_sweeps)
}

#[cfg(test)]
#[allow(
    clippy::indexing_slicing,
    reason = "test reference on well-formed input"
)]
/// An independent reference: `(d, singular values, normal residual)` from nalgebra's
/// SVD of `C` (the projector `P` onto `ker C`) and of `P F`.
pub(crate) fn reference(n: usize, fields: &[f64], jac: &[f64], ct: f64) -> (usize, Vec<f64>, f64) {
    let (k, p) = (jac.len() / n, fields.len() / n);
    let f = nalgebra::DMatrix::from_column_slice(n, p, fields);
    let mut proj = nalgebra::DMatrix::<f64>::identity(n, n);
    let mut r = 0;
    if k > 0 {
        let svd = nalgebra::DMatrix::from_row_slice(k, n, jac).svd(false, true);
        let Some(v_t) = svd.v_t else {
            return (n, Vec::new(), f64::NAN);
        };
        let s_max = svd.singular_values.max();
        for (i, s) in svd.singular_values.iter().enumerate() {
            if *s > ct * s_max {
                let row = v_t.row(i);
                proj -= row.transpose() * row;
                r += 1;
            }
        }
    }
    let d = n - r;
    let pf = &proj * &f;
    let mut sv: Vec<f64> = pf.singular_values().iter().copied().collect();
    sv.truncate(d.min(p));
    sv.resize(d, 0.0);
    (d, sv, (&f - &pf).norm() / f.norm())
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::DMatrix;
    use rand::{Rng, SeedableRng, rngs::StdRng};

    fn random(rng: &mut StdRng, len: usize) -> Vec<f64> {
        (0..len).map(|_| rng.random_range(-1.0..1.0)).collect()
    }

    #[test]
    fn verdicts_follow_the_equilibrated_margin_and_scale_with_the_precision() {
        use crate::double_double::DoubleDouble;
        // Columns e1, e2 and e1 + m e3 in R^3: equilibrated margin ~ m / 2.
        let opts = RankOptions::default();
        let mut ws = RankWorkspace::default();
        let mut wide = RankWorkspace::<DoubleDouble>::default();
        for (m, f64_verdict) in [
            (1e-3, RankVerdict::Full),
            (1e-11, RankVerdict::Ambiguous),
            (1e-16, RankVerdict::Deficient),
        ] {
            let fields = [1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 1.0, 0.0, m];
            let r = ws.rank(3, &fields, &[], &opts).expect("converges");
            assert_eq!(r.verdict, f64_verdict, "{m}");
            // Exactly representable data: both precisions agree on the margin, and
            // double-double, whose tolerance is 2^-52 times smaller, decides full.
            let dd: Vec<DoubleDouble> = fields.iter().map(|&x| DoubleDouble::from(x)).collect();
            let w = wide.rank(3, &dd, &[], &opts).expect("converges");
            assert_eq!(w.verdict, RankVerdict::Full, "{m}");
            assert!(
                (w.margin_equilibrated / r.margin_equilibrated - 1.0).abs() < 1e-6,
                "{m}"
            );
            assert!((w.margin_equilibrated - m / 2.0).abs() < 1e-3 * m, "{m}");
        }
    }

    #[test]
    fn singular_values_match_nalgebra() {
        let mut rng = StdRng::seed_from_u64(7);
        let mut ws = RankWorkspace::default();
        for (n, p) in [(3, 3), (5, 2), (5, 9), (8, 8), (12, 20)] {
            let fields = random(&mut rng, n * p);
            let r = ws
                .rank(n, &fields, &[], &RankOptions::default())
                .expect("converges");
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
    fn kernel_matches_reference_and_every_lane_equals_the_point_alone() {
        let mut rng = StdRng::seed_from_u64(11);
        let opts = RankOptions::default();
        let mut alone = RankWorkspace::default();
        // (n, k, p): the built-ins' shapes, d = 0, more constraints than dimensions.
        for (n, k, p) in [
            (6, 3, 3),
            (8, 3, 13),
            (12, 7, 14),
            (18, 12, 2),
            (3, 1, 4),
            (5, 5, 2),
            (4, 6, 3),
            (7, 0, 4),
        ] {
            let problems: Vec<(Vec<f64>, Vec<f64>)> = (0..32)
                .map(|_| (random(&mut rng, k * n), random(&mut rng, p * n)))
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
                assert!(ok[l], "{n} {k} {p}");
                let single = alone.rank(n, f, jac, &opts);
                assert_eq!(lanes.summaries[l], single);
                lanes.singular_values_into(l, &mut sv);
                assert_eq!(sv.as_slice(), alone.singular_values());
                let single = single.expect("converges");
                let (d, reference_sv, normal) = reference(n, f, jac, opts.constraint_tolerance);
                assert_eq!(single.tangent_dimension, d, "{n} {k} {p}");
                let s_max = reference_sv.first().copied().unwrap_or(0.0);
                for (x, y) in sv.iter().zip(&reference_sv) {
                    assert!((x - y).abs() < 1e-12 * s_max, "{n} {k} {p}: {x} vs {y}");
                }
                if d > 0 {
                    let margin = reference_sv[d - 1] / s_max;
                    assert!((single.margin - margin).abs() < 1e-10, "{n} {k} {p}");
                    assert_eq!(single.rank, d.min(p), "{n} {k} {p}");
                }
                assert!(
                    (single.normal_residual - normal).abs() < 1e-12,
                    "{n} {k} {p}"
                );
            }
        }
    }

    /// Both kernels on the same loaded lanes: the fixed-size one must run (`true`) and
    /// give the general one's summaries and singular values bit for bit (the same
    /// operations in the same order, so no tolerance is needed; verdicts, ranks and
    /// margins included).
    fn fixed_equals_general<const W: usize>(lanes: &mut LaneRank<W>, opts: &RankOptions) {
        let mut general = lanes.clone();
        let loaded = lanes.clone();
        assert!(
            lanes.run_fixed_shape(opts),
            "{:?}",
            (lanes.n, lanes.k, lanes.p)
        );
        let fixed = lanes.summaries.clone();
        let mut fixed_sv = Vec::new();
        let mut general_sv = Vec::new();
        assert_eq!(general.run_general(opts), [true; W]);
        // Debug prints every f64 exactly (shortest round trip), NaN included.
        assert_eq!(format!("{fixed:?}"), format!("{:?}", general.summaries));
        for l in 0..W {
            lanes.singular_values_into(l, &mut fixed_sv);
            general.singular_values_into(l, &mut general_sv);
            assert_eq!(format!("{fixed_sv:?}"), format!("{general_sv:?}"));
        }
        // Read straight into the fixed kernel's arrays: the same results again.
        let mut direct = LaneRank::<W>::default();
        let ok = direct.load_and_run(
            (loaded.n, loaded.k, loaded.p),
            |o| loaded.fields[o],
            |o| loaded.cols[o],
            opts,
        );
        assert_eq!(ok, [true; W]);
        assert_eq!(format!("{:?}", direct.summaries), format!("{fixed:?}"));
        for l in 0..W {
            direct.singular_values_into(l, &mut fixed_sv);
            general.singular_values_into(l, &mut general_sv);
            assert_eq!(format!("{fixed_sv:?}"), format!("{general_sv:?}"));
        }
    }

    #[test]
    fn fixed_size_kernel_equals_the_general_one_on_every_builtin() {
        use crate::analysis::Analysis;
        use crate::builtin::{build, every_formulation, sample_seed};
        let requests = every_formulation();
        let opts = RankOptions::default();
        let mut shapes_seen = Vec::new();
        let mut verdicts_seen = Vec::new();
        for request in &requests {
            let built = build(request).expect("builds");
            let a = Analysis::lyndon(&built.symbolic, built.depth).expect("compiles");
            let n = built.symbolic.state.len();
            let (k, p) = (a.constraint_count(), a.active().len());
            if !FIXED_SHAPES.contains(&(n, k, p)) {
                continue;
            }
            shapes_seen.push((n, k, p));
            // 64 seeded samples: two groups of 32 lanes.
            let evaluated: Vec<(Vec<f64>, Vec<f64>)> = (0..64u64)
                .map(|i| {
                    let q = built.sampler.sample(sample_seed(17, i)).expect("samples");
                    let (f, j, _) = a.evaluate(&q).expect("evaluates");
                    (f, j)
                })
                .collect();
            for group in evaluated.chunks_exact(32) {
                let mut lanes = LaneRank::<32>::default();
                lanes.load(
                    n,
                    k,
                    p,
                    |o| std::array::from_fn(|l| group[l].0[o]),
                    |o| std::array::from_fn(|l| group[l].1[o]),
                );
                fixed_equals_general(&mut lanes, &opts);
                verdicts_seen.extend(
                    lanes
                        .summaries
                        .iter()
                        .map(|s| s.expect("converges").verdict),
                );
            }
            // One lane (the single-point path) as well.
            let (f, j) = &evaluated[0];
            let mut one = LaneRank::<1>::default();
            one.load_point(n, f, j);
            fixed_equals_general(&mut one, &opts);
        }
        for shape in FIXED_SHAPES {
            assert!(shapes_seen.contains(&shape), "{shape:?} not exercised");
        }
        assert!(verdicts_seen.contains(&RankVerdict::Full));
    }

    #[test]
    fn fixed_size_kernel_on_random_problems_and_deficient_constraints() {
        let mut rng = StdRng::seed_from_u64(23);
        let opts = RankOptions::default();
        for (n, k, p) in FIXED_SHAPES {
            let problems: Vec<(Vec<f64>, Vec<f64>)> = (0..32)
                .map(|_| (random(&mut rng, k * n), random(&mut rng, p * n)))
                .collect();
            let mut lanes = LaneRank::<32>::default();
            let load = |lanes: &mut LaneRank<32>, problems: &[(Vec<f64>, Vec<f64>)]| {
                lanes.load(
                    n,
                    k,
                    p,
                    |o| std::array::from_fn(|l| problems[l].1[o]),
                    |o| std::array::from_fn(|l| problems[l].0[o]),
                );
            };
            load(&mut lanes, &problems);
            fixed_equals_general(&mut lanes, &opts);
            // Dependent fields: lane 1's last field is the sum of the others (deficient),
            // lane 2's that sum plus 1e-11 of a random vector (ambiguous), lane 3's fields
            // all zero, lane 4's a NaN.
            let mut special = problems.clone();
            for (lane, extra) in [(1, 0.0), (2, 1e-11)] {
                let f = &mut special[lane].1;
                for i in 0..n {
                    let sum: f64 = (0..p - 1).map(|j| f[j * n + i]).sum();
                    f[(p - 1) * n + i] = sum + extra * f[i + n].sin();
                }
            }
            special[3].1.iter_mut().for_each(|v| *v = 0.0);
            special[4].1[0] = f64::NAN;
            load(&mut lanes, &special);
            fixed_equals_general(&mut lanes, &opts);
            let verdicts: Vec<_> = lanes
                .summaries
                .iter()
                .map(|s| s.map(|s| s.verdict))
                .collect();
            assert_eq!(verdicts[1], Ok(RankVerdict::Deficient));
            assert_eq!(verdicts[2], Ok(RankVerdict::Ambiguous));
            assert_eq!(verdicts[3], Ok(RankVerdict::Deficient));
            // Lane 5's last constraint gradient repeats its first: the fixed kernel
            // declines, and `run` is the general kernel (lane 5 flagged).
            let mut deficient = problems.clone();
            let first: Vec<f64> = deficient[5].0[..n].to_vec();
            deficient[5].0[(k - 1) * n..].copy_from_slice(&first);
            load(&mut lanes, &deficient);
            assert!(!lanes.run_fixed_shape(&opts));
            let mut general = lanes.clone();
            let loaded = lanes.clone();
            let ok = lanes.run(&opts);
            assert_eq!(ok, general.run_general(&opts));
            assert!(!ok[5] && ok[4]);
            assert_eq!(lanes.summaries, general.summaries);
            // `load_and_run` falls back to the general kernel on the same data, and one
            // workspace serves fixed, declined and fixed groups in turn.
            let mut direct = LaneRank::<32>::default();
            let mut first = LaneRank::<32>::default();
            load(&mut first, &problems);
            assert_eq!(first.run(&opts), [true; 32]);
            for _ in 0..2 {
                let fixed_ok = direct.load_and_run(
                    (n, k, p),
                    |o| std::array::from_fn(|l| problems[l].1[o]),
                    |o| std::array::from_fn(|l| problems[l].0[o]),
                    &opts,
                );
                assert_eq!(fixed_ok, [true; 32]);
                assert_eq!(direct.summaries, first.summaries);
                let direct_ok =
                    direct.load_and_run((n, k, p), |o| loaded.fields[o], |o| loaded.cols[o], &opts);
                assert_eq!(direct_ok, ok);
                assert_eq!(direct.summaries, general.summaries);
            }
        }
    }

    /// One column pair per lane for the Jacobi steps: `(ci, cj)` of length 3.
    type Pair = ([f64; 3], [f64; 3]);

    /// The pairs of every kind a lane's Jacobi step meets: rotated (random, equal norms
    /// so `zeta = 0`, a rounding-level column so `|zeta| > 1e100`, a cosine just above
    /// the threshold) and kept (orthogonal, a zero column, a cosine just below the
    /// threshold, NaN).
    fn pair_kinds(rng: &mut StdRng) -> Vec<(Pair, bool)> {
        let r =
            |rng: &mut StdRng| -> [f64; 3] { std::array::from_fn(|_| rng.random_range(-1.0..1.0)) };
        let cosine = |c: f64| ([1.0, 0.0, 0.0], [c, 1.0, 0.0]);
        vec![
            ((r(rng), r(rng)), true),
            (([1.0, 1.0, 0.0], [1.0, 0.0, 1.0]), true),
            (([1.0, 1e-120, 0.0], [1e-130, 0.0, 0.0]), true),
            (cosine(2.0 * JACOBI_COSINE), true),
            (([1.0, 2.0, 0.0], [-2.0, 1.0, 3.0]), false),
            (([0.0; 3], r(rng)), false),
            (cosine(0.5 * JACOBI_COSINE), false),
            (([f64::NAN, 1.0, 0.0], r(rng)), false),
        ]
    }

    /// [`jacobi_pair_masked`] on `W` lanes against each lane alone and against
    /// [`jacobi_pair`] on the same lanes: columns, squared norms and whether it rotated,
    /// bit for bit.
    fn pair_lanes_equal_alone<const W: usize>(pairs: &[(Pair, bool)]) {
        let eps = JACOBI_COSINE;
        let mut ci: [[f64; W]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|l| pairs[l].0.0[i]));
        let mut cj: [[f64; W]; 3] =
            std::array::from_fn(|i| std::array::from_fn(|l| pairs[l].0.1[i]));
        let mut a = lanes_dot(&ci, &ci);
        let mut b = lanes_dot(&cj, &cj);
        let (mut pi, mut pj) = (ci, cj);
        let plain = jacobi_pair(&mut pi, &mut pj, &a, &b, eps);
        let any = jacobi_pair_masked(&mut ci, &mut cj, &mut a, &mut b, eps);
        let all_bits = |x: &[[f64; W]]| x.iter().flatten().map(|v| v.to_bits()).collect::<Vec<_>>();
        assert_eq!(plain.is_some(), any);
        assert_eq!(all_bits(&pi), all_bits(&ci));
        assert_eq!(all_bits(&pj), all_bits(&cj));
        if let Some((na, nb)) = plain {
            assert_eq!(all_bits(&[na, nb]), all_bits(&[a, b]));
        }
        let mut rotated_alone = false;
        for (l, ((pi, pj), rotates)) in pairs.iter().enumerate().take(W) {
            let mut si = pi.map(|v| [v]);
            let mut sj = pj.map(|v| [v]);
            let mut sa = lanes_dot(&si, &si);
            let mut sb = lanes_dot(&sj, &sj);
            let (sa0, sb0) = (sa, sb);
            let rotated = jacobi_pair_masked(&mut si, &mut sj, &mut sa, &mut sb, eps);
            assert_eq!(rotated, *rotates, "lane {l}");
            rotated_alone |= rotated;
            let bits = |x: &[[f64; 1]]| x.iter().map(|v| v[0].to_bits()).collect::<Vec<_>>();
            let lane = |x: &[[f64; W]; 3]| x.iter().map(|v| v[l].to_bits()).collect::<Vec<_>>();
            assert_eq!(lane(&ci), bits(&si), "lane {l}");
            assert_eq!(lane(&cj), bits(&sj), "lane {l}");
            assert_eq!(
                (a[l].to_bits(), b[l].to_bits()),
                (sa[0].to_bits(), sb[0].to_bits())
            );
            if !rotated {
                // A kept lane is untouched, norms included.
                assert_eq!(bits(&si), pi.map(f64::to_bits).to_vec(), "lane {l}");
                assert_eq!(
                    (sa[0].to_bits(), sb[0].to_bits()),
                    (sa0[0].to_bits(), sb0[0].to_bits())
                );
            }
        }
        assert_eq!(any, rotated_alone);
    }

    #[test]
    fn jacobi_lanes_mixing_rotated_and_kept_pairs_equal_each_lane_alone() {
        let mut rng = StdRng::seed_from_u64(31);
        let kinds = pair_kinds(&mut rng);
        let (rotating, kept): (Vec<_>, Vec<_>) = kinds.iter().partition(|(_, r)| *r);
        let rotating: Vec<(Pair, bool)> = rotating.into_iter().copied().collect();
        let kept: Vec<(Pair, bool)> = kept.into_iter().copied().collect();
        // Every lane rotates (the all-lanes path), none does, and mixed lanes in every
        // order and width (the per-lane select).
        pair_lanes_equal_alone::<4>(&rotating);
        pair_lanes_equal_alone::<4>(&kept);
        for shift in 0..kinds.len() {
            let mut mixed = kinds.clone();
            mixed.rotate_left(shift);
            pair_lanes_equal_alone::<8>(&mixed);
            pair_lanes_equal_alone::<2>(&mixed);
            pair_lanes_equal_alone::<3>(&mixed[1..]);
        }
        for _ in 0..50 {
            let mut mixed = kinds.clone();
            for i in (1..mixed.len()).rev() {
                mixed.swap(i, rng.random_range(0..=i));
            }
            pair_lanes_equal_alone::<8>(&mixed);
        }
    }

    #[test]
    fn kernel_lanes_that_converge_at_different_sweeps_equal_each_point_alone() {
        // Per shape, lanes of five kinds side by side: random fields (several sweeps),
        // fields already orthogonal (no rotation: e_j scaled in the unconstrained shape,
        // the constraints' rows zero elsewhere), two fields of equal norm (`zeta = 0`),
        // a field at rounding level beside the others (`|zeta| > 1e100`), and zero
        // fields; so pairs rotate in some lanes and not in others, sweep by sweep, in
        // both kernels (`(6, 3, 3)` is the fixed one).
        let mut rng = StdRng::seed_from_u64(37);
        let opts = RankOptions::default();
        let mut alone = RankWorkspace::default();
        for (n, k, p) in [(6, 3, 3), (8, 3, 13), (12, 7, 14), (3, 0, 3), (7, 0, 4)] {
            let problems: Vec<(Vec<f64>, Vec<f64>)> = (0..32)
                .map(|l| {
                    // Constraints on the last k coordinates (unit gradients) or random.
                    let jac = if l % 2 == 0 {
                        random(&mut rng, k * n)
                    } else {
                        let mut j = vec![0.0; k * n];
                        for r in 0..k {
                            j[r * n + n - k + r] = 1.0 + r as f64;
                        }
                        j
                    };
                    let mut f = random(&mut rng, p * n);
                    let d = n - k;
                    match l % 5 {
                        1 => {
                            f.iter_mut().for_each(|v| *v = 0.0);
                            for j in 0..p.min(d) {
                                f[j * n + j] = 1.0 + j as f64;
                            }
                        }
                        2 => {
                            // Fields 0 and 1 of equal norm, not orthogonal.
                            let (f0, f1) = f.split_at_mut(n);
                            f1[..n].copy_from_slice(f0);
                            f1.swap(0, 1);
                        }
                        3 => f[n..2 * n].iter_mut().for_each(|v| *v *= 1e-140),
                        4 => f.iter_mut().for_each(|v| *v = 0.0),
                        _ => {}
                    }
                    (jac, f)
                })
                .collect();
            let field = |o: usize| std::array::from_fn(|l| problems[l].1[o]);
            let jacobian = |o: usize| std::array::from_fn(|l| problems[l].0[o]);
            let mut lanes = LaneRank::<32>::default();
            lanes.load(n, k, p, field, jacobian);
            let ok = lanes.run(&opts);
            let mut direct = LaneRank::<32>::default();
            let direct_ok = direct.load_and_run((n, k, p), field, jacobian, &opts);
            assert_eq!(direct_ok, ok, "{n} {k} {p}");
            assert_eq!(
                format!("{:?}", direct.summaries),
                format!("{:?}", lanes.summaries)
            );
            let (mut sv, mut direct_sv) = (Vec::new(), Vec::new());
            for (l, (jac, f)) in problems.iter().enumerate() {
                if !ok[l] {
                    continue;
                }
                let single = alone.rank(n, f, jac, &opts);
                // Debug prints every f64 exactly (shortest round trip), NaN included.
                assert_eq!(
                    format!("{:?}", lanes.summaries[l]),
                    format!("{single:?}"),
                    "{n} {k} {p} lane {l}"
                );
                lanes.singular_values_into(l, &mut sv);
                direct.singular_values_into(l, &mut direct_sv);
                assert_eq!(format!("{sv:?}"), format!("{:?}", alone.singular_values()));
                assert_eq!(format!("{direct_sv:?}"), format!("{sv:?}"));
            }
            assert!(
                ok.iter().filter(|o| **o).count() >= 16,
                "{n} {k} {p}: {ok:?}"
            );
        }
    }

    #[test]
    fn rank_deficient_constraints_stop_at_their_rank_or_are_flagged() {
        // The sphere's constraint written twice next to one written once: in one group
        // lane 0 is flagged (its rank 1 is reached before lane 1's rank 2), alone it
        // gets its own rank.
        let deficient = [0.0, 0.0, 2.0, 0.0, 0.0, 4.0];
        let full = [0.0, 0.0, 2.0, 1.0, 0.0, 0.0];
        let fields = [1.0, 0.0, 0.0, 1.0, 1.0, 0.0];
        let opts = RankOptions::default();
        let mut lanes = LaneRank::<2>::default();
        lanes.load(3, 2, 2, |o| [fields[o]; 2], |o| [deficient[o], full[o]]);
        assert_eq!(lanes.run(&opts), [false, true]);
        let mut ws = RankWorkspace::default();
        assert_eq!(lanes.summaries[1], ws.rank(3, &fields, &full, &opts));
        let r = ws.rank(3, &fields, &deficient, &opts).expect("converges");
        assert_eq!((r.tangent_dimension, r.rank), (2, 2));
        // Both lanes deficient: the group stops at their common rank, none flagged.
        lanes.load(3, 2, 2, |o| [fields[o]; 2], |o| [deficient[o]; 2]);
        assert_eq!(lanes.run(&opts), [true, true]);
        assert_eq!(lanes.summaries[0], Ok(r));
        // Tiny margins survive (no Gram matrix): diag(1, 1e-12, 1) in the plane x3 = 0
        // of R^4 minus one constraint. Scaled to unit columns the fields are orthonormal:
        // full rank, equilibrated margin 1; a column at the zero floor stays zero.
        let jac = [0.0, 0.0, 0.0, 3.0];
        let mut fields = [1.0, 0.0, 0.0, 0.0, 0.0, 1e-12, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0];
        let r = ws.rank(4, &fields, &jac, &opts).expect("converges");
        assert_eq!((r.tangent_dimension, r.rank), (3, 3));
        assert_eq!(r.verdict, RankVerdict::Full);
        assert!((r.margin - 1e-12).abs() < 1e-26, "{}", r.margin);
        assert!((r.margin_equilibrated - 1.0).abs() < 1e-15);
        fields[5] = 1e-14;
        let r = ws.rank(4, &fields, &jac, &opts).expect("converges");
        assert_eq!(
            (r.rank, r.margin_equilibrated, r.verdict),
            (2, 0.0, RankVerdict::Deficient)
        );
    }

    #[test]
    fn tangent_basis_of_a_sphere_and_rank_deficient_constraints() {
        // S^2 at (0, 0, 1) with the constraint written twice: still a 2-dim tangent space.
        let jac = [0.0, 0.0, 2.0, 0.0, 0.0, 4.0];
        let fields = [1.0, 0.0, 0.0, 1.0, 1.0, 0.0];
        let mut ws = RankWorkspace::default();
        let r = ws
            .rank(3, &fields, &jac, &RankOptions::default())
            .expect("converges");
        assert_eq!((r.tangent_dimension, r.rank), (2, 2));
        // Exact orthonormal projection: normal part exactly 0.
        assert!(r.normal_residual < 1e-15);
        let s = ws.singular_values();
        // e1 and e1 + e2: singular values sqrt((3 +- sqrt 5) / 2), rounding only.
        assert!((s[0] - ((3.0 + 5f64.sqrt()) / 2.0).sqrt()).abs() < 1e-14);
        assert!((s[1] - ((3.0 - 5f64.sqrt()) / 2.0).sqrt()).abs() < 1e-14);
    }

    #[test]
    fn tangent_coordinates_at_a_zero_head_do_not_depend_on_the_dimension() {
        // The gradient e2 has head entry +0.0 (and -0.0): alpha = +1, v = e2 - e1, so H
        // swaps e1 and e2 and the field (a0, a1, a2, ..) has coordinates (a0, a2, ..)
        // exactly, in every dimension (the rule does not depend on n).
        let mut ws = RankWorkspace::default();
        for head in [0.0, -0.0] {
            for n in 2..=20 {
                let mut jac = vec![0.0; n];
                jac[0] = head;
                jac[1] = 1.0;
                let field: Vec<f64> = (0..n).map(|i| 1.0 + i as f64).collect();
                let (d, residual) =
                    ws.tangent_coordinates(n, &field, &jac, &RankOptions::default());
                assert_eq!(d, n - 1);
                let expected: Vec<f64> = field
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i != 1)
                    .map(|(_, a)| *a)
                    .collect();
                assert_eq!(
                    ws.coordinates(),
                    expected.as_slice(),
                    "n = {n}, head {head}"
                );
                let total: f64 = field.iter().map(|a| a * a).sum();
                assert_eq!(residual, (4.0 / total).sqrt(), "n = {n}");
            }
        }
    }

    /// The fewest sweeps with which `rank` converges, with its result.
    fn sweeps_needed(n: usize, fields: &[f64]) -> (usize, RankSummary) {
        let mut ws = RankWorkspace::default();
        for max_sweeps in 0..=DEFAULT_MAX_SWEEPS {
            let options = RankOptions {
                max_sweeps,
                ..RankOptions::default()
            };
            if let Ok(r) = ws.rank(n, fields, &[], &options) {
                return (max_sweeps, r);
            }
        }
        panic!("no convergence in {DEFAULT_MAX_SWEEPS} sweeps");
    }

    #[test]
    fn slow_jacobi_converges_and_a_sweep_limit_is_a_typed_error() {
        let mut rng = StdRng::seed_from_u64(3);
        // A random 30 x 30 matrix (7 sweeps), and U diag(10^(-i/2)) V^T of 18 x 18 with
        // random orthogonal U, V (singular values graded over 8.5 orders of magnitude
        // behind mixed columns: 13 sweeps), every sweep needed.
        let random30 = random(&mut rng, 900);
        let orthogonal = |rng: &mut StdRng| DMatrix::from_vec(18, 18, random(rng, 324)).qr().q();
        let (u, v) = (orthogonal(&mut rng), orthogonal(&mut rng));
        let sigma = nalgebra::DVector::from_fn(18, |i, _| 10f64.powf(-0.5 * i as f64));
        let graded = (u * DMatrix::from_diagonal(&sigma) * v.transpose())
            .as_slice()
            .to_vec();
        let mut ws = RankWorkspace::default();
        for (n, fields, slow) in [(30, &random30, 5), (18, &graded, 10)] {
            let (needed, summary) = sweeps_needed(n, fields);
            assert!(needed >= slow, "{n}: {needed} sweeps");
            // The default limit converges to the same result, against nalgebra.
            let full = ws.rank(n, fields, &[], &RankOptions::default());
            assert_eq!(full, Ok(summary));
            let m = DMatrix::from_column_slice(n, n, fields);
            let reference = m.singular_values();
            for (a, b) in ws.singular_values().iter().zip(reference.iter()) {
                assert!((a - b).abs() < 1e-12 * reference[0], "{n}: {a} vs {b}");
            }
            // One sweep fewer: the error names the limit and the residual cosine.
            let options = RankOptions {
                max_sweeps: needed - 1,
                ..RankOptions::default()
            };
            match ws.rank(n, fields, &[], &options) {
                Err(RankError::NotConverged {
                    sweeps,
                    off_diagonal,
                }) => {
                    assert_eq!(sweeps, needed - 1);
                    assert!(off_diagonal > JACOBI_COSINE && off_diagonal <= 1.0);
                }
                other => panic!("{n}: {other:?}"),
            }
        }
        // In a group, only the lane that needs more sweeps fails: three orthogonal
        // problems (no sweep needed) beside the random 30 x 30 one.
        let options = RankOptions {
            max_sweeps: 2,
            ..RankOptions::default()
        };
        let eye: Vec<f64> = (0..900)
            .map(|o| {
                if o % 31 == 0 {
                    1.0 + (o / 31) as f64
                } else {
                    0.0
                }
            })
            .collect();
        let mut lanes = LaneRank::<4>::default();
        lanes.load(
            30,
            0,
            30,
            |o| [eye[o], random30[o], eye[o], eye[o]],
            |_| [0.0; 4],
        );
        assert_eq!(lanes.run(&options), [true; 4]);
        let alone = ws.rank(30, &eye, &[], &options);
        assert!(alone.is_ok());
        assert_eq!(lanes.summaries[0], alone);
        assert_eq!(lanes.summaries[1], ws.rank(30, &random30, &[], &options));
        assert!(matches!(
            lanes.summaries[1],
            Err(RankError::NotConverged { sweeps: 2, .. })
        ));
    }
}
