//! counter_rng.rs against shaders/model/counter_rng.wgsl, bit for bit: the Philox words and the
//! uniform number of every key.

mod agree_support;
mod gpu_support;

use agree_support::{device, RANDOM_CASES};
use dembpm_solver::gpu::probe;
use dembpm_solver::model::counter_rng::{philox4x32, uniform};
use dembpm_solver::probe_record;
use dembpm_tests::rng::SplitMix64;

probe_record! {
    struct RngIn {
        /// The seed's low and high words.
        seed: [u32; 2],
        stream: u32,
        counter: u32,
    }
}

probe_record! {
    struct RngOut {
        words: [u32; 4],
        u: f32,
    }
}

#[test]
fn counter_rng_agrees_bit_for_bit() {
    let Some(gpu) = device("counter_rng_agrees_bit_for_bit") else {
        return;
    };
    let mut rng = SplitMix64::new(0x0c07_7e12);
    let mut keys: Vec<(u64, u32, u32)> = vec![
        (0, 0, 0),
        (u64::MAX, u32::MAX, u32::MAX),
        (1234, 0, 7),
        (1 << 32, 1, u32::MAX),
    ];
    keys.extend((0..RANDOM_CASES).map(|_| (rng.next_u64(), rng.next_u64() as u32, rng.next_u64() as u32)));
    let input: Vec<RngIn> = keys
        .iter()
        .map(|&(seed, stream, counter)| RngIn {
            seed: [seed as u32, (seed >> 32) as u32],
            stream,
            counter,
        })
        .collect();
    let body = r#"
fn probe(i: ProbeIn) -> ProbeOut {
    let seed = vec2<u32>(i.seed[0], i.seed[1]);
    let w = philox4x32(vec4<u32>(i.counter, i.stream, 0u, 0u), seed);
    return ProbeOut(array<u32, 4>(w.x, w.y, w.z, w.w), uniform(seed, i.stream, i.counter));
}
"#;
    let out: Vec<RngOut> = probe::run(&gpu, body, &input).expect("probe runs");
    for (k, (&(seed, stream, counter), got)) in keys.iter().zip(&out).enumerate() {
        let want = philox4x32([counter, stream, 0, 0], [seed as u32, (seed >> 32) as u32]);
        assert_eq!(got.words, want, "case {k}: Philox words");
        let u = uniform(seed, stream, counter);
        assert_eq!(got.u as f64, u, "case {k}: U");
    }
    println!("counter_rng: {} keys, identical", keys.len());
}
