//! `squama calibrate`: the refined anchor's fitted constant `relative`, in least squares
//! against the closed form (eq. 36) of the thesis' experimental configurations (2-4).
//!
//! The closed form has two parts, the curve (eq. 36) and the end of the first regime (eq. 19),
//! so the objective is the sum over the scenes of NRMSE^2 + (d_r1 / d_r1,eq.19 - 1)^2, each
//! scene run with the refined anchor and the candidate constant. `relative` is a fraction in
//! [0, 1]: a scan of it in tenths, then golden-section search around the best of the scan.
//! The other constant, `lateral`, is derived (`anchor::EDGEWISE_OVER_BROADSIDE`).

use crate::anchor::Refinement;
use crate::model::Model;
use crate::scene::AnchorKind;

/// Per scene: (NRMSE, relative d_r1 error).
pub type Errors = [(f64, f64)];

/// (NRMSE, relative d_r1 error) of each model run with the refined anchor and `r`, in
/// parallel; infinite for a run that fails or never ends its first regime.
pub fn evaluate(models: &[Model], r: Refinement) -> Vec<(f64, f64)> {
    std::thread::scope(|s| {
        let handles: Vec<_> = models
            .iter()
            .map(|m| {
                s.spawn(move || {
                    let mut m = m.clone();
                    m.anchor.kind = AnchorKind::Refined;
                    m.anchor.refinement = r;
                    crate::run::run(&m, &mut |_| {}).map_or((f64::INFINITY, f64::INFINITY), |o| {
                        let s = o.summary;
                        let dr1 = match (s.d_r1_mm, s.model_d_r1_mm) {
                            (Some(a), Some(b)) => a / b - 1.0,
                            _ => f64::INFINITY,
                        };
                        (s.nrmse, dr1)
                    })
                })
            })
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().unwrap_or((f64::INFINITY, f64::INFINITY)))
            .collect()
    })
}

/// Fit `relative` with `iterations` golden-section steps after the scan; `log` receives
/// every evaluation.
pub fn fit(
    models: &[Model],
    iterations: usize,
    log: &mut dyn FnMut(Refinement, &Errors),
) -> (Refinement, Vec<(f64, f64)>) {
    let at = |relative: f64| Refinement { relative };
    let relative = minimise_fraction(
        |relative| {
            let e = evaluate(models, at(relative));
            log(at(relative), &e);
            e.iter().map(|(a, b)| a * a + b * b).sum::<f64>()
        },
        iterations,
    );
    let r = at(relative);
    (r, evaluate(models, r))
}

/// The minimum of `cost` over [0, 1]: the best of a scan in tenths, refined by `iterations`
/// golden-section steps over the tenths either side of it.
fn minimise_fraction(mut cost: impl FnMut(f64) -> f64, iterations: usize) -> f64 {
    let scan: Vec<f64> = (0..=10).map(|i| cost(i as f64 / 10.0)).collect();
    let best = (0..scan.len())
        .min_by(|&a, &b| scan[a].total_cmp(&scan[b]))
        .unwrap_or(0);
    let (mut lo, mut hi) = (
        best.saturating_sub(1) as f64 / 10.0,
        (best + 1).min(10) as f64 / 10.0,
    );
    let g = 0.5 * (5f64.sqrt() - 1.0);
    let (mut a, mut b) = (hi - g * (hi - lo), lo + g * (hi - lo));
    let (mut fa, mut fb) = (cost(a), cost(b));
    for _ in 0..iterations {
        if fa <= fb {
            hi = b;
            (b, fb) = (a, fa);
            a = hi - g * (hi - lo);
            fa = cost(a);
        } else {
            lo = a;
            (a, fa) = (b, fb);
            b = lo + g * (hi - lo);
            fb = cost(b);
        }
    }
    // The scan's best may lie at a bound, outside the golden points.
    let (x, f) = if fa <= fb { (a, fa) } else { (b, fb) };
    if scan[best] < f {
        best as f64 / 10.0
    } else {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::minimise_fraction;

    #[test]
    fn finds_an_interior_minimum_and_one_at_a_bound() {
        let x = minimise_fraction(|x| (x - 0.4528).powi(2), 12);
        // 12 steps shrink the 0.2 bracket to 0.2 * 0.618^12 = 6.2e-4, and the point returned
        // lies inside it, 0.618 of its width at most from either end: within 3.8e-4.
        assert!((x - 0.4528).abs() < 6e-4, "{x}");
        assert_eq!(minimise_fraction(|x| -x, 12), 1.0);
        assert_eq!(minimise_fraction(|x| x, 12), 0.0);
    }
}
