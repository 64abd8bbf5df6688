//! Calibration of the Kao law from the material (physics.md, law 1).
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
//!
//! With the shear layer the bed's force has no closed form: [`calibrate_shear`] fits K and m
//! the same way against the layer's own solve on the bare bed, G_p fixed by the material
//! (physics.md), not fitted.

use super::{KaoLaw, ShearLayer};

/// Depth range of the calibration, as a fraction of R_ref.
pub const CALIBRATION_RANGE: f64 = 0.6;
/// Number of depths in the calibration fit.
const CALIBRATION_POINTS: usize = 60;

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
/// F = 2 h K int_0^a w(x)^m dx, w = d - r + sqrt(r^2 - x^2), a = sqrt(r^2 - (r - d)^2) (r
/// past d = r, where the whole lower half presses); x = a (1 - u^2) removes the endpoint
/// behaviour of w^m, then Simpson's rule in u.
pub fn circle_force(k: f64, m: f64, r: f64, d: f64, width: f64) -> f64 {
    if d <= 0.0 {
        return 0.0;
    }
    let a = crate::indenter::half_chord(r, d);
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

/// How far the bare block of `length` (mm), the cylinder of R_ref at its middle, stays from
/// eq. 13 with the shear layer and the law (K, m): the RMS difference at the calibration's
/// depths over the largest force. The calibration's layer spans +-6 R_ref; a layer so stiff
/// against its springs that its dish reaches past a shorter block's free ends carries less.
pub fn shear_block_error(
    (c_d, zeta, width, r_ref, g): (f64, f64, f64, f64, f64),
    (k, m): (f64, f64),
    length: f64,
) -> f64 {
    let (depths, target) = shear_fit_points(c_d, zeta, r_ref);
    let n = (length / SHEAR_CALIBRATION_DX) as usize + 1;
    let f = shear_curve((k, m), g, n, (r_ref, width), &depths);
    let sum: f64 = f.iter().zip(&target).map(|(a, b)| (a - b).powi(2)).sum();
    let largest = target.iter().copied().fold(0.0, f64::max);
    (sum / SHEAR_FIT_POINTS as f64).sqrt() / largest
}

/// Depths of the shear-layer fit, 0.6 R_ref in [`SHEAR_FIT_POINTS`] steps, and eq. 13 there.
fn shear_fit_points(c_d: f64, zeta: f64, r_ref: f64) -> (Vec<f64>, Vec<f64>) {
    let depths: Vec<f64> = (1..=SHEAR_FIT_POINTS)
        .map(|j| CALIBRATION_RANGE * r_ref * j as f64 / SHEAR_FIT_POINTS as f64)
        .collect();
    let target = depths.iter().map(|d| c_d * d.powf(zeta)).collect();
    (depths, target)
}

/// The bare bed's force with a shear layer of `n` nodes under a cylinder of radius r at each
/// depth in turn (each solve warm-started from the last).
fn shear_curve(
    (k, m): (f64, f64),
    g: f64,
    n: usize,
    (r, width): (f64, f64),
    depths: &[f64],
) -> Vec<f64> {
    let law = KaoLaw::new(k, m, 1e-3);
    let mut layer = ShearLayer::new(g, n);
    depths
        .iter()
        .map(|&d| circle_force_shear(&law, &mut layer, r, d, width))
        .collect()
}

const SHEAR_FIT_POINTS: usize = 30;

/// Calibration with the shear layer in place: K and m such that a rigid cylinder of R_ref on
/// the bare bed with the shear layer follows eq. 13 over 0 < d <= 0.6 R_ref, in least squares
/// (Gauss-Newton on (ln K, m), from the Winkler calibration).
pub fn calibrate_shear(c_d: f64, zeta: f64, width: f64, r_ref: f64, g: f64) -> (f64, f64) {
    const POINTS: usize = SHEAR_FIT_POINTS;
    let n = (12.0 * r_ref / SHEAR_CALIBRATION_DX) as usize + 1;
    let (depths, target) = shear_fit_points(c_d, zeta, r_ref);
    let curve = |k: f64, m: f64| shear_curve((k, m), g, n, (r_ref, width), &depths);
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
    fn a_circle_pressed_past_its_radius_presses_with_its_whole_lower_half() {
        // Past d = r the deflection under |x| < r is d - r + sqrt(r^2 - x^2): midpoint sums
        // of it, and for m = 1 the area d 2r - (2 - pi/2) r^2 in closed form (the review's
        // case, r = 2.5 mm at 10 mm, read 4.87 N with the depth clamped at r).
        let (k, h, r, d) = (0.021788, 25.0, 2.5, 10.0);
        for m in [0.8689, 1.0, 1.16] {
            let n = 200_000;
            let dx = 2.0 * r / n as f64;
            let sum: f64 = (0..n)
                .map(|i| {
                    let x = -r + (i as f64 + 0.5) * dx;
                    (d - r + (r * r - x * x).sqrt()).powf(m) * dx
                })
                .sum();
            let f = circle_force(k, m, r, d, h);
            assert!((f / (k * h * sum) - 1.0).abs() < 1e-6, "m = {m}: {f}");
            if m == 1.0 {
                let area = 2.0 * r * d - (2.0 - std::f64::consts::FRAC_PI_2) * r * r;
                assert!((f / (k * h * area) - 1.0).abs() < 1e-6, "{f}");
            }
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
    fn shear_calibration_matches_physics_md() {
        // physics.md: with the shear layer, m = 1.16 and K = 0.00728 MPa/mm^m for Dragon Skin
        // 20 (E = 0.34, H_s = 80 mm, R_ref = 25 mm).
        let g = 0.34 * 80.0 / 9.0;
        let (k, m) = calibrate_shear(5.813, 1.3, 25.0, 25.0, g);
        // Within the rounding of the quoted digits, and 1% on K.
        assert!((m - 1.16).abs() < 0.005, "m = {m}");
        assert!((k / 0.00728 - 1.0).abs() < 0.01, "K = {k}");
    }
}
