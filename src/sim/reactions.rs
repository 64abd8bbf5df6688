//! The substrate's vertical reactions about the indenter axis, and the anisotropy index.

use super::Simulation;

impl Simulation<'_> {
    /// Vertical loads on the substrate's surface: what each node carries from the body pressing
    /// it, the face ends that are nodes of the shear layer, and every anchor. They balance the
    /// indenter force.
    pub fn surface_reactions(&self) -> Reactions {
        self.reactions_of(|j| self.node_force(j), true)
    }

    /// Vertical reactions of the substrate below its surface, where the load goes: every node's
    /// Kao spring and every anchor. On the Winkler bed these are the surface loads; under the
    /// shear layer the springs of the deflected nodes that nothing presses carry part of it
    /// (p = K w^m, the layer's share -G w'' moves load sideways and sums to zero: with the
    /// free row ends' half weights, the springs' sum is the surface loads' sum).
    pub fn substrate_reactions(&self) -> Reactions {
        self.reactions_of(|j| self.node_spring(j), false)
    }

    /// The vertical reaction of node j's Kao spring on the substrate below (N): on the Winkler
    /// bed what presses the node ([`Self::node_force`]); under the shear layer the spring of
    /// every deflected node, pressed or not, the row's two end nodes at half weight.
    pub fn node_spring(&self, j: usize) -> f64 {
        match &self.shear {
            None => self.node_force(j),
            Some(layer) => layer.cell(j) * layer.spring(&self.law, j) * self.area,
        }
    }

    /// The node values `node(j)` (with the touching face ends' pushes for the `surface`) and
    /// every anchor's vertical reaction, as (x, force) pairs summed into (total, right of the
    /// axis, left of the axis, first moment about the axis).
    /// A node's value sits at the node, the lumped spring's place, even where a face end pushes
    /// it at the middle of the part it covers (up to dx/2 away).
    fn reactions_of(&self, node: impl Fn(usize) -> f64, surface: bool) -> Reactions {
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
        if surface {
            for end in self.nodes.ends.iter().filter(|e| e.on) {
                add(end.x, end.force);
            }
        }
        if let Some(row) = &self.row {
            for (i, a) in self.anchors.iter().enumerate() {
                let (ax, _) = self.poses[i].apply(row.shape.anchor_x, 0.0);
                add(ax, a.fy);
            }
        }
        r
    }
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
