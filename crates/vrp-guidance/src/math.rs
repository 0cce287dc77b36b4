//! Small numerical building blocks used everywhere: the one angle wrap, the one planar rotation,
//! the one RK4 step, saturation, and a tiny deterministic random-number generator.
//!
//! Everything else in the crate calls these; do not write them again.

use std::f64::consts::PI;

/// Smallest signed angle: wraps `angle` (rad) into `[-π, π)`.
///
/// Fossen (2021), *Handbook of Marine Craft Hydrodynamics and Motion Control*, 2nd ed., Eq. (12.1)
/// (`ssa` in the MSS toolbox). Every angle difference in this crate goes through this function.
#[inline]
pub fn ssa(angle: f64) -> f64 {
    let a = (angle + PI).rem_euclid(2.0 * PI) - PI;
    // rem_euclid can return exactly 2π for tiny negative inputs because of rounding.
    if a >= PI {
        a - 2.0 * PI
    } else {
        a
    }
}

/// Planar rotation `R(ψ)` from body to NED (paper Eq. 7; Fossen 2021 Eq. 2.24 restricted to yaw).
///
/// Returns `[[cos ψ, −sin ψ], [sin ψ, cos ψ]]` as row-major `[[f64; 2]; 2]`.
#[inline]
pub fn rot2(psi: f64) -> [[f64; 2]; 2] {
    let (s, c) = psi.sin_cos();
    [[c, -s], [s, c]]
}

/// `R(ψ)·v`: a body-frame vector (m, m/s) expressed in NED.
#[inline]
pub fn body_to_ned(psi: f64, v: [f64; 2]) -> [f64; 2] {
    let r = rot2(psi);
    [
        r[0][0] * v[0] + r[0][1] * v[1],
        r[1][0] * v[0] + r[1][1] * v[1],
    ]
}

/// `Rᵀ(ψ)·v`: a NED vector expressed in body axes.
#[inline]
pub fn ned_to_body(psi: f64, v: [f64; 2]) -> [f64; 2] {
    let r = rot2(psi);
    [
        r[0][0] * v[0] + r[1][0] * v[1],
        r[0][1] * v[0] + r[1][1] * v[1],
    ]
}

/// Clamp `x` into `[lo, hi]` (assumes `lo ≤ hi`; NaN stays NaN so callers' finiteness checks see it).
#[inline]
pub fn sat(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

/// One classical fourth-order Runge–Kutta step of `ẋ = f(t, x)` over `h` for a fixed-size state.
///
/// Butcher (2016), *Numerical Methods for ODEs*, §23. Local error O(h⁵).
#[inline]
pub fn rk4<const N: usize>(
    f: &mut impl FnMut(f64, &[f64; N]) -> [f64; N],
    t: f64,
    x: &[f64; N],
    h: f64,
) -> [f64; N] {
    let add = |a: &[f64; N], b: &[f64; N], s: f64| -> [f64; N] {
        let mut o = *a;
        for i in 0..N {
            o[i] += s * b[i];
        }
        o
    };
    let k1 = f(t, x);
    let k2 = f(t + 0.5 * h, &add(x, &k1, 0.5 * h));
    let k3 = f(t + 0.5 * h, &add(x, &k2, 0.5 * h));
    let k4 = f(t + h, &add(x, &k3, h));
    let mut o = *x;
    for i in 0..N {
        o[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
    }
    o
}

/// The last `K` values of a pure function of one `f64`, keyed by the argument's exact bits.
///
/// An RK4 step asks for the same argument more than once whenever two stage values coincide: k₂ and
/// k₃ are both taken at `t + h/2`, and when the rate is the same number at two stages (ζ̇ on a
/// circle, to the last bit almost always) `x + h/2·k₁` and `x + h/2·k₂` are the same number too. A
/// pure function gives the same bits for the same bits, so answering from here changes no result: it
/// only skips the repeated trigonometry (the simulation uses it for the current and for ζ̇).
#[derive(Debug, Clone, Copy)]
pub struct RecentValues<V, const K: usize> {
    keys: [u64; K],
    values: [V; K],
    len: usize,
    next: usize,
}

impl<V: Copy + Default, const K: usize> Default for RecentValues<V, K> {
    fn default() -> Self {
        Self {
            keys: [0; K],
            values: [V::default(); K],
            len: 0,
            next: 0,
        }
    }
}

impl<V: Copy + Default, const K: usize> RecentValues<V, K> {
    /// `f(x)`, from the last `K` arguments seen if `x` is one of them (bit for bit), else computed
    /// and remembered in place of the oldest.
    #[inline]
    pub fn get(&mut self, x: f64, f: impl FnOnce(f64) -> V) -> V {
        let bits = x.to_bits();
        if let Some(i) = self.keys[..self.len].iter().position(|&k| k == bits) {
            return self.values[i];
        }
        let v = f(x);
        self.insert(x, v);
        v
    }

    /// Remember `value` as `f(x)` (e.g. a value the caller already had).
    #[inline]
    pub fn insert(&mut self, x: f64, value: V) {
        if K == 0 {
            return;
        }
        self.keys[self.next] = x.to_bits();
        self.values[self.next] = value;
        self.next = (self.next + 1) % K;
        self.len = (self.len + 1).min(K);
    }
}

/// A small, fast, portable pseudo-random generator (xoshiro256**, Blackman & Vigna 2018), seeded
/// through SplitMix64. Written here rather than pulled in so that a seed gives the same numbers on
/// every platform and every version of this crate.
#[derive(Debug, Clone)]
pub struct Rng {
    s: [u64; 4],
    spare_normal: Option<f64>,
}

impl Rng {
    /// A generator for `seed`; equal seeds give equal streams.
    pub fn new(seed: u64) -> Self {
        let mut z = seed;
        let mut next = || {
            z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut x = z;
            x = (x ^ (x >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            x = (x ^ (x >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            x ^ (x >> 31)
        };
        Self {
            s: [next(), next(), next(), next()],
            spare_normal: None,
        }
    }

    /// Next raw 64-bit output.
    pub fn next_u64(&mut self) -> u64 {
        let result = self.s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = self.s[1] << 17;
        self.s[2] ^= self.s[0];
        self.s[3] ^= self.s[1];
        self.s[1] ^= self.s[2];
        self.s[0] ^= self.s[3];
        self.s[2] ^= t;
        self.s[3] = self.s[3].rotate_left(45);
        result
    }

    /// Uniform in `[0, 1)`.
    pub fn uniform(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.uniform()
    }

    /// Standard normal N(0, 1) by the Box–Muller transform.
    pub fn normal(&mut self) -> f64 {
        if let Some(z) = self.spare_normal.take() {
            return z;
        }
        let u1 = 1.0 - self.uniform(); // (0, 1]: ln is finite
        let u2 = self.uniform();
        let r = (-2.0 * u1.ln()).sqrt();
        let (s, c) = (2.0 * PI * u2).sin_cos();
        self.spare_normal = Some(r * s);
        r * c
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ssa_wraps_into_half_open_interval() {
        assert_eq!(ssa(PI), -PI);
        assert_eq!(ssa(-PI), -PI);
        assert!((ssa(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-15);
        assert!((ssa(-3.0 * PI / 2.0) - PI / 2.0).abs() < 1e-15);
        assert!((ssa(1e6) - (1e6f64).sin().atan2((1e6f64).cos())).abs() < 1e-9);
        for k in -50..50 {
            let a = 0.3 + 2.0 * PI * k as f64;
            assert!((ssa(a) - 0.3).abs() < 1e-12, "k={k}");
        }
    }

    #[test]
    fn rotation_is_orthonormal_and_inverse_is_transpose() {
        let v = [1.3, -0.4];
        let w = ned_to_body(0.7, body_to_ned(0.7, v));
        assert!((w[0] - v[0]).abs() < 1e-15 && (w[1] - v[1]).abs() < 1e-15);
        let n = body_to_ned(PI / 2.0, [1.0, 0.0]);
        assert!(n[0].abs() < 1e-15 && (n[1] - 1.0).abs() < 1e-15);
    }

    #[test]
    fn recent_values_answer_repeated_arguments_without_calling_again() {
        let mut calls = 0;
        let mut memo = RecentValues::<f64, 2>::default();
        let mut f = |x: f64, memo: &mut RecentValues<f64, 2>| {
            memo.get(x, |x| {
                calls += 1;
                x.sin()
            })
        };
        assert_eq!(f(0.5, &mut memo).to_bits(), 0.5f64.sin().to_bits());
        assert_eq!(f(0.5, &mut memo).to_bits(), 0.5f64.sin().to_bits());
        f(0.25, &mut memo);
        f(0.5, &mut memo);
        // 0.0 and -0.0 are different arguments (bits), so both are computed.
        f(0.0, &mut memo);
        f(-0.0, &mut memo);
        // Two slots: 0.5 was pushed out by 0.0 and -0.0.
        f(0.5, &mut memo);
        assert_eq!(calls, 5);
    }

    #[test]
    fn rk4_is_fourth_order_on_exponential() {
        // ẋ = −x, exact e^{−t}: halving h divides the global error by ≈ 16.
        let err = |h: f64| {
            let mut x = [1.0];
            let n = (1.0 / h).round() as usize;
            for i in 0..n {
                x = rk4(&mut |_t, x: &[f64; 1]| [-x[0]], i as f64 * h, &x, h);
            }
            (x[0] - (-1.0f64).exp()).abs()
        };
        let ratio = err(0.1) / err(0.05);
        assert!((ratio - 16.0).abs() < 1.0, "ratio {ratio}");
    }

    #[test]
    fn rng_is_deterministic_and_normal_has_unit_variance() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        for _ in 0..100 {
            assert_eq!(a.next_u64(), b.next_u64());
        }
        let mut r = Rng::new(1);
        let n = 200_000;
        let (mut m, mut v) = (0.0, 0.0);
        for _ in 0..n {
            let z = r.normal();
            m += z;
            v += z * z;
        }
        m /= n as f64;
        v = v / n as f64 - m * m;
        assert!(m.abs() < 0.01 && (v - 1.0).abs() < 0.01, "mean {m} var {v}");
    }
}
