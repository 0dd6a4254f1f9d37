//! Counter-based uniform random numbers for the micro-cracking bond law (physics.md §3, model 3).
//!
//! A draw is a pure function of its key (scene seed, stream = bond id, counter = event count), so
//! the CPU and GPU backends draw the same U for the same micro-crack regardless of thread or
//! invocation order, and a run is reproducible from its seed alone.
//!
//! The generator is Philox4x32-10 (Salmon, Moraes, Dror & Shaw, "Parallel random numbers: as easy
//! as 1, 2, 3", SC 2011): ten rounds of a multiply–xor bijection on four 32-bit counter words with
//! a two-word key bumped by Weyl constants between rounds. It passes the TestU01 BigCrush battery
//! and needs only 32-bit integer operations; the 32×32 → 64-bit products it relies on are formed
//! from 16-bit halves here, exactly as WGSL (which has no 64-bit integers) has to form them.

/// Round multipliers of Philox4x32.
pub(crate) const M0: u32 = 0xD251_1F53;
pub(crate) const M1: u32 = 0xCD9E_8D57;
/// Key increments between rounds (golden ratio and √3 − 1 in 0.32 fixed point).
pub(crate) const W0: u32 = 0x9E37_79B9;
pub(crate) const W1: u32 = 0xBB67_AE85;
pub(crate) const ROUNDS: u32 = 10;

/// High and low words of the 64-bit product a·b, from 16-bit halves so that no intermediate
/// exceeds 32 bits.
#[inline]
pub fn mul_hi_lo(a: u32, b: u32) -> (u32, u32) {
    let (a0, a1) = (a & 0xFFFF, a >> 16);
    let (b0, b1) = (b & 0xFFFF, b >> 16);
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    // Bits 16..47 of the product: each term < 2^16, their sum < 3·2^16 fits easily.
    let mid = (p00 >> 16) + (p01 & 0xFFFF) + (p10 & 0xFFFF);
    let hi = p11 + (p01 >> 16) + (p10 >> 16) + (mid >> 16);
    (hi, a.wrapping_mul(b))
}

/// Philox4x32-10 block: four output words from a four-word counter and a two-word key.
pub fn philox4x32(counter: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    let mut c = counter;
    let mut k = key;
    for round in 0..ROUNDS {
        if round > 0 {
            k = [k[0].wrapping_add(W0), k[1].wrapping_add(W1)];
        }
        let (hi0, lo0) = mul_hi_lo(M0, c[0]);
        let (hi1, lo1) = mul_hi_lo(M1, c[2]);
        c = [hi1 ^ c[1] ^ k[0], lo1, hi0 ^ c[3] ^ k[1], lo0];
    }
    c
}

/// U uniform in the open interval (0, 1), keyed by (seed, stream, counter).
///
/// The seed is the Philox key (its two 32-bit halves); the counter block is (counter, stream, 0, 0).
/// The top 23 bits h of the first output word give U = (2h + 1)/2^24: the midpoints of 2^23 equal
/// cells, so 0 and 1 never occur, and every value has at most 24 significant bits — exactly
/// representable in f32, so a GPU twin computing in f32 obtains the identical U.
pub fn uniform(seed: u64, stream: u32, counter: u32) -> f64 {
    let key = [seed as u32, (seed >> 32) as u32];
    let h = philox4x32([counter, stream, 0, 0], key)[0] >> 9;
    (2 * h + 1) as f64 / (1u32 << 24) as f64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mul_hi_lo_matches_the_wide_product() {
        let cases = [
            0u32,
            1,
            0xFFFF,
            0x1_0000,
            0xFFFF_FFFF,
            M0,
            M1,
            0x8000_0001,
            0x1234_5678,
        ];
        for &a in &cases {
            for &b in &cases {
                let wide = a as u64 * b as u64;
                assert_eq!(
                    mul_hi_lo(a, b),
                    ((wide >> 32) as u32, wide as u32),
                    "{a:#x}·{b:#x}"
                );
            }
        }
    }

    /// The known-answer vectors published with the Random123 reference implementation.
    #[test]
    fn philox_known_answers() {
        assert_eq!(
            philox4x32([0; 4], [0; 2]),
            [0x6627_E8D5, 0xE169_C58D, 0xBC57_AC4C, 0x9B00_DBD8]
        );
        assert_eq!(
            philox4x32([u32::MAX; 4], [u32::MAX; 2]),
            [0x408F_276D, 0x41C8_3B0E, 0xA20B_C7C6, 0x6D54_51FD]
        );
        assert_eq!(
            philox4x32(
                [0x243F_6A88, 0x85A3_08D3, 0x1319_8A2E, 0x0370_7344],
                [0xA409_3822, 0x299F_31D0]
            ),
            [0xD16C_FE09, 0x94FD_CCEB, 0x5001_E420, 0x2412_6EA1]
        );
    }

    /// Mean, variance and a χ² test over 100 bins for a sequence of draws; panics on failure.
    fn check_uniform(draws: &[f64], what: &str) {
        let n = draws.len() as f64;
        let mean = draws.iter().sum::<f64>() / n;
        let var = draws.iter().map(|u| (u - mean).powi(2)).sum::<f64>() / (n - 1.0);
        // Standard errors of the sample mean (σ² = 1/12) and variance ((μ₄ − σ⁴)/n, μ₄ = 1/80).
        let se_mean = (1.0 / 12.0 / n).sqrt();
        let se_var = ((1.0 / 80.0 - 1.0 / 144.0) / n).sqrt();
        assert!((mean - 0.5).abs() < 5.0 * se_mean, "{what}: mean {mean}");
        assert!((var - 1.0 / 12.0).abs() < 5.0 * se_var, "{what}: variance {var}");
        let bins = 100;
        let mut count = vec![0.0; bins];
        for &u in draws {
            assert!(u > 0.0 && u < 1.0, "{what}: {u} outside (0, 1)");
            count[(u * bins as f64) as usize] += 1.0;
        }
        let expect = n / bins as f64;
        let chi2: f64 = count.iter().map(|c| (c - expect).powi(2) / expect).sum();
        // 99 degrees of freedom: mean 99, standard deviation √198 ≈ 14; five of them either side.
        assert!(
            chi2 > 99.0 - 5.0 * 198f64.sqrt() && chi2 < 99.0 + 5.0 * 198f64.sqrt(),
            "{what}: χ² {chi2}"
        );
    }

    #[test]
    fn uniform_along_counters_streams_and_seeds() {
        let n = 100_000u32;
        check_uniform(&(0..n).map(|c| uniform(7, 3, c)).collect::<Vec<_>>(), "counters");
        // The first draw of every bond (counter 0) across bond ids: the case micro-cracks hit most.
        check_uniform(&(0..n).map(|s| uniform(7, s, 0)).collect::<Vec<_>>(), "streams");
        check_uniform(
            &(0..n as u64).map(|s| uniform(s, 0, 0)).collect::<Vec<_>>(),
            "seeds",
        );
        check_uniform(
            &(0..n as u64).map(|s| uniform(s << 32, 0, 0)).collect::<Vec<_>>(),
            "high seed words",
        );
    }

    #[test]
    fn different_keys_give_different_streams() {
        let seq = |seed: u64, stream: u32| (0..64).map(|c| uniform(seed, stream, c)).collect::<Vec<_>>();
        let base = seq(1, 0);
        for other in [seq(2, 0), seq(1, 1), seq(1 << 32, 0), seq(1 | (1 << 32), 0)] {
            let same = base.iter().zip(&other).filter(|(x, y)| x == y).count();
            // Two independent streams of 2^23 values share a position with probability 2^-23.
            assert_eq!(same, 0);
        }
        assert_eq!(base, seq(1, 0), "a key always gives the same draws");
        // Neighbouring streams are uncorrelated.
        let (x, y) = (seq(9, 41), seq(9, 42));
        let cov = x.iter().zip(&y).map(|(a, b)| (a - 0.5) * (b - 0.5)).sum::<f64>() / 64.0;
        // Correlation coefficient cov/(1/12); its standard error at n = 64 is 1/8.
        assert!((cov * 12.0).abs() < 0.5, "correlation {}", cov * 12.0);
    }

    #[test]
    fn every_draw_is_an_f32_value() {
        for c in 0..10_000 {
            let u = uniform(0xDEAD_BEEF_0BAD_CAFE, 17, c);
            assert_eq!(u as f32 as f64, u);
        }
        // The extreme cells, h = 0 and h = 2^23 − 1, stay inside (0, 1) in f32 as well.
        let (lo, hi) = (1.0 / 16_777_216.0, (16_777_216.0 - 1.0) / 16_777_216.0);
        assert!(lo as f32 > 0.0 && (hi as f32) < 1.0);
        assert_eq!((hi as f32 as f64, lo as f32 as f64), (hi, lo));
    }
}
