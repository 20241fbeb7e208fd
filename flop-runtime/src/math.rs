//! The elementary functions on `f64` that `std` provides as inherent methods and `core`
//! does not, as a trait, so that the same code (the runtime's and the generated) builds
//! with and without `std`.
//!
//! With `std`, the inherent methods take precedence over a trait's, so `x.sin()` is
//! `f64::sin` and importing [`Real`] changes nothing (hence the
//! `#[allow(unused_imports)]` next to each `use`). Without `std` the trait's methods are
//! the ones found; they forward to nalgebra's `ComplexField` and `RealField`, which call
//! `libm` (the crate's `libm` feature).

use nalgebra::{ComplexField, RealField};

/// `f64`'s elementary functions for builds without `std`.
pub trait Real: Copy {
    /// sin x.
    fn sin(self) -> Self;
    /// cos x.
    fn cos(self) -> Self;
    /// tan x.
    fn tan(self) -> Self;
    /// asin x.
    fn asin(self) -> Self;
    /// acos x.
    fn acos(self) -> Self;
    /// atan x.
    fn atan(self) -> Self;
    /// sinh x.
    fn sinh(self) -> Self;
    /// cosh x.
    fn cosh(self) -> Self;
    /// tanh x.
    fn tanh(self) -> Self;
    /// eˣ.
    fn exp(self) -> Self;
    /// ln x.
    fn ln(self) -> Self;
    /// √x.
    fn sqrt(self) -> Self;
    /// 1 for x ≥ +0, −1 for x ≤ −0, NaN for NaN (as `f64::signum`).
    fn signum(self) -> Self;
    /// xⁿ.
    fn powi(self, n: i32) -> Self;
    /// xʸ.
    fn powf(self, y: Self) -> Self;
    /// atan2(self, x), the angle of (x, self).
    fn atan2(self, x: Self) -> Self;
    /// √(x² + y²).
    fn hypot(self, y: Self) -> Self;
    /// The largest integer ≤ x.
    fn floor(self) -> Self;
}

impl Real for f64 {
    fn sin(self) -> f64 {
        ComplexField::sin(self)
    }
    fn cos(self) -> f64 {
        ComplexField::cos(self)
    }
    fn tan(self) -> f64 {
        ComplexField::tan(self)
    }
    fn asin(self) -> f64 {
        ComplexField::asin(self)
    }
    fn acos(self) -> f64 {
        ComplexField::acos(self)
    }
    fn atan(self) -> f64 {
        ComplexField::atan(self)
    }
    fn sinh(self) -> f64 {
        ComplexField::sinh(self)
    }
    fn cosh(self) -> f64 {
        ComplexField::cosh(self)
    }
    fn tanh(self) -> f64 {
        ComplexField::tanh(self)
    }
    fn exp(self) -> f64 {
        ComplexField::exp(self)
    }
    fn ln(self) -> f64 {
        ComplexField::ln(self)
    }
    fn sqrt(self) -> f64 {
        ComplexField::sqrt(self)
    }
    fn signum(self) -> f64 {
        if self.is_nan() {
            f64::NAN
        } else if self.is_sign_negative() {
            -1.0
        } else {
            1.0
        }
    }
    fn powi(self, n: i32) -> f64 {
        ComplexField::powi(self, n)
    }
    fn powf(self, y: f64) -> f64 {
        ComplexField::powf(self, y)
    }
    fn atan2(self, x: f64) -> f64 {
        RealField::atan2(self, x)
    }
    fn hypot(self, y: f64) -> f64 {
        ComplexField::hypot(self, y)
    }
    fn floor(self) -> f64 {
        ComplexField::floor(self)
    }
}

#[cfg(test)]
mod tests {
    // The test harness links `std` even when the crate is built without it; its
    // inherent `f64` methods are then the reference `x.sin()` finds.
    extern crate std;

    use super::Real;

    /// The trait's functions against `std`'s. Built without `std` (`cargo test -p
    /// flop-runtime --no-default-features --features libm --lib`, as CI runs it), the
    /// trait's are libm's, which this compares with the platform's; with `std` both
    /// sides are `std`'s.
    #[test]
    fn the_trait_agrees_with_std() {
        for &x in &[-2.5f64, -0.3, 0.0, -0.0, 0.7, 1.9, 3.0] {
            let close = |a: f64, b: f64| {
                (a - b).abs() <= 1e-15 * b.abs().max(1.0) || (a.is_nan() && b.is_nan())
            };
            assert!(close(Real::sin(x), x.sin()));
            assert!(close(Real::cos(x), x.cos()));
            assert!(close(Real::tan(x), x.tan()));
            assert!(close(Real::tanh(x), x.tanh()));
            assert!(close(Real::exp(x), x.exp()));
            assert!(close(Real::atan(x), x.atan()));
            assert!(close(Real::sinh(x), x.sinh()));
            assert!(close(Real::cosh(x), x.cosh()));
            assert!(close(Real::signum(x), x.signum()));
            assert!(close(Real::powi(x, 3), x.powi(3)));
            assert!(close(Real::atan2(x, 0.4), x.atan2(0.4)));
            assert!(close(Real::hypot(x, 0.4), x.hypot(0.4)));
            assert!(close(Real::floor(x), x.floor()));
            if x > 0.0 {
                assert!(close(Real::ln(x), x.ln()));
                assert!(close(Real::sqrt(x), x.sqrt()));
                assert!(close(Real::powf(x, 0.3), x.powf(0.3)));
            }
            if x.abs() <= 1.0 {
                assert!(close(Real::asin(x), x.asin()));
                assert!(close(Real::acos(x), x.acos()));
            }
        }
    }
}
