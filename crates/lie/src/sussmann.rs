//! Sussmann's sufficient condition for small-time local controllability at an
//! equilibrium (Section 4.3; Sussmann 1987).
//!
//! A bracket is *bad* when its degree in the drift `f` is odd and its degree in every
//! `g_i` is even, *good* otherwise. The check here is the strong form: every bad bracket
//! (of the Lyndon basis, which spans every bracket of its multi-degree) evaluated at
//! `q0` lies in the span of the good brackets of strictly lower length. With the
//! accessibility rank condition this implies Sussmann's condition (which only asks it of
//! the symmetrised sum over permutations of the `g_i`).
//!
//! Truncation is made rigorous as follows: let `L*` be the first length at which the good
//! brackets of length `<= L*` span `T_{q0} Q`. Every bad bracket of length `> L*` is then
//! automatically a combination of good brackets of lower length, so only bad brackets of
//! length `<= L*` need checking. The verdict is "sufficient condition holds" when `L*`
//! exists within the depth and every bad bracket of length `<= L*` is neutralised;
//! otherwise "not shown" (the condition is sufficient, not necessary).

use crate::analysis::{Analysis, AnalysisError};
use crate::basis::{BracketTerm, lyndon_basis};
use crate::field::SymbolicSystem;
use crate::rank::{RankOptions, RankWorkspace};
use serde::Serialize;

/// One bad bracket and whether it is neutralised.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BadBracket {
    /// The bracket, `[g1,[g1,f]]`.
    pub label: String,
    /// Its length (number of fields).
    pub length: usize,
    /// Degree in `f`.
    pub drift_degree: usize,
    /// Degrees in `g_i`.
    pub control_degrees: Vec<usize>,
    /// `|B(q0)|` in `T_{q0} Q`.
    pub norm: f64,
    /// Distance from `B(q0)` to the span of the good brackets of lower length, relative
    /// to the scale of all brackets at `q0`.
    pub residual: f64,
    /// Whether it lies in that span (to the rank tolerance).
    pub neutralised: bool,
    /// Why: `"zero at q0"`, `"in the span of lower good brackets"`, `"beyond L*"`, or
    /// `"NOT in the span of lower good brackets"`.
    pub reason: String,
}

/// The verdict.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// Sussmann's sufficient condition holds: the system is STLC at `q0`.
    #[serde(rename = "sufficient condition holds")]
    Holds,
    /// The condition could not be shown (to this depth); STLC is not decided.
    #[serde(rename = "not shown")]
    NotShown,
}

impl std::fmt::Display for Verdict {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Verdict::Holds => "sufficient condition holds",
            Verdict::NotShown => "not shown",
        })
    }
}

/// The report of Sussmann's check.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SussmannReport {
    /// The depth searched (nested brackets).
    pub depth: usize,
    /// `dim Q`.
    pub dimension: usize,
    /// `|f(q0)|`.
    pub drift_norm: f64,
    /// The rank of all brackets up to the depth at `q0` (accessibility rank).
    pub accessibility_rank: usize,
    /// The rank of the good brackets up to the depth.
    pub good_rank: usize,
    /// `L*`: the first length at which the good brackets span `T_{q0} Q`.
    pub spanning_length: Option<usize>,
    /// The good brackets that first reach each new dimension (a spanning choice).
    pub spanning_good: Vec<String>,
    /// Every bad bracket up to the depth.
    pub bad: Vec<BadBracket>,
    /// The verdict.
    pub verdict: Verdict,
    /// One line saying why.
    pub explanation: String,
}

/// Sussmann's check for `system` at the equilibrium `q0` with brackets up to `depth`.
///
/// ```
/// use chaplygin_expr::parse::parse;
/// use chaplygin_lie::{field::SymbolicSystem, rank::RankOptions};
/// use chaplygin_lie::sussmann::{sussmann, Verdict};
/// // x1' = u, x2' = x1^2 at the origin: the bad bracket [g1,[g1,f]] = (0, 2) is not
/// // neutralised, so the condition is not shown (the system is indeed not STLC).
/// let p = |t: &str| parse(t).unwrap();
/// let s = SymbolicSystem {
///     name: "x2' = x1^2".into(), state: vec!["x1".into(), "x2".into()],
///     drift: Some(vec![p("0"), p("x1^2")]), controls: vec![vec![p("1"), p("0")]],
///     constraints: vec![], dimension: 2, parameters: vec![],
/// };
/// let r = sussmann(&s, &[0.0, 0.0], 2, &RankOptions::default()).unwrap();
/// assert_eq!(r.verdict, Verdict::NotShown);
/// assert_eq!(r.bad.iter().find(|b| !b.neutralised).unwrap().label, "[g1,[g1,f]]");
/// ```
pub fn sussmann(
    system: &SymbolicSystem,
    q0: &[f64],
    depth: usize,
    options: &RankOptions,
) -> Result<SussmannReport, AnalysisError> {
    let analysis = Analysis::new(system, lyndon_basis(system, depth))?;
    // On Q to 1e-9: a configuration typed with ~10 significant digits.
    analysis.check_on_manifold(q0, 1e-9)?;
    let (values, jac, _) = analysis.evaluate(q0)?;
    let n = system.state.len();
    let brackets = analysis.brackets();
    if let Some(slot) = values
        .chunks(n.max(1))
        .position(|v| v.iter().any(|x| !x.is_finite()))
    {
        let bracket = analysis
            .active()
            .get(slot)
            .and_then(|&i| brackets.get(i))
            .map_or_else(|| format!("#{slot}"), |b| b.label.clone());
        return Err(AnalysisError::NotFinite { bracket });
    }
    let mut ws = RankWorkspace::default();
    let (d, _) = ws.tangent_coordinates(n, &values, &jac, options);
    let coords: Vec<Vec<f64>> = ws
        .coordinates()
        .chunks(d.max(1))
        .map(<[f64]>::to_vec)
        .collect();
    // Tangent vector of every bracket (zero for identically zero ones).
    let mut vec_of = vec![vec![0.0; d]; brackets.len()];
    for (slot, &i) in analysis.active().iter().enumerate() {
        if let (Some(c), Some(v)) = (coords.get(slot), vec_of.get_mut(i)) {
            v.clone_from(c);
        }
    }
    let norm = |v: &[f64]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let scale = vec_of.iter().map(|v| norm(v)).fold(0.0, f64::max);
    let drift_norm = brackets
        .iter()
        .zip(&vec_of)
        .find(|(b, _)| b.drift_degree == 1 && b.length == 1)
        .map_or(0.0, |(_, v)| norm(v));
    let tol = options.tolerance * scale.max(f64::MIN_POSITIVE);
    if drift_norm > tol.max(1e-12) {
        return Err(AnalysisError::NotEquilibrium {
            residual: drift_norm,
            tolerance: tol.max(1e-12),
        });
    }
    // Orthonormal basis of the good brackets of length < L (Gram-Schmidt, twice).
    let mut good_basis: Vec<Vec<f64>> = Vec::new();
    let mut all_basis: Vec<Vec<f64>> = Vec::new();
    let residual_of = |basis: &[Vec<f64>], v: &[f64]| -> Vec<f64> {
        let mut r = v.to_vec();
        for _ in 0..2 {
            for b in basis {
                let dot: f64 = b.iter().zip(&r).map(|(x, y)| x * y).sum();
                for (ri, bi) in r.iter_mut().zip(b) {
                    *ri -= dot * bi;
                }
            }
        }
        r
    };
    let try_add = |basis: &mut Vec<Vec<f64>>, v: &[f64]| -> bool {
        if basis.len() >= d {
            return false;
        }
        let r = residual_of(basis, v);
        let nr = norm(&r);
        if nr > tol {
            basis.push(r.iter().map(|x| x / nr).collect());
            true
        } else {
            false
        }
    };
    let mut bad = Vec::new();
    let mut spanning_length = None;
    let mut spanning_good = Vec::new();
    for length in 1..=depth + 1 {
        let at_length: Vec<(&BracketTerm, &Vec<f64>)> = brackets
            .iter()
            .zip(&vec_of)
            .filter(|(b, _)| b.length == length)
            .collect();
        for &(b, v) in &at_length {
            if !b.is_bad() {
                continue;
            }
            let nv = norm(v);
            let res = norm(&residual_of(&good_basis, v));
            let (neutralised, reason) = if spanning_length.is_some() {
                (true, "beyond L*: lower good brackets span T_q Q")
            } else if nv <= tol {
                (true, "zero at q0")
            } else if res <= tol {
                (true, "in the span of lower good brackets")
            } else {
                (false, "NOT in the span of lower good brackets")
            };
            bad.push(BadBracket {
                label: b.label.clone(),
                length,
                drift_degree: b.drift_degree,
                control_degrees: b.control_degrees.clone(),
                norm: nv,
                residual: res / scale.max(f64::MIN_POSITIVE),
                neutralised,
                reason: reason.into(),
            });
        }
        for &(b, v) in &at_length {
            if !b.is_bad() && try_add(&mut good_basis, v) {
                spanning_good.push(b.label.clone());
            }
            try_add(&mut all_basis, v);
        }
        if spanning_length.is_none() && good_basis.len() == d {
            spanning_length = Some(length);
        }
    }
    let failed = bad.iter().find(|b| !b.neutralised);
    let (verdict, explanation) = match (spanning_length, failed) {
        (_, Some(b)) => (
            Verdict::NotShown,
            format!(
                "bad bracket {} (|B| = {:.3e}) is not in the span of the good brackets of lower degree",
                b.label, b.norm
            ),
        ),
        (None, None) => (
            Verdict::NotShown,
            format!(
                "the good brackets up to depth {depth} span only {} of {d} dimensions",
                good_basis.len()
            ),
        ),
        (Some(l), None) => (
            Verdict::Holds,
            format!(
                "good brackets up to length {l} span T_q Q (dim {d}) and every bad bracket of length <= {l} is neutralised"
            ),
        ),
    };
    Ok(SussmannReport {
        depth,
        dimension: system.dimension,
        drift_norm,
        accessibility_rank: all_basis.len(),
        good_rank: good_basis.len(),
        spanning_length,
        spanning_good,
        bad,
        verdict,
        explanation,
    })
}
