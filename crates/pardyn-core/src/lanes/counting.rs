//! One lane that counts what the kernel does with it: the flop count of
//! `docs/performance.md` comes from running the kernel on [`Counted`],
//! not from reading the code.

use super::Lanes;
use std::cell::Cell;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Operations per kind, per lane.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OperationCount {
    /// Additions and subtractions.
    pub add: u64,
    /// Multiplications.
    pub mul: u64,
    /// Fused multiply-adds (two flops each).
    pub fma: u64,
    /// Divisions.
    pub div: u64,
    /// Square roots.
    pub sqrt: u64,
    /// Comparisons, selects, absolute values, roundings and negations.
    pub other: u64,
}

impl OperationCount {
    /// Floating-point operations, a fused multiply-add counting two.
    pub fn flops(&self) -> u64 {
        self.add + self.mul + 2 * self.fma + self.div + self.sqrt
    }
}

thread_local! {
    static COUNT: Cell<OperationCount> = Cell::new(OperationCount::default());
}

#[derive(Clone, Copy)]
enum Kind {
    Add,
    Mul,
    Fma,
    Div,
    Sqrt,
    Other,
}

fn tally(kind: Kind) {
    COUNT.with(|c| {
        let mut n = c.get();
        let field = match kind {
            Kind::Add => &mut n.add,
            Kind::Mul => &mut n.mul,
            Kind::Fma => &mut n.fma,
            Kind::Div => &mut n.div,
            Kind::Sqrt => &mut n.sqrt,
            Kind::Other => &mut n.other,
        };
        *field += 1;
        c.set(n);
    });
}

/// Runs `f` and returns what it did on [`Counted`] lanes on this thread.
pub fn count<R>(f: impl FnOnce() -> R) -> (R, OperationCount) {
    COUNT.with(|c| c.set(OperationCount::default()));
    let r = f();
    (r, COUNT.with(|c| c.get()))
}

/// An f64 whose every operation is counted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Counted(pub f64);

impl Add for Counted {
    type Output = Self;
    fn add(self, o: Self) -> Self {
        tally(Kind::Add);
        Counted(self.0 + o.0)
    }
}

impl Sub for Counted {
    type Output = Self;
    fn sub(self, o: Self) -> Self {
        tally(Kind::Add);
        Counted(self.0 - o.0)
    }
}

impl Mul for Counted {
    type Output = Self;
    fn mul(self, o: Self) -> Self {
        tally(Kind::Mul);
        Counted(self.0 * o.0)
    }
}

impl Div for Counted {
    type Output = Self;
    fn div(self, o: Self) -> Self {
        tally(Kind::Div);
        Counted(self.0 / o.0)
    }
}

impl Neg for Counted {
    type Output = Self;
    fn neg(self) -> Self {
        tally(Kind::Other);
        Counted(-self.0)
    }
}

impl Lanes for Counted {
    const WIDTH: usize = 1;
    type Mask = bool;

    fn splat(x: f64) -> Self {
        Counted(x)
    }
    fn load(values: &[f64]) -> Self {
        Counted(values[0])
    }
    fn store(self, out: &mut [f64]) {
        out[0] = self.0;
    }
    fn mul_add(self, a: Self, b: Self) -> Self {
        tally(Kind::Fma);
        Counted(self.0.mul_add(a.0, b.0))
    }
    fn sqrt(self) -> Self {
        tally(Kind::Sqrt);
        Counted(self.0.sqrt())
    }
    fn abs(self) -> Self {
        tally(Kind::Other);
        Counted(self.0.abs())
    }
    fn round(self) -> Self {
        tally(Kind::Other);
        Counted(self.0.round_ties_even())
    }
    fn lt(self, o: Self) -> bool {
        tally(Kind::Other);
        self.0 < o.0
    }
    fn le(self, o: Self) -> bool {
        tally(Kind::Other);
        self.0 <= o.0
    }
    fn eq(self, o: Self) -> bool {
        tally(Kind::Other);
        self.0 == o.0
    }
    fn larger(self, o: Self) -> Self {
        tally(Kind::Other);
        if o.0 > self.0 {
            o
        } else {
            self
        }
    }
    fn smaller(self, o: Self) -> Self {
        tally(Kind::Other);
        if o.0 < self.0 {
            o
        } else {
            self
        }
    }
    fn select(mask: bool, a: Self, b: Self) -> Self {
        tally(Kind::Other);
        if mask {
            a
        } else {
            b
        }
    }
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    fn or(a: bool, b: bool) -> bool {
        a | b
    }
    fn not(a: bool) -> bool {
        !a
    }
    fn bits(mask: bool) -> u32 {
        mask as u32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn counts_each_kind_once_per_operation() {
        let (x, n) = count(|| {
            let a = Counted(2.0);
            let b = Counted(3.0);
            (a * b + a).mul_add(b, a).sqrt() / b
        });
        assert_eq!(x.0, ((2.0f64 * 3.0 + 2.0) * 3.0 + 2.0).sqrt() / 3.0);
        assert_eq!(
            n,
            OperationCount {
                add: 1,
                mul: 1,
                fma: 1,
                div: 1,
                sqrt: 1,
                other: 0
            }
        );
        assert_eq!(n.flops(), 6);
    }
}
