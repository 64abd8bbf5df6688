//! A whole indentation run: drives a [`Simulation`] from first contact to the scene's depth and
//! records what the outputs need (`Recorder`: it reads the simulation, never steps it).

use crate::closed_form::ClosedForm;
use crate::model::Model;
use crate::sim::{Simulation, Unstable, CONTACT_EPS_N};

/// A sample is quasi-static when inertia and damping drag on the scales are below this
/// fraction of the indenter force and no contact slid fast since the last sample.
pub const QUASI_STATIC: f64 = 0.005;
/// Kinetic energy over work past which a run stops as not quasi-static, when it lasts
/// [`NOT_QUASI_STATIC_MM`] of travel: a snap (a tip slipping off) is briefly dynamic, and
/// physics.
pub const NOT_QUASI_STATIC: f64 = 0.05;
/// Travel (mm) over which the kinetic energy must stay over [`NOT_QUASI_STATIC`] of the work
/// for a run to stop: three samples of a 15 mm run (0.075 mm apart). In travel, not samples,
/// so that a shallower run, sampled more densely, is judged alike.
pub const NOT_QUASI_STATIC_MM: f64 = 0.15;
/// Contact overlap, as a fraction of the scale thickness, past which a run stops.
pub const MAX_OVERLAP: f64 = 0.1;
/// A fall of the force between two samples by more than this fraction of the force is a
/// drop, which must coincide with a contact event (a snap) to be physics.
pub const FORCE_DROP: f64 = 0.01;
/// Drops smaller than this (N, on the 25 mm width of Dragon Skin 20; times
/// `Model::force_scale`) are below the contact detection threshold and not judged.
pub const FORCE_DROP_FLOOR_N: f64 = 0.05;

/// One row of `curve.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct CurveRow {
    pub d_mm: f64,
    pub force_n: f64,
    pub model_force_n: f64,
    pub kinetic_energy_nmm: f64,
    pub work_nmm: f64,
    pub stored_energy_nmm: f64,
    /// Energy taken out so far by the numerical damping, and by the contacts (friction and
    /// impacts) (N mm).
    pub damping_loss_nmm: f64,
    pub contact_loss_nmm: f64,
    /// Work of the bed's pushes that it does not store (see `Simulation`) (N mm).
    pub bed_traction_work_nmm: f64,
    /// The part of it at nodes wholly under one face over a step: the free traction of an
    /// inclined face under the vertical push; round-off under the normal push (N mm).
    pub bed_incline_work_nmm: f64,
    /// Energy the bed let go of or caught in a jump, left in the balance's residual (N mm).
    pub released_nmm: f64,
    /// Indenter force through rapier contacts, and from the nodes pressing on it (N).
    pub contact_force_n: f64,
    pub direct_force_n: f64,
    /// Rate of change of the scales' vertical momentum, and the damping drag on them (N).
    pub inertial_force_n: f64,
    pub drag_force_n: f64,
    /// Total vertical load on the substrate's surface, nodes and anchors (N).
    pub reaction_n: f64,
    /// A of the substrate's reactions below the surface, and their centroid's offset from the
    /// axis (see `Simulation::substrate_reactions`); A of the loads on the surface.
    pub anisotropy: f64,
    pub centroid_offset_mm: f64,
    pub surface_anisotropy: f64,
    /// Largest contact overlap in the last step (mm).
    pub penetration_mm: f64,
    pub time_s: f64,
    pub step: u64,
}

impl CurveRow {
    /// Names of the real-valued columns of `curve.csv`, in the order of [`Self::values`]
    /// (`step` follows them).
    pub const COLUMNS: [&'static str; 21] = [
        "d_mm",
        "force_n",
        "model_force_n",
        "kinetic_energy_nmm",
        "work_nmm",
        "stored_energy_nmm",
        "damping_loss_nmm",
        "contact_loss_nmm",
        "bed_traction_work_nmm",
        "bed_incline_work_nmm",
        "released_nmm",
        "contact_force_n",
        "direct_force_n",
        "reaction_n",
        "inertial_force_n",
        "drag_force_n",
        "anisotropy",
        "centroid_offset_mm",
        "surface_anisotropy",
        "penetration_mm",
        "time_s",
    ];

    /// The real-valued columns, in the order of [`Self::COLUMNS`].
    pub fn values(&self) -> [f64; 21] {
        [
            self.d_mm,
            self.force_n,
            self.model_force_n,
            self.kinetic_energy_nmm,
            self.work_nmm,
            self.stored_energy_nmm,
            self.damping_loss_nmm,
            self.contact_loss_nmm,
            self.bed_traction_work_nmm,
            self.bed_incline_work_nmm,
            self.released_nmm,
            self.contact_force_n,
            self.direct_force_n,
            self.reaction_n,
            self.inertial_force_n,
            self.drag_force_n,
            self.anisotropy,
            self.centroid_offset_mm,
            self.surface_anisotropy,
            self.penetration_mm,
            self.time_s,
        ]
    }
}

/// One row of `scales.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleRowSample {
    pub scale: usize,
    pub d_mm: f64,
    pub rotation_deg: f64,
    pub anchor_dx_mm: f64,
    pub anchor_dy_mm: f64,
    pub force_left_n: f64,
    pub force_right_n: f64,
    pub force_indenter_n: f64,
}

/// What changed at a contact, or a drop of the force (`events.csv`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EventKind {
    /// A contact started carrying force.
    Touch,
    /// A contact stopped carrying force (a tip slipping off, a scale sliding off).
    Release,
    /// A contact started sliding fast (over [`SLIDE_SPEEDS`] times the drive speed).
    Slide,
    /// It stopped sliding fast.
    Stick,
    /// The force fell by more than [`FORCE_DROP`] between samples with a contact event (or
    /// one within 20 steps of them) or a fast slide in between, or continuing a snap's fall:
    /// a snap (see `judge_drops`).
    Snap,
    /// Any other such fall: a numerical jump.
    UnexplainedDrop,
}

impl EventKind {
    pub fn name(self) -> &'static str {
        match self {
            EventKind::Touch => "touch",
            EventKind::Release => "release",
            EventKind::Slide => "slide",
            EventKind::Stick => "stick",
            EventKind::Snap => "snap",
            EventKind::UnexplainedDrop => "unexplained_drop",
        }
    }
}

/// One row of `events.csv`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Event {
    /// The step it happened at (a contact's change began; a drop's later sample).
    pub step: u64,
    /// A drop's earlier sample; the step itself for contact events.
    pub from_step: u64,
    pub d_mm: f64,
    pub kind: EventKind,
    /// The scale, for contact events.
    pub scale: Option<usize>,
    /// `indenter` or `next_scale` (the scale of higher index) for contact events.
    pub with_indenter: bool,
    /// Force before and after, for drops (N).
    pub force_before_n: f64,
    pub force_after_n: f64,
}

/// One row of `foundation.csv` at the final depth: a node, or an anchor's bonded strip.
#[derive(Debug, Clone, PartialEq)]
pub struct ReactionRow {
    /// `node` or `anchor`.
    pub kind: &'static str,
    pub index: usize,
    pub x_mm: f64,
    pub deflection_mm: f64,
    /// What the body pressing the node puts on it (N): the surface load.
    pub force_n: f64,
    /// The reaction in the substrate below it (N): the node's Kao spring, or the anchor's
    /// vertical reaction; the anisotropy index is made of these.
    pub spring_n: f64,
    /// `indenter`, `scale <i>`, or empty for a free node.
    pub pressed_by: String,
}

/// Figures of a finished run.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub d_r1_mm: Option<f64>,
    pub model_d_r1_mm: Option<f64>,
    /// Index of the scale the indenter touched first.
    pub first_scale: Option<usize>,
    pub nrmse: f64,
    pub nrmse_regime1: Option<f64>,
    pub nrmse_regime2: Option<f64>,
    /// At the final depth, as in [`CurveRow`].
    pub anisotropy: f64,
    pub centroid_offset_mm: f64,
    pub surface_anisotropy: f64,
    /// Largest kinetic energy of the scales over the indenter's work at the samples past
    /// d = 0, the speed ramp included (no gate on the work, unlike the energy balance).
    pub max_ke_over_work: f64,
    /// Depth of the sample where [`Summary::max_ke_over_work`] was reached (mm); None when
    /// the kinetic energy stayed zero (unscaled).
    pub max_ke_d_mm: Option<f64>,
    /// None when no sample was quasi-static.
    pub max_equilibrium_error: Option<f64>,
    /// Samples that were quasi-static (where equilibrium is checked).
    pub quasi_static_samples: usize,
    pub max_penetration_mm: f64,
    /// Deepest any scale reached below the undeformed surface at the samples (mm); None
    /// unscaled. The bed has no floor: past the substrate's depth the steel would be on it.
    pub max_scale_depth_mm: Option<f64>,
    /// Largest |W + bed traction work - stored - kinetic - dissipated| / W over the samples
    /// where W > 1e-3 depth^2 N mm (times `Model::force_scale`).
    pub energy_balance_error: f64,
    /// Largest |kinetic gain - explicit loads' work - contact impulses' work| / W on the scales
    /// over the same samples (see `Simulation::explicit_work`): whether the contact impulses
    /// read back from rapier are those it applied.
    pub kinetic_identity_error: f64,
    /// Force drops between samples that coincide with a contact event, and those that do not.
    pub snaps: usize,
    pub unexplained_drops: usize,
    pub dt_stable_min_s: f64,
    pub steps: u64,
    pub dt_min_s: f64,
    pub dt_max_s: f64,
    /// The base damping rate, and the largest the snaps raised it to (1/s).
    pub damping_per_s: f64,
    pub damping_max_per_s: f64,
    /// Slowest the drive governor drove, as a fraction of the drive speed (1: never slowed).
    pub throttle_min: f64,
    pub nodes: usize,
    /// Shear-layer solves that ran out of active-set passes (see `ShearLayer::unsettled`).
    pub layer_unsettled_solves: u64,
    /// What the scene and the run warn of ([`crate::warnings::of_run`]).
    pub warnings: Vec<String>,
}

/// Everything a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    pub curve: Vec<CurveRow>,
    pub scales: Vec<ScaleRowSample>,
    pub reactions: Vec<ReactionRow>,
    pub events: Vec<Event>,
    pub summary: Summary,
}

impl RunOutput {
    /// Force and closed-form force at depth `d` (mm), interpolated linearly between the
    /// samples around it; None outside the curve.
    pub fn at_depth(&self, d: f64) -> Option<(f64, f64)> {
        self.curve.windows(2).find_map(|w| {
            (w[0].d_mm <= d && d <= w[1].d_mm).then(|| {
                let t = (d - w[0].d_mm) / (w[1].d_mm - w[0].d_mm).max(1e-300);
                let lerp = |a: f64, b: f64| a + t * (b - a);
                (
                    lerp(w[0].force_n, w[1].force_n),
                    lerp(w[0].model_force_n, w[1].model_force_n),
                )
            })
        })
    }
}

/// Run the scene; `progress` is called with the fraction done at every sample.
pub fn run(model: &Model, progress: &mut dyn FnMut(f64)) -> Result<RunOutput, Unstable> {
    run_observed(model, progress, &mut |_| {})
}

/// Run the scene, handing the state to `observer` after every step (visual logs).
pub fn run_observed(
    model: &Model,
    progress: &mut dyn FnMut(f64),
    observer: &mut dyn FnMut(&Simulation),
) -> Result<RunOutput, Unstable> {
    let cf = ClosedForm::of(model);
    let samples = model.solver.samples;
    let mut sim = Simulation::new(model);
    // At the first step's length the run would take ten times max_steps: say so now, not
    // after max_steps of them. (The stable step can grow later, on a bed whose tangent is
    // stiffest at rest, but not tenfold.)
    let s = &model.solver;
    let dt0 = (s.dt_safety * sim.dt_stable).min(s.dt_max_s);
    let projected = model.indenter.depth / (s.drive_speed_mm_s * dt0);
    if sim.scale_count() > 0 && projected > 10.0 * s.max_steps as f64 {
        return Err(Unstable(format!(
            "would take about {projected:.2e} steps at its first step's length ({dt0:.3e} s), \
             over ten times solver.max_steps ({}): {}",
            s.max_steps,
            step_advice(&sim)
        )));
    }
    let mut rec = Recorder::new(samples, sim.scale_count());
    for k in 0..samples {
        let target = model.indenter.depth * k as f64 / (samples - 1) as f64;
        while let Some(dt) = step_towards(&sim, target) {
            sim.step(dt)?;
            if sim.steps > model.solver.max_steps {
                return Err(too_many_steps(&sim, dt));
            }
            observer(&sim);
            rec.after_step(&sim);
        }
        rec.sample(&mut sim, &cf)?;
        progress((k + 1) as f64 / samples as f64);
    }
    Ok(rec.finish(&sim, &cf))
}

/// What would lengthen a run's steps, named when it takes too many: the cap, where the step is
/// at it, else the masses that set the stable step.
fn step_advice(sim: &Simulation) -> String {
    let s = &sim.model().solver;
    if s.dt_safety * sim.dt_stable >= s.dt_max_s {
        format!(
            "the step is at its cap solver.dt_max_s ({:e} s); raise it, or solver.max_steps",
            s.dt_max_s
        )
    } else {
        "the stable step is short for these masses and stiffnesses; raise solver.mass_scale, or \
         solver.max_steps"
            .to_string()
    }
}

fn too_many_steps(sim: &Simulation, dt: f64) -> Unstable {
    Unstable(format!(
        "over solver.max_steps ({}) steps by d = {:.4} mm of {} mm, at a time step of {dt:.3e} \
         s: {}",
        sim.model().solver.max_steps,
        sim.depth(),
        sim.model().indenter.depth,
        step_advice(sim)
    ))
}

/// The next step towards the depth `target` (mm), None once there. Equal steps up to it:
/// rapier's contact impulses over a step much shorter than the one before are not a force
/// (warm-started impulses dominate). Stability (explicit forces) and contact accuracy
/// (rapier) both bound a step; a snap shortens it by levels (`Simulation::snap_step_divisor`).
fn step_towards(sim: &Simulation, target: f64) -> Option<f64> {
    let solver = &sim.model().solver;
    let speed = sim.speed();
    let left = (target - sim.depth()) / speed;
    if left * speed <= 1e-9 {
        return None;
    }
    let limit = (solver.dt_safety * sim.dt_stable).min(solver.dt_max_s) / sim.snap_step_divisor();
    let free = sim.allowed_dt();
    // A fixed step the explicit bound cannot take is subdivided, never taken whole; with
    // nothing dynamic (unscaled, no fixed step) each sample is one exact step.
    let dt = if free.is_finite() {
        free.min(limit)
    } else {
        free
    };
    Some(if dt.is_finite() {
        left / (left / dt).ceil()
    } else {
        left
    })
}

/// What a run records: the rows of the outputs, the contact events, and the running figures
/// of the summary. It reads the simulation and never steps it.
struct Recorder {
    curve: Vec<CurveRow>,
    scales: Vec<ScaleRowSample>,
    events: Vec<Event>,
    first_scale: Option<usize>,
    d_r1: Option<f64>,
    max_ke_over_work: f64,
    max_ke_d: Option<f64>,
    max_eq: f64,
    quasi_static_samples: usize,
    max_energy_error: f64,
    max_kinetic_error: f64,
    max_scale_depth: f64,
    /// Contact state per scale (bit 0: the indenter, bit 1: the next scale), for events.
    touching: Vec<u8>,
    debounce: Vec<Debounce>,
    /// Force and step of the last sample.
    last_force: f64,
    last_step: u64,
    /// Depth at which the kinetic energy last rose over NOT_QUASI_STATIC of the work.
    dynamic_from: Option<f64>,
    /// A contact slid fast since the last sample, as recorded in events (after
    /// DEBOUNCE_STEPS): for the drops.
    sliding: bool,
    /// A contact slid fast at some step since the last sample: for the quasi-static samples.
    slipped: bool,
}

impl Recorder {
    fn new(samples: usize, n: usize) -> Recorder {
        Recorder {
            curve: Vec::with_capacity(samples),
            scales: Vec::with_capacity(samples * n),
            events: Vec::with_capacity(64),
            first_scale: None,
            d_r1: None,
            max_ke_over_work: 0.0,
            max_ke_d: None,
            max_eq: 0.0,
            quasi_static_samples: 0,
            max_energy_error: 0.0,
            max_kinetic_error: 0.0,
            max_scale_depth: 0.0,
            touching: vec![0u8; n],
            debounce: vec![Debounce::default(); n],
            last_force: 0.0,
            last_step: 0,
            dynamic_from: None,
            sliding: false,
            slipped: false,
        }
    }

    /// After every step: the first scale touched, the end of the first regime (d_r1: that
    /// scale's first contact with a neighbour) and the contact events.
    fn after_step(&mut self, sim: &Simulation) {
        let eps = CONTACT_EPS_N * sim.model().force_scale;
        if self.first_scale.is_none() {
            self.first_scale = sim
                .contacts
                .iter()
                .enumerate()
                .filter(|(_, c)| c.indenter > eps)
                .max_by(|a, b| a.1.indenter.total_cmp(&b.1.indenter))
                .map(|(i, _)| i);
        }
        if let (Some(i), None) = (self.first_scale, self.d_r1) {
            let c = sim.contacts[i];
            if c.left > eps || c.right > eps {
                self.d_r1 = Some(sim.depth());
            }
        }
        let (sliding, slipping) = contact_events(
            sim,
            eps,
            &mut self.touching,
            &mut self.debounce,
            &mut self.events,
        );
        self.sliding |= sliding;
        self.slipped |= slipping;
    }

    /// At every sample: a drop of the force, the energy balance, the checks that stop a run
    /// (not quasi-static, overlapping contacts), equilibrium, and the rows of `curve.csv` and
    /// `scales.csv`.
    fn sample(&mut self, sim: &mut Simulation, cf: &ClosedForm) -> Result<(), Unstable> {
        let model = sim.model();
        let d = sim.depth();
        let f = sim.force();
        let drop = self.last_force - f;
        if !self.curve.is_empty()
            && drop > FORCE_DROP * self.last_force
            && drop > FORCE_DROP_FLOOR_N * model.force_scale
        {
            // Unless a contact slid meanwhile, judged against the contact events once the
            // run is over (see `judge_drops`).
            self.events.push(Event {
                step: sim.steps,
                from_step: self.last_step,
                d_mm: d,
                kind: if self.sliding {
                    EventKind::Snap
                } else {
                    EventKind::UnexplainedDrop
                },
                scale: None,
                with_indenter: false,
                force_before_n: self.last_force,
                force_after_n: f,
            });
        }
        self.last_force = f;
        self.last_step = sim.steps;
        self.sliding = false;
        let slid = std::mem::take(&mut self.slipped);
        let ke = sim.kinetic_energy();
        let work = sim.work;
        let stored = sim.stored_energy();
        let dissipated = sim.dissipated_damping + sim.dissipated_contacts;
        // Energy balance, once the work is well above the energy of the first contact. The bed's
        // jumps (`released_nmm`) are left in the residual: booked as a loss they would cancel
        // the bed's energy out of it, and the balance would check the bodies alone.
        if work > 1e-3 * model.indenter.depth * model.indenter.depth * model.force_scale {
            let error = work + sim.traction_work - stored - ke - dissipated;
            self.max_energy_error = self.max_energy_error.max(error.abs() / work);
            // The scales start at rest: what they gained is what they hold and what the
            // damping took.
            let gain = ke + sim.dissipated_damping;
            let kinetic = gain - sim.explicit_work - sim.contact_work;
            self.max_kinetic_error = self.max_kinetic_error.max(kinetic.abs() / work);
        }
        let (surface, substrate) = (sim.surface_reactions(), sim.substrate_reactions());
        if work > 0.0 && d > 0.0 {
            if ke / work > self.max_ke_over_work {
                self.max_ke_over_work = ke / work;
                self.max_ke_d = Some(d);
            }
            // Past the ramp, a run whose kinetic energy is a sizeable part of the work is not
            // the quasi-static test any more: stop rather than report a dynamic curve.
            self.dynamic_from = if ke > NOT_QUASI_STATIC * work {
                self.dynamic_from.or(Some(d))
            } else {
                None
            };
            // Less a hair: samples 0.15 mm apart in exact arithmetic may round below it.
            let dynamic_mm = self.dynamic_from.map_or(0.0, |d0| d - d0);
            if d > model.solver.ramp_mm && dynamic_mm >= NOT_QUASI_STATIC_MM - 1e-9 {
                return Err(Unstable(format!(
                    "not quasi-static: kinetic energy is {:.1}% of the work at d = {d:.3} mm; \
                     lower solver.drive_speed_mm_s (now {} mm/s) or raise solver.damping_ratio",
                    100.0 * ke / work,
                    model.solver.drive_speed_mm_s
                )));
            }
        }
        // The largest overlap of any step, not only this sample's: a thin scale can be
        // pushed through and out again between two samples.
        if sim.max_penetration > MAX_OVERLAP * model.scales.as_ref().map_or(1.0, |r| r.thickness) {
            return Err(Unstable(format!(
                "contacts overlapped {:.4} mm by d = {d:.3} mm; raise solver.contact_hz (now {}) \
                 or lower solver.dt_max_s",
                sim.max_penetration, model.solver.contact_hz
            )));
        }
        // Equilibrium is checked at quasi-static samples: where inertia and damping drag
        // together are under QUASI_STATIC of the force, and no contact slid fast at any step
        // since the last sample (mid-event, the loads from a step's starting poses lag the
        // motion).
        let quasi_static =
            !slid && (sim.inertial_force.abs() + sim.drag_force.abs()) <= QUASI_STATIC * f;
        if quasi_static && f > 0.0 {
            self.max_eq = self.max_eq.max((f - surface.total).abs() / f);
            self.quasi_static_samples += 1;
        }
        self.curve.push(CurveRow {
            d_mm: d,
            force_n: f,
            model_force_n: cf.force(d.max(0.0)).0,
            kinetic_energy_nmm: ke,
            work_nmm: work,
            stored_energy_nmm: stored,
            damping_loss_nmm: sim.dissipated_damping,
            contact_loss_nmm: sim.dissipated_contacts,
            bed_traction_work_nmm: sim.traction_work,
            bed_incline_work_nmm: sim.incline_work,
            released_nmm: sim.released_energy(),
            contact_force_n: sim.force_contacts,
            direct_force_n: sim.force_direct,
            inertial_force_n: sim.inertial_force,
            drag_force_n: sim.drag_force,
            reaction_n: surface.total,
            anisotropy: substrate.anisotropy(),
            centroid_offset_mm: substrate.centroid_offset(),
            surface_anisotropy: surface.anisotropy(),
            penetration_mm: sim.penetration,
            time_s: sim.time,
            step: sim.steps,
        });
        for (i, (a, c)) in sim.anchors.iter().zip(&sim.contacts).enumerate() {
            let lowest = sim
                .scale_corners(i)
                .iter()
                .map(|p| p.1)
                .fold(f64::MAX, f64::min);
            self.max_scale_depth = self.max_scale_depth.max(-lowest);
            self.scales.push(ScaleRowSample {
                scale: i,
                d_mm: d,
                rotation_deg: a.rotation.to_degrees(),
                anchor_dx_mm: a.ux,
                anchor_dy_mm: a.uy,
                force_left_n: c.left,
                force_right_n: c.right,
                force_indenter_n: c.indenter,
            });
        }
        Ok(())
    }

    /// The run's outputs at its end: drops judged, the final reactions, the summary.
    fn finish(mut self, sim: &Simulation, cf: &ClosedForm) -> RunOutput {
        // Contact events are confirmed DEBOUNCE_STEPS late, drops at samples: step order.
        self.events.sort_by_key(|e| e.step);
        judge_drops(&mut self.events);
        let curve = self.curve;
        let last = *curve.last().expect("at least two samples");
        let mut summary = Summary {
            d_r1_mm: self.d_r1,
            model_d_r1_mm: cf.d_r1(),
            first_scale: self.first_scale,
            nrmse: nrmse(&curve, |_| true).unwrap_or(f64::NAN),
            nrmse_regime1: cf.d_r1().and_then(|dr| nrmse(&curve, |r| r.d_mm <= dr)),
            nrmse_regime2: cf.d_r1().and_then(|dr| nrmse(&curve, |r| r.d_mm > dr)),
            anisotropy: last.anisotropy,
            centroid_offset_mm: last.centroid_offset_mm,
            surface_anisotropy: last.surface_anisotropy,
            max_ke_over_work: self.max_ke_over_work,
            max_ke_d_mm: self.max_ke_d,
            max_equilibrium_error: (self.quasi_static_samples > 0).then_some(self.max_eq),
            quasi_static_samples: self.quasi_static_samples,
            max_penetration_mm: sim.max_penetration,
            max_scale_depth_mm: (sim.scale_count() > 0).then_some(self.max_scale_depth),
            energy_balance_error: self.max_energy_error,
            kinetic_identity_error: self.max_kinetic_error,
            snaps: count(&self.events, EventKind::Snap),
            unexplained_drops: count(&self.events, EventKind::UnexplainedDrop),
            dt_stable_min_s: sim.dt_stable_min,
            steps: sim.steps,
            dt_min_s: sim.dt_min,
            dt_max_s: sim.dt_max,
            damping_per_s: sim.damping_rate(),
            damping_max_per_s: sim.damping_peak,
            throttle_min: sim.throttle_min,
            nodes: sim.nodes.len(),
            layer_unsettled_solves: sim.layer_unsettled_solves(),
            warnings: Vec::new(),
        };
        summary.warnings = crate::warnings::of_run(sim.model(), &summary);
        RunOutput {
            curve,
            scales: self.scales,
            reactions: final_reactions(sim),
            events: self.events,
            summary,
        }
    }
}

/// A contact slides fast when its slip is over this many times the drive speed: a scale
/// sliding off its neighbour or the indenter, not the slow slip of a turning scale.
pub const SLIDE_SPEEDS: f64 = 2.0;

/// Steps a contact's new state must last to be an event: a contact that has just started
/// chatters between a few mN and nothing for a while.
const DEBOUNCE_STEPS: u64 = 20;

/// A contact state waiting to last [`DEBOUNCE_STEPS`].
#[derive(Debug, Clone, Copy, Default)]
struct Debounce {
    state: u8,
    since: u64,
    /// The depth at `since` (mm).
    depth: f64,
}

/// Record the contacts that started or stopped carrying force or sliding fast (and kept to
/// it). Returns whether a contact is sliding fast (as recorded, after [`DEBOUNCE_STEPS`]), and
/// whether one slid fast in this step, recorded or not.
fn contact_events(
    sim: &Simulation,
    eps: f64,
    touching: &mut [u8],
    debounce: &mut [Debounce],
    events: &mut Vec<Event>,
) -> (bool, bool) {
    let (mut sliding, mut slipping) = (false, false);
    let fast = SLIDE_SPEEDS * sim.model().solver.drive_speed_mm_s;
    for (i, c) in sim.contacts.iter().enumerate() {
        let now = u8::from(c.indenter > eps)
            | (u8::from(c.right > eps) << 1)
            | (u8::from(c.indenter > eps && c.slip_indenter > fast) << 2)
            | (u8::from(c.right > eps && c.slip_right > fast) << 3);
        let wait = &mut debounce[i];
        sliding |= touching[i] & 0b1100 != 0;
        slipping |= now & 0b1100 != 0;
        if now == touching[i] {
            wait.state = now;
            continue;
        }
        if now != wait.state {
            *wait = Debounce {
                state: now,
                since: sim.steps,
                depth: sim.depth(),
            };
        }
        if sim.steps - wait.since + 1 < DEBOUNCE_STEPS {
            continue;
        }
        let changed = now ^ touching[i];
        for (bit, with_indenter, on, off) in [
            (1u8, true, EventKind::Touch, EventKind::Release),
            (2, false, EventKind::Touch, EventKind::Release),
            (4, true, EventKind::Slide, EventKind::Stick),
            (8, false, EventKind::Slide, EventKind::Stick),
        ] {
            if changed & bit != 0 {
                events.push(Event {
                    step: wait.since,
                    from_step: wait.since,
                    d_mm: wait.depth,
                    kind: if now & bit != 0 { on } else { off },
                    scale: Some(i),
                    with_indenter,
                    force_before_n: f64::NAN,
                    force_after_n: f64::NAN,
                });
            }
        }
        touching[i] = now;
    }
    (sliding, slipping)
}

/// A drop between two samples is a snap when a contact slid fast between them (marked as it
/// happens), when a contact event began between them (or within [`DEBOUNCE_STEPS`] of them),
/// or when it continues, sample after sample, a fall that began
/// as a snap (the row settling after it); the others stay unexplained.
fn judge_drops(events: &mut [Event]) {
    let contacts: Vec<u64> = events
        .iter()
        .filter(|e| e.scale.is_some())
        .map(|e| e.step)
        .collect();
    let mut snap_ended_at = None;
    for e in events.iter_mut() {
        if e.kind == EventKind::Snap {
            snap_ended_at = Some(e.step);
        }
        if e.kind != EventKind::UnexplainedDrop {
            continue;
        }
        let start = e.from_step.saturating_sub(DEBOUNCE_STEPS);
        let end = e.step + DEBOUNCE_STEPS;
        if contacts.iter().any(|&s| (start..=end).contains(&s))
            || snap_ended_at == Some(e.from_step)
        {
            e.kind = EventKind::Snap;
            snap_ended_at = Some(e.step);
        }
    }
}

fn count(events: &[Event], kind: EventKind) -> usize {
    events.iter().filter(|e| e.kind == kind).count()
}

/// Root-mean-square of F - F_model over the selected rows, over max F_model of the whole curve.
pub fn nrmse(curve: &[CurveRow], keep: impl Fn(&CurveRow) -> bool) -> Option<f64> {
    let max = curve.iter().map(|r| r.model_force_n).fold(0.0, f64::max);
    let (sum, count) = curve
        .iter()
        .filter(|r| keep(r))
        .fold((0.0, 0usize), |(s, c), r| {
            (s + (r.force_n - r.model_force_n).powi(2), c + 1)
        });
    (count > 0 && max > 0.0).then(|| (sum / count as f64).sqrt() / max)
}

fn final_reactions(sim: &Simulation) -> Vec<ReactionRow> {
    let nodes = &sim.nodes;
    let mut rows: Vec<ReactionRow> = (0..nodes.len())
        .map(|j| ReactionRow {
            kind: "node",
            index: j,
            x_mm: nodes.x(j),
            deflection_mm: sim.node_deflection(j),
            force_n: sim.node_force(j),
            spring_n: sim.node_spring(j),
            pressed_by: match nodes.owner[j] {
                crate::foundation::FREE => String::new(),
                crate::foundation::INDENTER => "indenter".to_string(),
                i => format!("scale {i}"),
            },
        })
        .collect();
    // Face ends that are nodes of the shear layer: a point push, no spring of their own.
    for (slot, end) in nodes.ends.iter().enumerate().filter(|(_, e)| e.on) {
        rows.push(ReactionRow {
            kind: "face_end",
            index: slot / 2,
            x_mm: end.x,
            deflection_mm: end.w,
            force_n: end.force,
            spring_n: 0.0,
            pressed_by: format!("scale {}", slot / 2),
        });
    }
    for (i, a) in sim.anchors.iter().enumerate() {
        rows.push(ReactionRow {
            kind: "anchor",
            index: i,
            x_mm: sim.anchor_point(i).0,
            deflection_mm: -a.uy,
            force_n: a.fy,
            spring_n: a.fy,
            pressed_by: format!("scale {i}"),
        });
    }
    rows
}
