//! The simulation state: rapier bodies for the scales and the indenter, the foundation nodes
//! and the anchors, advanced one step at a time from a [`Model`].
//!
//! Each step reads the model and writes this state; it allocates nothing and does no I/O.
//! Forces of the foundation and anchors are explicit (computed from the poses at the start of
//! the step), so the step is limited by the explicit stability bound 2 / omega_max, with
//! omega_max estimated from the current tangent stiffnesses and masses (Gershgorin bound on
//! each scale's 3x3 stiffness); rapier's contacts are solved implicitly.
//!
//! Here: the state and the step (drive, damping, time step). Apart: `loads` (the foundation's
//! and the anchors' forces and stiffnesses), `contacts` (reading rapier's contacts),
//! `energy` (what the bed and anchors store, the bed's work) and `reactions` (the substrate's
//! reactions and the anisotropy index).

use rapier2d::prelude::*;

use crate::anchor::{AnchorLaw, Turn};
use crate::foundation::{KaoLaw, LawCache, NodeRow, ShearLayer, FREE, INDENTER};
use crate::indenter::first_contact_height;
use crate::model::{Model, ScaleRow};
use crate::scale::{Pose, ScaleShape};
use crate::scene::{FaceEnds, FoundationKind, SolverSpec};

mod contacts;
mod energy;
mod loads;
mod reactions;

pub use contacts::ContactPoint;
pub use reactions::Reactions;

/// Damping ratio of rapier's soft contacts. Their frequency is `solver.contact_hz`: far above
/// rapier's default 30 Hz, which lets the indenter sink through the scales (rapier-notes.md).
const CONTACT_DAMPING: f64 = 1.0;
/// Gap (mm) within which rapier makes speculative contacts. A scale snapping off the 2.5 mm
/// indenter strikes its neighbour at a few m/s, 0.1-0.5 mm a step: at rapier's 0.02 mm it
/// arrived unseen and overlapped 0.098 mm (r2.5-deep); at 0.1 mm, 0.0055 mm.
const PREDICTION_MM: f64 = 0.1;
/// Contact force below which a pair is taken as not carrying load (N, on the 25 mm width of
/// Dragon Skin 20; times `Model::force_scale`).
pub const CONTACT_EPS_N: f64 = 1e-3;
/// Kinetic energy over work above which the damping grows (see `adapt_damping`). Quasi-static
/// stretches run at 1e-5 to 1e-4; a snap releases up to a quarter of the work.
pub const SNAP_ONSET: f64 = 1e-3;
/// Most a snap divides the step by: below about 5e-6 s rapier's contact with a lightly loaded
/// scale chatters (exposed48 at 2e-6 s reads zero force at most samples).
pub const SNAP_MAX_DIVISOR: f64 = 8.0;
/// Damping drag, as a fraction of the indenter force, above which the drive slows down past
/// the ramp (see `govern_drive`): the drag is the part of the force that is not quasi-static.
pub const DRAG_LIMIT: f64 = 0.05;
/// Slowest the governor drives, as a fraction of the drive speed.
pub const THROTTLE_MIN: f64 = 0.05;
/// Relative change of the throttle per step: an e-fold in 1,000 steps (0.1 s at 1e-4 s).
const THROTTLE_RATE: f64 = 1e-3;
/// Gap between indenter and first contact at the start of a run (mm).
pub const APPROACH_MM: f64 = 0.02;

/// Loads and stiffness on one scale from the foundation and its anchor, about its centre of
/// mass, in (x, y, rotation).
#[derive(Debug, Clone, Copy, Default)]
struct Load {
    fx: f64,
    fy: f64,
    tau: f64,
    kxx: f64,
    kyy: f64,
    kpp: f64,
    kxp: f64,
    kyp: f64,
    kxy: f64,
}

impl Load {
    /// The stiffness of a vertical spring `k` (N/mm) acting `rx` (mm) along x from the centre.
    #[inline]
    fn add_vertical_stiffness(&mut self, k: f64, rx: f64) {
        self.kyy += k;
        self.kyp += k * rx;
        self.kpp += k * rx * rx;
    }
}

/// Contact forces on one scale (N, magnitudes of the contact force vectors) in the last step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ScaleContacts {
    pub indenter: f64,
    /// From scale i - 1.
    pub left: f64,
    /// From scale i + 1.
    pub right: f64,
    /// Fastest slip (mm/s) at the contact with the indenter, and with scale i + 1.
    pub slip_indenter: f64,
    pub slip_right: f64,
}

/// The anchor state of one scale.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct AnchorState {
    /// Rotation theta_T (rad, positive when the tip goes down).
    pub rotation: f64,
    /// Displacement of the joint from rest (mm).
    pub ux: f64,
    pub uy: f64,
    /// Reaction of the substrate on the scale at the joint (N).
    pub fx: f64,
    pub fy: f64,
    /// Restoring torque (N mm).
    pub torque: f64,
}

/// The row of scales: their shape, anchor law, rapier bodies and rest state.
struct Row {
    shape: ScaleShape,
    anchor: AnchorLaw,
    bodies: Vec<RigidBodyHandle>,
    rest: Vec<Pose>,
    /// Each anchor's joint at rest (mm).
    rest_anchor: Vec<(f64, f64)>,
}

impl Row {
    /// The scales as rapier cuboids at rest, damped at `damping` (1/s), and their anchor law.
    fn new(
        model: &Model,
        r: &ScaleRow,
        shape: ScaleShape,
        damping: f64,
        world: &mut PhysicsWorld,
    ) -> Row {
        let ind = &model.indenter;
        let anchor = AnchorLaw::new(model, r);
        let density = shape.mass / (r.total() * r.thickness);
        let mut bodies = Vec::with_capacity(r.exits.len());
        let mut rest = Vec::with_capacity(r.exits.len());
        for i in 0..r.exits.len() {
            let pose = shape.rest_pose(r, i);
            let body = world.bodies.insert(
                RigidBodyBuilder::dynamic()
                    // x from the indenter axis, where the contacts are.
                    .translation(Vector::new(pose.x - ind.x, pose.y))
                    .rotation(pose.angle)
                    .linear_damping(damping)
                    .angular_damping(damping)
                    .can_sleep(false)
                    .build(),
            );
            world.colliders.insert_with_parent(
                ColliderBuilder::cuboid(shape.half_length, shape.half_thickness)
                    .density(density)
                    .friction(r.friction)
                    .user_data(i as u128)
                    .build(),
                body,
                &mut world.bodies,
            );
            bodies.push(body);
            rest.push(pose);
        }
        let rest_anchor = rest.iter().map(|p| p.apply(shape.anchor_x, 0.0)).collect();
        Row {
            shape,
            anchor,
            bodies,
            rest,
            rest_anchor,
        }
    }
}

/// Why a run stopped.
#[derive(Debug, Clone, PartialEq)]
pub struct Unstable(pub String);

/// The mutable state of one run.
pub struct Simulation<'m> {
    model: &'m Model,
    world: PhysicsWorld,
    indenter: RigidBodyHandle,
    row: Option<Row>,
    pub nodes: NodeRow,
    /// The shear layer's solved field, when the model has one.
    shear: Option<ShearLayer>,
    /// The nodes' deflections and owners at the last evaluation, for the bed's work.
    prev_w: Vec<f64>,
    prev_owner: Vec<u32>,
    /// The nodes pressed at the last evaluation (a [`NodeRow::span`]).
    prev_span: (usize, usize),
    /// The nodes' cover and pressing face height, and the scales' poses, at the last
    /// evaluation, for the work of the bed on the scales.
    prev_cover: Vec<f64>,
    prev_face_x: Vec<f64>,
    prev_face_y: Vec<f64>,
    prev_poses: Vec<Pose>,
    /// The face ends at the last evaluation (empty unless they are the layer's nodes).
    prev_ends: Vec<crate::foundation::FaceEnd>,
    /// The indenter axis' height at the last evaluation (mm).
    prev_y_axis: f64,
    /// Each scale's (vx, vy, omega) before the current step.
    velocities: Vec<(f64, f64, f64)>,
    /// (sin, cos) of each scale's turn since the last evaluation.
    turns: Vec<(f64, f64)>,
    /// Each node's reaction (N) now and at the last evaluation (shear layer).
    node_f: Vec<f64>,
    prev_f: Vec<f64>,
    /// The nodes whose reaction is not zero, now and at the last evaluation, in order: the
    /// only ones the bed's work needs.
    loaded: Vec<u32>,
    prev_loaded: Vec<u32>,
    law: KaoLaw,
    area: f64,
    loads: Vec<Load>,
    pub anchors: Vec<AnchorState>,
    /// Torsion (torque, tangent) of each neighbour pair (i, i + 1) on scale i.
    pair_torsion: Vec<(f64, f64)>,
    /// Each anchor's strip law, horizontal and vertical, and the torsional springs' kappa, of
    /// each scale's own rotation and each neighbour pair's, about their last exact evaluation.
    strip_laws: Vec<[LawCache; 2]>,
    own_springs: Vec<LawCache>,
    pair_springs: Vec<LawCache>,
    /// Each scale's rotation from rest, with its sine and cosine.
    own_turns: Vec<Turn>,
    pub contacts: Vec<ScaleContacts>,
    poses: Vec<Pose>,
    /// Scratch: the rotations, for the row's torsion energy.
    rotations: Vec<f64>,
    /// Axis height at first contact (the origin of d) and now.
    pub y_touch: f64,
    pub y_axis: f64,
    /// Indenter force from rapier contacts and from the nodes under it (N, upward on it).
    pub force_contacts: f64,
    pub force_direct: f64,
    /// Largest overlap reported by any contact in the last step, and over the run (mm).
    pub penetration: f64,
    pub max_penetration: f64,
    /// Stable time step of the current state (s).
    pub dt_stable: f64,
    pub time: f64,
    pub steps: u64,
    pub dt_min: f64,
    pub dt_max: f64,
    /// Damping rate of the last step, the settings' base rate and cap, and the largest used
    /// (1/s).
    damping: f64,
    damping_base: f64,
    damping_cap: f64,
    pub damping_peak: f64,
    /// Fraction of the drive speed the indenter moves at now, and the smallest so far.
    throttle: f64,
    pub throttle_min: f64,
    /// External work of the indenter so far (trapezoidal in its force) (N mm).
    pub work: f64,
    /// Keep the indenter where it is (benchmarks of a fixed state).
    pub hold: bool,
    /// Length of the last step (s).
    pub last_dt: f64,
    /// Energy taken out by the numerical damping and by the contacts (friction, impacts),
    /// accumulated over the run (N mm).
    pub dissipated_damping: f64,
    pub dissipated_contacts: f64,
    /// The work on the scales, at each step's mean velocities, of the explicit loads and of
    /// the contact impulses read back, summed over the steps (N mm). Their sum is the kinetic
    /// energy the scales gained in rapier's steps, before its damping (the kinetic energy now
    /// plus `dissipated_damping`), when the impulses read are those rapier applied.
    pub explicit_work: f64,
    pub contact_work: f64,
    /// Work of every push on the bed over the steps so far (trapezoidal), and the bed's energy
    /// when they started (NaN before the first evaluation) (N mm): see
    /// [`Self::released_energy`].
    absorbed: f64,
    bed_energy_start: f64,
    /// Work of the bed's pushes on the bodies that the bed does not store (see
    /// [`crate::foundation::NodeRow`] and `account_bed_energy`) (N mm).
    pub traction_work: f64,
    /// The part of `traction_work` at nodes pushing one face with their whole strip at both
    /// ends of a step (no face end, no takeover): an inclined face's free traction (N mm).
    pub incline_work: f64,
    /// Rate of change of the scales' vertical momentum over the last step (N): the part of the
    /// indenter force that goes into accelerating them.
    pub inertial_force: f64,
    /// Vertical drag of the numerical damping on the scales (N, positive up).
    pub drag_force: f64,
    /// Smallest stable time step estimated during the run (s).
    pub dt_stable_min: f64,
}

impl<'m> Simulation<'m> {
    /// Build the state at rest, the indenter `APPROACH_MM` above first contact.
    pub fn new(model: &'m Model) -> Simulation<'m> {
        let solver = &model.solver;
        let mut world = engine(solver);
        let width = model.substrate.width;
        let shape = model
            .scales
            .as_ref()
            .map(|r| ScaleShape::new(r, width, model.mass_scale));
        let y_touch = first_contact_height(model, shape.as_ref());
        let y_axis = y_touch + APPROACH_MM;
        let ind = &model.indenter;
        let indenter = world.bodies.insert(
            RigidBodyBuilder::kinematic_position_based()
                .translation(Vector::new(0.0, y_axis))
                .build(),
        );
        let mu = model.scales.as_ref().map_or(0.0, |r| r.friction);
        world.colliders.insert_with_parent(
            ColliderBuilder::ball(ind.radius)
                .friction(mu)
                .user_data(u128::from(INDENTER))
                .build(),
            indenter,
            &mut world.bodies,
        );

        // Damping rate 2 zeta omega_ref, omega_ref = sqrt(h l_e K / m): the anchor's secant
        // stiffness at 1 mm over the scale mass.
        let law = model.foundation.law;
        let (mut damping, mut damping_cap) = (0.0, 0.0);
        let row = model.scales.as_ref().zip(shape).map(|(r, shape)| {
            let omega_ref = (width * r.embedded * law.k / shape.mass).sqrt();
            damping = 2.0 * solver.damping_ratio * omega_ref;
            damping_cap = 2.0 * solver.snap_damping_ratio * omega_ref;
            Row::new(model, r, shape, damping, &mut world)
        });

        let mut nodes = Self::node_row(model, row.as_ref());
        if model.solver.face_ends == FaceEnds::Nodes {
            nodes.insert_ends(row.as_ref().map_or(0, |r| r.bodies.len()));
        }
        let prev_ends = nodes.ends.clone();
        let shear = (model.foundation.kind == FoundationKind::ShearLayer)
            .then(|| ShearLayer::new(model.foundation.shear, nodes.len()));
        let n_nodes = nodes.len();
        let n = row.as_ref().map_or(0, |r| r.bodies.len());
        let poses = row.as_ref().map_or(Vec::new(), |r| r.rest.clone());
        let mut sim = Simulation {
            model,
            world,
            indenter,
            row,
            nodes,
            shear,
            prev_w: vec![0.0; n_nodes],
            prev_owner: vec![FREE; n_nodes],
            prev_span: (0, 0),
            prev_cover: vec![1.0; n_nodes],
            prev_face_x: vec![0.0; n_nodes],
            prev_face_y: vec![0.0; n_nodes],
            node_f: vec![0.0; n_nodes],
            prev_f: vec![0.0; n_nodes],
            loaded: Vec::with_capacity(n_nodes),
            prev_loaded: Vec::with_capacity(n_nodes),
            law,
            area: 0.0,
            loads: vec![Load::default(); n],
            anchors: vec![AnchorState::default(); n],
            pair_torsion: vec![(0.0, 0.0); n.saturating_sub(1)],
            strip_laws: vec![[LawCache::default(); 2]; n],
            own_springs: vec![LawCache::default(); n],
            pair_springs: vec![LawCache::default(); n.saturating_sub(1)],
            own_turns: vec![Turn::new(0.0); n],
            contacts: vec![ScaleContacts::default(); n],
            rotations: vec![0.0; n],
            prev_poses: poses.clone(),
            prev_ends,
            prev_y_axis: y_axis,
            velocities: vec![(0.0, 0.0, 0.0); poses.len()],
            turns: vec![(0.0, 1.0); poses.len()],
            poses,
            y_touch,
            y_axis,
            force_contacts: 0.0,
            force_direct: 0.0,
            penetration: 0.0,
            max_penetration: 0.0,
            dt_stable: f64::INFINITY,
            time: 0.0,
            steps: 0,
            dt_min: f64::INFINITY,
            dt_max: 0.0,
            damping,
            damping_base: damping,
            damping_cap,
            damping_peak: damping,
            throttle: 1.0,
            throttle_min: 1.0,
            work: 0.0,
            hold: false,
            last_dt: 0.0,
            dissipated_damping: 0.0,
            dissipated_contacts: 0.0,
            explicit_work: 0.0,
            contact_work: 0.0,
            absorbed: 0.0,
            bed_energy_start: f64::NAN,
            traction_work: 0.0,
            incline_work: 0.0,
            inertial_force: 0.0,
            drag_force: 0.0,
            dt_stable_min: f64::INFINITY,
        };
        sim.area = sim.nodes.dx * width;
        sim.evaluate();
        sim
    }

    /// Nodes only where something can press: under the indenter's reach and under the
    /// exposed parts of the scales.
    fn node_row(model: &Model, row: Option<&Row>) -> NodeRow {
        let ind = &model.indenter;
        let half = crate::indenter::half_chord(ind.radius, ind.depth + 2.0 * APPROACH_MM);
        let (mut lo, mut hi) = (ind.x - half, ind.x + half);
        if let (Some(r), Some(spec)) = (row, &model.scales) {
            let first = r.shape.exposed_bottom(r.rest[0]).0 .0;
            let last = r.rest.len() - 1;
            let tip = r.shape.exposed_bottom(r.rest[last]).1 .0;
            lo = lo.min(first - spec.spacing);
            hi = hi.max(tip + spec.spacing);
        }
        let len = model.substrate.length;
        if model.foundation.kind == FoundationKind::ShearLayer {
            // The shear layer carries load away from the contact: the whole surface.
            return NodeRow::new(ind.x, model.solver.node_spacing_mm, 0.0, len);
        }
        NodeRow::new(
            ind.x,
            model.solver.node_spacing_mm,
            lo.max(0.0),
            hi.min(len),
        )
    }

    pub fn model(&self) -> &'m Model {
        self.model
    }

    /// Indentation from first contact (mm).
    pub fn depth(&self) -> f64 {
        self.y_touch - self.y_axis
    }

    /// The indenter's reaction (N): rapier contacts plus the nodes pressing on it.
    pub fn force(&self) -> f64 {
        self.force_contacts + self.force_direct
    }

    pub fn scale_count(&self) -> usize {
        self.poses.len()
    }

    pub fn pose(&self, i: usize) -> Pose {
        self.poses[i]
    }

    /// Factor by which a snap shortens the step: the largest power of two up to the damping's
    /// ratio to its base rate, at most [`SNAP_MAX_DIVISOR`]. Symplectic Euler's energy error
    /// grows like the step times the damping: on r2.5-deep's snap 1.95% / 1.06% / 0.55% of
    /// the work at 5e-5 / 2.5e-5 / 1.25e-5 s. Levels, not the ratio itself, so that the step
    /// stays constant between them.
    pub fn snap_step_divisor(&self) -> f64 {
        let ratio = if self.damping_base > 0.0 {
            self.damping / self.damping_base
        } else {
            1.0
        };
        let mut divisor = 1.0;
        while divisor < SNAP_MAX_DIVISOR && 2.0 * divisor <= ratio {
            divisor *= 2.0;
        }
        divisor
    }

    /// Base damping rate of the scales (1/s), before the snaps raise it.
    pub fn damping_rate(&self) -> f64 {
        self.damping_base
    }

    /// The time step the settings allow now, before limiting it to reach a target depth.
    pub fn allowed_dt(&self) -> f64 {
        let s = &self.model.solver;
        let stable = s.dt_safety * self.dt_stable;
        if self.row.is_none() && s.dt_s.is_none() {
            // Nothing but the kinematic indenter on massless nodes: each step is exact.
            return f64::INFINITY;
        }
        match s.dt_s {
            Some(dt) => dt,
            None => stable.min(s.dt_max_s),
        }
    }

    /// Drive speed now (mm/s): ramps quadratically from 1% to the full speed over the first
    /// `ramp_mm` of travel, so that the indenter does not strike the first scale and the
    /// kinetic energy (~ v^2) stays small against the work (~ d^(zeta + 1)) from the start.
    pub fn speed(&self) -> f64 {
        let s = &self.model.solver;
        if self.hold {
            return 0.0;
        }
        let travel = self.depth() + APPROACH_MM;
        let ramp = if s.ramp_mm > 0.0 {
            (travel / s.ramp_mm).powi(2).clamp(0.01, 1.0)
        } else {
            1.0
        };
        s.drive_speed_mm_s * ramp * self.throttle
    }

    /// True while the indenter is within the speed ramp's travel from first contact.
    fn on_ramp(&self) -> bool {
        self.depth() < self.model.solver.ramp_mm
    }

    /// Advance one step of `dt` (s), driving the indenter down at [`Self::speed`].
    pub fn step(&mut self, dt: f64) -> Result<(), Unstable> {
        self.step_with(dt, PhysicsWorld::step)
    }

    /// [`Self::step`], with rapier's own step taken by `engine` (`PhysicsWorld::step`): the
    /// benchmarks time rapier's part of the real step there.
    pub fn step_with(
        &mut self,
        dt: f64,
        engine: impl FnOnce(&mut PhysicsWorld),
    ) -> Result<(), Unstable> {
        let p0 = self.record_velocities();
        let (f0, y0) = (self.force(), self.y_axis);
        self.push_to_engine(dt);
        let ip = &mut self.world.integration_parameters;
        ip.dt = dt;
        // rapier starts each solve from the last step's impulses; a shorter step needs
        // proportionally smaller ones (impulse = force x step). It applies the coefficient at
        // every substep, and substeps after the first follow one of the same length: with
        // several, leave it at 1. (squama sets no additional solver iterations, so the
        // substeps are `num_solver_iterations`.)
        ip.warmstart_coefficient = if self.last_dt > 0.0 && ip.num_solver_iterations == 1 {
            dt / self.last_dt
        } else {
            1.0
        };
        engine(&mut self.world);
        self.account_explicit_work(dt);
        let (p1, ke) = self.body_sums();
        self.inertial_force = (p1 - p0) / dt;

        // Damping v <- v / (1 + c dt): drag -c p, and the kinetic energy it took out,
        // from the velocities after it.
        self.drag_force = -self.damping * p1;
        self.dissipated_damping += ((1.0 + self.damping * dt).powi(2) - 1.0) * ke;
        self.time += dt;
        self.last_dt = dt;
        self.steps += 1;
        self.dt_min = self.dt_min.min(dt);
        self.dt_max = self.dt_max.max(dt);
        if !self.world.quarantine().is_empty() {
            return Err(Unstable(format!(
                "rapier quarantined a body whose state went non-finite at d = {:.4} mm",
                self.depth()
            )));
        }
        self.read_contacts(dt);
        self.evaluate();
        self.work += 0.5 * (f0 + self.force()) * (y0 - self.y_axis);
        self.adapt_damping(ke);
        self.govern_drive();
        if !self.force().is_finite() || self.poses.iter().any(|p| !p.angle.is_finite()) {
            return Err(Unstable(format!(
                "non-finite state at d = {:.4} mm; lower solver.dt_safety or solver.dt_max_s",
                self.depth()
            )));
        }
        Ok(())
    }

    /// Damping for the next step: the base rate while the kinetic energy is under
    /// `SNAP_ONSET` of the work, growing in proportion above it up to the cap. A snap
    /// (the indenter slipping off a scale) turns up to a quarter of the work into motion; an
    /// oscillator damped at ratio zeta > 1 keeps about 1 / (4 zeta^2) of what it releases as
    /// kinetic energy, so at the default cap (zeta = 3) a snap stays a slow slide to the new
    /// equilibrium. The rate is implicit in rapier (v / (1 + c dt)) and stable for any c.
    fn adapt_damping(&mut self, ke: f64) {
        let Some(row) = &self.row else { return };
        // On the ramp the work is still near zero and the drive slow: nothing snaps there.
        let excess = if self.on_ramp() {
            1.0
        } else if self.work > 0.0 {
            ke / (SNAP_ONSET * self.work)
        } else if ke > 0.0 {
            f64::INFINITY
        } else {
            1.0
        };
        let c = (self.damping_base * excess).clamp(self.damping_base, self.damping_cap);
        if c != self.damping {
            for &b in &row.bodies {
                let rb = &mut self.world.bodies[b];
                rb.set_linear_damping(c);
                rb.set_angular_damping(c);
            }
        }
        self.damping = c;
        self.damping_peak = self.damping_peak.max(c);
    }

    /// Past the ramp, slow the drive while the damping drag on the scales is over
    /// [`DRAG_LIMIT`] of the indenter force, and speed it up again, gradually, once it is under
    /// half that. Where the scales carry little (a light first contact, a long lever turning
    /// at the drive's pace) their motion at the drive speed is not slow against their
    /// stiffness, and the drag is a large part of the force; slower, it is smaller (drag ~ c v).
    fn govern_drive(&mut self) {
        if self.row.is_none() || !self.model.solver.governor || self.on_ramp() {
            return;
        }
        let f = self.force().abs();
        let drag = self.drag_force.abs();
        if drag > DRAG_LIMIT * f {
            self.throttle = (self.throttle * (1.0 - THROTTLE_RATE)).max(THROTTLE_MIN);
        } else if drag < 0.5 * DRAG_LIMIT * f {
            self.throttle = (self.throttle * (1.0 + THROTTLE_RATE)).min(1.0);
        }
        self.throttle_min = self.throttle_min.min(self.throttle);
    }

    /// Hand the last loads and the indenter's next position to rapier.
    fn push_to_engine(&mut self, dt: f64) {
        let speed = self.speed();
        if let Some(row) = &self.row {
            for (i, &b) in row.bodies.iter().enumerate() {
                let l = self.loads[i];
                let rb = &mut self.world.bodies[b];
                rb.reset_forces(false);
                rb.reset_torques(false);
                rb.add_force(Vector::new(l.fx, l.fy), false);
                rb.add_torque(l.tau, false);
            }
        }
        self.y_axis -= speed * dt;
        self.world.bodies[self.indenter]
            .set_next_kinematic_translation(Vector::new(0.0, self.y_axis));
    }

    /// One step of rapier alone: the same bodies, loads and drive, without computing the
    /// foundation, the anchors or the time step, nor reading the contacts. The engine's own
    /// cost, for benchmarks and the allocation test.
    pub fn step_engine_only(&mut self, dt: f64) {
        self.push_to_engine(dt);
        self.world.integration_parameters.dt = dt;
        self.world.step();
    }

    /// Keep the scales' velocities before a step (for the contacts' work); returns their
    /// vertical momentum.
    fn record_velocities(&mut self) -> f64 {
        let Some(row) = &self.row else { return 0.0 };
        let mut p = 0.0;
        for (v, &b) in self.velocities.iter_mut().zip(&row.bodies) {
            let rb = &self.world.bodies[b];
            *v = (rb.linvel().x, rb.linvel().y, rb.angvel());
            p += row.shape.mass * v.1;
        }
        p
    }

    /// Vertical momentum and kinetic energy, in one walk.
    fn body_sums(&self) -> (f64, f64) {
        let Some(row) = &self.row else {
            return (0.0, 0.0);
        };
        let (m, inertia) = (row.shape.mass, row.shape.inertia);
        let mut sums = (0.0, 0.0);
        for &b in &row.bodies {
            let rb = &self.world.bodies[b];
            let (vx, vy) = (rb.linvel().x, rb.linvel().y);
            let w = rb.angvel();
            sums.0 += m * vy;
            sums.1 += 0.5 * m * (vx * vx + vy * vy) + 0.5 * inertia * w * w;
        }
        sums
    }

    /// Kinetic energy of the scales (N mm).
    pub fn kinetic_energy(&self) -> f64 {
        self.body_sums().1
    }

    /// Corners of scale i now, counter-clockwise.
    pub fn scale_corners(&self, i: usize) -> [(f64, f64); 4] {
        let row = self.row.as_ref().expect("scaled");
        row.shape.corners(self.poses[i])
    }

    /// The anchor point (joint) of scale i, now.
    pub fn anchor_point(&self, i: usize) -> (f64, f64) {
        let row = self.row.as_ref().expect("scaled");
        self.poses[i].apply(row.shape.anchor_x, 0.0)
    }
}

/// An empty rapier world with squama's contact settings: stiff soft contacts, no gravity, no
/// velocity caps, speculative contacts within `PREDICTION_MM` (rapier-notes.md).
fn engine(solver: &SolverSpec) -> PhysicsWorld {
    let mut world = PhysicsWorld {
        gravity: Vector::ZERO,
        ..PhysicsWorld::default()
    };
    let ip = &mut world.integration_parameters;
    let hz = solver.contact_hz;
    ip.contact_softness = SpringCoefficients::new(hz, CONTACT_DAMPING);
    ip.static_contact_softness = SpringCoefficients::new(hz, CONTACT_DAMPING);
    ip.num_internal_pgs_iterations = solver.pgs_iterations;
    ip.normalized_max_corrective_velocity = 1000.0;
    ip.normalized_max_linear_velocity = 1.0e6;
    ip.num_solver_iterations = solver.solver_iterations;
    ip.contact_recycling = false;
    ip.normalized_prediction_distance = PREDICTION_MM;
    world
}
