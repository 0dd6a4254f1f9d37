//! The two agglomerate models of the source papers and their generators.
//!
//! Defaults are chosen so that a 2.28 mm agglomerate reproduces the particle and bond counts of the
//! papers' Table 1 (LF: 484 primaries / 3180 bonds, HF: 2141 / 8685) with the packing algorithm of
//! [`super::packing`]; see `docs/agglomerates.md` for the counts actually reached.

use glam::DVec3;
use serde::{Deserialize, Serialize};

use super::bonding::{find_bonds, max_overlap_ratio, GapWindow};
use super::packing::{pack, Band, PackSpec, Z_MAX};
use super::rng::Rng;
use super::{Agglomerate, AgglomerateError, AgglomerateModel, PrimaryKind};

/// Poraver primary diameter of both papers [m].
pub const PORAVER_PRIMARY_DIAMETER: f64 = 0.25e-3;
/// Wax primary diameter of the HF model [m].
pub const WAX_PRIMARY_DIAMETER: f64 = 0.1e-3;
/// Agglomerate diameter of the papers' single-particle test [m].
pub const PAPER_DIAMETER: f64 = 2.28e-3;
/// Default relaxation tolerance: largest overlap / smaller radius of the pair.
pub const DEFAULT_OVERLAP_TOLERANCE: f64 = 0.01;

/// Parameters of the low-fidelity model: Poraver primaries only.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct LfParams {
    /// Outer diameter D of the agglomerate [m].
    pub diameter: f64,
    /// Diameter of the Poraver primaries [m].
    pub primary_diameter: f64,
    /// How far a primary may stick out of the sphere of diameter D, as a fraction of its radius:
    /// centres are confined to `|x| ≤ D/2 − (1 − fill_protrusion)·r`. 0 keeps every primary inside
    /// D; 1 confines only the centres.
    ///
    /// Default 0.35. A fully contained packing cannot hold the paper's 484 primaries: that count
    /// is a solid fraction of 0.64 of the D-sphere, the bulk random-close-packing limit, while the
    /// wall lowers what a sphere of only ~9 primary diameters can hold (about 430 here). Letting the
    /// outer layer protrude by 0.35 r (bounding radius D/2 + 0.044 mm, +3.8 %) gives ~482.
    pub fill_protrusion: f64,
    /// Gap window of the Poraver–Poraver bonds [m].
    pub bond_gap_window: GapWindow,
    /// Largest accepted initial overlap / smaller radius.
    pub overlap_tolerance: f64,
    /// Coefficient of variation cv of the primary diameters, in [0, 0.5) (the `size_spread`
    /// effect); 0, the default, packs equal primaries.
    ///
    /// Each primary draws its diameter `d·exp(σ z)` with σ = √ln(1 + cv²): a log-normal law with
    /// median d and coefficient of variation cv. z is standard normal from the generator's seeded
    /// stream, truncated to |z| ≤ 3, so the largest primary is at most d·exp(3σ) (1.81 d at
    /// cv = 0.2), which must stay below D. The count is left to the packer as for equal primaries:
    /// it over-fills with drawn primaries, relaxes and prunes the most compressed ones until the
    /// overlap tolerance holds. The bond gap window is an absolute gap `distance − r_i − r_j` and
    /// stays as it is, so pairs of primaries smaller than d reach relatively further; the packer
    /// bounds every overlap by the tolerance times the smaller radius of the pair capped at d/2,
    /// which keeps the window's lower-end check valid. cv = 0 draws nothing and gives the
    /// equal-primary agglomerate bit for bit.
    #[serde(default)]
    pub size_cv: f64,
    pub seed: u64,
}

/// Default LF (and HF core) Poraver–Poraver window, [−2.5 µm, 0.145 mm].
///
/// The lower end is twice the largest overlap the packer leaves (1 % of 0.125 mm). The upper end,
/// 0.58 primary diameters, makes the centre-distance cut-off 1.58 d, close to the first minimum of
/// the pair-distribution function of random packings: the whole first neighbour shell is bonded,
/// which gives the paper's ~13 bonds per primary (3180 bonds on 484 primaries). Only about six of
/// those neighbours actually touch.
pub const LF_BOND_GAP_WINDOW: GapWindow = GapWindow::new(-2.5e-6, 0.145e-3);

impl Default for LfParams {
    fn default() -> Self {
        LfParams {
            diameter: PAPER_DIAMETER,
            primary_diameter: PORAVER_PRIMARY_DIAMETER,
            fill_protrusion: 0.35,
            bond_gap_window: LF_BOND_GAP_WINDOW,
            overlap_tolerance: DEFAULT_OVERLAP_TOLERANCE,
            size_cv: 0.0,
            seed: 1,
        }
    }
}

/// Parameters of the high-fidelity model: a Poraver core inside a shell of wax primaries.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct HfParams {
    /// Outer diameter D of the agglomerate [m].
    pub diameter: f64,
    /// Diameter of the Poraver primaries of the core [m].
    pub primary_diameter: f64,
    /// Diameter of the wax primaries of the coating [m].
    pub coating_primary_diameter: f64,
    /// Thickness t of the coating shell [m]. All Poraver primaries lie inside the core sphere of
    /// diameter D − 2t; the shell between it and D holds only wax. Wax centres may lie up to one
    /// wax radius below the core surface so that the wax fills the dimples between the outer
    /// Poraver primaries, as a real coating wets a rough surface.
    ///
    /// Default 0.091 mm, about one wax diameter, i.e. a single wax layer (the real coating is far
    /// thinner, but the mesoscale model represents it by one layer of 0.1 mm primaries). The value
    /// was set so that D = 2.28 mm gives the paper's 2141 primaries; the count is sensitive to it
    /// (about 25 primaries per µm).
    pub coating_thickness: f64,
    /// Gap window of Poraver–Poraver bonds [m].
    pub core_bond_gap_window: GapWindow,
    /// Gap window of wax–wax and wax–Poraver bonds [m].
    pub coating_bond_gap_window: GapWindow,
    /// Largest accepted initial overlap / smaller radius of the pair.
    pub overlap_tolerance: f64,
    /// Coefficient of variation of the Poraver primary diameters, in [0, 0.5), drawn as for
    /// [`LfParams::size_cv`]; the largest must stay below the core diameter D − 2t. The wax
    /// primaries keep their one diameter: they stand for a coating layer whose thickness is a
    /// parameter of its own.
    #[serde(default)]
    pub size_cv: f64,
    pub seed: u64,
}

/// Default HF wax–wax / wax–Poraver window, [−1 µm, 0.025 mm].
///
/// The lower end is twice the largest overlap left on the wax radius; the upper end, a quarter of
/// a wax diameter, bonds the touching and nearly touching neighbours of a wax primary and was set
/// so that the HF total (core + coating bonds) matches the paper's 8685.
pub const HF_COATING_BOND_GAP_WINDOW: GapWindow = GapWindow::new(-1.0e-6, 0.025e-3);

impl Default for HfParams {
    fn default() -> Self {
        HfParams {
            diameter: PAPER_DIAMETER,
            primary_diameter: PORAVER_PRIMARY_DIAMETER,
            coating_primary_diameter: WAX_PRIMARY_DIAMETER,
            coating_thickness: 0.091e-3,
            core_bond_gap_window: LF_BOND_GAP_WINDOW,
            coating_bond_gap_window: HF_COATING_BOND_GAP_WINDOW,
            overlap_tolerance: DEFAULT_OVERLAP_TOLERANCE,
            size_cv: 0.0,
            seed: 1,
        }
    }
}

fn invalid(name: &'static str, value: f64, reason: impl Into<String>) -> AgglomerateError {
    AgglomerateError::InvalidParameter {
        name,
        value,
        reason: reason.into(),
    }
}

fn positive(name: &'static str, value: f64) -> Result<(), AgglomerateError> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(invalid(name, value, "must be a finite number greater than zero"))
    }
}

/// A bond window must be non-empty, and its lower end must admit the largest overlap the packer
/// may leave (`overlap_tolerance × smaller radius`), otherwise slightly overlapping neighbours
/// would end up in contact but unbonded.
fn window(
    min_name: &'static str,
    max_name: &'static str,
    w: GapWindow,
    diameter: f64,
    tolerance: f64,
    smaller_radius: f64,
) -> Result<(), AgglomerateError> {
    if !w.min.is_finite() {
        return Err(invalid(min_name, w.min, "must be finite"));
    }
    if !w.max.is_finite() {
        return Err(invalid(max_name, w.max, "must be finite"));
    }
    if w.min >= w.max {
        return Err(invalid(
            max_name,
            w.max,
            format!(
                "must be greater than the window minimum {:e} m (the window is empty)",
                w.min
            ),
        ));
    }
    if w.max > diameter {
        return Err(invalid(
            max_name,
            w.max,
            format!("must not exceed the agglomerate diameter {diameter:e} m"),
        ));
    }
    let deepest = -tolerance * smaller_radius;
    if w.min > deepest {
        return Err(invalid(
            min_name,
            w.min,
            format!("must be at most −overlap_tolerance × smaller primary radius = {deepest:e} m, so that primaries left slightly overlapping are bonded"),
        ));
    }
    Ok(())
}

fn tolerance(value: f64) -> Result<(), AgglomerateError> {
    if value.is_finite() && value > 0.0 && value <= 0.5 {
        Ok(())
    } else {
        Err(invalid("overlap_tolerance", value, "must lie in (0, 0.5]"))
    }
}

/// σ of ln(d) of a log-normal diameter with coefficient of variation `cv` (0 for 0).
fn log_sigma(cv: f64) -> f64 {
    (cv * cv).ln_1p().sqrt()
}

/// `size_cv` must lie in [0, 0.5) and its largest primary, d·exp(3σ), below `room` (the diameter
/// the primaries are packed in).
fn size_spread(cv: f64, d: f64, room: f64, room_name: &str) -> Result<(), AgglomerateError> {
    if !(cv.is_finite() && (0.0..0.5).contains(&cv)) {
        return Err(invalid("size_cv", cv, "must lie in [0, 0.5)"));
    }
    let largest = d * (Z_MAX * log_sigma(cv)).exp();
    if largest >= room {
        return Err(invalid(
            "size_cv",
            cv,
            format!("gives primaries up to {largest:e} m (d·exp(3σ)), not smaller than the {room_name} {room:e} m"),
        ));
    }
    Ok(())
}

/// Largest number of primaries a generator accepts (a guard against unit mistakes such as a
/// primary diameter given in millimetres, which would otherwise try to pack billions of spheres).
pub const MAX_PRIMARIES: usize = 2_000_000;

/// Rough upper estimate of how many spheres of diameter `d` fill a volume of diameter `big_d`.
fn estimated_count(big_d: f64, d: f64) -> f64 {
    0.74 * (big_d / d).powi(3)
}

fn size_guard(name: &'static str, value: f64, estimate: f64) -> Result<(), AgglomerateError> {
    if estimate > MAX_PRIMARIES as f64 {
        Err(invalid(
            name,
            value,
            format!("would give about {estimate:.0} primaries, more than the limit {MAX_PRIMARIES}"),
        ))
    } else {
        Ok(())
    }
}

impl LfParams {
    /// Checks every parameter; the error names the first offending one and its value.
    pub fn validate(&self) -> Result<(), AgglomerateError> {
        positive("diameter", self.diameter)?;
        positive("primary_diameter", self.primary_diameter)?;
        if self.primary_diameter >= self.diameter {
            return Err(invalid(
                "primary_diameter",
                self.primary_diameter,
                format!(
                    "must be smaller than the agglomerate diameter {:e} m",
                    self.diameter
                ),
            ));
        }
        size_guard(
            "primary_diameter",
            self.primary_diameter,
            estimated_count(self.diameter + self.primary_diameter, self.primary_diameter),
        )?;
        if !(0.0..=1.0).contains(&self.fill_protrusion) {
            return Err(invalid(
                "fill_protrusion",
                self.fill_protrusion,
                "must lie in [0, 1]",
            ));
        }
        size_spread(
            self.size_cv,
            self.primary_diameter,
            self.diameter,
            "agglomerate diameter",
        )?;
        tolerance(self.overlap_tolerance)?;
        let r = self.primary_diameter / 2.0;
        window(
            "bond_gap_window.min",
            "bond_gap_window.max",
            self.bond_gap_window,
            self.diameter,
            self.overlap_tolerance,
            r,
        )
    }
}

impl HfParams {
    /// Checks every parameter; the error names the first offending one and its value.
    pub fn validate(&self) -> Result<(), AgglomerateError> {
        positive("diameter", self.diameter)?;
        positive("primary_diameter", self.primary_diameter)?;
        positive("coating_primary_diameter", self.coating_primary_diameter)?;
        positive("coating_thickness", self.coating_thickness)?;
        let core = self.diameter - 2.0 * self.coating_thickness;
        if self.primary_diameter >= core {
            return Err(invalid(
                "primary_diameter",
                self.primary_diameter,
                format!(
                    "must be smaller than the core diameter `diameter` − 2 `coating_thickness` = {core:e} m"
                ),
            ));
        }
        if self.coating_primary_diameter >= self.diameter / 2.0 {
            return Err(invalid(
                "coating_primary_diameter",
                self.coating_primary_diameter,
                format!(
                    "must be smaller than half the agglomerate `diameter` {:e} m",
                    self.diameter
                ),
            ));
        }
        size_guard(
            "primary_diameter",
            self.primary_diameter,
            estimated_count(core, self.primary_diameter),
        )?;
        size_guard(
            "coating_primary_diameter",
            self.coating_primary_diameter,
            estimated_count(self.diameter, self.coating_primary_diameter)
                - estimated_count(core, self.coating_primary_diameter),
        )?;
        size_spread(
            self.size_cv,
            self.primary_diameter,
            core,
            "core diameter `diameter` − 2 `coating_thickness`",
        )?;
        tolerance(self.overlap_tolerance)?;
        let (rp, rw) = (self.primary_diameter / 2.0, self.coating_primary_diameter / 2.0);
        let tol = self.overlap_tolerance;
        window(
            "core_bond_gap_window.min",
            "core_bond_gap_window.max",
            self.core_bond_gap_window,
            self.diameter,
            tol,
            rp,
        )?;
        window(
            "coating_bond_gap_window.min",
            "coating_bond_gap_window.max",
            self.coating_bond_gap_window,
            self.diameter,
            tol,
            rp.min(rw),
        )
    }
}

fn stalled(e: super::packing::PackingStalled, tol: f64) -> AgglomerateError {
    AgglomerateError::PackingFailed {
        max_overlap_ratio: e.max_overlap_ratio,
        tolerance: tol,
        sweeps: e.sweeps,
    }
}

/// Generates a low-fidelity agglomerate: a dense random packing of Poraver primaries in the
/// sphere of diameter D, bonded within `bond_gap_window`.
pub fn generate_lf(p: &LfParams) -> Result<Agglomerate, AgglomerateError> {
    p.validate()?;
    let mut rng = Rng::new(p.seed);
    let spec = PackSpec {
        radius: p.primary_diameter / 2.0,
        sigma: log_sigma(p.size_cv),
        band: Band {
            inner: 0.0,
            outer: p.diameter / 2.0,
            inset: 1.0 - p.fill_protrusion,
        },
        fixed: &[],
        fixed_radii: &[],
        tolerance: p.overlap_tolerance,
    };
    let packed = pack(&spec, &mut rng).map_err(|e| stalled(e, p.overlap_tolerance))?;
    let (positions, radii) = (packed.positions, packed.radii);
    let kinds = vec![PrimaryKind::Core; positions.len()];
    let bonds = find_bonds(&positions, &radii, &kinds, |_| p.bond_gap_window);
    let max_overlap_ratio = max_overlap_ratio(&positions, &radii);
    Ok(Agglomerate {
        model: AgglomerateModel::Lf,
        diameter: p.diameter,
        seed: p.seed,
        positions,
        radii,
        kinds,
        bonds,
        max_overlap_ratio,
    })
}

/// Generates a high-fidelity agglomerate: first the Poraver core is packed inside the core sphere
/// (diameter D − 2t), then — with the core held fixed — the wax coating is packed in the shell.
/// Poraver primaries come first in the output, wax primaries after them.
pub fn generate_hf(p: &HfParams) -> Result<Agglomerate, AgglomerateError> {
    p.validate()?;
    let big_r = p.diameter / 2.0;
    let core_r = big_r - p.coating_thickness;
    let rp = p.primary_diameter / 2.0;
    let rw = p.coating_primary_diameter / 2.0;
    let mut rng = Rng::new(p.seed);

    let core_spec = PackSpec {
        radius: rp,
        sigma: log_sigma(p.size_cv),
        band: Band {
            inner: 0.0,
            outer: core_r,
            inset: 1.0,
        },
        fixed: &[],
        fixed_radii: &[],
        tolerance: p.overlap_tolerance,
    };
    let packed = pack(&core_spec, &mut rng).map_err(|e| stalled(e, p.overlap_tolerance))?;
    let (core, core_radii) = (packed.positions, packed.radii);

    let wax_spec = PackSpec {
        radius: rw,
        sigma: 0.0,
        band: Band {
            inner: core_r,
            outer: big_r,
            inset: 1.0,
        },
        fixed: &core,
        fixed_radii: &core_radii,
        tolerance: p.overlap_tolerance,
    };
    let wax = pack(&wax_spec, &mut rng)
        .map_err(|e| stalled(e, p.overlap_tolerance))?
        .positions;

    let mut positions: Vec<DVec3> = core;
    let mut radii = core_radii;
    let mut kinds = vec![PrimaryKind::Core; positions.len()];
    radii.extend(std::iter::repeat_n(rw, wax.len()));
    kinds.extend(std::iter::repeat_n(PrimaryKind::Coating, wax.len()));
    positions.extend(wax);

    let bonds = find_bonds(&positions, &radii, &kinds, |c| match c {
        super::BondClass::Core => p.core_bond_gap_window,
        super::BondClass::Coating => p.coating_bond_gap_window,
    });
    let max_overlap_ratio = max_overlap_ratio(&positions, &radii);
    Ok(Agglomerate {
        model: AgglomerateModel::Hf,
        diameter: p.diameter,
        seed: p.seed,
        positions,
        radii,
        kinds,
        bonds,
        max_overlap_ratio,
    })
}
