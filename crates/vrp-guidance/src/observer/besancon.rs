//! Generic core of the Besançon adaptive observer (paper Eq. 25a–25e), with `C = I` and one unknown
//! constant parameter θ.
//!
//! Besançon, De León-Morales & Huerta-Guevara (2006), "On adaptive observers for state affine systems",
//! *Int. J. Control* 79(6):581–591; Besançon (1996); used for sideslip by Martinović et al. (2024) and
//! by the paper §4. For the state-affine system
//!
//! ```text
//! ẋ = A(t) x + φ(t) + Φ(t) θ,     y = x          (x ∈ ℝᴺ measured, θ ∈ ℝ constant)   (22)
//! ```
//!
//! the observer is (with `C = I`, `Σ` symmetric positive definite):
//!
//! ```text
//! x̂̇ = A x̂ + φ + Φ θ̂ + [Λ S_θ⁻¹ Λᵀ + S_x⁻¹] Σ (y − x̂)          (25a)
//! θ̂̇ = S_θ⁻¹ Λᵀ Σ (y − x̂)                                      (25b)
//! Λ̇  = [A − S_x⁻¹ Σ] Λ + Φ                                     (25c)
//! Ṡ_x = −ρ_x S_x − Aᵀ S_x − S_x A + Σ,        S_x(0) > 0        (25d)
//! Ṡ_θ = −ρ_θ S_θ + Λᵀ Σ Λ,                    S_θ(0) > 0        (25e)
//! ```
//!
//! Why it converges (used by the tests as an *independent* prediction): with `x̃ = x̂ − x`,
//! `θ̃ = θ̂ − θ` and `z = x̃ − Λ θ̃`, (25) gives exactly `ż = (A − S_x⁻¹Σ) z` and
//! `d/dt (S_θ θ̃) = −ρ_θ S_θ θ̃ − Λᵀ Σ z`. So once `z` has died out (rate ≈ ρ_x when `S_x ≈ Σ/ρ_x`),
//! `S_θ θ̃` decays exactly like `e^{−ρ_θ t}`, and `θ̃` at least as fast once `S_θ` has settled to
//! `⟨ΛᵀΣΛ⟩/ρ_θ`: the overall rate is `ρ = min(ρ_x, ρ_θ)` (paper Lemma 1).
//!
//! # Integration
//! `A(t)`, `φ(t)`, `Φ(t)` and the measurement `y` are held constant over a call to
//! [`AdaptiveObserver::step`] (zero-order hold at the guidance rate), and the whole observer state
//! `(x̂, θ̂, Λ, S_x, S_θ)` is integrated by classical RK4 split into `substeps` equal sub-steps. At the
//! paper's δ = 0.1 s and ρ_x = 5 (ρ_x·δ = 0.5, and `S_x⁻¹Σ ≈ ρ_x` in steady state) a single RK4 step
//! already has an amplification factor within 3·10⁻⁴ of `e^{−0.5}`; the default of the callers is
//! 2 sub-steps (ρ_x·h = 0.25). The RK4 here is written on a small struct state because the state
//! length `2N + 2 + N²` cannot be a const-generic array length on stable Rust ([`crate::math::rk4`]
//! needs one); it is the same Butcher tableau.
//!
//! `S_x` is integrated as a full N×N matrix and re-symmetrised after every sub-step (its ODE preserves
//! symmetry exactly; rounding does not). `S_x⁻¹Σ` is applied by solving with Gaussian elimination
//! (partial pivoting), never by forming an inverse.

// Small dense matrix algebra reads as the equations with explicit indices.
#![allow(clippy::needless_range_loop)]

use crate::ConfigError;

/// Parameters of [`AdaptiveObserver`] (Eq. 25) for state dimension `N`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AdaptiveObserverParams<const N: usize> {
    /// State forgetting rate `ρ_x` (1/s) > 0 (paper: ρ_ε = 5).
    pub rho_x: f64,
    /// Parameter forgetting rate `ρ_θ` (1/s) > 0 (paper: ρ_β = 0.05).
    pub rho_theta: f64,
    /// Output weight `Σ`, N×N symmetric positive definite (paper: 1.2·I).
    pub sigma: [[f64; N]; N],
    /// `S_x(0)`, N×N symmetric positive definite.
    pub s_x0: [[f64; N]; N],
    /// `S_θ(0)` > 0.
    pub s_theta0: f64,
    /// `Λ(0)` (finite).
    pub lambda0: [f64; N],
    /// RK4 sub-steps per [`AdaptiveObserver::step`], in [1, 1000].
    pub substeps: u32,
}

impl<const N: usize> AdaptiveObserverParams<N> {
    /// Check the parameters; errors name the field (relative to the observer's section).
    pub fn validate(&self) -> Result<(), ConfigError> {
        // Forgetting rates above 100 1/s are far beyond any observer run at guidance rates; the bound
        // also keeps the sub-step count of `step` (at least ρ·dt/0.5) finite.
        ConfigError::require_in_range("rho_x", self.rho_x, 1e-9, 100.0)?;
        ConfigError::require_in_range("rho_theta", self.rho_theta, 1e-9, 100.0)?;
        ConfigError::require_in_range("s_theta0", self.s_theta0, 1e-12, 1e9)?;
        check_spd("sigma", &self.sigma)?;
        check_spd("s_x0", &self.s_x0)?;
        for (i, l) in self.lambda0.iter().enumerate() {
            ConfigError::require_in_range(&format!("lambda0[{i}]"), *l, -1e6, 1e6)?;
        }
        if !(1..=1000).contains(&self.substeps) {
            return Err(ConfigError::OutOfRange {
                field: "substeps".into(),
                value: self.substeps as f64,
                allowed: "[1, 1000]".into(),
            });
        }
        Ok(())
    }
}

/// Symmetric (to 1e-12 relative) and positive definite (Cholesky succeeds), all entries finite.
fn check_spd<const N: usize>(field: &str, m: &[[f64; N]; N]) -> Result<(), ConfigError> {
    let scale = m
        .iter()
        .flatten()
        .fold(0.0f64, |a, v| a.max(v.abs()))
        .max(1e-300);
    for i in 0..N {
        for j in 0..N {
            // Bounded: products such as S·Λ must stay far from overflow.
            ConfigError::require_in_range(&format!("{field}[{i}][{j}]"), m[i][j], -1e9, 1e9)?;
            if (m[i][j] - m[j][i]).abs() > 1e-12 * scale {
                return Err(ConfigError::Invalid {
                    field: field.into(),
                    message: format!(
                        "must be symmetric: [{i}][{j}] = {} != [{j}][{i}] = {}",
                        m[i][j], m[j][i]
                    ),
                });
            }
        }
    }
    if !is_positive_definite(m) {
        return Err(ConfigError::Invalid {
            field: field.into(),
            message: "must be positive definite".into(),
        });
    }
    Ok(())
}

/// Cholesky test of a symmetric matrix: true iff every pivot is > 0 (and finite).
pub(crate) fn is_positive_definite<const N: usize>(m: &[[f64; N]; N]) -> bool {
    let mut l = [[0.0f64; N]; N];
    for j in 0..N {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        l[j][j] = d.sqrt();
        for i in j + 1..N {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / l[j][j];
        }
    }
    true
}

/// Solve `M X = B` for X (N×K, given as K column vectors) by Gaussian elimination with partial
/// pivoting. `M` is S_x, positive definite while the observer is healthy; a zero pivot gives
/// non-finite output, which the simulator reports (no silent NaN).
fn solve<const N: usize>(m: &[[f64; N]; N], b: &mut [[f64; N]]) {
    let mut a = *m;
    // Forward elimination applied to every right-hand side.
    for c in 0..N {
        let mut p = c;
        for r in c + 1..N {
            if a[r][c].abs() > a[p][c].abs() {
                p = r;
            }
        }
        if p != c {
            a.swap(p, c);
            for col in b.iter_mut() {
                col.swap(p, c);
            }
        }
        for r in c + 1..N {
            let f = a[r][c] / a[c][c];
            for k in c..N {
                a[r][k] -= f * a[c][k];
            }
            for col in b.iter_mut() {
                col[r] -= f * col[c];
            }
        }
    }
    for col in b.iter_mut() {
        for r in (0..N).rev() {
            let mut s = col[r];
            for k in r + 1..N {
                s -= a[r][k] * col[k];
            }
            col[r] = s / a[r][r];
        }
    }
}

/// The integrated state of (25).
#[derive(Debug, Clone, Copy, PartialEq)]
struct State<const N: usize> {
    x: [f64; N],
    theta: f64,
    lambda: [f64; N],
    s_x: [[f64; N]; N],
    s_theta: f64,
}

impl<const N: usize> State<N> {
    /// `self + h·d`.
    fn axpy(&self, h: f64, d: &Self) -> Self {
        let mut o = *self;
        for i in 0..N {
            o.x[i] += h * d.x[i];
            o.lambda[i] += h * d.lambda[i];
            for j in 0..N {
                o.s_x[i][j] += h * d.s_x[i][j];
            }
        }
        o.theta += h * d.theta;
        o.s_theta += h * d.s_theta;
        o
    }
}

/// The Besançon adaptive observer (module docs), state dimension `N`, `C = I`, scalar θ.
#[derive(Debug, Clone)]
pub struct AdaptiveObserver<const N: usize> {
    p: AdaptiveObserverParams<N>,
    s: State<N>,
}

impl<const N: usize> AdaptiveObserver<N> {
    /// An observer with validated parameters, started at `x̂ = 0`, `θ̂ = 0` (call [`Self::reset`]
    /// to start elsewhere).
    pub fn new(p: AdaptiveObserverParams<N>) -> Result<Self, ConfigError> {
        p.validate()?;
        let mut o = Self {
            p,
            s: State {
                x: [0.0; N],
                theta: 0.0,
                lambda: p.lambda0,
                s_x: p.s_x0,
                s_theta: p.s_theta0,
            },
        };
        o.reset([0.0; N], 0.0);
        Ok(o)
    }

    /// The parameters.
    pub fn params(&self) -> &AdaptiveObserverParams<N> {
        &self.p
    }

    /// Restart at `x̂ = x0`, `θ̂ = theta0`, with `Λ`, `S_x`, `S_θ` back at their initial values.
    pub fn reset(&mut self, x0: [f64; N], theta0: f64) {
        self.s = State {
            x: x0,
            theta: theta0,
            lambda: self.p.lambda0,
            s_x: self.p.s_x0,
            s_theta: self.p.s_theta0,
        };
    }

    /// Right-hand side of (25) for the held `y`, `A`, `φ`, `Φ`.
    fn rhs(
        &self,
        s: &State<N>,
        y: &[f64; N],
        a: &[[f64; N]; N],
        phi: &[f64; N],
        big_phi: &[f64; N],
    ) -> State<N> {
        let sig = &self.p.sigma;
        // Innovation weighted by Σ: w = Σ (y − x̂).
        let mut w = [0.0; N];
        for i in 0..N {
            for j in 0..N {
                w[i] += sig[i][j] * (y[j] - s.x[j]);
            }
        }
        // S_x⁻¹ applied to w and to ΣΛ in one elimination.
        let mut sig_l = [0.0; N];
        for i in 0..N {
            for j in 0..N {
                sig_l[i] += sig[i][j] * s.lambda[j];
            }
        }
        let mut cols = [w, sig_l];
        solve(&s.s_x, &mut cols);
        let [sinv_w, sinv_sig_l] = cols;
        let lt_w: f64 = (0..N).map(|i| s.lambda[i] * w[i]).sum(); // Λᵀ Σ (y − x̂)
        let lt_sig_l: f64 = (0..N).map(|i| s.lambda[i] * sig_l[i]).sum(); // Λᵀ Σ Λ
        let theta_dot = lt_w / s.s_theta; // (25b)
        let mut d = State {
            x: [0.0; N],
            theta: theta_dot,
            lambda: [0.0; N],
            s_x: [[0.0; N]; N],
            s_theta: -self.p.rho_theta * s.s_theta + lt_sig_l, // (25e)
        };
        for i in 0..N {
            let mut ax = 0.0;
            let mut al = 0.0;
            for j in 0..N {
                ax += a[i][j] * s.x[j];
                al += a[i][j] * s.lambda[j];
            }
            // (25a): Λ S_θ⁻¹ ΛᵀΣ(y − x̂) = Λ θ̂̇.
            d.x[i] = ax + phi[i] + big_phi[i] * s.theta + s.lambda[i] * theta_dot + sinv_w[i];
            // (25c)
            d.lambda[i] = al - sinv_sig_l[i] + big_phi[i];
            // (25d): −ρ S − Aᵀ S − S A + Σ
            for j in 0..N {
                let mut ats = 0.0;
                let mut sa = 0.0;
                for k in 0..N {
                    ats += a[k][i] * s.s_x[k][j];
                    sa += s.s_x[i][k] * a[k][j];
                }
                d.s_x[i][j] = -self.p.rho_x * s.s_x[i][j] - ats - sa + sig[i][j];
            }
        }
        d
    }

    /// Integrate (25) over `dt` (s) with `A(t)`, `φ(t)`, `Φ(t)` and the measured state `y` held over the
    /// step (RK4 in `substeps` sub-steps, module docs); returns the new θ̂.
    ///
    /// Units are the caller's: `y` in the state's units, `a` in 1/s, `phi` in state units/s,
    /// `big_phi` in state units/(s·θ unit). A non-positive or non-finite `dt` leaves the state unchanged.
    pub fn step(
        &mut self,
        y: &[f64; N],
        a: &[[f64; N]; N],
        phi: &[f64; N],
        big_phi: &[f64; N],
        dt: f64,
    ) -> f64 {
        if !(dt > 0.0 && dt.is_finite()) {
            return self.s.theta;
        }
        // RK4 is stable for ρ·h ≲ 2.8; keep ρ·h ≤ 0.5 whatever `substeps` says, so a stiff setting
        // costs sub-steps instead of blowing up.
        let rho = self.p.rho_x.max(self.p.rho_theta);
        let n = self
            .p
            .substeps
            .max(1)
            .max((rho * dt / 0.5).ceil().min(1e4) as u32);
        let h = dt / n as f64;
        let mut s = self.s;
        for _ in 0..n {
            let k1 = self.rhs(&s, y, a, phi, big_phi);
            let k2 = self.rhs(&s.axpy(0.5 * h, &k1), y, a, phi, big_phi);
            let k3 = self.rhs(&s.axpy(0.5 * h, &k2), y, a, phi, big_phi);
            let k4 = self.rhs(&s.axpy(h, &k3), y, a, phi, big_phi);
            s = s
                .axpy(h / 6.0, &k1)
                .axpy(h / 3.0, &k2)
                .axpy(h / 3.0, &k3)
                .axpy(h / 6.0, &k4);
            for i in 0..N {
                for j in i + 1..N {
                    let m = 0.5 * (s.s_x[i][j] + s.s_x[j][i]);
                    s.s_x[i][j] = m;
                    s.s_x[j][i] = m;
                }
            }
        }
        self.s = s;
        s.theta
    }

    /// θ̂.
    pub fn theta(&self) -> f64 {
        self.s.theta
    }
    /// x̂.
    pub fn x_hat(&self) -> [f64; N] {
        self.s.x
    }
    /// `S_x` (N×N, row-major).
    pub fn s_x(&self) -> [[f64; N]; N] {
        self.s.s_x
    }
    /// `S_θ`.
    pub fn s_theta(&self) -> f64 {
        self.s.s_theta
    }
    /// `Λ`.
    pub fn lambda(&self) -> [f64; N] {
        self.s.lambda
    }
}

#[cfg(test)]
mod tests {
    //! Independent references: closed-form solutions of (25) for constant `A`, `Φ` with the observer
    //! started on its invariant manifold (`S_x(0)` and `Λ(0)` at their equilibria) and a true system at
    //! rest (so holding `y` over a step is exact). Derivation: module docs (`z`, `S_θ θ̃` identities).
    use super::*;

    const RHO_X: f64 = 5.0;
    const RHO_TH: f64 = 0.05;
    const SIG: f64 = 1.2;

    /// θ̃(t), x̃(t) in closed form for N = 2, `A = [[0, r], [−r, 0]]`, `Σ = σI`, `S_x(0) = σ/ρ_x I`,
    /// `Λ(0) = (ρ_x I − A)⁻¹ Φ`: then `S_x`, `Λ` are constant, `z(t) = e^{−ρ_x t} e^{At} z0` and
    /// `S_θ θ̃ = e^{−ρ_θ t}[w0 − σ ∫₀ᵗ e^{(ρ_θ−ρ_x)s} Λᵀe^{As}z0 ds]`.
    fn analytic_n2(
        r: f64,
        big_phi: [f64; 2],
        st0: f64,
        xt0: [f64; 2],
        tt0: f64,
        t: f64,
    ) -> (f64, [f64; 2]) {
        // (ρI − A)⁻¹ with A = [[0, r], [−r, 0]]: (ρI − A) = [[ρ, −r], [r, ρ]], inverse [[ρ, r], [−r, ρ]]/(ρ²+r²).
        let den = RHO_X * RHO_X + r * r;
        let l = [
            (RHO_X * big_phi[0] + r * big_phi[1]) / den,
            (-r * big_phi[0] + RHO_X * big_phi[1]) / den,
        ];
        let z0 = [xt0[0] - l[0] * tt0, xt0[1] - l[1] * tt0];
        // Λᵀ e^{As} z0 = c cos(rs) + d sin(rs), e^{As} = [[cos, sin], [−sin, cos]].
        let c = l[0] * z0[0] + l[1] * z0[1];
        let d = l[0] * z0[1] - l[1] * z0[0];
        let a = RHO_TH - RHO_X;
        let b = r;
        let ab = a * a + b * b;
        let ic = ((a * t).exp() * (a * (b * t).cos() + b * (b * t).sin()) - a) / ab;
        let is = ((a * t).exp() * (a * (b * t).sin() - b * (b * t).cos()) + b) / ab;
        let w = (-RHO_TH * t).exp() * (st0 * tt0 - SIG * (c * ic + d * is));
        let q = SIG * (l[0] * l[0] + l[1] * l[1]);
        let s_th = st0 * (-RHO_TH * t).exp() + q / RHO_TH * (1.0 - (-RHO_TH * t).exp());
        let th = w / s_th;
        let e = (-RHO_X * t).exp();
        let (co, si) = ((r * t).cos(), (r * t).sin());
        let z = [
            e * (co * z0[0] + si * z0[1]),
            e * (-si * z0[0] + co * z0[1]),
        ];
        (th, [z[0] + l[0] * th, z[1] + l[1] * th])
    }

    fn params2(r: f64, big_phi: [f64; 2], st0: f64) -> AdaptiveObserverParams<2> {
        let den = RHO_X * RHO_X + r * r;
        AdaptiveObserverParams {
            rho_x: RHO_X,
            rho_theta: RHO_TH,
            sigma: [[SIG, 0.0], [0.0, SIG]],
            s_x0: [[SIG / RHO_X, 0.0], [0.0, SIG / RHO_X]],
            s_theta0: st0,
            lambda0: [
                (RHO_X * big_phi[0] + r * big_phi[1]) / den,
                (-r * big_phi[0] + RHO_X * big_phi[1]) / den,
            ],
            substeps: 20,
        }
    }

    #[test]
    fn n2_matches_closed_form_from_several_initial_errors() {
        let (r, big_phi, theta) = (0.05, [-0.2, 0.45], 0.3);
        let x_true = [1.5, -0.7];
        let a = [[0.0, r], [-r, 0.0]];
        // φ chosen so the true system rests at x_true: A x + φ + Φ θ = 0.
        let phi = [
            -(a[0][1] * x_true[1]) - big_phi[0] * theta,
            -(a[1][0] * x_true[0]) - big_phi[1] * theta,
        ];
        for &(st0, xt0, tt0) in &[
            (0.1, [0.0, 0.0], -0.3),
            (0.01, [2.0, -1.0], 0.5),
            (1.0, [-1.0, 3.0], 1.2),
            (0.05, [0.5, 0.5], -1.0),
        ] {
            let mut o = AdaptiveObserver::new(params2(r, big_phi, st0)).unwrap();
            o.reset([x_true[0] + xt0[0], x_true[1] + xt0[1]], theta + tt0);
            let dt = 0.1;
            let mut worst: f64 = 0.0;
            for k in 1..=3000 {
                o.step(&x_true, &a, &phi, &big_phi, dt);
                let t = k as f64 * dt;
                let (th, xt) = analytic_n2(r, big_phi, st0, xt0, tt0, t);
                worst = worst.max((o.theta() - theta - th).abs());
                worst = worst.max((o.x_hat()[0] - x_true[0] - xt[0]).abs());
                worst = worst.max((o.x_hat()[1] - x_true[1] - xt[1]).abs());
            }
            assert!(
                worst < 1e-8 * (1.0 + tt0.abs()),
                "S_θ0 {st0}: worst deviation {worst:e}"
            );
        }
    }

    #[test]
    fn n1_matches_closed_form() {
        // N = 1, A = a: S_x ≡ σ/(ρ_x + 2a), Λ ≡ Φ/(ρ_x + a), z = z0 e^{−(ρ_x+a)t},
        // S_θθ̃ = e^{−ρ_θ t}[w0 − σΛ z0 (1 − e^{(ρ_θ−ρ_x−a)t})/(ρ_x + a − ρ_θ)].
        let (a, big_phi, theta, x_true) = (-0.4, 0.6, -0.2, 2.0);
        let phi = -a * x_true - big_phi * theta;
        for &(st0, xt0, tt0) in &[(0.2, 0.0, 0.4), (0.02, -1.0, -0.6), (2.0, 0.5, 0.1)] {
            let lam = big_phi / (RHO_X + a);
            let p = AdaptiveObserverParams::<1> {
                rho_x: RHO_X,
                rho_theta: RHO_TH,
                sigma: [[SIG]],
                s_x0: [[SIG / (RHO_X + 2.0 * a)]],
                s_theta0: st0,
                lambda0: [lam],
                substeps: 20,
            };
            let mut o = AdaptiveObserver::new(p).unwrap();
            o.reset([x_true + xt0], theta + tt0);
            let z0 = xt0 - lam * tt0;
            let k = RHO_X + a;
            let q = SIG * lam * lam;
            for n in 1..=2000 {
                o.step(&[x_true], &[[a]], &[phi], &[big_phi], 0.1);
                let t = n as f64 * 0.1;
                let w = (-RHO_TH * t).exp()
                    * (st0 * tt0
                        - SIG * lam * z0 * (1.0 - ((RHO_TH - k) * t).exp()) / (k - RHO_TH));
                let s_th = st0 * (-RHO_TH * t).exp() + q / RHO_TH * (1.0 - (-RHO_TH * t).exp());
                assert!((o.s_theta() - s_th).abs() < 1e-9 * s_th.max(1.0));
                let th = w / s_th;
                assert!(
                    (o.theta() - theta - th).abs() < 1e-8,
                    "t {t}: {} vs {}",
                    o.theta() - theta,
                    th
                );
                let xt = z0 * (-k * t).exp() + lam * th;
                assert!((o.x_hat()[0] - x_true - xt).abs() < 1e-8);
            }
        }
    }

    /// Least-squares slope of ln|v| against t.
    fn log_slope(ts: &[f64], vs: &[f64]) -> f64 {
        let n = ts.len() as f64;
        let ly: Vec<f64> = vs.iter().map(|v| v.abs().ln()).collect();
        let mt = ts.iter().sum::<f64>() / n;
        let my = ly.iter().sum::<f64>() / n;
        let sxy: f64 = ts.iter().zip(&ly).map(|(t, y)| (t - mt) * (y - my)).sum();
        let sxx: f64 = ts.iter().map(|t| (t - mt) * (t - mt)).sum();
        sxy / sxx
    }

    /// A truly time-varying system (the structure of a vehicle on a circle: A(t) skew with a varying
    /// rate, rotating Φ(t), a varying φ(t)) for Lemma 1's rate. φ(t) is chosen as `−A x* − Φ θ` so the
    /// truth rests at x*: the measurement is then exact under the step's zero-order hold and no
    /// sampling bias masks the decay. S_θ θ̃ must decay as e^{−ρ_θ t} (module-docs identity, z → 0 at
    /// ≈ ρ_x) and θ̃ itself at least at ρ = min(ρ_x, ρ_θ) = ρ_θ once S_θ has settled, from every
    /// initial error.
    #[test]
    fn time_varying_system_converges_at_lemma1_rate() {
        let theta = 0.25;
        let x = [2.0, -1.0];
        let dt = 0.1;
        for &(xt0, tt0) in &[([0.0, 0.0], 0.6), ([1.0, -2.0], -0.4), ([-3.0, 1.0], 1.0)] {
            let p = AdaptiveObserverParams::<2> {
                rho_x: RHO_X,
                rho_theta: RHO_TH,
                sigma: [[SIG, 0.0], [0.0, SIG]],
                s_x0: [[1.0, 0.0], [0.0, 1.0]],
                s_theta0: 1.0,
                lambda0: [0.0, 0.0],
                substeps: 2,
            };
            let mut o = AdaptiveObserver::new(p).unwrap();
            o.reset([x[0] + xt0[0], x[1] + xt0[1]], theta + tt0);
            let (mut ts, mut ws, mut ths) = (vec![], vec![], vec![]);
            for k in 0..4000 {
                let t = k as f64 * dt;
                let r = 0.02 + 0.01 * (0.05 * t).sin();
                let g = 0.03 * t;
                let a = [[0.0, r], [-r, 0.0]];
                let big_phi = [-0.5 * g.sin(), 0.5 * g.cos()];
                let phi = [
                    -r * x[1] - big_phi[0] * theta,
                    r * x[0] - big_phi[1] * theta,
                ];
                o.step(&x, &a, &phi, &big_phi, dt);
                let tn = t + dt;
                if tn > 100.0 && tn < 300.0 {
                    ts.push(tn);
                    ws.push(o.s_theta() * (o.theta() - theta));
                    ths.push(o.theta() - theta);
                }
            }
            let sw = log_slope(&ts, &ws);
            assert!(
                (sw + RHO_TH).abs() < 0.02 * RHO_TH,
                "S_θθ̃ decay rate {sw} vs −ρ_θ"
            );
            let st = log_slope(&ts, &ths);
            assert!(st < -0.98 * RHO_TH, "θ̃ decay rate {st} slower than ρ = ρ_θ");
            assert!(ths.last().unwrap().abs() < 1e-3 * tt0.abs());
        }
    }

    #[test]
    fn validate_rejects_bad_parameters() {
        let good = params2(0.0, [0.0, 1.0], 0.1);
        assert!(AdaptiveObserver::new(good).is_ok());
        let mut p = good;
        p.sigma = [[1.0, 2.0], [2.0, 1.0]];
        assert!(
            matches!(AdaptiveObserver::new(p), Err(ConfigError::Invalid { field, .. }) if field == "sigma")
        );
        let mut p = good;
        p.s_x0 = [[1.0, 0.1], [0.0, 1.0]];
        assert!(AdaptiveObserver::new(p).is_err());
        let mut p = good;
        p.rho_theta = 0.0;
        assert!(AdaptiveObserver::new(p).is_err());
        let mut p = good;
        p.substeps = 0;
        assert!(AdaptiveObserver::new(p).is_err());
        let mut p = good;
        p.lambda0 = [f64::NAN, 0.0];
        assert!(AdaptiveObserver::new(p).is_err());
    }
}
