//! A polynomial normal form for printing: expands products and integer powers, collects
//! like monomials (so `gamma . (x x gamma)` cancels to 0), keeps non-polynomial
//! subexpressions (`sqrt(..)`, `sin(..)`, `1/(..)`) as atoms with their arguments
//! normalised, and factors a common coefficient out (`0.5*(gamma2*x3 - gamma3*x2)`).
//!
//! ```
//! use chaplygin_expr::parse::parse;
//! use chaplygin_lie::poly::normal_form;
//! let e = parse("g1*(x2*g3 - x3*g2) + g2*(x3*g1 - x1*g3) + g3*(x1*g2 - x2*g1)").unwrap();
//! assert_eq!(normal_form(&e).to_string(), "0");
//! assert_eq!(normal_form(&parse("(x/2 - y/2)*2*z").unwrap()).to_string(), "x*z - y*z");
//! ```

use chaplygin_expr::expr::{Expr, Node};
use chaplygin_geometry::Real;
use num_traits::{One, Zero};
use std::collections::HashMap;

type Mono = Vec<(usize, i32)>;
type Poly = HashMap<Mono, f64>;

/// Past this many terms a product is kept unexpanded (as an atom).
const MAX_TERMS: usize = 4096;

struct Ctx {
    atoms: Vec<Expr>,
    index: HashMap<Expr, usize>,
    memo: HashMap<Expr, Poly>,
}

impl Ctx {
    fn atom(&mut self, e: Expr) -> Poly {
        let i = *self.index.entry(e.clone()).or_insert_with(|| {
            self.atoms.push(e);
            self.atoms.len() - 1
        });
        Poly::from([(vec![(i, 1)], 1.0)])
    }

    fn poly(&mut self, e: &Expr) -> Poly {
        if let Some(p) = self.memo.get(e) {
            return p.clone();
        }
        let p = match e.node() {
            Node::Const(c) => constant(*c),
            Node::Sym(_) => self.atom(e.clone()),
            Node::Add(a, b) => add(&self.poly(a), &self.poly(b), 1.0),
            Node::Sub(a, b) => add(&self.poly(a), &self.poly(b), -1.0),
            Node::Neg(a) => scale(&self.poly(a), -1.0),
            Node::Mul(a, b) => {
                let (pa, pb) = (self.poly(a), self.poly(b));
                mul(&pa, &pb).unwrap_or_else(|| self.atom(e.clone()))
            }
            Node::Div(a, b) => {
                let pa = self.poly(a);
                let inv = self.inverse(b);
                mul(&pa, &inv).unwrap_or_else(|| self.atom(e.clone()))
            }
            Node::Powi(a, n) => self.power(a, *n, e),
            _ => {
                let rebuilt = rebuild_normalised(e, self);
                self.atom(rebuilt)
            }
        };
        self.memo.insert(e.clone(), p.clone());
        p
    }

    fn inverse(&mut self, b: &Expr) -> Poly {
        let pb = self.poly(b);
        if pb.len() == 1 {
            if let Some((m, c)) = pb.iter().next() {
                if *c != 0.0 {
                    let m: Mono = m.iter().map(|(a, k)| (*a, -k)).collect();
                    return Poly::from([(m, 1.0 / c)]);
                }
            }
        }
        let base = to_expr(&pb, &self.atoms);
        self.atom_power(base, -1)
    }

    fn atom_power(&mut self, base: Expr, n: i32) -> Poly {
        let mut p = self.atom(base);
        let m: Vec<(Mono, f64)> = p.drain().collect();
        m.into_iter()
            .map(|(mono, c)| (mono.into_iter().map(|(a, _)| (a, n)).collect(), c))
            .collect()
    }

    fn power(&mut self, a: &Expr, n: i32, e: &Expr) -> Poly {
        let pa = self.poly(a);
        if n >= 0 {
            let mut acc = constant(1.0);
            for _ in 0..n {
                match mul(&acc, &pa) {
                    Some(p) => acc = p,
                    None => return self.atom(e.clone()),
                }
            }
            acc
        } else if pa.len() == 1 {
            let inv = self.inverse(a);
            let mut acc = constant(1.0);
            for _ in 0..n.unsigned_abs() {
                acc = mul(&acc, &inv).unwrap_or_default();
            }
            acc
        } else {
            let base = to_expr(&pa, &self.atoms);
            self.atom_power(base, n)
        }
    }
}

fn rebuild_normalised(e: &Expr, ctx: &mut Ctx) -> Expr {
    let mut nf = |x: &Expr| {
        let p = ctx.poly(x);
        to_expr(&p, &ctx.atoms)
    };
    match e.node() {
        Node::Sqrt(a) => nf(a).sqrt(),
        Node::Sin(a) => nf(a).sin(),
        Node::Cos(a) => nf(a).cos(),
        Node::Exp(a) => nf(a).exp(),
        Node::Ln(a) => nf(a).ln(),
        Node::Atan2(y, x) => {
            let y = nf(y);
            y.atan2(nf(x))
        }
        _ => e.clone(),
    }
}

fn constant(c: f64) -> Poly {
    if c == 0.0 {
        Poly::new()
    } else {
        Poly::from([(Vec::new(), c)])
    }
}

fn add(a: &Poly, b: &Poly, sign: f64) -> Poly {
    let mut out = a.clone();
    for (m, c) in b {
        *out.entry(m.clone()).or_insert(0.0) += sign * c;
    }
    out.retain(|_, c| *c != 0.0);
    out
}

fn scale(a: &Poly, s: f64) -> Poly {
    a.iter().map(|(m, c)| (m.clone(), c * s)).collect()
}

fn mul(a: &Poly, b: &Poly) -> Option<Poly> {
    if a.len() * b.len() > MAX_TERMS {
        return None;
    }
    let mut out = Poly::new();
    for (ma, ca) in a {
        for (mb, cb) in b {
            let mut m: Mono = ma.clone();
            for &(atom, k) in mb {
                match m.iter_mut().find(|(x, _)| *x == atom) {
                    Some(slot) => slot.1 += k,
                    None => m.push((atom, k)),
                }
            }
            m.retain(|(_, k)| *k != 0);
            m.sort_unstable();
            *out.entry(m).or_insert(0.0) += ca * cb;
        }
    }
    out.retain(|_, c| *c != 0.0);
    Some(out)
}

type Term = (Vec<(String, usize, i32)>, f64);

/// The atom numbered `a` in `atoms` (`Ctx::atoms`).
#[allow(
    clippy::indexing_slicing,
    reason = "atom numbers are handed out only by `Ctx::atom`, which pushes the atom before \
              returning its number, and `Ctx::atoms` never shrinks"
)]
fn atom_at(atoms: &[Expr], a: usize) -> &Expr {
    &atoms[a]
}

fn to_expr(p: &Poly, atoms: &[Expr]) -> Expr {
    let key = |a: usize| atom_at(atoms, a).to_string();
    let mut terms: Vec<Term> = p
        .iter()
        .map(|(m, c)| {
            let mut f: Vec<(String, usize, i32)> = m.iter().map(|&(a, k)| (key(a), a, k)).collect();
            f.sort();
            (f, *c)
        })
        .collect();
    terms.sort_by(|a, b| {
        let deg = |t: &Vec<(String, usize, i32)>| t.iter().map(|x| x.2).sum::<i32>();
        deg(&b.0).cmp(&deg(&a.0)).then_with(|| {
            let ka: Vec<_> = a.0.iter().map(|x| (&x.0, x.2)).collect();
            let kb: Vec<_> = b.0.iter().map(|x| (&x.0, x.2)).collect();
            ka.cmp(&kb)
        })
    });
    // A common coefficient (all |c| equal) is factored out, with the leading sign.
    let Some(&(_, c0)) = terms.first() else {
        return Expr::zero();
    };
    let common = terms
        .iter()
        .all(|(_, c)| c.abs().to_bits() == c0.abs().to_bits());
    let factor = if common { c0 } else { 1.0 };
    let mut sum: Option<Expr> = None;
    for (f, c) in &terms {
        let c = c / factor;
        let mono = f.iter().fold(Expr::one(), |acc, (_, a, k)| {
            acc * atom_at(atoms, *a).clone().powi(*k)
        });
        let (neg, mag) = (c < 0.0, c.abs());
        let term = if mag.to_bits() == 1f64.to_bits() {
            mono
        } else {
            Expr::constant(mag) * mono
        };
        sum = Some(match (sum, neg) {
            (None, false) => term,
            (None, true) => -term,
            (Some(s), false) => s + term,
            (Some(s), true) => s - term,
        });
    }
    let sum = sum.unwrap_or_else(Expr::zero);
    if factor.to_bits() == 1f64.to_bits() {
        sum
    } else if factor.to_bits() == (-1f64).to_bits() {
        -sum
    } else {
        Expr::constant(factor) * sum
    }
}

/// The polynomial normal form of `e` (see the module documentation). It is the same
/// function as `e` wherever `e` is defined (`x/x` becomes 1).
pub fn normal_form(e: &Expr) -> Expr {
    let mut ctx = Ctx {
        atoms: Vec::new(),
        index: HashMap::new(),
        memo: HashMap::new(),
    };
    let p = ctx.poly(e);
    to_expr(&p, &ctx.atoms)
}

/// [`normal_form`] of every component.
pub fn normal_form_field(v: &[Expr]) -> Vec<Expr> {
    v.iter().map(normal_form).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use chaplygin_expr::parse::parse;

    #[test]
    fn negative_terms_print_as_subtraction() {
        let e = parse("0.5*x*y - 0.0625*x*z^2 - 0.0625*x*w^2").unwrap_or_else(|_| Expr::zero());
        let s = normal_form(&e).to_string();
        assert!(!s.contains("+ -"), "{s}");
        let e = parse("-0.0625*x*z^2 + 0.5*x*y").unwrap_or_else(|_| Expr::zero());
        let s = normal_form(&e).to_string();
        assert!(!s.contains("+ -"), "{s}");
    }
}
