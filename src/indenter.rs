//! The rigid cylindrical indenter: its profile and where it first touches.

use crate::model::Model;
use crate::scale::ScaleShape;

/// Height of the circle's lower edge at horizontal offset `dx` from its axis, relative to the
/// axis; None outside the circle's span.
#[inline]
pub fn lower_edge(radius: f64, dx: f64) -> Option<f64> {
    let s = radius * radius - dx * dx;
    (s >= 0.0).then(|| -s.sqrt())
}

/// Half the width of a circle of radius `r` cut by a line `d` above its lowest point: the
/// half-chord of a cylinder pressed `d` deep (r once d passes r, the whole lower half).
#[inline]
pub fn half_chord(r: f64, d: f64) -> f64 {
    (r * r - (r - d.clamp(0.0, r)).powi(2)).sqrt()
}

/// Axis height at which a circle of radius `r` at `x_c`, coming straight down, first touches a
/// convex polygon (vertices counter-clockwise); None if it never does.
pub fn touch_height(r: f64, x_c: f64, poly: &[(f64, f64)]) -> Option<f64> {
    let mut best: Option<f64> = None;
    let mut take = |y: f64| best = Some(best.map_or(y, |b: f64| b.max(y)));
    for (k, &(px, py)) in poly.iter().enumerate() {
        if let Some(e) = lower_edge(r, px - x_c) {
            take(py - e);
        }
        let (qx, qy) = poly[(k + 1) % poly.len()];
        let (ex, ey) = (qx - px, qy - py);
        let len = (ex * ex + ey * ey).sqrt();
        // Outward normal of a counter-clockwise polygon.
        let (nx, ny) = (ey / len, -ex / len);
        if ny > 0.0 && ex.abs() > 0.0 {
            let fx = x_c - r * nx;
            let s = (fx - px) / ex;
            if (0.0..=1.0).contains(&s) {
                take(py + s * ey + r * ny);
            }
        }
    }
    best
}

/// Axis height of first contact with the substrate or any scale at rest (the origin of d).
pub fn first_contact_height(model: &Model, shape: Option<&ScaleShape>) -> f64 {
    let r = model.indenter.radius;
    let x_c = model.indenter.x;
    let mut y = r; // the bare surface at y = 0
    if let (Some(row), Some(shape)) = (&model.scales, shape) {
        for i in 0..row.exits.len() {
            let pose = shape.rest_pose(row, i);
            if let Some(h) = touch_height(r, x_c, &shape.corners(pose)) {
                y = y.max(h);
            }
        }
    }
    y
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_on_a_square() {
        let sq = [(-1.0, -1.0), (1.0, -1.0), (1.0, 1.0), (-1.0, 1.0)];
        // Above the middle: touches the top face.
        assert!((touch_height(2.0, 0.0, &sq).unwrap() - 3.0).abs() < 1e-12);
        // Off to the side: touches the corner (1, 1).
        let y = touch_height(2.0, 2.0, &sq).unwrap();
        assert!((y - (1.0 + 3f64.sqrt())).abs() < 1e-12);
        assert!(touch_height(0.5, 5.0, &sq).is_none());
    }
}
