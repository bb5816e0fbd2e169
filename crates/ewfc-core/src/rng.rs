//! The one random-number generator of the core: ChaCha8 (`rand_chacha`), a portable,
//! named stream whose output depends only on the seed, never on the platform or the
//! thread that draws from it.

use rand_chacha::rand_core::{RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Seed of task `index` in a batch with seed `master`: SplitMix64 of the pair, so that
/// neighbouring tasks get unrelated seeds and any task can be replayed on its own with
/// the seed reported for it.
pub fn task_seed(master: u64, index: u64) -> u64 {
    fn splitmix(mut z: u64) -> u64 {
        z = z.wrapping_add(0x9E37_79B9_7F4A_7C15);
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    splitmix(splitmix(master) ^ index)
}

/// Seeded generator with the few draws the core needs.
#[derive(Debug, Clone)]
pub struct Rng(ChaCha8Rng);

impl Rng {
    /// Generator for a 64-bit seed (expanded to ChaCha's 256-bit key by `seed_from_u64`).
    pub fn new(seed: u64) -> Self {
        Rng(ChaCha8Rng::seed_from_u64(seed))
    }

    /// Uniform `f64` in `[0, 1)` with 53 random bits.
    #[inline]
    pub fn uniform(&mut self) -> f64 {
        (self.0.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniform `f64` in `[lo, hi)`.
    #[inline]
    pub fn uniform_in(&mut self, lo: f64, hi: f64) -> f64 {
        lo + self.uniform() * (hi - lo)
    }

    /// Uniform integer in `0..n` (`n >= 1`), unbiased (Lemire's multiply-and-reject).
    #[inline]
    pub fn below(&mut self, n: usize) -> usize {
        let n = n as u64;
        let threshold = n.wrapping_neg() % n;
        loop {
            let wide = u128::from(self.0.next_u64()) * u128::from(n);
            if (wide as u64) >= threshold {
                return (wide >> 64) as usize;
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: Vec<f64> = { let mut r = Rng::new(7); (0..5).map(|_| r.uniform()).collect() };
        let b: Vec<f64> = { let mut r = Rng::new(7); (0..5).map(|_| r.uniform()).collect() };
        let c: Vec<f64> = { let mut r = Rng::new(8); (0..5).map(|_| r.uniform()).collect() };
        assert_eq!(a, b);
        assert_ne!(a, c);
        assert_ne!(task_seed(7, 0), task_seed(7, 1));
        assert_ne!(task_seed(7, 0), task_seed(8, 0));
        assert_eq!(task_seed(7, 5), task_seed(7, 5));
    }

    #[test]
    fn below_is_in_range_and_roughly_uniform() {
        let mut r = Rng::new(1);
        let mut counts = [0usize; 7];
        for _ in 0..70_000 {
            counts[r.below(7)] += 1;
        }
        for c in counts {
            assert!((9_000..11_000).contains(&c), "{counts:?}");
        }
    }
}
