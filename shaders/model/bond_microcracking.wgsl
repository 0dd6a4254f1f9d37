// Twin of solver/src/model/bond_microcracking.rs (physics.md §3, model 3).

struct CrackLimits {
    yield_stress: f32,
    compression_ratio: f32,
    shear_yield_stress: f32,
    weakening: f32,
    breakage_strain: f32,
    plastic_fraction: f32,
}

struct CrackStream {
    seed: vec2<u32>,
    bond: u32,
    events: u32,
}

fn bond_microcracking(limits: CrackLimits, stream: CrackStream, t: Trial, c: BondConstants) -> LawResult {
    let f = strain_failure(t.strain, limits.breakage_strain, 0.0);
    if f.failed != 0u {
        return law_failed(f, t.plastic_strain, t.springs);
    }
    var plastic_strain = t.plastic_strain;
    var springs = t.springs;
    var cracks = 0u;
    var released = 0.0;
    if limits.plastic_fraction > 0.0 {
        let cap = limits.plastic_fraction * c.youngs * limits.breakage_strain;
        plastic_strain = return_mapping(t.strain, plastic_strain, c.youngs, cap, F32_MAX);
    }

    let sigma = c.youngs * (t.strain - plastic_strain);
    let limit = select(limits.compression_ratio * limits.yield_stress, limits.yield_stress, sigma >= 0.0);
    if abs(sigma) > limit {
        let sigma_new = sigma * limits.weakening * uniform(stream.seed, stream.bond, stream.events + cracks);
        plastic_strain = t.strain - sigma_new / c.youngs;
        released += 0.5 * c.section.area * c.length0 * (sigma * sigma - sigma_new * sigma_new) / c.youngs;
        cracks += 1u;
    }
    let tau = c.shear_modulus * length(springs.shear) / c.length0;
    if tau > limits.shear_yield_stress {
        let factor = limits.weakening * uniform(stream.seed, stream.bond, stream.events + cracks);
        released += 0.5 * c.k_t * dot(springs.shear, springs.shear) * (1.0 - factor * factor);
        springs.shear *= factor;
        cracks += 1u;
    }
    var out = law_intact(t.strain, plastic_strain, springs, c);
    out.cracks = cracks;
    out.released = released;
    return out;
}
