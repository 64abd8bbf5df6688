//! What a scene or a finished run should be read with caution for: conditions the closed
//! form or the node grid cannot describe, and figures past the bounds of a quasi-static,
//! converged answer. Plain sentences, without the scene's name; `squama run`, `check` and
//! `validate` print them, and `summary.json` keeps them under `warnings`.

use crate::model::Model;
use crate::run::Summary;

/// Fewest node spacings across the cylinder's contact before a scene warns.
pub const MIN_CONTACT_NODES: f64 = 5.0;
/// An energy balance open by more than this fraction of the work warns: over three times the
/// most any shipped scene shows but the stick-slip stress case (1.4%, r2.5-deep).
pub const ENERGY_BALANCE: f64 = 0.05;
/// Kinetic energy over this fraction of the work warns: physics.md's bound for a quasi-static
/// answer (the run stops only past `run::NOT_QUASI_STATIC` held over a stretch of travel).
pub const QUASI_STATIC_KE: f64 = 0.01;

/// What the scene alone warns of, before any run.
pub fn of_model(model: &Model) -> Vec<String> {
    let mut w = Vec::new();
    // The cylinder's chord at the final depth, in nodes: under a few the bed cannot resolve it.
    let chord = 2.0 * crate::indenter::half_chord(model.indenter.radius, model.indenter.depth);
    let nodes = chord / model.solver.node_spacing_mm;
    if nodes < MIN_CONTACT_NODES {
        w.push(format!(
            "the indenter's contact at the final depth spans {nodes:.1} node spacings, too few \
             to resolve it; lower solver.node_spacing_mm (now {} mm)",
            model.solver.node_spacing_mm
        ));
    }
    if let Some(row) = &model.scales {
        if row.exits.len() == 1 {
            w.push(
                "a single scale has no neighbour, so it has no d_r1 and eqs. 19 and 36 (a \
                 row's) do not describe it; compare it with eq. 26, fitted up to d_r1"
                    .to_string(),
            );
        } else if row.eta() <= 1.0 {
            w.push(format!(
                "the scales do not overlap (eta = l_s / delta = {:.3} <= 1), and eqs. 19 and 36 \
                 describe rows whose exposed parts lie over their neighbours",
                row.eta()
            ));
        } else if row.tip_reach() <= row.neighbour_face() {
            w.push(format!(
                "at {:.1} deg the scales' tips do not lie over their neighbours (a tip reaches \
                 {:.3} mm along the row from its exit, the neighbour's face leaves the surface \
                 at {:.3} mm), although eta = l_s / delta = {:.3} > 1; eqs. 19 and 36 describe \
                 rows whose exposed parts lie over their neighbours",
                row.angle.to_degrees(),
                row.tip_reach(),
                row.neighbour_face(),
                row.eta()
            ));
        }
    }
    w
}

/// What a finished run warns of: the scene's warnings, then the run's.
pub fn of_run(model: &Model, s: &Summary) -> Vec<String> {
    let mut w = of_model(model);
    if model.scales.is_some() && s.first_scale.is_none() {
        w.push(
            "the indenter touched no scale, so eq. 36 and eq. 19 do not describe this run \
             (check indenter.x_mm and the row's extent)"
                .to_string(),
        );
    }
    if s.energy_balance_error > ENERGY_BALANCE {
        w.push(format!(
            "the energy balance closes only to {:.1}% of the work, an error that falls with the \
             step (in the stress cases, where contacts slide fast and stick again); the force \
             moves far less with it, so compare a run at half solver.dt_max_s (now {:e} s)",
            100.0 * s.energy_balance_error,
            model.solver.dt_max_s
        ));
    }
    if s.max_ke_over_work > QUASI_STATIC_KE {
        let d = s.max_ke_d_mm.unwrap_or(0.0);
        // On the ramp the drive reaches full speed over a light first contact; later it is a
        // snap's (events.csv) or a drive too fast for the row.
        let why = if d < model.solver.ramp_mm {
            " (on the speed ramp, where the work is still small)".to_string()
        } else if s.snaps > 0 {
            format!(
                " (a snap, dynamic by nature, if events.csv has one there: {} in all)",
                s.snaps
            )
        } else {
            String::new()
        };
        w.push(format!(
            "the kinetic energy reached {:.2}% of the work at d = {d:.3} mm{why}, over the 1% \
             of a quasi-static answer; compare a run at half solver.drive_speed_mm_s (now {} \
             mm/s)",
            100.0 * s.max_ke_over_work,
            model.solver.drive_speed_mm_s
        ));
    }
    if let Some(deepest) = s.max_scale_depth_mm.filter(|&y| y >= model.substrate.depth) {
        w.push(format!(
            "a scale reached {deepest:.3} mm down, through the substrate's depth ({} mm): the \
             bed has no floor, so past it the force is too low (a deeper substrate.depth_mm, \
             or a shallower indenter.depth_mm)",
            model.substrate.depth
        ));
    }
    if s.layer_unsettled_solves > 0 {
        w.push(format!(
            "{} shear-layer solves ran out of active-set passes and left the bed unsettled for \
             their step; compare a run at half solver.dt_max_s (now {:e} s)",
            s.layer_unsettled_solves, model.solver.dt_max_s
        ));
    }
    w
}
