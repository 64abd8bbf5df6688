//! `squama converge`: error against run time over a ladder of numerical settings.
//!
//! Each run changes the time step cap, the drive speed, the node spacing or rapier's PGS
//! iterations, alone or together; the finest run is the converged reference. For each run:
//! wall time, steps, NRMSE against the closed form and against the reference (RMS of the force
//! difference at the common sample depths over the reference's largest force). The reference
//! has errors of its own; for the node spacing, the one that converges slowest on the shear
//! layer, [`spacing_tail`] estimates the default's distance from the limit.

use std::fmt::Write as _;

use crate::model::Model;
use crate::run::RunOutput;
use crate::scene::SolverSpec;

/// One rung of the ladder.
#[derive(Debug, Clone)]
pub struct Rung {
    pub label: String,
    pub solver: SolverSpec,
}

/// The measured result of one rung.
#[derive(Debug, Clone)]
pub struct Measured {
    pub rung: Rung,
    pub wall_s: f64,
    pub steps: u64,
    pub nrmse_model: f64,
    pub error_vs_reference: f64,
    /// The same difference against the default run (the default's largest force).
    pub error_vs_default: f64,
    pub pareto: bool,
    /// Why the run stopped, if it did (its errors are then NaN).
    pub unstable: Option<String>,
}

/// The ladder around the scene's own settings; the last rung is the reference.
pub fn ladder(base: &SolverSpec) -> Vec<Rung> {
    let mut rungs = vec![Rung {
        label: "default".into(),
        solver: base.clone(),
    }];
    let mut add = |label: String, f: &dyn Fn(&mut SolverSpec)| {
        let mut s = base.clone();
        f(&mut s);
        rungs.push(Rung { label, solver: s });
    };
    for k in [4.0, 2.0, 0.5] {
        add(format!("dt_max x{k}"), &|s| s.dt_max_s *= k);
    }
    for k in [4.0, 2.0, 0.5] {
        add(format!("speed x{k}"), &|s| s.drive_speed_mm_s *= k);
    }
    for k in [2.0, 0.5] {
        add(format!("node spacing x{k}"), &|s| s.node_spacing_mm *= k);
    }
    for k in [0.25, 0.5, 2.0] {
        add(format!("pgs x{k}"), &|s| {
            s.pgs_iterations = ((s.pgs_iterations as f64 * k).round() as usize).max(1)
        });
    }
    add("all coarse".into(), &|s| {
        s.dt_max_s *= 2.0;
        s.drive_speed_mm_s *= 2.0;
        s.node_spacing_mm *= 2.0;
        s.pgs_iterations = (s.pgs_iterations / 2).max(1);
    });
    add("reference (all fine)".into(), &|s| {
        s.dt_max_s *= 0.25;
        s.drive_speed_mm_s *= 0.5;
        s.node_spacing_mm *= 0.5;
        s.pgs_iterations *= 2;
    });
    rungs
}

fn difference(a: &RunOutput, reference: &RunOutput) -> f64 {
    let max = reference
        .curve
        .iter()
        .map(|r| r.force_n)
        .fold(0.0, f64::max);
    let n = a.curve.len().min(reference.curve.len());
    let sum: f64 = (0..n)
        .map(|i| (a.curve[i].force_n - reference.curve[i].force_n).powi(2))
        .sum();
    (sum / n as f64).sqrt() / max
}

/// Run every rung in turn (one at a time, so wall times are comparable).
pub fn run(model: &Model, log: &mut dyn FnMut(&str)) -> Result<Vec<Measured>, String> {
    let rungs = ladder(&model.solver);
    let mut outs = Vec::new();
    for r in &rungs {
        let mut m = model.clone();
        m.solver = r.solver.clone();
        let start = std::time::Instant::now();
        let out = crate::run::run(&m, &mut |_| {});
        let wall = start.elapsed().as_secs_f64();
        match &out {
            Ok(o) => log(&format!(
                "{:<24} {:>9} steps {:>8.2} s",
                r.label, o.summary.steps, wall
            )),
            Err(e) => log(&format!("{:<24} unstable: {}", r.label, e.0)),
        }
        outs.push((out, wall));
    }
    let reference = match &outs.last().expect("a reference rung").0 {
        Ok(o) => o,
        Err(e) => return Err(format!("the reference run is unstable: {}", e.0)),
    };
    let default = outs[0].0.as_ref().ok();
    let mut measured: Vec<Measured> = rungs
        .iter()
        .zip(&outs)
        .map(|(r, (o, wall))| match o {
            Ok(o) => Measured {
                rung: r.clone(),
                wall_s: *wall,
                steps: o.summary.steps,
                nrmse_model: o.summary.nrmse,
                error_vs_reference: difference(o, reference),
                error_vs_default: default.map_or(f64::NAN, |d| difference(o, d)),
                pareto: false,
                unstable: None,
            },
            Err(e) => Measured {
                rung: r.clone(),
                wall_s: *wall,
                steps: 0,
                nrmse_model: f64::NAN,
                error_vs_reference: f64::NAN,
                error_vs_default: f64::NAN,
                pareto: false,
                unstable: Some(e.0.clone()),
            },
        })
        .collect();
    // Pareto front among the non-reference runs: no other run is both faster and closer.
    let k = measured.len() - 1;
    for i in 0..k {
        let (w, e) = (measured[i].wall_s, measured[i].error_vs_reference);
        if !e.is_finite() {
            continue;
        }
        measured[i].pareto = !(0..k).any(|j| {
            j != i
                && measured[j].error_vs_reference.is_finite()
                && measured[j].wall_s <= w
                && measured[j].error_vs_reference <= e
                && (measured[j].wall_s < w || measured[j].error_vs_reference < e)
        });
    }
    Ok(measured)
}

/// A run whose curve differs from the default's by under this (of its peak) is the default's
/// to round-off: the setting it changes does nothing there (the time step of an unscaled
/// scene, whose every sample is one exact step).
const ROUND_OFF: f64 = 1e-12;

/// True when every run whose label starts with `prefix` gives the default's curve.
pub fn no_effect(measured: &[Measured], prefix: &str) -> bool {
    measured
        .iter()
        .filter(|m| m.rung.label.starts_with(prefix))
        .all(|m| m.error_vs_default <= ROUND_OFF)
}

/// Observed order of convergence: least-squares slope of ln(error) against ln(h) over the runs
/// whose label starts with `prefix` (and the default, at h = 1).
pub fn order(measured: &[Measured], prefix: &str) -> Option<f64> {
    let pts: Vec<(f64, f64)> = measured
        .iter()
        .filter_map(|m| {
            let h: f64 = if m.rung.label == "default" {
                1.0
            } else {
                m.rung
                    .label
                    .strip_prefix(prefix)?
                    .trim()
                    .strip_prefix('x')?
                    .parse()
                    .ok()?
            };
            (m.error_vs_reference > 0.0 && m.error_vs_reference.is_finite())
                .then(|| (h.ln(), m.error_vs_reference.ln()))
        })
        .collect();
    if pts.len() < 2 {
        return None;
    }
    let n = pts.len() as f64;
    let (sx, sy) = pts.iter().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n, sy / n);
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    (sxx > 0.0).then(|| sxy / sxx)
}

/// How far the node spacing's rungs put the default from the limit of a vanishing spacing.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SpacingTail {
    /// Differences of the rungs at twice and at half the spacing from the default.
    pub coarse: f64,
    pub fine: f64,
}

impl SpacingTail {
    /// How much the difference falls per halving.
    pub fn ratio(&self) -> f64 {
        self.coarse / self.fine
    }

    /// The default's estimated distance from the limit.
    pub fn tail(&self) -> f64 {
        let r = self.ratio();
        self.fine * r / (r - 1.0)
    }
}

/// The default's distance from the limit of a vanishing node spacing, estimated from the
/// rungs at twice and half the spacing: if the difference between successive rungs falls by
/// r = e(x2, default) / e(default, x0.5) per halving and goes on falling so, the default lies
/// e (1 + 1/r + 1/r^2 + ...) = e r / (r - 1) from the limit, e = e(default, x0.5); all
/// relative to the default's largest force. None when the differences do not fall (r <= 1)
/// or a rung is missing or unstable.
pub fn spacing_tail(measured: &[Measured]) -> Option<SpacingTail> {
    let at = |label: &str| {
        measured
            .iter()
            .find(|m| m.rung.label == label)
            .map(|m| m.error_vs_default)
            .filter(|e| e.is_finite())
    };
    let (coarse, fine) = (at("node spacing x2")?, at("node spacing x0.5")?);
    (fine > 0.0 && coarse > fine).then_some(SpacingTail { coarse, fine })
}

pub fn csv(measured: &[Measured]) -> String {
    let mut s = String::from(
        "run,dt_max_s,drive_speed_mm_s,node_spacing_mm,pgs_iterations,steps,wall_s,\
         nrmse_model,error_vs_reference,error_vs_default,pareto,unstable\n",
    );
    for m in measured {
        let v = &m.rung.solver;
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{},{},{},{},{}",
            m.rung.label,
            v.dt_max_s,
            v.drive_speed_mm_s,
            v.node_spacing_mm,
            v.pgs_iterations,
            m.steps,
            m.wall_s,
            m.nrmse_model,
            m.error_vs_reference,
            m.error_vs_default,
            m.pareto,
            crate::output::csv_text(m.unstable.as_deref().unwrap_or(""))
        );
    }
    s
}

pub fn markdown(measured: &[Measured]) -> String {
    let mut s = String::from(
        "| run | dt_max (s) | speed (mm/s) | dx (mm) | PGS | steps | wall (s) | NRMSE vs closed form | \
         error vs reference | Pareto |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for m in measured {
        let v = &m.rung.solver;
        let _ = writeln!(
            s,
            "| {} | {:.3e} | {} | {} | {} | {} | {:.2} | {:.2}% | {:.3}% | {} |",
            m.rung.label,
            v.dt_max_s,
            v.drive_speed_mm_s,
            v.node_spacing_mm,
            v.pgs_iterations,
            m.steps,
            m.wall_s,
            100.0 * m.nrmse_model,
            100.0 * m.error_vs_reference,
            if m.pareto {
                "yes"
            } else if m.unstable.is_some() {
                "unstable"
            } else {
                ""
            }
        );
    }
    let f = |prefix: &str| {
        if no_effect(measured, prefix) {
            "none (its runs are the default's)".to_string()
        } else {
            order(measured, prefix).map_or("-".to_string(), |x| format!("{x:.2}"))
        }
    };
    let _ = writeln!(
        s,
        "\nObserved order of convergence (slope of ln error against ln h): time step {}, \
         node spacing {}, drive speed {}.",
        f("dt_max"),
        f("node spacing"),
        f("speed")
    );
    let _ = match spacing_tail(measured) {
        Some(t) => writeln!(
            s,
            "\nNode spacing: the rungs at twice and half the default's differ from it by \
             {:.3}% and {:.3}% (a ratio of {:.2} per halving); were that ratio to hold, the \
             default would lie about {:.2}% from the limit of a vanishing spacing, which the \
             reference, at half the spacing, does not reach (a lower bound if the ratio falls \
             at finer spacings).",
            100.0 * t.coarse,
            100.0 * t.fine,
            t.ratio(),
            100.0 * t.tail()
        ),
        None => writeln!(
            s,
            "\nNode spacing: the rungs at twice and half the default's do not show it \
             converging (no estimate of its distance from the limit)."
        ),
    };
    s
}

/// Error against wall time, log-log, with the Pareto front and the default highlighted.
pub fn png(path: &std::path::Path, scene: &str, measured: &[Measured]) -> Result<(), String> {
    use crate::plot::{draw, Axes, Series};
    use plotters::style::{BLACK, BLUE, RED};
    let k = measured.len() - 1;
    let all: Vec<(f64, f64)> = measured[..k]
        .iter()
        .filter(|m| m.error_vs_reference.is_finite())
        .map(|m| (m.wall_s, m.error_vs_reference))
        .collect();
    let mut front: Vec<(f64, f64)> = measured[..k]
        .iter()
        .filter(|m| m.pareto)
        .map(|m| (m.wall_s, m.error_vs_reference))
        .collect();
    front.sort_by(|a, b| a.0.total_cmp(&b.0));
    let default = vec![(measured[0].wall_s, measured[0].error_vs_reference)];
    let title = format!("{scene}: error against the finest run vs wall time");
    draw(
        path,
        &Axes {
            title: &title,
            x_label: "wall time (s)",
            y_label: "error vs reference",
            log: true,
        },
        &[
            Series {
                label: "runs",
                points: all,
                color: BLACK,
                markers: true,
            },
            Series {
                label: "Pareto front",
                points: front,
                color: BLUE,
                markers: false,
            },
            Series {
                label: "default settings",
                points: default,
                color: RED,
                markers: true,
            },
        ],
        &[],
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rung(label: &str, error_vs_default: f64) -> Measured {
        Measured {
            rung: Rung {
                label: label.into(),
                solver: SolverSpec::default(),
            },
            wall_s: 0.0,
            steps: 0,
            nrmse_model: 0.0,
            error_vs_reference: 0.0,
            error_vs_default,
            pareto: false,
            unstable: None,
        }
    }

    #[test]
    fn spacing_tail_sums_the_geometric_series() {
        // First order: the differences halve, and the default is twice as far from the
        // limit as from the rung at half its spacing.
        let m = [
            rung("node spacing x2", 0.02),
            rung("node spacing x0.5", 0.01),
        ];
        let t = spacing_tail(&m).unwrap();
        assert!((t.ratio() - 2.0).abs() < 1e-12 && (t.tail() - 0.02).abs() < 1e-12);
        // Second order: a quarter per halving, a third more than the last difference.
        let m = [
            rung("node spacing x2", 0.04),
            rung("node spacing x0.5", 0.01),
        ];
        assert!((spacing_tail(&m).unwrap().tail() - 0.01 * 4.0 / 3.0).abs() < 1e-12);
        // Not converging, or a rung missing: no estimate.
        let m = [
            rung("node spacing x2", 0.01),
            rung("node spacing x0.5", 0.01),
        ];
        assert_eq!(spacing_tail(&m), None);
        assert_eq!(spacing_tail(&m[..1]), None);
    }
}
