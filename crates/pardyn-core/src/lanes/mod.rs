//! SIMD lanes: a few samples side by side, one per lane, as structure of
//! arrays (rapier's `SimdReal`). The batched kernel is written once over
//! [`Lanes`] and instantiated for `f64` (one lane, the reference), for
//! [`F64x4`] (AVX2 + FMA) and for [`F64x8`] (AVX-512F).
//!
//! Why `std::arch` and not a crate: `wide` picks its width at compile time
//! (without `-C target-cpu` its `f64x8` is four SSE2 pairs), `pulp` hides
//! AVX-512 behind a feature of its own; twenty one-line methods over the
//! intrinsics, inlined into a `#[target_feature]` entry point, give one
//! binary that runs everywhere and uses the widest unit at run time
//! ([`Isa::detect`]). Every method is `#[inline(always)]` so that the whole
//! kernel is one function compiled with the entry point's features.
//!
//! Masks are per-lane booleans; branches on data become [`Lanes::select`].

pub mod counting;
mod scalar;
pub mod trig;
#[cfg(target_arch = "x86_64")]
mod x86;

use std::ops::{Add, Div, Mul, Neg, Sub};

#[cfg(target_arch = "x86_64")]
pub use x86::{F64x4, F64x8};

/// A vector of `WIDTH` f64 lanes with the arithmetic the kernel needs.
pub trait Lanes:
    Copy
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
{
    /// Number of lanes.
    const WIDTH: usize;
    /// One boolean per lane.
    type Mask: Copy;

    /// Every lane `x`.
    fn splat(x: f64) -> Self;
    /// Lanes from `values[..WIDTH]` (panics if shorter).
    fn load(values: &[f64]) -> Self;
    /// Writes the lanes to `out[..WIDTH]` (panics if shorter).
    fn store(self, out: &mut [f64]);
    /// `self * a + b`, fused where the unit has FMA.
    fn mul_add(self, a: Self, b: Self) -> Self;
    /// Square root per lane.
    fn sqrt(self) -> Self;
    /// `|x|` per lane.
    fn abs(self) -> Self;
    /// Nearest integer per lane, ties to even.
    fn round(self) -> Self;
    /// `self < other` per lane (false if either is NaN).
    fn lt(self, other: Self) -> Self::Mask;
    /// `self <= other` per lane (false if either is NaN).
    fn le(self, other: Self) -> Self::Mask;
    /// `self == other` per lane (false if either is NaN).
    fn eq(self, other: Self) -> Self::Mask;
    /// Per lane `other` where it is greater than `self`, else `self` (so
    /// `self` where `other` is NaN or equal): one instruction on x86.
    fn larger(self, other: Self) -> Self;
    /// Per lane `other` where it is less than `self`, else `self` (so
    /// `self` where `other` is NaN or equal): one instruction on x86, the
    /// mirror of [`Lanes::larger`].
    fn smaller(self, other: Self) -> Self;
    /// Per lane: `a` where `mask`, else `b`.
    fn select(mask: Self::Mask, a: Self, b: Self) -> Self;
    /// Lane-wise and.
    fn and(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise or.
    fn or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lane-wise not.
    fn not(a: Self::Mask) -> Self::Mask;
    /// Bit k set if lane k is true.
    fn bits(mask: Self::Mask) -> u32;

    /// `self > other` per lane (false if either is NaN).
    #[inline(always)]
    fn gt(self, other: Self) -> Self::Mask {
        other.lt(self)
    }

    /// True where the lane is neither NaN nor infinite.
    #[inline(always)]
    fn is_finite(self) -> Self::Mask {
        self.abs().le(Self::splat(f64::MAX))
    }

    /// Lane `k` (for the rare scalar fallbacks and for tests).
    #[inline(always)]
    fn lane(self, k: usize) -> f64 {
        let mut out = [0.0; 8];
        self.store(&mut out);
        out[k]
    }

    /// Lanes from a function of the lane index.
    #[inline(always)]
    fn from_fn(f: impl Fn(usize) -> f64) -> Self {
        let values: [f64; 8] = std::array::from_fn(|k| if k < Self::WIDTH { f(k) } else { 0.0 });
        Self::load(&values)
    }
}

/// The widest lane type this processor runs, found at run time.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// One lane.
    Scalar,
    /// Four lanes, AVX2 and FMA.
    Avx2,
    /// Eight lanes, AVX-512F.
    Avx512,
}

impl Isa {
    /// The widest instruction set available here.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            if std::arch::is_x86_feature_detected!("avx512f") {
                return Isa::Avx512;
            }
            if std::arch::is_x86_feature_detected!("avx2")
                && std::arch::is_x86_feature_detected!("fma")
            {
                return Isa::Avx2;
            }
        }
        Isa::Scalar
    }

    /// The instruction set of every batched computation: the widest this
    /// processor has, or the one named by `PARDYN_ISA` (`scalar`, `avx2`,
    /// `avx512`) where available, to compare them. Read once.
    pub fn configured() -> Self {
        static ISA: std::sync::OnceLock<Isa> = std::sync::OnceLock::new();
        *ISA.get_or_init(|| {
            let named = std::env::var("PARDYN_ISA").ok().and_then(|name| {
                [Isa::Scalar, Isa::Avx2, Isa::Avx512]
                    .into_iter()
                    .find(|i| i.name() == name && i.available())
            });
            named.unwrap_or_else(Isa::detect)
        })
    }

    /// True if this processor can run `self`.
    pub fn available(self) -> bool {
        match self {
            Isa::Scalar => true,
            #[cfg(target_arch = "x86_64")]
            Isa::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            Isa::Avx512 => std::arch::is_x86_feature_detected!("avx512f"),
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// Samples per kernel call.
    pub fn width(self) -> usize {
        match self {
            Isa::Scalar => 1,
            Isa::Avx2 => 4,
            Isa::Avx512 => 8,
        }
    }

    /// Name in reports: `scalar`, `avx2`, `avx512`.
    pub fn name(self) -> &'static str {
        match self {
            Isa::Scalar => "scalar",
            Isa::Avx2 => "avx2",
            Isa::Avx512 => "avx512",
        }
    }
}
