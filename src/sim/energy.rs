//! The energy the bed and the anchors store, and the accounting of the bed's work.

use super::Simulation;
use crate::foundation::{FREE, INDENTER};
use crate::scene::BedPush;

impl Simulation<'_> {
    /// Energy in the bed, nodes and shear layer, as of the last evaluation (N mm).
    pub(super) fn bed_energy(&self) -> f64 {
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
    /// continuous in the poses, as it is since face ends take nodes on by their cover (or, as
    /// nodes of the shear layer, are caught and released where they push nothing). The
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
    pub(super) fn account_bed_energy(&mut self) {
        // The turn since the last evaluation of every scale that a node or a face end pushes,
        // now or then.
        let (mut first, mut last) = (usize::MAX, 0);
        let pushers = (self
            .prev_loaded
            .iter()
            .map(|&j| self.prev_owner[j as usize]))
        .chain(self.loaded.iter().map(|&j| self.nodes.owner[j as usize]));
        let ends = (self.prev_ends.iter().zip(&self.nodes.ends).enumerate())
            .filter(|(_, (e0, e1))| e0.on || e1.on)
            .map(|(slot, _)| (slot / 2) as u32);
        for owner in pushers.filter(|&o| o != INDENTER).chain(ends) {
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
        // Face ends: what the bed took in at each (its push times its descent, and its
        // traction times its slide along x), less the push's work on the face.
        // The push on the corner: (0, f), or (-traction, f) under the normal push.
        let sideways = |e: &crate::foundation::FaceEnd| if normal_push { e.traction } else { 0.0 };
        for (slot, (e0, e1)) in self.prev_ends.iter().zip(&self.nodes.ends).enumerate() {
            if !e0.on && !e1.on {
                continue;
            }
            let i = slot / 2;
            let (p0, p1, (s, c)) = (self.prev_poses[i], self.poses[i], self.turns[i]);
            let (f0, f1) = (e0.force, e1.force);
            // Caught or released this step: the push over half the step, from or to the
            // layer's depth at the end's place, as a node caught or released (the slide's
            // traction counts only while it touches).
            let a = match (e0.on, e1.on) {
                (true, true) => {
                    0.5 * (f0 + f1) * (e1.w - e0.w)
                        + 0.5 * (e0.traction + e1.traction) * (e1.x - e0.x)
                }
                (false, true) => 0.5 * f1 * (e1.w - e1.layer_w),
                (true, false) => {
                    let layer = self.shear.as_ref().expect("face ends are the layer's");
                    0.5 * f0 * (layer.on_link(self.nodes.dx, e0.link as usize, e0.e) - e0.w)
                }
                (false, false) => 0.0,
            };
            absorbed += a;
            free += a;
            if e0.on {
                let (x1, y1) = p1.carried(p0, (s, c), e0.x, e0.y);
                free += 0.5 * (f0 * (y1 - e0.y) - sideways(e0) * (x1 - e0.x));
            }
            if e1.on {
                let (x0, y0) = p0.carried(p1, (-s, c), e1.x, e1.y);
                free += 0.5 * (f1 * (e1.y - y0) - sideways(e1) * (e1.x - x0));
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

    /// Add the last step's work of the explicit loads on the scales, at the mean of their
    /// velocities before the step and after rapier's solve (its damping undone), to
    /// [`Self::explicit_work`].
    pub(super) fn account_explicit_work(&mut self, dt: f64) {
        let Some(row) = &self.row else { return };
        let undamp = 1.0 + self.damping * dt;
        for ((&b, &(vx0, vy0, w0)), l) in row.bodies.iter().zip(&self.velocities).zip(&self.loads) {
            let rb = &self.world.bodies[b];
            let (vx, vy, w) = (
                undamp * rb.linvel().x,
                undamp * rb.linvel().y,
                undamp * rb.angvel(),
            );
            self.explicit_work +=
                0.5 * dt * (l.fx * (vx0 + vx) + l.fy * (vy0 + vy) + l.tau * (w0 + w));
        }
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
}
