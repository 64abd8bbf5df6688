//! The foundation's and the anchors' loads on the scales at the current poses, and the
//! stable time step they allow; the bed's state at each node.

use super::{AnchorState, Load, Simulation};
use crate::foundation::{NodeRow, ShearLayer, FREE, INDENTER};
use crate::scale::Pose;
use crate::scene::BedPush;

impl Simulation<'_> {
    /// Foundation and anchor forces and the stable time step at the current poses.
    pub(super) fn evaluate(&mut self) {
        self.press_bed();
        self.bed_loads();
        self.account_bed_energy();
        self.anchor_loads();
    }

    /// Read the scales' poses and press the nodes under them and the indenter (keeping the
    /// last evaluation's state for the bed's work); solve the shear layer.
    fn press_bed(&mut self) {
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
        self.prev_ends.copy_from_slice(&self.nodes.ends);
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
        if let Some(layer) = &mut self.shear {
            self.nodes.list_pressed();
            // The deflection before the solve wherever a reaction was or can be now.
            layer.capture(&self.prev_loaded, &mut self.prev_w);
            layer.capture(&self.nodes.pressed, &mut self.prev_w);
            // A node a face end has just swept past changes body, and its depth jumps: it
            // starts the solve free (the last solve's contact is not a warm start for it).
            if !self.nodes.ends.is_empty() {
                for &j in &self.nodes.pressed {
                    let j = j as usize;
                    if self.nodes.owner[j] != self.prev_owner[j] {
                        layer.active[j] = false;
                    }
                }
            }
            layer.clear_ends();
            let dx = self.nodes.dx;
            for end in self.nodes.ends.iter_mut().filter(|e| e.present) {
                let l = end.link as usize;
                layer.insert_end(l, end.e, end.w, end.on);
                end.layer_w = layer.on_link(dx, l, end.e);
            }
            layer.solve(&self.law, self.nodes.dx, &self.nodes.w, &self.nodes.pressed);
            let width = self.model.substrate.width;
            for end in &mut self.nodes.ends {
                let l = end.link as usize;
                let held = end.present && layer.end_w[l] == end.w && layer.end_e[l] == end.e;
                end.on = held && layer.end_on[l];
                (end.force, end.traction) = if end.on {
                    (
                        width * layer.end_force(dx, l),
                        width * layer.end_traction(dx, l),
                    )
                } else {
                    (0.0, 0.0)
                };
            }
        }
    }

    /// The pressed nodes' pushes and stiffnesses on the scales, and on the indenter directly.
    fn bed_loads(&mut self) {
        let now = self.nodes.span;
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
        let (width, n) = (self.model.substrate.width, self.nodes.len());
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
                k *= layer.cell(j);
                let mut edge = false;
                for i in [j.wrapping_sub(1), j + 1] {
                    if i >= n || !layer.active[i] {
                        edge = true;
                    } else if self.nodes.owner[i] != owner && self.nodes.owner[i] != FREE {
                        // Another body holds the node beside: the layer's link couples the
                        // two, counted twice (Gershgorin, for equal masses).
                        k += 2.0 * layer.link_stiffness(width, self.nodes.dx);
                    }
                }
                // Edge of a contact run: the dish of free surface beside it.
                if edge {
                    k += layer.edge_stiffness(width, t);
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
            l.add_vertical_stiffness(k, lever);
        }
        self.force_direct = direct;
        // Face ends touching the layer push their faces where they are: vertically, or under
        // the normal push as the gradient of the layer's energy in the corner's place (its
        // depth and, along x, its traction).
        let Some(layer) = &self.shear else { return };
        for (slot, end) in self.nodes.ends.iter().enumerate() {
            if !end.on {
                continue;
            }
            let owner = slot / 2;
            let mut k = layer.edge_stiffness(width, self.law.tangent(end.w));
            // Counted twice at each side, as between two nodes (Gershgorin, for equal
            // masses); vertically on the other body too, as the end's own push.
            for (i, part) in end_couplings(&self.nodes, layer, width, slot)
                .into_iter()
                .flatten()
            {
                k += 2.0 * part;
                let other = self.nodes.owner[i];
                if other != INDENTER {
                    let rx = self.nodes.face_x[i] - self.poses[other as usize].x;
                    let c = self.nodes.cover[i];
                    self.loads[other as usize].add_vertical_stiffness(c * c * 2.0 * part, rx);
                }
            }
            let pose = self.poses[owner];
            let l = &mut self.loads[owner];
            let (rx, ry) = (end.x - pose.x, end.y - pose.y);
            let (fx, fy) = (if normal_push { -end.traction } else { 0.0 }, end.force);
            l.fx += fx;
            l.fy += fy;
            l.tau += rx * fy - ry * fx;
            l.add_vertical_stiffness(k, rx);
        }
    }

    /// The anchors' loads and stiffnesses on the scales, and the stable time step of the
    /// summed stiffnesses.
    fn anchor_loads(&mut self) {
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

    /// Reaction of node j on the body pressing it (N); zero for a free node.
    pub fn node_force(&self, j: usize) -> f64 {
        self.nodes.cover[j] * self.bed_force(j)
    }

    /// The bed's own reaction at node j (N): what presses the node down.
    fn bed_force(&self, j: usize) -> f64 {
        match &self.shear {
            _ if self.nodes.owner[j] == FREE => 0.0,
            None => self.law.pressure(self.nodes.w[j]) * self.area,
            Some(layer) if layer.active[j] => {
                layer.cell(j) * layer.pressure(self.nodes.dx, j) * self.area
            }
            Some(_) => 0.0,
        }
    }

    /// Active-set passes and Newton iterations of the last shear-layer solve.
    pub fn shear_iterations(&self) -> Option<(usize, usize)> {
        self.shear.as_ref().map(|l| (l.last_passes, l.last_newton))
    }

    /// Exact shear-layer solves so far that ran out of active-set passes (0 on the Winkler
    /// bed): each left a step's bed unsettled.
    pub fn layer_unsettled_solves(&self) -> u64 {
        self.shear.as_ref().map_or(0, |l| l.unsettled)
    }

    /// Deflection of the surface at node j (mm).
    pub fn node_deflection(&self, j: usize) -> f64 {
        match &self.shear {
            None => self.nodes.w[j],
            Some(layer) => layer.deflection(j),
        }
    }
}

/// The nodes a touching face end (slot `slot`, of body slot / 2) is coupled through: each of
/// its cut link's two nodes that is in contact and held by another body, with the stiffness
/// h G_p / s of the part between them (N/mm), s under a spacing. Where s < dx / 2 that is
/// stiffer than a whole link.
fn end_couplings(
    nodes: &NodeRow,
    layer: &ShearLayer,
    width: f64,
    slot: usize,
) -> [Option<(usize, f64)>; 2] {
    let end = &nodes.ends[slot];
    let link = end.link as usize;
    let parts = layer.cut_link_stiffness(width, nodes.dx, end.e);
    [(link, parts.0), (link + 1, parts.1)].map(|(i, part)| {
        let other = nodes.owner[i];
        let coupled = layer.active[i] && other != FREE && other as usize != slot / 2;
        coupled.then_some((i, part))
    })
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

#[cfg(test)]
mod tests {
    use super::Simulation;
    use crate::model::Model;
    use crate::scene::{BedPush, FaceEnds, FoundationKind, Scene};
    use rapier2d::prelude::{Rotation, Vector};

    /// Configuration 3 with `edit`.
    fn config3(edit: impl FnOnce(&mut Scene)) -> Model {
        let file = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenes/config-3.toml");
        let mut scene = Scene::load(&file).unwrap();
        edit(&mut scene);
        Model::compile(&scene).unwrap()
    }

    /// A simulation of `model` driven to 6 mm, its bed pressed and the bed's loads taken.
    fn at_6mm(model: &Model) -> Simulation<'_> {
        let mut sim = Simulation::new(model);
        while sim.depth() < 6.0 {
            sim.step(model.solver.dt_max_s).unwrap();
        }
        sim.press_bed();
        sim.bed_loads();
        sim
    }

    /// Configuration 3 driven to 6 mm, then the bed's loads on the scale it pushes hardest,
    /// and minus the gradient of the bed's energy in that scale's pose (x, y, angle) by central
    /// differences, the other bodies held: ((fx, fy, tau), (-dE/dx, -dE/dy, -dE/dangle)).
    fn loads_and_gradient(foundation: FoundationKind, push: BedPush) -> ([f64; 3], [f64; 3]) {
        let model = config3(|s| {
            s.model.foundation = foundation;
            s.model.bed_push = push;
        });
        let mut sim = at_6mm(&model);
        let i = (0..sim.loads.len())
            .max_by(|&a, &b| sim.loads[a].fy.total_cmp(&sim.loads[b].fy))
            .unwrap();
        let l = sim.loads[i];
        let handle = sim.row.as_ref().unwrap().bodies[i];
        let (t0, a0) = {
            let b = &sim.world.bodies[handle];
            (b.translation(), b.rotation().angle())
        };
        let mut energy_at = |dx: f64, dy: f64, da: f64| {
            let b = &mut sim.world.bodies[handle];
            b.set_translation(Vector::new(t0.x + dx, t0.y + dy), false);
            b.set_rotation(Rotation::new(a0 + da), false);
            sim.press_bed();
            sim.bed_loads(); // the pressures the energy is read with
            sim.bed_energy()
        };
        let (h, ha) = (1e-5, 1e-6);
        let gradient = [
            -(energy_at(h, 0.0, 0.0) - energy_at(-h, 0.0, 0.0)) / (2.0 * h),
            -(energy_at(0.0, h, 0.0) - energy_at(0.0, -h, 0.0)) / (2.0 * h),
            -(energy_at(0.0, 0.0, ha) - energy_at(0.0, 0.0, -ha)) / (2.0 * ha),
        ];
        ([l.fx, l.fy, l.tau], gradient)
    }

    #[test]
    fn the_normal_push_is_the_gradient_of_the_beds_energy() {
        for foundation in [FoundationKind::Winkler, FoundationKind::ShearLayer] {
            let (load, gradient) = loads_and_gradient(foundation, BedPush::Normal);
            // The torque is about the body's centre: divided by the half length (17.5 mm), the
            // three compare alike.
            let scale = [1.0, 1.0, 1.0 / 17.5];
            for k in 0..3 {
                let (f, g) = (load[k] * scale[k], gradient[k] * scale[k]);
                assert!(
                    (f - g).abs() < 1e-4 * load[1].abs(),
                    "{foundation:?} dof {k}: load {f} against -dE {g} (fy {})",
                    load[1]
                );
            }
        }
    }

    #[test]
    fn two_bodies_on_neighbouring_nodes_bound_the_stable_step() {
        // The shear layer's link between two nodes held by two bodies is a spring h G_p / dx
        // between them. Runs rarely meet the state (the layer frees the shallower node where
        // the owner changes; far/x08 and thin02 do), so it is made: configuration 3 at 6 mm,
        // one node inside the run of the scale pushed hardest handed to another scale. Its two links couple the two
        // equal masses m with 2 h G_p / dx, whose omega^2 = 4 h G_p / (dx m) alone bounds
        // the stable step 2 / omega.
        let model = config3(|_| {});
        let mut sim = at_6mm(&model);
        sim.anchor_loads();
        let before = sim.dt_stable;
        let i = (0..sim.loads.len())
            .max_by(|&a, &b| sim.loads[a].fy.total_cmp(&sim.loads[b].fy))
            .unwrap();
        let layer = sim.shear.as_mut().unwrap();
        let run: Vec<usize> = (0..sim.nodes.len())
            .filter(|&j| sim.nodes.owner[j] == i as u32 && layer.active[j])
            .filter(|&j| sim.nodes.cover[j] == 1.0)
            .collect();
        assert!(run.len() >= 3, "{run:?}");
        let j = run[run.len() / 2];
        sim.nodes.owner[j] = ((i + 1) % sim.poses.len()) as u32;
        let link = model.substrate.width * layer.g / sim.nodes.dx;
        let mass = sim.row.as_ref().unwrap().shape.mass;
        let bound = 2.0 / (4.0 * link / mass).sqrt();
        sim.bed_loads();
        sim.anchor_loads();
        assert!(
            before > bound,
            "{before} against {bound}: the state would not test it"
        );
        eprintln!(
            "stable step {before:.3e} -> {:.3e} s (bound {bound:.3e})",
            sim.dt_stable
        );
        assert!(sim.dt_stable <= bound, "{} against {bound}", sim.dt_stable);
    }

    #[test]
    fn a_body_across_a_face_end_bounds_the_stable_step() {
        // With the face ends as nodes of the layer, a touching end and the node beyond it
        // outside its face are joined by a part s of a link, h G_p / s, stiffer than a whole
        // link where s < dx / 2. Made as above: configuration 3 at 6 mm, the node beyond the
        // touching end nearest a node put in contact with the scale it lies under (the
        // neighbour's, beside the end). The two equal masses m coupled by h G_p / s have
        // omega^2 = 2 h G_p / (s m), which alone bounds the step 2 / omega.
        let model = config3(|s| s.solver.face_ends = FaceEnds::Nodes);
        let mut sim = at_6mm(&model);
        sim.anchor_loads();
        let before = sim.dt_stable;
        let dx = sim.nodes.dx;
        // The node beyond each touching end: left of a face's first end, right of its last.
        let (slot, node, s) = (0..sim.nodes.ends.len())
            .filter(|&k| sim.nodes.ends[k].on)
            .map(|k| {
                let end = &sim.nodes.ends[k];
                let link = end.link as usize;
                match k % 2 {
                    0 => (k, link, end.e),
                    _ => (k, link + 1, dx - end.e),
                }
            })
            .min_by(|a, b| a.2.total_cmp(&b.2))
            .expect("a touching end");
        let scales = sim.poses.len();
        let beside = if slot % 2 == 0 {
            slot / 2 + scales - 1
        } else {
            slot / 2 + 1
        } % scales;
        let owner = sim.nodes.owner[node];
        if owner as usize >= scales || owner as usize == slot / 2 {
            sim.nodes.owner[node] = beside as u32;
            (sim.nodes.face_x[node], sim.nodes.face_y[node]) =
                (sim.nodes.x(node), -sim.nodes.w[node]);
        }
        let layer = sim.shear.as_mut().unwrap();
        layer.active[node] = true;
        let width = model.substrate.width;
        let part = width * layer.g / s;
        // The coupling is the part on the node's side of the end, and only it.
        let couplings = super::end_couplings(&sim.nodes, layer, width, slot);
        let expected = if slot % 2 == 0 {
            [Some((node, part)), None]
        } else {
            [None, Some((node, part))]
        };
        for (got, want) in couplings.iter().zip(expected) {
            match (got, want) {
                (Some((i, k)), Some((j, w))) => assert!(*i == j && (k / w - 1.0).abs() < 1e-12),
                (None, None) => {}
                _ => panic!("{couplings:?} against {expected:?}"),
            }
        }
        let mass = sim.row.as_ref().unwrap().shape.mass;
        let bound = 2.0 / (2.0 * part / mass).sqrt();
        assert!(
            before > bound,
            "{before} against {bound}: the state would not test it"
        );
        // Each side's stiffness takes twice the part: the end's body at the end, the other
        // at its node (the end's own push and dish aside, so the end is let go for the base).
        let (a, b) = (slot / 2, sim.nodes.owner[node] as usize);
        sim.nodes.ends[slot].on = false;
        sim.bed_loads();
        let base = (sim.loads[a].kyy, sim.loads[b].kyy);
        sim.nodes.ends[slot].on = true;
        sim.bed_loads();
        let cover = sim.nodes.cover[node];
        let gained = (sim.loads[a].kyy - base.0, sim.loads[b].kyy - base.1);
        assert!(gained.0 >= 2.0 * part, "{gained:?} against {part}");
        assert!(
            (gained.1 / (2.0 * cover * cover * part) - 1.0).abs() < 1e-9,
            "{gained:?}"
        );
        sim.anchor_loads();
        eprintln!(
            "s = {s:.3} mm, scales {} and {}: stable step {before:.3e} -> {:.3e} s (bound {bound:.3e})",
            slot / 2,
            sim.nodes.owner[node],
            sim.dt_stable
        );
        assert!(sim.dt_stable <= bound, "{} against {bound}", sim.dt_stable);
    }

    #[test]
    fn the_vertical_push_is_not_on_an_inclined_face() {
        // Winkler's vertical push leaves out the -s f sideways part of the gradient: the free
        // traction `bed_incline_work_nmm` measures.
        let (load, gradient) = loads_and_gradient(FoundationKind::Winkler, BedPush::Vertical);
        assert_eq!(load[0], 0.0);
        assert!((load[1] - gradient[1]).abs() < 1e-4 * load[1].abs());
        assert!(gradient[0].abs() > 0.05 * load[1].abs(), "{gradient:?}");
    }
}
