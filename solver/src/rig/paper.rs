//! Parameter sets of the source papers for the single-particle test (physics.md §7), with the
//! values the papers leave open chosen here. docs/parameters.md gives the reasons; every value is
//! a field a script can override.

use super::place::AgglomerateMaterials;
use crate::error::SolverError;
use crate::scene::{BondModel, Interaction, Material, MaterialId, Scene};

/// Which model and diameter.
#[derive(Copy, Clone, Debug, PartialEq, Eq)]
pub enum PaperModel {
    /// LF, D = 2.28 mm, paper 001 Table 2.
    Lf228,
    /// HF, D = 2.28 mm, paper 000 Table 1.
    Hf228,
    /// HF, D = 3.48 mm, paper 000 Table 2.
    Hf348,
}

/// The free parameters of one agglomerate model, in SI units.
#[derive(Clone, Debug, PartialEq)]
pub struct PaperParameters {
    pub poraver_youngs: f64,
    pub poraver_breakage_strain: f64,
    pub wax_youngs: f64,
    pub wax_breakage_strain: f64,
    pub friction_wax_wax: f64,
    pub friction_wax_steel: f64,
    pub friction_wax_poraver: f64,
    // Not given in the papers (assumptions, docs/parameters.md):
    pub poraver_density: f64,
    pub poraver_poisson: f64,
    pub wax_density: f64,
    pub wax_poisson: f64,
    pub friction_poraver_poraver: f64,
    pub friction_poraver_steel: f64,
    pub restitution: f64,
    /// Yield stress Y of the micro-cracking bonds as a fraction of E_b·ε_break.
    pub yield_fraction: f64,
    pub weakening: f64,
    /// Compressive yield as a multiple of Y.
    pub compression_ratio: f64,
    /// Shear yield stress Y_s as a multiple of Y.
    pub shear_yield_fraction: f64,
    pub bond_diameter_ratio: f64,
}

impl PaperParameters {
    pub fn of(model: PaperModel) -> Self {
        let base = PaperParameters {
            poraver_youngs: 502.0e6,
            poraver_breakage_strain: 0.0033,
            wax_youngs: 2441.0e6,
            wax_breakage_strain: 0.0026,
            friction_wax_wax: 0.5273,
            friction_wax_steel: 0.8306,
            friction_wax_poraver: 0.9,
            poraver_density: 400.0,
            poraver_poisson: 0.2,
            wax_density: 980.0,
            wax_poisson: 0.35,
            friction_poraver_poraver: 0.9,
            friction_poraver_steel: 0.8,
            restitution: 0.5,
            yield_fraction: 0.95,
            weakening: 0.5,
            compression_ratio: 10.0,
            shear_yield_fraction: 100.0,
            bond_diameter_ratio: 0.8,
        };
        match model {
            PaperModel::Lf228 => base,
            PaperModel::Hf228 => PaperParameters {
                poraver_youngs: 861.0e6,
                poraver_breakage_strain: 0.0050,
                ..base
            },
            PaperModel::Hf348 => PaperParameters {
                poraver_youngs: 341.0e6,
                poraver_breakage_strain: 0.0056,
                wax_youngs: 4199.0e6,
                wax_breakage_strain: 0.0047,
                friction_wax_wax: 0.5303,
                friction_wax_steel: 0.7935,
                friction_wax_poraver: 0.8959,
                ..base
            },
        }
    }

    /// A micro-cracking bond model of the papers with the yield stress and weakening chosen here.
    pub fn bond(&self, youngs: f64, poisson: f64, breakage_strain: f64) -> Result<BondModel, SolverError> {
        let yield_stress = self.yield_fraction * youngs * breakage_strain;
        BondModel::from_numbers(
            "microcracking",
            &[
                ("youngs", youngs),
                ("poisson", poisson),
                ("yield_stress", yield_stress),
                ("compression_ratio", self.compression_ratio),
                ("shear_yield_stress", self.shear_yield_fraction * yield_stress),
                ("weakening", self.weakening),
                ("breakage_strain", breakage_strain),
            ],
        )
    }

    /// A scene holding the materials (poraver, wax, steel), their interactions and the two bond
    /// models; returns it with the mapping of the agglomerate classes and the plate material.
    pub fn scene(&self, seed: u64) -> Result<(Scene, AgglomerateMaterials, MaterialId), SolverError> {
        let mut s = Scene::new();
        s.options.seed = seed;
        let poraver = s.add_material(Material::new(
            "poraver",
            self.poraver_density,
            self.poraver_youngs,
            self.poraver_poisson,
        )?);
        let wax = s.add_material(Material::new(
            "wax",
            self.wax_density,
            self.wax_youngs,
            self.wax_poisson,
        )?);
        let steel = s.add_material(Material::new("steel", 7850.0, 210.0e9, 0.3)?);
        let e = self.restitution;
        s.set_interaction(
            poraver,
            poraver,
            Interaction::new(e, self.friction_poraver_poraver, 0.0)?,
        )?;
        s.set_interaction(
            poraver,
            steel,
            Interaction::new(e, self.friction_poraver_steel, 0.0)?,
        )?;
        s.set_interaction(wax, wax, Interaction::new(e, self.friction_wax_wax, 0.0)?)?;
        s.set_interaction(wax, steel, Interaction::new(e, self.friction_wax_steel, 0.0)?)?;
        s.set_interaction(wax, poraver, Interaction::new(e, self.friction_wax_poraver, 0.0)?)?;
        let core_bond = s.add_bond_model(self.bond(
            self.poraver_youngs,
            self.poraver_poisson,
            self.poraver_breakage_strain,
        )?);
        // Wax–wax and wax–Poraver bonds are modelled alike (paper 000).
        let coating_bond =
            s.add_bond_model(self.bond(self.wax_youngs, self.wax_poisson, self.wax_breakage_strain)?);
        let materials = AgglomerateMaterials {
            core: poraver,
            coating: wax,
            core_bond,
            coating_bond,
            bond_diameter_ratio: self.bond_diameter_ratio,
        };
        Ok((s, materials, steel))
    }
}
