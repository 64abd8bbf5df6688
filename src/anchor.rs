//! The anchor of a scale (physics.md, law 2): a joint at the middle of the embedded length.
//!
//! Rotation: a nonlinear torsional spring T = kappa(theta_T) theta_T, with kappa from eqs. 26-28
//! written in the scale's own rotation: the depth d of eq. 26 is the scale's own tip descent
//! l_r sin(theta_T) (eqs. 24-25), so kappa = 3/2 E l_e^2 h (l_r sin theta_T)^(zeta-1) (l_e/delta)^1.5
//! and a lone scale pushed at its tip follows F = T / l_r (eqs. 23, 26).
//!
//! Translation: the embedded part is a strip of length l_e bonded in the foundation; sinking and
//! lifting are resisted by the foundation's Kao law over its area h l_e, sideways by the same
//! law times `lateral_ratio`. The strip acts at the joint only, so it adds no rotational
//! stiffness of its own (the torsional spring already holds the rotation). The law is the
//! foundation's own K and m: on the shear layer the recalibrated springs, without the layer's
//! dish (softer than the Winkler calibration; README, "Doubts").

use crate::foundation::{KaoLaw, LawCache};
use crate::model::{Model, ScaleRow};
use crate::scene::AnchorKind;

/// A rotation (rad) with its sine and cosine: the step builds them from the poses' own by
/// the angle-difference identities ([`Turn::less`]) instead of calling `sin_cos`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Turn {
    pub angle: f64,
    pub sin: f64,
    pub cos: f64,
}

impl Turn {
    pub fn new(angle: f64) -> Turn {
        let (sin, cos) = angle.sin_cos();
        Turn { angle, sin, cos }
    }

    /// This turn less `other`.
    #[inline]
    pub fn less(self, other: Turn) -> Turn {
        Turn {
            angle: self.angle - other.angle,
            sin: self.sin * other.cos - self.cos * other.sin,
            cos: self.cos * other.cos + self.sin * other.sin,
        }
    }
}

/// The refined law's fitted constant (physics.md allows three, global), calibrated on
/// configurations 2-4 by `squama calibrate`; its horizontal anchor law is derived
/// ([`EDGEWISE_OVER_BROADSIDE`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Refinement {
    /// Fraction of eq. 26's interference stiffness (l_e/delta)^1.5 that acts on the rotation
    /// relative to the neighbours instead of the absolute one: physics.md's premise that a row
    /// turning together does not squeeze the substrate between its embedded parts. Plane-strain
    /// elasticity reverses it for the thesis' end-to-end strips (README, "Model variants";
    /// `docs/strip_coupling.py`), so the law is phenomenological.
    pub relative: f64,
}

/// The refined anchor's horizontal law as a fraction of the vertical one (the literal model's
/// 1 is its most sensitive free choice, physics.md): the stiffness of a thin rigid plate
/// bonded in an incompressible solid pushed along its own plane (edgewise), over that pushed
/// across it (broadside). The embedded part lies nearly flat (theta = 5-10 deg), so sideways
/// is edgewise and sinking is broadside. Incompressible linear elasticity has the equations
/// of Stokes flow (displacement for velocity, shear modulus for viscosity), where a disk of
/// radius a has the drag 16 mu a U broadside and 32/3 mu a U edgewise (Happel & Brenner, Low
/// Reynolds Number Hydrodynamics, 1965): 2/3 (silicone rubbers are nearly incompressible).
/// Derived, not fitted; the plate's shape (a strip, not a disk) and the free surface nearby
/// are left out.
pub const EDGEWISE_OVER_BROADSIDE: f64 = 2.0 / 3.0;

/// `relative` calibrated by `squama calibrate scenes/config-2.toml scenes/config-3.toml
/// scenes/config-4.toml` (README, "Calibration").
pub const REFINEMENT: Refinement = Refinement { relative: 0.4305 };

/// The anchor law shared by every scale of a row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct AnchorLaw {
    /// (l_e / delta)^1.5 of eq. 26.
    interference: f64,
    /// Refinement, or None for the literal law.
    refined: Option<Refinement>,
    /// Refined law: tip descent (mm) past which kappa stops growing like d^(zeta - 1), the
    /// descent at which the first scale's tip, lying over its neighbour's parallel face,
    /// closes the gap delta sin(theta) - t between them: the first regime ends there, and eq.
    /// 26 was fitted only inside it. Derived from the geometry, not fitted. The same |d| caps
    /// a turn tip up: it bounds the turns eq. 26 was fitted over, not a contact (tip up, a
    /// scale meets its other neighbour later).
    d_cap: f64,
    /// kappa at the cap, base d_cap^(zeta - 1).
    kappa_cap: f64,
    /// l_r (mm).
    rotational_length: f64,
    /// zeta of eq. 12.
    zeta: f64,
    /// kappa(d) = 3/2 E l_e^2 h d^(zeta - 1) as a power law (no regularisation: d > 0 where used).
    kappa_law: KaoLaw,
    /// Area of the bonded strip h l_e (mm^2).
    strip_area: f64,
    law: KaoLaw,
    lateral_ratio: f64,
}

impl AnchorLaw {
    pub fn new(model: &Model, row: &ScaleRow) -> AnchorLaw {
        let e = model.material.e_mpa;
        let h = model.substrate.width;
        let base = 1.5 * e * row.embedded.powi(2) * h;
        let d_cap = row.gap();
        AnchorLaw {
            interference: (row.embedded / row.spacing).powf(1.5),
            refined: match model.anchor.kind {
                AnchorKind::Literal => None,
                AnchorKind::Refined => Some(model.anchor.refinement),
            },
            d_cap,
            kappa_cap: base * d_cap.powf(model.material.zeta - 1.0),
            rotational_length: row.rotational_length(),
            zeta: model.material.zeta,
            kappa_law: KaoLaw::new(base, model.material.zeta - 1.0, f64::MIN_POSITIVE),
            strip_area: h * row.embedded,
            law: model.foundation.law,
            lateral_ratio: match model.anchor.kind {
                AnchorKind::Literal => model.anchor.lateral_ratio,
                AnchorKind::Refined => EDGEWISE_OVER_BROADSIDE,
            },
        }
    }

    /// kappa(theta) theta / factor and its tangent, for the unit stiffness 3/2 E l_e^2 h
    /// d^(zeta - 1) with d = l_r sin|theta| (capped at `d_cap` when `capped`), evaluated
    /// exactly.
    fn spring(&self, theta: f64, capped: bool) -> (f64, f64) {
        self.spring_at(Turn::new(theta), capped, &mut LawCache::default())
    }

    /// [`Self::spring`] at a turn whose sine and cosine are known, kappa extended from the
    /// cache's last exact evaluation within 1% of its d (error under 1e-9 of kappa for
    /// zeta in (1, 4), a few 1e-9 for zeta down to 1/2: the bound of the shear layer's nodes,
    /// m = zeta - 1).
    #[inline]
    fn spring_at(&self, turn: Turn, capped: bool, cache: &mut LawCache) -> (f64, f64) {
        let theta = turn.angle;
        // sin and cos of |theta| up to a quarter turn.
        let (a, sin, cos) = if theta.abs() < std::f64::consts::FRAC_PI_2 {
            (theta.abs(), turn.sin.abs(), turn.cos)
        } else {
            (std::f64::consts::FRAC_PI_2, 1.0, 0.0)
        };
        if a == 0.0 {
            return (0.0, 0.0);
        }
        let d = self.rotational_length * sin;
        if capped && d >= self.d_cap {
            return (self.kappa_cap * theta, self.kappa_cap);
        }
        let kappa = cache.bonded_and_tangent(&self.kappa_law, d).0;
        // d/dtheta [kappa(theta) theta] = kappa (1 + (zeta - 1) theta cot(theta)). Near zero
        // by its series: a turn from the angle-difference identities has a sine with an
        // absolute error of round-off, which a tiny angle divided by it would blow up.
        let theta_cot = if a < 1e-4 {
            1.0 - a * a / 3.0
        } else {
            a * cos / sin
        };
        let tangent = kappa * (1.0 + (self.zeta - 1.0) * theta_cot);
        (kappa * theta, tangent)
    }

    /// Restoring torque (N mm) and its tangent dT/dtheta (N mm / rad) of a scale turned by
    /// `theta` (rad, positive when the tip goes down) while its neighbours stand still: the
    /// law of eq. 26. Odd in theta.
    #[inline]
    pub fn torque(&self, theta: f64) -> (f64, f64) {
        self.torque_at(Turn::new(theta), &mut LawCache::default())
    }

    /// [`Self::torque`] as the step evaluates it (`spring_at`).
    #[inline]
    fn torque_at(&self, turn: Turn, cache: &mut LawCache) -> (f64, f64) {
        let (t, k) = self.spring_at(turn, false, cache);
        (self.interference * t, self.interference * k)
    }

    /// True when the torsion couples neighbouring scales.
    pub fn coupled(&self) -> bool {
        self.refined.is_some_and(|r| r.relative != 0.0)
    }

    /// Restoring torque and tangent on a scale at rotation `theta`, from the torsion of the
    /// pairs it forms with its left and right neighbours (None at the ends of the row), each
    /// [`Self::pair_torsion`] of the left scale's rotation less the right one's, so that a
    /// pair's is evaluated once for both. Literal: eq. 26 on the absolute rotation. Refined: a
    /// fraction `relative` of the interference acts on each relative rotation (half per
    /// neighbour, so a lone turning scale between two still ones keeps eq. 26 up to the cap).
    #[inline]
    pub fn torsion(
        &self,
        (turn, cache): (Turn, &mut LawCache),
        left_pair: Option<(f64, f64)>,
        right_pair: Option<(f64, f64)>,
    ) -> (f64, f64) {
        let (mut torque, mut tangent) = self.own_torsion_at(turn, cache);
        // The pair is odd in the relative turn: the right scale of a pair feels its opposite.
        if let Some((t, k)) = left_pair {
            torque -= t;
            tangent += k;
        }
        if let Some((t, k)) = right_pair {
            torque += t;
            tangent += k;
        }
        (torque, tangent)
    }

    /// The part of [`Self::torsion`] on the scale's own rotation.
    pub fn own_torsion(&self, theta: f64) -> (f64, f64) {
        self.own_torsion_at(Turn::new(theta), &mut LawCache::default())
    }

    /// [`Self::own_torsion`] as the step evaluates it (`spring_at`).
    #[inline]
    pub fn own_torsion_at(&self, turn: Turn, cache: &mut LawCache) -> (f64, f64) {
        let Some(r) = self.refined else {
            return self.torque_at(turn, cache);
        };
        let (t, k) = self.spring_at(turn, true, cache);
        let own = (1.0 - r.relative) * self.interference;
        (own * t, own * k)
    }

    /// The part of [`Self::torsion`] on the rotation `relative` to one neighbour (odd in it:
    /// the neighbour feels the opposite torque); zero for the literal law.
    pub fn pair_torsion(&self, relative: f64) -> (f64, f64) {
        self.pair_torsion_at(Turn::new(relative), &mut LawCache::default())
    }

    /// [`Self::pair_torsion`] as the step evaluates it (`spring_at`).
    #[inline]
    pub fn pair_torsion_at(&self, turn: Turn, cache: &mut LawCache) -> (f64, f64) {
        let Some(r) = self.refined else {
            return (0.0, 0.0);
        };
        let (t, k) = self.spring_at(turn, true, cache);
        let pair = 0.5 * r.relative * self.interference;
        (pair * t, pair * k)
    }

    /// Vertical restoring force (N, positive up) and tangent (N/mm) for an anchor displacement
    /// `u` (mm, positive up).
    #[inline]
    pub fn vertical(&self, u: f64) -> (f64, f64) {
        self.strip_force(self.law.bonded_and_tangent(u))
    }

    /// The strip's restoring force and tangent from the law's pressure and tangent there.
    #[inline]
    fn strip_force(&self, (p, t): (f64, f64)) -> (f64, f64) {
        (-self.strip_area * p, self.strip_area * t)
    }

    /// Horizontal restoring force (N) and tangent (N/mm) for a displacement `u` (mm).
    #[inline]
    pub fn horizontal(&self, u: f64) -> (f64, f64) {
        let (f, k) = self.vertical(u);
        (self.lateral_ratio * f, self.lateral_ratio * k)
    }

    /// [`Self::horizontal`] at ux and [`Self::vertical`] at uy, the law extended from its last
    /// exact evaluation at each ([`LawCache`]): the step's path.
    #[inline]
    pub fn strip(&self, ux: f64, uy: f64, cache: &mut [LawCache; 2]) -> [(f64, f64); 2] {
        let (fx, kx) = self.strip_force(cache[0].bonded_and_tangent(&self.law, ux));
        [
            (self.lateral_ratio * fx, self.lateral_ratio * kx),
            self.strip_force(cache[1].bonded_and_tangent(&self.law, uy)),
        ]
    }

    /// Energy stored in the torsional spring of a lone turning scale (N mm), by Simpson's rule.
    pub fn torsion_energy(&self, theta: f64) -> f64 {
        integrate(|t| self.torque(t).0, theta)
    }

    /// Energy stored in the torsion of a whole row at these rotations (N mm): the potential
    /// whose derivatives are the torques of [`Self::torsion`].
    pub fn row_torsion_energy(&self, rotations: &[f64]) -> f64 {
        let Some(r) = self.refined else {
            return rotations.iter().map(|&t| self.torsion_energy(t)).sum();
        };
        let own = (1.0 - r.relative) * self.interference;
        let pair = 0.5 * r.relative * self.interference;
        let u = |t: f64| integrate(|s| self.spring(s, true).0, t);
        let mut e: f64 = rotations.iter().map(|&t| own * u(t)).sum();
        for w in rotations.windows(2) {
            e += pair * u(w[0] - w[1]);
        }
        e
    }

    /// Energy stored in the bonded strip at displacement (ux, uy) (N mm).
    pub fn strip_energy(&self, ux: f64, uy: f64) -> f64 {
        -integrate(|u| self.vertical(u).0, uy) - integrate(|u| self.horizontal(u).0, ux)
    }
}

/// int_0^x f, by Simpson's rule on 64 intervals (f is smooth away from 0 and bounded).
fn integrate(f: impl Fn(f64) -> f64, x: f64) -> f64 {
    const N: usize = 64;
    let h = x / N as f64;
    let mut s = f(0.0) + f(x);
    for i in 1..N {
        s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    s * h / 3.0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::closed_form::ClosedForm;
    use crate::model::Model;
    use crate::scene::Scene;

    fn config(name: &str) -> Model {
        let path = format!("{}/scenes/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        let text = std::fs::read_to_string(&path).unwrap();
        Model::compile(&Scene::parse(&text, path.as_ref()).unwrap()).unwrap()
    }

    fn config3() -> Model {
        config("config-3")
    }

    #[test]
    fn the_cap_is_where_the_turning_tip_meets_its_neighbours_face() {
        // Turn a scale rigidly about its anchor, tip down, until its tip's lower corner reaches
        // the next scale's top face at rest: where the first regime ends for a scale that turns
        // without sinking. The tip descent l_r sin(phi) there is where kappa stops growing, to
        // the (t/2)(1 - cos phi) the corner's offset from the centre line adds (under 1e-3 in
        // these rows). A cap where the turning scale would meet its neighbour's exit point, l_r /
        // (delta + l_e/2) times the gap, lies 1.15-2.02 times further in these rows.
        use crate::scale::{Pose, ScaleShape};
        for name in [
            "config-2", "config-3", "config-4", "config-5", "config-8", "config-9",
        ] {
            let m = config(name);
            let row = m.scales.as_ref().unwrap();
            let law = AnchorLaw::new(&m, row);
            let shape = ScaleShape::new(row, m.substrate.width, 1.0);
            let (turning, next) = (shape.rest_pose(row, 0), shape.rest_pose(row, 1));
            let pivot = turning.apply(shape.anchor_x, 0.0);
            let [_, _, top_end, top_start] = shape.corners(next);
            let normal = (-row.angle.sin(), row.angle.cos());
            let clearance = |phi: f64| {
                let (s, c) = (-phi).sin_cos();
                let (dx, dy) = (turning.x - pivot.0, turning.y - pivot.1);
                let centre = (pivot.0 + c * dx - s * dy, pivot.1 + s * dx + c * dy);
                let corner = shape.corners(Pose::new(centre.0, centre.1, row.angle - phi))[1];
                let along = (corner.0 - top_start.0, corner.1 - top_start.1);
                (along.0 * normal.0 + along.1 * normal.1, corner)
            };
            let (mut lo, mut hi) = (0.0, 0.5);
            for _ in 0..60 {
                let mid = 0.5 * (lo + hi);
                if clearance(mid).0 > 0.0 {
                    lo = mid;
                } else {
                    hi = mid;
                }
            }
            // The corner lands on the face itself, not past its end.
            let corner = clearance(lo).1;
            assert!(corner.0 > top_start.0 && corner.0 < top_end.0, "{name}");
            let descent = row.rotational_length() * lo.sin();
            assert!(
                (law.d_cap / descent - 1.0).abs() < 1e-3,
                "{name}: {} vs {descent}",
                law.d_cap
            );
            let exit_point =
                row.gap() * row.rotational_length() / (row.spacing + row.embedded / 2.0);
            assert!(exit_point / descent > 1.05, "{name}");
        }
    }

    #[test]
    fn torque_over_lever_is_eq_26() {
        let m = config3();
        let row = m.scales.as_ref().unwrap();
        let law = AnchorLaw::new(&m, row);
        let ClosedForm::Scaled(cf) = ClosedForm::of(&m) else {
            panic!()
        };
        for &d in &[0.2, 1.0, 1.7] {
            let theta = (d / row.rotational_length()).asin();
            let f = law.torque(theta).0 / row.rotational_length();
            assert!((f - cf.first_regime(d)).abs() < 1e-9 * f, "{f}");
        }
    }

    #[test]
    fn a_tiny_turn_from_the_identities_has_a_small_tangent() {
        // A pose's angle (rapier's atan2) and its sine and cosine (its unit complex number)
        // are rounded apart: a scale at rest can read a turn of 2e-15 rad whose sine is zero
        // to round-off. The tangent must stay below that of a larger exact turn (kappa grows
        // with the turn for zeta > 1).
        let m = config3();
        let law = AnchorLaw::new(&m, m.scales.as_ref().unwrap());
        let pose = Turn {
            angle: 0.3 + 2e-15,
            ..Turn::new(0.3)
        };
        let tiny = pose.less(Turn::new(0.3));
        let (_, k_tiny) = law.own_torsion_at(tiny, &mut LawCache::default());
        let (_, k_small) = law.own_torsion(1e-6);
        assert!(
            k_tiny.is_finite() && k_tiny <= k_small,
            "{k_tiny} vs {k_small}"
        );
    }

    #[test]
    fn tangents_match_finite_differences() {
        let m = config3();
        let law = AnchorLaw::new(&m, m.scales.as_ref().unwrap());
        for &t in &[0.01, 0.1, -0.05] {
            let h = 1e-7;
            let fd = (law.torque(t + h).0 - law.torque(t - h).0) / (2.0 * h);
            assert!((fd - law.torque(t).1).abs() < 1e-5 * fd.abs());
        }
        for &u in &[0.5, -0.3, 2.0] {
            let h = 1e-7;
            let fd = (law.vertical(u + h).0 - law.vertical(u - h).0) / (2.0 * h);
            assert!((fd + law.vertical(u).1).abs() < 1e-5 * fd.abs());
        }
    }

    #[test]
    fn turns_by_identities_match_sin_cos() {
        for (a, b) in [(0.3, 0.1), (-0.2, 0.25), (1.4, -0.3), (1e-3, 1e-3 + 1e-9)] {
            let t = Turn::new(a).less(Turn::new(b));
            let exact = Turn::new(a - b);
            assert_eq!(t.angle, exact.angle);
            assert!((t.sin - exact.sin).abs() < 1e-15 && (t.cos - exact.cos).abs() < 1e-15);
        }
    }

    #[test]
    fn the_steps_cached_laws_follow_the_exact_ones() {
        // The step's path: kappa and the strips extended from their last exact evaluation,
        // the turn's sine and cosine by identities. A slow drift (steps of 0.1 to 0.5% of
        // the value), through zero, past the refined law's cap and back: within 2e-9 of the
        // exact law (the extension's bound is 1e-9 of the value, round-off aside; the
        // tangent's 1e-5). Without the polynomial's cubic term this fails.
        for kind in [AnchorKind::Literal, AnchorKind::Refined] {
            let mut m = config3();
            m.anchor.kind = kind;
            let law = AnchorLaw::new(&m, m.scales.as_ref().unwrap());
            let (mut own, mut pair, mut strip) = (
                LawCache::default(),
                LawCache::default(),
                [LawCache::default(); 2],
            );
            let rest = Turn::new(0.2);
            let mut worst: f64 = 0.0;
            let close = |a: (f64, f64), b: (f64, f64)| {
                let e0 = (a.0 - b.0).abs() / b.0.abs().max(1e-12);
                let e1 = (a.1 - b.1).abs() / b.1.abs().max(1e-12);
                (e0, e1)
            };
            for k in 0..4000 {
                let s = k as f64 / 4000.0;
                // The scale's angle goes from rest to 0.45 rad below it and back; the
                // strip's displacement through zero.
                let angle = 0.2 - 0.45 * (std::f64::consts::PI * s).sin();
                let theta = 0.2 - angle;
                let turn = rest.less(Turn::new(angle));
                let (e0, e1) = close(law.own_torsion_at(turn, &mut own), law.own_torsion(theta));
                worst = worst.max(e0);
                assert!(e1 < 1e-5, "{kind:?} tangent at {theta}: {e1}");
                let rel = turn.less(Turn::new(0.5 * theta));
                let (e0, _) = close(
                    law.pair_torsion_at(rel, &mut pair),
                    law.pair_torsion(0.5 * theta),
                );
                worst = worst.max(e0);
                let u = 0.8 * (2.0 * std::f64::consts::PI * s).sin();
                let [h, v] = law.strip(0.3 * u, u, &mut strip);
                worst = worst.max(close(h, law.horizontal(0.3 * u)).0);
                worst = worst.max(close(v, law.vertical(u)).0);
            }
            assert!(worst < 2e-9, "{kind:?}: {worst}");
        }
    }

    #[test]
    fn the_step_couples_neighbours_whenever_the_pair_torsion_acts() {
        // The step adds the pair torsion only where `coupled` says so; a negative fraction
        // (the elastic sign, README) must not drop it while stiffening the own turn.
        for relative in [-0.26, 0.0, REFINEMENT.relative] {
            let mut m = config3();
            m.anchor.refinement = Refinement { relative };
            let law = AnchorLaw::new(&m, m.scales.as_ref().unwrap());
            assert_eq!(law.coupled(), law.pair_torsion(0.1).0 != 0.0, "{relative}");
        }
    }

    /// The energy balance reads the anchors' energy from these potentials while the step
    /// applies the torques and forces: they must be its gradient, for both laws, the
    /// refined one's pair coupling included.
    #[test]
    fn the_row_and_strip_energies_have_the_applied_loads_as_gradient() {
        let rotations = [0.02, 0.09, -0.03, 0.01, 0.0];
        for relative in [None, Some(REFINEMENT.relative)] {
            let mut m = config3();
            if let Some(relative) = relative {
                m.anchor.refinement = Refinement { relative };
            } else {
                m.anchor.kind = AnchorKind::Literal;
            }
            let law = AnchorLaw::new(&m, m.scales.as_ref().unwrap());
            let n = rotations.len();
            for i in 0..n {
                let pair = |a: usize| law.pair_torsion(rotations[a] - rotations[a + 1]);
                let (torque, _) = law.torsion(
                    (Turn::new(rotations[i]), &mut LawCache::default()),
                    (i > 0).then(|| pair(i - 1)),
                    (i + 1 < n).then(|| pair(i)),
                );
                let h = 1e-6;
                let at = |d: f64| {
                    let mut r = rotations;
                    r[i] += d;
                    law.row_torsion_energy(&r)
                };
                let de = (at(h) - at(-h)) / (2.0 * h);
                assert!(
                    (torque - de).abs() < 1e-3 * torque.abs() + 1e-6,
                    "{relative:?} scale {i}: torque {torque} against dE {de}"
                );
            }
            let (ux, uy, h) = (0.3, -0.7, 1e-6);
            let dex = (law.strip_energy(ux + h, uy) - law.strip_energy(ux - h, uy)) / (2.0 * h);
            let dey = (law.strip_energy(ux, uy + h) - law.strip_energy(ux, uy - h)) / (2.0 * h);
            let (fx, fy) = (law.horizontal(ux).0, law.vertical(uy).0);
            assert!((fx + dex).abs() < 1e-3 * fx.abs(), "{fx} against -dE {dex}");
            assert!((fy + dey).abs() < 1e-3 * fy.abs(), "{fy} against -dE {dey}");
        }
    }

    #[test]
    fn energies_are_positive_and_even() {
        let m = config3();
        let law = AnchorLaw::new(&m, m.scales.as_ref().unwrap());
        assert!(law.torsion_energy(0.05) > 0.0);
        assert!((law.torsion_energy(0.05) - law.torsion_energy(-0.05)).abs() < 1e-12);
        assert!(law.strip_energy(0.2, -0.4) > 0.0);
    }
}
