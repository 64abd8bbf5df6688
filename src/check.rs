//! `squama check`: run many scenes (in parallel over the cores) and tabulate each result
//! against the closed form.

use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

use crate::model::Model;
use crate::run::RunOutput;
use crate::scene::BedPush;

/// One scene's line of the table.
#[derive(Debug, Clone)]
pub struct CheckRow {
    pub scene: String,
    pub variant: String,
    /// The scales' friction coefficient; None unscaled.
    pub friction: Option<f64>,
    pub result: Result<(RunOutput, f64), String>,
    /// Tolerances of the scene's `[check]` table that the result breaks.
    pub violations: Vec<String>,
}

/// How a run that panicked is reported: a bug, never an expected instability.
const INTERNAL: &str = "internal error";

/// What a result breaks of the scene's declared tolerances.
pub fn violations(model: &Model, result: &Result<(RunOutput, f64), String>) -> Vec<String> {
    use crate::scene::Expect;
    let k = &model.check;
    let expect = k.expect.unwrap_or(Expect::Complete);
    let (out, _) = match (result, expect) {
        (Ok(r), Expect::Complete) => r,
        (Ok(_), Expect::Unstable) => return vec!["expected to stop as unstable".to_string()],
        (Err(e), _) if e.starts_with(INTERNAL) => return vec![e.clone()],
        (Err(_), Expect::Unstable) => return Vec::new(),
        (Err(e), Expect::Complete) => return vec![format!("unstable: {e}")],
    };
    let s = &out.summary;
    let dr1 = match (s.d_r1_mm, s.model_d_r1_mm) {
        (Some(a), Some(b)) => Some((a / b - 1.0).abs()),
        _ => None,
    };
    let mut v = Vec::new();
    let mut test = |name: &str, value: Option<f64>, limit: Option<f64>| {
        if let (Some(x), Some(l)) = (value, limit) {
            if x.is_nan() || x > l {
                v.push(format!("{name} {x:.4} > {l}"));
            }
        }
    };
    test("nrmse", Some(s.nrmse), k.max_nrmse);
    test("d_r1 error", dr1, k.max_d_r1_error);
    test("ke/work", Some(s.max_ke_over_work), k.max_ke_over_work);
    test(
        "penetration",
        Some(s.max_penetration_mm),
        k.max_penetration_mm,
    );
    test(
        "equilibrium",
        s.max_equilibrium_error,
        k.max_equilibrium_error,
    );
    test(
        "energy balance",
        Some(s.energy_balance_error),
        k.max_energy_balance_error,
    );
    if let (None, Some(l)) = (s.max_equilibrium_error, k.max_equilibrium_error) {
        v.push(format!(
            "equilibrium: no quasi-static sample to check (tolerance {l})"
        ));
    }
    // A scaled run that never closes a gap that eq. 19 closes before its depth misses a
    // declared d_r1 tolerance, not skips it.
    let due = s.model_d_r1_mm.filter(|&d| d < model.indenter.depth);
    if let (None, Some(_), Some(l)) = (s.d_r1_mm, due, k.max_d_r1_error) {
        v.push(format!("d_r1 never reached (tolerance {l})"));
    }
    if let Some(n) = k.max_unexplained_drops {
        if s.unexplained_drops > n {
            v.push(format!("unexplained drops {} > {n}", s.unexplained_drops));
        }
    }
    v
}

/// `foundation/anchor`, with `/normal` when the bed pushes along the face normal.
fn variant_name(m: &Model) -> String {
    let push = match m.foundation.push {
        BedPush::Vertical => "",
        BedPush::Normal => "/normal",
    };
    format!(
        "{}/{}{push}",
        m.foundation.kind.name(),
        m.anchor.kind.name()
    )
}

/// Workers for [`run_all`]: one per core the system reports, else one.
pub fn threads() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}

/// Run every model, `threads` at a time; rows come back in the models' order.
pub fn run_all(models: Vec<(PathBuf, Model)>, threads: usize) -> Vec<CheckRow> {
    let next = AtomicUsize::new(0);
    let rows: Mutex<Vec<Option<CheckRow>>> = Mutex::new(vec![None; models.len()]);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::SeqCst);
                let Some((_, m)) = models.get(i) else { break };
                let start = std::time::Instant::now();
                // A panic in one scene's run is that row's error, not the end of the table.
                let run = std::panic::AssertUnwindSafe(|| crate::run::run(m, &mut |_| {}));
                let result = match std::panic::catch_unwind(run) {
                    Ok(r) => r
                        .map(|o| (o, start.elapsed().as_secs_f64()))
                        .map_err(|e| e.0),
                    Err(p) => Err(format!("{INTERNAL}: {}", panic_text(&*p))),
                };
                let row = CheckRow {
                    scene: m.name.clone(),
                    variant: variant_name(m),
                    friction: m.scales.as_ref().map(|s| s.friction),
                    violations: violations(m, &result),
                    result,
                };
                rows.lock().expect("no panics while held")[i] = Some(row);
            });
        }
    });
    let mut rows: Vec<CheckRow> = rows
        .into_inner()
        .expect("threads joined")
        .into_iter()
        .map(|r| r.expect("every model ran"))
        .collect();
    // Two files may hold one scene name: their rows say which file is which.
    let names: Vec<String> = rows.iter().map(|r| r.scene.clone()).collect();
    for (row, (path, _)) in rows.iter_mut().zip(&models) {
        if names.iter().filter(|n| **n == row.scene).count() > 1 {
            row.scene = format!("{} ({})", row.scene, path.display());
        }
    }
    rows
}

fn panic_text(p: &(dyn std::any::Any + Send)) -> String {
    p.downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| p.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "a panic".to_string())
}

fn f(v: Option<f64>, digits: usize) -> String {
    v.filter(|x| x.is_finite())
        .map_or("-".to_string(), |x| format!("{x:.digits$}"))
}

fn pct(v: Option<f64>) -> String {
    v.filter(|x| x.is_finite())
        .map_or("-".to_string(), |x| format!("{:.1}", 100.0 * x))
}

const COLUMNS: [&str; 20] = [
    "scene",
    "variant",
    "friction",
    "d_r1_mm",
    "model_d_r1_mm",
    "nrmse_pct",
    "nrmse_regime1_pct",
    "nrmse_regime2_pct",
    "force_10mm_n",
    "model_force_10mm_n",
    "anisotropy",
    "surface_anisotropy",
    "max_ke_over_work",
    "max_penetration_mm",
    "energy_balance_error_pct",
    "unexplained_drops",
    "steps",
    "wall_s",
    "status",
    "tolerances",
];

fn cells(row: &CheckRow) -> Vec<String> {
    let mu = row.friction.map_or("-".to_string(), |x| x.to_string());
    let mut c = vec![row.scene.clone(), row.variant.clone(), mu];
    match &row.result {
        Ok((out, wall)) => {
            let s = &out.summary;
            let at10 = out.at_depth(10.0);
            c.extend([
                f(s.d_r1_mm, 3),
                f(s.model_d_r1_mm, 3),
                pct(Some(s.nrmse)),
                pct(s.nrmse_regime1),
                pct(s.nrmse_regime2),
                f(at10.map(|x| x.0), 1),
                f(at10.map(|x| x.1), 1),
                format!("{:+.3}", s.anisotropy),
                format!("{:+.3}", s.surface_anisotropy),
                format!("{:.2e}", s.max_ke_over_work),
                format!("{:.4}", s.max_penetration_mm),
                pct(Some(s.energy_balance_error)),
                s.unexplained_drops.to_string(),
                s.steps.to_string(),
                format!("{wall:.2}"),
                "ok".to_string(),
            ]);
        }
        Err(why) => {
            c.extend(std::iter::repeat_n("-".to_string(), 15));
            c.push(if why.starts_with(INTERNAL) {
                why.clone()
            } else {
                format!("unstable: {why}")
            });
        }
    }
    c.push(if row.violations.is_empty() {
        "ok".to_string()
    } else {
        row.violations.join("; ")
    });
    c
}

/// The table as markdown.
pub fn markdown(rows: &[CheckRow]) -> String {
    let mut s = format!("| {} |\n", COLUMNS.join(" | "));
    s.push_str(&format!("|{}\n", "---|".repeat(COLUMNS.len())));
    for r in rows {
        s.push_str(&format!("| {} |\n", cells(r).join(" | ")));
    }
    s
}

/// The table as CSV: a missing value is an empty cell (NaN in pandas), and a cell holding a
/// comma or a quote is quoted.
pub fn csv(rows: &[CheckRow]) -> String {
    let mut s = format!("{}\n", COLUMNS.join(","));
    for r in rows {
        let c: Vec<String> = cells(r).into_iter().map(csv_cell).collect();
        s.push_str(&format!("{}\n", c.join(",")));
    }
    s
}

fn csv_cell(x: String) -> String {
    if x == "-" {
        String::new()
    } else {
        crate::output::csv_text(&x)
    }
}

#[cfg(test)]
mod tests {
    use super::csv_cell;

    #[test]
    fn csv_cells_load_in_pandas() {
        assert_eq!(csv_cell("-".into()), "");
        assert_eq!(csv_cell("+0.118".into()), "+0.118");
        assert_eq!(
            csv_cell("unstable: overlap 0.2 mm, raise \"contact_hz\"".into()),
            "\"unstable: overlap 0.2 mm, raise \"\"contact_hz\"\"\""
        );
    }
}
