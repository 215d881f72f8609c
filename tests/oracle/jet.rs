//! Truncated Taylor series ("jets") of order two, and 3-vectors / 3x3
//! matrices of them.
//!
//! A [`Jet`] holds the first three Taylor coefficients of a scalar function
//! of time about `t = 0`: `f(t) = c0 + c1 t + c2 t^2 + O(t^3)`, so
//! `f(0) = c0`, `f'(0) = c1` and `f''(0) = 2 c2`. Every operation below
//! propagates the coefficients exactly (Cauchy products, the quotient and
//! square-root recurrences, and the second-order chain rule for elementary
//! functions), so any smooth geometric expression evaluated on jets yields its
//! exact first and second time derivatives along the curve, to rounding.
//! Nothing here is shared with the engine.

use std::ops::{Add, Div, Mul, Neg, Sub};

/// `c0 + c1 t + c2 t^2`, truncated after `t^2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Jet {
    pub c0: f64,
    pub c1: f64,
    pub c2: f64,
}

impl Jet {
    pub const fn new(c0: f64, c1: f64, c2: f64) -> Self {
        Jet { c0, c1, c2 }
    }

    /// A constant (time-independent) value.
    pub const fn cst(c0: f64) -> Self {
        Jet::new(c0, 0.0, 0.0)
    }

    /// The time derivative as a jet. Its `c2` would need the (unknown) third
    /// coefficient, so it is NaN: only `c0` and `c1` of anything computed
    /// from it may be used, and misuse shows up as NaN.
    pub fn deriv(self) -> Self {
        Jet::new(self.c1, 2.0 * self.c2, f64::NAN)
    }

    /// First derivative at t = 0.
    pub fn d1(self) -> f64 {
        self.c1
    }

    /// Second derivative at t = 0.
    pub fn d2(self) -> f64 {
        2.0 * self.c2
    }

    /// `g(self)` for a scalar function `g` with `g(c0) = g0`, `g'(c0) = g1`,
    /// `g''(c0) = g2` (second-order chain rule / Faa di Bruno).
    fn chain(self, g0: f64, g1: f64, g2: f64) -> Self {
        Jet::new(
            g0,
            g1 * self.c1,
            g1 * self.c2 + 0.5 * g2 * self.c1 * self.c1,
        )
    }

    pub fn sqrt(self) -> Self {
        let s0 = self.c0.sqrt();
        let s1 = self.c1 / (2.0 * s0);
        let s2 = (self.c2 - s1 * s1) / (2.0 * s0);
        Jet::new(s0, s1, s2)
    }

    pub fn sin(self) -> Self {
        let (s, c) = self.c0.sin_cos();
        self.chain(s, c, -s)
    }

    pub fn cos(self) -> Self {
        let (s, c) = self.c0.sin_cos();
        self.chain(c, -s, -c)
    }

    /// `acos`, valid for |c0| < 1.
    pub fn acos(self) -> Self {
        let x = self.c0;
        let one_m = 1.0 - x * x;
        let g1 = -1.0 / one_m.sqrt();
        let g2 = -x / (one_m * one_m.sqrt());
        self.chain(x.acos(), g1, g2)
    }

    /// `atan2(self, x)` (self is the "y" argument), by the bivariate
    /// second-order Taylor expansion with the exact gradient and Hessian.
    pub fn atan2(self, x: Jet) -> Self {
        let y = self;
        let (x0, y0) = (x.c0, y.c0);
        let r2 = x0 * x0 + y0 * y0;
        let r4 = r2 * r2;
        let gx = -y0 / r2;
        let gy = x0 / r2;
        let hxx = 2.0 * x0 * y0 / r4;
        let hyy = -hxx;
        let hxy = (y0 * y0 - x0 * x0) / r4;
        Jet::new(
            y0.atan2(x0),
            gx * x.c1 + gy * y.c1,
            gx * x.c2
                + gy * y.c2
                + 0.5 * (hxx * x.c1 * x.c1 + 2.0 * hxy * x.c1 * y.c1 + hyy * y.c1 * y.c1),
        )
    }
}

impl Add for Jet {
    type Output = Jet;
    fn add(self, o: Jet) -> Jet {
        Jet::new(self.c0 + o.c0, self.c1 + o.c1, self.c2 + o.c2)
    }
}

impl Sub for Jet {
    type Output = Jet;
    fn sub(self, o: Jet) -> Jet {
        Jet::new(self.c0 - o.c0, self.c1 - o.c1, self.c2 - o.c2)
    }
}

impl Neg for Jet {
    type Output = Jet;
    fn neg(self) -> Jet {
        Jet::new(-self.c0, -self.c1, -self.c2)
    }
}

impl Mul for Jet {
    type Output = Jet;
    fn mul(self, o: Jet) -> Jet {
        Jet::new(
            self.c0 * o.c0,
            self.c0 * o.c1 + self.c1 * o.c0,
            self.c0 * o.c2 + self.c1 * o.c1 + self.c2 * o.c0,
        )
    }
}

impl Div for Jet {
    type Output = Jet;
    fn div(self, o: Jet) -> Jet {
        let q0 = self.c0 / o.c0;
        let q1 = (self.c1 - q0 * o.c1) / o.c0;
        let q2 = (self.c2 - q0 * o.c2 - q1 * o.c1) / o.c0;
        Jet::new(q0, q1, q2)
    }
}

impl Mul<f64> for Jet {
    type Output = Jet;
    fn mul(self, s: f64) -> Jet {
        Jet::new(self.c0 * s, self.c1 * s, self.c2 * s)
    }
}

impl Add<f64> for Jet {
    type Output = Jet;
    fn add(self, s: f64) -> Jet {
        Jet::new(self.c0 + s, self.c1, self.c2)
    }
}

impl Sub<f64> for Jet {
    type Output = Jet;
    fn sub(self, s: f64) -> Jet {
        Jet::new(self.c0 - s, self.c1, self.c2)
    }
}

/// A 3-vector of jets.
pub type V3 = [Jet; 3];
/// A 3x3 matrix of jets, row-major.
pub type M3 = [[Jet; 3]; 3];

pub fn v_cst(a: [f64; 3]) -> V3 {
    [Jet::cst(a[0]), Jet::cst(a[1]), Jet::cst(a[2])]
}

pub fn v_add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn v_sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn v_scale(a: V3, s: Jet) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub fn v_scalef(a: V3, s: f64) -> V3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub fn v_dot(a: V3, b: V3) -> Jet {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn v_cross(a: V3, b: V3) -> V3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub fn v_norm(a: V3) -> Jet {
    v_dot(a, a).sqrt()
}

pub fn v_unit(a: V3) -> V3 {
    let n = v_norm(a);
    [a[0] / n, a[1] / n, a[2] / n]
}

pub fn v_c0(a: V3) -> [f64; 3] {
    [a[0].c0, a[1].c0, a[2].c0]
}

pub fn v_c1(a: V3) -> [f64; 3] {
    [a[0].c1, a[1].c1, a[2].c1]
}

pub fn v_c2(a: V3) -> [f64; 3] {
    [a[0].c2, a[1].c2, a[2].c2]
}

pub fn v_deriv(a: V3) -> V3 {
    [a[0].deriv(), a[1].deriv(), a[2].deriv()]
}

pub fn m_cst(m: [[f64; 3]; 3]) -> M3 {
    [v_cst(m[0]), v_cst(m[1]), v_cst(m[2])]
}

/// The matrix with the given columns.
pub fn m_from_cols(x: V3, y: V3, z: V3) -> M3 {
    [[x[0], y[0], z[0]], [x[1], y[1], z[1]], [x[2], y[2], z[2]]]
}

pub fn m_mul(a: M3, b: M3) -> M3 {
    let mut r = [[Jet::cst(0.0); 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    r
}

pub fn m_t(a: M3) -> M3 {
    let mut r = a;
    for (i, row) in r.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = a[j][i];
        }
    }
    r
}

pub fn m_vec(a: M3, v: V3) -> V3 {
    [v_dot(a[0], v), v_dot(a[1], v), v_dot(a[2], v)]
}

pub fn m_deriv(a: M3) -> M3 {
    [v_deriv(a[0]), v_deriv(a[1]), v_deriv(a[2])]
}

/// One Taylor coefficient (0, 1 or 2) of every entry.
pub fn m_coef(a: M3, k: usize) -> [[f64; 3]; 3] {
    let mut r = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] = [a[i][j].c0, a[i][j].c1, a[i][j].c2][k];
        }
    }
    r
}

/// The axial vector of the skew-symmetric part of a matrix:
/// `vee(skew(w)) = w`.
pub fn vee_j(m: M3) -> V3 {
    [
        (m[2][1] - m[1][2]) * 0.5,
        (m[0][2] - m[2][0]) * 0.5,
        (m[1][0] - m[0][1]) * 0.5,
    ]
}

// ---- plain f64 helpers --------------------------------------------------

pub type F3 = [f64; 3];
pub type F33 = [[f64; 3]; 3];

pub fn f_add(a: F3, b: F3) -> F3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}

pub fn f_sub(a: F3, b: F3) -> F3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}

pub fn f_scale(a: F3, s: f64) -> F3 {
    [a[0] * s, a[1] * s, a[2] * s]
}

pub fn f_dot(a: F3, b: F3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

pub fn f_cross(a: F3, b: F3) -> F3 {
    [
        a[1] * b[2] - a[2] * b[1],
        a[2] * b[0] - a[0] * b[2],
        a[0] * b[1] - a[1] * b[0],
    ]
}

pub fn f_norm(a: F3) -> f64 {
    f_dot(a, a).sqrt()
}

pub fn f_unit(a: F3) -> F3 {
    f_scale(a, 1.0 / f_norm(a))
}

pub fn f_mm(a: F33, b: F33) -> F33 {
    let mut r = [[0.0; 3]; 3];
    for (i, row) in r.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = a[i][0] * b[0][j] + a[i][1] * b[1][j] + a[i][2] * b[2][j];
        }
    }
    r
}

pub fn f_mt(a: F33) -> F33 {
    let mut r = a;
    for (i, row) in r.iter_mut().enumerate() {
        for (j, e) in row.iter_mut().enumerate() {
            *e = a[j][i];
        }
    }
    r
}

pub fn f_mv(a: F33, v: F3) -> F3 {
    [f_dot(a[0], v), f_dot(a[1], v), f_dot(a[2], v)]
}

pub fn f_madd(a: F33, b: F33) -> F33 {
    let mut r = a;
    for i in 0..3 {
        for j in 0..3 {
            r[i][j] += b[i][j];
        }
    }
    r
}

pub fn f_mscale(a: F33, s: f64) -> F33 {
    let mut r = a;
    for row in r.iter_mut() {
        for e in row.iter_mut() {
            *e *= s;
        }
    }
    r
}

pub fn f_skew(w: F3) -> F33 {
    [[0.0, -w[2], w[1]], [w[2], 0.0, -w[0]], [-w[1], w[0], 0.0]]
}

pub fn f_vee(m: F33) -> F3 {
    [
        0.5 * (m[2][1] - m[1][2]),
        0.5 * (m[0][2] - m[2][0]),
        0.5 * (m[1][0] - m[0][1]),
    ]
}

pub const F_ID: F33 = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// `Rz(yaw) * Ry(pitch) * Rx(roll)`.
pub fn rpy_matrix(roll: f64, pitch: f64, yaw: f64) -> F33 {
    let (sr, cr) = roll.sin_cos();
    let (sp, cp) = pitch.sin_cos();
    let (sy, cy) = yaw.sin_cos();
    let rx = [[1.0, 0.0, 0.0], [0.0, cr, -sr], [0.0, sr, cr]];
    let ry = [[cp, 0.0, sp], [0.0, 1.0, 0.0], [-sp, 0.0, cp]];
    let rz = [[cy, -sy, 0.0], [sy, cy, 0.0], [0.0, 0.0, 1.0]];
    f_mm(rz, f_mm(ry, rx))
}

/// The rotation `Exp(skew(th))` (Rodrigues), in plain f64, used only by the
/// finite-difference checks.
pub fn exp_so3(th: F3) -> F33 {
    let a = f_norm(th);
    let k = f_skew(th);
    let k2 = f_mm(k, k);
    let (s, c) = if a < 1e-4 {
        // Series forms of sin(a)/a and (1 - cos a)/a^2.
        let a2 = a * a;
        (
            1.0 - a2 / 6.0 + a2 * a2 / 120.0,
            0.5 - a2 / 24.0 + a2 * a2 / 720.0,
        )
    } else {
        (a.sin() / a, (1.0 - a.cos()) / (a * a))
    };
    f_madd(F_ID, f_madd(f_mscale(k, s), f_mscale(k2, c)))
}
