//! The scene file: TOML as the user writes it, before any checking of values.
//!
//! Units are in the key names (mm, N, MPa, s). Every key not marked required has the default
//! given by the `Default` impls below. Unknown keys are errors.

use serde::{Deserialize, Serialize};
use std::path::Path;

use crate::error::SceneError;

/// One scene file.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Required; also the default output folder name.
    pub name: String,
    #[serde(default)]
    pub description: String,
    /// Required.
    pub material: MaterialSpec,
    #[serde(default)]
    pub substrate: SubstrateSpec,
    /// Absent: an unscaled substrate.
    #[serde(default)]
    pub scales: Option<ScalesSpec>,
    /// Required.
    pub indenter: IndenterSpec,
    #[serde(default)]
    pub solver: SolverSpec,
    #[serde(default)]
    pub model: ModelSpec,
    /// Tolerances `squama check` holds the result to; absent: none.
    #[serde(default)]
    pub check: CheckSpec,
}

/// `[check]`: what `squama check` expects of this scene; every key optional.
#[derive(Debug, Clone, Default, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct CheckSpec {
    /// The run is expected to complete (default) or to stop as unstable.
    pub expect: Option<Expect>,
    /// Largest NRMSE against the closed form (fraction).
    pub max_nrmse: Option<f64>,
    /// Largest |d_r1 / d_r1,eq.19 - 1|.
    pub max_d_r1_error: Option<f64>,
    pub max_ke_over_work: Option<f64>,
    pub max_penetration_mm: Option<f64>,
    pub max_equilibrium_error: Option<f64>,
    /// Largest energy balance error (fraction of the work).
    pub max_energy_balance_error: Option<f64>,
    /// Force drops allowed that coincide with no contact event.
    pub max_unexplained_drops: Option<usize>,
}

/// Expected outcome of a run.
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum Expect {
    Complete,
    Unstable,
}

/// `[material]`: a preset, or all three constants given explicitly.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct MaterialSpec {
    /// `dragon_skin_10`, `dragon_skin_20` or `dragon_skin_30` (Table 5).
    pub preset: Option<String>,
    pub e_mpa: Option<f64>,
    pub c_d: Option<f64>,
    pub n: Option<f64>,
    /// Physical test rate (mm/s); selects C_d and n from Table 6 for Dragon Skin 20.
    /// Default 0.1 (the quasi-static tests of Table 5). Presets only.
    pub test_rate_mm_s: Option<f64>,
    /// R_ref of the foundation calibration (mm). Default 25.
    #[serde(default = "default_reference_radius")]
    pub reference_radius_mm: f64,
}

fn default_reference_radius() -> f64 {
    25.0
}

/// `[substrate]`: the silicone block (thesis section 2.1).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SubstrateSpec {
    pub length_mm: f64,
    pub depth_mm: f64,
    /// Out-of-plane width h; every force is on the whole width.
    pub width_mm: f64,
}

impl Default for SubstrateSpec {
    fn default() -> Self {
        SubstrateSpec {
            length_mm: 210.0,
            depth_mm: 80.0,
            width_mm: 25.0,
        }
    }
}

/// `[scales]`: a row of identical scales (Tables 3 and 4).
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct ScalesSpec {
    /// Required: l_s.
    pub exposed_length_mm: f64,
    /// l_e; default 11.
    #[serde(default = "default_embedded")]
    pub embedded_length_mm: f64,
    /// t; default 1.
    #[serde(default = "default_thickness")]
    pub thickness_mm: f64,
    /// Required: delta.
    pub spacing_mm: f64,
    /// Required: theta, in (0, 90).
    pub angle_deg: f64,
    /// Coulomb friction of scale-scale and indenter-scale contacts; default 0.2.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Number of scales; default: as many as fit wholly on the substrate.
    pub count: Option<usize>,
}

fn default_embedded() -> f64 {
    11.0
}
fn default_thickness() -> f64 {
    1.0
}
fn default_friction() -> f64 {
    0.2
}

/// `[indenter]`: the rigid cylinder.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct IndenterSpec {
    /// Required: R.
    pub radius_mm: f64,
    /// Required: indentation d after first contact.
    pub depth_mm: f64,
    /// Axis position; default: above the scale tip nearest the middle (unscaled: the middle).
    pub x_mm: Option<f64>,
}

/// `[solver]`: numerical settings. None of them is physics; all have defaults.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct SolverSpec {
    /// Numerical drive speed of the indenter (mm/s); not the physical test rate.
    pub drive_speed_mm_s: f64,
    /// Fixed time step (s); absent: estimated each step from the tangent stiffnesses. A fixed
    /// step over the stable one or over `dt_max_s` is subdivided, never taken whole.
    pub dt_s: Option<f64>,
    /// Fraction of the explicit stability limit 2/omega_max used as the time step.
    pub dt_safety: f64,
    /// Largest time step allowed (s), whatever the estimate.
    pub dt_max_s: f64,
    /// Spacing of the foundation nodes (mm).
    pub node_spacing_mm: f64,
    /// How a scale face's end meets the nodes of the shear layer.
    pub face_ends: FaceEnds,
    /// rapier solver iterations (substeps) per step.
    pub solver_iterations: usize,
    /// rapier PGS iterations inside each substep.
    pub pgs_iterations: usize,
    /// Natural frequency of rapier's soft contacts (Hz); stiffer = less penetration.
    pub contact_hz: f64,
    /// Depth over which the drive speed ramps up quadratically from 1% of it (mm), so first
    /// contact is gentle.
    pub ramp_mm: f64,
    /// Past the ramp, slow the drive (down to a twentieth) while the damping drag is over 5%
    /// of the force.
    pub governor: bool,
    /// Factor on the scales' masses and inertias (1 = steel). Absent: E / E of Dragon Skin 20,
    /// so that every material runs at Dragon Skin 20's frequencies, time steps and contact
    /// overlaps (loads and contact stiffness both grow like E).
    pub mass_scale: Option<f64>,
    /// Damping ratio of the lowest anchor mode, as mass-proportional damping.
    pub damping_ratio: f64,
    /// Largest damping ratio while the scales' kinetic energy is over 0.1% of the work (a
    /// snap): the damping grows in proportion to that ratio up to this. Equal to
    /// `damping_ratio`: fixed damping.
    pub snap_damping_ratio: f64,
    /// Thickness of the linear layer that regularises the power law near w = 0 (mm).
    pub regularisation_mm: f64,
    /// Number of rows in the output curve.
    pub samples: usize,
    /// Most steps a run may take; past it the run stops, naming the settings that make its
    /// time step short (a guard against a run that would not end).
    pub max_steps: u64,
}

impl Default for SolverSpec {
    fn default() -> Self {
        SolverSpec {
            drive_speed_mm_s: 10.0,
            dt_s: None,
            dt_safety: 0.5,
            dt_max_s: 1e-4,
            node_spacing_mm: 0.5,
            face_ends: FaceEnds::Cover,
            solver_iterations: 1,
            pgs_iterations: 64,
            contact_hz: 3.0e4,
            ramp_mm: 0.5,
            governor: true,
            mass_scale: None,
            damping_ratio: 0.3,
            snap_damping_ratio: 3.0,
            regularisation_mm: 0.01,
            samples: 200,
            max_steps: 10_000_000,
        }
    }
}

/// `[model]`: which variant of the constitutive laws to simulate.
#[derive(Debug, Clone, Deserialize, Serialize, PartialEq)]
#[serde(deny_unknown_fields, default)]
pub struct ModelSpec {
    pub foundation: FoundationKind,
    pub anchor: AnchorKind,
    /// Literal anchor only: horizontal anchor stiffness as a fraction of the vertical Kao law
    /// (default 1, the literal model). The refined anchor uses its derived 2/3.
    pub anchor_lateral_ratio: Option<f64>,
    /// Direction of the bed's push on an inclined scale face.
    pub bed_push: BedPush,
}

impl Default for ModelSpec {
    fn default() -> Self {
        ModelSpec {
            foundation: FoundationKind::ShearLayer,
            anchor: AnchorKind::Refined,
            anchor_lateral_ratio: None,
            bed_push: BedPush::Vertical,
        }
    }
}

/// Foundation variant (physics.md).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FoundationKind {
    /// Independent Kao-law springs (law 1 as written).
    Winkler,
    /// The same bed with a derived Pasternak shear layer, G_p = E H_s / 9.
    ShearLayer,
}

/// Anchor variant (physics.md, law 2).
#[derive(Debug, Clone, Copy, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum AnchorKind {
    /// Eqs. 26-28 in the scale's own rotation; bonded strip translation.
    Literal,
    /// The literal law with part of the interference on the rotation relative to the
    /// neighbours and kappa capped past the first regime (`anchor::REFINEMENT`).
    Refined,
}

/// How the end of a scale face meets the node row (`solver.face_ends`).
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum FaceEnds {
    /// The node whose strip holds the end is pressed to the face's depth times the fraction
    /// of its strip the face covers: the bed's energy is continuous as an end sweeps over a
    /// node, and under the shear layer the layer's kink sits up to a node spacing inside the
    /// end (a force error of first order in the spacing).
    #[default]
    Cover,
    /// Shear layer only: nodes under a face are pressed to its depth and each end below the
    /// surface is a node of the layer itself (without a spring, in contact or on the
    /// straight link), so the kink is where the end is.
    Nodes,
}

impl FaceEnds {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            FaceEnds::Cover => "cover",
            FaceEnds::Nodes => "nodes",
        }
    }
}

/// How a foundation node pushes the inclined bottom face of a scale (physics.md leaves it
/// open; both give the same vertical force for the same deflection).
#[derive(Debug, Clone, Copy, Default, Deserialize, Serialize, PartialEq, Eq)]
#[serde(rename_all = "snake_case")]
pub enum BedPush {
    /// Vertically, as Winkler's springs do (normal to the undeformed surface): on a face of
    /// slope s the push carries a tangential traction s p dx h the bed does not store.
    #[default]
    Vertical,
    /// Along the face normal: the gradient of the bed's energy, so conservative (the
    /// vertical push plus a sideways -s p dx h).
    Normal,
}

impl BedPush {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            BedPush::Vertical => "vertical",
            BedPush::Normal => "normal",
        }
    }
}

impl FoundationKind {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            FoundationKind::Winkler => "winkler",
            FoundationKind::ShearLayer => "shear_layer",
        }
    }
}

impl AnchorKind {
    /// The name used in scene files.
    pub fn name(self) -> &'static str {
        match self {
            AnchorKind::Literal => "literal",
            AnchorKind::Refined => "refined",
        }
    }
}

/// serde's Rust type names in plain words: "expected f64" is "expected a number".
fn plain_types(message: &str) -> String {
    [
        ("expected f64", "expected a number"),
        ("expected usize", "expected a whole number >= 0"),
        ("expected u64", "expected a whole number >= 0"),
    ]
    .iter()
    .fold(message.to_string(), |m, (rust, plain)| {
        m.replace(rust, plain)
    })
}

/// 1-based line and column of a byte offset.
fn line_col(text: &str, offset: usize) -> (usize, usize) {
    let before = &text[..offset.min(text.len())];
    let line = before.matches('\n').count() + 1;
    let col = before.rsplit('\n').next().map_or(0, |l| l.chars().count()) + 1;
    (line, col)
}

impl Scene {
    /// Parse scene text; `file` is only used in errors.
    pub fn parse(text: &str, file: &Path) -> Result<Scene, SceneError> {
        let de = toml::Deserializer::new(text);
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = e.path().to_string();
            let inner = e.into_inner();
            let message = plain_types(inner.message().trim());
            let mut field = if path == "." { String::new() } else { path };
            // Name the missing key itself, not the table that lacks it.
            if let Some(key) = message
                .strip_prefix("missing field `")
                .and_then(|r| r.split('`').next())
            {
                field = if field.is_empty() {
                    key.to_string()
                } else {
                    format!("{field}.{key}")
                };
            }
            SceneError::Parse {
                file: file.to_path_buf(),
                position: inner.span().map(|s| line_col(text, s.start)),
                field,
                message,
            }
        })
    }

    /// Read and parse a scene file.
    pub fn load(file: &Path) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(file).map_err(|source| SceneError::Io {
            file: file.to_path_buf(),
            source,
        })?;
        Scene::parse(&text, file)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_col_counts_from_one() {
        let t = "a = 1\nbb = x\n";
        assert_eq!(line_col(t, 0), (1, 1));
        assert_eq!(line_col(t, 11), (2, 6));
    }
}
