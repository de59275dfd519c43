//! The scalar the model equations are written in: `f64` for simulation, a forward-mode dual
//! number (num-dual) for exact Jacobian-vector products.

use num_dual::DualNum;

/// A real scalar the RHS can be evaluated in: `f64` or `num_dual::Dual64`.
pub trait Real: DualNum<Primitive = f64> + Copy {}
impl<T: DualNum<Primitive = f64> + Copy> Real for T {}

/// Lift a constant.
#[inline]
pub fn c<T: Real>(x: f64) -> T {
    T::from(x)
}

/// Smooth positive part `ε ln(1 + e^(x/ε))`: equals `max(x, 0)` to within `ε·e^(-|x|/ε)`, so a
/// closed valve leaks nothing measurable, yet its slope is finite everywhere.
#[inline]
pub fn softplus<T: Real>(x: T, eps: f64) -> T {
    let z = x.re() / eps;
    if z > 35.0 {
        x
    } else if z < -35.0 {
        // below 1e-15 of ε: the value and its slope are both negligible but stay smooth.
        (x / eps).exp() * eps
    } else {
        ((x / eps).exp() + 1.0).ln() * eps
    }
}

/// `tanh` that stays finite for dual numbers at large arguments (num-dual's derivative
/// overflows there); beyond |x| = 19 tanh is ±1 to machine precision, its slope < 1e-16.
#[inline]
pub fn tanh<T: Real>(x: T) -> T {
    let r = x.re();
    if r > 19.0 {
        c(1.0)
    } else if r < -19.0 {
        c(-1.0)
    } else {
        x.tanh()
    }
}

/// Smooth step `(1 + tanh(x/ε))/2` from 0 to 1.
#[inline]
pub fn smooth_step<T: Real>(x: T, eps: f64) -> T {
    (tanh(x / eps) + 1.0) * 0.5
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_dual::Dual64;

    #[test]
    fn softplus_is_max_with_finite_slope() {
        assert!((softplus(3.0, 0.01) - 3.0f64).abs() < 1e-12);
        assert!(softplus(-3.0, 0.01) < 1e-100);
        assert!((softplus(0.0, 0.01) - 0.01 * 2f64.ln()).abs() < 1e-15);
        let d = softplus(Dual64::new(0.0, 1.0), 0.01);
        assert!((d.eps - 0.5).abs() < 1e-12);
        let t = tanh(Dual64::new(800.0, 1.0));
        assert!(t.re == 1.0 && t.eps == 0.0);
        let t = tanh(Dual64::new(0.5, 1.0));
        assert!((t.eps - (1.0 - 0.5f64.tanh().powi(2))).abs() < 1e-15);
    }
}
