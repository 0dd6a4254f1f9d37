// Twin of solver/src/model/bond_laws.rs: the bond-law registry on the device. A model carries the
// code of its law and, side by side, the parameter struct of every law (WGSL has no unions; only
// the coded one is filled). Each struct has the fields of its Rust twin, in the same order.

struct BondModel {
    youngs: f32,
    poisson: f32,
    damping: f32,
    law: u32,
    elastic: ElasticLimits,
    elastoplastic: PlasticLimits,
    microcracking: CrackLimits,
}

fn bond_shear_modulus(m: BondModel) -> f32 {
    return m.youngs / (2.0 * (1.0 + m.poisson));
}

// The law's result for one trial state. A code without a case is a host bug (the host only sends
// registered codes, and a test checks that every code has its case): it yields NaN loads, which
// the health check reports instead of a silently wrong law.
fn bond_law(model: BondModel, stream: CrackStream, t: Trial, c: BondConstants) -> LawResult {
    switch model.law {
        case BOND_ELASTIC: {
            return bond_elastic(model.elastic.tensile_strength, model.elastic.shear_strength, t, c);
        }
        case BOND_ELASTOPLASTIC: {
            return bond_elastoplastic(model.elastoplastic, t, c);
        }
        case BOND_MICROCRACKING: {
            return bond_microcracking(model.microcracking, stream, t, c);
        }
        default: {
            var bad = law_intact(t.strain, t.plastic_strain, t.springs, c);
            bad.loads.f_n = bitcast<f32>(0x7fc00000u);
            return bad;
        }
    }
}
