//! The thesis' closed-form contact model, equation by equation.
//!
//! For checks and reports only: the stepping never calls into this module (physics.md).
//! Units are the thesis' own (mm, N, MPa); eqs. 19, 26, 33 and 34 are empirical fits that hold
//! only in these units.

use crate::model::Model;

/// Effective modulus of two elastic bodies, eq. 3: 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2.
/// An infinite modulus is a rigid body.
pub fn effective_modulus(e1: f64, nu1: f64, e2: f64, nu2: f64) -> f64 {
    1.0 / ((1.0 - nu1 * nu1) / e1 + (1.0 - nu2 * nu2) / e2)
}

/// Effective radius of two cylinders, eq. 4: 1/R = 1/R1 + 1/R2 (R2 infinite: a half-space).
pub fn effective_radius(r1: f64, r2: f64) -> f64 {
    1.0 / (1.0 / r1 + 1.0 / r2)
}

/// Hertz half width of the contact of parallel cylinders, eq. 2: a = sqrt(4 F R / (pi h E*)).
pub fn hertz_half_width(force: f64, radius: f64, width: f64, e_star: f64) -> f64 {
    (4.0 * force * radius / (std::f64::consts::PI * width * e_star)).sqrt()
}

/// Indentation of a cylinder on a half-space from its contact half width, eq. 5: d = a^2 / R.
pub fn hertz_depth(half_width: f64, radius: f64) -> f64 {
    half_width * half_width / radius
}

/// Linear Hertz force of a cylinder on a half-space, eq. 6: F = (pi / 4) E* h d.
pub fn hertz_force(e_star: f64, width: f64, depth: f64) -> f64 {
    std::f64::consts::FRAC_PI_4 * e_star * width * depth
}

/// Kao's law for a cylinder, eq. 10: F = C a^(1/n + 1).
pub fn kao_force_from_width(c: f64, n: f64, half_width: f64) -> f64 {
    c * half_width.powf(1.0 / n + 1.0)
}

/// Kao's law for a cylinder, eqs. 11 and 13: F = C_d d^zeta.
pub fn kao_force(c_d: f64, zeta: f64, d: f64) -> f64 {
    c_d * d.max(0.0).powf(zeta)
}

/// Contact stiffness as a function of depth, eq. 16: k = C_d zeta d^(zeta - 1).
pub fn kao_stiffness_d(c_d: f64, zeta: f64, d: f64) -> f64 {
    c_d * zeta * d.powf(zeta - 1.0)
}

/// Contact stiffness as a function of force, eq. 17: k = C_d^(1/zeta) zeta F^((zeta - 1)/zeta).
pub fn kao_stiffness_f(c_d: f64, zeta: f64, force: f64) -> f64 {
    c_d.powf(1.0 / zeta) * zeta * force.powf((zeta - 1.0) / zeta)
}

/// Contact stiffness from force and depth, eq. 18: k = zeta F / d.
pub fn kao_stiffness_fd(zeta: f64, force: f64, d: f64) -> f64 {
    zeta * force / d
}

/// Geometry and material of a scaled sample, as the closed form needs them.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaledSample {
    /// E (MPa).
    pub e_mpa: f64,
    /// C_d of eq. 13 for this sample's width h.
    pub c_d: f64,
    /// zeta of eq. 12.
    pub zeta: f64,
    /// Sample width h (mm).
    pub width: f64,
    /// Exposed length l_s (mm).
    pub exposed: f64,
    /// Embedded length l_e (mm).
    pub embedded: f64,
    /// Thickness t (mm).
    pub thickness: f64,
    /// Spacing delta (mm).
    pub spacing: f64,
    /// Angle theta (rad).
    pub angle: f64,
}

impl ScaledSample {
    /// L_s = l_s + l_e.
    pub fn total_length(&self) -> f64 {
        self.exposed + self.embedded
    }

    /// eta = l_s / delta, eq. 1.
    pub fn eta(&self) -> f64 {
        self.exposed / self.spacing
    }

    /// Rotational length l_r = l_s + l_e / 2, eq. 24.
    pub fn rotational_length(&self) -> f64 {
        self.exposed + self.embedded / 2.0
    }

    /// End of the first regime, eq. 19: d_r1 = 11/20 (L_s / l_s)^0.7 (delta - t) sin(theta).
    pub fn d_r1(&self) -> f64 {
        0.55 * (self.total_length() / self.exposed).powf(0.7)
            * (self.spacing - self.thickness)
            * self.angle.sin()
    }

    /// Scale rotation for a tip descent d, eq. 25: theta_T = asin(d / l_r).
    /// The argument is clamped to 1 for descents beyond l_r, where the formula has no meaning.
    pub fn rotation(&self, d: f64) -> f64 {
        (d / self.rotational_length()).clamp(-1.0, 1.0).asin()
    }

    /// Torsional stiffness of the first regime, eqs. 22-28 with eq. 26:
    /// kappa(d) = 3/2 E l_e^2 h d^(zeta - 1) (l_e / delta)^1.5, so that T = kappa theta_T and
    /// F = T / l_r (eq. 23).
    pub fn kappa(&self, d: f64) -> f64 {
        1.5 * self.e_mpa
            * self.embedded.powi(2)
            * self.width
            * d.max(0.0).powf(self.zeta - 1.0)
            * (self.embedded / self.spacing).powf(1.5)
    }

    /// First-regime force, eq. 26:
    /// F_r1 = 3/2 (1/l_r) E l_e^2 h d^(zeta-1) (l_e/delta)^1.5 asin(d / l_r).
    pub fn first_regime(&self, d: f64) -> f64 {
        self.kappa(d) * self.rotation(d) / self.rotational_length()
    }

    /// Stiffening term, eq. 33: phi = 2/5 eta^(1/2) d.
    pub fn phi(&self, d: f64) -> f64 {
        0.4 * self.eta().sqrt() * d
    }

    /// Second-regime force, eqs. 31 and 34: F_s = C_d (2/5 eta^(1/2))^(zeta-1) d^(2 zeta - 1).
    pub fn second_regime(&self, d: f64) -> f64 {
        self.c_d
            * (0.4 * self.eta().sqrt()).powf(self.zeta - 1.0)
            * d.max(0.0).powf(2.0 * self.zeta - 1.0)
    }

    /// Full two-regime model, eqs. 35 and 36; returns the force and the regime (1 or 2).
    pub fn force(&self, d: f64) -> (f64, u8) {
        let d_r1 = self.d_r1();
        if d <= d_r1 {
            (self.first_regime(d), 1)
        } else {
            (self.first_regime(d_r1) + self.second_regime(d - d_r1), 2)
        }
    }
}

/// The closed-form curve that belongs to a scene.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum ClosedForm {
    /// Unscaled substrate: Kao's law, eq. 13.
    Unscaled { c_d: f64, zeta: f64 },
    /// Scaled substrate: eq. 36.
    Scaled(ScaledSample),
}

impl ClosedForm {
    pub fn of(model: &Model) -> ClosedForm {
        let m = &model.material;
        // Eq. 13 holds for the thesis' width; the force on another width scales with it.
        let c_d = m.c_d * model.width_scale;
        match &model.scales {
            None => ClosedForm::Unscaled { c_d, zeta: m.zeta },
            Some(s) => ClosedForm::Scaled(ScaledSample {
                e_mpa: m.e_mpa,
                c_d,
                zeta: m.zeta,
                width: model.substrate.width,
                exposed: s.exposed,
                embedded: s.embedded,
                thickness: s.thickness,
                spacing: s.spacing,
                angle: s.angle,
            }),
        }
    }

    /// Force (N) at indentation d (mm) and its regime: 0 unscaled, 1 or 2 scaled.
    pub fn force(&self, d: f64) -> (f64, u8) {
        match self {
            ClosedForm::Unscaled { c_d, zeta } => (kao_force(*c_d, *zeta, d), 0),
            ClosedForm::Scaled(s) => s.force(d),
        }
    }

    /// End of the first regime, eq. 19 (none when unscaled).
    pub fn d_r1(&self) -> Option<f64> {
        match self {
            ClosedForm::Unscaled { .. } => None,
            ClosedForm::Scaled(s) => Some(s.d_r1()),
        }
    }

    /// `points` samples from d = 0 to `depth`, both included.
    pub fn curve(&self, depth: f64, points: usize) -> Vec<(f64, f64, u8)> {
        let n = points.max(2);
        (0..n)
            .map(|i| {
                let d = depth * i as f64 / (n - 1) as f64;
                let (f, r) = self.force(d);
                (d, f, r)
            })
            .collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn config3() -> ScaledSample {
        ScaledSample {
            e_mpa: 0.34,
            c_d: 5.813,
            zeta: 1.3,
            width: 25.0,
            exposed: 24.0,
            embedded: 11.0,
            thickness: 1.0,
            spacing: 15.0,
            angle: 10f64.to_radians(),
        }
    }

    fn close(a: f64, b: f64, rel: f64) -> bool {
        (a - b).abs() <= rel * b.abs()
    }

    #[test]
    fn configuration_3_by_hand() {
        let s = config3();
        // Hand values: (35/24)^0.7 = 1.302..., 0.55 * 1.302 * 14 * sin 10 deg.
        let by_hand = 0.55 * (35.0f64 / 24.0).powf(0.7) * 14.0 * 0.173_648_177_666_930_35;
        assert!(close(s.d_r1(), by_hand, 1e-12));
        assert!(close(s.d_r1(), 1.741, 5e-4));
        assert!(close(s.force(5.0).0, 33.66, 5e-4));
        assert!(close(s.force(10.0).0, 141.19, 5e-4));
        assert_eq!(s.force(1.0).1, 1);
        assert_eq!(s.force(2.0).1, 2);
        assert!(close(s.eta(), 1.6, 1e-12));
        assert!(close(s.rotational_length(), 29.5, 1e-12));
    }

    #[test]
    fn first_regime_by_hand() {
        let s = config3();
        // At 1.5 mm, below d_r1 = 1.74 mm, where d^(zeta - 1) = 1.5^0.3 tests the exponent.
        let d: f64 = 1.5;
        let hand = 1.5 / 29.5
            * 0.34
            * 121.0
            * 25.0
            * 1.5f64.powf(0.3)
            * (11.0f64 / 15.0).powf(1.5)
            * (1.5f64 / 29.5).asin();
        assert!(close(s.first_regime(d), hand, 1e-12));
    }

    #[test]
    fn model_is_continuous_at_d_r1() {
        let s = config3();
        let d = s.d_r1();
        let below = s.force(d).0;
        let above = s.force(d + 1e-9).0;
        assert!((above - below).abs() < 1e-4);
    }

    #[test]
    fn unscaled_kao_at_10mm() {
        let c = ClosedForm::Unscaled {
            c_d: 5.813,
            zeta: 1.3,
        };
        assert!(close(c.force(10.0).0, 115.98, 5e-4));
        assert_eq!(c.force(10.0).1, 0);
        assert_eq!(c.d_r1(), None);
    }

    #[test]
    fn three_stiffness_forms_agree() {
        for &(c_d, zeta) in &[(5.813, 1.3), (2.58, 1.3), (7.15, (1.676) / (2.0 * 0.676))] {
            for &d in &[0.1, 1.0, 5.0, 15.0] {
                let f = kao_force(c_d, zeta, d);
                let k16 = kao_stiffness_d(c_d, zeta, d);
                let k17 = kao_stiffness_f(c_d, zeta, f);
                let k18 = kao_stiffness_fd(zeta, f, d);
                assert!(close(k17, k16, 1e-12) && close(k18, k16, 1e-12));
                // And k is the derivative of eq. 13.
                let h = 1e-6 * d;
                let fd = (kao_force(c_d, zeta, d + h) - kao_force(c_d, zeta, d - h)) / (2.0 * h);
                assert!(close(fd, k16, 1e-6));
            }
        }
    }

    #[test]
    fn kao_from_width_matches_depth_form() {
        // Eq. 11 follows from eq. 10 with eq. 5 (a^2 = R d): C_d = C R^((n+1)/(2n)).
        let (c, n, r) = (0.7, 0.625, 25.0);
        let d: f64 = 3.0;
        let a = (r * d).sqrt();
        let c_d = c * r.powf(zeta_of(n));
        assert!(close(
            kao_force_from_width(c, n, a),
            kao_force(c_d, zeta_of(n), d),
            1e-12
        ));
    }

    fn zeta_of(n: f64) -> f64 {
        (n + 1.0) / (2.0 * n)
    }

    #[test]
    fn hertz_relations() {
        // Rigid cylinder on an incompressible half-space: E* = E / (1 - 0.25).
        let e_star = effective_modulus(0.34, 0.5, f64::INFINITY, 0.3);
        assert!(close(e_star, 0.34 / 0.75, 1e-12));
        assert!(close(effective_radius(25.0, f64::INFINITY), 25.0, 1e-12));
        assert!(close(effective_radius(20.0, 20.0), 10.0, 1e-12));
        let f = 10.0;
        let a = hertz_half_width(f, 25.0, 25.0, e_star);
        let hand = (4.0 * 10.0 * 25.0 / (std::f64::consts::PI * 25.0 * e_star)).sqrt();
        assert!(close(a, hand, 1e-12));
        assert!(close(hertz_depth(a, 25.0), a * a / 25.0, 1e-12));
        assert!(close(
            hertz_force(e_star, 25.0, 2.0),
            std::f64::consts::PI / 4.0 * e_star * 50.0,
            1e-12
        ));
    }
}
