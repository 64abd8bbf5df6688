//! The simulation state: rapier bodies for the scales and the indenter, the foundation nodes
//! and the anchors, advanced one step at a time from a [`Model`].
//!
//! Each step reads the model and writes this state; it allocates nothing and does no I/O.
//! Forces of the foundation and anchors are explicit (computed from the poses at the start of
//! the step), so the step is limited by the explicit stability bound 2 / omega_max, with
//! omega_max estimated from the current tangent stiffnesses and masses (Gershgorin bound on
//! each scale's 3x3 stiffness); rapier's contacts are solved implicitly.

use rapier2d::prelude::*;

use crate::anchor::{AnchorLaw, Turn};
use crate::foundation::{KaoLaw, LawCache, NodeRow, ShearLayer, FREE, INDENTER};
use crate::indenter::first_contact_height;
use crate::model::Model;
use crate::scale::{Pose, ScaleShape};
use crate::scene::{BedPush, FoundationKind};

/// Damping ratio of rapier's soft contacts. Their frequency is `solver.contact_hz`: far above
/// rapier's default 30 Hz, which lets the indenter sink through the scales (rapier-notes.md).
const CONTACT_DAMPING: f64 = 1.0;
/// Gap (mm) within which rapier makes speculative contacts. A scale snapping off the 2.5 mm
/// indenter strikes its neighbour at a few m/s, 0.1-0.5 mm a step: at rapier's 0.02 mm it
/// arrived unseen and overlapped 0.098 mm (r2.5-deep); at 0.1 mm, 0.0055 mm.
const PREDICTION_MM: f64 = 0.1;
/// Contact force below which a pair is taken as not carrying load (N).
pub const CONTACT_EPS_N: f64 = 1e-3;
/// A contact whose bodies approached faster than this many drive speeds before the step is
/// an impact, whose normal impulse takes kinetic energy out. The balances of configurations 3
/// and 4 and of the 2.5 mm indenter's snap are the same at 10 and 50; at 2 the stick-slip
/// chatter of configuration 4 was counted as impacts (2.5% of the work).
pub const IMPACT_SPEEDS: f64 = 10.0;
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

struct Row {
    shape: ScaleShape,
    anchor: AnchorLaw,
    bodies: Vec<RigidBodyHandle>,
    rest: Vec<Pose>,
    /// Each anchor's joint at rest (mm).
    rest_anchor: Vec<(f64, f64)>,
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

/// The nodes from the first to the last of two spans [lo, hi) (either may be empty).
fn hull(a: (usize, usize), b: (usize, usize)) -> std::ops::Range<usize> {
    match (a.0 < a.1, b.0 < b.1) {
        (true, true) => a.0.min(b.0)..a.1.max(b.1),
        (true, false) => a.0..a.1,
        (false, true) => b.0..b.1,
        (false, false) => 0..0,
    }
}

impl<'m> Simulation<'m> {
    /// Build the state at rest, the indenter `APPROACH_MM` above first contact.
    pub fn new(model: &'m Model) -> Simulation<'m> {
        let solver = &model.solver;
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
            let anchor = AnchorLaw::new(model, r);
            let omega_ref = (width * r.embedded * law.k / shape.mass).sqrt();
            damping = 2.0 * solver.damping_ratio * omega_ref;
            damping_cap = 2.0 * solver.snap_damping_ratio * omega_ref;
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
        });

        let nodes = Self::node_row(model, row.as_ref());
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
        let reach = ind.depth + 2.0 * APPROACH_MM;
        let half = if reach >= ind.radius {
            ind.radius
        } else {
            (ind.radius * ind.radius - (ind.radius - reach).powi(2)).sqrt()
        };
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

    pub fn model(&self) -> &Model {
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

    /// Foundation and anchor forces and the stable time step at the current poses.
    fn evaluate(&mut self) {
        // Swap, not copy: the nodes' fields are rewritten below over the nodes the last two
        // evaluations pressed (free outside them; unpressed nodes' cover and face are never
        // read). Under the shear layer prev_w is the layer's field, copied below.
        let (older, last) = (self.prev_span, self.nodes.span);
        if self.shear.is_none() {
            std::mem::swap(&mut self.prev_w, &mut self.nodes.w);
        }
        std::mem::swap(&mut self.prev_owner, &mut self.nodes.owner);
        std::mem::swap(&mut self.prev_cover, &mut self.nodes.cover);
        std::mem::swap(&mut self.prev_face_x, &mut self.nodes.face_x);
        std::mem::swap(&mut self.prev_face_y, &mut self.nodes.face_y);
        // The reactions of two evaluations ago are zero but at the nodes they loaded.
        for &j in &self.prev_loaded {
            self.prev_f[j as usize] = 0.0;
        }
        std::mem::swap(&mut self.prev_f, &mut self.node_f);
        std::mem::swap(&mut self.prev_loaded, &mut self.loaded);
        self.loaded.clear();
        self.prev_span = last;
        self.prev_poses.copy_from_slice(&self.poses);
        let stale = hull(older, last);
        self.nodes.clear(stale);
        let ind = self.model.indenter;
        if let Some(row) = &self.row {
            for (i, &b) in row.bodies.iter().enumerate() {
                let rb = &self.world.bodies[b];
                let t = rb.translation();
                let r = rb.rotation();
                let pose = Pose::from_rotation((t.x + ind.x, t.y), r.angle(), (r.im, r.re));
                self.poses[i] = pose;
                let (p, q) = row.shape.exposed_bottom(pose);
                self.nodes.press_segment(i as u32, p, q);
            }
        }
        // Last: where a scale lies under the indenter (the usual case) the node is the
        // scale's, and the indenter's check of it is one comparison.
        self.nodes.press_circle(ind.x, self.y_axis, ind.radius);
        let now = self.nodes.span;
        if let Some(layer) = &mut self.shear {
            self.nodes.list_pressed();
            // The deflection before the solve wherever a reaction was or can be now.
            layer.capture(&self.prev_loaded, &mut self.prev_w);
            layer.capture(&self.nodes.pressed, &mut self.prev_w);
            layer.solve(&self.law, self.nodes.dx, &self.nodes.w, &self.nodes.pressed);
        }
        self.loads.fill(Load::default());
        let mut direct = 0.0;
        let normal_push = self.model.foundation.push == BedPush::Normal;
        // Under the shear layer every node in contact is in the solve's core.
        let range = match &self.shear {
            Some(layer) => {
                let core = layer.core();
                core.start.max(now.0)..core.end.min(now.1)
            }
            None => now.0..now.1,
        };
        for j in range {
            let owner = self.nodes.owner[j];
            if owner == FREE {
                continue;
            }
            let (f, t) = match &self.shear {
                None => {
                    let (p, t) = self.law.pressure_and_tangent(self.nodes.w[j]);
                    (p * self.area, t)
                }
                // Clear of its body (the dish under it is deeper): no push and, this step,
                // no stiffness.
                Some(layer) if !layer.active[j] => continue,
                Some(layer) => (
                    self.bed_force(j),
                    self.law
                        .tangent_from(layer.deflection(j), layer.spring(&self.law, j)),
                ),
            };
            self.node_f[j] = f;
            if f != 0.0 {
                self.loaded.push(j as u32);
            }
            if owner == INDENTER {
                direct += f;
                continue;
            }
            let cover = self.nodes.cover[j];
            let mut k = t * self.area;
            if let Some(layer) = &self.shear {
                // Edge of a contact run: the dish of free surface beside it adds a stiffness
                // of about h sqrt(G_p dp/dw).
                let n = self.nodes.len();
                let edge = (j == 0 || !layer.active[j - 1]) || (j + 1 == n || !layer.active[j + 1]);
                if layer.active[j] && edge {
                    k += self.model.substrate.width * (layer.g * t).sqrt();
                }
            }
            let pose = self.poses[owner as usize];
            let l = &mut self.loads[owner as usize];
            let rx = self.nodes.face_x[j] - pose.x;
            let k = cover * cover * k;
            // Per unit of vertical push, (-s, 1) along the face normal (the gradient of the
            // bed's energy: w_j falls by dy - s dx of the face point over x_j), or (0, 1)
            // vertically as Winkler's springs, normal to the undeformed surface.
            let slope = if normal_push { pose.slope() } else { 0.0 };
            let lever = rx + slope * (self.nodes.face_y[j] - pose.y);
            l.fx -= slope * cover * f;
            l.fy += cover * f;
            l.tau += lever * cover * f;
            l.kxx += k * slope * slope;
            l.kxy -= k * slope;
            l.kxp -= k * slope * lever;
            l.kyy += k;
            l.kyp += k * lever;
            l.kpp += k * lever * lever;
        }
        self.force_direct = direct;
        self.account_bed_energy();
        let Some(row) = &self.row else {
            self.dt_stable = f64::INFINITY;
            return;
        };
        let mut omega2: f64 = 0.0;
        let n = self.poses.len();
        for i in 0..n {
            self.own_turns[i] = row.rest[i].turn().less(self.poses[i].turn());
            self.anchors[i].rotation = self.own_turns[i].angle;
        }
        // Each neighbour pair's torsion once, for both (it is odd in their relative turn).
        if row.anchor.coupled() {
            for i in 0..n.saturating_sub(1) {
                let turn = self.own_turns[i].less(self.own_turns[i + 1]);
                self.pair_torsion[i] = row.anchor.pair_torsion_at(turn, &mut self.pair_springs[i]);
            }
        }
        let (ratio, inverse_ratio) = (
            (row.shape.mass / row.shape.inertia).sqrt(),
            (row.shape.inertia / row.shape.mass).sqrt(),
        );
        for i in 0..n {
            let pose = self.poses[i];
            let (ax, ay) = pose.apply(row.shape.anchor_x, 0.0);
            let (rx0, ry0) = row.rest_anchor[i];
            let (ux, uy) = (ax - rx0, ay - ry0);
            let rotation = self.anchors[i].rotation;
            let [(fx, kx), (fy, ky)] = row.anchor.strip(ux, uy, &mut self.strip_laws[i]);
            let (torque, kt) = if row.anchor.coupled() {
                let left = (i > 0).then(|| self.pair_torsion[i - 1]);
                let right = (i + 1 < n).then(|| self.pair_torsion[i]);
                let own = (self.own_turns[i], &mut self.own_springs[i]);
                let (torque, kt) = row.anchor.torsion(own, left, right);
                // The tangent doubles as a bound on the coupling to the neighbours
                // (Gershgorin).
                (torque, 2.0 * kt)
            } else {
                row.anchor
                    .own_torsion_at(self.own_turns[i], &mut self.own_springs[i])
            };
            let (rx, ry) = (ax - pose.x, ay - pose.y);
            let l = &mut self.loads[i];
            l.fx += fx;
            l.fy += fy;
            // Positive rotation is clockwise; the restoring torque is counter-clockwise.
            l.tau += rx * fy - ry * fx + torque;
            l.kxx += kx;
            l.kyy += ky;
            l.kxp -= kx * ry;
            l.kyp += ky * rx;
            l.kpp += kx * ry * ry + ky * rx * rx + kt;
            self.anchors[i] = AnchorState {
                rotation,
                ux,
                uy,
                fx,
                fy,
                torque,
            };
            // Gershgorin bound on the eigenvalues of M^-1/2 K M^-1/2.
            let (m, inertia) = (row.shape.mass, row.shape.inertia);
            let r1 = (l.kxx + l.kxy.abs() + l.kxp.abs() * ratio) / m;
            let r2 = (l.kyy + l.kxy.abs() + l.kyp.abs() * ratio) / m;
            let r3 = (l.kpp + (l.kxp.abs() + l.kyp.abs()) * inverse_ratio) / inertia;
            omega2 = omega2.max(r1).max(r2).max(r3);
        }
        self.dt_stable = if omega2 > 0.0 {
            2.0 / omega2.sqrt()
        } else {
            f64::INFINITY
        };
        self.dt_stable_min = self.dt_stable_min.min(self.dt_stable);
    }

    /// Energy in the bed, nodes and shear layer, as of the last evaluation (N mm).
    fn bed_energy(&self) -> f64 {
        let law = self.law;
        match &self.shear {
            None => {
                // node_f is p dx h at the pressed nodes, zero at the free ones.
                let w = &self.nodes.w;
                let (lo, hi) = self.nodes.span;
                let e: f64 = (lo..hi)
                    .filter(|&j| self.nodes.owner[j] != FREE)
                    .map(|j| law.energy_from(w[j], self.node_f[j] / self.area))
                    .sum();
                e * self.area
            }
            Some(layer) => layer.energy(&law, self.nodes.dx, self.model.substrate.width),
        }
    }

    /// Energy the bed let go of (or caught) in jumps (N mm): the work of every push on it
    /// over the steps minus the change of its energy; round-off while the bed's energy is
    /// continuous in the poses, as it is since face ends take nodes on by their cover. The
    /// bed's energy is a function of its state, so its change over the run is its energy now
    /// less at the start, computed when asked, not every step.
    pub fn released_energy(&self) -> f64 {
        if self.bed_energy_start.is_finite() {
            self.absorbed - (self.bed_energy() - self.bed_energy_start)
        } else {
            0.0
        }
    }

    /// Add this evaluation's pushes to [`Self::absorbed`] and [`Self::traction_work`].
    fn account_bed_energy(&mut self) {
        // The turn since the last evaluation of every scale that a node pushes, now or then.
        let (mut first, mut last) = (usize::MAX, 0);
        let pushers = (self
            .prev_loaded
            .iter()
            .map(|&j| self.prev_owner[j as usize]))
        .chain(self.loaded.iter().map(|&j| self.nodes.owner[j as usize]));
        for owner in pushers.filter(|&o| o != INDENTER) {
            (first, last) = (first.min(owner as usize), last.max(owner as usize));
        }
        for i in first..=last.min(self.turns.len().saturating_sub(1)) {
            let turn = self.poses[i].turn().less(self.prev_poses[i].turn());
            self.turns[i] = (turn.sin, turn.cos);
        }
        // Every push on the bed, trapezoidal over the step: what the bed absorbed, and the
        // work of the same push on the body it acts on (a scale: c f times the rise of the
        // body point, less its slide times the slope under the normal push; the indenter: f
        // times its descent, negative). Their sum is work the bed's reactions do that it does
        // not store (an inclined face's free horizontal traction under the vertical push, a
        // face end sweeping over a node, a node taken on by the indenter partway through a
        // step).
        let drop = self.prev_y_axis - self.y_axis;
        let normal_push = self.model.foundation.push == BedPush::Normal;
        let mut absorbed = 0.0;
        let (mut free, mut incline) = (0.0, 0.0);
        // Only the nodes loaded now or at the last evaluation carry a push: both lists in
        // order, merged.
        let next = |list: &[u32], k: usize| list.get(k).map_or(usize::MAX, |&j| j as usize);
        let (mut k0, mut k1) = (0, 0);
        while k0 < self.prev_loaded.len() || k1 < self.loaded.len() {
            let (j0, j1) = (next(&self.prev_loaded, k0), next(&self.loaded, k1));
            let j = j0.min(j1);
            k0 += usize::from(j0 == j);
            k1 += usize::from(j1 == j);
            let wj = self.node_deflection(j);
            let (f0, f1) = (self.prev_f[j], self.node_f[j]);
            let a = 0.5 * (f0 + f1) * (wj - self.prev_w[j]);
            absorbed += a;
            let before = free;
            free += a;
            let (owner0, owner) = (self.prev_owner[j], self.nodes.owner[j]);
            if owner0 == INDENTER {
                free -= 0.5 * f0 * drop;
            } else if f0 != 0.0 {
                let i = owner0 as usize;
                let (p0, p1, (s, c)) = (self.prev_poses[i], self.poses[i], self.turns[i]);
                let (x, y) = (self.prev_face_x[j], self.prev_face_y[j]);
                let (x1, y1) = p1.carried(p0, (s, c), x, y);
                let sideways = if normal_push { p0.slope() } else { 0.0 };
                free += 0.5 * self.prev_cover[j] * f0 * (y1 - y - sideways * (x1 - x));
            }
            if owner == INDENTER {
                free -= 0.5 * f1 * drop;
            } else if f1 != 0.0 {
                let i = owner as usize;
                let (p0, p1, (s, c)) = (self.prev_poses[i], self.poses[i], self.turns[i]);
                let (x, y) = (self.nodes.face_x[j], self.nodes.face_y[j]);
                let (x0, y0) = p0.carried(p1, (-s, c), x, y);
                let sideways = if normal_push { p1.slope() } else { 0.0 };
                free += 0.5 * self.nodes.cover[j] * f1 * (y - y0 - sideways * (x - x0));
            }
            let whole = self.prev_cover[j] == 1.0 && self.nodes.cover[j] == 1.0;
            if whole && owner0 == owner && owner != INDENTER && f0 != 0.0 && f1 != 0.0 {
                incline += free - before;
            }
        }
        if self.bed_energy_start.is_finite() {
            self.absorbed += absorbed;
            self.traction_work += free;
            self.incline_work += incline;
        } else {
            self.bed_energy_start = self.bed_energy();
        }
        self.prev_y_axis = self.y_axis;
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
        // proportionally smaller ones (impulse = force x step).
        ip.warmstart_coefficient = if self.last_dt > 0.0 {
            dt / self.last_dt
        } else {
            1.0
        };
        engine(&mut self.world);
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
                "non-finite state at d = {:.4} mm",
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

    /// Contact forces of the last step, per scale and on the indenter.
    fn read_contacts(&mut self, dt: f64) {
        self.contacts.fill(ScaleContacts::default());
        self.penetration = 0.0;
        let mut on_indenter = 0.0;
        let impact_speed = IMPACT_SPEEDS * self.model.solver.drive_speed_mm_s;
        for pair in self.world.narrow_phase.contact_pairs() {
            // Neighbours' boxes overlap all along a row: most pairs have no point at all.
            if pair.solver_manifolds().iter().all(|m| m.points.is_empty()) {
                continue;
            }
            let c1 = self.world.colliders[pair.collider1].user_data as u32;
            let c2 = self.world.colliders[pair.collider2].user_data as u32;
            // Impulse on collider 1's body: -n imp along the normal, t timp along the tangent
            // basis rapier builds from the force direction -n in 2D, t = (n.y, -n.x).
            let (mut jx, mut jy) = (0.0f64, 0.0f64);
            let mut slip: f64 = 0.0;
            let col1 = &self.world.colliders[pair.collider1];
            let (b1, b2) = (
                col1.parent().map(|h| &self.world.bodies[h]),
                self.world.colliders[pair.collider2]
                    .parent()
                    .map(|h| &self.world.bodies[h]),
            );
            // Velocity at a point before the step (scales) and at the end of the contact
            // solve: rapier damps the scales' velocities after it, by 1 / (1 + c dt).
            let velocities = &self.velocities;
            let undamp = 1.0 + self.damping * dt;
            let v = |b: Option<&RigidBody>, id: u32, at: Vector| {
                b.map_or(((0.0, 0.0), (0.0, 0.0)), |b| {
                    let v1 = b.velocity_at_point(at);
                    let v1 = (v1.x, v1.y);
                    if id == INDENTER {
                        return (v1, v1);
                    }
                    let (vx, vy, w) = velocities[id as usize];
                    let c = b.center_of_mass();
                    let (rx, ry) = (at.x - c.x, at.y - c.y);
                    ((vx - w * ry, vy + w * rx), (undamp * v1.0, undamp * v1.1))
                })
            };
            for m in pair.solver_manifolds() {
                let n = m.data.normal;
                let (nx, ny) = (n.x, n.y);
                for p in &m.points {
                    let imp = p.data.impulse;
                    let timp = p.data.tangent_impulse[0];
                    let (px, py) = (-nx * imp + ny * timp, -ny * imp - nx * timp);
                    jx += px;
                    jy += py;
                    self.penetration = self.penetration.max(-(p.dist));
                    if imp != 0.0 {
                        // The impulse's loss: minus its work on the two bodies, at the mean of
                        // their relative velocity before and after the step (the kinetic
                        // energy it changed). Friction takes it out of a slip; the normal
                        // impulse out of an impact (a snapping scale striking its neighbour).
                        // On a resting contact the normal term is the soft contact's
                        // position correction, a numerical 1.3% of the work at the default
                        // step that halves with it: counted only above IMPACT_SPEEDS.
                        let at = col1.position().transform_point(p.local_p1);
                        let ((a0, a1), (b0, b1)) = (v(b1, c1, at), v(b2, c2, at));
                        let dvx = 0.5 * (b0.0 - a0.0 + b1.0 - a1.0);
                        let dvy = 0.5 * (b0.1 - a0.1 + b1.1 - a1.1);
                        let tangential = ny * dvx - nx * dvy;
                        let normal = nx * dvx + ny * dvy;
                        let before = nx * (b0.0 - a0.0) + ny * (b0.1 - a0.1);
                        if before.abs() > impact_speed {
                            self.dissipated_contacts -= imp * normal;
                        }
                        self.dissipated_contacts += timp * tangential;
                        let after = ny * (b1.0 - a1.0) - nx * (b1.1 - a1.1);
                        slip = slip.max(after.abs());
                    }
                }
            }
            let (fx1, fy1) = (jx / dt, jy / dt);
            let mag = (fx1 * fx1 + fy1 * fy1).sqrt();
            if c1 == INDENTER || c2 == INDENTER {
                // fy1 acts on collider 1: the indenter's share, or the reaction of the scale's.
                let (scale, sign) = if c1 == INDENTER {
                    (c2, 1.0)
                } else {
                    (c1, -1.0)
                };
                on_indenter += sign * fy1;
                let c = &mut self.contacts[scale as usize];
                c.indenter += mag;
                c.slip_indenter = c.slip_indenter.max(slip);
            } else {
                let (a, b) = (c1.min(c2) as usize, c1.max(c2) as usize);
                if b == a + 1 {
                    self.contacts[a].right += mag;
                    self.contacts[a].slip_right = self.contacts[a].slip_right.max(slip);
                    self.contacts[b].left += mag;
                }
            }
        }
        self.force_contacts = on_indenter;
        self.max_penetration = self.max_penetration.max(self.penetration);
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

    /// Elastic energy in the foundation nodes and the anchors (N mm).
    pub fn stored_energy(&mut self) -> f64 {
        let mut e = self.bed_energy();
        if let Some(row) = &self.row {
            for (a, t) in self.anchors.iter().zip(self.rotations.iter_mut()) {
                e += row.anchor.strip_energy(a.ux, a.uy);
                *t = a.rotation;
            }
            e += row.anchor.row_torsion_energy(&self.rotations);
        }
        e
    }

    /// Vertical loads on the substrate's surface: what each node carries from the body pressing
    /// it, and every anchor. They balance the indenter force.
    pub fn surface_reactions(&self) -> Reactions {
        self.reactions_of(|j| self.node_force(j))
    }

    /// Vertical reactions of the substrate below its surface, where the load goes: every node's
    /// Kao spring and every anchor. On the Winkler bed these are the surface loads; under the
    /// shear layer the springs of the deflected nodes that nothing presses carry part of it
    /// (p = K w^m, the layer's share -G w'' moves load sideways and sums to zero: with the
    /// free row ends' half weights, the springs' sum is the surface loads' sum).
    pub fn substrate_reactions(&self) -> Reactions {
        match &self.shear {
            None => self.surface_reactions(),
            Some(layer) => {
                let last = self.nodes.len().saturating_sub(1);
                self.reactions_of(|j| {
                    let end = if j == 0 || j == last { 0.5 } else { 1.0 };
                    end * layer.spring(&self.law, j) * self.area
                })
            }
        }
    }

    /// The node values `node(j)` and every anchor's vertical reaction, as (x, force) pairs
    /// summed into (total, right of the axis, left of the axis, first moment about the axis).
    fn reactions_of(&self, node: impl Fn(usize) -> f64) -> Reactions {
        let x_c = self.model.indenter.x;
        let mut r = Reactions::default();
        let mut add = |x: f64, f: f64| {
            r.total += f;
            r.moment += (x - x_c) * f;
            if x > x_c {
                r.right += f;
            } else if x < x_c {
                r.left += f;
            } else {
                r.right += 0.5 * f;
                r.left += 0.5 * f;
            }
        };
        for j in 0..self.nodes.len() {
            add(self.nodes.x(j), node(j));
        }
        if let Some(row) = &self.row {
            for (i, a) in self.anchors.iter().enumerate() {
                let (ax, _) = self.poses[i].apply(row.shape.anchor_x, 0.0);
                add(ax, a.fy);
            }
        }
        r
    }

    /// Every contact point of the last step with its force (N), for visual logs.
    pub fn for_each_contact(&self, mut f: impl FnMut(ContactPoint)) {
        let dt = self.last_dt;
        if dt <= 0.0 {
            return;
        }
        for pair in self.world.narrow_phase.contact_pairs() {
            let c1 = &self.world.colliders[pair.collider1];
            let c2 = &self.world.colliders[pair.collider2];
            let (u1, u2) = (c1.user_data as u32, c2.user_data as u32);
            let with_indenter = u1 == INDENTER || u2 == INDENTER;
            // The body receiving the reported force: the scale (indenter pairs) or the
            // higher-indexed scale; its sign follows from rapier's impulse on collider 1.
            let flip = if with_indenter {
                u2 == INDENTER
            } else {
                u2 < u1
            };
            for m in pair.solver_manifolds() {
                let (nx, ny) = (m.data.normal.x, m.data.normal.y);
                for p in &m.points {
                    let imp = p.data.impulse;
                    if imp <= 0.0 {
                        continue;
                    }
                    let timp = p.data.tangent_impulse[0];
                    // Impulse on collider 1: -n imp + (n.y, -n.x) timp; collider 2 gets minus it.
                    let (jx, jy) = (-nx * imp + ny * timp, -ny * imp - nx * timp);
                    let s = if flip { 1.0 } else { -1.0 };
                    let w = c1.position().transform_point(p.local_p1);
                    f(ContactPoint {
                        x: (w.x) + self.model.indenter.x,
                        y: (w.y),
                        fx: s * jx / dt,
                        fy: s * jy / dt,
                        with_indenter,
                    });
                }
            }
        }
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

    /// Reaction of node j on the body pressing it (N); zero for a free node.
    pub fn node_force(&self, j: usize) -> f64 {
        self.nodes.cover[j] * self.bed_force(j)
    }

    /// The bed's own reaction at node j (N): what presses the node down.
    fn bed_force(&self, j: usize) -> f64 {
        match &self.shear {
            _ if self.nodes.owner[j] == FREE => 0.0,
            None => self.law.pressure(self.nodes.w[j]) * self.area,
            Some(layer) if layer.active[j] => layer.pressure(self.nodes.dx, j) * self.area,
            Some(_) => 0.0,
        }
    }

    /// Active-set passes and Newton iterations of the last shear-layer solve.
    pub fn shear_iterations(&self) -> Option<(usize, usize)> {
        self.shear.as_ref().map(|l| (l.last_passes, l.last_newton))
    }

    /// Deflection of the surface at node j (mm).
    pub fn node_deflection(&self, j: usize) -> f64 {
        match &self.shear {
            None => self.nodes.w[j],
            Some(layer) => layer.deflection(j),
        }
    }
}

/// A contact point and the force it carries, for visual logs.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactPoint {
    pub x: f64,
    pub y: f64,
    /// Force on the scale (from the indenter, or from the lower-indexed scale of the pair) (N).
    pub fx: f64,
    pub fy: f64,
    pub with_indenter: bool,
}

/// Vertical substrate reactions about the indenter axis.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Reactions {
    pub total: f64,
    pub right: f64,
    pub left: f64,
    /// sum (x - x_c) F
    pub moment: f64,
}

impl Reactions {
    /// A = (F_right - F_left) / (F_right + F_left).
    pub fn anisotropy(&self) -> f64 {
        let s = self.right + self.left;
        if s.abs() > 0.0 {
            (self.right - self.left) / s
        } else {
            0.0
        }
    }

    /// Offset of the reaction's centroid from the axis (mm).
    pub fn centroid_offset(&self) -> f64 {
        if self.total.abs() > 0.0 {
            self.moment / self.total
        } else {
            0.0
        }
    }
}
