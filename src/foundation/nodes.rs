//! The lumped bed: a row of nodes at a set spacing, pressed by the bodies above them.

/// Node owner: no body presses the node.
pub const FREE: u32 = u32::MAX;
/// Node owner: the indenter presses the node.
pub const INDENTER: u32 = u32::MAX - 1;

/// The lumped bed: nodes at x_j = x0 + j dx, each a vertical spring of tributary area dx h.
///
/// A node's deflection is that of the deepest body over it; its reaction goes to that body
/// (one-sided: no tension), vertically by default, as in Winkler's model (normal to the
/// undeformed surface), or along the face normal (`BedPush`, applied by `Simulation`). On an
/// inclined or end-sweeping face the vertical force does work the bed does not store (on an
/// incline it is the frictionless normal force plus a horizontal traction slope p dx h the
/// bed supplies for free); the energy balance counts it (`Simulation`).
/// Buffers are allocated once.
#[derive(Debug, Clone)]
pub struct NodeRow {
    pub x0: f64,
    pub dx: f64,
    /// Deflection (mm, positive down).
    pub w: Vec<f64>,
    /// Fraction of the node's tributary strip under the pressing face (1 but at face ends).
    pub cover: Vec<f64>,
    /// Where the node pushes the face: the middle of the covered part of its strip (x_j but
    /// at face ends), and the face's height there (mm); w = -cover * face_y.
    pub face_x: Vec<f64>,
    pub face_y: Vec<f64>,
    /// Which body presses it: a scale index, [`INDENTER`] or [`FREE`].
    pub owner: Vec<u32>,
    /// Nodes [lo, hi) pressed since the last clear: outside, w is zero and owner FREE.
    pub span: (usize, usize),
    /// Every node pressed since the last clear, in order of x, as of the last
    /// [`NodeRow::list_pressed`].
    pub pressed: Vec<u32>,
    /// Face ends as nodes of the shear layer (empty: face ends take nodes on by their cover):
    /// slot 2 i + side holds scale i's lower (side 0) or upper (side 1) end in x.
    pub ends: Vec<FaceEnd>,
}

/// A face end less deep than this (mm) is at the surface: a scale at rest has its exposed
/// face start there, up to round-off.
const END_DEPTH_MM: f64 = 1e-9;

/// A scale face's end below the surface, inserted into the shear layer's link that holds it.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct FaceEnd {
    /// Pressed since the last clear.
    pub present: bool,
    /// Link l (nodes l, l + 1), the end e past x_l, its depth (mm) and where it is.
    pub link: u32,
    pub e: f64,
    pub w: f64,
    pub x: f64,
    pub y: f64,
    /// Whether it touches (the last solve's state) and its push on the face (N), with the
    /// derivative of the bed's energy along x at fixed depths (N).
    pub on: bool,
    pub force: f64,
    pub traction: f64,
    /// The layer's depth at the end's place before the solve (mm): where a caught end's
    /// push starts its work.
    pub layer_w: f64,
}

impl NodeRow {
    /// Nodes covering [lo, hi] on a grid through `origin` (the indenter axis, so that an
    /// unscaled bed is exactly symmetric about it).
    pub fn new(origin: f64, dx: f64, lo: f64, hi: f64) -> NodeRow {
        let j0 = ((lo - origin) / dx).floor();
        let j1 = ((hi - origin) / dx).ceil();
        let n = (j1 - j0) as usize + 1;
        NodeRow {
            x0: origin + j0 * dx,
            dx,
            w: vec![0.0; n],
            cover: vec![1.0; n],
            face_x: vec![0.0; n],
            face_y: vec![0.0; n],
            owner: vec![FREE; n],
            span: (0, 0),
            pressed: Vec::with_capacity(n),
            ends: Vec::new(),
        }
    }

    /// Insert the faces' ends of `scales` scales into the shear layer (full depth inside a
    /// face, nothing outside) instead of taking them on by cover.
    pub fn insert_ends(&mut self, scales: usize) {
        self.ends = vec![FaceEnd::default(); 2 * scales];
    }

    pub fn len(&self) -> usize {
        self.w.len()
    }

    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }

    #[inline]
    pub fn x(&self, j: usize) -> f64 {
        self.x0 + j as f64 * self.dx
    }

    /// Free every node of `range` (every pressed one if it holds the span).
    pub fn clear(&mut self, range: std::ops::Range<usize>) {
        self.w[range.clone()].fill(0.0);
        self.owner[range].fill(FREE);
        self.span = (0, 0);
        self.pressed.clear();
        for e in &mut self.ends {
            e.present = false;
        }
    }

    /// Indices of the nodes with x in [a, b].
    #[inline]
    fn span(&self, a: f64, b: f64) -> std::ops::Range<usize> {
        let n = self.len() as f64;
        let j0 = ((a - self.x0) / self.dx).ceil().clamp(0.0, n) as usize;
        let j1 = ((b - self.x0) / self.dx).floor().clamp(-1.0, n - 1.0) as i64 + 1;
        j0..(j1.max(j0 as i64) as usize)
    }

    /// Press the nodes of `range` with the face `face(x)` gives at a node's x: where it
    /// pushes the node and the fraction of the node's strip it covers (a cover of 0 or less:
    /// none), for the nodes where this body is the deepest so far. Every node of the range
    /// is written (by selects), with its own values where this body is not the deeper.
    #[inline]
    fn press_range(
        &mut self,
        range: std::ops::Range<usize>,
        owner: u32,
        face: impl Fn(f64) -> ((f64, f64), f64),
    ) {
        let (x0, dx, start) = (self.x0, self.dx, range.start);
        let (mut first, mut last) = (usize::MAX, 0);
        let nodes = self.w[range.clone()]
            .iter_mut()
            .zip(&mut self.owner[range.clone()])
            .zip(&mut self.face_x[range.clone()])
            .zip(&mut self.face_y[range.clone()])
            .zip(&mut self.cover[range]);
        for (k, ((((w, o), fx), fy), c)) in nodes.enumerate() {
            let j = start + k;
            // Through u32 (the row is far shorter): one conversion instruction, same value.
            let ((at, y), cover) = face(x0 + f64::from(j as u32) * dx);
            let depth = -cover * y;
            let take = cover > 0.0 && depth > *w;
            if take {
                // The span of the nodes this body takes.
                first = first.min(j);
                last = j;
            }
            *w = if take { depth } else { *w };
            *fx = if take { at } else { *fx };
            *fy = if take { y } else { *fy };
            *c = if take { cover } else { *c };
            *o = if take { owner } else { *o };
        }
        self.widen((first, last));
    }

    /// The list of pressed nodes, in order of x, after the presses since the last clear.
    pub fn list_pressed(&mut self) {
        self.pressed.clear();
        let (lo, hi) = self.span;
        for (j, &o) in self.owner[lo..hi].iter().enumerate() {
            if o != FREE {
                self.pressed.push((lo + j) as u32);
            }
        }
    }

    /// Widen the span to hold nodes [first, last] (none if first > last).
    fn widen(&mut self, (first, last): (usize, usize)) {
        if first > last {
            return;
        }
        self.span = if self.span.0 < self.span.1 {
            (self.span.0.min(first), self.span.1.max(last + 1))
        } else {
            (first, last + 1)
        };
    }

    /// A straight face from `p` to `q` pressing down.
    ///
    /// A node under a face end is pressed to the face's depth (at the middle of the part of its
    /// tributary strip [x - dx/2, x + dx/2] the face covers) times the fraction c it covers,
    /// and pushes the face there with c times its reaction (the derivative of the bed's
    /// energy along the face's motion). A buried face end (the exposed part's start on a
    /// scale turned tip down, a sunken tip) then takes a node on gradually as it sweeps over
    /// it, instead of pushing it its whole depth down in one step: a jump of the bed's energy
    /// and a kick to the scale.
    pub fn press_segment(&mut self, owner: u32, p: (f64, f64), q: (f64, f64)) {
        if p.1.min(q.1) >= 0.0 || (q.0 - p.0).abs() < 1e-12 {
            return;
        }
        let (a, b) = if p.0 < q.0 { (p, q) } else { (q, p) };
        let slope = (b.1 - a.1) / (b.0 - a.0);
        if !self.ends.is_empty() {
            return self.press_between(owner, a, b, slope);
        }
        let half = 0.5 * self.dx;
        let per_dx = 1.0 / self.dx;
        // Only the part below the surface presses: skip the nodes a node spacing or more
        // beyond where the face crosses it.
        let crossing = || a.0 + (b.0 - a.0) * a.1 / (a.1 - b.1);
        let from_x = if a.1 >= 0.0 {
            crossing() - self.dx
        } else {
            a.0 - half
        };
        let to_x = if b.1 >= 0.0 {
            crossing() + self.dx
        } else {
            b.0 + half
        };
        let range = self.span(from_x, to_x);
        self.press_range(range, owner, |x| {
            let (lo, hi) = (x - half, x + half);
            // Plain selects, not f64::max and min (which check for NaN): the same for the
            // finite values here, and about a fifth of the loop's instructions.
            let from = if lo > a.0 { lo } else { a.0 };
            let to = if hi < b.0 { hi } else { b.0 };
            let cover = (to - from) * per_dx;
            let cover = if cover < 1.0 { cover } else { 1.0 };
            let at = if cover < 1.0 { 0.5 * (from + to) } else { x };
            ((at, a.1 + slope * (at - a.0)), cover)
        });
    }

    /// [`Self::press_segment`] with face ends: the nodes over the part of the face below
    /// the surface at its depth, and its two ends there.
    fn press_between(&mut self, owner: u32, a: (f64, f64), b: (f64, f64), slope: f64) {
        let crossing = || a.0 + (b.0 - a.0) * a.1 / (a.1 - b.1);
        let lo = if a.1 < 0.0 { a } else { (crossing(), 0.0) };
        let hi = if b.1 < 0.0 { b } else { (crossing(), 0.0) };
        let range = self.span(lo.0, hi.0);
        self.press_range(range, owner, |x| ((x, a.1 + slope * (x - a.0)), 1.0));
        let n = self.len();
        let (x0, dx) = (self.x0, self.dx);
        for (side, end) in [(0, lo), (1, hi)] {
            let slot = &mut self.ends[2 * owner as usize + side];
            slot.present = false;
            let l = ((end.0 - x0) / dx).floor();
            // Not in the row's first or last link, where the free edge's ghost node is.
            if end.1 > -END_DEPTH_MM || l < 1.0 || l + 2.0 >= n as f64 {
                continue;
            }
            (slot.present, slot.link, slot.e) = (true, l as u32, end.0 - (x0 + l * dx));
            (slot.w, slot.x, slot.y) = (-end.1, end.0, end.1);
        }
    }

    /// The lower half of a circle pressing down.
    pub fn press_circle(&mut self, x_c: f64, y_c: f64, r: f64) {
        if y_c - r >= 0.0 {
            return;
        }
        // Only the chord below the surface presses.
        let half = if y_c > 0.0 {
            (r * r - y_c * y_c).sqrt()
        } else {
            r
        };
        let range = self.span(x_c - half, x_c + half);
        self.press_range(range, INDENTER, |x| {
            let dx = x - x_c;
            let root = (r * r - dx * dx).max(0.0).sqrt();
            ((x, y_c - root), 1.0)
        });
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_is_symmetric_about_origin_and_covers_range() {
        let n = NodeRow::new(100.0, 0.5, 80.3, 119.9);
        assert!(n.x(0) <= 80.3 && n.x(n.len() - 1) >= 119.9);
        assert!(((n.x(0) - 100.0) / 0.5).fract().abs() < 1e-12);
    }

    #[test]
    fn deepest_body_owns_the_node() {
        let mut n = NodeRow::new(0.0, 1.0, -5.0, 5.0);
        n.press_circle(0.0, 9.0, 10.0); // 1 mm deep at x = 0
        n.press_segment(3, (-5.0, -0.5), (5.0, -0.5));
        let j = 5; // x = 0
        assert_eq!(n.x(j), 0.0);
        assert_eq!(n.owner[j], INDENTER);
        assert!((n.w[j] - 1.0).abs() < 1e-12);
        assert_eq!(n.owner[1], 3);
        assert!((n.w[1] - 0.5).abs() < 1e-12);
        // The end node's strip is half under the face.
        assert!((n.cover[0] - 0.5).abs() < 1e-12 && (n.w[0] - 0.25).abs() < 1e-12);
    }

    #[test]
    fn a_buried_face_end_takes_a_node_on_gradually() {
        // A level face 0.5 mm deep whose left end sweeps over the node at x = 0.
        let mut last = 0.0;
        for i in 0..=40 {
            let a = 1.0 - i as f64 * 0.05;
            let mut n = NodeRow::new(0.0, 1.0, -3.0, 3.0);
            n.press_segment(0, (a, -0.5), (10.0, -0.5));
            let w = n.w[3];
            assert_eq!(n.x(3), 0.0);
            assert!(
                w >= last && w - last <= 0.5 * 0.05 + 1e-12,
                "jump to {w} at a = {a}"
            );
            last = w;
        }
        assert!((last - 0.5).abs() < 1e-12);
    }
}
