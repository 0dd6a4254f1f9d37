//! A small seeded pseudo-random generator for the packing step.
//!
//! Agglomerates must be bit-for-bit reproducible from `(parameters, seed)`, on every platform and
//! in every future build, so the generator is written out here instead of depending on a crate
//! whose stream might change between versions. xoshiro256** is fast, has a 2^256 − 1 period and
//! passes the usual statistical batteries; splitmix64 expands the 64-bit user seed into the
//! 256-bit state so that neighbouring seeds (1, 2, 3 …) still give unrelated streams.

use glam::DVec3;

/// One splitmix64 step: advances `state` and returns a well-mixed 64-bit value.
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// xoshiro256** generator.
#[derive(Clone, Debug)]
pub(crate) struct Rng {
    s: [u64; 4],
}

impl Rng {
    /// Seeds the generator. Every seed (including 0) gives a valid, non-zero state.
    pub(crate) fn new(seed: u64) -> Self {
        let mut sm = seed;
        let s = [
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
            splitmix64(&mut sm),
        ];
        Rng { s }
    }

    pub(crate) fn next_u64(&mut self) -> u64 {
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

    /// Uniform in [0, 1), using the top 53 bits so every value is an exact multiple of 2^-53.
    pub(crate) fn next_f64(&mut self) -> f64 {
        (self.next_u64() >> 11) as f64 * (1.0 / (1u64 << 53) as f64)
    }

    /// Uniformly distributed unit vector (rejection from the cube, then normalised; rejecting
    /// points near the origin keeps the normalisation well conditioned).
    pub(crate) fn unit_vector(&mut self) -> DVec3 {
        loop {
            let v = DVec3::new(
                2.0 * self.next_f64() - 1.0,
                2.0 * self.next_f64() - 1.0,
                2.0 * self.next_f64() - 1.0,
            );
            let l2 = v.length_squared();
            if l2 > 1e-6 && l2 <= 1.0 {
                return v / l2.sqrt();
            }
        }
    }

    /// Standard normal deviate (Marsaglia's polar method: one value per accepted pair, the second
    /// is dropped so that the generator holds no state besides its stream).
    pub(crate) fn normal(&mut self) -> f64 {
        loop {
            let u = 2.0 * self.next_f64() - 1.0;
            let v = 2.0 * self.next_f64() - 1.0;
            let s = u * u + v * v;
            if s > 0.0 && s < 1.0 {
                return u * (-2.0 * s.ln() / s).sqrt();
            }
        }
    }

    /// Point uniformly distributed by volume in the spherical shell `inner ≤ |x| ≤ outer`
    /// (`inner = 0` gives the full ball). The radius is drawn by inverting the r³ law, so thin
    /// shells cost no rejections.
    pub(crate) fn in_shell(&mut self, inner: f64, outer: f64) -> DVec3 {
        let dir = self.unit_vector();
        let (a3, b3) = (inner.powi(3), outer.powi(3));
        let r = (a3 + self.next_f64() * (b3 - a3)).cbrt();
        dir * r.clamp(inner, outer)
    }
}

#[cfg(test)]
mod tests {
    use super::Rng;

    #[test]
    fn same_seed_same_stream_and_different_seed_differs() {
        let mut a = Rng::new(7);
        let mut b = Rng::new(7);
        let mut c = Rng::new(8);
        let va: Vec<u64> = (0..16).map(|_| a.next_u64()).collect();
        let vb: Vec<u64> = (0..16).map(|_| b.next_u64()).collect();
        let vc: Vec<u64> = (0..16).map(|_| c.next_u64()).collect();
        assert_eq!(va, vb);
        assert_ne!(va, vc);
    }

    #[test]
    fn unit_interval_and_shell_bounds() {
        let mut r = Rng::new(0);
        for _ in 0..10_000 {
            let x = r.next_f64();
            assert!((0.0..1.0).contains(&x));
            let p = r.in_shell(0.5, 2.0).length();
            assert!((0.5 - 1e-12..=2.0 + 1e-12).contains(&p));
        }
    }

    #[test]
    fn normal_deviates_have_zero_mean_and_unit_variance() {
        let mut r = Rng::new(3);
        let n = 100_000;
        let z: Vec<f64> = (0..n).map(|_| r.normal()).collect();
        let mean = z.iter().sum::<f64>() / n as f64;
        let var = z.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
        let beyond_2 = z.iter().filter(|x| x.abs() > 2.0).count() as f64 / n as f64;
        // Sampling errors: mean 1/√n ≈ 0.003, variance √(2/n) ≈ 0.0045, tail fraction ≈ 0.0007.
        assert!(mean.abs() < 0.015, "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "variance {var}");
        assert!((beyond_2 - 0.0455).abs() < 0.0035, "P(|z| > 2) = {beyond_2}");
    }
}
