//! Enumeration of Lie brackets up to a depth: the Lyndon basis of the free Lie algebra on
//! the fields `g1 < ... < gm < f`, each bracket with its degree in `f` and in every `g_i`.
//!
//! A Lyndon word `w` of length at least 2 has the standard factorisation `w = uv` with `v`
//! its longest proper Lyndon suffix, and its bracket is `[P(u), P(v)]`. The brackets of
//! the Lyndon words of length `<= K + 1` are a basis of the free Lie algebra truncated at
//! that length: none is repeated and none is a combination of the others by antisymmetry
//! or the Jacobi identity. "Depth" counts the nested brackets: depth 0 is the fields
//! themselves, depth 1 adds `[g1, g2]`, depth 3 reaches `[g2, [f, [g1, f]]]` (Section 4.3).

use crate::field::{Brackets, SymbolicSystem, bracket};
use chaplygin_expr::Expr;
use std::collections::HashMap;
use thiserror::Error;

/// One bracket of the basis with its symbolic value.
#[derive(Debug, Clone)]
pub struct BracketTerm {
    /// The word over the alphabet (letter indices).
    pub word: Vec<usize>,
    /// The bracket as text, `[g1,[g1,g2]]`.
    pub label: String,
    /// The number of letters (depth + 1).
    pub length: usize,
    /// Degree in the drift `f` (0 for a driftless system).
    pub drift_degree: usize,
    /// Degree in each control field `g_i`.
    pub control_degrees: Vec<usize>,
    /// The vector field.
    pub field: Vec<Expr>,
}

impl BracketTerm {
    /// Whether every component simplified to 0 (the bracket vanishes identically).
    pub fn is_identically_zero(&self) -> bool {
        self.field.iter().all(num_traits::Zero::is_zero)
    }

    /// Sussmann's "bad" brackets (Section 4.3): odd degree in `f`, even degree in every
    /// `g_i`.
    pub fn is_bad(&self) -> bool {
        self.drift_degree % 2 == 1 && self.control_degrees.iter().all(|d| d % 2 == 0)
    }
}

/// Errors in a bracket written as text.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum BracketError {
    /// A malformed bracket expression.
    #[error("bracket `{text}` at position {position}: expected {expected}")]
    Syntax {
        /// The text.
        text: String,
        /// Character offset.
        position: usize,
        /// What was expected.
        expected: &'static str,
    },
    /// A field name that is not `g1..gm` or `f`.
    #[error("bracket `{text}`: unknown field `{name}` (known: {known})")]
    UnknownField {
        /// The text.
        text: String,
        /// The name.
        name: String,
        /// The known names.
        known: String,
    },
}

/// The Lyndon words of length `1..=max_len` over `k` letters, by length then
/// lexicographically (Duval's algorithm).
pub fn lyndon_words(k: usize, max_len: usize) -> Vec<Vec<usize>> {
    let mut out = Vec::new();
    if k == 0 || max_len == 0 {
        return out;
    }
    let mut w = vec![0usize];
    loop {
        // Duval's step: extend `w` periodically (`w_j = w_{j mod |w|}`) to `max_len`
        // letters, then drop trailing `k - 1`s and increment the last letter.
        let periodic: Vec<usize> = w.iter().copied().cycle().take(max_len).collect();
        out.push(std::mem::replace(&mut w, periodic));
        while w.last() == Some(&(k - 1)) {
            w.pop();
        }
        match w.last_mut() {
            Some(last) => *last += 1,
            None => break,
        }
    }
    out.sort_by(|a, b| a.len().cmp(&b.len()).then_with(|| a.cmp(b)));
    out
}

/// How many Lyndon words of length `1..=max_len` there are over `k` letters: the size of
/// [`lyndon_words`] and of the basis [`lyndon_basis`] builds, by Witt's formula
/// `L(k, n) = (1/n) sum_{d | n} mu(d) k^(n/d)`, in floating point (exact below `2^53`,
/// `inf` where it overflows), so that a caller can refuse a depth before building it.
///
/// ```
/// use chaplygin_lie::basis::{lyndon_count, lyndon_words};
/// assert_eq!(lyndon_count(2, 5), 14.0); // 2 + 1 + 2 + 3 + 6
/// assert_eq!(lyndon_count(3, 4) as usize, lyndon_words(3, 4).len());
/// assert!(lyndon_count(2, 100_001).is_infinite());
/// ```
pub fn lyndon_count(k: usize, max_len: usize) -> f64 {
    match (k, max_len) {
        (0, _) | (_, 0) => return 0.0,
        // One letter: the single word `a`.
        (1, _) => return 1.0,
        _ => {}
    }
    let k = k as f64;
    let mut total = 0.0;
    for n in 1..=max_len {
        let sum: f64 = (1..=n)
            .filter(|d| n % d == 0)
            .map(|d| mobius(d) * k.powf((n / d) as f64))
            .sum();
        total += sum / n as f64;
        // k^n overflows near n = 1024 (k >= 2): no need to go on.
        if !total.is_finite() {
            return f64::INFINITY;
        }
    }
    total
}

/// The Moebius function `mu(n)`: 0 if a square divides `n`, else `(-1)^(number of prime
/// factors)`.
fn mobius(mut n: usize) -> f64 {
    let mut sign = 1.0;
    let mut p = 2;
    while p * p <= n {
        if n % p == 0 {
            n /= p;
            if n % p == 0 {
                return 0.0;
            }
            sign = -sign;
        }
        p += 1;
    }
    if n > 1 { -sign } else { sign }
}

fn is_lyndon(w: &[usize]) -> bool {
    !w.is_empty() && (1..w.len()).all(|i| w.get(i..).is_some_and(|suffix| w < suffix))
}

/// The standard factorisation `w = uv`, `v` the longest proper Lyndon suffix.
pub fn standard_factorisation(w: &[usize]) -> Option<(&[usize], &[usize])> {
    (1..w.len())
        .filter_map(|i| w.split_at_checked(i))
        .find(|(_, v)| is_lyndon(v))
}

fn label(w: &[usize], names: &[String]) -> String {
    match standard_factorisation(w) {
        None => w
            .first()
            .and_then(|&l| names.get(l))
            .cloned()
            .unwrap_or_default(),
        Some((u, v)) => format!("[{},{}]", label(u, names), label(v, names)),
    }
}

/// The Lyndon basis of `system`'s fields up to `depth` nested brackets.
///
/// ```
/// use chaplygin_expr::parse::parse;
/// use chaplygin_lie::{basis::lyndon_basis, field::SymbolicSystem};
/// let s = SymbolicSystem {
///     name: "depth2".into(),
///     state: vec!["x".into(), "y".into(), "z".into()],
///     drift: None,
///     controls: vec![
///         ["1", "0", "0"].iter().map(|t| parse(t).unwrap()).collect(),
///         ["0", "1", "x^2"].iter().map(|t| parse(t).unwrap()).collect(),
///     ],
///     constraints: vec![], dimension: 3, parameters: vec![],
/// };
/// let b = lyndon_basis(&s, 2);
/// let labels: Vec<_> = b.iter().map(|t| t.label.as_str()).collect();
/// assert_eq!(labels, ["g1", "g2", "[g1,g2]", "[g1,[g1,g2]]", "[[g1,g2],g2]"]);
/// assert_eq!(b[3].field[2].to_string(), "2");
/// ```
pub fn lyndon_basis(system: &SymbolicSystem, depth: usize) -> Vec<BracketTerm> {
    let letters = system.letters();
    let names: Vec<String> = letters.iter().map(|(n, _)| n.clone()).collect();
    let m = system.controls.len();
    let mut memo: HashMap<Vec<usize>, Vec<Expr>> = HashMap::new();
    let mut brackets = Brackets::new(&system.state);
    let mut out = Vec::new();
    for w in lyndon_words(letters.len(), depth + 1) {
        let field = match standard_factorisation(&w) {
            None => match w.first().and_then(|&l| letters.get(l)) {
                Some((_, g)) => g.clone(),
                None => continue,
            },
            Some((u, v)) => match (memo.get(u), memo.get(v)) {
                (Some(a), Some(b)) => brackets.bracket(a, b),
                _ => continue,
            },
        };
        memo.insert(w.clone(), field.clone());
        out.push(term(w, field, &names, m));
    }
    out
}

fn term(word: Vec<usize>, field: Vec<Expr>, names: &[String], m: usize) -> BracketTerm {
    let mut control_degrees = vec![0; m];
    let mut drift_degree = 0;
    for &l in &word {
        // Letters `0..m` are the controls, `m` the drift.
        match control_degrees.get_mut(l) {
            Some(d) => *d += 1,
            None => drift_degree += 1,
        }
    }
    BracketTerm {
        label: label(&word, names),
        length: word.len(),
        word,
        drift_degree,
        control_degrees,
        field,
    }
}

/// A bracket written as text (`"[g2,[f,[g1,f]]]"`), computed for `system`.
pub fn bracket_from_text(system: &SymbolicSystem, text: &str) -> Result<BracketTerm, BracketError> {
    let letters = system.letters();
    let names: Vec<String> = letters.iter().map(|(n, _)| n.clone()).collect();
    let chars: Vec<char> = text.chars().filter(|c| !c.is_whitespace()).collect();
    let mut at = 0;
    let (field, word) = parse_bracket(system, &letters, &names, text, &chars, &mut at)?;
    if at != chars.len() {
        return Err(BracketError::Syntax {
            text: text.into(),
            position: at,
            expected: "end of the bracket",
        });
    }
    let mut t = term(word, field, &names, system.controls.len());
    t.label = chars.iter().collect();
    Ok(t)
}

type Parsed = (Vec<Expr>, Vec<usize>);

fn parse_bracket(
    system: &SymbolicSystem,
    letters: &[(String, Vec<Expr>)],
    names: &[String],
    text: &str,
    chars: &[char],
    at: &mut usize,
) -> Result<Parsed, BracketError> {
    let syntax = |position: usize, expected: &'static str| BracketError::Syntax {
        text: text.into(),
        position,
        expected,
    };
    if chars.get(*at) == Some(&'[') {
        *at += 1;
        let (a, wa) = parse_bracket(system, letters, names, text, chars, at)?;
        if chars.get(*at) != Some(&',') {
            return Err(syntax(*at, "','"));
        }
        *at += 1;
        let (b, wb) = parse_bracket(system, letters, names, text, chars, at)?;
        if chars.get(*at) != Some(&']') {
            return Err(syntax(*at, "']'"));
        }
        *at += 1;
        let word = wa.into_iter().chain(wb).collect();
        return Ok((bracket(&a, &b, &system.state), word));
    }
    let start = *at;
    let name: String = chars
        .iter()
        .skip(start)
        .take_while(|c| c.is_alphanumeric() || **c == '_')
        .collect();
    if name.is_empty() {
        return Err(syntax(start, "'[' or a field name"));
    }
    *at += name.chars().count();
    match letters.iter().enumerate().find(|(_, (n, _))| *n == name) {
        Some((i, (_, g))) => Ok((g.clone(), vec![i])),
        None => Err(BracketError::UnknownField {
            text: text.into(),
            name,
            known: names.join(", "),
        }),
    }
}

#[cfg(test)]
mod count_tests {
    use super::*;

    /// Witt's formula counts exactly the words Duval's algorithm lists.
    #[test]
    fn witt_counts_the_words() {
        let mut checked = 0;
        for k in 0..=4 {
            for max_len in 0..=8 {
                assert_eq!(
                    lyndon_count(k, max_len),
                    lyndon_words(k, max_len).len() as f64,
                    "k = {k}, max_len = {max_len}"
                );
                checked += 1;
            }
        }
        assert_eq!(checked, 45);
        assert_eq!(mobius(1), 1.0);
        assert_eq!(mobius(6), 1.0);
        assert_eq!(mobius(12), 0.0);
        assert_eq!(mobius(30), -1.0);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lyndon_word_counts_follow_witts_formula() {
        // Witt: the number of Lyndon words of length n over k letters.
        let counts =
            |k: usize, n: usize| lyndon_words(k, n).iter().filter(|w| w.len() == n).count();
        assert_eq!(
            (1..=5).map(|n| counts(2, n)).collect::<Vec<_>>(),
            [2, 1, 2, 3, 6]
        );
        assert_eq!(
            (1..=4).map(|n| counts(3, n)).collect::<Vec<_>>(),
            [3, 3, 8, 18]
        );
    }

    #[test]
    fn factorisation_of_known_words() {
        assert_eq!(
            standard_factorisation(&[0, 0, 1]),
            Some((&[0][..], &[0, 1][..]))
        );
        assert_eq!(
            standard_factorisation(&[0, 1, 1]),
            Some((&[0, 1][..], &[1][..]))
        );
    }
}
