//! A small seedable pseudo-random generator for reproducible tests, benchmark fixtures and
//! seeded noise (the fault injector's sensor noise): SplitMix64.
//!
//! # Math
//!
//! Steele, Lea & Flood, *Fast splittable pseudorandom number generators*, OOPSLA 2014: a
//! Weyl sequence with the increment `0x9e3779b97f4a7c15` (the golden ratio in 64 bits), each
//! state mixed by two xor-shift-multiply rounds (Stafford's "Mix13" variant). Period `2⁶⁴`,
//! every seed valid, and it passes BigCrush; it is not cryptographic. Doubles take the top 53
//! bits.
//!
//! # Allocation
//!
//! None.

/// SplitMix64: a 64-bit state; the same seed gives the same stream on every platform.
///
/// # Example
///
/// ```
/// use phorce_core::rng::SplitMix64;
///
/// let mut a = SplitMix64::new(7);
/// let mut b = SplitMix64::new(7);
/// let x = a.uniform(-1.0, 1.0);
/// assert!((-1.0..1.0).contains(&x));
/// assert_eq!(x, b.uniform(-1.0, 1.0));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct SplitMix64 {
    state: u64,
}

impl SplitMix64 {
    /// A generator from a seed.
    #[must_use]
    pub fn new(seed: u64) -> Self {
        Self { state: seed }
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.state = self.state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in `[0, 1)` (53 random bits).
    pub fn unit(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform in `(0, 1]` (53 random bits; never 0, so that its logarithm is finite).
    pub fn unit_open_closed(&mut self) -> f64 {
        ((self.next_u64() >> 11) + 1) as f64 / (1u64 << 53) as f64
    }

    /// Uniform in `[lo, hi)`.
    pub fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        lo + (hi - lo) * self.unit()
    }

    /// Standard normal by the Box–Muller transform (Box & Muller, *Ann. Math. Statist.* 29,
    /// 1958), from two draws of [`Self::unit_open_closed`].
    pub fn normal(&mut self) -> f64 {
        let (u1, u2) = (self.unit_open_closed(), self.unit_open_closed());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The reference stream of the published algorithm for seed 1234567 (the first outputs
    /// of Vigna's `splitmix64.c`, as listed by several independent ports).
    #[test]
    fn matches_the_reference_stream() {
        let mut g = SplitMix64::new(1234567);
        let expected: [u64; 5] = [
            6457827717110365317,
            3203168211198807973,
            9817491932198370423,
            4593380528125082431,
            16408922859458223821,
        ];
        for e in expected {
            assert_eq!(g.next_u64(), e);
        }
    }

    /// Ranges, and the first two moments of the normal draws over 200,000 samples
    /// (tolerances: five standard errors, 5/√n and 5·√2/√n).
    #[test]
    fn draws_are_in_range_with_the_right_moments() {
        let mut g = SplitMix64::new(42);
        let n = 200_000;
        let (mut sum, mut sq) = (0.0, 0.0);
        for _ in 0..n {
            let u = g.unit();
            assert!((0.0..1.0).contains(&u));
            let w = g.unit_open_closed();
            assert!(w > 0.0 && w <= 1.0);
            let x = g.normal();
            sum += x;
            sq += x * x;
        }
        let mean = sum / n as f64;
        let var = sq / n as f64 - mean * mean;
        let se = 1.0 / (n as f64).sqrt();
        assert!(mean.abs() < 5.0 * se, "mean {mean}");
        assert!((var - 1.0).abs() < 5.0 * 2f64.sqrt() * se, "variance {var}");
    }
}
