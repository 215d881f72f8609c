//! Explicit Runge-Kutta steps for `dy/dt = f(t, y)`: the classical
//! fourth-order method and the Dormand-Prince 5(4) embedded pair
//! (Dormand & Prince, J. Comput. Appl. Math. 6, 1980; the tableau of
//! Hairer, Norsett & Wanner, *Solving ODEs I*, table II.5.2).
//!
//! Every stage is told whether it sits at the end of its step (`c = 1`), so
//! that a right-hand side with a jump at the step's end (a breakpoint of a
//! force program) can give its left limit there: a step then integrates one
//! smooth piece and keeps its order.

use nalgebra::SVector;

/// A state vector of `N` numbers.
pub type Vector<const N: usize> = SVector<f64, N>;

/// A right-hand side `f(t, y)` that may fail (the model cannot be evaluated
/// at that state).
pub trait OdeSystem<const N: usize> {
    /// Why `f` could not be evaluated.
    type Failure;
    /// `f(t, y)`; `at_step_end` asks for the left limit in `t`.
    fn derivative(
        &mut self,
        t: f64,
        at_step_end: bool,
        y: &Vector<N>,
    ) -> Result<Vector<N>, Self::Failure>;
}

/// One classical RK4 step of length `h` from `(t, y)`, with `k1 = f(t, y)`
/// already known.
pub fn rk4_step<S: OdeSystem<N>, const N: usize>(
    system: &mut S,
    t: f64,
    y: &Vector<N>,
    k1: &Vector<N>,
    h: f64,
) -> Result<Vector<N>, S::Failure> {
    let k2 = system.derivative(t + 0.5 * h, false, &(y + k1 * (0.5 * h)))?;
    let k3 = system.derivative(t + 0.5 * h, false, &(y + k2 * (0.5 * h)))?;
    let k4 = system.derivative(t + h, true, &(y + k3 * h))?;
    Ok(y + (k1 + (k2 + k3) * 2.0 + k4) * (h / 6.0))
}

/// Nodes `c_i` of Dormand-Prince 5(4).
const C: [f64; 7] = [0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0];

/// Rows of the Runge-Kutta matrix `a_ij` (row `i` has `i` entries); the
/// last row is also the fifth-order weights `b_i`.
const A: [&[f64]; 7] = [
    &[],
    &[1.0 / 5.0],
    &[3.0 / 40.0, 9.0 / 40.0],
    &[44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
    &[
        19372.0 / 6561.0,
        -25360.0 / 2187.0,
        64448.0 / 6561.0,
        -212.0 / 729.0,
    ],
    &[
        9017.0 / 3168.0,
        -355.0 / 33.0,
        46732.0 / 5247.0,
        49.0 / 176.0,
        -5103.0 / 18656.0,
    ],
    &[
        35.0 / 384.0,
        0.0,
        500.0 / 1113.0,
        125.0 / 192.0,
        -2187.0 / 6784.0,
        11.0 / 84.0,
    ],
];

/// `b_i - b*_i`: fifth-order weights less the embedded fourth-order ones.
const E: [f64; 7] = [
    71.0 / 57600.0,
    0.0,
    -71.0 / 16695.0,
    71.0 / 1920.0,
    -17253.0 / 339200.0,
    22.0 / 525.0,
    -1.0 / 40.0,
];

/// One Dormand-Prince step of length `h` from `(t, y)` with `k1 = f(t, y)`:
/// the fifth-order solution and the difference between it and the embedded
/// fourth-order one (the local error estimate).
pub fn dopri5_step<S: OdeSystem<N>, const N: usize>(
    system: &mut S,
    t: f64,
    y: &Vector<N>,
    k1: &Vector<N>,
    h: f64,
) -> Result<(Vector<N>, Vector<N>), S::Failure> {
    let mut k = [Vector::<N>::zeros(); 7];
    k[0] = *k1;
    for i in 1..7 {
        let mut yi = *y;
        for (j, a) in A[i].iter().enumerate() {
            yi += k[j] * (h * a);
        }
        if i == 6 {
            // Stage 7 is evaluated at the fifth-order solution itself.
            let error = k[..6]
                .iter()
                .zip(&E)
                .fold(Vector::<N>::zeros(), |e, (kj, ej)| e + kj * (h * ej));
            k[6] = system.derivative(t + C[6] * h, true, &yi)?;
            return Ok((yi, error + k[6] * (h * E[6])));
        }
        k[i] = system.derivative(t + C[i] * h, C[i] == 1.0, &yi)?;
    }
    unreachable!("the loop returns at its last stage")
}

/// The error of a step relative to the tolerance, `max_i |e_i| / (atol +
/// rtol max(|y_i|, |y_new_i|))`: at most 1 for a step to be accepted.
pub fn error_ratio<const N: usize>(
    y: &Vector<N>,
    y_new: &Vector<N>,
    error: &Vector<N>,
    absolute: f64,
    relative: f64,
) -> f64 {
    (0..N)
        .map(|i| error[i].abs() / (absolute + relative * y[i].abs().max(y_new[i].abs())))
        .fold(0.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `y'' = -y` with `y(0) = 1, y'(0) = 0`, and a time-dependent forcing
    /// `y2' = -y1 + cos(t)` in a second pair, whose exact solution is
    /// `y1 = cos t + t sin t / 2`.
    struct Oscillator;

    impl OdeSystem<4> for Oscillator {
        type Failure = ();
        fn derivative(&mut self, t: f64, _: bool, y: &Vector<4>) -> Result<Vector<4>, ()> {
            Ok(Vector::<4>::new(y[1], -y[0], y[3], -y[2] + t.cos()))
        }
    }

    fn exact(t: f64) -> Vector<4> {
        Vector::<4>::new(
            t.cos(),
            -t.sin(),
            t.cos() + 0.5 * t * t.sin(),
            -t.sin() + 0.5 * (t.sin() + t * t.cos()),
        )
    }

    fn global_error(steps: usize, dopri: bool) -> f64 {
        let (end, mut t) = (3.0, 0.0);
        let h = end / steps as f64;
        let mut y = exact(0.0);
        let mut sys = Oscillator;
        for _ in 0..steps {
            let k1 = sys.derivative(t, false, &y).unwrap();
            y = if dopri {
                dopri5_step(&mut sys, t, &y, &k1, h).unwrap().0
            } else {
                rk4_step(&mut sys, t, &y, &k1, h).unwrap()
            };
            t += h;
        }
        (y - exact(end)).amax()
    }

    #[test]
    fn rk4_is_fourth_order() {
        let order = (global_error(40, false) / global_error(80, false)).log2();
        assert!((order - 4.0).abs() < 0.05, "order {order}");
    }

    #[test]
    fn dormand_prince_is_fifth_order() {
        let order = (global_error(20, true) / global_error(40, true)).log2();
        assert!((order - 5.0).abs() < 0.15, "order {order}");
    }

    #[test]
    fn the_error_estimate_is_the_fourth_order_local_error() {
        // The local error of the embedded 4th-order solution is O(h^5).
        let mut sys = Oscillator;
        let y = exact(0.3);
        let k1 = sys.derivative(0.3, false, &y).unwrap();
        let est = |h: f64| {
            let (_, e) = dopri5_step(&mut Oscillator, 0.3, &y, &k1, h).unwrap();
            e.amax()
        };
        let order = (est(0.2) / est(0.1)).log2();
        assert!((order - 5.0).abs() < 0.3, "order {order}");
        // The fifth-order solution itself is closer to the truth than the estimate says.
        let (y5, e) = dopri5_step(&mut sys, 0.3, &y, &k1, 0.1).unwrap();
        assert!((y5 - exact(0.4)).amax() < e.amax());
    }

    #[test]
    fn tableau_rows_sum_to_their_nodes() {
        for (row, c) in A.iter().zip(&C) {
            let sum: f64 = row.iter().sum();
            assert!((sum - c).abs() < 1e-15, "{sum} vs {c}");
        }
        assert!(E.iter().sum::<f64>().abs() < 1e-15);
    }
}
