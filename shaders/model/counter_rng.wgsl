// Twin of solver/src/model/counter_rng.rs: Philox4x32-10 with the 64-bit products formed from
// 16-bit halves, and U = (2h + 1)/2^24 from the top 23 bits, which f32 holds exactly, so both
// backends draw the same U bit for bit. The seed arrives as its two 32-bit halves.

fn mul_hi_lo(a: u32, b: u32) -> vec2<u32> {
    let a0 = a & 0xFFFFu;
    let a1 = a >> 16u;
    let b0 = b & 0xFFFFu;
    let b1 = b >> 16u;
    let p00 = a0 * b0;
    let p01 = a0 * b1;
    let p10 = a1 * b0;
    let p11 = a1 * b1;
    let mid = (p00 >> 16u) + (p01 & 0xFFFFu) + (p10 & 0xFFFFu);
    let hi = p11 + (p01 >> 16u) + (p10 >> 16u) + (mid >> 16u);
    return vec2<u32>(hi, a * b);
}

fn philox4x32(counter: vec4<u32>, key: vec2<u32>) -> vec4<u32> {
    var c = counter;
    var k = key;
    for (var round = 0u; round < PHILOX_ROUNDS; round++) {
        if round > 0u {
            k = k + vec2<u32>(PHILOX_W0, PHILOX_W1);
        }
        let p0 = mul_hi_lo(PHILOX_M0, c.x);
        let p1 = mul_hi_lo(PHILOX_M1, c.z);
        c = vec4<u32>(p1.x ^ c.y ^ k.x, p1.y, p0.x ^ c.w ^ k.y, p0.y);
    }
    return c;
}

// U in (0, 1) keyed by (seed, stream, counter); `seed` = (low word, high word).
fn uniform(seed: vec2<u32>, stream: u32, counter: u32) -> f32 {
    let h = philox4x32(vec4<u32>(counter, stream, 0u, 0u), seed).x >> 9u;
    return f32(2u * h + 1u) / 16777216.0;
}
