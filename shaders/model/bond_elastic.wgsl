// Twin of solver/src/model/bond_elastic.rs (physics.md §3, model 1).

struct ElasticLimits {
    tensile_strength: f32,
    shear_strength: f32,
}

struct BondStresses {
    tension: f32,
    bending: f32,
    shear: f32,
    torsion: f32,
}

fn bond_stresses(loads: BondLoads, s: BondSection) -> BondStresses {
    let r = 0.5 * s.diameter;
    return BondStresses(max(loads.f_n, 0.0) / s.area, length(loads.m_bend) * r / s.inertia, length(loads.f_t) / s.area, length(loads.m_tor) * r / s.polar);
}

fn stresses_normal(s: BondStresses) -> f32 {
    return s.tension + s.bending;
}

fn stresses_tangential(s: BondStresses) -> f32 {
    return s.shear + s.torsion;
}

fn bond_elastic(tensile_strength: f32, shear_strength: f32, t: Trial, c: BondConstants) -> LawResult {
    let ok = law_intact(t.strain, 0.0, t.springs, c);
    let s = bond_stresses(ok.loads, c.section);
    let ratio_sigma = stresses_normal(s) / tensile_strength;
    let ratio_tau = stresses_tangential(s) / shear_strength;
    if ratio_sigma < 1.0 && ratio_tau < 1.0 {
        return ok;
    }
    var f: Failure;
    f.failed = 1u;
    if ratio_sigma >= ratio_tau {
        f.mode = select(FAILURE_BENDING, FAILURE_TENSION, s.tension >= s.bending);
        f.ratio = ratio_sigma;
    } else {
        f.mode = select(FAILURE_TORSION, FAILURE_SHEAR, s.shear >= s.torsion);
        f.ratio = ratio_tau;
    }
    return law_failed(f, 0.0, t.springs);
}
