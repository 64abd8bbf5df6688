//! Writing a run's outputs: CSV, JSON and PNG, each written whole to a temporary name and then
//! renamed into place, only after the run has succeeded.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use serde_json::json;

use crate::model::Model;
use crate::plot::{self, Axes, Marker, Series};
use crate::run::{CurveRow, RunOutput};

/// A text cell of a CSV file: quoted when it holds a comma, a quote or a line break.
pub fn csv_text(x: &str) -> String {
    if x.contains([',', '"', '\n']) {
        format!("\"{}\"", x.replace('"', "\"\""))
    } else {
        x.to_string()
    }
}

/// Render the curve rows as CSV.
pub fn curve_csv(out: &RunOutput) -> String {
    let mut s = CurveRow::COLUMNS.join(",");
    s.push_str(",step\n");
    for r in &out.curve {
        for v in r.values() {
            let _ = write!(s, "{v},");
        }
        let _ = writeln!(s, "{}", r.step);
    }
    s
}

fn scales_csv(out: &RunOutput) -> String {
    let mut s = String::from(
        "scale,d_mm,rotation_deg,anchor_dx_mm,anchor_dy_mm,force_left_n,force_right_n,\
         force_indenter_n\n",
    );
    for r in &out.scales {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{},{}",
            r.scale,
            r.d_mm,
            r.rotation_deg,
            r.anchor_dx_mm,
            r.anchor_dy_mm,
            r.force_left_n,
            r.force_right_n,
            r.force_indenter_n
        );
    }
    s
}

fn foundation_csv(out: &RunOutput) -> String {
    let mut s = String::from("kind,index,x_mm,deflection_mm,force_n,spring_n,pressed_by\n");
    for r in &out.reactions {
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            r.kind, r.index, r.x_mm, r.deflection_mm, r.force_n, r.spring_n, r.pressed_by
        );
    }
    s
}

fn events_csv(out: &RunOutput) -> String {
    let mut s = String::from("step,d_mm,kind,scale,with,force_before_n,force_after_n\n");
    for e in &out.events {
        let with = match (e.scale, e.with_indenter) {
            (None, _) => "",
            (Some(_), true) => "indenter",
            (Some(_), false) => "next_scale",
        };
        let f = |x: f64| {
            if x.is_finite() {
                x.to_string()
            } else {
                String::new()
            }
        };
        let _ = writeln!(
            s,
            "{},{},{},{},{},{},{}",
            e.step,
            e.d_mm,
            e.kind.name(),
            e.scale.map_or(String::new(), |i| i.to_string()),
            with,
            f(e.force_before_n),
            f(e.force_after_n)
        );
    }
    s
}

fn opt(v: Option<f64>) -> serde_json::Value {
    v.filter(|x| x.is_finite())
        .map_or(serde_json::Value::Null, |x| json!(x))
}

/// The summary as JSON.
pub fn summary_json(model: &Model, out: &RunOutput, wall_s: f64) -> serde_json::Value {
    let s = &out.summary;
    json!({
        "scene": model.name,
        "status": "ok",
        "foundation": model.foundation.kind.name(),
        "anchor": model.anchor.kind.name(),
        "bed_push": model.foundation.push.name(),
        "face_ends": model.solver.face_ends.name(),
        "radius_mm": model.indenter.radius,
        "depth_mm": model.indenter.depth,
        "indenter_x_mm": model.indenter.x,
        "squama_version": env!("CARGO_PKG_VERSION"),
        "d_r1_mm": opt(s.d_r1_mm),
        "model_d_r1_mm": opt(s.model_d_r1_mm),
        "first_scale": s.first_scale,
        "nrmse": opt(Some(s.nrmse)),
        "nrmse_regime1": opt(s.nrmse_regime1),
        "nrmse_regime2": opt(s.nrmse_regime2),
        "force_at_10mm_n": opt(out.at_depth(10.0).map(|x| x.0)),
        "model_force_at_10mm_n": opt(out.at_depth(10.0).map(|x| x.1)),
        "anisotropy": s.anisotropy,
        "centroid_offset_mm": s.centroid_offset_mm,
        "surface_anisotropy": s.surface_anisotropy,
        "max_ke_over_work": s.max_ke_over_work,
        "max_ke_d_mm": opt(s.max_ke_d_mm),
        "max_equilibrium_error": opt(s.max_equilibrium_error),
        "quasi_static_samples": s.quasi_static_samples,
        "dt_stable_min_s": opt(Some(s.dt_stable_min_s)),
        "max_penetration_mm": s.max_penetration_mm,
        "max_scale_depth_mm": opt(s.max_scale_depth_mm),
        "energy_balance_error": s.energy_balance_error,
        "kinetic_identity_error": s.kinetic_identity_error,
        "snaps": s.snaps,
        "unexplained_drops": s.unexplained_drops,
        "steps": s.steps,
        "dt_s": s.dt_max_s,
        "dt_min_s": s.dt_min_s,
        "dt_max_s": s.dt_max_s,
        "damping_per_s": s.damping_per_s,
        "damping_max_per_s": s.damping_max_per_s,
        "throttle_min": s.throttle_min,
        "nodes": s.nodes,
        "layer_unsettled_solves": s.layer_unsettled_solves,
        "warnings": s.warnings,
        "wall_s": wall_s,
    })
}

fn curve_png(path: &Path, model: &Model, out: &RunOutput) -> Result<(), String> {
    let sim: Vec<(f64, f64)> = out.curve.iter().map(|r| (r.d_mm, r.force_n)).collect();
    let cf: Vec<(f64, f64)> = out
        .curve
        .iter()
        .map(|r| (r.d_mm, r.model_force_n))
        .collect();
    let mut markers = Vec::new();
    if let Some(x) = out.summary.d_r1_mm {
        markers.push(Marker {
            label: "d_r1 simulated",
            x,
            color: plotters::style::BLUE,
        });
    }
    if let Some(x) = out.summary.model_d_r1_mm {
        markers.push(Marker {
            label: "d_r1 eq. 19",
            x,
            color: plotters::style::RED,
        });
    }
    let title = format!("{}: force against indentation", model.name);
    plot::draw(
        path,
        &Axes {
            title: &title,
            x_label: "d (mm)",
            y_label: "F (N)",
            log: false,
        },
        &[
            Series {
                label: "squama",
                points: sim,
                color: plotters::style::BLUE,
                markers: false,
            },
            Series {
                label: if model.scales.is_some() {
                    "closed form, eq. 36"
                } else {
                    "Kao, eq. 13"
                },
                points: cf,
                color: plotters::style::RED,
                markers: false,
            },
        ],
        &markers,
    )
}

/// Write `(name, bytes)` files into `dir`: every file to a temporary name first, then all
/// renamed into place, so a failure leaves earlier outputs as they were. What would stop a
/// rename (a folder in a file's place) is checked before the first; temporary files are
/// removed on any failure.
pub fn write_all(dir: &Path, files: &[(&str, Vec<u8>)]) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    let tmp = |name: &str| dir.join(format!(".{name}.tmp-{}", std::process::id()));
    let clean = || {
        for (name, _) in files {
            let _ = std::fs::remove_file(tmp(name));
        }
    };
    for (name, bytes) in files {
        let target = dir.join(name);
        if target.is_dir() {
            clean();
            return Err(format!("{}: is a folder, not a file", target.display()));
        }
        if let Err(e) = std::fs::write(tmp(name), bytes) {
            clean();
            return Err(format!("{}: cannot write: {e}", tmp(name).display()));
        }
    }
    for (name, _) in files {
        if let Err(e) = std::fs::rename(tmp(name), dir.join(name)) {
            clean();
            return Err(format!("{}: cannot rename: {e}", dir.join(name).display()));
        }
    }
    Ok(())
}

/// Write every output of a successful run into `dir`, with a copy of the scene file it ran.
pub fn write_run(
    dir: &Path,
    scene: &[u8],
    model: &Model,
    out: &RunOutput,
    wall_s: f64,
) -> Result<(), String> {
    std::fs::create_dir_all(dir).map_err(|e| format!("{}: cannot create: {e}", dir.display()))?;
    let png: PathBuf = dir.join(format!(".curve.tmp-{}.png", std::process::id()));
    let png_bytes = curve_png(&png, model, out)
        .and_then(|_| std::fs::read(&png).map_err(|e| format!("{}: {e}", png.display())));
    let _ = std::fs::remove_file(&png);
    let png_bytes = png_bytes?;
    let summary = serde_json::to_string_pretty(&summary_json(model, out, wall_s))
        .expect("summary serialises");
    write_all(
        dir,
        &[
            ("curve.csv", curve_csv(out).into_bytes()),
            ("scales.csv", scales_csv(out).into_bytes()),
            ("foundation.csv", foundation_csv(out).into_bytes()),
            ("events.csv", events_csv(out).into_bytes()),
            ("summary.json", (summary + "\n").into_bytes()),
            ("curve.png", png_bytes),
            ("scene.toml", scene.to_vec()),
        ],
    )
}

#[cfg(test)]
mod tests {
    use super::write_all;

    #[test]
    fn a_write_that_cannot_finish_changes_nothing_and_leaves_no_temporary_files() {
        let dir = std::env::temp_dir().join(format!("squama-write-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        write_all(
            &dir,
            &[("a.csv", b"old a".to_vec()), ("b.csv", b"old b".to_vec())],
        )
        .unwrap();
        std::fs::remove_file(dir.join("b.csv")).unwrap();
        std::fs::create_dir(dir.join("b.csv")).unwrap();
        let err = write_all(
            &dir,
            &[("a.csv", b"new a".to_vec()), ("b.csv", b"new b".to_vec())],
        );
        assert!(err.unwrap_err().contains("b.csv: is a folder"));
        assert_eq!(std::fs::read(dir.join("a.csv")).unwrap(), b"old a");
        let names: Vec<_> = std::fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().into_string().unwrap())
            .collect();
        assert_eq!(names.len(), 2, "{names:?}");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
