//! The rapier contacts of the last step: forces per scale and on the indenter, slips, and the
//! energy they took out.

use rapier2d::prelude::*;

use super::{ScaleContacts, Simulation};
use crate::foundation::INDENTER;

/// A contact whose bodies approached faster than this many drive speeds before the step is
/// an impact, whose normal impulse takes kinetic energy out. The balances of configurations 3
/// and 4 and of the 2.5 mm indenter's snap are the same at 10 and 50; at 2 the stick-slip
/// chatter of configuration 4 was counted as impacts (2.5% of the work).
pub const IMPACT_SPEEDS: f64 = 10.0;

/// The manifold points the solver took in the last step. rapier writes impulses back to
/// these only; a point it left out (beyond the prediction distance, or not selected) keeps
/// the impulse of the last step it was solved in, so reading every point counts stale
/// impulses (on a row whose contacts slide and stick, 327 N mm of phantom friction loss in a
/// run of 1051 N mm of work: the `stick-slip` stress case).
fn solved(m: &ContactManifold) -> impl Iterator<Item = &rapier2d::geometry::Contact> {
    m.data
        .solver_contacts
        .iter()
        .map(|sc| &m.points[sc.contact_indices()[0] as usize])
}

impl Simulation<'_> {
    /// Contact forces of the last step, per scale and on the indenter.
    pub(super) fn read_contacts(&mut self, dt: f64) {
        self.contacts.fill(ScaleContacts::default());
        self.penetration = 0.0;
        let mut on_indenter = 0.0;
        let impact_speed = IMPACT_SPEEDS * self.model.solver.drive_speed_mm_s;
        for pair in self.world.narrow_phase.contact_pairs() {
            // Neighbours' boxes overlap all along a row: most pairs have no point at all.
            if pair
                .solver_manifolds()
                .iter()
                .all(|m| m.data.solver_contacts.is_empty())
            {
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
                for p in solved(m) {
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
                        // step that halves with it: counted only above IMPACT_SPEEDS,
                        // approaching or separating, since an impact's rebound (separating fast
                        // while the soft contact still pushes) returns part of what its
                        // approach took.
                        let at = col1.position().transform_point(p.local_p1);
                        let ((a0, a1), (b0, b1)) = (v(b1, c1, at), v(b2, c2, at));
                        let dvx = 0.5 * (b0.0 - a0.0 + b1.0 - a1.0);
                        let dvy = 0.5 * (b0.1 - a0.1 + b1.1 - a1.1);
                        let tangential = ny * dvx - nx * dvy;
                        let normal = nx * dvx + ny * dvy;
                        // Its work on the scales it acts on (collider 1 gets (px, py)).
                        if c1 != INDENTER {
                            self.contact_work += 0.5 * (px * (a0.0 + a1.0) + py * (a0.1 + a1.1));
                        }
                        if c2 != INDENTER {
                            self.contact_work -= 0.5 * (px * (b0.0 + b1.0) + py * (b0.1 + b1.1));
                        }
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
                for p in solved(m) {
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
