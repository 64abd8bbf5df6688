//! The Kao law of one node, p = K w^m (physics.md, law 1), regularised near zero deflection,
//! and its cached evaluation at an argument that moves little from call to call.

/// p = K w^m for w >= w_reg, linear below (the layer that keeps dp/dw finite at w = 0 for
/// m < 1). One-sided in [`KaoLaw::pressure`], two-sided (bonded) in [`KaoLaw::bonded`].
/// Built by [`KaoLaw::new`], which evaluates the powers of w_reg once.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct KaoLaw {
    /// K (MPa / mm^m).
    pub k: f64,
    /// m (dimensionless).
    pub m: f64,
    /// Regularisation layer thickness (mm).
    pub w_reg: f64,
    /// K w_reg^(m-1): the slope of the linear layer (MPa/mm).
    reg_slope: f64,
    /// Energy per area at w_reg less K w_reg^(m+1) / (m+1) (N mm / mm^2).
    reg_energy: f64,
}

impl KaoLaw {
    pub fn new(k: f64, m: f64, w_reg: f64) -> KaoLaw {
        let reg_slope = k * w_reg.powf(m - 1.0);
        let top = k * w_reg.powf(m + 1.0);
        KaoLaw {
            k,
            m,
            w_reg,
            reg_slope,
            reg_energy: 0.5 * top - top / (m + 1.0),
        }
    }

    /// Pressure (MPa) of a node pushed down by w (mm); no tension.
    #[inline]
    pub fn pressure(&self, w: f64) -> f64 {
        if w <= 0.0 {
            0.0
        } else if w < self.w_reg {
            self.reg_slope * w
        } else {
            self.k * w.powf(self.m)
        }
    }

    /// Tangent dp/dw (MPa/mm), bounded thanks to the regularisation layer.
    #[inline]
    pub fn tangent(&self, w: f64) -> f64 {
        let w = w.abs();
        if w < self.w_reg {
            self.reg_slope
        } else {
            self.m * self.k * w.powf(self.m - 1.0)
        }
    }

    /// Pressure and tangent together, with one power evaluation (the step's hot path).
    #[inline]
    pub fn pressure_and_tangent(&self, w: f64) -> (f64, f64) {
        if w <= 0.0 {
            (0.0, self.reg_slope)
        } else if w < self.w_reg {
            (self.reg_slope * w, self.reg_slope)
        } else {
            let p = self.k * w.powf(self.m);
            (p, self.m * p / w)
        }
    }

    /// Tangent at w from the pressure p already evaluated there (no power evaluation).
    #[inline]
    pub fn tangent_from(&self, w: f64, p: f64) -> f64 {
        let w = w.abs();
        if w < self.w_reg {
            self.reg_slope
        } else {
            self.m * p.abs() / w
        }
    }

    /// Bonded pressure and tangent together (odd pressure, even tangent).
    #[inline]
    pub fn bonded_and_tangent(&self, w: f64) -> (f64, f64) {
        let (p, t) = self.pressure_and_tangent(w.abs());
        (p.copysign(w), t)
    }

    /// Energy per unit area (N mm / mm^2) stored at deflection |w|, int_0^|w| p, from the
    /// pressure p already evaluated at |w| (no power evaluation): K w^(m+1) / (m+1) = w p /
    /// (m+1) above the layer.
    #[inline]
    pub fn energy_from(&self, w: f64, p: f64) -> f64 {
        let (w, p) = (w.abs(), p.abs());
        if w <= self.w_reg {
            0.5 * p * w
        } else {
            w * p / (self.m + 1.0) + self.reg_energy
        }
    }

    /// Pressure of a bonded strip: resists sinking and lifting alike.
    #[inline]
    pub fn bonded(&self, w: f64) -> f64 {
        self.pressure(w.abs()).copysign(w)
    }
}

/// Relative change of a node's deflection below which the shear layer extends the Kao law
/// from its last exact evaluation by a third-order Taylor polynomial.
pub(super) const TAYLOR: f64 = 1e-2;

/// The Kao law at one node about its last exact evaluation: the deflection there (NaN for
/// none), the pressure and its first three derivatives, the third over 6 (the polynomial's
/// coefficient: no division in the extension).
#[derive(Debug, Clone, Copy)]
pub(super) struct Expansion {
    w: f64,
    p: f64,
    t: f64,
    q: f64,
    r6: f64,
}

impl Expansion {
    pub(super) const NONE: Expansion = Expansion {
        w: f64::NAN,
        p: 0.0,
        t: 0.0,
        q: 0.0,
        r6: 0.0,
    };
}

/// The bonded Kao law at an argument that moves little from call to call (an anchor's
/// strip), extended from its last exact evaluation as the shear layer's nodes are
/// (`ShearLayer::law_at`: within `TAYLOR` of it, error under 1e-9 of p).
#[derive(Debug, Clone, Copy)]
pub struct LawCache(Expansion);

impl Default for LawCache {
    fn default() -> LawCache {
        LawCache(Expansion::NONE)
    }
}

impl LawCache {
    /// [`KaoLaw::bonded_and_tangent`] at w.
    #[inline]
    pub fn bonded_and_tangent(&mut self, law: &KaoLaw, w: f64) -> (f64, f64) {
        expand(law, w, &mut self.0)
    }
}

/// The law at deflection w about the expansion `base`, which it renews when w has moved too
/// far (`ShearLayer::law_at`, [`LawCache`]).
#[inline(always)]
pub(super) fn expand(law: &KaoLaw, w: f64, base: &mut Expansion) -> (f64, f64) {
    let e = *base;
    let d = w - e.w;
    if d.abs() <= TAYLOR * e.w.abs() {
        let p = e.p + d * (e.t + d * (0.5 * e.q + d * e.r6));
        return (p, e.t + d * (e.q + 3.0 * e.r6 * d));
    }
    let (p, t) = law.bonded_and_tangent(w);
    let q = law.m * (law.m - 1.0) * p / (w * w);
    *base = Expansion {
        // NaN: never within TAYLOR of it.
        w: if w.abs() > 2.0 * law.w_reg {
            w
        } else {
            f64::NAN
        },
        p,
        t,
        q,
        r6: (law.m - 2.0) * q / w / 6.0,
    };
    (p, t)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn combined_evaluation_matches_the_separate_ones() {
        let law = KaoLaw::new(0.02, 0.87, 0.01);
        for &w in &[-0.5, 0.0, 0.005, 0.01, 0.3, 7.0] {
            let (p, t) = law.bonded_and_tangent(w);
            assert!((p - law.bonded(w)).abs() <= 1e-15 * (1.0 + p.abs()));
            assert!((t - law.tangent(w)).abs() <= 1e-12 * t);
        }
    }

    #[test]
    fn regularised_law_is_continuous_and_bonded_is_odd() {
        let law = KaoLaw::new(0.02, 0.87, 0.01);
        let below = law.pressure(0.01 - 1e-12);
        let above = law.pressure(0.01 + 1e-12);
        assert!((below - above).abs() < 1e-9);
        assert_eq!(law.pressure(-1.0), 0.0);
        assert_eq!(law.bonded(-0.5), -law.bonded(0.5));
        assert!(law.tangent(0.0).is_finite());
    }
}
