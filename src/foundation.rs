//! The lumped Kao-Winkler foundation law (physics.md, law 1) and its calibration.
//!
//! The substrate surface is a row of independent springs with pressure p(w) = K w^m (MPa) at
//! deflection w (mm). K and m are derived from the material so that a rigid cylinder of the
//! reference radius R_ref on the bare bed reproduces Kao's law F = C_d d^zeta (eq. 13).
//!
//! Parabolic profile: w(x) = d - x^2 / (2R) over |x| < a = sqrt(2 R d), so
//! F = h K int (d - x^2/2R)^m dx = h K d^m a int_{-1}^{1} (1 - s^2)^m ds
//!   = h K sqrt(2R) B(1/2, m + 1) d^(m + 1/2),
//! which is eq. 13 for m = zeta - 1/2 and K = C_d / (h sqrt(2 R_ref) B(1/2, m + 1)).
//!
//! The indenter is an exact circle, though, and at d/R = 0.6 the parabola is off by 10%.
//! squama therefore calibrates on the exact circle, w(x) = d - R + sqrt(R^2 - x^2): K and m
//! minimise the squared error against eq. 13 over 0 < d <= 0.6 R_ref (0-15 mm at 25 mm).
//! That is one fit per material, the same for every scene. [`calibrate_parabolic`] is kept as
//! the analytic check.

/// Depth range of the calibration, as a fraction of R_ref.
pub const CALIBRATION_RANGE: f64 = 0.6;
/// Number of depths in the calibration fit.
const CALIBRATION_POINTS: usize = 60;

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

/// Natural log of the gamma function (Lanczos, g = 7), for x > 0.
pub fn ln_gamma(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        let pi = std::f64::consts::PI;
        return (pi / (pi * x).sin()).ln() - ln_gamma(1.0 - x);
    }
    let x = x - 1.0;
    let mut a = C[0];
    let t = x + 7.5;
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    0.5 * (2.0 * std::f64::consts::PI).ln() + (x + 0.5) * t.ln() - t + a.ln()
}

/// Beta function B(a, b).
pub fn beta(a: f64, b: f64) -> f64 {
    (ln_gamma(a) + ln_gamma(b) - ln_gamma(a + b)).exp()
}

/// Parabolic-profile calibration: (K, m) = (C_d / (h sqrt(2 R_ref) B(1/2, m+1)), zeta - 1/2).
pub fn calibrate_parabolic(c_d: f64, zeta: f64, width: f64, r_ref: f64) -> (f64, f64) {
    let m = zeta - 0.5;
    (c_d / (width * (2.0 * r_ref).sqrt() * beta(0.5, m + 1.0)), m)
}

/// Force (N) of a rigid circle of radius `r` pressed `d` into a continuous bare bed p = K w^m.
///
/// F = 2 h K int_0^a w(x)^m dx, w = d - r + sqrt(r^2 - x^2), a = sqrt(r^2 - (r - d)^2);
/// x = a (1 - u^2) removes the endpoint behaviour of w^m, then Simpson's rule in u.
pub fn circle_force(k: f64, m: f64, r: f64, d: f64, width: f64) -> f64 {
    if d <= 0.0 {
        return 0.0;
    }
    let d = d.min(r);
    let a = (r * r - (r - d) * (r - d)).sqrt();
    const N: usize = 256;
    let f = |u: f64| {
        let x = a * (1.0 - u * u);
        let w = (d - r + (r * r - x * x).max(0.0).sqrt()).max(0.0);
        w.powf(m) * 2.0 * a * u
    };
    let h = 1.0 / N as f64;
    let mut s = f(0.0) + f(1.0);
    for i in 1..N {
        s += f(i as f64 * h) * if i % 2 == 1 { 4.0 } else { 2.0 };
    }
    2.0 * width * k * s * h / 3.0
}

/// Exact-circle least-squares calibration (the one squama uses): K and m minimising
/// sum_j (F_circle(d_j; K, m) - C_d d_j^zeta)^2 over d_j in (0, 0.6 R_ref].
/// For each m the best K is linear least squares; m is found by golden-section search.
pub fn calibrate_circle(c_d: f64, zeta: f64, width: f64, r_ref: f64) -> (f64, f64) {
    let depths: Vec<f64> = (1..=CALIBRATION_POINTS)
        .map(|j| CALIBRATION_RANGE * r_ref * j as f64 / CALIBRATION_POINTS as f64)
        .collect();
    let target: Vec<f64> = depths.iter().map(|d| c_d * d.powf(zeta)).collect();
    let best_k = |m: f64| {
        let g: Vec<f64> = depths
            .iter()
            .map(|&d| circle_force(1.0, m, r_ref, d, width))
            .collect();
        let fg: f64 = g.iter().zip(&target).map(|(g, f)| g * f).sum();
        let gg: f64 = g.iter().map(|g| g * g).sum();
        let k = fg / gg;
        let res: f64 = g
            .iter()
            .zip(&target)
            .map(|(g, f)| (k * g - f).powi(2))
            .sum();
        (k, res)
    };
    let (mut lo, mut hi) = ((zeta - 0.5) * 0.5, (zeta - 0.5) * 1.5 + 0.5);
    let phi = 0.5 * (5f64.sqrt() - 1.0);
    let mut x1 = hi - phi * (hi - lo);
    let mut x2 = lo + phi * (hi - lo);
    let (mut f1, mut f2) = (best_k(x1).1, best_k(x2).1);
    for _ in 0..80 {
        if f1 < f2 {
            hi = x2;
            x2 = x1;
            f2 = f1;
            x1 = hi - phi * (hi - lo);
            f1 = best_k(x1).1;
        } else {
            lo = x1;
            x1 = x2;
            f1 = f2;
            x2 = lo + phi * (hi - lo);
            f2 = best_k(x2).1;
        }
    }
    let m = 0.5 * (lo + hi);
    (best_k(m).0, m)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gamma_and_beta_known_values() {
        assert!((ln_gamma(5.0) - 24f64.ln()).abs() < 1e-12);
        assert!((ln_gamma(0.5) - std::f64::consts::PI.sqrt().ln()).abs() < 1e-12);
        // B(1/2, 1) = 2, B(1/2, 2) = 4/3.
        assert!((beta(0.5, 1.0) - 2.0).abs() < 1e-12);
        assert!((beta(0.5, 2.0) - 4.0 / 3.0).abs() < 1e-12);
    }

    #[test]
    fn parabolic_calibration_reproduces_kao_for_a_parabola() {
        // Integrate the parabolic profile numerically and compare with eq. 13.
        let (c_d, zeta, h, r) = (5.813, 1.3, 25.0, 25.0);
        let (k, m) = calibrate_parabolic(c_d, zeta, h, r);
        for &d in &[0.5f64, 3.0, 10.0] {
            let a = (2.0 * r * d).sqrt();
            let n = 20_000;
            let dx = 2.0 * a / n as f64;
            let f: f64 = (0..n)
                .map(|i| {
                    let x = -a + (i as f64 + 0.5) * dx;
                    k * (d - x * x / (2.0 * r)).max(0.0).powf(m) * dx * h
                })
                .sum();
            let kao = c_d * d.powf(zeta);
            assert!((f - kao).abs() < 1e-3 * kao, "d={d}: {f} vs {kao}");
        }
    }

    #[test]
    fn circle_calibration_matches_physics_md() {
        // physics.md: parabolic calibration on the exact circle ~4.4% NRMSE and F(15) ~10% low;
        // exact-circle fit ~0.25% with m near 0.87.
        let (c_d, zeta, h, r) = (5.813, 1.3, 25.0, 25.0);
        let nrmse = |k: f64, m: f64| {
            let ds: Vec<f64> = (1..=150).map(|i| i as f64 * 0.1).collect();
            let err: f64 = ds
                .iter()
                .map(|&d| (circle_force(k, m, r, d, h) - c_d * d.powf(zeta)).powi(2))
                .sum::<f64>()
                / ds.len() as f64;
            err.sqrt() / (c_d * 15f64.powf(zeta))
        };
        let (kp, mp) = calibrate_parabolic(c_d, zeta, h, r);
        let (kc, mc) = calibrate_circle(c_d, zeta, h, r);
        let low = 1.0 - circle_force(kp, mp, r, 15.0, h) / (c_d * 15f64.powf(zeta));
        assert!((0.08..0.12).contains(&low), "parabolic F(15) low by {low}");
        assert!((0.035..0.055).contains(&nrmse(kp, mp)));
        assert!(nrmse(kc, mc) < 0.004, "circle fit nrmse {}", nrmse(kc, mc));
        assert!((0.84..0.90).contains(&mc), "m = {mc}");
    }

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

/// Node owner: no body presses the node.
pub const FREE: u32 = u32::MAX;
/// Node owner: the indenter presses the node.
pub const INDENTER: u32 = u32::MAX - 1;

/// The lumped bed: nodes at x_j = x0 + j dx, each a vertical spring of tributary area dx h.
///
/// A node's deflection is that of the deepest body over it; its reaction goes to that body
/// (one-sided: no tension), vertically by default, as in Winkler's model (normal to the
/// undeformed surface), or along the face normal (`BedPush`, applied by `Simulation`). On an
/// inclined or end-sweeping face the vertical force does work the bed does not store (on an
/// incline it is the frictionless normal force plus a horizontal traction slope p dx h the
/// bed supplies for free); the energy balance counts it (`Simulation`).
/// Buffers are allocated once.
#[derive(Debug, Clone)]
pub struct NodeRow {
    pub x0: f64,
    pub dx: f64,
    /// Deflection (mm, positive down).
    pub w: Vec<f64>,
    /// Fraction of the node's tributary strip under the pressing face (1 but at face ends).
    pub cover: Vec<f64>,
    /// Where the node pushes the face: the middle of the covered part of its strip (x_j but
    /// at face ends), and the face's height there (mm); w = -cover * face_y.
    pub face_x: Vec<f64>,
    pub face_y: Vec<f64>,
    /// Which body presses it: a scale index, [`INDENTER`] or [`FREE`].
    pub owner: Vec<u32>,
    /// Nodes [lo, hi) pressed since the last clear: outside, w is zero and owner FREE.
    pub span: (usize, usize),
    /// Every node pressed since the last clear, in order of x, as of the last
    /// [`NodeRow::list_pressed`].
    pub pressed: Vec<u32>,
}

impl NodeRow {
    /// Nodes covering [lo, hi] on a grid through `origin` (the indenter axis, so that an
    /// unscaled bed is exactly symmetric about it).
    pub fn new(origin: f64, dx: f64, lo: f64, hi: f64) -> NodeRow {
        let j0 = ((lo - origin) / dx).floor();
        let j1 = ((hi - origin) / dx).ceil();
        let n = (j1 - j0) as usize + 1;
        NodeRow {
            x0: origin + j0 * dx,
            dx,
            w: vec![0.0; n],
            cover: vec![1.0; n],
            face_x: vec![0.0; n],
            face_y: vec![0.0; n],
            owner: vec![FREE; n],
            span: (0, 0),
            pressed: Vec::with_capacity(n),
        }
    }

    pub fn len(&self) -> usize {
        self.w.len()
    }

    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }

    #[inline]
    pub fn x(&self, j: usize) -> f64 {
        self.x0 + j as f64 * self.dx
    }

    /// Free every node of `range` (every pressed one if it holds the span).
    pub fn clear(&mut self, range: std::ops::Range<usize>) {
        self.w[range.clone()].fill(0.0);
        self.owner[range].fill(FREE);
        self.span = (0, 0);
        self.pressed.clear();
    }

    /// Indices of the nodes with x in [a, b].
    #[inline]
    fn span(&self, a: f64, b: f64) -> std::ops::Range<usize> {
        let n = self.len() as f64;
        let j0 = ((a - self.x0) / self.dx).ceil().clamp(0.0, n) as usize;
        let j1 = ((b - self.x0) / self.dx).floor().clamp(-1.0, n - 1.0) as i64 + 1;
        j0..(j1.max(j0 as i64) as usize)
    }

    /// Press the nodes of `range` with the face `face(x)` gives at a node's x: where it
    /// pushes the node and the fraction of the node's strip it covers (a cover of 0 or less:
    /// none), for the nodes where this body is the deepest so far. Every node of the range
    /// is written (by selects), with its own values where this body is not the deeper.
    #[inline]
    fn press_range(
        &mut self,
        range: std::ops::Range<usize>,
        owner: u32,
        face: impl Fn(f64) -> ((f64, f64), f64),
    ) {
        let (x0, dx, start) = (self.x0, self.dx, range.start);
        let (mut first, mut last) = (usize::MAX, 0);
        let nodes = self.w[range.clone()]
            .iter_mut()
            .zip(&mut self.owner[range.clone()])
            .zip(&mut self.face_x[range.clone()])
            .zip(&mut self.face_y[range.clone()])
            .zip(&mut self.cover[range]);
        for (k, ((((w, o), fx), fy), c)) in nodes.enumerate() {
            let j = start + k;
            // Through u32 (the row is far shorter): one conversion instruction, same value.
            let ((at, y), cover) = face(x0 + f64::from(j as u32) * dx);
            let depth = -cover * y;
            let take = cover > 0.0 && depth > *w;
            if take {
                // The span of the nodes this body takes.
                first = first.min(j);
                last = j;
            }
            *w = if take { depth } else { *w };
            *fx = if take { at } else { *fx };
            *fy = if take { y } else { *fy };
            *c = if take { cover } else { *c };
            *o = if take { owner } else { *o };
        }
        self.widen((first, last));
    }

    /// The list of pressed nodes, in order of x, after the presses since the last clear.
    pub fn list_pressed(&mut self) {
        self.pressed.clear();
        let (lo, hi) = self.span;
        for (j, &o) in self.owner[lo..hi].iter().enumerate() {
            if o != FREE {
                self.pressed.push((lo + j) as u32);
            }
        }
    }

    /// Widen the span to hold nodes [first, last] (none if first > last).
    fn widen(&mut self, (first, last): (usize, usize)) {
        if first > last {
            return;
        }
        self.span = if self.span.0 < self.span.1 {
            (self.span.0.min(first), self.span.1.max(last + 1))
        } else {
            (first, last + 1)
        };
    }

    /// A straight face from `p` to `q` pressing down.
    ///
    /// A node under a face end is pressed to the face's depth (at the middle of the part of its
    /// tributary strip [x - dx/2, x + dx/2] the face covers) times the fraction c it covers,
    /// and pushes the face there with c times its reaction (the derivative of the bed's
    /// energy along the face's motion). A buried face end (the exposed part's start on a
    /// scale turned tip down, a sunken tip) then takes a node on gradually as it sweeps over
    /// it, instead of pushing it its whole depth down in one step: a jump of the bed's energy
    /// and a kick to the scale.
    pub fn press_segment(&mut self, owner: u32, p: (f64, f64), q: (f64, f64)) {
        if p.1.min(q.1) >= 0.0 || (q.0 - p.0).abs() < 1e-12 {
            return;
        }
        let (a, b) = if p.0 < q.0 { (p, q) } else { (q, p) };
        let slope = (b.1 - a.1) / (b.0 - a.0);
        let half = 0.5 * self.dx;
        let per_dx = 1.0 / self.dx;
        // Only the part below the surface presses: skip the nodes a node spacing or more
        // beyond where the face crosses it.
        let crossing = || a.0 + (b.0 - a.0) * a.1 / (a.1 - b.1);
        let from_x = if a.1 >= 0.0 {
            crossing() - self.dx
        } else {
            a.0 - half
        };
        let to_x = if b.1 >= 0.0 {
            crossing() + self.dx
        } else {
            b.0 + half
        };
        let range = self.span(from_x, to_x);
        self.press_range(range, owner, |x| {
            let (lo, hi) = (x - half, x + half);
            // Plain selects, not f64::max and min (which check for NaN): the same for the
            // finite values here, and about a fifth of the loop's instructions.
            let from = if lo > a.0 { lo } else { a.0 };
            let to = if hi < b.0 { hi } else { b.0 };
            let cover = (to - from) * per_dx;
            let cover = if cover < 1.0 { cover } else { 1.0 };
            let at = if cover < 1.0 { 0.5 * (from + to) } else { x };
            ((at, a.1 + slope * (at - a.0)), cover)
        });
    }

    /// The lower half of a circle pressing down.
    pub fn press_circle(&mut self, x_c: f64, y_c: f64, r: f64) {
        if y_c - r >= 0.0 {
            return;
        }
        // Only the chord below the surface presses.
        let half = if y_c > 0.0 {
            (r * r - y_c * y_c).sqrt()
        } else {
            r
        };
        let range = self.span(x_c - half, x_c + half);
        self.press_range(range, INDENTER, |x| {
            let dx = x - x_c;
            let root = (r * r - dx * dx).max(0.0).sqrt();
            ((x, y_c - root), 1.0)
        });
    }
}

#[cfg(test)]
mod node_tests {
    use super::*;

    #[test]
    fn grid_is_symmetric_about_origin_and_covers_range() {
        let n = NodeRow::new(100.0, 0.5, 80.3, 119.9);
        assert!(n.x(0) <= 80.3 && n.x(n.len() - 1) >= 119.9);
        assert!(((n.x(0) - 100.0) / 0.5).fract().abs() < 1e-12);
    }

    #[test]
    fn deepest_body_owns_the_node() {
        let mut n = NodeRow::new(0.0, 1.0, -5.0, 5.0);
        n.press_circle(0.0, 9.0, 10.0); // 1 mm deep at x = 0
        n.press_segment(3, (-5.0, -0.5), (5.0, -0.5));
        let j = 5; // x = 0
        assert_eq!(n.x(j), 0.0);
        assert_eq!(n.owner[j], INDENTER);
        assert!((n.w[j] - 1.0).abs() < 1e-12);
        assert_eq!(n.owner[1], 3);
        assert!((n.w[1] - 0.5).abs() < 1e-12);
        // The end node's strip is half under the face.
        assert!((n.cover[0] - 0.5).abs() < 1e-12 && (n.w[0] - 0.25).abs() < 1e-12);
    }

    #[test]
    fn a_buried_face_end_takes_a_node_on_gradually() {
        // A level face 0.5 mm deep whose left end sweeps over the node at x = 0.
        let mut last = 0.0;
        for i in 0..=40 {
            let a = 1.0 - i as f64 * 0.05;
            let mut n = NodeRow::new(0.0, 1.0, -3.0, 3.0);
            n.press_segment(0, (a, -0.5), (10.0, -0.5));
            let w = n.w[3];
            assert_eq!(n.x(3), 0.0);
            assert!(
                w >= last && w - last <= 0.5 * 0.05 + 1e-12,
                "jump to {w} at a = {a}"
            );
            last = w;
        }
        assert!((last - 0.5).abs() < 1e-12);
    }
}

/// Newton stops when no free node's pressure exceeds this (MPa): about 1e-8 of the
/// pressures of interest.
const RESIDUAL_TOL: f64 = 1e-9;
/// Deflections below this are zero (mm); a tail is written out as far as its decay from the
/// core's edge stays above the same number.
const FLUSH_MM: f64 = 1e-30;

/// Nodes beyond the pressed and the nonlinear ones that a shear-layer solve includes: the
/// core's margin, and the step by which it grows or shrinks.
const CORE_MARGIN: usize = 16;

/// Relative change of a node's deflection below which the shear layer extends the Kao law
/// from its last exact evaluation by a third-order Taylor polynomial.
const TAYLOR: f64 = 1e-2;

/// The Kao law at one node about its last exact evaluation: the deflection there (NaN for
/// none), the pressure and its first three derivatives, the third over 6 (the polynomial's
/// coefficient: no division in the extension).
#[derive(Debug, Clone, Copy)]
struct Expansion {
    w: f64,
    p: f64,
    t: f64,
    q: f64,
    r6: f64,
}

impl Expansion {
    const NONE: Expansion = Expansion {
        w: f64::NAN,
        p: 0.0,
        t: 0.0,
        q: 0.0,
        r6: 0.0,
    };
}

/// The bonded Kao law at an argument that moves little from call to call (an anchor's
/// strip), extended from its last exact evaluation as the shear layer's nodes are
/// ([`ShearLayer::law_at`]: within [`TAYLOR`] of it, error under 1e-9 of p).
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

/// [`ShearLayer::law_at`] of a node at deflection w, whose expansion is `base`.
#[inline(always)]
fn expand(law: &KaoLaw, w: f64, base: &mut Expansion) -> (f64, f64) {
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

/// The shear layer (physics.md): p = K w^m - G_p w'' couples neighbouring nodes, with
/// G_p = G H_s / 3 and G = E / 3 (incompressible), so G_p = E H_s / 9: the shear stiffness of a
/// layer of depth H_s whose displacement decays linearly with depth.
///
/// Nodes under a body follow it (w = the body's penetration) while they push on it (p >= 0);
/// the others are free (p = 0) and form the dish around the contact. The substrate's ends are
/// free edges (w' = 0).
///
/// Each solve is Newton on the tridiagonal system with an active set, warm-started from the
/// last one, over a core: the nodes in contact and a margin. Each side beyond it is a free
/// tail whose first node follows the core's edge node, w_out = out_ref + ratio (w_edge -
/// edge_ref):
/// - where the dish is inside the regularisation layer (|w| < w_reg) the law is linear and
///   this is exact: a free linear node follows its inward neighbour, w_j = decay w_(j+1), with
///   decay from the row end inwards (the edge: 2c / (k + 2c); then c / (k + 2c - c decay)),
///   k the layer's slope and c = G_p / dx^2;
/// - nearer, where the dish is past the layer, the same recursion on the law's tangent
///   linearises the tail about a refresh: an exact solve over every pressed node and every
///   node past the layer. The next refresh comes when an edge node has moved by
///   [`TAIL_DRIFT`] of its deflection there, or a pressed node in a tail reaches its body.
///
/// The tails' energy follows from the force on the edge node (exact for the linear parts,
/// from the refresh's sum for the others), and their deflections are written only at a
/// refresh: [`ShearLayer::deflection`] adds the drift since.
#[derive(Debug, Clone)]
pub struct ShearLayer {
    /// G_p (N/mm per mm of width).
    pub g: f64,
    /// Deflection (mm): solved in the core; in the tails as of the last refresh.
    w: Vec<f64>,
    /// The Kao law's bonded pressure at w (MPa), kept from the solve.
    p: Vec<f64>,
    /// Where the law was last evaluated exactly, and its pressure and first three
    /// derivatives there: nearby (within [`TAYLOR`] relative) it is extended by a Taylor
    /// polynomial instead of recomputing w^m.
    base: Vec<Expansion>,
    /// Node in contact with its body.
    pub active: Vec<bool>,
    /// Nodes [lo, hi) the last solve worked on with the full law.
    core: (usize, usize),
    /// Nodes [lo, hi) outside which w is zero: the core and its tails.
    extent: (usize, usize),
    /// The tails beyond the core's left and right edges.
    tails: [Tail; 2],
    /// Tail nodes: dw_j / dw_edge of their side since the refresh.
    drift: Vec<f64>,
    /// Active-set passes and Newton iterations of the last solve, and the refreshes so far
    /// (diagnostics).
    pub last_passes: usize,
    pub last_newton: usize,
    refreshes: u64,
    /// decay[k]: the ratio w_j / w_(j+1) of a free linear tail at k nodes from its row end,
    /// for the (c, k) in `decay_for`.
    decay: Vec<f64>,
    decay_for: (f64, f64),
    /// Bed energy per area and shear energy per width of a linear tail of L nodes, per unit
    /// square of its core edge's deflection (the link to the core included), for L = 0..=n.
    tail_bed: Vec<f64>,
    tail_shear: Vec<f64>,
    /// Scratch of the Newton solve: the law's tangent at every core node's w, and the
    /// eliminated system (upper coefficient and right-hand side over the pivot).
    tangent: Vec<f64>,
    upper: Vec<f64>,
    rhs: Vec<f64>,
}

/// One side's free tail beyond the core, as of the last refresh.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Tail {
    /// The core's edge node and the tail's first node then (mm).
    edge_ref: f64,
    out_ref: f64,
    /// d w_out / d w_edge.
    ratio: f64,
    /// The tail's energy then, its link to the core included (N mm per mm of width).
    energy_ref: f64,
    /// True when the whole tail is inside the regularisation layer: linear, so exact for
    /// any drift that keeps it there.
    linear: bool,
}

/// Relative drift of a core edge node past which a nonlinear tail is linearised again. The
/// tail's pressures are then off by about m (m - 1) / 2 TAIL_DRIFT^2, 1e-5 of themselves (the
/// second-order term of the law); configuration 3's curve moves by 0.1% of its peak (RMS)
/// against solving the whole dish every step (README, "Numerics"), and runs a quarter faster.
const TAIL_DRIFT: f64 = 1e-2;

/// The ratio w_j / w_(j+1) of a free node with tangent t whose outer neighbour follows it at
/// `outer` (None: j is the row's free end, its ghost mirroring w_(j+1)).
fn chain(c: f64, t: f64, outer: Option<f64>) -> f64 {
    match outer {
        None => 2.0 * c / (t + 2.0 * c),
        Some(r) => c / (t + 2.0 * c - c * r),
    }
}

impl ShearLayer {
    pub fn new(g: f64, n: usize) -> ShearLayer {
        ShearLayer {
            g,
            w: vec![0.0; n],
            p: vec![0.0; n],
            base: vec![Expansion::NONE; n],
            active: vec![false; n],
            core: (0, 0),
            extent: (0, 0),
            tails: [Tail::default(); 2],
            drift: vec![0.0; n],
            last_passes: 0,
            last_newton: 0,
            refreshes: 0,
            decay: vec![0.0; n],
            decay_for: (f64::NAN, f64::NAN),
            tail_bed: vec![0.0; n + 1],
            tail_shear: vec![0.0; n + 1],
            tangent: vec![0.0; n],
            upper: vec![0.0; n],
            rhs: vec![0.0; n],
        }
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.w.len()
    }

    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }

    /// Bonded pressure and tangent at w[j]: a third-order Taylor polynomial about the last
    /// exact evaluation when w has moved less than [`TAYLOR`] of it (error
    /// |m (m - 1) (m - 2) (m - 3)| TAYLOR^4 / 24 of p, under 1e-9 for m in (0, 3); the
    /// tangent's, which only sets Newton's rate, under 1e-5), exact otherwise. In a step most
    /// nodes move by far less than that. Not used within 2 w_reg of zero, where the
    /// regularised law has its kink.
    #[inline]
    fn law_at(&mut self, law: &KaoLaw, j: usize) -> (f64, f64) {
        expand(law, self.w[j], &mut self.base[j])
    }

    /// The nodes the last solve worked on with the full law; every node in contact is in it.
    pub fn core(&self) -> std::ops::Range<usize> {
        self.core.0..self.core.1
    }

    /// Deflection (mm) at node j: solved in the core, the refresh's plus the drift since in
    /// the tails.
    #[inline(always)]
    pub fn deflection(&self, j: usize) -> f64 {
        let (lo, hi) = self.core;
        if lo >= hi {
            self.w[j]
        } else if j < lo {
            self.w[j] + self.drift[j] * (self.w[lo] - self.tails[0].edge_ref)
        } else if j >= hi {
            self.w[j] + self.drift[j] * (self.w[hi - 1] - self.tails[1].edge_ref)
        } else {
            self.w[j]
        }
    }

    /// Write [`Self::deflection`] of every node of `list` into `out` at its index.
    pub fn capture(&self, list: &[u32], out: &mut [f64]) {
        for &j in list {
            out[j as usize] = self.deflection(j as usize);
        }
    }

    /// The Kao spring's bonded pressure (MPa) at node j.
    pub fn spring(&self, law: &KaoLaw, j: usize) -> f64 {
        let (lo, hi) = self.core;
        if (lo..hi).contains(&j) {
            self.p[j]
        } else {
            law.bonded(self.deflection(j))
        }
    }

    /// Surface pressure (MPa) at core node j: its spring and the layer's shear.
    #[inline]
    pub fn pressure(&self, dx: f64, j: usize) -> f64 {
        let n = self.w.len();
        let c = self.g / (dx * dx);
        let wm = if j > 0 {
            self.deflection(j - 1)
        } else {
            self.deflection(1.min(n - 1))
        };
        let wp = if j + 1 < n {
            self.deflection(j + 1)
        } else {
            self.deflection(j.saturating_sub(1))
        };
        self.p[j] - c * (wp - 2.0 * self.w[j] + wm)
    }

    /// Solve for the deflection under the obstacle `b`: a body's penetration where one
    /// presses the node (b > 0), zero elsewhere; `list` holds every pressed node, in
    /// increasing order. Returns the number of Newton iterations.
    pub fn solve(&mut self, law: &KaoLaw, dx: f64, b: &[f64], list: &[u32]) -> usize {
        self.prepare_decay(law, dx);
        debug_assert!(list.is_sorted(), "the pressed nodes in increasing order");
        let hull = list.first().zip(list.last());
        let Some((first, last)) = hull.map(|(&a, &z)| (a as usize, z as usize)) else {
            // Nothing pressed: the unloaded layer is flat.
            let (a, z) = self.extent;
            self.w[a..z].fill(0.0);
            self.p[a..z].fill(0.0);
            self.drift[a..z].fill(0.0);
            self.set_core((0, 0));
            self.extent = (0, 0);
            self.tails = [Tail::default(); 2];
            self.last_passes = 0;
            self.last_newton = 0;
            return 0;
        };
        // Solve the core against the tails as they are; refresh when that fails, the tails
        // have drifted too far, or a pressed node in a tail has reached its body.
        if self.core.0 < self.core.1 {
            let (passes, iterations, ok) = self.run_passes(law, dx, b, false);
            if ok && self.tails_hold(law, b, list) {
                self.last_passes = passes;
                self.last_newton = iterations;
                return iterations;
            }
        }
        let (passes, iterations) = self.refresh(law, dx, b, (first, last));
        self.last_passes = passes;
        self.last_newton = iterations;
        iterations
    }

    /// The active-set passes and Newton iterations over the core. With `grow`, a tail that
    /// leaves the linear layer widens the core; without, it fails the solve.
    fn run_passes(&mut self, law: &KaoLaw, dx: f64, b: &[f64], grow: bool) -> (usize, usize, bool) {
        let n = self.w.len();
        let c = self.g / (dx * dx);
        let (mut passes, mut iterations) = (0, 0);
        for _outer in 0..50 {
            passes += 1;
            let (lo, hi) = self.core;
            self.pin_active(law, &b[lo..hi], lo);
            for _ in 0..30 {
                if self.eliminate(c, lo, hi) < RESIDUAL_TOL {
                    break;
                }
                iterations += 1;
                if self.substitute(law, lo, hi) < RESIDUAL_TOL {
                    break;
                }
            }
            let mut changed = self.update_active(dx, &b[lo..hi], lo);
            if grow {
                // A linear tail left the layer: take more into the core (the tail is the
                // warm start) and solve again.
                let (mut lo2, mut hi2) = (lo, hi);
                if lo > 0 && self.deflection(lo - 1).abs() >= law.w_reg {
                    lo2 = lo.saturating_sub(CORE_MARGIN);
                }
                if hi < n && self.deflection(hi).abs() >= law.w_reg {
                    hi2 = (hi + CORE_MARGIN).min(n);
                }
                if (lo2, hi2) != (lo, hi) {
                    // The nodes taken in start from the tail's present deflection.
                    for j in (lo2..lo).chain(hi..hi2) {
                        self.settle(law, j);
                    }
                    self.write_linear_tails(law, dx, (lo2, hi2));
                    self.set_core((lo2, hi2));
                    changed = true;
                }
            }
            if !changed {
                return (passes, iterations, true);
            }
        }
        (passes, iterations, false)
    }

    /// Before the Newton iterations: the nodes of the core from `lo` on, under the obstacle
    /// `b` (of the core's length), that no longer have a body over them leave the active set;
    /// the active ones take the body's penetration and the law there.
    fn pin_active(&mut self, law: &KaoLaw, b: &[f64], lo: usize) {
        let len = b.len();
        let active = &mut self.active[lo..][..len];
        let (w, p) = (&mut self.w[lo..][..len], &mut self.p[lo..][..len]);
        let (tangent, base) = (&mut self.tangent[lo..][..len], &mut self.base[lo..][..len]);
        for k in 0..len {
            if b[k] <= 0.0 {
                active[k] = false;
            } else if active[k] {
                w[k] = b[k];
                (p[k], tangent[k]) = expand(law, w[k], &mut base[k]);
            }
        }
    }

    /// After them: release the nodes that pull on their body, catch the nodes the body has
    /// passed. True if the active set changed.
    fn update_active(&mut self, dx: f64, b: &[f64], lo: usize) -> bool {
        let len = b.len();
        if len == 0 {
            return false;
        }
        let c = self.g / (dx * dx);
        // The core's edge nodes have their outer neighbours in the tails.
        let edges = [self.pressure(dx, lo), self.pressure(dx, lo + len - 1)];
        let mut changed = false;
        let active = &mut self.active[lo..][..len];
        let (w, p) = (&self.w[lo..][..len], &self.p[lo..][..len]);
        for k in 0..len {
            if b[k] <= 0.0 {
                continue;
            }
            if active[k] {
                let pressure = if k == 0 {
                    edges[0]
                } else if k + 1 == len {
                    edges[1]
                } else {
                    // pressure(): its spring less the shear, both neighbours in the core.
                    p[k] - c * (w[k + 1] - 2.0 * w[k] + w[k - 1])
                };
                if pressure < -RESIDUAL_TOL {
                    active[k] = false;
                    changed = true;
                }
            } else if w[k] < b[k] - 1e-12 {
                active[k] = true;
                changed = true;
            }
        }
        changed
    }

    /// True while each tail is still a good linearisation (a linear one inside the layer, a
    /// nonlinear one within [`TAIL_DRIFT`] of its refresh) and clear of the bodies over it.
    fn tails_hold(&self, law: &KaoLaw, b: &[f64], list: &[u32]) -> bool {
        let (lo, hi) = self.core;
        let n = self.w.len();
        let ok = |t: &Tail, edge: f64| {
            let dw = edge - t.edge_ref;
            if t.linear {
                (t.out_ref + t.ratio * dw).abs() < law.w_reg
            } else {
                dw.abs() <= TAIL_DRIFT * t.edge_ref.abs().max(law.w_reg)
            }
        };
        (lo == 0 || ok(&self.tails[0], self.w[lo]))
            && (hi == n || ok(&self.tails[1], self.w[hi - 1]))
            && {
                // The pressed nodes in the tails: the list's ends (it is in increasing order).
                let (a, z) = (
                    list.partition_point(|&j| (j as usize) < lo),
                    list.partition_point(|&j| (j as usize) < hi),
                );
                list[..a]
                    .iter()
                    .chain(&list[z..])
                    .all(|&j| self.deflection(j as usize) >= b[j as usize] - 1e-12)
            }
    }

    /// An exact solve over the pressed nodes and every node past the layer (the tails beyond
    /// them linear), then the core cut down to the nodes in contact and a margin and the
    /// tails between linearised about it.
    fn refresh(
        &mut self,
        law: &KaoLaw,
        dx: f64,
        b: &[f64],
        (first, last): (usize, usize),
    ) -> (usize, usize) {
        let n = self.w.len();
        self.refreshes += 1;
        // The tails with their drift are the warm start.
        let (lo, hi) = self.core;
        let (a, z) = self.extent;
        for j in (a..z).filter(|&j| j < lo || j >= hi) {
            self.settle(law, j);
        }
        let (mut big_lo, mut big_hi) = (first, last + 1);
        for j in a..z {
            if self.w[j].abs() >= law.w_reg {
                (big_lo, big_hi) = (big_lo.min(j), big_hi.max(j + 1));
            }
        }
        let big = (
            big_lo.saturating_sub(CORE_MARGIN),
            (big_hi + CORE_MARGIN).min(n),
        );
        self.write_linear_tails(law, dx, big);
        self.set_core(big);
        let (passes, iterations, _) = self.run_passes(law, dx, b, true);
        // The tails are exact now: write them out, then keep the pressed part as the core.
        let big = self.core;
        self.write_linear_tails(law, dx, big);
        // The core: the nodes in contact and a margin (pressed nodes clear of their body
        // may lie in the tails).
        let mut touching: Option<(usize, usize)> = None;
        for j in (first..=last).filter(|&j| self.active[j]) {
            touching = Some(touching.map_or((j, j), |(a, z)| (a, z.max(j))));
        }
        let (first, last) = touching.unwrap_or((first, last));
        let core = (
            first.saturating_sub(CORE_MARGIN).max(big.0),
            (last + 1 + CORE_MARGIN).min(big.1),
        );
        self.linearise(law, dx, big, core);
        (passes, iterations)
    }

    /// Take `core` as the core, with the exact solution over `big` (the linear tails beyond
    /// it written): the tails between are linearised about it, their energies summed.
    fn linearise(&mut self, law: &KaoLaw, dx: f64, big: (usize, usize), core: (usize, usize)) {
        let n = self.w.len();
        let c = self.g / (dx * dx);
        let (lo, hi) = core;
        let (a, z) = self.extent;
        // Each tail node's ratio to its inward neighbour (stored in drift): the linear tail's
        // beyond `big`, the recursion on the tangent from there in; then their products out
        // from the core's edges.
        let outer_left = |s: &Self, j: usize| match j {
            0 => None,
            _ if j == big.0 => Some(s.decay[j - 1]),
            _ => Some(s.drift[j - 1]),
        };
        for j in big.0..lo {
            self.drift[j] = chain(c, self.tangent[j], outer_left(self, j));
        }
        let left = outer_left(self, lo);
        for j in a..big.0 {
            self.drift[j] = self.decay[j];
        }
        let outer_right = |s: &Self, j: usize| match j {
            _ if j + 1 == n => None,
            _ if j + 1 == big.1 => Some(s.decay[n - 2 - j]),
            _ => Some(s.drift[j + 1]),
        };
        for j in (hi..big.1).rev() {
            self.drift[j] = chain(c, self.tangent[j], outer_right(self, j));
        }
        let right = (hi < n).then(|| outer_right(self, hi - 1)).flatten();
        for j in big.1..z {
            self.drift[j] = self.decay[n - 1 - j];
        }
        let mut f = 1.0;
        for j in (a..lo).rev() {
            f *= self.drift[j];
            self.drift[j] = f;
        }
        f = 1.0;
        for j in hi..z {
            f *= self.drift[j];
            self.drift[j] = f;
        }
        let link = |w0: f64, w1: f64| 0.5 * self.g * (w1 - w0).powi(2) / dx;
        let linear_energy = |j: usize, len: usize| {
            self.w[j].powi(2) * (self.tail_bed[len] * dx + self.tail_shear[len])
        };
        let mut tails = [Tail::default(); 2];
        if let Some(ratio) = left {
            let mut e = linear_energy(big.0, big.0);
            for j in big.0..lo {
                e += dx * law.energy_from(self.w[j], self.p[j]) + link(self.w[j], self.w[j + 1]);
            }
            tails[0] = Tail {
                edge_ref: self.w[lo],
                out_ref: self.w[lo - 1],
                ratio,
                energy_ref: e,
                linear: lo == big.0,
            };
        }
        if let Some(ratio) = right {
            let mut e = linear_energy(big.1 - 1, n - big.1);
            for j in hi..big.1 {
                e += dx * law.energy_from(self.w[j], self.p[j]) + link(self.w[j - 1], self.w[j]);
            }
            tails[1] = Tail {
                edge_ref: self.w[hi - 1],
                out_ref: self.w[hi],
                ratio,
                energy_ref: e,
                linear: hi == big.1,
            };
        }
        self.tails = tails;
        self.set_core(core);
    }

    /// Write tail node j's present deflection (with its drift since the refresh) and the law
    /// there into its fields, as a core node keeps them.
    fn settle(&mut self, law: &KaoLaw, j: usize) {
        self.w[j] = self.deflection(j);
        self.drift[j] = 0.0;
        (self.p[j], self.tangent[j]) = self.law_at(law, j);
    }

    /// Take [lo, hi) as the core; nodes that leave it are free tail nodes.
    fn set_core(&mut self, (lo, hi): (usize, usize)) {
        let (a, z) = self.core;
        for j in (a..z).filter(|&j| j < lo || j >= hi) {
            self.active[j] = false;
        }
        self.core = (lo, hi);
    }

    /// The linear tails' ratios and energies for this spacing and layer slope (computed
    /// again only when they change, as in the calibration's fits). A tail of L nodes is the
    /// node next to the core, at ratio decay[L - 1], and the tail of L - 1 nodes scaled by it.
    fn prepare_decay(&mut self, law: &KaoLaw, dx: f64) {
        let (c, k) = (self.g / (dx * dx), law.tangent(0.0));
        if self.decay_for == (c, k) {
            return;
        }
        let mut outer = None;
        for l in 0..self.decay.len() {
            let ratio = chain(c, k, outer);
            self.decay[l] = ratio;
            let r2 = ratio * ratio;
            self.tail_bed[l + 1] = r2 * (0.5 * k + self.tail_bed[l]);
            self.tail_shear[l + 1] =
                0.5 * self.g / dx * (1.0 - ratio).powi(2) + r2 * self.tail_shear[l];
            outer = Some(ratio);
        }
        self.decay_for = (c, k);
    }

    /// Make `core` the core with exact linear tails beyond it, written out from its edge
    /// values as far as their decay stays above [`FLUSH_MM`] (the last extent zeroed beyond
    /// them).
    fn write_linear_tails(&mut self, law: &KaoLaw, dx: f64, core: (usize, usize)) {
        let n = self.w.len();
        let (lo, hi) = core;
        let k = law.tangent(0.0);
        let (old_lo, old_hi) = self.extent;
        let (mut a, mut z) = (lo, hi);
        let (edge, mut f) = (self.w[lo], 1.0);
        for j in (0..lo).rev() {
            f *= self.decay[j];
            if f < FLUSH_MM {
                break;
            }
            let v = f * edge;
            (self.w[j], self.p[j], self.tangent[j], self.drift[j]) = (v, k * v, k, f);
            a = j;
        }
        let (edge, mut f) = (self.w[hi - 1], 1.0);
        for j in hi..n {
            f *= self.decay[n - 1 - j];
            if f < FLUSH_MM {
                break;
            }
            let v = f * edge;
            (self.w[j], self.p[j], self.tangent[j], self.drift[j]) = (v, k * v, k, f);
            z = j + 1;
        }
        for j in (old_lo..old_hi).filter(|&j| j < a || j >= z) {
            (self.w[j], self.p[j], self.drift[j]) = (0.0, 0.0, 0.0);
        }
        let tail = |len: usize, edge: f64| Tail {
            edge_ref: edge,
            out_ref: self.decay[len - 1] * edge,
            ratio: self.decay[len - 1],
            energy_ref: edge * edge * (self.tail_bed[len] * dx + self.tail_shear[len]),
            linear: true,
        };
        self.tails = [
            if lo > 0 {
                tail(lo, self.w[lo])
            } else {
                Tail::default()
            },
            if hi < n {
                tail(n - hi, self.w[hi - 1])
            } else {
                Tail::default()
            },
        ];
        self.extent = (a, z);
    }

    /// First half of a Newton step over the core [lo, hi): the tridiagonal system of the free
    /// nodes at the current w (rows of the active nodes: identity; the tails eliminated into
    /// the edge rows), assembled and eliminated forward (Thomas) in one sweep, from the p and
    /// tangent kept at w. Keeps per row the eliminated right-hand side and upper coefficient,
    /// both over the pivot, so that the back substitution is one multiply-add a row. Returns
    /// the largest residual (MPa).
    fn eliminate(&mut self, c: f64, lo: usize, hi: usize) -> f64 {
        let n = self.w.len();
        let [left, right] = self.tails;
        // The core's rows as slices of one length: no bounds checks in the sweep.
        let len = hi - lo;
        let (w, p) = (&self.w[lo..hi][..len], &self.p[lo..hi][..len]);
        let (tangent, active) = (&self.tangent[lo..hi][..len], &self.active[lo..hi][..len]);
        let (upper, rhs_out) = (&mut self.upper[lo..hi][..len], &mut self.rhs[lo..hi][..len]);
        let mut worst: f64 = 0.0;
        // The previous row after elimination: 1 / its pivot (one division a row, the chain's
        // only one), its upper coefficient and its right-hand side.
        let (mut inv, mut up, mut y) = (1.0, 0.0, 0.0);
        for k in 0..len {
            if active[k] {
                (inv, up, y) = (1.0, 0.0, 0.0);
                upper[k] = 0.0;
                rhs_out[k] = 0.0;
                continue;
            }
            let j = lo + k;
            // Free edge: ghost node mirrors the neighbour (w' = 0).
            let (cl, cu) = match (j == 0, j + 1 == n) {
                (true, true) => (0.0, 0.0),
                (true, false) => (0.0, 2.0 * c),
                (false, true) => (2.0 * c, 0.0),
                _ => (c, c),
            };
            let wj = w[k];
            // At the core's edges the outer neighbour is the tail's.
            let (wm, lk) = if k > 0 {
                (w[k - 1], 0.0)
            } else {
                (
                    left.out_ref + left.ratio * (wj - left.edge_ref),
                    cl * left.ratio,
                )
            };
            let (wp, uk) = if k + 1 < len {
                (w[k + 1], 0.0)
            } else {
                (
                    right.out_ref + right.ratio * (wj - right.edge_ref),
                    cu * right.ratio,
                )
            };
            let r = p[k] + (cl + cu) * wj - cl * wm - cu * wp;
            // A plain select, not f64::max: the same for these numbers (a NaN keeps worst).
            worst = if r.abs() > worst { r.abs() } else { worst };
            // Row j is (-cl, t + cl + cu - tails, -cu | -r); the core's first row has nothing
            // before it.
            let f = if k > 0 { -cl * inv } else { 0.0 };
            let pivot = tangent[k] + cl + cu - lk - uk - f * up;
            up = -cu;
            let rhs = -r - f * y;
            // Keep the sweep out of subnormal numbers (see FLUSH_MM).
            y = if rhs.abs() < 1e-200 { 0.0 } else { rhs };
            inv = 1.0 / pivot;
            upper[k] = up * inv;
            rhs_out[k] = y * inv;
        }
        worst
    }

    /// Second half of the Newton step: back substitution, the update of w and of the law
    /// there, in one sweep. Returns the residual left, which is the law's curvature over the
    /// step, p(w + dw) - p(w) - t dw (the rest of the system is linear and solved exactly):
    /// whether the step converged is known without assembling again.
    fn substitute(&mut self, law: &KaoLaw, lo: usize, hi: usize) -> f64 {
        // The core's rows as slices of one length: no bounds checks in the sweep.
        let len = hi - lo;
        let w = &mut self.w[lo..hi][..len];
        let (p, tangent) = (&mut self.p[lo..hi][..len], &mut self.tangent[lo..hi][..len]);
        let base = &mut self.base[lo..hi][..len];
        let active = &self.active[lo..hi][..len];
        let (rhs, upper) = (&self.rhs[lo..hi][..len], &self.upper[lo..hi][..len]);
        let mut worst: f64 = 0.0;
        let mut next = 0.0;
        for k in (0..len).rev() {
            let dw = rhs[k] - upper[k] * next;
            let dw = if dw.abs() < 1e-200 { 0.0 } else { dw };
            next = dw;
            if active[k] {
                continue;
            }
            let wk = w[k] + dw;
            // Far from every contact the dish decays to nothing: flush it to zero before it
            // reaches subnormal numbers, which are a hundred times slower.
            w[k] = if wk.abs() < FLUSH_MM { 0.0 } else { wk };
            let (pk, tk) = expand(law, w[k], &mut base[k]);
            // A plain select, not f64::max: the same for these numbers (a NaN keeps worst).
            let r = (pk - p[k] - tangent[k] * dw).abs();
            worst = if r > worst { r } else { worst };
            (p[k], tangent[k]) = (pk, tk);
        }
        worst
    }

    /// Energy of the layer (N mm): the springs and the shear, summed in the core, from the
    /// force on its edge nodes in the tails.
    pub fn energy(&self, law: &KaoLaw, dx: f64, width: f64) -> f64 {
        let (lo, hi) = self.core;
        if lo >= hi {
            return 0.0;
        }
        let n = self.w.len();
        let mut e: f64 = self.w[lo..hi]
            .iter()
            .zip(&self.p[lo..hi])
            .filter(|(w, _)| **w != 0.0)
            .map(|(&w, &p)| dx * law.energy_from(w, p))
            .sum();
        e += self.w[lo..hi]
            .windows(2)
            .map(|p| 0.5 * self.g * (p[1] - p[0]).powi(2) / dx)
            .sum::<f64>();
        let k = self.g / dx;
        for (t, edge, present) in [
            (&self.tails[0], self.w[lo], lo > 0),
            (&self.tails[1], self.w[hi - 1], hi < n),
        ] {
            if present {
                let dw = edge - t.edge_ref;
                e += t.energy_ref
                    + k * ((t.edge_ref - t.out_ref) * dw + 0.5 * (1.0 - t.ratio) * dw * dw);
            }
        }
        width * e
    }
}

/// Reference grid of the shear-layer calibration: +-6 R_ref at this spacing (mm).
const SHEAR_CALIBRATION_DX: f64 = 0.25;

/// Force (N) of a rigid circle of radius `r` pressed `d` into the bed with a shear layer, on a
/// grid of spacing dx over +-6 r. `layer` carries the warm start between calls.
fn circle_force_shear(law: &KaoLaw, layer: &mut ShearLayer, r: f64, d: f64, width: f64) -> f64 {
    let dx = SHEAR_CALIBRATION_DX;
    let n = layer.len();
    let half = (n / 2) as f64;
    let b: Vec<f64> = (0..n)
        .map(|j| {
            let x = (j as f64 - half) * dx;
            if x.abs() < r {
                (d - (r - (r * r - x * x).sqrt())).max(0.0)
            } else {
                0.0
            }
        })
        .collect();
    let list: Vec<u32> = (0..n as u32).filter(|&j| b[j as usize] > 0.0).collect();
    layer.solve(law, dx, &b, &list);
    (0..n)
        .filter(|&j| layer.active[j])
        .map(|j| layer.pressure(dx, j) * dx * width)
        .sum()
}

/// Calibration with the shear layer in place: K and m such that a rigid cylinder of R_ref on
/// the bare bed with the shear layer follows eq. 13 over 0 < d <= 0.6 R_ref, in least squares
/// (Gauss-Newton on (ln K, m), from the Winkler calibration).
pub fn calibrate_shear(c_d: f64, zeta: f64, width: f64, r_ref: f64, g: f64) -> (f64, f64) {
    const POINTS: usize = 30;
    let n = (12.0 * r_ref / SHEAR_CALIBRATION_DX) as usize + 1;
    let depths: Vec<f64> = (1..=POINTS)
        .map(|j| CALIBRATION_RANGE * r_ref * j as f64 / POINTS as f64)
        .collect();
    let target: Vec<f64> = depths.iter().map(|d| c_d * d.powf(zeta)).collect();
    let curve = |k: f64, m: f64| -> Vec<f64> {
        let law = KaoLaw::new(k, m, 1e-3);
        let mut layer = ShearLayer::new(g, n);
        depths
            .iter()
            .map(|&d| circle_force_shear(&law, &mut layer, r_ref, d, width))
            .collect()
    };
    let (k0, m0) = calibrate_circle(c_d, zeta, width, r_ref);
    let (mut lk, mut m) = (k0.ln(), m0);
    let cost = |f: &[f64]| -> f64 { f.iter().zip(&target).map(|(a, b)| (a - b).powi(2)).sum() };
    let mut f = curve(lk.exp(), m);
    for _ in 0..40 {
        let h = 1e-4;
        let fk = curve((lk + h).exp(), m);
        let fm = curve(lk.exp(), m + h);
        // Normal equations of the 2-parameter Gauss-Newton step.
        let (mut a11, mut a12, mut a22, mut g1, mut g2) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for i in 0..POINTS {
            let jk = (fk[i] - f[i]) / h;
            let jm = (fm[i] - f[i]) / h;
            let r = target[i] - f[i];
            a11 += jk * jk;
            a12 += jk * jm;
            a22 += jm * jm;
            g1 += jk * r;
            g2 += jm * r;
        }
        let det = a11 * a22 - a12 * a12;
        let (mut dk, mut dm) = ((a22 * g1 - a12 * g2) / det, (a11 * g2 - a12 * g1) / det);
        let c0 = cost(&f);
        let mut accepted = false;
        for _ in 0..10 {
            let trial = curve((lk + dk).exp(), m + dm);
            if cost(&trial) < c0 {
                lk += dk;
                m += dm;
                f = trial;
                accepted = true;
                break;
            }
            dk *= 0.5;
            dm *= 0.5;
        }
        if !accepted || (dk.abs() < 1e-9 && dm.abs() < 1e-9) {
            break;
        }
    }
    (lk.exp(), m)
}

#[cfg(test)]
mod shear_tests {
    use super::*;

    #[test]
    fn taylor_extension_stays_within_its_bound() {
        // m of the Winkler and shear-layer calibrations and two far from them.
        for m in [0.5, 0.87, 1.16, 2.5] {
            let law = KaoLaw::new(0.01, m, 1e-3);
            let mut layer = ShearLayer::new(1.0, 1);
            for w0 in [-3.0, 0.004, 0.5, 12.0] {
                layer.w[0] = w0;
                layer.law_at(&law, 0);
                for f in [-1.0, -0.5, 0.3, 1.0] {
                    let w = w0 * (1.0 + f * TAYLOR);
                    layer.w[0] = w;
                    let (p, t) = layer.law_at(&law, 0);
                    let (pe, te) = law.bonded_and_tangent(w);
                    // Bounds of the doc comment: 1e-9 of p, 1e-5 of the tangent.
                    assert!((p - pe).abs() <= 1e-9 * pe.abs(), "m {m} w {w}: {p} {pe}");
                    assert!((t - te).abs() <= 1e-5 * te, "m {m} w {w}: {t} {te}");
                    layer.w[0] = w0;
                }
            }
        }
    }

    /// A flat punch over the nodes `under` at depth d (spacing 0.5 mm), and its force (N/mm).
    fn punch(
        layer: &mut ShearLayer,
        law: &KaoLaw,
        d: f64,
        under: std::ops::RangeInclusive<usize>,
    ) -> f64 {
        let (dx, n) = (0.5, layer.len());
        let mut b = vec![0.0; n];
        b[under.clone()].fill(d);
        let list: Vec<u32> = under.clone().map(|j| j as u32).collect();
        layer.solve(law, dx, &b, &list);
        under.map(|j| layer.pressure(dx, j) * dx).sum()
    }

    #[test]
    fn free_nodes_carry_no_pressure_and_contact_nodes_push() {
        let law = KaoLaw::new(0.01, 1.1, 1e-3);
        let n = 201;
        let mut layer = ShearLayer::new(3.0, n);
        punch(&mut layer, &law, 1.0, 90..=110);
        for j in 0..n {
            let p = layer.pressure(0.5, j);
            if layer.active[j] {
                assert!(p >= -1e-9 && (layer.w[j] - 1.0).abs() < 1e-12);
            } else {
                assert!(p.abs() < 1e-8, "free node {j} p = {p}");
            }
        }
        // The dish: free nodes next to the punch are deflected, decaying away from it.
        assert!(layer.w[89] > 0.5 && layer.w[80] < layer.w[89] && layer.w[0] < layer.w[80]);
        // Symmetry.
        assert!((layer.w[50] - layer.w[150]).abs() < 1e-9);
    }

    #[test]
    fn the_tails_beyond_the_core_are_the_free_layer() {
        // A punch in the middle of a 1 m row: the layer's dish falls inside the linear layer
        // well before the row ends, so the core is a fraction of the row.
        let (law, dx, n) = (KaoLaw::new(0.00728, 1.16, 0.01), 0.5, 2001);
        let mut layer = ShearLayer::new(3.0, n);
        punch(&mut layer, &law, 1.0, 990..=1010);
        let (lo, hi) = layer.core;
        assert!(hi - lo < n / 3 && lo > 0 && hi < n, "core {lo}..{hi}");
        // Every free node, in the core or in a tail, is in equilibrium: the tails written from
        // the decay ratios solve the same equations as the core.
        for j in 0..n {
            if !layer.active[j] {
                let p = layer.pressure(dx, j);
                assert!(p.abs() < 1e-9, "free node {j} p = {p}");
            }
        }
        // The tails' closed-form energies are the sums over their nodes.
        let bed: f64 = (0..n)
            .map(|j| law.energy_from(layer.w[j], layer.p[j]))
            .sum();
        let shear: f64 = layer
            .w
            .windows(2)
            .map(|p| 0.5 * 3.0 * ((p[1] - p[0]) / dx).powi(2) * dx)
            .sum();
        let (e, sum) = (layer.energy(&law, dx, 1.0), dx * bed + shear);

        assert!((e - sum).abs() < 1e-10 * sum, "{e} {sum}");
        // Lifting the punch leaves the layer flat.
        layer.solve(&law, dx, &vec![0.0; n], &[]);
        assert!(layer.w.iter().all(|&w| w == 0.0) && layer.extent == (0, 0));
    }

    #[test]
    fn the_linearised_tails_follow_an_exact_solve() {
        let (law, dx) = (KaoLaw::new(0.00728, 1.16, 0.01), 0.5);
        let mut moved = ShearLayer::new(3.0, 2001);
        punch(&mut moved, &law, 1.0, 990..=1010);
        let (lo, _) = moved.core;
        assert!(!moved.tails[0].linear && moved.deflection(lo - 40) > law.w_reg);
        // 0.4% deeper: within the drift allowed, so the tails are the linearised ones.
        let refreshes = moved.refreshes;
        let f = punch(&mut moved, &law, 1.004, 990..=1010);
        assert_eq!(moved.refreshes, refreshes);
        let mut exact = ShearLayer::new(3.0, 2001);
        let f_exact = punch(&mut exact, &law, 1.004, 990..=1010);
        // The tails' error is second order in the drift: about m (m - 1) / 2 (0.004)^2 of
        // their pressures, 1.5e-6.
        assert!((f - f_exact).abs() < 1e-5 * f_exact, "{f} {f_exact}");
        let (e, e_exact) = (moved.energy(&law, dx, 1.0), exact.energy(&law, dx, 1.0));
        assert!((e - e_exact).abs() < 1e-5 * e_exact, "{e} {e_exact}");
        for j in [lo - 40, lo - 1, 1200, 1600] {
            let (w, w_exact) = (moved.deflection(j), exact.deflection(j));
            assert!(
                (w - w_exact).abs() < 1e-5 * w_exact,
                "node {j}: {w} {w_exact}"
            );
        }
        // 5% deeper is past the drift allowed: solved exactly again.
        punch(&mut moved, &law, 1.05, 990..=1010);
        assert_eq!(moved.refreshes, refreshes + 1);
    }

    #[test]
    fn shear_calibration_matches_physics_md() {
        // physics.md: with the shear layer, m = 1.16 and K = 0.00728 MPa/mm^m for Dragon Skin
        // 20 (E = 0.34, H_s = 80 mm, R_ref = 25 mm).
        let g = 0.34 * 80.0 / 9.0;
        let (k, m) = calibrate_shear(5.813, 1.3, 25.0, 25.0, g);
        assert!((m - 1.16).abs() < 0.03, "m = {m}");
        assert!((k - 0.00728).abs() < 0.0008, "K = {k}");
    }
}
