//! `squama calibrate`: the refined anchor's global constants, fitted in least squares against
//! the closed form (eq. 36) of the thesis' experimental configurations (2-4).
//!
//! The closed form has two parts, the curve (eq. 36) and the end of the first regime (eq. 19),
//! so the objective is the sum over the scenes of NRMSE^2 + (d_r1 / d_r1,eq.19 - 1)^2, each
//! scene run with the refined anchor and the candidate constants; Nelder-Mead on
//! (relative, ln lateral), relative kept in [0, 1].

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

fn to_refinement(p: [f64; 2]) -> Refinement {
    Refinement {
        relative: p[0].clamp(0.0, 1.0),
        lateral: p[1].exp(),
    }
}

/// Fit the constants; `log` receives every evaluation.
pub fn fit(
    models: &[Model],
    start: Refinement,
    iterations: usize,
    log: &mut dyn FnMut(Refinement, &Errors),
) -> (Refinement, Vec<(f64, f64)>) {
    let mut cost = |p: [f64; 2]| {
        let r = to_refinement(p);
        let e = evaluate(models, r);
        log(r, &e);
        e.iter().map(|(a, b)| a * a + b * b).sum::<f64>()
    };
    let p0 = [start.relative, start.lateral.ln()];
    let mut simplex = [p0, [p0[0] + 0.25, p0[1]], [p0[0], p0[1] + 0.5]];
    let mut f: Vec<f64> = simplex.iter().map(|&p| cost(p)).collect();
    for _ in 0..iterations {
        let mut idx = [0, 1, 2];
        idx.sort_by(|&a, &b| f[a].total_cmp(&f[b]));
        let (b, m, w) = (idx[0], idx[1], idx[2]);
        let c = [
            0.5 * (simplex[b][0] + simplex[m][0]),
            0.5 * (simplex[b][1] + simplex[m][1]),
        ];
        let along = |t: f64| {
            [
                c[0] + t * (simplex[w][0] - c[0]),
                c[1] + t * (simplex[w][1] - c[1]),
            ]
        };
        let r = along(-1.0);
        let fr = cost(r);
        if fr < f[b] {
            let e = along(-2.0);
            let fe = cost(e);
            if fe < fr {
                simplex[w] = e;
                f[w] = fe;
            } else {
                simplex[w] = r;
                f[w] = fr;
            }
        } else if fr < f[m] {
            simplex[w] = r;
            f[w] = fr;
        } else {
            let k = along(0.5);
            let fk = cost(k);
            if fk < f[w] {
                simplex[w] = k;
                f[w] = fk;
            } else {
                for i in [m, w] {
                    simplex[i] = [
                        0.5 * (simplex[i][0] + simplex[b][0]),
                        0.5 * (simplex[i][1] + simplex[b][1]),
                    ];
                    f[i] = cost(simplex[i]);
                }
            }
        }
    }
    let best = (0..3).min_by(|&a, &b| f[a].total_cmp(&f[b])).unwrap_or(0);
    let r = to_refinement(simplex[best]);
    (r, evaluate(models, r))
}
