//! Hash-consed symbolic scalar expressions.
//!
//! An [`Expr`] is a handle (`Arc`) to an immutable node of a directed acyclic graph. Every
//! node is built through one global interner, so two structurally equal expressions are
//! the *same* node: equality is a pointer comparison, common subexpressions are stored
//! once, and a traced vector field is already in common-subexpression-eliminated form
//! when it is compiled (to a [`Program`](crate::Program), or to `chaplygin-lie`'s
//! 32-lane tape).
//!
//! The smart constructors simplify as they build: constants are folded, the identities of
//! 0 and 1 are removed (`x + 0`, `x * 1`, `x * 0`, `x - x`, `x / 1`, `x^0`, `x^1`, ...),
//! double negation cancels, `x * x` becomes `x^2`, and the operands of `+` and `*` are
//! put in a canonical order (constants, then symbols alphabetically, then compound terms),
//! so `a + b` and `b + a` are one node.
//!
//! [`Expr`] implements [`Real`], so a surface's `phi` or a system's
//! fields, written once over `Real`, evaluated on symbols yield their formulas.
//!
//! ```
//! use chaplygin_expr::{Expr, Real};
//! use approx::assert_relative_eq;
//! let x = Expr::symbol("x");
//! let e = (x.clone() * Expr::from_f64(3.0) + Expr::from_f64(0.0)).powi(2);
//! assert_eq!(e.to_string(), "(3*x)^2");
//! assert_eq!(e.diff("x").to_string(), "18*x");
//! let v = e.eval(&|name: &str| (name == "x").then_some(2.0)).unwrap();
//! assert_relative_eq!(v, 36.0);
//! // Structurally equal expressions are one node.
//! assert_eq!(x.clone() + Expr::symbol("y"), Expr::symbol("y") + x);
//! ```

use crate::Real;
use crate::compile::Program;
use num_traits::{One, Zero};
use std::collections::{HashMap, HashSet};
use std::fmt;
use std::hash::{BuildHasherDefault, Hasher};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};
use std::sync::{Arc, LazyLock, Mutex, PoisonError};
use thiserror::Error;

/// One node of an expression graph; children are [`Expr`] handles.
#[derive(Clone)]
pub enum Node {
    /// A constant.
    Const(f64),
    /// A named symbol: a state component or a parameter.
    Sym(Arc<str>),
    /// `a + b`.
    Add(Expr, Expr),
    /// `a - b`.
    Sub(Expr, Expr),
    /// `a * b`.
    Mul(Expr, Expr),
    /// `a / b`.
    Div(Expr, Expr),
    /// `-a`.
    Neg(Expr),
    /// `a^n`, integer `n`.
    Powi(Expr, i32),
    /// `sqrt(a)`.
    Sqrt(Expr),
    /// `sin(a)`.
    Sin(Expr),
    /// `cos(a)`.
    Cos(Expr),
    /// `exp(a)`.
    Exp(Expr),
    /// `ln(a)`.
    Ln(Expr),
    /// `atan2(y, x)`.
    Atan2(Expr, Expr),
}

impl Node {
    /// Shallow structural equality: children compared by identity (they are interned).
    fn shallow_eq(&self, other: &Node) -> bool {
        use Node::*;
        match (self, other) {
            (Const(a), Const(b)) => a.to_bits() == b.to_bits(),
            (Sym(a), Sym(b)) => a == b,
            (Add(a, b), Add(c, d))
            | (Sub(a, b), Sub(c, d))
            | (Mul(a, b), Mul(c, d))
            | (Div(a, b), Div(c, d))
            | (Atan2(a, b), Atan2(c, d)) => a == c && b == d,
            (Neg(a), Neg(b))
            | (Sqrt(a), Sqrt(b))
            | (Sin(a), Sin(b))
            | (Cos(a), Cos(b))
            | (Exp(a), Exp(b))
            | (Ln(a), Ln(b)) => a == b,
            (Powi(a, n), Powi(b, m)) => a == b && n == m,
            _ => false,
        }
    }

    /// A structural hash built from the children's stored hashes (deterministic across
    /// runs, independent of addresses).
    fn structural_hash(&self) -> u64 {
        fn mix(h: u64, x: u64) -> u64 {
            (h.rotate_left(5) ^ x).wrapping_mul(0x517c_c1b7_2722_0a95)
        }
        use Node::*;
        let (tag, a, b): (u64, u64, u64) = match self {
            Const(c) => (1, c.to_bits(), 0),
            Sym(s) => {
                let h = s.bytes().fold(0xcbf2_9ce4_8422_2325_u64, |h, c| {
                    (h ^ u64::from(c)).wrapping_mul(0x0100_0000_01b3)
                });
                (2, h, 0)
            }
            Add(x, y) => (3, x.hash(), y.hash()),
            Sub(x, y) => (4, x.hash(), y.hash()),
            Mul(x, y) => (5, x.hash(), y.hash()),
            Div(x, y) => (6, x.hash(), y.hash()),
            Neg(x) => (7, x.hash(), 0),
            // The exponent's bit pattern as an unsigned word.
            Powi(x, n) => (
                8,
                x.hash(),
                u64::from(n.unsigned_abs()) ^ u64::from(*n < 0) << 40,
            ),
            Sqrt(x) => (9, x.hash(), 0),
            Sin(x) => (10, x.hash(), 0),
            Cos(x) => (11, x.hash(), 0),
            Exp(x) => (12, x.hash(), 0),
            Ln(x) => (13, x.hash(), 0),
            Atan2(x, y) => (14, x.hash(), y.hash()),
        };
        mix(mix(mix(0, tag), a), b)
    }

    /// The children of this node, in order.
    pub fn children(&self) -> Vec<&Expr> {
        use Node::*;
        match self {
            Const(_) | Sym(_) => Vec::new(),
            Add(a, b) | Sub(a, b) | Mul(a, b) | Div(a, b) | Atan2(a, b) => vec![a, b],
            Neg(a) | Powi(a, _) | Sqrt(a) | Sin(a) | Cos(a) | Exp(a) | Ln(a) => vec![a],
        }
    }
}

struct Inner {
    node: Node,
    hash: u64,
}

/// A hash-consed symbolic expression (see the [module documentation](self)).
#[derive(Clone)]
pub struct Expr(Arc<Inner>);

/// Passes an already mixed `u64` key through.
#[derive(Default)]
struct PassThrough(u64);
impl Hasher for PassThrough {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for b in bytes {
            self.0 = (self.0 << 8) ^ u64::from(*b);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = v;
    }
}

/// The global interner: every live node, bucketed by structural hash. Nodes that only
/// the interner still references are purged when the table has doubled since the last
/// purge, so memory follows the live expressions.
struct Interner {
    buckets: HashMap<u64, Vec<Expr>, BuildHasherDefault<PassThrough>>,
    len: usize,
    next_purge: usize,
}

impl Interner {
    /// Drops every node that only the interner references, and then every node that
    /// dropping those leaves so: a worklist over the released children, so a chain of
    /// `L` nodes (a long sum) costs `L` steps, not `L` passes over the table.
    fn purge(&mut self) {
        let mut released: Vec<Expr> = Vec::new();
        self.buckets.retain(|_, bucket| {
            bucket.retain(|e| {
                let keep = Arc::strong_count(&e.0) > 1;
                if !keep {
                    released.push(e.clone());
                }
                keep
            });
            !bucket.is_empty()
        });
        let mut removed = released.len();
        while let Some(e) = released.pop() {
            let mut children: Vec<Expr> = Vec::with_capacity(2);
            for c in e.0.node.children() {
                if !children.iter().any(|d| Arc::ptr_eq(&d.0, &c.0)) {
                    children.push(c.clone());
                }
            }
            drop(e);
            for c in children {
                // The interner's reference and this one: nothing else holds it.
                if Arc::strong_count(&c.0) == 2 {
                    if let Some(bucket) = self.buckets.get_mut(&c.0.hash) {
                        bucket.retain(|d| !Arc::ptr_eq(&d.0, &c.0));
                        if bucket.is_empty() {
                            self.buckets.remove(&c.0.hash);
                        }
                    }
                    removed += 1;
                    released.push(c);
                }
            }
        }
        self.len = self.len.saturating_sub(removed);
        self.next_purge = (2 * self.len).max(1 << 14);
    }
}

static INTERNER: LazyLock<Mutex<Interner>> = LazyLock::new(|| {
    Mutex::new(Interner {
        buckets: HashMap::default(),
        len: 0,
        next_purge: 1 << 14,
    })
});

/// The number of distinct nodes currently held by the interner (for diagnostics).
pub fn interned_nodes() -> usize {
    INTERNER.lock().unwrap_or_else(PoisonError::into_inner).len
}

fn intern(node: Node) -> Expr {
    let hash = node.structural_hash();
    let mut table = INTERNER.lock().unwrap_or_else(PoisonError::into_inner);
    if let Some(bucket) = table.buckets.get(&hash) {
        if let Some(e) = bucket.iter().find(|e| e.0.node.shallow_eq(&node)) {
            return e.clone();
        }
    }
    let e = Expr(Arc::new(Inner { node, hash }));
    table.buckets.entry(hash).or_default().push(e.clone());
    table.len += 1;
    if table.len >= table.next_purge {
        table.purge();
    }
    e
}

impl PartialEq for Expr {
    /// Structural equality, which for interned nodes is identity.
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}
impl Eq for Expr {}

impl std::hash::Hash for Expr {
    fn hash<H: Hasher>(&self, state: &mut H) {
        state.write_u64(self.0.hash);
    }
}

/// Errors of numeric evaluation of an expression.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum EvalError {
    /// A symbol has no value.
    #[error("symbol `{name}` has no value")]
    UnboundSymbol {
        /// The symbol.
        name: String,
    },
    /// A compiled [`Program`] was run on fewer inputs than it reads.
    #[error("{found} input value(s) given, the program reads {expected}")]
    Inputs {
        /// The inputs the program reads.
        expected: usize,
        /// The values given.
        found: usize,
    },
}

impl Expr {
    /// The constant `v`.
    pub fn constant(v: f64) -> Self {
        intern(Node::Const(v))
    }

    /// The symbol `name`.
    pub fn symbol(name: &str) -> Self {
        intern(Node::Sym(Arc::from(name)))
    }

    /// The node behind this handle.
    pub fn node(&self) -> &Node {
        &self.0.node
    }

    /// The structural hash (stable across runs).
    pub fn hash(&self) -> u64 {
        self.0.hash
    }

    /// The value, when this is a constant.
    pub fn as_const(&self) -> Option<f64> {
        match self.node() {
            Node::Const(c) => Some(*c),
            _ => None,
        }
    }

    /// The name, when this is a symbol.
    pub fn as_symbol(&self) -> Option<&str> {
        match self.node() {
            Node::Sym(s) => Some(s),
            _ => None,
        }
    }

    /// Whether this is the constant `v` exactly.
    pub fn is_const(&self, v: f64) -> bool {
        // Exact comparison: the identities of 0 and 1 only apply to exact constants.
        self.as_const()
            .is_some_and(|c| c.to_bits() == v.to_bits() || (c == 0.0 && v == 0.0))
    }

    /// The unique nodes reachable from `roots`, children before parents.
    pub fn topological(roots: &[Expr]) -> Vec<Expr> {
        let mut seen: HashMap<*const Inner, ()> = HashMap::new();
        let mut order = Vec::new();
        let mut stack: Vec<(Expr, bool)> = roots.iter().rev().map(|r| (r.clone(), false)).collect();
        while let Some((e, expanded)) = stack.pop() {
            let key = Arc::as_ptr(&e.0);
            if expanded {
                if seen.insert(key, ()).is_none() {
                    order.push(e);
                }
                continue;
            }
            if seen.contains_key(&key) {
                continue;
            }
            stack.push((e.clone(), true));
            for c in e.node().children().into_iter().rev() {
                if !seen.contains_key(&Arc::as_ptr(&c.0)) {
                    stack.push((c.clone(), false));
                }
            }
        }
        order
    }

    /// The number of distinct nodes of this expression's graph.
    pub fn node_count(&self) -> usize {
        Self::topological(std::slice::from_ref(self)).len()
    }

    /// The symbols this expression depends on, sorted.
    pub fn symbols(&self) -> Vec<String> {
        let mut names: Vec<String> = Self::topological(std::slice::from_ref(self))
            .iter()
            .filter_map(|e| e.as_symbol().map(str::to_owned))
            .collect();
        names.sort();
        names
    }

    /// Rebuilds `roots` bottom-up, replacing each node by `leaf(node)` when that returns
    /// `Some`, else by the same operation on the rebuilt children (re-simplified).
    pub fn map_many(roots: &[Expr], leaf: &mut dyn FnMut(&Expr) -> Option<Expr>) -> Vec<Expr> {
        let order = Self::topological(roots);
        let mut done: HashMap<*const Inner, Expr> = HashMap::with_capacity(order.len());
        for e in &order {
            let new = match leaf(e) {
                Some(r) => r,
                None => {
                    let get = |c: &Expr| {
                        done.get(&Arc::as_ptr(&c.0))
                            .cloned()
                            .unwrap_or_else(|| c.clone())
                    };
                    rebuild(e.node(), get)
                }
            };
            done.insert(Arc::as_ptr(&e.0), new);
        }
        roots
            .iter()
            .map(|r| {
                done.get(&Arc::as_ptr(&r.0))
                    .cloned()
                    .unwrap_or_else(|| r.clone())
            })
            .collect()
    }

    /// Replaces symbols by expressions (`None` keeps the symbol).
    pub fn substitute(&self, value: &dyn Fn(&str) -> Option<Expr>) -> Expr {
        Self::substitute_many(std::slice::from_ref(self), value)
            .pop()
            .unwrap_or_else(|| self.clone())
    }

    /// [`substitute`](Self::substitute) on several roots sharing one memo.
    pub fn substitute_many(roots: &[Expr], value: &dyn Fn(&str) -> Option<Expr>) -> Vec<Expr> {
        Self::map_many(roots, &mut |e| e.as_symbol().and_then(value))
    }

    /// The exact derivative with respect to the symbol `var`.
    pub fn diff(&self, var: &str) -> Expr {
        Self::diff_many(std::slice::from_ref(self), var)
            .pop()
            .unwrap_or_else(Expr::zero)
    }

    /// The derivatives of several roots with respect to `var`, sharing one memo (so a
    /// Jacobian column costs one pass over the graph).
    pub fn diff_many(roots: &[Expr], var: &str) -> Vec<Expr> {
        Self::diff_many_memo(roots, var, &mut HashMap::new())
    }

    /// [`diff_many`](Self::diff_many) with a memo kept by the caller: `memo` maps nodes
    /// to their derivatives with respect to `var` (always the same `var` for one memo),
    /// and a node found in it is not traversed again. The Lie brackets of a basis
    /// differentiate operands that share most of their graph; one memo per variable
    /// makes each node's derivative a single computation for all of them.
    pub fn diff_many_memo<H: std::hash::BuildHasher>(
        roots: &[Expr],
        var: &str,
        memo: &mut HashMap<Expr, Expr, H>,
    ) -> Vec<Expr> {
        let zero = Expr::zero();
        let mut stack: Vec<(Expr, bool)> = roots.iter().rev().map(|r| (r.clone(), false)).collect();
        while let Some((e, expanded)) = stack.pop() {
            if memo.contains_key(&e) {
                continue;
            }
            if !expanded {
                let children = e.node().children();
                stack.push((e.clone(), true));
                for c in children.into_iter().rev() {
                    if !memo.contains_key(c) {
                        stack.push((c.clone(), false));
                    }
                }
                continue;
            }
            // Every child was pushed after `e` and so is in `memo` now.
            let get = |c: &Expr| memo.get(c).cloned().unwrap_or_else(Expr::zero);
            let de = {
                use Node::*;
                match e.node() {
                    Const(_) => zero.clone(),
                    Sym(s) => {
                        if &**s == var {
                            Expr::one()
                        } else {
                            zero.clone()
                        }
                    }
                    Add(a, b) => get(a) + get(b),
                    Sub(a, b) => get(a) - get(b),
                    Mul(a, b) => get(a) * b.clone() + a.clone() * get(b),
                    Div(a, b) => {
                        let (da, db) = (get(a), get(b));
                        if db.is_zero() {
                            da / b.clone()
                        } else {
                            (da * b.clone() - a.clone() * db) / b.clone().powi(2)
                        }
                    }
                    Neg(a) => -get(a),
                    Powi(a, n) => {
                        let da = get(a);
                        if da.is_zero() {
                            zero.clone()
                        } else {
                            Expr::constant(f64::from(*n)) * a.clone().powi(n - 1) * da
                        }
                    }
                    Sqrt(a) => get(a) / (Expr::constant(2.0) * e.clone()),
                    Sin(a) => a.clone().cos() * get(a),
                    Cos(a) => -(a.clone().sin() * get(a)),
                    Exp(a) => e.clone() * get(a),
                    Ln(a) => get(a) / a.clone(),
                    Atan2(y, x) => {
                        let (dy, dx) = (get(y), get(x));
                        if dy.is_zero() && dx.is_zero() {
                            zero.clone()
                        } else {
                            (x.clone() * dy - y.clone() * dx)
                                / (x.clone().powi(2) + y.clone().powi(2))
                        }
                    }
                }
            };
            memo.insert(e, de);
        }
        roots
            .iter()
            .map(|r| memo.get(r).cloned().unwrap_or_else(Expr::zero))
            .collect()
    }

    /// Evaluates at `f64` with symbol values from `value`.
    ///
    /// # Errors
    ///
    /// [`EvalError::UnboundSymbol`] for the first symbol (children before parents) that
    /// `value` has no value for.
    pub fn eval(&self, value: &dyn Fn(&str) -> Option<f64>) -> Result<f64, EvalError> {
        self.eval_generic(value)
    }

    /// Evaluates over any [`Real`] scalar (`f64`, a jet, another expression), with
    /// symbol values from `value`, by compiling to a [`Program`] and running it once.
    ///
    /// # Errors
    ///
    /// As [`eval`](Self::eval).
    pub fn eval_generic<S: Real>(&self, value: &dyn Fn(&str) -> Option<S>) -> Result<S, EvalError> {
        let (mut inputs, mut unbound) = (Vec::new(), None);
        let program = Program::compile(std::slice::from_ref(self), &mut |name| {
            match value(name) {
                Some(v) => inputs.push(v),
                None => {
                    unbound.get_or_insert_with(|| name.to_owned());
                }
            }
            inputs.len().saturating_sub(1)
        });
        if let Some(name) = unbound {
            return Err(EvalError::UnboundSymbol { name });
        }
        Ok(program.run(&inputs)?.pop().unwrap_or_else(S::zero))
    }

    /// The first part of this expression (children before parents) that depends on no
    /// symbol and is not a finite constant. The constructors fold every operation on
    /// constants whose result is finite, so such a part has an infinite or NaN value:
    /// `1e308*10` (folded to infinity), `1/0`, `ln(0)`, `sqrt(-1)`.
    pub fn non_finite_part(&self) -> Option<Expr> {
        let mut symbolic: HashSet<*const Inner> = HashSet::new();
        for e in Self::topological(std::slice::from_ref(self)) {
            let depends = e.as_symbol().is_some()
                || e.node()
                    .children()
                    .iter()
                    .any(|c| symbolic.contains(&Arc::as_ptr(&c.0)));
            if depends {
                symbolic.insert(Arc::as_ptr(&e.0));
            } else if !e.as_const().is_some_and(f64::is_finite) {
                return Some(e);
            }
        }
        None
    }

    fn order_key(&self) -> (u8, &str, u64) {
        match self.node() {
            Node::Const(_) => (0, "", 0),
            Node::Sym(s) => (1, s, 0),
            Node::Powi(a, _) if a.as_symbol().is_some() => {
                (2, a.as_symbol().unwrap_or(""), self.hash())
            }
            _ => (3, "", self.hash()),
        }
    }

    fn ordered(a: Expr, b: Expr) -> (Expr, Expr) {
        if b.order_key() < a.order_key() {
            (b, a)
        } else {
            (a, b)
        }
    }

    fn add_impl(a: Expr, b: Expr) -> Expr {
        if let (Some(x), Some(y)) = (a.as_const(), b.as_const()) {
            return Expr::constant(x + y);
        }
        if a.is_zero() {
            return b;
        }
        if b.is_zero() {
            return a;
        }
        if a == b {
            return Expr::constant(2.0) * a;
        }
        if let Node::Neg(c) = b.node() {
            return a - c.clone();
        }
        if let Node::Neg(c) = a.node() {
            return b - c.clone();
        }
        if let Some(c) = b.as_const().filter(|c| *c < 0.0) {
            return a - Expr::constant(-c);
        }
        // a + (-c) x = a - c x, either side.
        if let Node::Mul(l, r) = b.node() {
            if let Some(c) = l.as_const().filter(|c| *c < 0.0) {
                return a - Expr::constant(-c) * r.clone();
            }
        }
        if let Node::Mul(l, r) = a.node() {
            if let Some(c) = l.as_const().filter(|c| *c < 0.0) {
                return b - Expr::constant(-c) * r.clone();
            }
        }
        if let Some(c) = a.as_const().filter(|c| *c < 0.0) {
            return b - Expr::constant(-c);
        }
        let (a, b) = Self::ordered(a, b);
        intern(Node::Add(a, b))
    }

    fn sub_impl(a: Expr, b: Expr) -> Expr {
        if let (Some(x), Some(y)) = (a.as_const(), b.as_const()) {
            return Expr::constant(x - y);
        }
        if b.is_zero() {
            return a;
        }
        if a.is_zero() {
            return -b;
        }
        if a == b {
            return Expr::zero();
        }
        if let Node::Neg(c) = b.node() {
            return a + c.clone();
        }
        if let Node::Neg(c) = a.node() {
            return -(c.clone() + b);
        }
        intern(Node::Sub(a, b))
    }

    fn mul_impl(a: Expr, b: Expr) -> Expr {
        if let (Some(x), Some(y)) = (a.as_const(), b.as_const()) {
            return Expr::constant(x * y);
        }
        if a.is_zero() || b.is_zero() {
            return Expr::zero();
        }
        if a.is_const(1.0) {
            return b;
        }
        if b.is_const(1.0) {
            return a;
        }
        if a.is_const(-1.0) {
            return -b;
        }
        if b.is_const(-1.0) {
            return -a;
        }
        if let Node::Neg(c) = a.node() {
            return -(c.clone() * b);
        }
        if let Node::Neg(c) = b.node() {
            return -(a * c.clone());
        }
        if a == b {
            return a.powi(2);
        }
        let (a, b) = Self::ordered(a, b);
        // c1 * (c2 * x) = (c1 c2) * x; c * (x / d) = (c / d) * x for constant d.
        if let (Some(c1), Node::Mul(l, r)) = (a.as_const(), b.node()) {
            if let Some(c2) = l.as_const() {
                return Expr::constant(c1 * c2) * r.clone();
            }
        }
        if let (Some(c), Node::Div(x, d)) = (a.as_const(), b.node()) {
            if let Some(d) = d.as_const().filter(|d| *d != 0.0) {
                return Expr::constant(c / d) * x.clone();
            }
        }
        // x^m * x^n = x^(m+n) (also x * x^n).
        let (base_a, pa) = a.as_power();
        let (base_b, pb) = b.as_power();
        if base_a == base_b && a.as_const().is_none() {
            return base_a.powi(pa + pb);
        }
        intern(Node::Mul(a, b))
    }

    /// `(base, n)` with `self = base^n` (`n = 1` when not a power).
    fn as_power(&self) -> (Expr, i32) {
        match self.node() {
            Node::Powi(a, n) => (a.clone(), *n),
            _ => (self.clone(), 1),
        }
    }

    fn div_impl(a: Expr, b: Expr) -> Expr {
        if let (Some(x), Some(y)) = (a.as_const(), b.as_const()) {
            if y != 0.0 {
                return Expr::constant(x / y);
            }
        }
        if b.is_const(1.0) {
            return a;
        }
        if b.is_const(-1.0) {
            return -a;
        }
        if a.is_zero() {
            return Expr::zero();
        }
        if let Node::Neg(c) = a.node() {
            return -(c.clone() / b);
        }
        if let Node::Neg(c) = b.node() {
            return -(a / c.clone());
        }
        // (c x) / d = (c / d) x for constants c, d.
        if let (Some(d), Node::Mul(l, r)) = (b.as_const(), a.node()) {
            if let Some(c) = l.as_const().filter(|_| d != 0.0) {
                return Expr::constant(c / d) * r.clone();
            }
        }
        if a.is_const(1.0) {
            if let Node::Powi(base, n) = b.node() {
                return base.clone().powi(-n);
            }
        }
        intern(Node::Div(a, b))
    }

    fn neg_impl(a: Expr) -> Expr {
        match a.node() {
            Node::Const(c) => Expr::constant(-c),
            Node::Neg(b) => b.clone(),
            Node::Sub(x, y) => intern(Node::Sub(y.clone(), x.clone())),
            Node::Mul(c, x) if c.as_const().is_some() => {
                Expr::constant(-c.as_const().unwrap_or(0.0)) * x.clone()
            }
            _ => intern(Node::Neg(a)),
        }
    }

    fn unary(a: Expr, fold: fn(f64) -> f64, make: fn(Expr) -> Node) -> Expr {
        match a.as_const() {
            // Fold only where the result is exact enough to print (finite).
            Some(c) if fold(c).is_finite() => Expr::constant(fold(c)),
            _ => intern(make(a)),
        }
    }
}

/// Rebuilds `node` with children mapped by `get`, through the simplifying constructors.
fn rebuild(node: &Node, get: impl Fn(&Expr) -> Expr) -> Expr {
    use Node::*;
    match node {
        Const(c) => Expr::constant(*c),
        Sym(s) => Expr::symbol(s),
        Add(a, b) => get(a) + get(b),
        Sub(a, b) => get(a) - get(b),
        Mul(a, b) => get(a) * get(b),
        Div(a, b) => get(a) / get(b),
        Neg(a) => -get(a),
        Powi(a, n) => get(a).powi(*n),
        Sqrt(a) => get(a).sqrt(),
        Sin(a) => get(a).sin(),
        Cos(a) => get(a).cos(),
        Exp(a) => get(a).exp(),
        Ln(a) => get(a).ln(),
        Atan2(y, x) => get(y).atan2(get(x)),
    }
}

impl Add for Expr {
    type Output = Expr;
    fn add(self, rhs: Expr) -> Expr {
        Expr::add_impl(self, rhs)
    }
}
impl Sub for Expr {
    type Output = Expr;
    fn sub(self, rhs: Expr) -> Expr {
        Expr::sub_impl(self, rhs)
    }
}
impl Mul for Expr {
    type Output = Expr;
    fn mul(self, rhs: Expr) -> Expr {
        Expr::mul_impl(self, rhs)
    }
}
impl Div for Expr {
    type Output = Expr;
    fn div(self, rhs: Expr) -> Expr {
        Expr::div_impl(self, rhs)
    }
}
impl Neg for Expr {
    type Output = Expr;
    fn neg(self) -> Expr {
        Expr::neg_impl(self)
    }
}
impl AddAssign for Expr {
    fn add_assign(&mut self, rhs: Expr) {
        *self = self.clone() + rhs;
    }
}
impl SubAssign for Expr {
    fn sub_assign(&mut self, rhs: Expr) {
        *self = self.clone() - rhs;
    }
}
impl MulAssign for Expr {
    fn mul_assign(&mut self, rhs: Expr) {
        *self = self.clone() * rhs;
    }
}
impl DivAssign for Expr {
    fn div_assign(&mut self, rhs: Expr) {
        *self = self.clone() / rhs;
    }
}
impl Zero for Expr {
    fn zero() -> Self {
        Expr::constant(0.0)
    }
    fn is_zero(&self) -> bool {
        self.as_const() == Some(0.0)
    }
}
impl One for Expr {
    fn one() -> Self {
        Expr::constant(1.0)
    }
}

impl Real for Expr {
    fn from_f64(v: f64) -> Self {
        Expr::constant(v)
    }
    fn sqrt(self) -> Self {
        Expr::unary(self, f64::sqrt, Node::Sqrt)
    }
    fn sin(self) -> Self {
        Expr::unary(self, f64::sin, Node::Sin)
    }
    fn cos(self) -> Self {
        Expr::unary(self, f64::cos, Node::Cos)
    }
    fn exp(self) -> Self {
        Expr::unary(self, f64::exp, Node::Exp)
    }
    fn ln(self) -> Self {
        Expr::unary(self, f64::ln, Node::Ln)
    }
    fn atan2(self, x: Self) -> Self {
        match (self.as_const(), x.as_const()) {
            (Some(y), Some(x)) => Expr::constant(y.atan2(x)),
            _ => intern(Node::Atan2(self, x)),
        }
    }
    fn powi(self, n: i32) -> Self {
        if n == 0 {
            return Expr::one();
        }
        if n == 1 {
            return self;
        }
        if let Some(c) = self.as_const() {
            let v = c.powi(n);
            if v.is_finite() {
                return Expr::constant(v);
            }
        }
        match self.node() {
            Node::Powi(a, m) => match m.checked_mul(n) {
                Some(k) => a.clone().powi(k),
                None => intern(Node::Powi(self, n)),
            },
            Node::Neg(a) if n % 2 == 0 => a.clone().powi(n),
            _ => intern(Node::Powi(self, n)),
        }
    }
}

// ---------------------------------------------------------------------------------------
// Printing.

/// Binding strength for the printer: higher binds tighter.
fn precedence(e: &Expr) -> u8 {
    match e.node() {
        Node::Add(..) | Node::Sub(..) => 1,
        Node::Mul(a, _) if a.as_const().is_some_and(|c| c < 0.0) => 3,
        Node::Mul(..) | Node::Div(..) => 2,
        Node::Neg(_) => 3,
        Node::Const(c) if *c < 0.0 => 3,
        Node::Powi(..) => 4,
        _ => 5,
    }
}

/// Formats a constant as briefly as it round-trips (`2`, `0.5`, `1e-20`). A constant
/// folded to a non-finite value (`1e308*1e308`) prints as an expression that folds back
/// to it, `(1e308*10)`, `(-1e308*10)` or `(1e308*10 - 1e308*10)`: printed as `inf` or
/// `NaN` it would read back as a symbol (and `1/0` is not folded).
pub fn format_number(c: f64) -> String {
    if c.is_nan() {
        return "(1e308*10 - 1e308*10)".to_owned();
    }
    if c.is_infinite() {
        return if c > 0.0 { "(1e308*10)" } else { "(-1e308*10)" }.to_owned();
    }
    if c == c.trunc() && c.abs() < 1e15 {
        format!("{c:.0}")
    } else {
        format!("{c}")
    }
}

fn write_child(f: &mut fmt::Formatter<'_>, e: &Expr, min: u8) -> fmt::Result {
    if precedence(e) < min {
        write!(f, "({e})")
    } else {
        write!(f, "{e}")
    }
}

impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use Node::*;
        match self.node() {
            Const(c) => f.write_str(&format_number(*c)),
            Sym(s) => f.write_str(s),
            Add(a, b) => {
                write_child(f, a, 1)?;
                // `a + -x - y` reads `a - x - y` (the same value).
                let right = b.to_string();
                match right.strip_prefix('-') {
                    Some(rest) => write!(f, " - {rest}"),
                    None => write!(f, " + {right}"),
                }
            }
            Sub(a, b) => {
                write_child(f, a, 1)?;
                f.write_str(" - ")?;
                write_child(f, b, 2)
            }
            Mul(a, b) => {
                write_child(f, a, 2)?;
                f.write_str("*")?;
                write_child(f, b, 3)
            }
            Div(a, b) => {
                write_child(f, a, 2)?;
                f.write_str("/")?;
                write_child(f, b, 4)
            }
            Neg(a) => {
                f.write_str("-")?;
                write_child(f, a, 3)
            }
            Powi(a, n) => {
                write_child(f, a, 5)?;
                if *n < 0 {
                    write!(f, "^({n})")
                } else {
                    write!(f, "^{n}")
                }
            }
            Sqrt(a) => write!(f, "sqrt({a})"),
            Sin(a) => write!(f, "sin({a})"),
            Cos(a) => write!(f, "cos({a})"),
            Exp(a) => write!(f, "exp({a})"),
            Ln(a) => write!(f, "ln({a})"),
            Atan2(y, x) => write!(f, "atan2({y}, {x})"),
        }
    }
}

impl fmt::Debug for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "Expr({self})")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn x() -> Expr {
        Expr::symbol("x")
    }
    fn y() -> Expr {
        Expr::symbol("y")
    }

    #[test]
    fn hash_consing_shares_nodes() {
        let a = (x() + y()).sin() * x();
        let b = x() * (y() + x()).sin();
        assert_eq!(a, b);
        assert!(Arc::ptr_eq(&a.0, &b.0));
    }

    #[test]
    fn identities_of_zero_and_one() {
        assert_eq!(x() + Expr::zero(), x());
        assert_eq!(x() * Expr::one(), x());
        assert!((x() * Expr::zero()).is_zero());
        assert!((x() - x()).is_zero());
        assert_eq!(x() / Expr::one(), x());
        assert_eq!(x().powi(1), x());
        assert_eq!(x().powi(0), Expr::one());
        assert_eq!(-(-x()), x());
        assert_eq!(x() * x(), x().powi(2));
        assert_eq!(
            (Expr::from_f64(2.0) * Expr::from_f64(3.0)).as_const(),
            Some(6.0)
        );
        assert_eq!(
            Expr::from_f64(2.0) * (Expr::from_f64(3.0) * x()),
            Expr::from_f64(6.0) * x()
        );
    }

    #[test]
    fn derivative_rules() {
        let e = x().sin() * y().powi(3) + (x() / y()).ln() + y().atan2(x()) + x().sqrt().exp();
        let (xv, yv) = (0.7_f64, 1.3_f64);
        let at = |n: &str| match n {
            "x" => Some(xv),
            "y" => Some(yv),
            _ => None,
        };
        let dx = e.diff("x").eval(&at).unwrap_or(f64::NAN);
        let expected = xv.cos() * yv.powi(3) + 1.0 / xv - yv / (xv * xv + yv * yv)
            + xv.sqrt().exp() / (2.0 * xv.sqrt());
        // Exact symbolic derivative vs. the hand derivative: rounding only.
        assert!((dx - expected).abs() < 1e-13, "{dx} vs {expected}");
        let dy = e.diff("y").eval(&at).unwrap_or(f64::NAN);
        let expected_y = 3.0 * xv.sin() * yv * yv - 1.0 / yv + xv / (xv * xv + yv * yv);
        assert!((dy - expected_y).abs() < 1e-13, "{dy} vs {expected_y}");
    }

    #[test]
    fn printer_parenthesises_by_precedence() {
        let e = (x() - (y() - x())) * (x() + y()) / (x() * y());
        assert_eq!(e.to_string(), "(x - (y - x))*(x + y)/(x*y)");
        assert_eq!((-(x() + y())).to_string(), "-(x + y)");
        assert_eq!((x() + y()).powi(-2).to_string(), "(x + y)^(-2)");
    }

    #[test]
    fn non_finite_parts_are_found() {
        let c = Expr::constant;
        assert_eq!(
            (x() + c(1e308) * c(10.0)).non_finite_part(),
            Some(c(f64::INFINITY))
        );
        let recip = c(1.0) / c(0.0);
        assert_eq!((x() * recip.clone()).non_finite_part(), Some(recip));
        let ln0 = c(0.0).ln();
        assert_eq!((ln0.clone().exp() * y()).non_finite_part(), Some(ln0));
        assert_eq!((x() * c(0.0).sqrt() + y().ln()).non_finite_part(), None);
    }

    #[test]
    fn unbound_symbol_is_an_error() {
        assert_eq!(
            x().eval(&|_| None),
            Err(EvalError::UnboundSymbol { name: "x".into() })
        );
    }
}
