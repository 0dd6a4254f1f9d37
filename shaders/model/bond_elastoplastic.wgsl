// Twin of solver/src/model/bond_elastoplastic.rs (physics.md §3, model 2). Rust's
// Option<compression_breakage_strain> is a value ≤ 0 for None; `shear_cap` is a u32.

struct PlasticLimits {
    yield_stress: f32,
    compression_ratio: f32,
    breakage_strain: f32,
    compression_breakage_strain: f32,
    shear_cap: u32,
}

fn strain_failure(strain: f32, breakage_strain: f32, compression_breakage_strain: f32) -> Failure {
    if strain >= breakage_strain {
        return Failure(1u, FAILURE_TENSION, strain / breakage_strain);
    }
    if compression_breakage_strain > 0.0 && strain <= -compression_breakage_strain {
        return Failure(1u, FAILURE_COMPRESSION, -strain / compression_breakage_strain);
    }
    return no_failure();
}

fn return_mapping(strain: f32, plastic_strain: f32, youngs: f32, yield_tension: f32, yield_compression: f32) -> f32 {
    let sigma = youngs * (strain - plastic_strain);
    if sigma > yield_tension {
        return strain - yield_tension / youngs;
    } else if sigma < -yield_compression {
        return strain + yield_compression / youngs;
    }
    return plastic_strain;
}

fn bond_elastoplastic(limits: PlasticLimits, t: Trial, c: BondConstants) -> LawResult {
    let f = strain_failure(t.strain, limits.breakage_strain, limits.compression_breakage_strain);
    if f.failed != 0u {
        return law_failed(f, t.plastic_strain, t.springs);
    }
    let y = limits.yield_stress;
    let plastic_strain = return_mapping(t.strain, t.plastic_strain, c.youngs, y, limits.compression_ratio * y);
    var springs = t.springs;
    if limits.shear_cap != 0u {
        let cap = y * c.section.area;
        let f_t = c.k_t * length(springs.shear);
        if f_t > cap {
            springs.shear *= cap / f_t;
        }
    }
    return law_intact(t.strain, plastic_strain, springs, c);
}
