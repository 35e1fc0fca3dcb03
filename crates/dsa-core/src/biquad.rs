//! A second-order IIR section (biquad) in transposed direct form II.
//!
//! Coefficients ([`Biquad`]) are separate from state ([`Df2tState`]) so one design can
//! drive several channels and a retune keeps the memory.
//!
//! # Sign convention
//!
//! The transfer function is
//!
//! ```text
//!          b0 + b1 z⁻¹ + b2 z⁻²
//! H(z) = ------------------------
//!           1 + a1 z⁻¹ + a2 z⁻²
//! ```
//!
//! i.e. `a1` and `a2` are the denominator coefficients **as written**, with a plus sign,
//! and the difference equation is `y[n] = b0 x[n] + b1 x[n−1] + b2 x[n−2] − a1 y[n−1] − a2
//! y[n−2]`. (Some libraries store the negated values; these do not.)
//!
//! Transposed direct form II, per sample:
//!
//! ```text
//! y  = b0·x + s1
//! s1 = b1·x − a1·y + s2
//! s2 = b2·x − a2·y
//! ```

/// Biquad coefficients, see the [module docs](self) for the sign convention.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Biquad {
    /// Numerator coefficient of z⁰.
    pub b0: f32,
    /// Numerator coefficient of z⁻¹.
    pub b1: f32,
    /// Numerator coefficient of z⁻².
    pub b2: f32,
    /// Denominator coefficient of z⁻¹ (plus sign, see module docs).
    pub a1: f32,
    /// Denominator coefficient of z⁻² (plus sign, see module docs).
    pub a2: f32,
}

/// The two delay registers of a transposed direct form II section.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Df2tState {
    /// First register.
    pub s1: f32,
    /// Second register.
    pub s2: f32,
}

impl Df2tState {
    /// All-zero state.
    pub const ZERO: Self = Df2tState { s1: 0.0, s2: 0.0 };

    /// Whether both registers hold finite numbers.
    #[must_use]
    pub fn is_finite(&self) -> bool {
        self.s1.is_finite() && self.s2.is_finite()
    }
}

impl Biquad {
    /// The identity filter `H(z) = 1`.
    pub const IDENTITY: Self = Biquad {
        b0: 1.0,
        b1: 0.0,
        b2: 0.0,
        a1: 0.0,
        a2: 0.0,
    };

    /// Builds `f32` coefficients from `f64` design values `[b0, b1, b2, a1, a2]`.
    #[must_use]
    pub fn from_f64(ba: [f64; 5]) -> Self {
        Biquad {
            b0: ba[0] as f32,
            b1: ba[1] as f32,
            b2: ba[2] as f32,
            a1: ba[3] as f32,
            a2: ba[4] as f32,
        }
    }

    /// Processes one sample, updating `state`.
    ///
    /// ```
    /// use dsa_core::biquad::{Biquad, Df2tState};
    /// // One-sample delay: H(z) = z⁻¹.
    /// let d = Biquad { b0: 0.0, b1: 1.0, b2: 0.0, a1: 0.0, a2: 0.0 };
    /// let mut s = Df2tState::ZERO;
    /// assert_eq!(d.process(&mut s, 3.0), 0.0);
    /// assert_eq!(d.process(&mut s, 0.0), 3.0);
    /// ```
    #[inline]
    pub fn process(&self, state: &mut Df2tState, x: f32) -> f32 {
        let y = self.b0 * x + state.s1;
        state.s1 = self.b1 * x - self.a1 * y + state.s2;
        state.s2 = self.b2 * x - self.a2 * y;
        y
    }

    /// Processes one sample and returns the output one step ahead, `b0·x + s1` after the
    /// update: the value the filter would output next if the input stayed at `x`.
    ///
    /// For a zero-order-hold design (`b0 = 0`) this is exactly the continuous system's
    /// output at the **end** of the hold interval of `x`: when `x` describes the period
    /// that just ended, the result is the output at the start of the next period, with
    /// no extra sample of delay.
    ///
    /// ```
    /// use dsa_core::biquad::{Biquad, Df2tState};
    /// // One-sample delay H(z) = z⁻¹: the look-ahead output is the current input.
    /// let d = Biquad { b0: 0.0, b1: 1.0, b2: 0.0, a1: 0.0, a2: 0.0 };
    /// let mut s = Df2tState::ZERO;
    /// assert_eq!(d.process_ahead(&mut s, 3.0), 3.0);
    /// ```
    #[inline]
    pub fn process_ahead(&self, state: &mut Df2tState, x: f32) -> f32 {
        self.process(state, x);
        self.b0 * x + state.s1
    }

    /// DC gain `H(1) = (b0 + b1 + b2) / (1 + a1 + a2)`, in `f64`.
    ///
    /// ```
    /// use dsa_core::biquad::Biquad;
    /// assert_eq!(Biquad::IDENTITY.dc_gain(), 1.0);
    /// ```
    #[must_use]
    pub fn dc_gain(&self) -> f64 {
        let num = f64::from(self.b0) + f64::from(self.b1) + f64::from(self.b2);
        let den = 1.0 + f64::from(self.a1) + f64::from(self.a2);
        num / den
    }

    /// Frequency response `H(e^{jθ})` at normalised angular frequency `theta = ω·T`
    /// (rad/sample), as `(re, im)` in `f64`.
    ///
    /// ```
    /// use dsa_core::biquad::Biquad;
    /// let (re, im) = Biquad::IDENTITY.response(0.3);
    /// assert!((re - 1.0).abs() < 1e-12 && im.abs() < 1e-12);
    /// ```
    #[must_use]
    pub fn response(&self, theta: f64) -> (f64, f64) {
        // z⁻¹ = e^{−jθ}
        let (c1, s1) = (libm::cos(theta), -libm::sin(theta));
        let (c2, s2) = (libm::cos(2.0 * theta), -libm::sin(2.0 * theta));
        let (b0, b1, b2) = (f64::from(self.b0), f64::from(self.b1), f64::from(self.b2));
        let (a1, a2) = (f64::from(self.a1), f64::from(self.a2));
        let nr = b0 + b1 * c1 + b2 * c2;
        let ni = b1 * s1 + b2 * s2;
        let dr = 1.0 + a1 * c1 + a2 * c2;
        let di = a1 * s1 + a2 * s2;
        let d2 = dr * dr + di * di;
        ((nr * dr + ni * di) / d2, (ni * dr - nr * di) / d2)
    }

    /// Whether both poles lie strictly inside the unit circle (Jury's conditions for a
    /// second-order denominator `1 + a1 z⁻¹ + a2 z⁻²`).
    #[must_use]
    pub fn is_stable(&self) -> bool {
        let (a1, a2) = (self.a1, self.a2);
        a2.abs() < 1.0 && a1.abs() < 1.0 + a2
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    // A one-pole low-pass y = 0.5 x + 0.5 y[n-1] written as a biquad: its impulse
    // response is 0.5^(n+1) exactly (powers of two are exact in f32).
    #[test]
    fn impulse_response_matches_difference_equation() {
        let q = Biquad {
            b0: 0.5,
            b1: 0.0,
            b2: 0.0,
            a1: -0.5,
            a2: 0.0,
        };
        let mut s = Df2tState::ZERO;
        let mut expect = 0.5f32;
        for n in 0..20 {
            let y = q.process(&mut s, if n == 0 { 1.0 } else { 0.0 });
            assert_eq!(y, expect);
            expect *= 0.5;
        }
    }

    // Jury: a pole pair at radius 0.9 is stable, at radius 1.01 is not.
    #[test]
    fn stability_test() {
        let r: f32 = 0.9;
        let stable = Biquad {
            a1: -2.0 * r * 0.5,
            a2: r * r,
            ..Biquad::IDENTITY
        };
        assert!(stable.is_stable());
        let r: f32 = 1.01;
        let unstable = Biquad {
            a1: -2.0 * r * 0.5,
            a2: r * r,
            ..Biquad::IDENTITY
        };
        assert!(!unstable.is_stable());
    }

    // The frequency response of the difference equation, measured by driving the filter
    // with a long cosine and projecting its steady state, equals `response()`.
    #[test]
    fn response_matches_simulation() {
        let q = Biquad {
            b0: 0.2,
            b1: 0.3,
            b2: -0.1,
            a1: -0.9,
            a2: 0.3,
        };
        let theta = 0.37f64;
        let mut s = Df2tState::ZERO;
        let (mut re, mut im) = (0.0f64, 0.0f64);
        let n_total = 4000;
        let n_skip = 1000;
        for n in 0..n_total {
            let x = libm::cos(theta * n as f64);
            let y = f64::from(q.process(&mut s, x as f32));
            if n >= n_skip {
                re += y * libm::cos(theta * n as f64);
                im -= y * libm::sin(theta * n as f64);
            }
        }
        let m = (n_total - n_skip) as f64 / 2.0;
        let (er, ei) = q.response(theta);
        assert!((re / m - er).abs() < 2e-3, "{} vs {}", re / m, er);
        assert!((im / m - ei).abs() < 2e-3, "{} vs {}", im / m, ei);
    }
}
