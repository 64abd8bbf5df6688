//! A scale's rigid geometry and mass, in its body frame (origin at the centre of mass, x along
//! the length towards the tip, y across the thickness).

use crate::anchor::Turn;
use crate::model::ScaleRow;

/// Steel density (t/mm^3 = N s^2/mm^4): 7850 kg/m^3.
pub const STEEL_DENSITY: f64 = 7.85e-9;

/// A pose in the plane: position of the centre of mass and angle (rad), with the angle's
/// sine and cosine (evaluated once, not at every point placed). Built by [`Pose::new`]; its
/// fields are read, never written (the sine and cosine would go stale).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub angle: f64,
    sin: f64,
    cos: f64,
}

impl Pose {
    pub fn new(x: f64, y: f64, angle: f64) -> Pose {
        let (sin, cos) = angle.sin_cos();
        Pose {
            x,
            y,
            angle,
            sin,
            cos,
        }
    }

    /// A pose at `angle` whose sine and cosine are those of a unit complex number (s, c) that
    /// is its rotation (rapier's, unit to its round-off): normalised, not recomputed.
    #[inline]
    pub fn from_rotation((x, y): (f64, f64), angle: f64, (s, c): (f64, f64)) -> Pose {
        let norm = 1.0 / (s * s + c * c).sqrt();
        Pose {
            x,
            y,
            angle,
            sin: s * norm,
            cos: c * norm,
        }
    }

    /// The pose's angle with its sine and cosine.
    #[inline]
    pub fn turn(&self) -> Turn {
        Turn {
            angle: self.angle,
            sin: self.sin,
            cos: self.cos,
        }
    }

    /// World coordinates of a body-frame point.
    #[inline]
    pub fn apply(&self, lx: f64, ly: f64) -> (f64, f64) {
        let (s, c) = (self.sin, self.cos);
        (self.x + c * lx - s * ly, self.y + s * lx + c * ly)
    }

    /// Where this pose puts the body point at (x, y) under `from`; (s, c) are the sine and
    /// cosine of the turn from `from` to this pose.
    #[inline]
    pub fn carried(&self, from: Pose, (s, c): (f64, f64), x: f64, y: f64) -> (f64, f64) {
        let (dx, dy) = (x - from.x, y - from.y);
        (self.x + c * dx - s * dy, self.y + s * dx + c * dy)
    }

    /// Slope dy/dx of the body's x axis (the scale's faces) under this pose.
    #[inline]
    pub fn slope(&self) -> f64 {
        self.sin / self.cos
    }
}

/// Body-frame geometry shared by every scale of a row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ScaleShape {
    /// L_s / 2
    pub half_length: f64,
    /// t / 2
    pub half_thickness: f64,
    /// x of the exit point (where the centre line meets the surface at rest): l_e - L_s/2.
    pub exit_x: f64,
    /// x where the bottom face leaves the substrate at rest: exit + (t/2) cot(theta). The
    /// bottom face beyond it is exposed and presses on the foundation nodes; the wedge before
    /// it is bonded and belongs to the anchor.
    pub exposed_from_x: f64,
    /// x of the anchor (mid embedded length): -l_s / 2.
    pub anchor_x: f64,
    /// Mass (t = N s^2/mm), mass scaling included.
    pub mass: f64,
    /// Moment of inertia about the centre of mass (t mm^2).
    pub inertia: f64,
}

impl ScaleShape {
    pub fn new(row: &ScaleRow, width: f64, mass_scale: f64) -> ScaleShape {
        let l = row.total();
        let t = row.thickness;
        let mass = STEEL_DENSITY * l * t * width * mass_scale;
        ScaleShape {
            half_length: l / 2.0,
            half_thickness: t / 2.0,
            exit_x: row.embedded - l / 2.0,
            exposed_from_x: row.embedded - l / 2.0 + 0.5 * t / row.angle.tan(),
            anchor_x: -row.exposed / 2.0,
            mass,
            inertia: mass * (l * l + t * t) / 12.0,
        }
    }

    /// The rest pose of scale i.
    pub fn rest_pose(&self, row: &ScaleRow, i: usize) -> Pose {
        let (s, c) = row.angle.sin_cos();
        let off = -self.exit_x; // centre of mass lies this far beyond the exit point
        Pose::new(row.exits[i] + off * c, off * s, row.angle)
    }

    /// Corners, counter-clockwise, in world coordinates.
    pub fn corners(&self, pose: Pose) -> [(f64, f64); 4] {
        let (a, b) = (self.half_length, self.half_thickness);
        [
            pose.apply(-a, -b),
            pose.apply(a, -b),
            pose.apply(a, b),
            pose.apply(-a, b),
        ]
    }

    /// The exposed part of the bottom face, as world end points (from exit side to tip).
    #[inline]
    pub fn exposed_bottom(&self, pose: Pose) -> ((f64, f64), (f64, f64)) {
        (
            pose.apply(self.exposed_from_x, -self.half_thickness),
            pose.apply(self.half_length, -self.half_thickness),
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn row() -> ScaleRow {
        ScaleRow {
            exposed: 24.0,
            embedded: 11.0,
            thickness: 1.0,
            spacing: 15.0,
            angle: 10f64.to_radians(),
            friction: 0.0,
            exits: vec![50.0],
        }
    }

    #[test]
    fn a_pose_from_a_rotation_keeps_its_unit_sine_and_cosine() {
        for angle in [0.3f32, -1.2, 2.9] {
            // A rotation whose complex number is unit only to single precision.
            let (s, c) = (f64::from(angle.sin()), f64::from(angle.cos()));
            let t = Pose::from_rotation((0.0, 0.0), f64::from(angle), (s, c)).turn();
            assert!((t.sin * t.sin + t.cos * t.cos - 1.0).abs() < 1e-15);
            let exact = f64::from(angle).sin_cos();
            assert!((t.sin - exact.0).abs() < 1e-7 && (t.cos - exact.1).abs() < 1e-7);
        }
    }

    #[test]
    fn rest_geometry() {
        let r = row();
        let s = ScaleShape::new(&r, 25.0, 1.0);
        let p = s.rest_pose(&r, 0);
        // The centre line crosses y = 0 at the exit point.
        let (ex, ey) = p.apply(s.exit_x, 0.0);
        assert!((ex - 50.0).abs() < 1e-12 && ey.abs() < 1e-12);
        // The exposed bottom face starts on the surface.
        let ((_, y0), (_, y1)) = s.exposed_bottom(p);
        assert!(y0.abs() < 1e-12 && y1 > 0.0);
        // Anchor to tip is l_r = l_s + l_e / 2 (eq. 24).
        assert!((s.half_length - s.anchor_x - 29.5).abs() < 1e-12);
        // 35 x 1 x 25 mm of steel: 6.87 g.
        assert!((s.mass - 6.869e-6).abs() < 1e-9);
    }
}
