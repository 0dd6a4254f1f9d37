//! Tests of the agglomerate generators and the file format. Counts are checked against the
//! papers' Table 1 within the tolerances of the specification (±5 % primaries, ±10 % bonds).

use std::sync::OnceLock;

use glam::{DQuat, DVec3};

use super::*;

fn lf_default() -> &'static Agglomerate {
    static A: OnceLock<Agglomerate> = OnceLock::new();
    A.get_or_init(|| generate_lf(&LfParams::default()).expect("default LF generates"))
}

fn hf_default() -> &'static Agglomerate {
    static A: OnceLock<Agglomerate> = OnceLock::new();
    A.get_or_init(|| generate_hf(&HfParams::default()).expect("default HF generates"))
}

fn hf_large() -> &'static Agglomerate {
    static A: OnceLock<Agglomerate> = OnceLock::new();
    A.get_or_init(|| {
        generate_hf(&HfParams {
            diameter: 3.48e-3,
            ..HfParams::default()
        })
        .expect("HF 3.48 mm generates")
    })
}

fn within(value: usize, target: f64, rel: f64) -> bool {
    (value as f64 - target).abs() <= rel * target
}

fn bitwise_equal(a: &Agglomerate, b: &Agglomerate) -> bool {
    let bits = |v: &DVec3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    a.model == b.model
        && a.diameter.to_bits() == b.diameter.to_bits()
        && a.seed == b.seed
        && a.positions.iter().map(bits).eq(b.positions.iter().map(bits))
        && a.radii
            .iter()
            .map(|r| r.to_bits())
            .eq(b.radii.iter().map(|r| r.to_bits()))
        && a.kinds == b.kinds
        && a.bonds == b.bonds
        && a.max_overlap_ratio.to_bits() == b.max_overlap_ratio.to_bits()
}

/// Brute-force largest overlap / smaller radius, independent of the cell grids.
fn brute_max_overlap(a: &Agglomerate) -> f64 {
    let mut worst: f64 = 0.0;
    for i in 0..a.particle_count() {
        for j in i + 1..a.particle_count() {
            let ov = a.radii[i] + a.radii[j] - a.positions[i].distance(a.positions[j]);
            worst = worst.max(ov / a.radii[i].min(a.radii[j]));
        }
    }
    worst
}

/// Brute-force bond set for the given windows.
fn brute_bonds(a: &Agglomerate, window: impl Fn(BondClass) -> GapWindow) -> Vec<(u32, u32, BondClass)> {
    let mut out = Vec::new();
    for i in 0..a.particle_count() {
        for j in i + 1..a.particle_count() {
            let class = bond_class(a.kinds[i], a.kinds[j]);
            let gap = a.positions[i].distance(a.positions[j]) - a.radii[i] - a.radii[j];
            if window(class).contains(gap) {
                out.push((i as u32, j as u32, class));
            }
        }
    }
    out
}

fn temp_path(name: &str) -> std::path::PathBuf {
    std::env::temp_dir().join(format!(
        "dembpm-agglomerate-test-{}-{name}.json",
        std::process::id()
    ))
}

#[test]
fn lf_counts_match_paper_table() {
    let a = lf_default();
    assert!(
        within(a.particle_count(), 484.0, 0.05),
        "LF particles {}",
        a.particle_count()
    );
    assert!(
        within(a.bond_count(), 3180.0, 0.10),
        "LF bonds {}",
        a.bond_count()
    );
    assert_eq!(a.count_of_kind(PrimaryKind::Coating), 0);
    assert_eq!(a.count_of_class(BondClass::Coating), 0);
    assert_eq!(a.model, AgglomerateModel::Lf);
}

#[test]
fn hf_counts_match_paper_table() {
    let a = hf_default();
    assert!(
        within(a.particle_count(), 2141.0, 0.05),
        "HF particles {}",
        a.particle_count()
    );
    assert!(
        within(a.bond_count(), 8685.0, 0.10),
        "HF bonds {}",
        a.bond_count()
    );
    assert!(a.count_of_kind(PrimaryKind::Core) > 0 && a.count_of_kind(PrimaryKind::Coating) > 0);
    assert!(a.count_of_class(BondClass::Core) > 0 && a.count_of_class(BondClass::Coating) > 0);
    assert_eq!(a.model, AgglomerateModel::Hf);
}

#[test]
fn counts_hold_for_other_seeds() {
    for seed in [2, 3] {
        let lf = generate_lf(&LfParams {
            seed,
            ..LfParams::default()
        })
        .unwrap();
        assert!(
            within(lf.particle_count(), 484.0, 0.05),
            "LF seed {seed}: {}",
            lf.particle_count()
        );
        assert!(
            within(lf.bond_count(), 3180.0, 0.10),
            "LF seed {seed}: {}",
            lf.bond_count()
        );
    }
    let hf = generate_hf(&HfParams {
        seed: 2,
        ..HfParams::default()
    })
    .unwrap();
    assert!(
        within(hf.particle_count(), 2141.0, 0.05),
        "HF seed 2: {}",
        hf.particle_count()
    );
    assert!(
        within(hf.bond_count(), 8685.0, 0.10),
        "HF seed 2: {}",
        hf.bond_count()
    );
}

#[test]
fn generation_is_deterministic() {
    let p = LfParams::default();
    assert!(bitwise_equal(&generate_lf(&p).unwrap(), lf_default()));
    let other = generate_lf(&LfParams {
        seed: p.seed + 1,
        ..p
    })
    .unwrap();
    assert_ne!(other.positions, lf_default().positions);

    // A smaller HF agglomerate keeps this test quick; the code path is the same.
    let h = HfParams {
        diameter: 1.5e-3,
        ..HfParams::default()
    };
    let a = generate_hf(&h).unwrap();
    let b = generate_hf(&h).unwrap();
    assert!(bitwise_equal(&a, &b));
    let c = generate_hf(&HfParams { seed: 99, ..h }).unwrap();
    assert_ne!(a.positions, c.positions);
}

#[test]
fn initial_overlap_is_within_tolerance_and_reported_exactly() {
    for (a, tol) in [
        (lf_default(), LfParams::default().overlap_tolerance),
        (hf_default(), HfParams::default().overlap_tolerance),
        (hf_large(), HfParams::default().overlap_tolerance),
    ] {
        assert!(
            a.max_overlap_ratio <= tol,
            "reported overlap {} > {tol}",
            a.max_overlap_ratio
        );
        assert_eq!(a.max_overlap_ratio, a.measure_max_overlap_ratio());
    }
    assert_eq!(lf_default().max_overlap_ratio, brute_max_overlap(lf_default()));
    assert_eq!(hf_default().max_overlap_ratio, brute_max_overlap(hf_default()));
}

#[test]
fn primaries_stay_inside_their_sphere() {
    let eps = 1e-12;
    let p = LfParams::default();
    let lf = lf_default();
    let allowed = p.diameter / 2.0 + p.fill_protrusion * p.primary_diameter / 2.0;
    for (x, r) in lf.positions.iter().zip(&lf.radii) {
        assert!(x.length() + r <= allowed * (1.0 + eps));
    }
    assert!(lf.bounding_radius() <= allowed * (1.0 + eps));
    // Contained LF: everything inside D.
    let contained = generate_lf(&LfParams {
        fill_protrusion: 0.0,
        ..p
    })
    .unwrap();
    assert!(contained.bounding_radius() <= p.diameter / 2.0 * (1.0 + eps));
    // HF: the wax shell is confined by D itself.
    for a in [hf_default(), hf_large()] {
        assert!(
            a.bounding_radius() <= a.diameter / 2.0 * (1.0 + eps),
            "HF bounding radius {}",
            a.bounding_radius()
        );
    }
}

#[test]
fn bonds_are_exactly_the_pairs_in_the_window() {
    let p = LfParams::default();
    let lf = lf_default();
    for &(i, j, class) in &lf.bonds {
        assert!(i < j && class == BondClass::Core);
        let gap = lf.positions[i as usize].distance(lf.positions[j as usize])
            - lf.radii[i as usize]
            - lf.radii[j as usize];
        assert!(p.bond_gap_window.contains(gap));
    }
    assert_eq!(lf.bonds, brute_bonds(lf, |_| p.bond_gap_window));

    let h = HfParams::default();
    let window = |c: BondClass| match c {
        BondClass::Core => h.core_bond_gap_window,
        BondClass::Coating => h.coating_bond_gap_window,
    };
    assert_eq!(hf_default().bonds, brute_bonds(hf_default(), window));
    assert!(hf_default().validate().is_ok() && lf.validate().is_ok());
}

#[test]
fn hf_shell_holds_only_wax_and_classes_follow_kinds() {
    let p = HfParams::default();
    let a = hf_default();
    let core_r = p.diameter / 2.0 - p.coating_thickness;
    let (rp, rw) = (p.primary_diameter / 2.0, p.coating_primary_diameter / 2.0);
    for ((x, &r), &k) in a.positions.iter().zip(&a.radii).zip(&a.kinds) {
        match k {
            PrimaryKind::Core => {
                assert_eq!(r, rp);
                assert!(
                    x.length() + r <= core_r * (1.0 + 1e-12),
                    "Poraver reaches into the shell"
                );
            }
            PrimaryKind::Coating => {
                assert_eq!(r, rw);
                assert!(
                    x.length() >= (core_r - rw) * (1.0 - 1e-12),
                    "wax deep inside the core"
                );
            }
        }
        if x.length() - r >= core_r {
            assert_eq!(k, PrimaryKind::Coating);
        }
    }
    for &(i, j, class) in &a.bonds {
        assert_eq!(class, bond_class(a.kinds[i as usize], a.kinds[j as usize]));
    }
    // Both kinds of coating bond exist: wax–wax and wax–Poraver.
    let mixed = a
        .bonds
        .iter()
        .filter(|b| a.kinds[b.0 as usize] != a.kinds[b.1 as usize])
        .count();
    assert!(mixed > 0 && mixed < a.count_of_class(BondClass::Coating));
    // Poraver primaries come first.
    let first_wax = a.kinds.iter().position(|&k| k == PrimaryKind::Coating).unwrap();
    assert!(a.kinds[first_wax..].iter().all(|&k| k == PrimaryKind::Coating));
}

#[test]
fn hf_at_3_48_mm_generates_and_scales() {
    let a = hf_large();
    let b = hf_default();
    assert!(a.particle_count() > 2 * b.particle_count());
    assert!(a.bond_count() > 2 * b.bond_count());
    assert!(a.count_of_kind(PrimaryKind::Core) > 3 * b.count_of_kind(PrimaryKind::Core));
    assert!(a.validate().is_ok());
}

#[test]
fn rotation_preserves_the_structure() {
    let a = lf_default();
    let q = DQuat::from_xyzw(0.3, -1.2, 0.7, 2.0); // deliberately not normalised
    let b = a.rotated(q);
    assert_eq!(a.bonds, b.bonds);
    assert_eq!(a.radii, b.radii);
    assert_eq!(a.kinds, b.kinds);
    let (i, j) = (a.bonds[10].0 as usize, a.bonds[10].1 as usize);
    let d0 = a.positions[i].distance(a.positions[j]);
    let d1 = b.positions[i].distance(b.positions[j]);
    assert!((d0 - d1).abs() <= 1e-15 * a.diameter);
    assert!((a.bounding_radius() - b.bounding_radius()).abs() <= 1e-15 * a.diameter);
    let expected = q.normalize() * a.positions[0];
    assert!(b.positions[0].distance(expected) <= 1e-18);
}

#[test]
fn save_and_load_round_trip_exactly() {
    for (name, a) in [("lf", lf_default()), ("hf", hf_default())] {
        let path = temp_path(name);
        a.save(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        assert!(text.contains("\"format\": \"dembpm-agglomerate\"") && text.contains("\"version\": 1"));
        let b = Agglomerate::load(&path).unwrap();
        std::fs::remove_file(&path).ok();
        assert!(bitwise_equal(a, &b), "{name} round trip is not exact");
    }
}

#[test]
fn file_reals_survive_values_that_json_numbers_do_not() {
    // Values whose 17-digit decimal form is parsed to a neighbouring f64 by a JSON number parser
    // that is not correctly rounded, plus extremes.
    let tricky = [
        -3.7156123822218196e-4,
        -3.6805511198235676e-4,
        -1.1125195739789347e-3,
        5e-324,
        f64::MAX,
        0.1,
        -0.0,
    ];
    let mut a = lf_default().clone();
    a.positions.truncate(3);
    a.radii.truncate(3);
    a.kinds.truncate(3);
    a.bonds.clear();
    a.positions[0] = DVec3::new(tricky[0], tricky[1], tricky[2]);
    a.positions[1] = DVec3::new(tricky[3], tricky[4], tricky[5]);
    a.positions[2] = DVec3::new(tricky[6], 1.0, -1.0);
    let b = Agglomerate::from_json_str(&a.to_json_string().unwrap()).unwrap();
    assert!(bitwise_equal(&a, &b));
}

#[test]
fn loading_rejects_foreign_and_future_files() {
    let text = lf_default().to_json_string().unwrap();
    let future = text.replacen("\"version\": 1", "\"version\": 2", 1);
    match Agglomerate::from_json_str(&future) {
        Err(AgglomerateError::UnsupportedVersion { found: 2, .. }) => {}
        other => panic!("expected UnsupportedVersion, got {other:?}"),
    }
    let foreign = text.replacen("dembpm-agglomerate", "something-else", 1);
    match Agglomerate::from_json_str(&foreign) {
        Err(e @ AgglomerateError::WrongFormat { .. }) => assert!(e.to_string().contains("something-else")),
        other => panic!("expected WrongFormat, got {other:?}"),
    }
    assert!(matches!(
        Agglomerate::from_json_str("{\"positions\": []}"),
        Err(AgglomerateError::Json { .. })
    ));
    // Header counts and bond indices are checked.
    let wrong_count = text.replacen("\"particle_count\": ", "\"particle_count\": 1", 1);
    assert!(matches!(
        Agglomerate::from_json_str(&wrong_count),
        Err(AgglomerateError::InvalidData(_))
    ));
    let mut bad = lf_default().clone();
    bad.bonds.push((0, bad.particle_count() as u32, BondClass::Core));
    let bad_text = bad.to_json_string().unwrap();
    assert!(matches!(
        Agglomerate::from_json_str(&bad_text),
        Err(AgglomerateError::InvalidData(_))
    ));
    // A missing file names the path.
    let missing = temp_path("does-not-exist");
    let err = Agglomerate::load(&missing).unwrap_err();
    assert!(matches!(err, AgglomerateError::Io { .. }) && err.to_string().contains("does-not-exist"));
}

#[test]
fn invalid_parameters_are_rejected_with_their_name() {
    let lf = LfParams::default();
    let check = |r: Result<Agglomerate, AgglomerateError>, name: &str| {
        let e = r.expect_err("must be rejected");
        assert!(matches!(e, AgglomerateError::InvalidParameter { .. }), "{e:?}");
        assert!(
            e.to_string().contains(name),
            "message `{e}` does not name `{name}`"
        );
    };
    check(generate_lf(&LfParams { diameter: -1.0, ..lf }), "diameter");
    check(
        generate_lf(&LfParams {
            diameter: f64::NAN,
            ..lf
        }),
        "diameter",
    );
    check(
        generate_lf(&LfParams {
            primary_diameter: 0.0,
            ..lf
        }),
        "primary_diameter",
    );
    check(
        generate_lf(&LfParams {
            primary_diameter: 3e-3,
            ..lf
        }),
        "primary_diameter",
    );
    check(
        generate_lf(&LfParams {
            primary_diameter: 1e-6,
            ..lf
        }),
        "primary_diameter",
    );
    check(
        generate_lf(&LfParams {
            fill_protrusion: 1.5,
            ..lf
        }),
        "fill_protrusion",
    );
    check(
        generate_lf(&LfParams {
            bond_gap_window: GapWindow::new(1e-4, 1e-5),
            ..lf
        }),
        "bond_gap_window.max",
    );
    check(
        generate_lf(&LfParams {
            bond_gap_window: GapWindow::new(0.0, 1e-4),
            ..lf
        }),
        "bond_gap_window.min",
    );
    check(
        generate_lf(&LfParams {
            bond_gap_window: GapWindow::new(f64::NAN, 1e-4),
            ..lf
        }),
        "bond_gap_window.min",
    );
    check(
        generate_lf(&LfParams {
            overlap_tolerance: 0.0,
            ..lf
        }),
        "overlap_tolerance",
    );

    let hf = HfParams::default();
    check(
        generate_hf(&HfParams {
            coating_thickness: 1.1e-3,
            ..hf
        }),
        "primary_diameter",
    );
    check(
        generate_hf(&HfParams {
            coating_thickness: 0.0,
            ..hf
        }),
        "coating_thickness",
    );
    check(
        generate_hf(&HfParams {
            coating_primary_diameter: f64::INFINITY,
            ..hf
        }),
        "coating_primary_diameter",
    );
    check(
        generate_hf(&HfParams {
            coating_bond_gap_window: GapWindow::new(-1e-6, -1e-6),
            ..hf
        }),
        "coating_bond_gap_window.max",
    );
    assert!(LfParams::default().validate().is_ok() && HfParams::default().validate().is_ok());
}

/// FNV-1a over the bits of everything a generator returns.
fn fingerprint(a: &Agglomerate) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    let mut eat = |x: u64| {
        for b in x.to_le_bytes() {
            h = (h ^ b as u64).wrapping_mul(0x0100_0000_01b3);
        }
    };
    for p in &a.positions {
        [p.x, p.y, p.z].iter().for_each(|v| eat(v.to_bits()));
    }
    a.radii.iter().for_each(|r| eat(r.to_bits()));
    for &(i, j, c) in &a.bonds {
        eat(((i as u64) << 32) | j as u64);
        eat(c as u64);
    }
    eat(a.max_overlap_ratio.to_bits());
    h
}

#[test]
fn equal_primaries_are_bit_identical_to_the_generator_before_the_size_spread() {
    // Fingerprints of the generator as it was before it could spread sizes: size_cv = 0 (the
    // default) must draw no extra random number and run the same arithmetic.
    let small = |seed| LfParams {
        diameter: 1.0e-3,
        seed,
        ..LfParams::default()
    };
    for (seed, want) in [
        (1, 0xe339_c14c_9f9d_0bb1),
        (2, 0xcd38_5847_f0d5_561f),
        (3, 0x7766_7430_f71b_fcb4),
    ] {
        assert_eq!(
            fingerprint(&generate_lf(&small(seed)).unwrap()),
            want,
            "LF 1 mm seed {seed}"
        );
    }
    assert_eq!(fingerprint(lf_default()), 0xa3a5_8173_6483_4d40, "LF default");
    let hf = generate_hf(&HfParams {
        diameter: 1.5e-3,
        ..HfParams::default()
    })
    .unwrap();
    assert_eq!(fingerprint(&hf), 0xb01d_cd93_c774_10a7, "HF 1.5 mm");
}

/// Sorted primary diameters of a list of agglomerates, pooled.
fn pooled_diameters(aggs: &[Agglomerate]) -> Vec<f64> {
    let mut d: Vec<f64> = aggs
        .iter()
        .flat_map(|a| a.radii.iter().map(|r| 2.0 * r))
        .collect();
    d.sort_by(f64::total_cmp);
    d
}

fn mean_and_cv(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n;
    let var = x.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / (n - 1.0);
    (mean, var.sqrt() / mean)
}

/// Small spread LF agglomerates: D = 1 mm, d = 0.25 mm (about 35 primaries each), cv = 0.2.
fn spread_lf(seeds: std::ops::RangeInclusive<u64>) -> Vec<Agglomerate> {
    seeds
        .map(|seed| {
            generate_lf(&LfParams {
                diameter: 1.0e-3,
                size_cv: 0.2,
                seed,
                ..LfParams::default()
            })
            .unwrap()
        })
        .collect()
}

#[test]
fn spread_diameters_are_log_normal_around_the_nominal_median() {
    let (d_nom, cv) = (PORAVER_PRIMARY_DIAMETER, 0.2);
    let aggs = spread_lf(1..=8);
    let d = pooled_diameters(&aggs);
    let n = d.len();
    assert!(n > 200, "{n} primaries pooled");
    // Sampling errors for n ≈ 280 (σ = 0.198): geometric mean σ/√n ≈ 1.2 %, median 1.25 σ/√n ≈
    // 1.5 %, cv ≈ cv/√(2n) ≈ 4.5 % relative; the tolerances are about three of them. The
    // truncation at |z| ≤ 3 lowers the cv by about 1.5 %. Pruning by the plain sum of overlaps
    // (favouring large primaries) put the geometric mean 4.3 % low.
    let median = d[n / 2];
    assert!(
        (median / d_nom - 1.0).abs() < 0.05,
        "median {median:e} m, nominal {d_nom:e} m"
    );
    let geometric = (d.iter().map(|x| x.ln()).sum::<f64>() / n as f64).exp();
    assert!(
        (geometric / d_nom - 1.0).abs() < 0.035,
        "geometric mean {geometric:e} m"
    );
    let (_, sample_cv) = mean_and_cv(&d);
    assert!((sample_cv / cv - 1.0).abs() < 0.15, "sample cv {sample_cv}");
    let sigma = (cv * cv).ln_1p().sqrt();
    let bound = (3.0 * sigma).exp() * (1.0 + 1e-12);
    assert!(d[0] >= d_nom / bound && d[n - 1] <= d_nom * bound);
}

#[test]
fn spread_agglomerates_are_relaxed_bonded_and_deterministic() {
    let p = LfParams::default();
    for a in &spread_lf(1..=4) {
        // The packer's own bound (overlap ≤ tolerance × smaller radius capped at d/2) implies
        // this one.
        let worst = brute_max_overlap(a);
        assert!(worst <= p.overlap_tolerance, "seed {}: overlap {worst}", a.seed);
        assert_eq!(a.max_overlap_ratio, worst);
        assert_eq!(a.bonds, brute_bonds(a, |_| p.bond_gap_window));
        let mut bonded = vec![false; a.particle_count()];
        for &(i, j, _) in &a.bonds {
            bonded[i as usize] = true;
            bonded[j as usize] = true;
        }
        assert!(bonded.iter().all(|&b| b), "seed {}: unbonded primary", a.seed);
        // Each primary protrudes from D by at most fill_protrusion of its own radius.
        for (x, r) in a.positions.iter().zip(&a.radii) {
            assert!(x.length() + r <= a.diameter / 2.0 + p.fill_protrusion * r + 1e-12);
        }
    }
    assert!(bitwise_equal(&spread_lf(3..=3)[0], &spread_lf(3..=3)[0]));
}

#[test]
fn hf_spreads_the_core_only() {
    let p = HfParams {
        diameter: 1.5e-3,
        size_cv: 0.2,
        ..HfParams::default()
    };
    let a = generate_hf(&p).unwrap();
    let core: Vec<f64> = (0..a.particle_count())
        .filter(|&i| a.kinds[i] == PrimaryKind::Core)
        .map(|i| 2.0 * a.radii[i])
        .collect();
    let (_, core_cv) = mean_and_cv(&core);
    // About 80 core primaries: cv/√(2n) ≈ 8 % sampling error.
    assert!((core_cv / 0.2 - 1.0).abs() < 0.3, "core cv {core_cv}");
    let wax = a
        .kinds
        .iter()
        .zip(&a.radii)
        .filter(|(k, _)| **k == PrimaryKind::Coating);
    assert!(wax.clone().count() > 0);
    assert!(wax
        .into_iter()
        .all(|(_, &r)| r == p.coating_primary_diameter / 2.0));
    let core_r = a.diameter / 2.0 - p.coating_thickness;
    for i in 0..a.particle_count() {
        if a.kinds[i] == PrimaryKind::Core {
            assert!(a.positions[i].length() + a.radii[i] <= core_r + 1e-12);
        }
    }
    assert!(brute_max_overlap(&a) <= p.overlap_tolerance);
    assert_eq!(
        a.bonds,
        brute_bonds(&a, |c| match c {
            BondClass::Core => p.core_bond_gap_window,
            BondClass::Coating => p.coating_bond_gap_window,
        })
    );
}

#[test]
fn spread_agglomerates_round_trip_through_the_file() {
    let a = &spread_lf(2..=2)[0];
    let path = temp_path("spread");
    a.save(&path).unwrap();
    let b = Agglomerate::load(&path).unwrap();
    std::fs::remove_file(&path).ok();
    assert!(bitwise_equal(a, &b));
}

#[test]
fn size_cv_is_checked_and_optional_in_stored_parameters() {
    let lf = LfParams::default();
    for cv in [-0.1, 0.5, f64::NAN] {
        let e = generate_lf(&LfParams { size_cv: cv, ..lf }).unwrap_err();
        assert!(e.to_string().contains("`size_cv`"), "{e}");
    }
    // d·exp(3σ) = 0.6 mm × 2.42 does not fit in D = 1 mm.
    let e = generate_lf(&LfParams {
        diameter: 1.0e-3,
        primary_diameter: 0.6e-3,
        size_cv: 0.3,
        ..lf
    })
    .unwrap_err();
    assert!(e.to_string().contains("agglomerate diameter"), "{e}");
    let e = generate_hf(&HfParams {
        size_cv: 0.5,
        ..HfParams::default()
    })
    .unwrap_err();
    assert!(e.to_string().contains("`size_cv`"), "{e}");
    // Parameters stored before the spread existed read as equal primaries.
    let mut v = serde_json::to_value(lf).unwrap();
    v.as_object_mut().unwrap().remove("size_cv");
    assert_eq!(serde_json::from_value::<LfParams>(v).unwrap(), lf);
}
