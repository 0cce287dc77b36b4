//! The discretised OCP of the module docs: RK4 stage map with its sensitivities, the objective and its
//! exact gradient (adjoint sweep), the CLF function `g`, and the exact projection onto the feasible set.

use super::{ClfMode, CostForm, Formulation, LnmpcSettings, OcpError};
use crate::auxiliary::{InputBox, LyapunovGains};
use crate::math::sat;
use crate::ConfigError;

/// Problem data owned by other parts of a scenario: path speed, VRP offset, input box, Eq. (43) gains.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OcpParams {
    /// Path speed `U_d` (m/s) > 0.
    pub ud: f64,
    /// VRP offset `E_x` (m) > 0.
    pub ex: f64,
    /// Admissible inputs 𝒰 (39d).
    pub input_box: InputBox,
    /// Gains `k₁`, `k₂` of the auxiliary law (43): the CLF reference.
    pub gains: LyapunovGains,
}

impl Default for OcpParams {
    fn default() -> Self {
        Self {
            ud: 0.5,
            ex: 0.8,
            input_box: InputBox::default(),
            gains: LyapunovGains::default(),
        }
    }
}

impl OcpParams {
    /// All finite, `U_d, E_x, k₁, k₂ > 0`, non-empty box.
    pub fn validate(&self) -> Result<(), ConfigError> {
        crate::auxiliary::Reference {
            ud: self.ud,
            ex: self.ex,
        }
        .validate()?;
        self.input_box.validate()?;
        self.gains.validate("guidance.lyapunov")
    }
}

/// One OCP instance: initial state `χ̂` and the per-stage `ψ̇_d`.
#[derive(Debug, Clone, Copy)]
pub struct OcpProblem<'a> {
    /// `χ̂ = [x_e, y_e, ψ_e]` (m, m, rad), (39c).
    pub chi0: [f64; 3],
    /// `ψ̇_d` on each stage k = 0..N−1 (rad/s): the path's `γ̇_d = κ(ζ_k)·U_d` with ζ advanced at `U_d`
    /// by Eq. (8) (β̂ held). Length N.
    pub psid_dot: &'a [f64],
    /// The other problem data.
    pub params: OcpParams,
    /// The inputs `[u, r]` applied over the previous guidance periods, **most recent first** (only
    /// the first, `v₋₁`, is used; none is allowed, e.g. at the first step): the smooth formulation's
    /// input-rate term reaches back to it ([`super::LnmpcSettings::increment_weight`]); the paper's
    /// formulation ignores it.
    pub prev_inputs: &'a [[f64; 2]],
}

impl OcpProblem<'_> {
    /// Finite state and ψ̇_d, right length, valid parameters.
    pub fn check(&self, n: usize) -> Result<(), OcpError> {
        if !self.chi0.iter().all(|v| v.is_finite()) {
            return Err(OcpError::NonFiniteState(self.chi0));
        }
        for v in self.prev_inputs.iter().take(2) {
            if !(v[0].is_finite() && v[1].is_finite()) {
                return Err(OcpError::NonFinitePrevInput(*v));
            }
        }
        if self.psid_dot.len() != n || !self.psid_dot.iter().all(|v| v.is_finite()) {
            return Err(OcpError::BadPsidDot {
                expected: n,
                got: self.psid_dot.len(),
            });
        }
        // Cheap test first: `validate` formats field names (allocates), so it runs only to build the
        // error message.
        let p = &self.params;
        let b = &p.input_box;
        let ok = p.ud > 0.0
            && p.ud <= 10.0
            && p.ex > 0.0
            && p.ex <= 100.0
            && p.gains.k1 > 0.0
            && p.gains.k2 > 0.0
            && p.gains.k1.is_finite()
            && p.gains.k2.is_finite()
            && b.u_min.is_finite()
            && b.u_max.is_finite()
            && b.r_min.is_finite()
            && b.r_max.is_finite()
            && b.u_min < b.u_max
            && b.r_min < b.r_max;
        if !ok {
            self.params.validate()?;
        }
        Ok(())
    }
}

/// Right-hand side of (36) with `U ≈ u` (Remark 7): `χ̇ = f(χ, v; ψ̇_d)`.
#[inline]
pub fn error_dynamics(chi: &[f64; 3], v: [f64; 2], psid_dot: f64, ud: f64, ex: f64) -> [f64; 3] {
    let (s, c) = chi[2].sin_cos();
    let (u, r) = (v[0], v[1]);
    [
        r * chi[1] + ud * c - u,
        -r * chi[0] + ud * s - ex * r,
        psid_dot - r,
    ]
}

/// Sines and cosines of the headings at which one RK4 stage evaluates (36).
///
/// Over a stage the input is held and `ψ̇_d,k` is given, so `ψ̇_e = ω = ψ̇_d,k − r_k` is constant
/// (36c) and the four RK4 evaluations see only three headings: `ψ_k` (k₁), `ψ_k + ωδ/2` (k₂ and k₃:
/// the same angle) and `ψ_k + ωδ = ψ_{k+1}` (k₄). With `(s_h, c_h) = (sin, cos)(ωδ/2)`,
///
/// ```text
/// sin(ψ + ωδ/2) = sin ψ · c_h + cos ψ · s_h,    cos(ψ + ωδ/2) = cos ψ · c_h − sin ψ · s_h,
/// ```
///
/// applied twice gives them all from `(sin ψ_k, cos ψ_k)` and one `sin_cos` of the small angle
/// `ωδ/2` (no range reduction), and the last pair is stage k + 1's first: a rollout costs one
/// small-angle `sin_cos` per stage instead of four (eight with a sensitivity pass) of the full angle,
/// which were most of a pass's time. Each rotation has entries rounded once, so the pair drifts from
/// the unit circle by ≈ 2ε per stage: ≈ 4e-13 after the largest horizon, 1000 stages — the same map as
/// `sin_cos` at every sub-stage to rounding (tested against that form in this module's tests).
#[derive(Debug, Clone, Copy)]
struct StageAngles {
    /// `(sin, cos) ψ_k`.
    s0: f64,
    c0: f64,
    /// `(sin, cos)(ψ_k + ωδ/2)`.
    sm: f64,
    cm: f64,
    /// `(sin, cos)(ψ_k + ωδ)`.
    s1: f64,
    c1: f64,
}

/// `(sin x, cos x)` for the small angle of [`StageAngles`] (and of the Newton term's rotation from
/// one stage's heading to the next in `panoc`): Taylor polynomials for `|x| ≤ 1/8`, else
/// `f64::sin_cos`.
///
/// On the solver's problems `|x| = δ|ψ̇_d − r|/2` is ≈ 0.01 (δ = 0.1 s, `|r| ≤ 0.2` rad/s), and
/// libm's `sin_cos` spends most of its time on the general case (range reduction, saving and
/// restoring the rounding mode). Up to `x¹¹` and `x¹⁰` the series' truncation error at `|x| = 1/8` is
/// below `x¹³/13! ≈ 3e-22` resp. `x¹²/12! ≈ 3e-20`, far under one rounding (1.1e-16), so the result is
/// libm's to a few units in the last place (tested against it).
#[inline]
pub(super) fn small_angle_sin_cos(x: f64) -> (f64, f64) {
    if x.abs() > 0.125 {
        return x.sin_cos();
    }
    let x2 = x * x;
    let s = x + x
        * x2
        * (-1.0 / 6.0
            + x2 * (1.0 / 120.0
                + x2 * (-1.0 / 5040.0 + x2 * (1.0 / 362_880.0 + x2 * (-1.0 / 39_916_800.0)))));
    let c = 1.0
        + x2 * (-0.5
            + x2 * (1.0 / 24.0
                + x2 * (-1.0 / 720.0 + x2 * (1.0 / 40_320.0 + x2 * (-1.0 / 3_628_800.0)))));
    (s, c)
}

impl StageAngles {
    #[inline]
    fn new(s0: f64, c0: f64, omega: f64, h: f64) -> Self {
        let (sh, ch) = small_angle_sin_cos(0.5 * h * omega);
        let (sm, cm) = (s0 * ch + c0 * sh, c0 * ch - s0 * sh);
        let (s1, c1) = (sm * ch + cm * sh, cm * ch - sm * sh);
        Self {
            s0,
            c0,
            sm,
            cm,
            s1,
            c1,
        }
    }
}

/// The classical RK4 step of (36) written out, with the headings' trigonometry from `a`
/// ([`StageAngles`]); returns `χ_{k+1}` and the sub-stage points `[x, y]` of k₂, k₃, k₄ (the
/// sensitivity pass needs them: `f_v` depends on the state).
#[inline]
fn rk4_state(
    chi: &[f64; 3],
    a: &StageAngles,
    v: [f64; 2],
    psid_dot: f64,
    h: f64,
    p: &OcpParams,
) -> ([f64; 3], [[f64; 2]; 3]) {
    let (x0, y0, psi0) = (chi[0], chi[1], chi[2]);
    let (u, r) = (v[0], v[1]);
    let (ud, er) = (p.ud, p.ex * r);
    let h2 = 0.5 * h;
    // k_i = f(χ_i): ẋ = r y + U_d cos ψ − u, ẏ = −r x + U_d sin ψ − E_x r (36a, b).
    let k1x = r * y0 + ud * a.c0 - u;
    let k1y = -r * x0 + ud * a.s0 - er;
    let (xa, ya) = (x0 + h2 * k1x, y0 + h2 * k1y);
    let k2x = r * ya + ud * a.cm - u;
    let k2y = -r * xa + ud * a.sm - er;
    let (xb, yb) = (x0 + h2 * k2x, y0 + h2 * k2y);
    let k3x = r * yb + ud * a.cm - u;
    let k3y = -r * xb + ud * a.sm - er;
    let (xc, yc) = (x0 + h * k3x, y0 + h * k3y);
    let k4x = r * yc + ud * a.c1 - u;
    let k4y = -r * xc + ud * a.s1 - er;
    let h6 = h / 6.0;
    // (36c) is constant over the stage; written as RK4 writes it so that ψ is the same to the bit.
    let om = psid_dot - r;
    let next = [
        x0 + h6 * (k1x + 2.0 * k2x + 2.0 * k3x + k4x),
        y0 + h6 * (k1y + 2.0 * k2y + 2.0 * k3y + k4y),
        psi0 + h6 * (om + 2.0 * om + 2.0 * om + om),
    ];
    (next, [[xa, ya], [xb, yb], [xc, yc]])
}

/// One RK4 step of (36) over `h` with the input held: `χ_{k+1} = F(χ_k, v_k)`.
///
/// Classical RK4 (Butcher 2016, §23) written out for (36). `ψ̇_e = ω = ψ̇_d − r` is constant over the
/// stage, so the four evaluations see the headings `ψ_k`, `ψ_k + ωδ/2` (twice) and `ψ_k + ωδ`, whose
/// sines and cosines come by angle addition from `(sin ψ_k, cos ψ_k)` and one `sin_cos` of the small
/// angle `ωδ/2`:
///
/// ```text
/// sin(ψ + ωδ/2) = sin ψ · cos(ωδ/2) + cos ψ · sin(ωδ/2),   cos(ψ + ωδ/2) = cos ψ · cos(ωδ/2) − sin ψ · sin(ωδ/2).
/// ```
///
/// A rollout ([`Objective::cost`]) carries `(sin ψ, cos ψ)` from stage to stage; this entry point
/// starts it with one `sin_cos`. The same map as RK4 with `sin_cos` at every evaluation, to rounding.
#[inline]
pub fn stage_map(chi: &[f64; 3], v: [f64; 2], psid_dot: f64, h: f64, p: &OcpParams) -> [f64; 3] {
    let (s, c) = chi[2].sin_cos();
    rk4_state(
        chi,
        &StageAngles::new(s, c, psid_dot - v[1], h),
        v,
        psid_dot,
        h,
        p,
    )
    .0
}

/// One RK4 stage of a 2-vector `z = (p, q)` with `ż = M z + f(t)`, `M = [[0, r], [−r, 0]]`, given the
/// forcing at the four evaluations (the rows 0–1 of one sensitivity column; row 2 is known).
#[inline]
fn rk4_column(r: f64, h: f64, f: [[f64; 2]; 4]) -> [f64; 2] {
    let h2 = 0.5 * h;
    // z₀ = 0 for the columns integrated this way.
    let (k1p, k1q) = (f[0][0], f[0][1]);
    let (pa, qa) = (h2 * k1p, h2 * k1q);
    let (k2p, k2q) = (r * qa + f[1][0], -r * pa + f[1][1]);
    let (pb, qb) = (h2 * k2p, h2 * k2q);
    let (k3p, k3q) = (r * qb + f[2][0], -r * pb + f[2][1]);
    let (pc, qc) = (h * k3p, h * k3q);
    let (k4p, k4q) = (r * qc + f[3][0], -r * pc + f[3][1]);
    let h6 = h / 6.0;
    [
        h6 * (k1p + 2.0 * k2p + 2.0 * k3p + k4p),
        h6 * (k1q + 2.0 * k2q + 2.0 * k3q + k4q),
    ]
}

/// [`stage_map_sens`] with the trigonometry given.
#[inline]
fn rk4_state_sens(
    chi: &[f64; 3],
    a: &StageAngles,
    v: [f64; 2],
    psid_dot: f64,
    h: f64,
    p: &OcpParams,
) -> ([f64; 3], [f64; 15]) {
    let (next, mid) = rk4_state(chi, a, v, psid_dot, h, p);
    let (r, ud, ex) = (v[1], p.ud, p.ex);
    let h2 = 0.5 * h;
    // Columns ∂/∂x_e, ∂/∂y_e: ψ-row 0, no forcing, so ż = M z with M = r J, J = [[0, 1], [−1, 0]],
    // J² = −I, and the RK4 step is the degree-4 Taylor polynomial of exp(hM) (RK4's stability
    // function): (1 − θ²/2 + θ⁴/24) I + (θ − θ³/6) J with θ = h r.
    let th = h * r;
    let q = th * th;
    let alpha = 1.0 - 0.5 * q + q * q / 24.0;
    let beta = th * (1.0 - q / 6.0);
    // Column ∂/∂u: forcing f_u = [−1, 0, 0] constant, z₀ = 0: RK4 gives
    // h (I + hM/2 + (hM)²/6 + (hM)³/24) f_u = h [−(1 − θ²/6), θ/2 − θ³/24].
    let bu = [-h * (1.0 - q / 6.0), h * th * (0.5 - q / 24.0)];
    // Column ∂/∂ψ_e: S₂ = 1, forcing [−U_d sin ψ, U_d cos ψ] at each evaluation's heading.
    let apsi = rk4_column(
        r,
        h,
        [
            [-ud * a.s0, ud * a.c0],
            [-ud * a.sm, ud * a.cm],
            [-ud * a.sm, ud * a.cm],
            [-ud * a.s1, ud * a.c1],
        ],
    );
    // Column ∂/∂r: S₂ = −t at the evaluations (0, −h/2, −h/2, −h), forcing
    // [−U_d sin ψ S₂ + y, U_d cos ψ S₂ − x − E_x] at each evaluation's point.
    let [[xa, ya], [xb, yb], [xc, yc]] = mid;
    let br = rk4_column(
        r,
        h,
        [
            [chi[1], -(chi[0] + ex)],
            [ud * a.sm * h2 + ya, -ud * a.cm * h2 - (xa + ex)],
            [ud * a.sm * h2 + yb, -ud * a.cm * h2 - (xb + ex)],
            [ud * a.s1 * h + yc, -ud * a.c1 * h - (xc + ex)],
        ],
    );
    let sens = [
        alpha, beta, apsi[0], bu[0], br[0], //
        -beta, alpha, apsi[1], bu[1], br[1], //
        0.0, 0.0, 1.0, 0.0, -h,
    ];
    (next, sens)
}

/// One RK4 step with the sensitivities `[A | B] = ∂F/∂(χ, v)` (3×5, row-major).
///
/// RK4 applied to the state augmented by its variational equation `Ṡ = f_χ S + f_v E`, `S(0) = [I | 0]`,
/// gives exactly the derivative of the RK4 map (explicit Runge–Kutta methods commute with
/// linearisation; Hairer, Nørsett & Wanner, *Solving ODEs I*, §II.6), so the gradient below is the
/// exact gradient of the discrete objective, not an approximation of the continuous one. With
///
/// ```text
/// f_χ = [[0, r, −U_d sin ψ], [−r, 0, U_d cos ψ], [0, 0, 0]],   f_v = [[−1, y], [0, −x − E_x], [0, −1]],
/// ```
///
/// the ψ-row of `S` is `[0, 0, 1, 0, −t]` (no state feeds ψ̇_e), so only rows 0–1 are integrated, as
/// 2-vectors under `ż = r J z + forcing`: the columns `∂/∂x_e`, `∂/∂y_e`, `∂/∂u` have constant or zero
/// forcing and their RK4 step is a polynomial in `θ = δ r` (closed form below), the columns `∂/∂ψ_e`
/// and `∂/∂r` are stepped through the four evaluations with the state's own sub-stage points and
/// headings (angle addition, as in [`stage_map`]) — the same RK4 on the same augmented system, written out, so still the
/// exact derivative of [`stage_map`].
pub fn stage_map_sens(
    chi: &[f64; 3],
    v: [f64; 2],
    psid_dot: f64,
    h: f64,
    p: &OcpParams,
) -> ([f64; 3], [f64; 15]) {
    let (s, c) = chi[2].sin_cos();
    rk4_state_sens(
        chi,
        &StageAngles::new(s, c, psid_dot - v[1], h),
        v,
        psid_dot,
        h,
        p,
    )
}

/// The CLF function `g(χ, v) = x_e(u_h − u) + y_e E_x (r_h − r)` (≤ 0 required; `docs/design/ocp.md`) and its
/// gradient `[∂g/∂χ (3), ∂g/∂v (2)]`. `(u_h, r_h)` is Eq. (43) clipped into the box (paper Eq. 39e);
/// where a component is clipped its derivative is 0 (the one-sided choice; `g` is not differentiable
/// on the kinks). [`clf_g_in`] clips into another box (the smooth formulation's reference box).
pub fn clf_g(chi: &[f64; 3], v: [f64; 2], p: &OcpParams) -> (f64, [f64; 5]) {
    clf_g_in(chi, v, p, &p.input_box)
}

/// [`clf_g`] with `h` clipped into `reference` instead of the input box.
pub fn clf_g_in(
    chi: &[f64; 3],
    v: [f64; 2],
    p: &OcpParams,
    reference: &InputBox,
) -> (f64, [f64; 5]) {
    let (x, y, psi) = (chi[0], chi[1], chi[2]);
    let (s, c) = psi.sin_cos();
    let k = &p.gains;
    let b = reference;
    // Eq. (43) as in LyapunovGains::clipped, unclipped values kept for the derivative.
    let u_raw = p.ud * c + k.k1 * x;
    let r_raw = (p.ud * s + k.k2 * y) / p.ex;
    let uh = sat(u_raw, b.u_min, b.u_max);
    let rh = sat(r_raw, b.r_min, b.r_max);
    let u_in = (u_raw > b.u_min && u_raw < b.u_max) as u8 as f64;
    let r_in = (r_raw > b.r_min && r_raw < b.r_max) as u8 as f64;
    let g = x * (uh - v[0]) + y * p.ex * (rh - v[1]);
    let grad = [
        (uh - v[0]) + x * k.k1 * u_in,
        p.ex * (rh - v[1]) + y * k.k2 * r_in,
        -x * p.ud * s * u_in + y * p.ud * c * r_in,
        -x,
        -y * p.ex,
    ];
    (g, grad)
}

/// The stage-0 CLF constraint (39e) as a half-plane `a·v ≤ b` in `(u₀, r₀)`: `a = [−x_e, −E_x y_e]`,
/// `b = a·h(χ̂)`, `h` clipped into the input box.
pub fn clf_halfplane(chi0: &[f64; 3], p: &OcpParams) -> ([f64; 2], f64) {
    clf_halfplane_in(chi0, p, &p.input_box)
}

/// [`clf_halfplane`] with `h` clipped into `reference` (a box inside the input box) instead.
pub fn clf_halfplane_in(chi0: &[f64; 3], p: &OcpParams, reference: &InputBox) -> ([f64; 2], f64) {
    let (uh, rh) = p
        .gains
        .clipped(chi0[0], chi0[1], chi0[2], p.ud, p.ex, reference);
    let a = [-chi0[0], -p.ex * chi0[1]];
    (a, a[0] * uh + a[1] * rh)
}

/// The line `a·w = b` (`a ≠ 0`) as `p0 + t·d` (`p0` its point closest to the origin, `d = (−a₁, a₀)`),
/// the parameter `t` of `v`'s orthogonal projection on it, and the interval `[lo, hi]` of `t` inside
/// the box (empty, `lo > hi`, only if the line misses the box). Shared by [`project_stage0`] and the
/// solver's vertex test, so both clamp the same parameter.
pub(crate) struct LineInBox {
    pub(crate) p0: [f64; 2],
    pub(crate) d: [f64; 2],
    pub(crate) t: f64,
    pub(crate) lo: f64,
    pub(crate) hi: f64,
}

/// See [`LineInBox`].
pub(crate) fn line_in_box(v: [f64; 2], a: [f64; 2], b: f64, bx: &InputBox) -> LineInBox {
    let aa = a[0] * a[0] + a[1] * a[1];
    let p0 = [a[0] * b / aa, a[1] * b / aa];
    let d = [-a[1], a[0]];
    let t = (d[0] * (v[0] - p0[0]) + d[1] * (v[1] - p0[1])) / aa;
    let (mut lo, mut hi) = (f64::NEG_INFINITY, f64::INFINITY);
    for (i, (mn, mx)) in [(bx.u_min, bx.u_max), (bx.r_min, bx.r_max)]
        .into_iter()
        .enumerate()
    {
        if d[i] != 0.0 {
            let t1 = (mn - p0[i]) / d[i];
            let t2 = (mx - p0[i]) / d[i];
            lo = lo.max(t1.min(t2));
            hi = hi.min(t1.max(t2));
        }
    }
    LineInBox { p0, d, t, lo, hi }
}

/// Euclidean projection of `v` onto `box ∩ {a·w ≤ b}` (2-D), assuming the set is non-empty.
///
/// If the box projection satisfies the half-plane it is the answer; otherwise the projection lies on
/// the line `a·w = b` (a projection onto an intersection of convex sets that is not the projection onto
/// the first set lies on the boundary of the second), i.e. on the segment line ∩ box, where it is a 1-D
/// clamp. The result is clipped into the box once more so the box holds exactly.
pub fn project_stage0(v: [f64; 2], a: [f64; 2], b: f64, bx: &InputBox) -> [f64; 2] {
    let (cu, cr) = bx.clip(v[0], v[1]);
    let aa = a[0] * a[0] + a[1] * a[1];
    if aa == 0.0 || a[0] * cu + a[1] * cr <= b {
        return [cu, cr];
    }
    let LineInBox {
        p0,
        d,
        t,
        mut lo,
        mut hi,
    } = line_in_box(v, a, b, bx);
    if lo > hi {
        // Only by rounding (the set contains h(χ̂)): take the midpoint.
        let m = 0.5 * (lo + hi);
        lo = m;
        hi = m;
    }
    let t = sat(t, lo, hi);
    let w = [p0[0] + t * d[0], p0[1] + t * d[1]];
    let (wu, wr) = bx.clip(w[0], w[1]);
    [wu, wr]
}

/// Weights and options of the objective, taken from [`LnmpcSettings`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Objective {
    /// N.
    pub n: usize,
    /// δ (s).
    pub dt: f64,
    /// diag Q.
    pub q: [f64; 3],
    /// diag R.
    pub r: [f64; 2],
    /// diag P (zeros if none).
    pub p: [f64; 3],
    /// Cost form.
    pub form: CostForm,
    /// CLF placement.
    pub clf: ClfMode,
    /// ρ of the softened CLF (clf = all).
    pub rho: f64,
    /// The formulation.
    pub formulation: Formulation,
    /// Input-rate weights `W` (zeros in the paper formulation): the cost has `‖v_k − v_{k−1}‖²_W / δ`.
    pub inc: [f64; 2],
    /// Inset of the CLF reference's box, as a fraction of each input's range (0 in the paper
    /// formulation): [`LnmpcSettings::clf_reference_margin`].
    pub clf_margin: [f64; 2],
    /// Slack ε (m²/s) of the stage-0 CLF constraint, `V̇₁(v₀) ≤ V̇₁(h) + ε` (0 in the paper
    /// formulation): [`LnmpcSettings::clf_slack`].
    pub clf_slack: f64,
    /// Largest change `[Δu, Δr]` of the first input from the applied one (none in the paper
    /// formulation): [`LnmpcSettings::input_rate_limit`] times δ.
    pub input_step: Option<[f64; 2]>,
}

impl Objective {
    /// From the settings.
    pub fn new(s: &LnmpcSettings) -> Self {
        Self {
            n: s.horizon_steps,
            dt: s.dt,
            q: match s.formulation {
                Formulation::Paper => s.q_diag,
                Formulation::Smooth => {
                    let (q, a) = (s.q_diag, s.added_q_diag);
                    [q[0] + a[0], q[1] + a[1], q[2] + a[2]]
                }
            },
            r: s.r_diag,
            p: s.terminal_diag.unwrap_or([0.0; 3]),
            form: s.cost_form,
            clf: s.clf,
            rho: s.clf_soft_weight,
            formulation: s.formulation,
            inc: match s.formulation {
                Formulation::Paper => [0.0; 2],
                Formulation::Smooth => s.increment_weight,
            },
            clf_margin: match s.formulation {
                Formulation::Paper => [0.0; 2],
                Formulation::Smooth => s.clf_reference_margin,
            },
            clf_slack: match s.formulation {
                Formulation::Paper => 0.0,
                Formulation::Smooth => s.clf_slack,
            },
            input_step: match s.formulation {
                Formulation::Paper => None,
                Formulation::Smooth => s.input_rate_limit.map(|a| [a[0] * s.dt, a[1] * s.dt]),
            },
        }
    }

    /// The box the CLF reference `h` (Eq. 43) is clipped into: the input box `bx` itself (paper
    /// Eq. 39e), or in the smooth formulation the box inset on every side by
    /// [`LnmpcSettings::clf_reference_margin`] times that input's range, so that `h` lies strictly
    /// inside 𝒰 (`docs/solver.md`, "Strong currents").
    #[inline]
    pub fn clf_reference_box(&self, bx: &InputBox) -> InputBox {
        if self.clf_margin == [0.0; 2] {
            return *bx;
        }
        let du = self.clf_margin[0] * (bx.u_max - bx.u_min);
        let dr = self.clf_margin[1] * (bx.r_max - bx.r_min);
        InputBox {
            u_min: bx.u_min + du,
            u_max: bx.u_max - du,
            r_min: bx.r_min + dr,
            r_max: bx.r_max - dr,
        }
    }

    /// The stage-0 CLF constraint of this formulation as a half-plane `a·v₀ ≤ b`: (39e) with `h`
    /// clipped into [`Objective::clf_reference_box`] and then into [`Objective::stage0_box`] (so
    /// that `h` itself is feasible: the stage-0 set is never empty), plus the slack ε. In the paper
    /// formulation this is [`clf_halfplane`] exactly.
    pub fn clf_halfplane(&self, prob: &OcpProblem<'_>) -> ([f64; 2], f64) {
        let (chi0, p) = (&prob.chi0, &prob.params);
        let rb = self.clf_reference_box(&p.input_box);
        let (uh, rh) = p.gains.clipped(chi0[0], chi0[1], chi0[2], p.ud, p.ex, &rb);
        let (uh, rh) = self.stage0_box(prob).clip(uh, rh);
        let a = [-chi0[0], -p.ex * chi0[1]];
        (a, a[0] * uh + a[1] * rh + self.clf_slack)
    }

    /// The box of the first input: the input box (39d), intersected in the smooth formulation with
    /// the inputs within [`Objective::input_step`] of the applied one `v₋₁` (when both are given).
    /// If `v₋₁` lies further than a step outside the box, that coordinate is pinned to the box point
    /// nearest to it.
    pub fn stage0_box(&self, prob: &OcpProblem<'_>) -> InputBox {
        let bx = prob.params.input_box;
        let (Some(step), Some(prev)) = (self.input_step, prob.prev_inputs.first()) else {
            return bx;
        };
        let limit = |lo: f64, hi: f64, c: f64, d: f64| {
            let (l, h) = (lo.max(c - d), hi.min(c + d));
            if l <= h {
                (l, h)
            } else {
                let m = sat(c, lo, hi);
                (m, m)
            }
        };
        let (u_min, u_max) = limit(bx.u_min, bx.u_max, prev[0], step[0]);
        let (r_min, r_max) = limit(bx.r_min, bx.r_max, prev[1], step[1]);
        InputBox {
            u_min,
            u_max,
            r_min,
            r_max,
        }
    }

    /// The CLF function of this formulation ([`clf_g_in`] with [`Objective::clf_reference_box`]).
    #[inline]
    pub fn clf_g(&self, chi: &[f64; 3], v: [f64; 2], p: &OcpParams) -> (f64, [f64; 5]) {
        clf_g_in(chi, v, p, &self.clf_reference_box(&p.input_box))
    }

    /// `v_{k−1}`: the input of stage k − 1 for `k ≥ 1`, else the last applied input if given.
    #[inline]
    fn input_before(k: usize, u: &[f64], prev: &[[f64; 2]]) -> Option<[f64; 2]> {
        if k >= 1 {
            Some([u[2 * k - 2], u[2 * k - 1]])
        } else {
            prev.first().copied()
        }
    }

    /// The input reference `v_ref,k` of stage k with `ψ̇_d,k = w`: 0 (`paper`) or `[U_d, w]` (`deviation`).
    #[inline]
    pub fn vref(&self, w: f64, p: &OcpParams) -> [f64; 2] {
        match self.form {
            CostForm::Paper => [0.0, 0.0],
            CostForm::Deviation => [p.ud, w],
        }
    }

    #[inline]
    fn stage_cost(&self, chi: &[f64; 3], v: [f64; 2], w: f64, p: &OcpParams) -> f64 {
        let vr = self.vref(w, p);
        let (du, dr) = (v[0] - vr[0], v[1] - vr[1]);
        self.dt
            * (self.q[0] * chi[0] * chi[0]
                + self.q[1] * chi[1] * chi[1]
                + self.q[2] * chi[2] * chi[2]
                + self.r[0] * du * du
                + self.r[1] * dr * dr)
    }

    #[inline]
    fn terminal(&self, chi: &[f64; 3]) -> f64 {
        self.p[0] * chi[0] * chi[0] + self.p[1] * chi[1] * chi[1] + self.p[2] * chi[2] * chi[2]
    }

    /// The softened every-stage CLF term δ·ρ·max(0, g_k)² (`clf = "all"`, stages k ≥ 1 only; zero otherwise).
    fn soft_clf_penalty(&self, k: usize, chi: &[f64; 3], v: [f64; 2], p: &OcpParams) -> f64 {
        if k >= 1 && self.clf == ClfMode::All {
            let g = self.clf_g(chi, v, p).0;
            if g > 0.0 {
                return self.dt * self.rho * g * g;
            }
        }
        0.0
    }

    /// `J(U)` (flat `U = [u₀, r₀, u₁, …]`), filling the predicted states (length N + 1).
    pub fn cost(&self, u: &[f64], prob: &OcpProblem<'_>, states: &mut [[f64; 3]]) -> f64 {
        let p = &prob.params;
        let mut chi = prob.chi0;
        states[0] = chi;
        let mut j = self.extra_terms(u, prob, None);
        // (sin ψ_k, cos ψ_k) carried along the rollout (StageAngles).
        let (mut s, mut c) = chi[2].sin_cos();
        for k in 0..self.n {
            let v = [u[2 * k], u[2 * k + 1]];
            let w = prob.psid_dot[k];
            j += self.stage_cost(&chi, v, w, p) + self.soft_clf_penalty(k, &chi, v, p);
            let a = StageAngles::new(s, c, w - v[1], self.dt);
            chi = rk4_state(&chi, &a, v, w, self.dt, p).0;
            (s, c) = (a.s1, a.c1);
            states[k + 1] = chi;
        }
        j + self.terminal(&chi)
    }

    /// The smooth formulation's input-rate term `Σ_k ‖v_k − v_{k−1}‖²_W / δ` over the stages whose
    /// `v_{k−1}` exists (from the inputs, or [`OcpProblem::prev_inputs`] at k = 0), adding its
    /// gradient into `grad` when given.
    fn extra_terms(&self, u: &[f64], prob: &OcpProblem<'_>, mut grad: Option<&mut [f64]>) -> f64 {
        let w = self.inc;
        if w == [0.0; 2] {
            return 0.0;
        }
        let mut j = 0.0;
        for k in 0..self.n {
            let Some(p1) = Self::input_before(k, u, prob.prev_inputs) else {
                continue;
            };
            for i in 0..2 {
                let d = u[2 * k + i] - p1[i];
                j += w[i] * d * d / self.dt;
                if let Some(g) = grad.as_deref_mut() {
                    let gd = 2.0 * w[i] * d / self.dt;
                    g[2 * k + i] += gd;
                    if k >= 1 {
                        g[2 * (k - 1) + i] -= gd;
                    }
                }
            }
        }
        j
    }

    /// `J(U)` and its exact gradient into `grad` (length 2N), using `states` (N + 1) and `sens` (N) as
    /// scratch. Forward rollout with RK4 sensitivities, then the adjoint sweep
    /// `λ_N = 2Pχ_N`, `λ_k = ∂ℓ_k/∂χ_k + A_kᵀλ_{k+1}`, `∇_{v_k}J = ∂ℓ_k/∂v_k + B_kᵀλ_{k+1}`.
    pub fn cost_grad(
        &self,
        u: &[f64],
        prob: &OcpProblem<'_>,
        states: &mut [[f64; 3]],
        sens: &mut [[f64; 15]],
        grad: &mut [f64],
    ) -> f64 {
        let p = &prob.params;
        let mut chi = prob.chi0;
        states[0] = chi;
        let mut j = 0.0;
        let (mut s, mut c) = chi[2].sin_cos();
        for k in 0..self.n {
            let v = [u[2 * k], u[2 * k + 1]];
            let w = prob.psid_dot[k];
            j += self.stage_cost(&chi, v, w, p) + self.soft_clf_penalty(k, &chi, v, p);
            let a = StageAngles::new(s, c, w - v[1], self.dt);
            let (next, sk) = rk4_state_sens(&chi, &a, v, w, self.dt, p);
            (s, c) = (a.s1, a.c1);
            sens[k] = sk;
            chi = next;
            states[k + 1] = chi;
        }
        j += self.terminal(&chi);
        let mut lam = [
            2.0 * self.p[0] * chi[0],
            2.0 * self.p[1] * chi[1],
            2.0 * self.p[2] * chi[2],
        ];
        for k in (0..self.n).rev() {
            let s = &sens[k];
            let x = states[k];
            let v = [u[2 * k], u[2 * k + 1]];
            let vr = self.vref(prob.psid_dot[k], p);
            // Bᵀλ: columns 3, 4 of the 3×5 sensitivity.
            let mut gu = 2.0 * self.dt * self.r[0] * (v[0] - vr[0])
                + s[3] * lam[0]
                + s[8] * lam[1]
                + s[13] * lam[2];
            let mut gr = 2.0 * self.dt * self.r[1] * (v[1] - vr[1])
                + s[4] * lam[0]
                + s[9] * lam[1]
                + s[14] * lam[2];
            let mut nl = [0.0; 3];
            for (i, nli) in nl.iter_mut().enumerate() {
                *nli = 2.0 * self.dt * self.q[i] * x[i]
                    + s[i] * lam[0]
                    + s[5 + i] * lam[1]
                    + s[10 + i] * lam[2];
            }
            if k >= 1 && self.clf == ClfMode::All {
                let (g, dg) = self.clf_g(&x, v, p);
                if g > 0.0 {
                    let c = 2.0 * self.dt * self.rho * g;
                    for i in 0..3 {
                        nl[i] += c * dg[i];
                    }
                    gu += c * dg[3];
                    gr += c * dg[4];
                }
            }
            grad[2 * k] = gu;
            grad[2 * k + 1] = gr;
            lam = nl;
        }
        j + self.extra_terms(u, prob, Some(grad))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::math::Rng;

    fn problem(psid: &[f64]) -> OcpProblem<'_> {
        OcpProblem {
            chi0: [3.0, -2.0, 0.7],
            psid_dot: psid,
            params: OcpParams::default(),
            prev_inputs: &[],
        }
    }

    /// The stage map and its sensitivities as they were written before the passes were specialised
    /// (kept here as the reference): the generic RK4 of `crate::math` on (36), and on (36) augmented by
    /// its variational equation, with `sin_cos` at every evaluation.
    mod generic {
        use super::super::{error_dynamics, OcpParams};
        use crate::math::rk4;

        pub fn stage_map(chi: &[f64; 3], v: [f64; 2], w: f64, h: f64, p: &OcpParams) -> [f64; 3] {
            rk4(
                &mut |_t, x: &[f64; 3]| error_dynamics(x, v, w, p.ud, p.ex),
                0.0,
                chi,
                h,
            )
        }

        pub fn stage_map_sens(
            chi: &[f64; 3],
            v: [f64; 2],
            w: f64,
            h: f64,
            p: &OcpParams,
        ) -> ([f64; 3], [f64; 15]) {
            let mut x0 = [0.0; 18];
            x0[..3].copy_from_slice(chi);
            x0[3] = 1.0;
            x0[3 + 5 + 1] = 1.0;
            x0[3 + 10 + 2] = 1.0;
            let (ud, ex) = (p.ud, p.ex);
            let (u, r) = (v[0], v[1]);
            let x1 = rk4(
                &mut |_t, x: &[f64; 18]| {
                    let (s, c) = x[2].sin_cos();
                    let mut d = [0.0; 18];
                    d[0] = r * x[1] + ud * c - u;
                    d[1] = -r * x[0] + ud * s - ex * r;
                    d[2] = w - r;
                    for j in 0..5 {
                        let (s0, s1, s2) = (x[3 + j], x[8 + j], x[13 + j]);
                        d[3 + j] = r * s1 - ud * s * s2;
                        d[8 + j] = -r * s0 + ud * c * s2;
                    }
                    d[3 + 3] -= 1.0;
                    d[3 + 4] += x[1];
                    d[8 + 4] -= x[0] + ex;
                    d[13 + 4] = -1.0;
                    d
                },
                0.0,
                &x0,
                h,
            );
            let mut s = [0.0; 15];
            s.copy_from_slice(&x1[3..]);
            ([x1[0], x1[1], x1[2]], s)
        }
    }

    /// `‖a − b‖∞ / ‖b‖∞` (0 when both are 0).
    fn rel(a: &[f64], b: &[f64]) -> f64 {
        let d = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let n = b.iter().map(|y| y.abs()).fold(0.0, f64::max);
        if d == 0.0 {
            0.0
        } else {
            d / n
        }
    }

    /// Column j of a row-major 3×5 sensitivity.
    fn col(s: &[f64; 15], j: usize) -> [f64; 3] {
        [s[j], s[5 + j], s[10 + j]]
    }

    #[test]
    fn small_angle_sin_cos_is_libm_to_a_few_ulps() {
        // Both branches (the series up to |x| = 1/8, libm beyond), against f64::sin_cos.
        let mut rng = Rng::new(17);
        for i in 0..100_000 {
            let x = match i % 3 {
                0 => rng.uniform_in(-0.125, 0.125),
                1 => rng.uniform_in(-1e-3, 1e-3),
                _ => rng.uniform_in(-3.0, 3.0),
            };
            let (s, c) = small_angle_sin_cos(x);
            let (s_ref, c_ref) = x.sin_cos();
            assert!(
                (s - s_ref).abs() <= 4.0 * f64::EPSILON * s_ref.abs(),
                "sin {x}: {s} vs {s_ref}"
            );
            assert!(
                (c - c_ref).abs() <= 4.0 * f64::EPSILON,
                "cos {x}: {c} vs {c_ref}"
            );
        }
        assert_eq!(small_angle_sin_cos(0.0), (0.0, 1.0));
    }

    #[test]
    fn written_out_stage_is_the_generic_rk4_to_rounding() {
        // Random states (headings well outside ±π, so the angle addition is checked where range
        // reduction matters), inputs in and far outside the box, steps up to 1 s, and random U_d, E_x:
        // the state and every sensitivity column agree norm-wise to 1e-12 (observed ≤ 5e-15).
        let mut rng = Rng::new(11);
        let mut worst = 0.0f64;
        for i in 0..20_000 {
            let p = OcpParams {
                ud: rng.uniform_in(0.05, 3.0),
                ex: rng.uniform_in(0.05, 5.0),
                ..OcpParams::default()
            };
            let chi = [
                rng.uniform_in(-30.0, 30.0),
                rng.uniform_in(-30.0, 30.0),
                rng.uniform_in(-50.0, 50.0),
            ];
            let v = [rng.uniform_in(-2.0, 3.0), rng.uniform_in(-1.5, 1.5)];
            let w = rng.uniform_in(-0.5, 0.5);
            let h = [0.1, 0.05, 0.3, 1.0][i % 4];
            let x_ref = generic::stage_map(&chi, v, w, h, &p);
            let (xs_ref, s_ref) = generic::stage_map_sens(&chi, v, w, h, &p);
            let x = stage_map(&chi, v, w, h, &p);
            let (xs, s) = stage_map_sens(&chi, v, w, h, &p);
            // The generic augmented RK4 integrates the state exactly as the plain one does.
            assert_eq!(xs_ref, x_ref);
            assert_eq!(xs, x, "one written-out state for both passes");
            worst = worst.max(rel(&x, &x_ref));
            for j in 0..5 {
                worst = worst.max(rel(&col(&s, j), &col(&s_ref, j)));
            }
            assert!(
                worst <= 1e-12,
                "chi {chi:?} v {v:?} w {w} h {h} p {p:?}: {x:?} vs {x_ref:?}, {s:?} vs {s_ref:?}"
            );
        }
        assert!(
            worst > 0.0,
            "the two forms differ somewhere (else this tests nothing new)"
        );
    }

    #[test]
    fn rollouts_with_carried_trigonometry_are_the_generic_ones_to_rounding() {
        // Objective::cost and cost_grad carry (sin ψ, cos ψ) from stage to stage; over the longest
        // horizon the settings allow (1000 stages) their states, sensitivities and cost still agree
        // with stage-by-stage generic RK4 to 1e-12.
        let mut rng = Rng::new(5);
        for n in [50usize, 1000] {
            let s = LnmpcSettings {
                horizon_steps: n,
                ..LnmpcSettings::paper()
            };
            let obj = Objective::new(&s);
            let psid: Vec<f64> = (0..n).map(|_| rng.uniform_in(-0.1, 0.1)).collect();
            let mut prob = problem(&psid);
            prob.chi0 = [
                rng.uniform_in(-10.0, 10.0),
                rng.uniform_in(-10.0, 10.0),
                2.5,
            ];
            let u: Vec<f64> = (0..2 * n)
                .map(|i| {
                    if i % 2 == 0 {
                        rng.uniform_in(0.0, 1.0)
                    } else {
                        rng.uniform_in(-0.2, 0.2)
                    }
                })
                .collect();
            let p = &prob.params;
            let mut chi = prob.chi0;
            let mut states_ref = vec![chi];
            let mut sens_ref = Vec::new();
            let mut j_ref = 0.0;
            for k in 0..n {
                let v = [u[2 * k], u[2 * k + 1]];
                j_ref += s.dt
                    * (s.q_diag[0] * chi[0] * chi[0]
                        + s.q_diag[1] * chi[1] * chi[1]
                        + s.q_diag[2] * chi[2] * chi[2]
                        + s.r_diag[0] * v[0] * v[0]
                        + s.r_diag[1] * v[1] * v[1]);
                sens_ref.push(generic::stage_map_sens(&chi, v, psid[k], s.dt, p).1);
                chi = generic::stage_map(&chi, v, psid[k], s.dt, p);
                states_ref.push(chi);
            }
            let mut st = vec![[0.0; 3]; n + 1];
            let mut se = vec![[0.0; 15]; n];
            let mut g = vec![0.0; 2 * n];
            let j = obj.cost(&u, &prob, &mut st);
            assert!(
                ((j - j_ref) / j_ref).abs() <= 1e-12,
                "n {n}: {j} vs {j_ref}"
            );
            let flat = |v: &[[f64; 3]]| v.iter().flatten().copied().collect::<Vec<f64>>();
            assert!(
                rel(&flat(&st), &flat(&states_ref)) <= 1e-12,
                "n {n}: cost states"
            );
            let jg = obj.cost_grad(&u, &prob, &mut st, &mut se, &mut g);
            assert!(
                ((jg - j_ref) / j_ref).abs() <= 1e-12,
                "n {n}: {jg} vs {j_ref}"
            );
            assert!(
                rel(&flat(&st), &flat(&states_ref)) <= 1e-12,
                "n {n}: gradient states"
            );
            for k in 0..n {
                for c in 0..5 {
                    let e = rel(&col(&se[k], c), &col(&sens_ref[k], c));
                    assert!(e <= 1e-12, "n {n} stage {k} column {c}: {e:e}");
                }
            }
        }
    }

    #[test]
    fn gradient_matches_central_differences_for_every_option() {
        // Independent check of the adjoint: central differences of J itself (error O(h²)), for both
        // formulations; the smooth one with its input-rate term with and without an applied input
        // (a second one is ignored).
        let n = 12;
        let psid: Vec<f64> = (0..n).map(|k| 0.0167 + 0.001 * k as f64).collect();
        let mut rng = Rng::new(3);
        let smooth = LnmpcSettings {
            formulation: Formulation::Smooth,
            increment_weight: [0.7, 3.0],
            added_q_diag: [10.0, 20.0, 1.0],
            ..LnmpcSettings::default()
        };
        let variants = [
            (LnmpcSettings::paper(), vec![]),
            (smooth.clone(), vec![]),
            (smooth.clone(), vec![[0.4, -0.05]]),
            (smooth, vec![[0.4, -0.05], [0.2, 0.1]]),
        ];
        for (base, prev) in &variants {
            for form in [CostForm::Paper, CostForm::Deviation] {
                for clf in [ClfMode::First, ClfMode::All, ClfMode::Off] {
                    let s = LnmpcSettings {
                        horizon_steps: n,
                        cost_form: form,
                        clf,
                        terminal_diag: Some([1.0, 2.0, 3.0]),
                        clf_soft_weight: 10.0,
                        ..base.clone()
                    };
                    let obj = Objective::new(&s);
                    let mut prob = problem(&psid);
                    prob.prev_inputs = prev;
                    let u: Vec<f64> = (0..2 * n)
                        .map(|i| {
                            if i % 2 == 0 {
                                rng.uniform_in(0.0, 1.0)
                            } else {
                                rng.uniform_in(-0.2, 0.2)
                            }
                        })
                        .collect();
                    let mut st = vec![[0.0; 3]; n + 1];
                    let mut se = vec![[0.0; 15]; n];
                    let mut g = vec![0.0; 2 * n];
                    obj.cost_grad(&u, &prob, &mut st, &mut se, &mut g);
                    let label = format!("{:?} {form:?} {clf:?} prev={prev:?}", s.formulation);
                    for i in 0..2 * n {
                        let h = 1e-6;
                        let mut up = u.clone();
                        up[i] += h;
                        let mut um = u.clone();
                        um[i] -= h;
                        let fd = (obj.cost(&up, &prob, &mut st) - obj.cost(&um, &prob, &mut st))
                            / (2.0 * h);
                        assert!(
                            (fd - g[i]).abs() < 1e-5 * (1.0 + fd.abs()),
                            "{label} i={i}: adjoint {} vs fd {fd}",
                            g[i]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn smooth_terms_are_the_documented_sums() {
        // The smooth formulation's cost minus the paper's, at the same inputs, is exactly the
        // input-rate sum Σ_k ‖v_k − v_{k−1}‖²_W/δ (v_{−1} the applied input) plus δ·Σ_k χ_kᵀ ΔQ χ_k
        // over the predicted states, evaluated here by hand.
        let n = 6;
        let psid = vec![0.02; n];
        let mut prob = problem(&psid);
        let prev = [[0.3, 0.05]];
        prob.prev_inputs = &prev;
        let u: Vec<f64> = (0..2 * n)
            .map(|i| {
                if i % 2 == 0 {
                    0.1 * i as f64
                } else {
                    -0.02 * i as f64
                }
            })
            .collect();
        let (w, dq) = ([0.7, 3.0], [10.0, 20.0, 1.0]);
        let smooth = LnmpcSettings {
            horizon_steps: n,
            increment_weight: w,
            added_q_diag: dq,
            ..LnmpcSettings::default()
        };
        let paper = LnmpcSettings {
            horizon_steps: n,
            ..LnmpcSettings::paper()
        };
        let mut st = vec![[0.0; 3]; n + 1];
        let jp = Objective::new(&paper).cost(&u, &prob, &mut st);
        let diff = Objective::new(&smooth).cost(&u, &prob, &mut st) - jp;
        let dt = smooth.dt;
        let mut expect = 0.0;
        let mut seq = vec![prev[0]];
        seq.extend((0..n).map(|k| [u[2 * k], u[2 * k + 1]]));
        for k in 1..seq.len() {
            for i in 0..2 {
                let d = seq[k][i] - seq[k - 1][i];
                expect += w[i] * d * d / dt;
            }
        }
        // The states do not depend on the formulation (same inputs, same model).
        for x in &st[..n] {
            expect += dt * (dq[0] * x[0] * x[0] + dq[1] * x[1] * x[1] + dq[2] * x[2] * x[2]);
        }
        assert!(
            (diff - expect).abs() < 1e-10 * (1.0 + expect),
            "{diff} vs {expect}"
        );
        // With zero added weights the smooth objective is the paper's, to the bit.
        let zero = LnmpcSettings {
            increment_weight: [0.0; 2],
            added_q_diag: [0.0; 3],
            ..smooth
        };
        assert_eq!(Objective::new(&zero).cost(&u, &prob, &mut st), jp);
    }

    #[test]
    fn projection_is_the_nearest_feasible_point() {
        // Brute force over a fine grid of the feasible set (independent of the closed form).
        let bx = InputBox::default();
        let mut rng = Rng::new(9);
        for _ in 0..200 {
            let chi0 = [
                rng.uniform_in(-10.0, 10.0),
                rng.uniform_in(-10.0, 10.0),
                rng.uniform_in(-1.5, 1.5),
            ];
            let (a, b) = clf_halfplane(&chi0, &OcpParams::default());
            let v = [rng.uniform_in(-1.0, 2.0), rng.uniform_in(-0.6, 0.6)];
            let w = project_stage0(v, a, b, &bx);
            assert!(w[0] >= bx.u_min && w[0] <= bx.u_max && w[1] >= bx.r_min && w[1] <= bx.r_max);
            assert!(a[0] * w[0] + a[1] * w[1] <= b + 1e-12 * (1.0 + b.abs()));
            let dist = (w[0] - v[0]).hypot(w[1] - v[1]);
            let mut best = f64::INFINITY;
            for i in 0..=400 {
                for k in 0..=400 {
                    let q = [i as f64 / 400.0, -0.2 + 0.4 * k as f64 / 400.0];
                    if a[0] * q[0] + a[1] * q[1] <= b {
                        best = best.min((q[0] - v[0]).hypot(q[1] - v[1]));
                    }
                }
            }
            // Grid spacing 2.5e-3 / 1e-3: the grid optimum is at most ≈ 2e-3 worse.
            assert!(dist <= best + 1e-12, "projection {dist} > grid {best}");
            assert!(dist >= best - 3e-3, "projection {dist} ≪ grid {best}");
        }
    }
}
