//! A polynomial normal form for printing: expands products and integer powers, collects
//! like monomials (so `gamma . (x x gamma)` cancels to 0), keeps non-polynomial
//! subexpressions (`sqrt(..)`, `sin(..)`, `1/(..)`) as atoms with their arguments
//! normalised, and factors a common coefficient out (`0.5*(heading2*x3 - heading3*x2)`).
//!
//! Three rewrites keep the printed forms short and still equal to the expression:
//!
//! * `sin(u)^2 + cos(u)^2 = 1`: while expanding, `sin(u)^k` (`k >= 2`) is rewritten as
//!   `sin(u)^(k mod 2) (1 - cos(u)^2)^(k div 2)`, which makes the form unique in each
//!   pair; before printing, each pair is turned the other way
//!   (`cos(u)^2 = 1 - sin(u)^2`) when that gives fewer terms.
//! * Terms at rounding level: a coefficient whose magnitude is at most
//!   [`DROP_RELATIVE`] (`1e-12`) times the largest coefficient of the same form is
//!   dropped (the remainder of a cancellation such as `0.1 x + 0.2 x - 0.3 x`).
//! * Short numbers: a coefficient is printed with the fewest significant digits that
//!   are within [`SHORT_RELATIVE`] (16 units of rounding) of it: `0.4^2` prints `0.16`,
//!   not `0.16000000000000003`.
//!
//! [`Printer`] writes forms as text (monomials in a fixed order: degree, then the atoms'
//! names), sharing the expansion of common subexpressions between every form it
//! writes, and can cut each form to a number of terms (`... (+123 more terms)`).
//!
//! ```
//! use chaplygin_expr::parse::parse;
//! use chaplygin_lie::poly::{normal_form, Printer, PrintOptions};
//! let e = parse("g1*(x2*g3 - x3*g2) + g2*(x3*g1 - x1*g3) + g3*(x1*g2 - x2*g1)").unwrap();
//! assert_eq!(normal_form(&e).to_string(), "0");
//! assert_eq!(normal_form(&parse("(x/2 - y/2)*2*z").unwrap()).to_string(), "x*z - y*z");
//! let mut printer = Printer::new(PrintOptions::default());
//! let e = parse("x*sin(t)^2 + x*cos(t)^2 + 0.4*0.4*y").unwrap();
//! assert_eq!(printer.form_string(&e).0, "x + 0.16*y");
//! ```

use chaplygin_expr::expr::{Expr, Node, format_number};
use chaplygin_geometry::Real;
use num_traits::{One, Zero};
use rustc_hash::FxHashMap;
use std::cmp::Reverse;
use std::fmt::{self, Write};
use std::rc::Rc;

/// Atoms with their exponents, sorted by atom number, no zero exponent.
type Mono = Vec<(u32, i32)>;
type Poly = FxHashMap<Mono, f64>;

/// Past this many terms a product is kept unexpanded (as an atom).
const MAX_TERMS: usize = 4096;

/// A coefficient at most this times the largest coefficient of its form is dropped as
/// rounding noise.
pub const DROP_RELATIVE: f64 = 1e-12;

/// A coefficient is printed with the fewest significant digits that give it back to
/// within this relative distance (16 units of rounding).
pub const SHORT_RELATIVE: f64 = 16.0 * f64::EPSILON;

/// How forms are printed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
#[non_exhaustive]
pub struct PrintOptions {
    /// At most this many terms of each form are printed, then `... (+N more terms)`
    /// (`None`: every term).
    pub max_terms: Option<usize>,
}

impl PrintOptions {
    /// Every term, or at most `max_terms` of each form.
    pub fn with_max_terms(max_terms: Option<usize>) -> Self {
        Self { max_terms }
    }
}

/// Whether an atom is one side of a `sin(u)`, `cos(u)` pair, and the other side.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Trig {
    Sin { cos: u32 },
    Cos { sin: u32 },
}

#[derive(Debug)]
struct Atom {
    expr: Expr,
    text: String,
    /// Printed after the plain symbols.
    compound: bool,
    trig: Option<Trig>,
}

/// A form ready to print: its terms in order, a common factor, how many were cut.
struct Form {
    terms: Vec<(Mono, f64)>,
    factor: f64,
    omitted: usize,
}

#[derive(Default)]
struct Ctx {
    atoms: Vec<Atom>,
    index: FxHashMap<Expr, u32>,
    memo: FxHashMap<Expr, Rc<Poly>>,
    /// Atom numbers by printing order (recomputed when atoms were added).
    rank: Vec<u32>,
}

/// The atom numbered `a` (`Ctx::atom` hands out only numbers of pushed atoms, and
/// `Ctx::atoms` never shrinks).
fn atom_at(atoms: &[Atom], a: u32) -> Option<&Atom> {
    atoms.get(a as usize)
}

fn constant(c: f64) -> Poly {
    let mut p = Poly::default();
    if c != 0.0 {
        p.insert(Vec::new(), c);
    }
    p
}

fn single(mono: Mono, c: f64) -> Poly {
    let mut p = Poly::default();
    p.insert(mono, c);
    p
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

/// The product of two monomials (both sorted by atom).
fn mono_mul(a: &[(u32, i32)], b: &[(u32, i32)]) -> Mono {
    let mut out = Vec::with_capacity(a.len() + b.len());
    let (mut i, mut j) = (a.iter().peekable(), b.iter().peekable());
    loop {
        match (i.peek(), j.peek()) {
            (Some(&&(x, k)), Some(&&(y, l))) => {
                if x == y {
                    if k + l != 0 {
                        out.push((x, k + l));
                    }
                    i.next();
                    j.next();
                } else if x < y {
                    out.push((x, k));
                    i.next();
                } else {
                    out.push((y, l));
                    j.next();
                }
            }
            (Some(&&t), None) => {
                out.push(t);
                i.next();
            }
            (None, Some(&&t)) => {
                out.push(t);
                j.next();
            }
            (None, None) => return out,
        }
    }
}

/// `C(m, i)`, exact for the small `m` of printed powers.
fn binomial(m: i32, i: i32) -> f64 {
    (0..i).fold(1.0, |acc, j| acc * f64::from(m - j) / f64::from(j + 1))
}

/// `mono` with atom `a`'s exponent set to `k` (removed when 0).
fn with_exponent(mono: &[(u32, i32)], a: u32, k: i32) -> Mono {
    let mut out: Mono = mono.iter().copied().filter(|(x, _)| *x != a).collect();
    if k != 0 {
        let at = out.partition_point(|(x, _)| *x < a);
        out.insert(at, (a, k));
    }
    out
}

fn exponent(mono: &[(u32, i32)], a: u32) -> i32 {
    mono.iter().find(|(x, _)| *x == a).map_or(0, |(_, k)| *k)
}

/// Adds `c * mono` to `out`, with every `x^k`, `k >= 2`, of an atom `x` for which
/// `pair(x)` gives `y` rewritten as `x^(k mod 2) (1 - y^2)^(k div 2)`.
fn push_rewritten(out: &mut Poly, mono: Mono, c: f64, pair: &dyn Fn(u32) -> Option<u32>) {
    let Some((x, k, y)) = mono
        .iter()
        .find_map(|&(x, k)| (k >= 2).then_some(x).and_then(pair).map(|y| (x, k, y)))
    else {
        *out.entry(mono).or_insert(0.0) += c;
        return;
    };
    let (m, r) = (k / 2, k % 2);
    let base = with_exponent(&mono, x, r);
    let ky = exponent(&base, y);
    for i in 0..=m {
        let sign = if i % 2 == 0 { 1.0 } else { -1.0 };
        let term = with_exponent(&base, y, ky + 2 * i);
        push_rewritten(out, term, c * sign * binomial(m, i), pair);
    }
}

/// The shortest decimal within [`SHORT_RELATIVE`] of `c`.
fn short(c: f64) -> f64 {
    if !c.is_finite() || c == c.trunc() {
        return c;
    }
    for digits in 0..17 {
        let text = format!("{c:.digits$e}");
        if let Ok(v) = text.parse::<f64>() {
            if (v - c).abs() <= SHORT_RELATIVE * c.abs() {
                return v;
            }
        }
    }
    c
}

/// `p` without the coefficients at rounding level ([`DROP_RELATIVE`]).
fn drop_small(mut p: Poly) -> Poly {
    let largest = p.values().fold(0.0_f64, |m, c| m.max(c.abs()));
    p.retain(|_, c| c.abs() > DROP_RELATIVE * largest);
    p
}

impl Ctx {
    fn sin_pair(&self) -> impl Fn(u32) -> Option<u32> + '_ {
        |a| match atom_at(&self.atoms, a)?.trig? {
            Trig::Sin { cos } => Some(cos),
            Trig::Cos { .. } => None,
        }
    }

    fn mul(&self, a: &Poly, b: &Poly) -> Option<Poly> {
        if a.len() * b.len() > MAX_TERMS {
            return None;
        }
        let pair = self.sin_pair();
        let mut out = Poly::default();
        for (ma, ca) in a {
            for (mb, cb) in b {
                push_rewritten(&mut out, mono_mul(ma, mb), ca * cb, &pair);
            }
        }
        out.retain(|_, c| *c != 0.0);
        Some(out)
    }

    /// The number of the atom `e` (registered with its text on first sight; `sin(u)`
    /// and `cos(u)` are registered together, as a pair).
    fn atom_number(&mut self, e: &Expr) -> u32 {
        if let Some(&i) = self.index.get(e) {
            return i;
        }
        let (text, compound) = match e.node() {
            Node::Sym(s) => (s.to_string(), false),
            Node::Sin(u) | Node::Cos(u) | Node::Sqrt(u) | Node::Exp(u) | Node::Ln(u) => {
                let name = match e.node() {
                    Node::Sin(_) => "sin",
                    Node::Cos(_) => "cos",
                    Node::Sqrt(_) => "sqrt",
                    Node::Exp(_) => "exp",
                    _ => "ln",
                };
                (format!("{name}({})", self.text_of(u)), true)
            }
            Node::Atan2(y, x) => {
                let (y, x) = (self.text_of(y), self.text_of(x));
                (format!("atan2({y}, {x})"), true)
            }
            _ => (format!("({})", self.text_of_sum(e)), true),
        };
        let i = u32::try_from(self.atoms.len()).unwrap_or(u32::MAX);
        self.atoms.push(Atom {
            expr: e.clone(),
            text,
            compound,
            trig: None,
        });
        self.index.insert(e.clone(), i);
        let partner = match e.node() {
            Node::Sin(u) => Some(u.clone().cos()),
            Node::Cos(u) => Some(u.clone().sin()),
            _ => None,
        };
        if let Some(p) = partner {
            let j = self.atom_number(&p);
            let is_sin = matches!(e.node(), Node::Sin(_));
            let (s, c) = if is_sin { (i, j) } else { (j, i) };
            if let Some(a) = self.atoms.get_mut(s as usize) {
                a.trig = Some(Trig::Sin { cos: c });
            }
            if let Some(a) = self.atoms.get_mut(c as usize) {
                a.trig = Some(Trig::Cos { sin: s });
            }
        }
        i
    }

    fn atom(&mut self, e: &Expr) -> Poly {
        let i = self.atom_number(e);
        single(vec![(i, 1)], 1.0)
    }

    /// The text of a normalised argument.
    fn text_of(&mut self, u: &Expr) -> String {
        let p = self.poly(u);
        let form = self.form(&p, None);
        let mut s = String::new();
        // Writing to a String cannot fail.
        let _ = self.write_form(&form, &mut s);
        s
    }

    /// The text of an expression kept whole as an atom (a sum raised to a negative
    /// power, a product past [`MAX_TERMS`]): its normal form when it is a sum, else as it
    /// prints.
    fn text_of_sum(&mut self, e: &Expr) -> String {
        match e.node() {
            Node::Add(..) | Node::Sub(..) | Node::Neg(_) => self.text_of(e),
            _ => e.to_string(),
        }
    }

    fn poly(&mut self, e: &Expr) -> Rc<Poly> {
        if let Some(p) = self.memo.get(e) {
            return Rc::clone(p);
        }
        let p = match e.node() {
            Node::Const(c) => constant(*c),
            Node::Sym(_) => self.atom(e),
            Node::Add(a, b) => add(&self.poly(a), &self.poly(b), 1.0),
            Node::Sub(a, b) => add(&self.poly(a), &self.poly(b), -1.0),
            Node::Neg(a) => scale(&self.poly(a), -1.0),
            Node::Mul(a, b) => {
                let (pa, pb) = (self.poly(a), self.poly(b));
                match self.mul(&pa, &pb) {
                    Some(p) => p,
                    None => self.atom(e),
                }
            }
            Node::Div(a, b) => {
                let pa = self.poly(a);
                let inv = self.inverse(b);
                match self.mul(&pa, &inv) {
                    Some(p) => p,
                    None => self.atom(e),
                }
            }
            Node::Powi(a, n) => self.power(a, *n, e),
            _ => {
                let rebuilt = self.rebuild_normalised(e);
                self.atom(&rebuilt)
            }
        };
        let p = Rc::new(p);
        self.memo.insert(e.clone(), Rc::clone(&p));
        p
    }

    fn inverse(&mut self, b: &Expr) -> Poly {
        let pb = self.poly(b);
        if pb.len() == 1 {
            if let Some((m, c)) = pb.iter().next() {
                if *c != 0.0 {
                    let m: Mono = m.iter().map(|(a, k)| (*a, -k)).collect();
                    return single(m, 1.0 / c);
                }
            }
        }
        let base = self.expr_of(&pb);
        self.atom_power(&base, -1)
    }

    fn atom_power(&mut self, base: &Expr, n: i32) -> Poly {
        let i = self.atom_number(base);
        single(vec![(i, n)], 1.0)
    }

    fn power(&mut self, a: &Expr, n: i32, e: &Expr) -> Poly {
        let pa = self.poly(a);
        if n >= 0 {
            let mut acc = constant(1.0);
            for _ in 0..n {
                match self.mul(&acc, &pa) {
                    Some(p) => acc = p,
                    None => return self.atom(e),
                }
            }
            acc
        } else if pa.len() == 1 {
            let inv = self.inverse(a);
            let mut acc = constant(1.0);
            for _ in 0..n.unsigned_abs() {
                acc = self.mul(&acc, &inv).unwrap_or_default();
            }
            acc
        } else {
            let base = self.expr_of(&pa);
            self.atom_power(&base, n)
        }
    }

    fn rebuild_normalised(&mut self, e: &Expr) -> Expr {
        let mut nf = |x: &Expr| {
            let p = self.poly(x);
            self.expr_of(&p)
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

    /// Every `sin`, `cos` pair turned to `cos(u)^2 = 1 - sin(u)^2` where that gives
    /// fewer terms.
    fn shortest_trig(&self, mut p: Poly) -> Poly {
        let mut pairs: Vec<(u32, u32)> = Vec::new();
        for m in p.keys() {
            for &(a, k) in m {
                if let Some(Some(Trig::Cos { sin })) = atom_at(&self.atoms, a).map(|x| x.trig) {
                    if k >= 2 && !pairs.contains(&(a, sin)) {
                        pairs.push((a, sin));
                    }
                }
            }
        }
        pairs.sort_unstable();
        for (cos, sin) in pairs {
            let pair = |x: u32| (x == cos).then_some(sin);
            let mut q = Poly::default();
            for (m, c) in &p {
                push_rewritten(&mut q, m.clone(), *c, &pair);
            }
            q.retain(|_, c| *c != 0.0);
            let q = drop_small(q);
            if q.len() < p.len() {
                p = q;
            }
        }
        p
    }

    fn refresh_rank(&mut self) {
        if self.rank.len() == self.atoms.len() {
            return;
        }
        let mut order: Vec<u32> =
            (0..u32::try_from(self.atoms.len()).unwrap_or(u32::MAX)).collect();
        order.sort_by(|&a, &b| {
            let key = |i: u32| atom_at(&self.atoms, i).map(|x| (x.compound, x.text.as_str()));
            key(a).cmp(&key(b)).then(a.cmp(&b))
        });
        let mut rank = vec![0; order.len()];
        for (r, &a) in order.iter().enumerate() {
            if let Some(slot) = rank.get_mut(a as usize) {
                *slot = u32::try_from(r).unwrap_or(u32::MAX);
            }
        }
        self.rank = rank;
    }

    /// The printing order of the atom `a`.
    fn rank_of(&self, a: u32) -> u32 {
        self.rank.get(a as usize).copied().unwrap_or(u32::MAX)
    }

    /// `p` rewritten for printing, sorted, cut to `max_terms`, with its common factor.
    fn form(&mut self, p: &Poly, max_terms: Option<usize>) -> Form {
        let p = self.shortest_trig(drop_small(p.clone()));
        self.refresh_rank();
        let mut terms: Vec<(Mono, f64)> = p
            .into_iter()
            .map(|(mut m, c)| {
                m.sort_by_key(|&(a, _)| self.rank_of(a));
                (m, short(c))
            })
            .collect();
        terms.sort_by_cached_key(|(m, _)| {
            let degree: i32 = m.iter().map(|(_, k)| k).sum();
            let key: Vec<(u32, Reverse<i32>)> = m
                .iter()
                .map(|&(a, k)| (self.rank_of(a), Reverse(k)))
                .collect();
            (Reverse(degree), key)
        });
        let omitted = max_terms.map_or(0, |n| terms.len().saturating_sub(n));
        terms.truncate(terms.len() - omitted);
        let factor = match terms.first() {
            Some(&(_, c0))
                if omitted == 0
                    && terms.len() > 1
                    && terms
                        .iter()
                        .all(|(_, c)| c.abs().to_bits() == c0.abs().to_bits()) =>
            {
                c0
            }
            _ => 1.0,
        };
        Form {
            terms,
            factor,
            omitted,
        }
    }

    fn write_factor(&self, a: u32, k: i32, out: &mut dyn Write) -> fmt::Result {
        let text = atom_at(&self.atoms, a).map_or("?", |x| x.text.as_str());
        match k.abs() {
            1 => out.write_str(text),
            n => write!(out, "{text}^{n}"),
        }
    }

    fn write_form(&self, form: &Form, out: &mut dyn Write) -> fmt::Result {
        if form.terms.is_empty() {
            out.write_str("0")?;
        }
        let factored = form.factor.to_bits() != 1f64.to_bits();
        if factored {
            if form.factor.to_bits() == (-1f64).to_bits() {
                out.write_str("-(")?;
            } else {
                write!(out, "{}*(", format_number(form.factor))?;
            }
        }
        for (i, (m, c)) in form.terms.iter().enumerate() {
            let c = c / form.factor;
            let (neg, mag) = (c < 0.0, c.abs());
            out.write_str(match (i, neg) {
                (0, false) => "",
                (0, true) => "-",
                (_, false) => " + ",
                (_, true) => " - ",
            })?;
            let mut wrote = false;
            if mag.to_bits() != 1f64.to_bits() || m.iter().all(|(_, k)| *k < 0) {
                out.write_str(&format_number(mag))?;
                wrote = true;
            }
            for &(a, k) in m.iter().filter(|(_, k)| *k > 0) {
                if wrote {
                    out.write_str("*")?;
                }
                self.write_factor(a, k, out)?;
                wrote = true;
            }
            for &(a, k) in m.iter().filter(|(_, k)| *k < 0) {
                out.write_str("/")?;
                self.write_factor(a, k, out)?;
            }
        }
        if factored {
            out.write_str(")")?;
        }
        if form.omitted > 0 {
            write!(out, " ... (+{} more terms)", form.omitted)?;
        }
        Ok(())
    }

    /// The form of `p` as an expression (every term: arguments of atoms are never cut).
    fn expr_of(&mut self, p: &Poly) -> Expr {
        let form = self.form(p, None);
        let term = |m: &Mono, atoms: &[Atom]| {
            m.iter().fold(Expr::one(), |acc, &(a, k)| {
                let x = atom_at(atoms, a).map_or_else(Expr::zero, |x| x.expr.clone());
                acc * x.powi(k)
            })
        };
        let mut sum: Option<Expr> = None;
        for (m, c) in &form.terms {
            let c = c / form.factor;
            let (neg, mag) = (c < 0.0, c.abs());
            let mono = term(m, &self.atoms);
            let t = if mag.to_bits() == 1f64.to_bits() {
                mono
            } else {
                Expr::constant(mag) * mono
            };
            sum = Some(match (sum, neg) {
                (None, false) => t,
                (None, true) => -t,
                (Some(s), false) => s + t,
                (Some(s), true) => s - t,
            });
        }
        let sum = sum.unwrap_or_else(Expr::zero);
        if form.factor.to_bits() == 1f64.to_bits() {
            sum
        } else if form.factor.to_bits() == (-1f64).to_bits() {
            -sum
        } else {
            Expr::constant(form.factor) * sum
        }
    }
}

/// Writes normal forms as text, sharing the expansion of common subexpressions between
/// every form it writes (one printer for a whole set of brackets).
#[derive(Default)]
pub struct Printer {
    ctx: Ctx,
    options: PrintOptions,
}

impl fmt::Debug for Printer {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.debug_struct("Printer")
            .field("atoms", &self.ctx.atoms.len())
            .field("options", &self.options)
            .finish()
    }
}

impl Printer {
    /// A printer with no expansion done yet.
    pub fn new(options: PrintOptions) -> Self {
        Self {
            ctx: Ctx::default(),
            options,
        }
    }

    /// Writes the normal form of `e`; returns how many of its terms were cut.
    pub fn write_form(&mut self, e: &Expr, out: &mut dyn Write) -> Result<usize, fmt::Error> {
        let p = self.ctx.poly(e);
        let form = self.ctx.form(&p, self.options.max_terms);
        self.ctx.write_form(&form, out)?;
        Ok(form.omitted)
    }

    /// Writes `(c1, c2, ..)` in normal form; returns how many terms were cut, summed
    /// over the components.
    pub fn write_field(&mut self, v: &[Expr], out: &mut dyn Write) -> Result<usize, fmt::Error> {
        out.write_str("(")?;
        let mut omitted = 0;
        for (i, c) in v.iter().enumerate() {
            if i > 0 {
                out.write_str(", ")?;
            }
            omitted += self.write_form(c, out)?;
        }
        out.write_str(")")?;
        Ok(omitted)
    }

    /// The normal form of `e` as text, and how many terms were cut.
    pub fn form_string(&mut self, e: &Expr) -> (String, usize) {
        let mut s = String::new();
        let omitted = self.write_form(e, &mut s).unwrap_or(0);
        (s, omitted)
    }

    /// [`write_field`](Self::write_field) to a string.
    pub fn field_string(&mut self, v: &[Expr]) -> (String, usize) {
        let mut s = String::new();
        let omitted = self.write_field(v, &mut s).unwrap_or(0);
        (s, omitted)
    }

    /// Forgets the expansions kept for sharing (the atoms stay), bounding memory
    /// between independent forms.
    pub fn forget_expansions(&mut self) {
        self.ctx.memo.clear();
    }
}

/// The polynomial normal form of `e` (see the module documentation) as an expression.
/// It is the same function as `e` wherever `e` is defined (`x/x` becomes 1), up to the
/// terms dropped at rounding level.
pub fn normal_form(e: &Expr) -> Expr {
    let mut ctx = Ctx::default();
    let p = ctx.poly(e);
    ctx.expr_of(&p)
}

/// [`normal_form`] of every component.
pub fn normal_form_field(v: &[Expr]) -> Vec<Expr> {
    v.iter().map(normal_form).collect()
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used, clippy::expect_used)]
    use super::*;
    use chaplygin_expr::parse::parse;

    fn text(e: &str) -> String {
        Printer::new(PrintOptions::default())
            .form_string(&parse(e).unwrap())
            .0
    }

    #[test]
    fn negative_terms_print_as_subtraction() {
        let s = text("0.5*x*y - 0.0625*x*z^2 - 0.0625*x*w^2");
        assert!(!s.contains("+ -"), "{s}");
        let s = text("-0.0625*x*z^2 + 0.5*x*y");
        assert!(!s.contains("+ -"), "{s}");
    }

    #[test]
    fn pythagoras_and_its_powers() {
        assert_eq!(text("sin(a - b)^2 + cos(a - b)^2"), "1");
        assert_eq!(text("x*(sin(t)^2 + cos(t)^2)^3 - x"), "0");
        assert_eq!(text("sin(t)^2"), "sin(t)^2");
        assert_eq!(text("cos(t)^2"), "cos(t)^2");
        assert_eq!(text("sin(t)^4 - cos(t)^4"), "-2*cos(t)^2 + 1");
        // Different arguments are independent.
        assert_eq!(text("sin(t)^2 + cos(s)^2"), "cos(s)^2 + sin(t)^2");
    }

    #[test]
    fn rounding_noise_and_short_numbers() {
        assert_eq!(text("0.1*x + 0.2*x - 0.3*x + y"), "y");
        assert_eq!(text("0.4*0.4*x"), "0.16*x");
        assert_eq!(text("(0.1 + 0.2)*x"), "0.3*x");
        assert_eq!(text("0.123456789012*x"), "0.123456789012*x");
        for c in [1.0 / 3.0, 0.1 + 0.2, 2.0f64.sqrt(), 1e-300 / 3.0] {
            let s = short(c);
            assert!((s - c).abs() <= SHORT_RELATIVE * c.abs(), "{c} -> {s}");
            assert!(s.to_string().len() <= c.to_string().len(), "{c} -> {s}");
        }
    }

    #[test]
    fn quotients_and_cuts() {
        assert_eq!(text("x/(y^2*z)"), "x/y^2/z");
        assert_eq!(text("2/(x^2 + 1)"), "2/(x^2 + 1)");
        let mut p = Printer::new(PrintOptions::with_max_terms(Some(2)));
        let (s, cut) = p.form_string(&parse("a + b + c + d").unwrap());
        assert_eq!((s.as_str(), cut), ("a + b ... (+2 more terms)", 2));
        let (s, cut) = p.form_string(&parse("2*a + 2*b").unwrap());
        assert_eq!((s.as_str(), cut), ("2*(a + b)", 0));
    }
}
