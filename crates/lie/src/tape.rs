//! A compiled tape: the hash-consed graph of a set of expressions flattened into
//! straight-line register code, evaluated either at one point or at [`LANES`] points at
//! once (structure of arrays), so the interpretation overhead of one instruction is
//! shared by `LANES` points and the per-instruction inner loop is plain, vectorisable
//! `f64` arithmetic.
//!
//! Registers `0..n_inputs` hold the inputs, then the constants (loaded once per
//! [`BatchScratch`]), then temporaries, which are reused after their last use. A sum or
//! difference of a product used nowhere else is one instruction (`a * b + c`,
//! `c - a * b`, `a * b - c * d`, ...): the same roundings in the same order, so the same
//! values bit for bit, with the product's store and reload saved (the bracket tapes are
//! mostly such sums: about half their instructions go).
//!
//! ```
//! use chaplygin_expr::parse::parse;
//! use chaplygin_lie::tape::Tape;
//! use approx::assert_relative_eq;
//! let e = [parse("x*y + sin(x)").unwrap(), parse("(x*y)^2").unwrap()];
//! let tape = Tape::compile(&e, &["x".into(), "y".into()], &|_| None).unwrap();
//! let mut out = [0.0; 2];
//! tape.eval(&[2.0, 3.0], &mut out, &mut Vec::new());
//! assert_relative_eq!(out[0], 6.0 + 2f64.sin());
//! assert_relative_eq!(out[1], 36.0);
//! ```

use chaplygin_expr::Real;
use chaplygin_expr::expr::{Expr, Node};
use std::collections::HashMap;
use thiserror::Error;

/// Points evaluated together by [`Tape::eval_batch`].
pub const LANES: usize = 32;

/// A lane vector: one register for [`LANES`] points.
pub type Lanes = [f64; LANES];

/// Errors of compilation.
#[derive(Debug, Clone, PartialEq, Error)]
#[non_exhaustive]
pub enum TapeError {
    /// A symbol is neither an input nor a parameter with a value.
    #[error("symbol `{name}` is neither an input ({inputs}) nor a parameter with a value")]
    UnboundSymbol {
        /// The symbol.
        name: String,
        /// The inputs, comma separated.
        inputs: String,
    },
}

#[derive(Debug, Clone, Copy)]
enum Op {
    Add(u32, u32),
    Sub(u32, u32),
    Mul(u32, u32),
    Div(u32, u32),
    Neg(u32),
    Square(u32),
    Cube(u32),
    Recip(u32),
    Powi(u32, i32),
    Sqrt(u32),
    Sin(u32),
    Cos(u32),
    Exp(u32),
    Ln(u32),
    Atan2(u32, u32),
    /// `a * b + c`: an `Add` of a product used nowhere else, fused (the same two
    /// roundings, one instruction read and one store fewer).
    MulAdd(u32, u32, u32),
    /// `a * b - c`.
    MulSub(u32, u32, u32),
    /// `c - a * b`.
    SubMul(u32, u32, u32),
    /// `a * b + c * d`.
    MulMulAdd(u32, u32, u32, u32),
    /// `a * b - c * d`.
    MulMulSub(u32, u32, u32, u32),
}

#[derive(Debug, Clone, Copy)]
struct Instr {
    op: Op,
    dst: u32,
}

/// Straight-line code for a set of output expressions of some input symbols.
#[derive(Debug, Clone)]
pub struct Tape {
    n_inputs: usize,
    n_registers: usize,
    constants: Vec<(u32, f64)>,
    instrs: Vec<Instr>,
    outputs: Vec<u32>,
}

fn operands(op: &Op) -> [Option<u32>; 4] {
    use Op::*;
    match *op {
        Add(a, b) | Sub(a, b) | Mul(a, b) | Div(a, b) | Atan2(a, b) => {
            [Some(a), Some(b), None, None]
        }
        Neg(a)
        | Square(a)
        | Cube(a)
        | Recip(a)
        | Powi(a, _)
        | Sqrt(a)
        | Sin(a)
        | Cos(a)
        | Exp(a)
        | Ln(a) => [Some(a), None, None, None],
        MulAdd(a, b, c) | MulSub(a, b, c) | SubMul(a, b, c) => [Some(a), Some(b), Some(c), None],
        MulMulAdd(a, b, c, d) | MulMulSub(a, b, c, d) => [Some(a), Some(b), Some(c), Some(d)],
    }
}

/// `op` with every operand replaced by `f(operand)`.
fn map_operands(op: Op, f: impl Fn(u32) -> u32) -> Op {
    use Op::*;
    match op {
        Add(a, b) => Add(f(a), f(b)),
        Sub(a, b) => Sub(f(a), f(b)),
        Mul(a, b) => Mul(f(a), f(b)),
        Div(a, b) => Div(f(a), f(b)),
        Atan2(a, b) => Atan2(f(a), f(b)),
        Neg(a) => Neg(f(a)),
        Square(a) => Square(f(a)),
        Cube(a) => Cube(f(a)),
        Recip(a) => Recip(f(a)),
        Powi(a, n) => Powi(f(a), n),
        Sqrt(a) => Sqrt(f(a)),
        Sin(a) => Sin(f(a)),
        Cos(a) => Cos(f(a)),
        Exp(a) => Exp(f(a)),
        Ln(a) => Ln(f(a)),
        MulAdd(a, b, c) => MulAdd(f(a), f(b), f(c)),
        MulSub(a, b, c) => MulSub(f(a), f(b), f(c)),
        SubMul(a, b, c) => SubMul(f(a), f(b), f(c)),
        MulMulAdd(a, b, c, d) => MulMulAdd(f(a), f(b), f(c), f(d)),
        MulMulSub(a, b, c, d) => MulMulSub(f(a), f(b), f(c), f(d)),
    }
}

/// Operations numbered `k` are encoded as `OPBIT | k` among register numbers until
/// registers are allocated.
const OPBIT: u32 = 1 << 31;

/// Fuses every `Add` or `Sub` of a product used nowhere else (not an output either)
/// with that product ([`Op::MulAdd`] and the others): the same operations on the same
/// values in the same order, so the same results bit for bit, with the product's
/// instruction, its store and its reload gone. Addition commutes exactly in IEEE 754, so
/// `c + a * b` is `a * b + c`. Operation numbers in the result refer to the kept
/// operations; `outputs` are renumbered in place.
fn fuse_products(pending: Vec<Op>, outputs: &mut [u32]) -> Vec<Op> {
    let op_index = |a: u32| (a & OPBIT != 0).then_some((a & !OPBIT) as usize);
    let mut uses = vec![0usize; pending.len()];
    for a in pending
        .iter()
        .flat_map(|op| operands(op).into_iter().flatten())
        .chain(outputs.iter().copied())
    {
        if let Some(u) = op_index(a).and_then(|k| uses.get_mut(k)) {
            // Outputs count as uses: a product that is an output is never absorbed.
            *u += 1;
        }
    }
    // The product `a * b` that operand `x` names, when `x` is used only once.
    let product = |x: u32| match op_index(x).map(|k| (pending.get(k), uses.get(k))) {
        Some((Some(&Op::Mul(a, b)), Some(1))) => Some((a, b)),
        _ => None,
    };
    let mut absorbed = vec![false; pending.len()];
    let mut absorb = |x: u32| {
        if let Some(f) = op_index(x).and_then(|k| absorbed.get_mut(k)) {
            *f = true;
        }
    };
    let mut fused: Vec<Op> = Vec::with_capacity(pending.len());
    // The fused forms of `u + v` and `u - v`: both operands products, the first, the
    // second (`c + a * b` is `a * b + c`).
    type Both = fn(u32, u32, u32, u32) -> Op;
    type One = fn(u32, u32, u32) -> Op;
    for &op in &pending {
        let (u, v, both, first, second): (u32, u32, Both, One, One) = match op {
            Op::Add(u, v) => (u, v, Op::MulMulAdd, Op::MulAdd, Op::MulAdd),
            Op::Sub(u, v) => (u, v, Op::MulMulSub, Op::MulSub, Op::SubMul),
            _ => {
                fused.push(op);
                continue;
            }
        };
        let f = match (product(u), product(v)) {
            (Some((a, b)), Some((c, d))) => {
                absorb(u);
                absorb(v);
                both(a, b, c, d)
            }
            (Some((a, b)), None) => {
                absorb(u);
                first(a, b, v)
            }
            (None, Some((a, b))) => {
                absorb(v);
                second(a, b, u)
            }
            (None, None) => op,
        };
        fused.push(f);
    }
    // Renumber: kept operations in their order (an absorbed product's operands come
    // before it, so before the operation that absorbed it).
    let mut new_index = vec![0u32; pending.len()];
    let mut next = 0u32;
    for (n, gone) in new_index.iter_mut().zip(&absorbed) {
        *n = next;
        if !gone {
            next += 1;
        }
    }
    let renumber = |a: u32| match op_index(a).and_then(|k| new_index.get(k)) {
        Some(&n) => OPBIT | n,
        None => a,
    };
    for o in outputs.iter_mut() {
        *o = renumber(*o);
    }
    fused
        .into_iter()
        .zip(&absorbed)
        .filter(|(_, gone)| !**gone)
        .map(|(op, _)| map_operands(op, renumber))
        .collect()
}

impl Tape {
    /// Compiles `outputs` as functions of `inputs`; any other symbol must have a value
    /// from `parameter` (it becomes a constant).
    pub fn compile(
        outputs: &[Expr],
        inputs: &[String],
        parameter: &dyn Fn(&str) -> Option<f64>,
    ) -> Result<Self, TapeError> {
        let order = Expr::topological(outputs);
        let index_of_input: HashMap<&str, usize> = inputs
            .iter()
            .enumerate()
            .map(|(i, s)| (s.as_str(), i))
            .collect();
        // Value slot of each node: Input(i), Const(c) or Op.
        enum Slot {
            Reg(u32),
            Pending(usize),
        }
        let mut slot: HashMap<Expr, Slot> = HashMap::with_capacity(order.len());
        let mut constants: Vec<(u32, f64)> = Vec::new();
        let mut const_reg: HashMap<u64, u32> = HashMap::new();
        let mut pending: Vec<Op> = Vec::new();
        let mut next = inputs.len() as u32;
        let mut constant = |v: f64, next: &mut u32, constants: &mut Vec<(u32, f64)>| -> u32 {
            *const_reg.entry(v.to_bits()).or_insert_with(|| {
                let r = *next;
                *next += 1;
                constants.push((r, v));
                r
            })
        };
        // First pass: inputs and constants get fixed registers; operations are numbered.
        // Operation operands refer to `Reg` (fixed) or `Pending(k)` (operation k) slots,
        // encoded as u32 with the top bit marking "operation".
        let enc = |s: &Slot| match s {
            Slot::Reg(r) => *r,
            Slot::Pending(k) => OPBIT | *k as u32,
        };
        for e in &order {
            let get = |c: &Expr, slot: &HashMap<Expr, Slot>| slot.get(c).map(enc).unwrap_or(0);
            let s = match e.node() {
                Node::Const(c) => Slot::Reg(constant(*c, &mut next, &mut constants)),
                Node::Sym(name) => match index_of_input.get(&**name) {
                    Some(&i) => Slot::Reg(i as u32),
                    None => match parameter(name) {
                        Some(v) => Slot::Reg(constant(v, &mut next, &mut constants)),
                        None => {
                            return Err(TapeError::UnboundSymbol {
                                name: name.to_string(),
                                inputs: inputs.join(", "),
                            });
                        }
                    },
                },
                node => {
                    let op = match node {
                        Node::Add(a, b) => Op::Add(get(a, &slot), get(b, &slot)),
                        Node::Sub(a, b) => Op::Sub(get(a, &slot), get(b, &slot)),
                        Node::Mul(a, b) => Op::Mul(get(a, &slot), get(b, &slot)),
                        Node::Div(a, b) => Op::Div(get(a, &slot), get(b, &slot)),
                        Node::Atan2(a, b) => Op::Atan2(get(a, &slot), get(b, &slot)),
                        Node::Neg(a) => Op::Neg(get(a, &slot)),
                        Node::Powi(a, 2) => Op::Square(get(a, &slot)),
                        Node::Powi(a, 3) => Op::Cube(get(a, &slot)),
                        Node::Powi(a, -1) => Op::Recip(get(a, &slot)),
                        Node::Powi(a, n) => Op::Powi(get(a, &slot), *n),
                        Node::Sqrt(a) => Op::Sqrt(get(a, &slot)),
                        Node::Sin(a) => Op::Sin(get(a, &slot)),
                        Node::Cos(a) => Op::Cos(get(a, &slot)),
                        Node::Exp(a) => Op::Exp(get(a, &slot)),
                        Node::Ln(a) => Op::Ln(get(a, &slot)),
                        Node::Const(_) | Node::Sym(_) => continue,
                    };
                    pending.push(op);
                    Slot::Pending(pending.len() - 1)
                }
            };
            slot.insert(e.clone(), s);
        }
        let fixed = next;
        let mut output_codes: Vec<u32> = outputs
            .iter()
            .map(|o| slot.get(o).map(enc).unwrap_or(0))
            .collect();
        let pending = fuse_products(pending, &mut output_codes);
        // Last use of each operation's value; outputs live to the end. (Operation numbers
        // are indices into `pending`, so every `get_mut` below finds its entry.)
        let mut last_use: Vec<usize> = (0..pending.len()).collect();
        for (k, op) in pending.iter().enumerate() {
            for a in operands(op).into_iter().flatten() {
                if a & OPBIT != 0 {
                    if let Some(u) = last_use.get_mut((a & !OPBIT) as usize) {
                        *u = k;
                    }
                }
            }
        }
        for &o in &output_codes {
            if o & OPBIT != 0 {
                if let Some(u) = last_use.get_mut((o & !OPBIT) as usize) {
                    *u = usize::MAX;
                }
            }
        }
        // Linear-scan register allocation. `reg_of[k]` is pushed when operation `k` is
        // placed; operands are earlier operations (topological order), already placed.
        let mut reg_of: Vec<u32> = Vec::with_capacity(pending.len());
        let mut free: Vec<u32> = Vec::new();
        let mut n_registers = fixed;
        let mut instrs = Vec::with_capacity(pending.len());
        let resolve = |a: u32, reg_of: &[u32]| {
            if a & OPBIT != 0 {
                reg_of.get((a & !OPBIT) as usize).copied().unwrap_or(0)
            } else {
                a
            }
        };
        let mut dying: Vec<Vec<usize>> = vec![Vec::new(); pending.len()];
        for (k, &l) in last_use.iter().enumerate() {
            // Outputs (`usize::MAX`) never die.
            if let Some(d) = dying.get_mut(l) {
                d.push(k);
            }
        }
        for (op, dying_here) in pending.iter().zip(&dying) {
            let dst = free.pop().unwrap_or_else(|| {
                n_registers += 1;
                n_registers - 1
            });
            reg_of.push(dst);
            let op = map_operands(*op, |a| resolve(a, &reg_of));
            instrs.push(Instr { op, dst });
            // Values whose last use was this instruction free their registers; a value
            // never used (and not an output) is freed right away.
            free.extend(dying_here.iter().filter_map(|&d| reg_of.get(d)));
        }
        let outputs = output_codes.iter().map(|&o| resolve(o, &reg_of)).collect();
        Ok(Self {
            n_inputs: inputs.len(),
            n_registers: n_registers as usize,
            constants,
            instrs,
            outputs,
        })
    }

    /// The number of inputs.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// The number of outputs.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// The number of instructions (operations after common-subexpression sharing and the
    /// fusion of products into sums).
    pub fn len(&self) -> usize {
        self.instrs.len()
    }

    /// Whether the tape has no operations (all outputs are inputs or constants).
    pub fn is_empty(&self) -> bool {
        self.instrs.is_empty()
    }

    /// The number of registers.
    pub fn n_registers(&self) -> usize {
        self.n_registers
    }

    /// Evaluates at one point: `inputs` (length `n_inputs`) into `out` (length
    /// `n_outputs`), using `scratch` as the register file, on any [`Real`] scalar that is
    /// `Copy` (`f64`, or [`DoubleDouble`](crate::double_double::DoubleDouble) to
    /// re-evaluate the same code in higher precision; the constants are the `f64` ones
    /// the expressions hold).
    #[allow(
        clippy::indexing_slicing,
        reason = "every register named by the tape (constants, operands, destinations, \
                  outputs) is below `n_registers` (`compile` numbers them so), and `scratch` \
                  is resized to `n_registers` first"
    )]
    pub fn eval<S: Real + Copy>(&self, inputs: &[S], out: &mut [S], scratch: &mut Vec<S>) {
        scratch.clear();
        scratch.resize(self.n_registers, S::zero());
        for (r, v) in scratch.iter_mut().zip(inputs.iter().take(self.n_inputs)) {
            *r = *v;
        }
        for &(r, v) in &self.constants {
            scratch[r as usize] = S::from_f64(v);
        }
        let g = |s: &[S], a: u32| s[a as usize];
        for ins in &self.instrs {
            let s = scratch.as_slice();
            let v = match ins.op {
                Op::Add(a, b) => g(s, a) + g(s, b),
                Op::Sub(a, b) => g(s, a) - g(s, b),
                Op::Mul(a, b) => g(s, a) * g(s, b),
                Op::Div(a, b) => g(s, a) / g(s, b),
                Op::Atan2(a, b) => g(s, a).atan2(g(s, b)),
                Op::Neg(a) => -g(s, a),
                Op::Square(a) => g(s, a) * g(s, a),
                Op::Cube(a) => g(s, a) * g(s, a) * g(s, a),
                Op::Recip(a) => S::one() / g(s, a),
                Op::Powi(a, n) => g(s, a).powi(n),
                Op::Sqrt(a) => g(s, a).sqrt(),
                Op::Sin(a) => g(s, a).sin(),
                Op::Cos(a) => g(s, a).cos(),
                Op::Exp(a) => g(s, a).exp(),
                Op::Ln(a) => g(s, a).ln(),
                Op::MulAdd(a, b, c) => g(s, a) * g(s, b) + g(s, c),
                Op::MulSub(a, b, c) => g(s, a) * g(s, b) - g(s, c),
                Op::SubMul(a, b, c) => g(s, c) - g(s, a) * g(s, b),
                Op::MulMulAdd(a, b, c, d) => g(s, a) * g(s, b) + g(s, c) * g(s, d),
                Op::MulMulSub(a, b, c, d) => g(s, a) * g(s, b) - g(s, c) * g(s, d),
            };
            scratch[ins.dst as usize] = v;
        }
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = scratch[r as usize];
        }
    }

    /// [`eval`](Self::eval) at `W` points at once on any scalar (structure of arrays:
    /// `inputs[i][l]` is input `i` of point `l`, likewise `out`): what a batch of
    /// double-double rechecks runs, the instructions read once for `W` points. Every lane
    /// computes exactly what [`eval`](Self::eval) computes at its point.
    #[allow(
        clippy::indexing_slicing,
        reason = "every register named by the tape (constants, operands, destinations, \
                  outputs) is below `n_registers` (`compile` numbers them so), and `scratch` \
                  is resized to `n_registers` first"
    )]
    pub fn eval_lanes<S: Real + Copy, const W: usize>(
        &self,
        inputs: &[[S; W]],
        out: &mut [[S; W]],
        scratch: &mut Vec<[S; W]>,
    ) {
        scratch.clear();
        scratch.resize(self.n_registers, [S::zero(); W]);
        for (r, v) in scratch.iter_mut().zip(inputs.iter().take(self.n_inputs)) {
            *r = *v;
        }
        for &(r, v) in &self.constants {
            scratch[r as usize] = [S::from_f64(v); W];
        }
        for ins in &self.instrs {
            let s = scratch.as_slice();
            let g = |a: u32| &s[a as usize];
            let v: [S; W] = match ins.op {
                Op::Add(a, b) => map2(g(a), g(b), |x, y| x + y),
                Op::Sub(a, b) => map2(g(a), g(b), |x, y| x - y),
                Op::Mul(a, b) => map2(g(a), g(b), |x, y| x * y),
                Op::Div(a, b) => map2(g(a), g(b), |x, y| x / y),
                Op::Atan2(a, b) => map2(g(a), g(b), |x, y| x.atan2(y)),
                Op::Neg(a) => g(a).map(|x| -x),
                Op::Square(a) => g(a).map(|x| x * x),
                Op::Cube(a) => g(a).map(|x| x * x * x),
                Op::Recip(a) => g(a).map(|x| S::one() / x),
                Op::Powi(a, n) => g(a).map(|x| x.powi(n)),
                Op::Sqrt(a) => g(a).map(|x| x.sqrt()),
                Op::Sin(a) => g(a).map(|x| x.sin()),
                Op::Cos(a) => g(a).map(|x| x.cos()),
                Op::Exp(a) => g(a).map(|x| x.exp()),
                Op::Ln(a) => g(a).map(|x| x.ln()),
                Op::MulAdd(a, b, c) => map3(g(a), g(b), g(c), |x, y, z| x * y + z),
                Op::MulSub(a, b, c) => map3(g(a), g(b), g(c), |x, y, z| x * y - z),
                Op::SubMul(a, b, c) => map3(g(a), g(b), g(c), |x, y, z| z - x * y),
                Op::MulMulAdd(a, b, c, d) => {
                    map4(g(a), g(b), g(c), g(d), |x, y, z, w| x * y + z * w)
                }
                Op::MulMulSub(a, b, c, d) => {
                    map4(g(a), g(b), g(c), g(d), |x, y, z, w| x * y - z * w)
                }
            };
            scratch[ins.dst as usize] = v;
        }
        for (o, &r) in out.iter_mut().zip(&self.outputs) {
            *o = scratch[r as usize];
        }
    }

    /// A register file for [`eval_batch`](Self::eval_batch) with the constants loaded.
    pub fn batch_scratch(&self) -> BatchScratch {
        let mut scratch = BatchScratch { regs: Vec::new() };
        self.fit(&mut scratch);
        scratch
    }

    /// Makes `scratch` hold at least this tape's registers: a register file made by
    /// another (smaller) tape is grown and gets this tape's constants, so that indexing
    /// it by this tape's register numbers stays in range. (Its values are meaningful only
    /// if it was made by [`batch_scratch`](Self::batch_scratch) of this tape.)
    fn fit(&self, scratch: &mut BatchScratch) {
        if scratch.regs.len() < self.n_registers {
            scratch.regs.resize(self.n_registers, [0.0; LANES]);
            for &(r, v) in &self.constants {
                if let Some(reg) = scratch.regs.get_mut(r as usize) {
                    *reg = [v; LANES];
                }
            }
        }
    }

    /// Mutable access to the input lanes of `scratch`: fill input `i`, lane `l` with the
    /// `i`-th coordinate of point `l`, then call [`run_batch`](Self::run_batch).
    pub fn batch_inputs<'a>(&self, scratch: &'a mut BatchScratch) -> &'a mut [Lanes] {
        self.fit(scratch);
        // In range after `fit`: the inputs are the first registers.
        scratch.regs.get_mut(..self.n_inputs).unwrap_or_default()
    }

    /// Runs the tape on the inputs loaded into `scratch` for [`LANES`] points.
    #[allow(
        clippy::indexing_slicing,
        reason = "operand registers are below `n_registers` (`compile` numbers them so) and \
                  `fit` makes `regs` that long; an operand is never its own instruction's \
                  destination (a register is freed only after the instruction that last \
                  reads it), so `a > d` in the `hi` branch"
    )]
    pub fn run_batch(&self, scratch: &mut BatchScratch) {
        self.fit(scratch);
        let regs = &mut scratch.regs;
        for ins in &self.instrs {
            let d = ins.dst as usize;
            let (lo, rest) = regs.split_at_mut(d);
            let Some((dst, hi)) = rest.split_first_mut() else {
                continue;
            };
            let (lo, hi): (&[Lanes], &[Lanes]) = (lo, hi);
            let get = |a: u32| -> &Lanes {
                let a = a as usize;
                if a < d { &lo[a] } else { &hi[a - d - 1] }
            };
            match ins.op {
                Op::Add(a, b) => lanes2(dst, get(a), get(b), |x, y| x + y),
                Op::Sub(a, b) => lanes2(dst, get(a), get(b), |x, y| x - y),
                Op::Mul(a, b) => lanes2(dst, get(a), get(b), |x, y| x * y),
                Op::Div(a, b) => lanes2(dst, get(a), get(b), |x, y| x / y),
                Op::Atan2(a, b) => lanes2(dst, get(a), get(b), f64::atan2),
                Op::Neg(a) => lanes1(dst, get(a), |x| -x),
                Op::Square(a) => lanes1(dst, get(a), |x| x * x),
                Op::Cube(a) => lanes1(dst, get(a), |x| x * x * x),
                Op::Recip(a) => lanes1(dst, get(a), |x| 1.0 / x),
                Op::Powi(a, n) => lanes1(dst, get(a), |x| x.powi(n)),
                Op::Sqrt(a) => lanes1(dst, get(a), f64::sqrt),
                Op::Sin(a) => lanes1(dst, get(a), f64::sin),
                Op::Cos(a) => lanes1(dst, get(a), f64::cos),
                Op::Exp(a) => lanes1(dst, get(a), f64::exp),
                Op::Ln(a) => lanes1(dst, get(a), f64::ln),
                Op::MulAdd(a, b, c) => *dst = map3(get(a), get(b), get(c), |x, y, z| x * y + z),
                Op::MulSub(a, b, c) => *dst = map3(get(a), get(b), get(c), |x, y, z| x * y - z),
                Op::SubMul(a, b, c) => *dst = map3(get(a), get(b), get(c), |x, y, z| z - x * y),
                Op::MulMulAdd(a, b, c, d) => {
                    *dst = map4(get(a), get(b), get(c), get(d), |x, y, z, w| x * y + z * w);
                }
                Op::MulMulSub(a, b, c, d) => {
                    *dst = map4(get(a), get(b), get(c), get(d), |x, y, z, w| x * y - z * w);
                }
            }
        }
    }

    /// Appends lane `lane` of the outputs `outputs` of the last
    /// [`run_batch`](Self::run_batch) to `out`.
    pub fn gather(
        &self,
        scratch: &BatchScratch,
        outputs: std::ops::Range<usize>,
        lane: usize,
        out: &mut Vec<f64>,
    ) {
        let lane = lane.min(LANES - 1);
        if let Some(regs) = self.outputs.get(outputs) {
            out.extend(regs.iter().map(|&r| {
                scratch
                    .regs
                    .get(r as usize)
                    .and_then(|reg| reg.get(lane))
                    .map_or(f64::NAN, |&v| v)
            }));
        }
    }

    /// Output `o` of the last [`run_batch`](Self::run_batch), for all lanes (NaN for an
    /// `o` past [`n_outputs`](Self::n_outputs), or a `scratch` of another, smaller tape).
    pub fn batch_output<'a>(&self, scratch: &'a BatchScratch, o: usize) -> &'a Lanes {
        static NAN_LANES: Lanes = [f64::NAN; LANES];
        self.outputs
            .get(o)
            .and_then(|&r| scratch.regs.get(r as usize))
            .unwrap_or(&NAN_LANES)
    }

    /// Evaluates at up to [`LANES`] points: `points[l]` is point `l`, `out[l]` receives
    /// its outputs (convenience wrapper over [`run_batch`](Self::run_batch)).
    pub fn eval_batch(&self, points: &[&[f64]], out: &mut [Vec<f64>], scratch: &mut BatchScratch) {
        let inputs = self.batch_inputs(scratch);
        for (i, lane) in inputs.iter_mut().enumerate() {
            for (v, p) in lane.iter_mut().zip(points) {
                *v = p.get(i).copied().unwrap_or(0.0);
            }
        }
        self.run_batch(scratch);
        for (l, (o, _)) in out.iter_mut().zip(points).take(LANES).enumerate() {
            o.clear();
            o.extend((0..self.outputs.len()).map(|k| {
                self.batch_output(scratch, k)
                    .get(l)
                    .map_or(f64::NAN, |&v| v)
            }));
        }
    }
}

#[inline(always)]
fn map2<S: Copy, const W: usize>(a: &[S; W], b: &[S; W], f: impl Fn(S, S) -> S) -> [S; W] {
    let mut out = *a;
    for ((o, x), y) in out.iter_mut().zip(a).zip(b) {
        *o = f(*x, *y);
    }
    out
}

#[inline(always)]
fn map3<S: Copy, const W: usize>(
    a: &[S; W],
    b: &[S; W],
    c: &[S; W],
    f: impl Fn(S, S, S) -> S,
) -> [S; W] {
    let mut out = *a;
    for (((o, x), y), z) in out.iter_mut().zip(a).zip(b).zip(c) {
        *o = f(*x, *y, *z);
    }
    out
}

#[inline(always)]
fn map4<S: Copy, const W: usize>(
    a: &[S; W],
    b: &[S; W],
    c: &[S; W],
    d: &[S; W],
    f: impl Fn(S, S, S, S) -> S,
) -> [S; W] {
    let mut out = *a;
    for ((((o, x), y), z), w) in out.iter_mut().zip(a).zip(b).zip(c).zip(d) {
        *o = f(*x, *y, *z, *w);
    }
    out
}

#[inline(always)]
fn lanes1(d: &mut Lanes, a: &Lanes, f: impl Fn(f64) -> f64) {
    *d = a.map(f);
}

#[inline(always)]
fn lanes2(d: &mut Lanes, a: &Lanes, b: &Lanes, f: impl Fn(f64, f64) -> f64) {
    *d = map2(a, b, f);
}

/// The register file of a batched evaluation.
#[derive(Debug, Clone)]
pub struct BatchScratch {
    regs: Vec<Lanes>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use chaplygin_expr::parse::parse;

    #[test]
    fn a_scratch_of_a_smaller_tape_does_not_panic() {
        let vars: Vec<String> = ["x", "y"].iter().map(|s| (*s).to_string()).collect();
        let small = Tape::compile(&[Expr::symbol("x")], &vars, &|_| None);
        let big = ["(x*y + 2)^2 - sin(x)", "x/y"]
            .iter()
            .map(|t| parse(t).unwrap_or_else(|_| Expr::constant(f64::NAN)))
            .collect::<Vec<_>>();
        let big = Tape::compile(&big, &vars, &|_| None);
        let (Ok(small), Ok(big)) = (small, big) else {
            return;
        };
        assert!(small.n_registers() < big.n_registers());
        let mut scratch = small.batch_scratch();
        for lane in big.batch_inputs(&mut scratch) {
            *lane = [0.5; LANES];
        }
        big.run_batch(&mut scratch);
        let mut out = vec![0.0; 2];
        big.eval(&[0.5, 0.5], &mut out, &mut Vec::new());
        // Grown and given `big`'s constants: the same values as a scratch of its own.
        assert_eq!(big.batch_output(&scratch, 0)[0].to_bits(), out[0].to_bits());
        assert!(big.batch_output(&scratch, 2).iter().all(|v| v.is_nan()));
    }

    #[test]
    fn products_used_once_are_fused_with_the_same_roundings() {
        let vars: Vec<String> = ["x", "y", "z", "w"]
            .iter()
            .map(|s| (*s).to_string())
            .collect();
        // Each of the first five outputs a sum or difference of products used nowhere
        // else; `x*z` is an output itself (never absorbed) and `(y+w)*(x+z)` is used twice
        // (kept).
        let texts = [
            "x*y + z",
            "z - y*w",
            "x*w - y",
            "z*w + 2*x",
            "3*x - 5*z",
            "x*z",
            "x*z + y",
            "(y + w)*(x + z) + 1",
            "(y + w)*(x + z) - 1",
        ];
        let exprs: Vec<Expr> = texts
            .iter()
            .map(|t| parse(t).unwrap_or_else(|_| Expr::constant(f64::NAN)))
            .collect();
        let Ok(tape) = Tape::compile(&exprs, &vars, &|_| None) else {
            panic!("compiles");
        };
        let dbg = format!("{tape:?}");
        for fused in ["MulAdd", "SubMul", "MulSub", "MulMulAdd", "MulMulSub"] {
            assert_eq!(
                dbg.matches(&format!("op: {fused}(")).count(),
                1,
                "{fused} in {dbg}"
            );
        }
        // Five fused instructions, then `x*z`, `x*z + y`, the two sums, their product and
        // the two outputs of it.
        assert_eq!(tape.len(), 12, "{dbg}");
        let direct = |x: f64, y: f64, z: f64, w: f64| {
            let p = (y + w) * (x + z);
            [
                x * y + z,
                z - y * w,
                x * w - y,
                z * w + 2.0 * x,
                3.0 * x - 5.0 * z,
                x * z,
                x * z + y,
                p + 1.0,
                p - 1.0,
            ]
        };
        let mut scratch = tape.batch_scratch();
        let points: Vec<[f64; 4]> = (0..LANES)
            .map(|k| {
                let t = k as f64;
                [
                    0.1 + t.sin(),
                    1.0 / (1.0 + t),
                    -0.3 * t.cos(),
                    1e-3 * t - 0.01,
                ]
            })
            .collect();
        let refs: Vec<&[f64]> = points.iter().map(|p| p.as_slice()).collect();
        let mut out = vec![Vec::new(); LANES];
        tape.eval_batch(&refs, &mut out, &mut scratch);
        let mut single = vec![0.0; exprs.len()];
        for (p, batch) in points.iter().zip(&out) {
            tape.eval(p, &mut single, &mut Vec::new());
            let want = direct(p[0], p[1], p[2], p[3]);
            for (k, w) in want.iter().enumerate() {
                let tree = exprs[k]
                    .eval(&|n| vars.iter().position(|v| v == n).map(|i| p[i]))
                    .unwrap_or(f64::NAN);
                assert_eq!(single[k].to_bits(), batch[k].to_bits(), "{}", texts[k]);
                assert_eq!(single[k].to_bits(), tree.to_bits(), "{}", texts[k]);
                // The hand-written expression may order a commutative sum differently
                // (exact in IEEE 754) but rounds the same products and sums.
                assert_eq!(single[k].to_bits(), w.to_bits(), "{}", texts[k]);
            }
        }
    }

    #[test]
    fn batch_equals_scalar_equals_tree() {
        let texts = [
            "sqrt(x^2 + y^2) - 2",
            "(2 - sqrt(x^2 + y^2))^2 + z^2 - 1",
            "atan2(y, x)*exp(-z)/(1 + x^2)^3",
            "x^(-1) + y^5 + ln(1 + z^2)*cos(x*y)",
        ];
        let exprs: Vec<Expr> = texts
            .iter()
            .map(|t| parse(t).unwrap_or_else(|_| Expr::constant(f64::NAN)))
            .collect();
        let vars: Vec<String> = ["x", "y", "z"].iter().map(|s| (*s).to_string()).collect();
        let tape = Tape::compile(&exprs, &vars, &|_| None);
        assert!(tape.is_ok());
        let Ok(tape) = tape else { return };
        let pts: Vec<Vec<f64>> = (0..40)
            .map(|k| {
                let t = f64::from(k);
                vec![0.3 + 0.05 * t, -0.7 + 0.03 * t, 0.1 * t.sin()]
            })
            .collect();
        let mut scratch = tape.batch_scratch();
        let refs: Vec<&[f64]> = pts.iter().take(LANES).map(Vec::as_slice).collect();
        let mut out = vec![Vec::new(); LANES];
        tape.eval_batch(&refs, &mut out, &mut scratch);
        let mut single = vec![0.0; exprs.len()];
        let mut regs = Vec::new();
        for (p, o) in refs.iter().zip(&out) {
            tape.eval(p, &mut single, &mut regs);
            for (k, e) in exprs.iter().enumerate() {
                let tree = e
                    .eval(&|n| vars.iter().position(|v| v == n).map(|i| p[i]))
                    .unwrap_or(f64::NAN);
                // The same operations in the same order: identical results.
                assert_eq!(single[k].to_bits(), o[k].to_bits());
                // The tree evaluator may associate differently only through the
                // canonical operand order, which is the same graph: rounding at most.
                assert!((single[k] - tree).abs() <= 1e-12 * tree.abs().max(1.0));
            }
        }
    }
}
