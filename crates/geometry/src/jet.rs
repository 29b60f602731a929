//! Second-order jets in three variables: forward-mode automatic differentiation that
//! turns the one generic definition of `phi` into its exact gradient and Hessian.
//!
//! A [`Jet<S>`] carries a value, its gradient and its (symmetric) Hessian with respect
//! to three seed variables. It is itself a [`Real`], so any function written over
//! `Real` can be evaluated on jets; the inner scalar `S` may be `f64` or, in
//! `chaplygin-lie`, a symbolic expression (then the result is the symbolic derivative).
//!
//! ```
//! use chaplygin_geometry::jet::value_gradient_hessian;
//! use chaplygin_geometry::Real;
//! use nalgebra::Vector3;
//! use approx::assert_relative_eq;
//!
//! // phi(x) = x1^2 x2 + sin(x3)
//! let (v, g, h) = value_gradient_hessian(
//!     |x| x[0].clone().square() * x[1].clone() + x[2].clone().sin(),
//!     &Vector3::new(1.0, 2.0, 0.0),
//! );
//! assert_relative_eq!(v, 2.0);
//! assert_relative_eq!(g, Vector3::new(4.0, 1.0, 1.0));
//! assert_relative_eq!(h[(0, 1)], 2.0);
//! assert_relative_eq!(h[(0, 0)], 4.0);
//! ```

// Every index here is into the fixed-size gradient `[S; 3]` and packed Hessian `[S; 6]`:
// either `std::array::from_fn`'s own index (below the array's length by construction) or
// an entry of the constant `PAIRS` (each below 3).
#![allow(
    clippy::indexing_slicing,
    reason = "fixed-size arrays indexed by from_fn's index or by the constant PAIRS"
)]

use crate::Real;
use nalgebra::{Matrix3, Vector3};
use num_traits::{One, Zero};
use std::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// Index of entry `(i, j)`, `i <= j`, in the packed upper triangle of a 3x3 matrix.
const fn packed(i: usize, j: usize) -> usize {
    match (i, j) {
        (0, 0) => 0,
        (0, 1) | (1, 0) => 1,
        (0, 2) | (2, 0) => 2,
        (1, 1) => 3,
        (1, 2) | (2, 1) => 4,
        _ => 5,
    }
}
const PAIRS: [(usize, usize); 6] = [(0, 0), (0, 1), (0, 2), (1, 1), (1, 2), (2, 2)];

/// A value with its exact gradient and Hessian in three variables.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet<S> {
    /// The value.
    pub v: S,
    /// First derivatives.
    pub g: [S; 3],
    /// Second derivatives, packed upper triangle `(00, 01, 02, 11, 12, 22)`.
    pub h: [S; 6],
}

impl<S: Real> Jet<S> {
    /// A constant (all derivatives zero).
    pub fn constant(v: S) -> Self {
        Self {
            v,
            g: std::array::from_fn(|_| S::zero()),
            h: std::array::from_fn(|_| S::zero()),
        }
    }

    /// The seed variable number `i` (0, 1 or 2) at value `v`.
    pub fn variable(v: S, i: usize) -> Self {
        let mut j = Self::constant(v);
        if let Some(gi) = j.g.get_mut(i) {
            *gi = S::one();
        }
        j
    }

    /// The gradient as a vector.
    pub fn gradient(&self) -> Vector3<S> {
        Vector3::new(self.g[0].clone(), self.g[1].clone(), self.g[2].clone())
    }

    /// The Hessian as a symmetric matrix.
    pub fn hessian(&self) -> Matrix3<S> {
        Matrix3::from_fn(|i, j| self.h[packed(i, j)].clone())
    }

    /// `f(self)` given `f`, `f'` and `f''` at the value: the chain rule to second order.
    fn chain(&self, f0: S, f1: &S, f2: &S) -> Self {
        let g = std::array::from_fn(|i| f1.clone() * self.g[i].clone());
        let h = std::array::from_fn(|k| {
            let (i, j) = PAIRS[k];
            f1.clone() * self.h[k].clone() + f2.clone() * self.g[i].clone() * self.g[j].clone()
        });
        Self { v: f0, g, h }
    }

    fn recip(&self) -> Self {
        let r = S::one() / self.v.clone();
        let r2 = r.clone() * r.clone();
        self.chain(r.clone(), &-r2.clone(), &(S::from_f64(2.0) * r2 * r))
    }
}

/// Evaluates `f` at `x` on jets: the value, the exact gradient and the exact Hessian.
pub fn value_gradient_hessian<S, F>(f: F, x: &Vector3<S>) -> (S, Vector3<S>, Matrix3<S>)
where
    S: Real,
    F: FnOnce(&Vector3<Jet<S>>) -> Jet<S>,
{
    let seeds = Vector3::new(
        Jet::variable(x[0].clone(), 0),
        Jet::variable(x[1].clone(), 1),
        Jet::variable(x[2].clone(), 2),
    );
    let j = f(&seeds);
    (j.v.clone(), j.gradient(), j.hessian())
}

impl<S: Real> Add for Jet<S> {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        Self {
            v: self.v + o.v,
            g: std::array::from_fn(|i| self.g[i].clone() + o.g[i].clone()),
            h: std::array::from_fn(|i| self.h[i].clone() + o.h[i].clone()),
        }
    }
}

impl<S: Real> Sub for Jet<S> {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        Self {
            v: self.v - o.v,
            g: std::array::from_fn(|i| self.g[i].clone() - o.g[i].clone()),
            h: std::array::from_fn(|i| self.h[i].clone() - o.h[i].clone()),
        }
    }
}

impl<S: Real> Neg for Jet<S> {
    type Output = Self;
    fn neg(self) -> Self {
        Self {
            v: -self.v,
            g: self.g.map(|x| -x),
            h: self.h.map(|x| -x),
        }
    }
}

// The product rule adds terms: `+` inside `Mul` is the point.
#[allow(clippy::suspicious_arithmetic_impl)]
impl<S: Real> Mul for Jet<S> {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        let g = std::array::from_fn(|i| {
            self.v.clone() * o.g[i].clone() + o.v.clone() * self.g[i].clone()
        });
        let h = std::array::from_fn(|k| {
            let (i, j) = PAIRS[k];
            self.v.clone() * o.h[k].clone()
                + o.v.clone() * self.h[k].clone()
                + self.g[i].clone() * o.g[j].clone()
                + self.g[j].clone() * o.g[i].clone()
        });
        Self {
            v: self.v * o.v,
            g,
            h,
        }
    }
}

// Quotient as product with the reciprocal jet.
#[allow(clippy::suspicious_arithmetic_impl)]
impl<S: Real> Div for Jet<S> {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        self * o.recip()
    }
}

macro_rules! assign_ops {
    ($($tr:ident $m:ident $op:tt),*) => {$(
        impl<S: Real> $tr for Jet<S> {
            fn $m(&mut self, o: Self) {
                *self = self.clone() $op o;
            }
        }
    )*};
}
assign_ops!(AddAssign add_assign +, SubAssign sub_assign -, MulAssign mul_assign *, DivAssign div_assign /);

impl<S: Real> Zero for Jet<S> {
    fn zero() -> Self {
        Self::constant(S::zero())
    }
    fn is_zero(&self) -> bool {
        self.v.is_zero() && self.g.iter().all(Zero::is_zero) && self.h.iter().all(Zero::is_zero)
    }
}

impl<S: Real> One for Jet<S> {
    fn one() -> Self {
        Self::constant(S::one())
    }
}

impl<S: Real> Real for Jet<S> {
    fn from_f64(v: f64) -> Self {
        Self::constant(S::from_f64(v))
    }
    fn sqrt(self) -> Self {
        let r = self.v.clone().sqrt();
        let f1 = S::from_f64(0.5) / r.clone();
        let f2 = -f1.clone() / (S::from_f64(2.0) * self.v.clone());
        self.chain(r, &f1, &f2)
    }
    fn sin(self) -> Self {
        let (s, c) = (self.v.clone().sin(), self.v.clone().cos());
        self.chain(s.clone(), &c, &-s)
    }
    fn cos(self) -> Self {
        let (s, c) = (self.v.clone().sin(), self.v.clone().cos());
        self.chain(c.clone(), &-s, &-c)
    }
    fn exp(self) -> Self {
        let e = self.v.clone().exp();
        self.chain(e.clone(), &e, &e)
    }
    fn ln(self) -> Self {
        let r = S::one() / self.v.clone();
        self.chain(self.v.clone().ln(), &r, &-(r.clone() * r.clone()))
    }
    fn powi(self, n: i32) -> Self {
        match n {
            0 => Self::one(),
            1 => self,
            _ => {
                let nf = S::from_f64(f64::from(n));
                let f0 = self.v.clone().powi(n);
                let f1 = nf.clone() * self.v.clone().powi(n - 1);
                let f2 = nf * S::from_f64(f64::from(n - 1)) * self.v.clone().powi(n - 2);
                self.chain(f0, &f1, &f2)
            }
        }
    }
    fn square(self) -> Self {
        self.clone() * self
    }
    fn atan2(self, x: Self) -> Self {
        // theta(y, x): theta_y = x / r, theta_x = -y / r, r = x^2 + y^2,
        // theta_yy = -2xy / r^2 = -theta_xx, theta_xy = (y^2 - x^2) / r^2.
        let y = self;
        let (yv, xv) = (y.v.clone(), x.v.clone());
        let r = xv.clone() * xv.clone() + yv.clone() * yv.clone();
        let r2 = r.clone() * r.clone();
        let ty = xv.clone() / r.clone();
        let tx = -yv.clone() / r;
        let tyy = S::from_f64(-2.0) * xv.clone() * yv.clone() / r2.clone();
        let txy = (yv.clone() * yv.clone() - xv.clone() * xv.clone()) / r2;
        let g = std::array::from_fn(|i| ty.clone() * y.g[i].clone() + tx.clone() * x.g[i].clone());
        let h = std::array::from_fn(|k| {
            let (i, j) = PAIRS[k];
            ty.clone() * y.h[k].clone()
                + tx.clone() * x.h[k].clone()
                + tyy.clone() * (y.g[i].clone() * y.g[j].clone() - x.g[i].clone() * x.g[j].clone())
                + txy.clone() * (y.g[i].clone() * x.g[j].clone() + x.g[i].clone() * y.g[j].clone())
        });
        Self {
            v: yv.atan2(xv),
            g,
            h,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Central differences of the jet gradient against the jet Hessian, and of the value
    /// against the gradient, for a function that uses every elementary operation.
    #[test]
    fn every_operation_matches_finite_differences() {
        fn f<S: Real>(x: &Vector3<S>) -> S {
            let (a, b, c) = (x[0].clone(), x[1].clone(), x[2].clone());
            (a.clone() * b.clone()).sin() + (b.clone() / (c.clone() + S::from_f64(3.0))).exp()
                - (a.clone().square() + S::one()).ln() * c.clone().cos()
                + (b.clone().square() + S::from_f64(2.0)).sqrt()
                + b.atan2(a.clone() - S::from_f64(0.3))
                + c.powi(3) / a.powi(-2)
        }
        let x = Vector3::new(0.7, -1.3, 0.4);
        let (_, g, h) = value_gradient_hessian(f, &x);
        // Step 1e-5 balances truncation (h^2 ~ 1e-10) and rounding (1e-16 / h ~ 1e-11).
        let d = 1e-5;
        for i in 0..3 {
            let mut e = Vector3::zeros();
            e[i] = d;
            let fd = (f(&(x + e)) - f(&(x - e))) / (2.0 * d);
            assert_relative_eq!(g[i], fd, epsilon = 1e-8);
            let (_, gp, _) = value_gradient_hessian(f, &(x + e));
            let (_, gm, _) = value_gradient_hessian(f, &(x - e));
            let col = (gp - gm) / (2.0 * d);
            for j in 0..3 {
                assert_relative_eq!(h[(j, i)], col[j], epsilon = 1e-7);
            }
        }
        assert_relative_eq!(h, h.transpose());
    }
}
