//! The validated model: a scene's values checked once, with every derived constant.
//!
//! Only a [`Model`] can be simulated; it is immutable during a run (the mutable state lives in
//! the simulation).

use std::path::Path;

use crate::error::{FieldError, SceneError};
use crate::foundation::{calibrate_circle, calibrate_shear, shear_block_error, KaoLaw};
use crate::material::{self, Material};
use crate::scene::{AnchorKind, BedPush, FaceEnds, FoundationKind, Scene, SolverSpec};

/// Bounds past which a value is refused: not physics, but what a run can hold in memory and
/// finish in reasonable time (values far beyond them were seen to exhaust memory, hang or
/// overflow).
pub const MAX_SAMPLES: usize = 100_000;
/// `curve.csv` has one row per sample and the summary's NRMSE and F(10 mm) are read from them:
/// fewer would leave them coarse (two samples put F(10 mm) on a chord over 15 mm).
pub const MIN_SAMPLES: usize = 100;
/// Rows of `scales.csv` (samples times scales), held in memory until the run ends.
pub const MAX_SCALE_ROWS: usize = 10_000_000;
/// Foundation nodes over the substrate's length.
pub const MAX_NODES: f64 = 2e6;
/// The shear layer's calibration grid spans the cylinder's contact at R_ref (0.25 mm cells).
pub const MAX_REFERENCE_RADIUS_MM: f64 = 1000.0;
/// A shallower indentation is under the drive's resolution (1e-9 mm) and the samples' spacing.
pub const MIN_DEPTH_MM: f64 = 1e-3;
/// A larger cylinder's profile is lost to round-off over the substrate (a flat punch).
pub const MAX_RADIUS_MM: f64 = 1e5;
/// Custom materials: a soft elastomer's range, generously (Table 5: E 0.15-0.6 MPa, C_d
/// 2.6-10.3, n 0.625); past these the forces overflow or the power laws go untested.
pub const MAX_E_MPA: f64 = 1e3;
pub const MAX_C_D: f64 = 1e6;
pub const MIN_N: f64 = 0.2;
/// Largest RMS misfit to eq. 13 (over the largest force) of the bare block under the
/// calibrated shear layer that is accepted: the 2% for the unscaled bed at R_ref.
pub const MAX_CALIBRATION_ERROR: f64 = 0.02;
/// Longest scene name: it names a folder.
pub const MAX_NAME_LEN: usize = 100;

/// The silicone block.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Substrate {
    pub length: f64,
    pub depth: f64,
    /// Out-of-plane width h (mm).
    pub width: f64,
}

/// A row of identical rigid scales. Lengths in mm, angle in radians.
#[derive(Debug, Clone, PartialEq)]
pub struct ScaleRow {
    /// l_s
    pub exposed: f64,
    /// l_e
    pub embedded: f64,
    /// t
    pub thickness: f64,
    /// delta
    pub spacing: f64,
    /// theta
    pub angle: f64,
    /// Coulomb friction coefficient of scale contacts.
    pub friction: f64,
    /// Exit points x_i, where each centre line crosses the surface, increasing.
    pub exits: Vec<f64>,
}

impl ScaleRow {
    /// L_s = l_s + l_e.
    pub fn total(&self) -> f64 {
        self.exposed + self.embedded
    }
    /// eta = l_s / delta, eq. 1.
    pub fn eta(&self) -> f64 {
        self.exposed / self.spacing
    }
    /// How far along the row from its exit a scale's tip reaches, at its lower corner:
    /// l_s cos(theta) + t sin(theta) / 2.
    pub fn tip_reach(&self) -> f64 {
        self.exposed * self.angle.cos() + 0.5 * self.thickness * self.angle.sin()
    }
    /// How far along the row from a scale's exit its neighbour's top face leaves the surface:
    /// delta - t / (2 sin(theta)). A tip that reaches past it lies over the neighbour's
    /// exposed face, as in the rows eqs. 19 and 36 describe.
    pub fn neighbour_face(&self) -> f64 {
        self.spacing - 0.5 * self.thickness / self.angle.sin()
    }
    /// l_r = l_s + l_e / 2, eq. 24.
    pub fn rotational_length(&self) -> f64 {
        self.exposed + self.embedded / 2.0
    }
    /// Perpendicular gap between neighbours at rest: delta sin(theta) - t.
    pub fn gap(&self) -> f64 {
        self.spacing * self.angle.sin() - self.thickness
    }
    /// Horizontal extent of one scale, embedded end to tip, thickness included.
    pub fn footprint(&self) -> f64 {
        footprint(self.total(), self.thickness, self.angle)
    }
    /// x of the tip of scale i (end of its centre line).
    pub fn tip_x(&self, i: usize) -> f64 {
        self.exits[i] + self.exposed * self.angle.cos()
    }
    /// Centre of the anchor (mid-embedded length, the axis of rotation), scale i.
    pub fn anchor(&self, i: usize) -> (f64, f64) {
        let r = self.embedded / 2.0;
        (self.exits[i] - r * self.angle.cos(), -r * self.angle.sin())
    }
}

fn footprint(total: f64, thickness: f64, angle: f64) -> f64 {
    total * angle.cos() + thickness * angle.sin()
}

/// The rigid cylinder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Indenter {
    pub radius: f64,
    /// Indentation after first contact (mm).
    pub depth: f64,
    /// Axis x (mm).
    pub x: f64,
}

/// The foundation: calibrated Kao law and its variant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Foundation {
    pub kind: FoundationKind,
    pub law: KaoLaw,
    /// R_ref of the calibration (mm).
    pub reference_radius: f64,
    /// Pasternak shear stiffness G_p = E H_s / 9 (N/mm per mm of width), shear layer only.
    pub shear: f64,
    /// Direction of the nodes' push on inclined scale faces.
    pub push: BedPush,
}

/// The anchors' law.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Anchor {
    pub kind: AnchorKind,
    /// The refined law's global constants (used by `AnchorKind::Refined`).
    pub refinement: crate::anchor::Refinement,
    /// Horizontal anchor stiffness over the vertical one.
    pub lateral_ratio: f64,
}

/// A validated scene.
#[derive(Debug, Clone, PartialEq)]
pub struct Model {
    pub name: String,
    pub description: String,
    pub material: Material,
    pub substrate: Substrate,
    pub scales: Option<ScaleRow>,
    pub indenter: Indenter,
    pub foundation: Foundation,
    pub anchor: Anchor,
    pub solver: SolverSpec,
    /// Factor on the scales' masses (`solver.mass_scale`, or its default from E).
    pub mass_scale: f64,
    /// h / 25 mm: forces scale with the width (eqs. 13 and 36 are the thesis' 25 mm samples').
    pub width_scale: f64,
    /// `width_scale` times E / E(Dragon Skin 20): forces scale with both (exactly when C_d
    /// scales with E too; nearly across Table 5, whose C_d / E is 17.1-17.2; not for Table 6's
    /// rates, which keep E), and so do the thresholds in newtons and newton millimetres (a
    /// contact carrying load, a force drop, the energy balance's start), set for the thesis'
    /// Dragon Skin 20 samples.
    pub force_scale: f64,
    /// Tolerances for `squama check`.
    pub check: crate::scene::CheckSpec,
}

/// Collects field errors so that one pass reports them all.
#[derive(Default)]
struct Checker {
    errors: Vec<FieldError>,
}

impl Checker {
    fn fail(&mut self, field: &str, value: impl std::fmt::Display, reason: &str) {
        self.errors.push(FieldError::new(field, value, reason));
    }

    /// A finite, strictly positive number.
    fn positive(&mut self, field: &str, v: f64) -> bool {
        if !v.is_finite() {
            self.fail(field, v, "must be a finite number");
            false
        } else if v <= 0.0 {
            self.fail(field, v, "must be positive");
            false
        } else {
            true
        }
    }

    /// A value already known finite, at most `hi`.
    fn at_most(&mut self, field: &str, v: f64, hi: f64, why: &str) -> bool {
        if v > hi {
            self.fail(field, v, &format!("must be at most {hi:e}: {why}"));
        }
        v <= hi
    }

    fn count(&mut self, field: &str, v: usize) -> bool {
        if v == 0 {
            self.fail(field, v, "must be at least 1");
            false
        } else {
            true
        }
    }
}

impl Model {
    /// Load, parse and validate a scene file.
    pub fn load(file: &Path) -> Result<Model, SceneError> {
        Model::load_with_text(file).map(|(m, _)| m)
    }

    /// [`Model::load`], with the text it was read from.
    pub fn load_with_text(file: &Path) -> Result<(Model, String), SceneError> {
        let text = std::fs::read_to_string(file).map_err(|source| SceneError::Io {
            file: file.to_path_buf(),
            source,
        })?;
        let scene = Scene::parse(&text, file)?;
        let model = Model::compile(&scene).map_err(|errors| SceneError::Invalid {
            file: file.to_path_buf(),
            errors,
        })?;
        Ok((model, text))
    }

    /// Check every value and derive the model constants; all errors are reported at once.
    pub fn compile(scene: &Scene) -> Result<Model, Vec<FieldError>> {
        let mut c = Checker::default();

        if scene.name.is_empty()
            || scene.name.len() > MAX_NAME_LEN
            || !scene
                .name
                .chars()
                .all(|ch| ch.is_ascii_alphanumeric() || "._-".contains(ch))
            || scene.name.starts_with('.')
        {
            c.fail(
                "name",
                format!("{:?}", scene.name),
                &format!(
                    "must be 1-{MAX_NAME_LEN} letters, digits, '.', '_' or '-', and not start \
                     with '.' (it names the output folder)"
                ),
            );
        }

        let material = compile_material(scene, &mut c);

        let s = &scene.substrate;
        let sub_ok = c.positive("substrate.length_mm", s.length_mm)
            & c.positive("substrate.depth_mm", s.depth_mm)
            & c.positive("substrate.width_mm", s.width_mm);
        let substrate = Substrate {
            length: s.length_mm,
            depth: s.depth_mm,
            width: s.width_mm,
        };

        let scales = match &scene.scales {
            Some(spec) if sub_ok => compile_scales(spec, &substrate, &mut c),
            _ => None,
        };

        let i = &scene.indenter;
        if c.positive("indenter.radius_mm", i.radius_mm) {
            c.at_most(
                "indenter.radius_mm",
                i.radius_mm,
                MAX_RADIUS_MM,
                "a larger cylinder's profile is lost to round-off (a flat punch)",
            );
        }
        let depth_ok = c.positive("indenter.depth_mm", i.depth_mm);
        if depth_ok && i.depth_mm < MIN_DEPTH_MM {
            c.fail(
                "indenter.depth_mm",
                i.depth_mm,
                &format!("must be at least {MIN_DEPTH_MM} mm, the drive's resolution"),
            );
        }
        if depth_ok && sub_ok && i.depth_mm >= s.depth_mm {
            c.fail(
                "indenter.depth_mm",
                i.depth_mm,
                &format!(
                    "indentation must be less than the substrate depth ({} mm)",
                    s.depth_mm
                ),
            );
        }
        let x = match i.x_mm {
            Some(x) => {
                if !x.is_finite() || x <= 0.0 || (sub_ok && x >= s.length_mm) {
                    c.fail(
                        "indenter.x_mm",
                        x,
                        &format!("axis must lie over the substrate, 0 < x < {}", s.length_mm),
                    );
                }
                x
            }
            None => default_indenter_x(scales.as_ref(), s.length_mm),
        };
        let indenter = Indenter {
            radius: i.radius_mm,
            depth: i.depth_mm,
            x,
        };

        let r_ref = scene.material.reference_radius_mm;
        if c.positive("material.reference_radius_mm", r_ref) {
            c.at_most(
                "material.reference_radius_mm",
                r_ref,
                MAX_REFERENCE_RADIUS_MM,
                "the calibration's cost grows with it (the shear layer's grid)",
            );
        }

        check_solver(&scene.solver, &mut c);
        check_run_size(scene, scales.as_ref(), &mut c);
        let k = &scene.check;
        for (field, v) in [
            ("check.max_nrmse", k.max_nrmse),
            ("check.max_d_r1_error", k.max_d_r1_error),
            ("check.max_ke_over_work", k.max_ke_over_work),
            ("check.max_penetration_mm", k.max_penetration_mm),
            ("check.max_equilibrium_error", k.max_equilibrium_error),
            ("check.max_energy_balance_error", k.max_energy_balance_error),
        ] {
            if let Some(v) = v {
                c.positive(field, v);
            }
        }
        let m = &scene.model;
        let lateral_ratio = m.anchor_lateral_ratio.unwrap_or(1.0);
        if !lateral_ratio.is_finite() || lateral_ratio < 0.0 {
            c.fail(
                "model.anchor_lateral_ratio",
                lateral_ratio,
                "must be a finite number >= 0",
            );
        }
        if m.anchor_lateral_ratio.is_some() && m.anchor == AnchorKind::Refined {
            c.fail(
                "model.anchor_lateral_ratio",
                lateral_ratio,
                "applies to anchor = \"literal\" only; the refined anchor's ratio is derived \
                 (2/3, README \"Model variants\")",
            );
        }

        if scene.solver.face_ends == FaceEnds::Nodes && m.foundation != FoundationKind::ShearLayer {
            c.fail(
                "solver.face_ends",
                "\"nodes\"",
                "needs model.foundation = \"shear_layer\": the Winkler bed has no layer to \
                 insert a face end into",
            );
        }

        if !c.errors.is_empty() {
            return Err(c.errors);
        }
        let material = material.expect("no errors implies a material");
        let e_ratio = material.e_mpa / material::DRAGON_SKIN_20_E_MPA;
        let width_scale = substrate.width / material::SAMPLE_WIDTH_MM;
        let mass_scale = scene.solver.mass_scale.unwrap_or(e_ratio);
        let shear = material.e_mpa * substrate.depth / 9.0;
        // K and m are the material's, per area: calibrated on the width C_d was measured on.
        let (c_d, zeta, width) = (material.c_d, material.zeta, material::SAMPLE_WIDTH_MM);
        let length = substrate.length;
        let (k, mexp, block_error) = match m.foundation {
            // Independent springs: the block's length does not matter.
            FoundationKind::Winkler => remembered([c_d, zeta, width, r_ref, f64::NAN, 0.0], || {
                let (k, m) = calibrate_circle(c_d, zeta, width, r_ref);
                (k, m, 0.0)
            }),
            FoundationKind::ShearLayer => {
                remembered([c_d, zeta, width, r_ref, shear, length], || {
                    let inputs = (c_d, zeta, width, r_ref, shear);
                    let (k, m) = calibrate_shear(c_d, zeta, width, r_ref, shear);
                    (k, m, shear_block_error(inputs, (k, m), length))
                })
            }
        };
        if block_error > MAX_CALIBRATION_ERROR {
            return Err(vec![FieldError::new(
                "model.foundation",
                "\"shear_layer\"",
                format!(
                    "the bare block cannot give eq. 13: with the calibrated K and m, a cylinder of \
                     R_ref at its middle stays {:.1}% (RMS over the largest force) from it, more \
                     than {:.0}%: the layer (G_p = E H_s / 9 = {shear:.3} N/mm, e_mpa {} MPa, \
                     substrate.depth_mm {}) is so stiff against its springs (C_d {}) that its \
                     dish reaches past the block's ends ({length} mm); use foundation = \
                     \"winkler\", a longer or shallower block, or check that e_mpa is in MPa",
                    100.0 * block_error,
                    100.0 * MAX_CALIBRATION_ERROR,
                    material.e_mpa,
                    substrate.depth,
                    material.c_d
                ),
            )]);
        }
        let foundation = Foundation {
            kind: m.foundation,
            law: KaoLaw::new(k, mexp, scene.solver.regularisation_mm),
            reference_radius: r_ref,
            shear,
            push: m.bed_push,
        };
        Ok(Model {
            name: scene.name.clone(),
            description: scene.description.clone(),
            material,
            substrate,
            scales,
            indenter,
            foundation,
            anchor: Anchor {
                kind: m.anchor,
                refinement: crate::anchor::REFINEMENT,
                lateral_ratio,
            },
            solver: scene.solver.clone(),
            mass_scale,
            width_scale,
            force_scale: width_scale * e_ratio,
            check: scene.check.clone(),
        })
    }
}

/// The foundation's calibration (K, m) for these inputs, computed once per process: it is a
/// pure function of them, about 0.1 s with the shear layer, and `check`, `converge` and the
/// tests compile many scenes of one material.
fn remembered(inputs: [f64; 6], calibrate: impl FnOnce() -> (f64, f64, f64)) -> (f64, f64, f64) {
    type Known = Vec<([u64; 6], (f64, f64, f64))>;
    static KNOWN: std::sync::Mutex<Known> = std::sync::Mutex::new(Vec::new());
    let key = inputs.map(f64::to_bits);
    let known = |k: &Known| k.iter().find(|(i, _)| *i == key).map(|(_, v)| *v);
    if let Some(v) = known(&KNOWN.lock().unwrap_or_else(|e| e.into_inner())) {
        return v;
    }
    let v = calibrate();
    KNOWN
        .lock()
        .unwrap_or_else(|e| e.into_inner())
        .push((key, v));
    v
}

fn compile_material(scene: &Scene, c: &mut Checker) -> Option<Material> {
    let m = &scene.material;
    let explicit = [("e_mpa", m.e_mpa), ("c_d", m.c_d), ("n", m.n)];
    let given: Vec<&str> = explicit
        .iter()
        .filter(|e| e.1.is_some())
        .map(|e| e.0)
        .collect();
    match (&m.preset, given.len()) {
        (Some(p), 0) => {
            let rate = m.test_rate_mm_s.unwrap_or(material::REFERENCE_RATE_MM_S);
            if !c.positive("material.test_rate_mm_s", rate) {
                return None;
            }
            match Material::preset(p, rate) {
                Ok(mat) => Some(mat),
                Err(why) => {
                    let (field, value) = if why.starts_with("unknown preset") {
                        ("material.preset", format!("{p:?}"))
                    } else {
                        ("material.test_rate_mm_s", rate.to_string())
                    };
                    c.fail(field, value, &why);
                    None
                }
            }
        }
        (Some(p), _) => {
            c.fail(
                "material.preset",
                format!("{p:?}"),
                &format!(
                    "give either a preset or all of e_mpa, c_d and n, not both (also given: {})",
                    given.join(", ")
                ),
            );
            None
        }
        (None, 3) => {
            let (e, c_d, n) = (m.e_mpa.unwrap(), m.c_d.unwrap(), m.n.unwrap());
            let soft = "a soft elastomer's range (Table 5: E 0.15-0.6 MPa, C_d 2.6-10.3)";
            let e_ok =
                c.positive("material.e_mpa", e) && c.at_most("material.e_mpa", e, MAX_E_MPA, soft);
            let c_ok =
                c.positive("material.c_d", c_d) && c.at_most("material.c_d", c_d, MAX_C_D, soft);
            let ok = e_ok & c_ok;
            let n_ok = n.is_finite() && (MIN_N..=1.0).contains(&n);
            if !n_ok {
                c.fail(
                    "material.n",
                    n,
                    &format!(
                        "stress exponent must lie in [{MIN_N}, 1] (Table 5: 0.625; below {MIN_N}, \
                         zeta above 3, the power laws are untested)"
                    ),
                );
            }
            if let Some(r) = m.test_rate_mm_s {
                c.fail(
                    "material.test_rate_mm_s",
                    r,
                    "a test rate selects properties of a preset only; give C_d and n for the \
                     rate instead",
                );
                return None;
            }
            (ok && n_ok).then(|| Material::custom(e, c_d, n))
        }
        (None, _) => {
            let missing: Vec<&str> = explicit
                .iter()
                .filter(|e| e.1.is_none())
                .map(|e| e.0)
                .collect();
            c.fail(
                "material",
                "(no preset)",
                &format!(
                    "give a preset ({}) or all of e_mpa, c_d and n; missing: {}",
                    material::preset_names(),
                    missing.join(", ")
                ),
            );
            None
        }
    }
}

fn compile_scales(
    spec: &crate::scene::ScalesSpec,
    sub: &Substrate,
    c: &mut Checker,
) -> Option<ScaleRow> {
    let mut ok = c.positive("scales.exposed_length_mm", spec.exposed_length_mm)
        & c.positive("scales.embedded_length_mm", spec.embedded_length_mm)
        & c.positive("scales.thickness_mm", spec.thickness_mm)
        & c.positive("scales.spacing_mm", spec.spacing_mm);
    let deg = spec.angle_deg;
    if !(deg.is_finite() && deg > 0.0 && deg < 90.0) {
        c.fail("scales.angle_deg", deg, "angle must lie in (0, 90) degrees");
        ok = false;
    }
    if !(spec.friction.is_finite() && spec.friction >= 0.0) {
        c.fail(
            "scales.friction",
            spec.friction,
            "must be a finite number >= 0",
        );
        ok = false;
    }
    if let Some(n) = spec.count {
        ok &= c.count("scales.count", n);
    }
    if !ok {
        return None;
    }
    let angle = deg.to_radians();
    let gap = spec.spacing_mm * angle.sin() - spec.thickness_mm;
    if gap <= 0.0 {
        c.fail(
            "scales.spacing_mm",
            spec.spacing_mm,
            &format!(
                "scales interpenetrate at rest: spacing * sin(angle) - thickness = {gap:.4} mm \
                 must be positive (angle_deg = {deg}, thickness_mm = {})",
                spec.thickness_mm
            ),
        );
        return None;
    }
    let total = spec.exposed_length_mm + spec.embedded_length_mm;
    let width = footprint(total, spec.thickness_mm, angle);
    let bottom = spec.embedded_length_mm * angle.sin() + spec.thickness_mm * angle.cos() / 2.0;
    if bottom >= sub.depth {
        c.fail(
            "scales.embedded_length_mm",
            spec.embedded_length_mm,
            &format!(
                "embedded end reaches {bottom:.3} mm down, below the substrate depth {} mm",
                sub.depth
            ),
        );
        return None;
    }
    let fit = if width <= sub.length {
        ((sub.length - width) / spec.spacing_mm + 1e-9).floor() as usize + 1
    } else {
        0
    };
    let count = spec.count.unwrap_or(fit);
    if count == 0 || count > fit {
        let value = spec
            .count
            .map_or("(default)".to_string(), |n| n.to_string());
        c.fail(
            "scales.count",
            value,
            &format!(
                "scales do not fit on the substrate: {} wholly inside {} mm (one scale spans \
                 {width:.3} mm, spacing {} mm)",
                fit, sub.length, spec.spacing_mm
            ),
        );
        return None;
    }
    let extent = (count - 1) as f64 * spec.spacing_mm + width;
    let left = 0.5 * (sub.length - extent);
    let x0 = left + spec.embedded_length_mm * angle.cos() + spec.thickness_mm * angle.sin() / 2.0;
    Some(ScaleRow {
        exposed: spec.exposed_length_mm,
        embedded: spec.embedded_length_mm,
        thickness: spec.thickness_mm,
        spacing: spec.spacing_mm,
        angle,
        friction: spec.friction,
        exits: (0..count)
            .map(|i| x0 + i as f64 * spec.spacing_mm)
            .collect(),
    })
}

/// physics.md: above the scale tip nearest the middle; unscaled, above the middle.
fn default_indenter_x(scales: Option<&ScaleRow>, length: f64) -> f64 {
    let mid = 0.5 * length;
    match scales {
        None => mid,
        Some(row) => (0..row.exits.len())
            .map(|i| row.tip_x(i))
            .min_by(|a, b| (a - mid).abs().total_cmp(&(b - mid).abs()))
            .unwrap_or(mid),
    }
}

/// What would exhaust memory or not end: too many nodes or rows of `scales.csv`, or steps
/// too short to reach the depth in `max_steps` at the drive speed.
fn check_run_size(scene: &Scene, scales: Option<&ScaleRow>, c: &mut Checker) {
    let (s, sub, ind) = (&scene.solver, &scene.substrate, &scene.indenter);
    if let Some(row) = scales.filter(|_| s.samples <= MAX_SAMPLES) {
        let rows = s.samples.saturating_mul(row.exits.len());
        if rows > MAX_SCALE_ROWS {
            c.fail(
                "solver.samples",
                s.samples,
                &format!(
                    "with {} scales, {rows:.3e} rows of scales.csv, more than {MAX_SCALE_ROWS:e}",
                    row.exits.len()
                ),
            );
        }
    }
    let nodes = sub.length_mm / s.node_spacing_mm;
    if nodes.is_finite() && nodes > MAX_NODES {
        c.fail(
            "solver.node_spacing_mm",
            s.node_spacing_mm,
            &format!("gives {nodes:.3e} nodes over the substrate, more than {MAX_NODES:e}"),
        );
    }
    // Every step is at most dt_s (subdivided, never longer) and, when anything is dynamic,
    // at most dt_max_s; the drive never outruns its speed. So this is a lower bound.
    let longest = match s.dt_s {
        Some(dt) => Some(dt.min(s.dt_max_s)),
        None => scene.scales.is_some().then_some(s.dt_max_s),
    };
    if let Some(dt) = longest {
        let field = match s.dt_s {
            Some(fixed) if fixed <= s.dt_max_s => "solver.dt_s",
            _ => "solver.dt_max_s",
        };
        let steps = ind.depth_mm / (s.drive_speed_mm_s * dt);
        if steps.is_finite() && steps > s.max_steps as f64 {
            c.fail(
                field,
                dt,
                &format!(
                    "reaching the depth at the drive speed takes at least {steps:.3e} steps of \
                     at most {dt:e} s, more than solver.max_steps ({})",
                    s.max_steps
                ),
            );
        }
    }
}

fn check_solver(s: &SolverSpec, c: &mut Checker) {
    c.positive("solver.drive_speed_mm_s", s.drive_speed_mm_s);
    if let Some(dt) = s.dt_s {
        c.positive("solver.dt_s", dt);
    }
    if c.positive("solver.dt_safety", s.dt_safety) && s.dt_safety > 1.0 {
        c.fail(
            "solver.dt_safety",
            s.dt_safety,
            "must be at most 1 (a fraction of the stability limit)",
        );
    }
    c.positive("solver.dt_max_s", s.dt_max_s);
    c.positive("solver.node_spacing_mm", s.node_spacing_mm);
    c.count("solver.solver_iterations", s.solver_iterations);
    c.count("solver.pgs_iterations", s.pgs_iterations);
    c.positive("solver.contact_hz", s.contact_hz);
    if !(s.ramp_mm.is_finite() && s.ramp_mm >= 0.0) {
        c.fail("solver.ramp_mm", s.ramp_mm, "must be a finite number >= 0");
    }
    if let Some(m) = s.mass_scale {
        c.positive("solver.mass_scale", m);
    }
    if !(s.damping_ratio.is_finite() && s.damping_ratio >= 0.0) {
        c.fail(
            "solver.damping_ratio",
            s.damping_ratio,
            "must be a finite number >= 0",
        );
    }
    if !(s.snap_damping_ratio.is_finite() && s.snap_damping_ratio >= s.damping_ratio) {
        c.fail(
            "solver.snap_damping_ratio",
            s.snap_damping_ratio,
            "must be a finite number >= solver.damping_ratio",
        );
    }
    c.positive("solver.regularisation_mm", s.regularisation_mm);
    if !(MIN_SAMPLES..=MAX_SAMPLES).contains(&s.samples) {
        c.fail(
            "solver.samples",
            s.samples,
            &format!(
                "must lie in [{MIN_SAMPLES}, {MAX_SAMPLES}]: curve.csv has a row per sample, and \
                 the NRMSE and F(10 mm) are read from them"
            ),
        );
    }
    if s.max_steps == 0 {
        c.fail("solver.max_steps", s.max_steps, "must be at least 1");
    }
}
