//! A small seeded random number generator: xoshiro256** seeded by SplitMix64.
//!
//! `evo-opt` keeps its own generator instead of depending on `rand` so that
//! the whole optimizer state (including the generator) serializes into a
//! checkpoint, and the stream of numbers for a given seed never changes with
//! a dependency upgrade. The generator is the public-domain xoshiro256** 1.0
//! of Blackman and Vigna; its 256-bit state is filled from the 64-bit seed by
//! SplitMix64, as its authors recommend.
//!
//! # References
//! - D. Blackman, S. Vigna, "Scrambled linear pseudorandom number generators",
//!   ACM Trans. Math. Softw. 47(4), 2021; reference C code `xoshiro256starstar.c`
//!   and `splitmix64.c` at <https://prng.di.unimi.it/>.

use serde::{Deserialize, Serialize};

/// SplitMix64 step: advances `state` and returns the next output.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
    z ^ (z >> 31)
}

/// xoshiro256** generator with a serializable state.
///
/// # Example
/// ```
/// let mut a = evo_opt::Rng::seed_from_u64(7);
/// let mut b = evo_opt::Rng::seed_from_u64(7);
/// assert_eq!(a.next_u64(), b.next_u64());
/// let u = a.next_f64();
/// assert!((0.0..1.0).contains(&u));
/// ```
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// Seeds the generator from a 64-bit seed through SplitMix64.
    #[must_use]
    pub fn seed_from_u64(seed: u64) -> Self {
        let mut sm = seed;
        let s =
            [splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm), splitmix64(&mut sm)];
        Self { s }
    }

    /// Builds the generator from a raw state; an all-zero state (the one
    /// fixed point of xoshiro) is replaced by the state of seed 0.
    #[must_use]
    pub fn from_state(s: [u64; 4]) -> Self {
        if s == [0; 4] { Self::seed_from_u64(0) } else { Self { s } }
    }

    /// Next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        let s = &mut self.s;
        let result = s[1].wrapping_mul(5).rotate_left(7).wrapping_mul(9);
        let t = s[1] << 17;
        s[2] ^= s[0];
        s[3] ^= s[1];
        s[1] ^= s[2];
        s[0] ^= s[3];
        s[2] ^= t;
        s[3] = s[3].rotate_left(45);
        result
    }

    /// Uniform number in `[0, 1)` with 53 random bits.
    pub fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform number in `[lower, upper)` (`lower` if the two are equal).
    pub fn uniform(&mut self, lower: f64, upper: f64) -> f64 {
        lower + (upper - lower) * self.next_f64()
    }

    /// Uniform integer in `0..n`, without modulo bias (Lemire's method).
    /// Returns 0 when `n` is 0.
    pub fn below(&mut self, n: usize) -> usize {
        if n <= 1 {
            return 0;
        }
        let n = n as u64;
        let threshold = n.wrapping_neg() % n;
        loop {
            let m = u128::from(self.next_u64()) * u128::from(n);
            if (m as u64) >= threshold {
                return (m >> 64) as usize;
            }
        }
    }

    /// Standard normal number (Box-Muller, one output per call).
    pub fn normal(&mut self) -> f64 {
        // u1 in (0, 1] so that ln(u1) is finite.
        let u1 = 1.0 - self.next_f64();
        let u2 = self.next_f64();
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Outputs of the reference `splitmix64.c` from seed 1234567.
    #[test]
    fn splitmix64_reference_vector() {
        let mut s = 1_234_567u64;
        let expected: [u64; 5] = [
            6_457_827_717_110_365_317,
            3_203_168_211_198_807_973,
            9_817_491_932_198_370_423,
            4_593_380_528_125_082_431,
            16_408_922_859_458_223_821,
        ];
        for e in expected {
            assert_eq!(splitmix64(&mut s), e);
        }
    }

    /// Outputs of the reference `xoshiro256starstar.c` from state [1, 2, 3, 4].
    #[test]
    fn xoshiro256starstar_reference_vector() {
        let mut rng = Rng::from_state([1, 2, 3, 4]);
        let expected: [u64; 4] = [11_520, 0, 1_509_978_240, 1_215_971_899_390_074_240];
        for e in expected {
            assert_eq!(rng.next_u64(), e);
        }
    }

    /// Unbiasedness of `below` and the range of `next_f64`, checked on 60 000
    /// draws: each of 6 bins holds 10 000 +- 5 sigma (sigma ~ 91).
    #[test]
    fn below_is_uniform() {
        let mut rng = Rng::seed_from_u64(3);
        let mut bins = [0usize; 6];
        for _ in 0..60_000 {
            bins[rng.below(6)] += 1;
        }
        for b in bins {
            assert!((b as f64 - 10_000.0).abs() < 5.0 * 91.3, "{bins:?}");
        }
        for _ in 0..1000 {
            let u = rng.next_f64();
            assert!((0.0..1.0).contains(&u));
        }
    }

    /// Mean and variance of 100 000 normals: 0 +- 0.02 and 1 +- 0.03 (about 5 sigma).
    #[test]
    fn normal_moments() {
        let mut rng = Rng::seed_from_u64(11);
        let n = 100_000;
        let xs: Vec<f64> = (0..n).map(|_| rng.normal()).collect();
        let mean = xs.iter().sum::<f64>() / n as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / n as f64;
        assert!(mean.abs() < 0.02, "{mean}");
        assert!((var - 1.0).abs() < 0.03, "{var}");
    }
}
