//! The shear layer that couples neighbouring nodes (physics.md, the Pasternak layer).

use super::law::{expand, Expansion};
use super::KaoLaw;

/// Newton stops when no free node's pressure exceeds this (MPa): about 1e-8 of the
/// pressures of interest.
const RESIDUAL_TOL: f64 = 1e-9;
/// Deflections below this are zero (mm); a tail is written out as far as its decay from the
/// core's edge stays above the same number.
const FLUSH_MM: f64 = 1e-30;

/// Nodes beyond the pressed and the nonlinear ones that a shear-layer solve includes: the
/// core's margin, and the first step by which an exact solve grows it (then doubling).
const CORE_MARGIN: usize = 16;

/// The shear layer (physics.md): p = K w^m - G_p w'' couples neighbouring nodes, with
/// G_p = G H_s / 3 and G = E / 3 (incompressible), so G_p = E H_s / 9: the shear stiffness of a
/// layer of depth H_s whose displacement decays linearly with depth.
///
/// Nodes under a body follow it (w = the body's penetration) while they push on it (p >= 0);
/// the others are free (p = 0) and form the dish around the contact. The substrate's ends are
/// free edges (w' = 0).
///
/// Each solve is Newton on the tridiagonal system with an active set, warm-started from the
/// last one, over a core: the nodes in contact and a margin. Each side beyond it is a free
/// tail whose first node follows the core's edge node, w_out = out_ref + ratio (w_edge -
/// edge_ref):
/// - where the dish is inside the regularisation layer (|w| < w_reg) the law is linear and
///   this is exact: a free linear node follows its inward neighbour, w_j = decay w_(j+1), with
///   decay from the row end inwards (the edge: 2c / (k + 2c); then c / (k + 2c - c decay)),
///   k the layer's slope and c = G_p / dx^2;
/// - nearer, where the dish is past the layer, the same recursion on the law's tangent
///   linearises the tail about a refresh: an exact solve over every pressed node and every
///   node past the layer. The next refresh comes when an edge node has moved by
///   `TAIL_DRIFT` of its deflection there, or a pressed node in a tail reaches its body.
///
/// The tails' energy follows from the force on the edge node (exact for the linear parts,
/// from the refresh's sum for the others), and their deflections are written only at a
/// refresh: [`ShearLayer::deflection`] adds the drift since.
///
/// With `solver.face_ends = "nodes"` a scale face's end below the surface is a node of the
/// layer inserted into the link that holds it, without a spring: in contact it is held at the
/// face's depth, and the free nodes beside it see it, at its part of the link, in place of
/// the node across it (the link's two parts in its energy); free, it lies on the straight link
/// and changes nothing. It is caught and released like the nodes, so the kink of the layer at
/// a face end is where the end is, not at the nearest node inside it.
#[derive(Debug, Clone)]
pub struct ShearLayer {
    /// G_p (N/mm per mm of width).
    pub g: f64,
    /// Deflection (mm): solved in the core; in the tails as of the last refresh.
    w: Vec<f64>,
    /// The Kao law's bonded pressure at w (MPa), kept from the solve.
    p: Vec<f64>,
    /// Where the law was last evaluated exactly, and its pressure and first three
    /// derivatives there: nearby (within [`TAYLOR`](super::law::TAYLOR) relative) it is extended by a Taylor
    /// polynomial instead of recomputing w^m.
    base: Vec<Expansion>,
    /// Node in contact with its body.
    pub active: Vec<bool>,
    /// Nodes [lo, hi) the last solve worked on with the full law.
    core: (usize, usize),
    /// Nodes [lo, hi) outside which w is zero: the core and its tails.
    extent: (usize, usize),
    /// The tails beyond the core's left and right edges.
    tails: [Tail; 2],
    /// Tail nodes: dw_j / dw_edge of their side since the refresh.
    drift: Vec<f64>,
    /// Active-set passes and Newton iterations of the last solve, and the refreshes so far
    /// (diagnostics).
    pub last_passes: usize,
    pub last_newton: usize,
    refreshes: u64,
    /// Exact solves (refreshes) that ran out of active-set passes: their state stands
    /// unsettled. The run reports the count (`layer_unsettled_solves`).
    pub unsettled: u64,
    /// `decay[k]`: the ratio w_j / w_(j+1) of a free linear tail at k nodes from its row end,
    /// for the (c, k) in `decay_for`.
    decay: Vec<f64>,
    decay_for: (f64, f64),
    /// Bed energy per area and shear energy per width of a linear tail of L nodes, per unit
    /// square of its core edge's deflection (the link to the core included), for L = 0..=n.
    tail_bed: Vec<f64>,
    tail_shear: Vec<f64>,
    /// Scratch of the Newton solve: the law's tangent at every core node's w, and the
    /// eliminated system (upper coefficient and right-hand side over the pivot).
    tangent: Vec<f64>,
    upper: Vec<f64>,
    rhs: Vec<f64>,
    /// Face ends inserted into the links: link j (nodes j, j + 1) holds a face's end
    /// `end_e[j]` past x_j at depth `end_w[j]` (0: none), a node without a spring that
    /// touches (`end_on[j]`: pinned at end_w) or lies on the straight link (free, the same
    /// as none). `end_links` lists the links holding one.
    pub end_w: Vec<f64>,
    pub end_e: Vec<f64>,
    pub end_on: Vec<bool>,
    pub end_links: Vec<u32>,
}

/// Shortest part of a link cut by a face end (fraction of the spacing): keeps the link's
/// conductance finite where an end falls on a node.
const END_EPS: f64 = 1e-6;

/// The two parts (mm) of a link of length dx cut e from its left node, each at least
/// END_EPS dx.
#[inline]
fn cut_parts(dx: f64, e: f64) -> (f64, f64) {
    (e.max(END_EPS * dx), (dx - e).max(END_EPS * dx))
}

/// One side's free tail beyond the core, as of the last refresh.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
struct Tail {
    /// The core's edge node and the tail's first node then (mm).
    edge_ref: f64,
    out_ref: f64,
    /// d w_out / d w_edge.
    ratio: f64,
    /// The tail's energy then, its link to the core included (N mm per mm of width).
    energy_ref: f64,
    /// True when the whole tail is inside the regularisation layer: linear, so exact for
    /// any drift that keeps it there.
    linear: bool,
}

/// Relative drift of a core edge node past which a nonlinear tail is linearised again. The
/// tail's pressures are then off by about m (m - 1) / 2 TAIL_DRIFT^2, 1e-5 of themselves (the
/// second-order term of the law); configuration 3's curve moves by 0.1% of its peak (RMS)
/// against solving the whole dish every step (README, "Numerics"), and runs a quarter faster.
const TAIL_DRIFT: f64 = 1e-2;

/// The ratio w_j / w_(j+1) of a free node with tangent t whose outer neighbour follows it at
/// `outer` (None: j is the row's free end, its ghost mirroring w_(j+1)).
fn chain(c: f64, t: f64, outer: Option<f64>) -> f64 {
    match outer {
        None => 2.0 * c / (t + 2.0 * c),
        Some(r) => c / (t + 2.0 * c - c * r),
    }
}

impl ShearLayer {
    pub fn new(g: f64, n: usize) -> ShearLayer {
        ShearLayer {
            g,
            w: vec![0.0; n],
            p: vec![0.0; n],
            base: vec![Expansion::NONE; n],
            active: vec![false; n],
            core: (0, 0),
            extent: (0, 0),
            tails: [Tail::default(); 2],
            drift: vec![0.0; n],
            last_passes: 0,
            last_newton: 0,
            refreshes: 0,
            unsettled: 0,
            decay: vec![0.0; n],
            decay_for: (f64::NAN, f64::NAN),
            tail_bed: vec![0.0; n + 1],
            tail_shear: vec![0.0; n + 1],
            tangent: vec![0.0; n],
            upper: vec![0.0; n],
            rhs: vec![0.0; n],
            end_w: vec![0.0; n],
            end_e: vec![0.0; n],
            end_on: vec![false; n],
            end_links: Vec::with_capacity(n),
        }
    }

    /// Remove every face end.
    pub fn clear_ends(&mut self) {
        for &l in &self.end_links {
            self.end_w[l as usize] = 0.0;
            self.end_on[l as usize] = false;
        }
        self.end_links.clear();
    }

    /// Insert a face end into link `l`, `e` past node l at depth `w`, touching if `on` (the
    /// last solve's state, a warm start); a deeper end already there keeps the link.
    pub fn insert_end(&mut self, l: usize, e: f64, w: f64, on: bool) {
        // Not beside a row end, whose ghost node the links do not know.
        debug_assert!(l >= 1 && l + 3 <= self.w.len(), "end in link {l}");
        if self.end_w[l] > 0.0 {
            if self.end_w[l] >= w {
                return;
            }
        } else {
            self.end_links.push(l as u32);
        }
        (self.end_w[l], self.end_e[l], self.end_on[l]) = (w, e, on);
    }

    /// Share of a spacing node j stands for: half at the row's two ends, whose free edges the
    /// equations mirror (a ghost node across each), as the trapezoidal rule weighs them.
    #[inline]
    pub fn cell(&self, j: usize) -> f64 {
        if j == 0 || j + 1 == self.w.len() {
            0.5
        } else {
            1.0
        }
    }

    /// Stiffness (N/mm) the dish of free surface beside the edge of a contact run adds to
    /// the body at the edge node, of a layer `width` wide whose spring tangent there is `t`
    /// (MPa/mm): about h sqrt(G_p dp/dw), the decaying solution of G_p w'' = t w.
    #[inline]
    pub fn edge_stiffness(&self, width: f64, t: f64) -> f64 {
        width * (self.g * t).sqrt()
    }

    /// Stiffness (N/mm) of one link of the layer, `dx` long and `width` wide: h G_p / dx, the
    /// coupling of two bodies that hold its two nodes.
    #[inline]
    pub fn link_stiffness(&self, width: f64, dx: f64) -> f64 {
        width * self.g / dx
    }

    /// Stiffnesses (N/mm) of the two parts of a link `dx` long cut by a face end `e` past its
    /// left node, `width` wide: h G_p / e and h G_p / (dx - e), each part as the solve takes
    /// it (at least END_EPS dx). The coupling of the end's body and a body holding the node
    /// at the other end of a part.
    #[inline]
    pub fn cut_link_stiffness(&self, width: f64, dx: f64, e: f64) -> (f64, f64) {
        let (a, b) = cut_parts(dx, e);
        (width * self.g / a, width * self.g / b)
    }

    /// The layer's depth on the straight link l at `e` past node l (mm): where a free face
    /// end lies.
    #[inline]
    pub fn on_link(&self, dx: f64, l: usize, e: f64) -> f64 {
        let (a, z) = (self.deflection(l), self.deflection(l + 1));
        a + (z - a) * e / dx
    }

    /// The two parts of link l cut by its end (mm).
    #[inline]
    fn end_parts(&self, dx: f64, l: usize) -> (f64, f64) {
        cut_parts(dx, self.end_e[l])
    }

    /// The push of link l's touching end on its face (N/mm of width): the layer's shear on
    /// both sides of it (it has no spring).
    pub fn end_force(&self, dx: f64, l: usize) -> f64 {
        let (e, s) = self.end_parts(dx, l);
        let w = self.end_w[l];
        self.g * ((w - self.deflection(l)) / e + (w - self.deflection(l + 1)) / s)
    }

    /// d(energy)/d(end position) of link l's touching end at fixed depths (N/mm of width):
    /// the work per mm of an end sliding along x that the vertical push does not carry.
    pub fn end_traction(&self, dx: f64, l: usize) -> f64 {
        let (e, s) = self.end_parts(dx, l);
        let w = self.end_w[l];
        let (left, right) = (
            (w - self.deflection(l)) / e,
            (self.deflection(l + 1) - w) / s,
        );
        0.5 * self.g * (right * right - left * left)
    }

    /// Node j's neighbours' deflections, left and right; at a row end the ghost node mirrors
    /// the neighbour inside (a free edge, w' = 0).
    #[inline]
    fn neighbours(&self, j: usize) -> (f64, f64) {
        let n = self.w.len();
        let wm = if j > 0 {
            self.deflection(j - 1)
        } else {
            self.deflection(1.min(n - 1))
        };
        let wp = if j + 1 < n {
            self.deflection(j + 1)
        } else {
            self.deflection(j.saturating_sub(1))
        };
        (wm, wp)
    }

    /// Node j's links: (conductance over dx, neighbour value) of the left and the right one,
    /// a touching end standing in for the neighbour across its part of the link.
    #[inline]
    fn links(&self, dx: f64, j: usize) -> ((f64, f64), (f64, f64)) {
        let n = self.w.len();
        let c = self.g / (dx * dx);
        let (wm, wp) = self.neighbours(j);
        let left = if j > 0 && self.end_on[j - 1] {
            let (_, s) = self.end_parts(dx, j - 1);
            (self.g / (dx * s), self.end_w[j - 1])
        } else {
            (c, wm)
        };
        let right = if j + 1 < n && self.end_on[j] {
            let (e, _) = self.end_parts(dx, j);
            (self.g / (dx * e), self.end_w[j])
        } else {
            (c, wp)
        };
        (left, right)
    }

    /// Number of nodes.
    pub fn len(&self) -> usize {
        self.w.len()
    }

    pub fn is_empty(&self) -> bool {
        self.w.is_empty()
    }

    /// Bonded pressure and tangent at `w[j]`: a third-order Taylor polynomial about the last
    /// exact evaluation when w has moved less than [`TAYLOR`](super::law::TAYLOR) of it (error
    /// |m (m - 1) (m - 2) (m - 3)| TAYLOR^4 / 24 of p, under 1e-9 for m in (0, 3); the
    /// tangent's, which only sets Newton's rate, under 1e-5), exact otherwise. In a step most
    /// nodes move by far less than that. Not used within 2 w_reg of zero, where the
    /// regularised law has its kink.
    #[inline]
    fn law_at(&mut self, law: &KaoLaw, j: usize) -> (f64, f64) {
        expand(law, self.w[j], &mut self.base[j])
    }

    /// The nodes the last solve worked on with the full law; every node in contact is in it.
    pub fn core(&self) -> std::ops::Range<usize> {
        self.core.0..self.core.1
    }

    /// Deflection (mm) at node j: solved in the core, the refresh's plus the drift since in
    /// the tails.
    #[inline(always)]
    pub fn deflection(&self, j: usize) -> f64 {
        let (lo, hi) = self.core;
        if lo >= hi {
            self.w[j]
        } else if j < lo {
            self.w[j] + self.drift[j] * (self.w[lo] - self.tails[0].edge_ref)
        } else if j >= hi {
            self.w[j] + self.drift[j] * (self.w[hi - 1] - self.tails[1].edge_ref)
        } else {
            self.w[j]
        }
    }

    /// Write [`Self::deflection`] of every node of `list` into `out` at its index.
    pub fn capture(&self, list: &[u32], out: &mut [f64]) {
        for &j in list {
            out[j as usize] = self.deflection(j as usize);
        }
    }

    /// The Kao spring's bonded pressure (MPa) at node j.
    pub fn spring(&self, law: &KaoLaw, j: usize) -> f64 {
        let (lo, hi) = self.core;
        if (lo..hi).contains(&j) {
            self.p[j]
        } else {
            law.bonded(self.deflection(j))
        }
    }

    /// Surface pressure (MPa) at core node j: its spring and the layer's shear.
    #[inline]
    pub fn pressure(&self, dx: f64, j: usize) -> f64 {
        let n = self.w.len();
        if (j > 0 && self.end_on[j - 1]) || (j + 1 < n && self.end_on[j]) {
            let ((cl, wm), (cu, wp)) = self.links(dx, j);
            let w = self.w[j];
            return self.p[j] + cl * (w - wm) + cu * (w - wp);
        }
        let c = self.g / (dx * dx);
        let (wm, wp) = self.neighbours(j);
        self.p[j] - c * (wp - 2.0 * self.w[j] + wm)
    }

    /// Solve for the deflection under the obstacle `b`: a body's penetration where one
    /// presses the node (b > 0), zero elsewhere; `list` holds every pressed node, in
    /// increasing order. Returns the number of Newton iterations.
    pub fn solve(&mut self, law: &KaoLaw, dx: f64, b: &[f64], list: &[u32]) -> usize {
        self.prepare_decay(law, dx);
        debug_assert!(list.is_sorted(), "the pressed nodes in increasing order");
        let mut hull = list
            .first()
            .zip(list.last())
            .map(|(&a, &z)| (a as usize, z as usize));
        for &l in &self.end_links {
            let l = l as usize;
            hull = Some(hull.map_or((l, l + 1), |(a, z)| (a.min(l), z.max(l + 1))));
        }
        let Some((first, last)) = hull else {
            // Nothing pressed: the unloaded layer is flat.
            let (a, z) = self.extent;
            self.w[a..z].fill(0.0);
            self.p[a..z].fill(0.0);
            self.drift[a..z].fill(0.0);
            self.set_core((0, 0));
            self.extent = (0, 0);
            self.tails = [Tail::default(); 2];
            self.last_passes = 0;
            self.last_newton = 0;
            return 0;
        };
        // Solve the core against the tails as they are; refresh when that fails, the tails
        // have drifted too far, or a pressed node in a tail has reached its body.
        if self.core.0 < self.core.1 {
            let (passes, iterations, ok) = self.run_passes(law, dx, b, false);
            if ok && self.tails_hold(law, b, list) && self.ends_clear(dx) {
                self.last_passes = passes;
                self.last_newton = iterations;
                return iterations;
            }
        }
        let (passes, iterations) = self.refresh(law, dx, b, (first, last));
        self.last_passes = passes;
        self.last_newton = iterations;
        iterations
    }

    /// The active-set passes and Newton iterations over the core. With `grow`, a tail that
    /// leaves the linear layer widens the core; without, it fails the solve.
    fn run_passes(&mut self, law: &KaoLaw, dx: f64, b: &[f64], grow: bool) -> (usize, usize, bool) {
        let n = self.w.len();
        let c = self.g / (dx * dx);
        let (mut passes, mut iterations) = (0, 0);
        // Each side's growth doubles while this solve keeps growing it: a cold solve of a deep
        // dish at a fine spacing needs hundreds of nodes taken in, more than 50 passes of a
        // fixed margin reach.
        let mut step = [CORE_MARGIN; 2];
        for _outer in 0..50 {
            passes += 1;
            let (lo, hi) = self.core;
            self.pin_active(law, &b[lo..hi], lo);
            for _ in 0..30 {
                if self.eliminate(c, dx, lo, hi) < RESIDUAL_TOL {
                    break;
                }
                iterations += 1;
                if self.substitute(law, lo, hi) < RESIDUAL_TOL {
                    break;
                }
            }
            let mut changed = self.update_active(dx, &b[lo..hi], lo);
            if grow {
                // A linear tail left the layer: take more into the core (the tail is the
                // warm start) and solve again.
                let (mut lo2, mut hi2) = (lo, hi);
                if lo > 0 && self.deflection(lo - 1).abs() >= law.w_reg {
                    lo2 = lo.saturating_sub(step[0]);
                    step[0] *= 2;
                }
                if hi < n && self.deflection(hi).abs() >= law.w_reg {
                    hi2 = (hi + step[1]).min(n);
                    step[1] *= 2;
                }
                if (lo2, hi2) != (lo, hi) {
                    // The nodes taken in start from the tail's present deflection.
                    for j in (lo2..lo).chain(hi..hi2) {
                        self.settle(law, j);
                    }
                    self.write_linear_tails(law, dx, (lo2, hi2));
                    self.set_core((lo2, hi2));
                    changed = true;
                }
            }
            if !changed {
                return (passes, iterations, true);
            }
        }
        (passes, iterations, false)
    }

    /// Before the Newton iterations: the nodes of the core from `lo` on, under the obstacle
    /// `b` (of the core's length), that no longer have a body over them leave the active set;
    /// the active ones take the body's penetration and the law there.
    fn pin_active(&mut self, law: &KaoLaw, b: &[f64], lo: usize) {
        let len = b.len();
        let active = &mut self.active[lo..][..len];
        let (w, p) = (&mut self.w[lo..][..len], &mut self.p[lo..][..len]);
        let (tangent, base) = (&mut self.tangent[lo..][..len], &mut self.base[lo..][..len]);
        for k in 0..len {
            if b[k] <= 0.0 {
                active[k] = false;
            } else if active[k] {
                w[k] = b[k];
                (p[k], tangent[k]) = expand(law, w[k], &mut base[k]);
            }
        }
    }

    /// After them: release the nodes that pull on their body, catch the nodes the body has
    /// passed. True if the active set changed.
    fn update_active(&mut self, dx: f64, b: &[f64], lo: usize) -> bool {
        let len = b.len();
        if len == 0 {
            return false;
        }
        let n = self.w.len();
        let c = self.g / (dx * dx);
        let mut changed = false;
        // Beside a touching end a node's shear takes the cut link: pressure() (and the same
        // test as below) first; the loop below leaves those nodes alone.
        for i in 0..self.end_links.len() {
            let l = self.end_links[i] as usize;
            for j in [l, l + 1] {
                if self.end_on[l] && (lo..lo + len).contains(&j) && b[j - lo] > 0.0 {
                    if self.active[j] && self.pressure(dx, j) < -RESIDUAL_TOL {
                        self.active[j] = false;
                        changed = true;
                    } else if !self.active[j] && self.w[j] < b[j - lo] - 1e-12 {
                        self.active[j] = true;
                        changed = true;
                    }
                }
            }
        }
        // The core's edge nodes have their outer neighbours in the tails.
        let edges = [self.pressure(dx, lo), self.pressure(dx, lo + len - 1)];
        let active = &mut self.active[lo..][..len];
        let (w, p) = (&self.w[lo..][..len], &self.p[lo..][..len]);
        let beside_end = |j: usize| (j > 0 && self.end_on[j - 1]) || (j + 1 < n && self.end_on[j]);
        let ends = !self.end_links.is_empty();
        for k in 0..len {
            if b[k] <= 0.0 || (ends && beside_end(lo + k)) {
                continue;
            }
            if active[k] {
                let pressure = if k == 0 {
                    edges[0]
                } else if k + 1 == len {
                    edges[1]
                } else {
                    // pressure(): its spring less the shear, both neighbours in the core.
                    p[k] - c * (w[k + 1] - 2.0 * w[k] + w[k - 1])
                };
                if pressure < -RESIDUAL_TOL {
                    active[k] = false;
                    changed = true;
                }
            } else if w[k] < b[k] - 1e-12 {
                active[k] = true;
                changed = true;
            }
        }
        // The face ends: released when they pull, caught when the link passes above them.
        for i in 0..self.end_links.len() {
            let l = self.end_links[i] as usize;
            if l < lo || l + 1 >= lo + len {
                continue;
            }
            if self.end_on[l] {
                if self.end_force(dx, l) < -RESIDUAL_TOL * dx {
                    self.end_on[l] = false;
                    changed = true;
                }
            } else if self.on_link(dx, l, self.end_e[l]) < self.end_w[l] - 1e-12 {
                self.end_on[l] = true;
                changed = true;
            }
        }
        changed
    }

    /// True while every face end outside the core (free there) stays clear of the layer: the
    /// straight link under it passes below it.
    fn ends_clear(&self, dx: f64) -> bool {
        let (lo, hi) = self.core;
        self.end_links.iter().all(|&l| {
            let l = l as usize;
            if l >= lo && l + 1 < hi {
                return true;
            }
            !self.end_on[l] && self.on_link(dx, l, self.end_e[l]) >= self.end_w[l] - 1e-12
        })
    }

    /// True while each tail is still a good linearisation (a linear one inside the layer, a
    /// nonlinear one within [`TAIL_DRIFT`] of its refresh) and clear of the bodies over it.
    fn tails_hold(&self, law: &KaoLaw, b: &[f64], list: &[u32]) -> bool {
        let (lo, hi) = self.core;
        let n = self.w.len();
        let ok = |t: &Tail, edge: f64| {
            let dw = edge - t.edge_ref;
            if t.linear {
                (t.out_ref + t.ratio * dw).abs() < law.w_reg
            } else {
                dw.abs() <= TAIL_DRIFT * t.edge_ref.abs().max(law.w_reg)
            }
        };
        (lo == 0 || ok(&self.tails[0], self.w[lo]))
            && (hi == n || ok(&self.tails[1], self.w[hi - 1]))
            && {
                // The pressed nodes in the tails: the list's ends (it is in increasing order).
                let (a, z) = (
                    list.partition_point(|&j| (j as usize) < lo),
                    list.partition_point(|&j| (j as usize) < hi),
                );
                list[..a]
                    .iter()
                    .chain(&list[z..])
                    .all(|&j| self.deflection(j as usize) >= b[j as usize] - 1e-12)
            }
    }

    /// An exact solve over the pressed nodes and every node past the layer (the tails beyond
    /// them linear), then the core cut down to the nodes in contact and a margin and the
    /// tails between linearised about it.
    fn refresh(
        &mut self,
        law: &KaoLaw,
        dx: f64,
        b: &[f64],
        (first, last): (usize, usize),
    ) -> (usize, usize) {
        let n = self.w.len();
        self.refreshes += 1;
        // The tails with their drift are the warm start.
        let (lo, hi) = self.core;
        let (a, z) = self.extent;
        for j in (a..z).filter(|&j| j < lo || j >= hi) {
            self.settle(law, j);
        }
        let (mut big_lo, mut big_hi) = (first, last + 1);
        for j in a..z {
            if self.w[j].abs() >= law.w_reg {
                (big_lo, big_hi) = (big_lo.min(j), big_hi.max(j + 1));
            }
        }
        let big = (
            big_lo.saturating_sub(CORE_MARGIN),
            (big_hi + CORE_MARGIN).min(n),
        );
        self.write_linear_tails(law, dx, big);
        self.set_core(big);
        let (passes, iterations, settled) = self.run_passes(law, dx, b, true);
        self.unsettled += u64::from(!settled);
        // The tails are exact now: write them out, then keep the pressed part as the core.
        let big = self.core;
        self.write_linear_tails(law, dx, big);
        // The core: the nodes in contact and a margin (pressed nodes clear of their body
        // may lie in the tails).
        let mut touching: Option<(usize, usize)> = None;
        for j in (first..=last).filter(|&j| self.active[j]) {
            touching = Some(touching.map_or((j, j), |(a, z)| (a, z.max(j))));
        }
        for &l in self.end_links.iter().filter(|&&l| self.end_on[l as usize]) {
            let l = l as usize;
            touching = Some(touching.map_or((l, l + 1), |(a, z)| (a.min(l), z.max(l + 1))));
        }
        let (first, last) = touching.unwrap_or((first, last));
        let core = (
            first.saturating_sub(CORE_MARGIN).max(big.0),
            (last + 1 + CORE_MARGIN).min(big.1),
        );
        self.linearise(law, dx, big, core);
        (passes, iterations)
    }

    /// Take `core` as the core, with the exact solution over `big` (the linear tails beyond
    /// it written): the tails between are linearised about it, their energies summed.
    fn linearise(&mut self, law: &KaoLaw, dx: f64, big: (usize, usize), core: (usize, usize)) {
        let n = self.w.len();
        let c = self.g / (dx * dx);
        let (lo, hi) = core;
        let (a, z) = self.extent;
        // Each tail node's ratio to its inward neighbour (stored in drift): the linear tail's
        // beyond `big`, the recursion on the tangent from there in; then their products out
        // from the core's edges.
        let outer_left = |s: &Self, j: usize| match j {
            0 => None,
            _ if j == big.0 => Some(s.decay[j - 1]),
            _ => Some(s.drift[j - 1]),
        };
        for j in big.0..lo {
            self.drift[j] = chain(c, self.tangent[j], outer_left(self, j));
        }
        let left = outer_left(self, lo);
        for j in a..big.0 {
            self.drift[j] = self.decay[j];
        }
        let outer_right = |s: &Self, j: usize| match j {
            _ if j + 1 == n => None,
            _ if j + 1 == big.1 => Some(s.decay[n - 2 - j]),
            _ => Some(s.drift[j + 1]),
        };
        for j in (hi..big.1).rev() {
            self.drift[j] = chain(c, self.tangent[j], outer_right(self, j));
        }
        let right = (hi < n).then(|| outer_right(self, hi - 1)).flatten();
        for j in big.1..z {
            self.drift[j] = self.decay[n - 1 - j];
        }
        let mut f = 1.0;
        for j in (a..lo).rev() {
            f *= self.drift[j];
            self.drift[j] = f;
        }
        f = 1.0;
        for j in hi..z {
            f *= self.drift[j];
            self.drift[j] = f;
        }
        let link = |w0: f64, w1: f64| 0.5 * self.g * (w1 - w0).powi(2) / dx;
        let linear_energy = |j: usize, len: usize| {
            self.w[j].powi(2) * (self.tail_bed[len] * dx + self.tail_shear[len])
        };
        let mut tails = [Tail::default(); 2];
        if let Some(ratio) = left {
            let mut e = linear_energy(big.0, big.0);
            for j in big.0..lo {
                e += self.cell(j) * dx * law.energy_from(self.w[j], self.p[j])
                    + link(self.w[j], self.w[j + 1]);
            }
            tails[0] = Tail {
                edge_ref: self.w[lo],
                out_ref: self.w[lo - 1],
                ratio,
                energy_ref: e,
                linear: lo == big.0,
            };
        }
        if let Some(ratio) = right {
            let mut e = linear_energy(big.1 - 1, n - big.1);
            for j in hi..big.1 {
                e += self.cell(j) * dx * law.energy_from(self.w[j], self.p[j])
                    + link(self.w[j - 1], self.w[j]);
            }
            tails[1] = Tail {
                edge_ref: self.w[hi - 1],
                out_ref: self.w[hi],
                ratio,
                energy_ref: e,
                linear: hi == big.1,
            };
        }
        self.tails = tails;
        self.set_core(core);
    }

    /// Write tail node j's present deflection (with its drift since the refresh) and the law
    /// there into its fields, as a core node keeps them.
    fn settle(&mut self, law: &KaoLaw, j: usize) {
        self.w[j] = self.deflection(j);
        self.drift[j] = 0.0;
        (self.p[j], self.tangent[j]) = self.law_at(law, j);
    }

    /// Take [lo, hi) as the core; nodes that leave it are free tail nodes.
    fn set_core(&mut self, (lo, hi): (usize, usize)) {
        let (a, z) = self.core;
        for j in (a..z).filter(|&j| j < lo || j >= hi) {
            self.active[j] = false;
        }
        for &l in &self.end_links {
            let l = l as usize;
            if l < lo || l + 1 >= hi {
                self.end_on[l] = false;
            }
        }
        self.core = (lo, hi);
    }

    /// The linear tails' ratios and energies for this spacing and layer slope (computed
    /// again only when they change, as in the calibration's fits). A tail of L nodes is the
    /// node next to the core, at ratio decay[L - 1], and the tail of L - 1 nodes scaled by it.
    fn prepare_decay(&mut self, law: &KaoLaw, dx: f64) {
        let (c, k) = (self.g / (dx * dx), law.tangent(0.0));
        if self.decay_for == (c, k) {
            return;
        }
        let mut outer = None;
        for l in 0..self.decay.len() {
            let ratio = chain(c, k, outer);
            self.decay[l] = ratio;
            let r2 = ratio * ratio;
            // The first node added is the row's end: half a cell, as in `cell`.
            let cell = if l == 0 { 0.5 } else { 1.0 };
            self.tail_bed[l + 1] = r2 * (0.5 * cell * k + self.tail_bed[l]);
            self.tail_shear[l + 1] =
                0.5 * self.g / dx * (1.0 - ratio).powi(2) + r2 * self.tail_shear[l];
            outer = Some(ratio);
        }
        self.decay_for = (c, k);
    }

    /// Make `core` the core with exact linear tails beyond it, written out from its edge
    /// values as far as their decay stays above [`FLUSH_MM`] (the last extent zeroed beyond
    /// them).
    fn write_linear_tails(&mut self, law: &KaoLaw, dx: f64, core: (usize, usize)) {
        let n = self.w.len();
        let (lo, hi) = core;
        let k = law.tangent(0.0);
        let (old_lo, old_hi) = self.extent;
        let (mut a, mut z) = (lo, hi);
        let (edge, mut f) = (self.w[lo], 1.0);
        for j in (0..lo).rev() {
            f *= self.decay[j];
            if f < FLUSH_MM {
                break;
            }
            let v = f * edge;
            (self.w[j], self.p[j], self.tangent[j], self.drift[j]) = (v, k * v, k, f);
            a = j;
        }
        let (edge, mut f) = (self.w[hi - 1], 1.0);
        for j in hi..n {
            f *= self.decay[n - 1 - j];
            if f < FLUSH_MM {
                break;
            }
            let v = f * edge;
            (self.w[j], self.p[j], self.tangent[j], self.drift[j]) = (v, k * v, k, f);
            z = j + 1;
        }
        for j in (old_lo..old_hi).filter(|&j| j < a || j >= z) {
            (self.w[j], self.p[j], self.drift[j]) = (0.0, 0.0, 0.0);
        }
        let tail = |len: usize, edge: f64| Tail {
            edge_ref: edge,
            out_ref: self.decay[len - 1] * edge,
            ratio: self.decay[len - 1],
            energy_ref: edge * edge * (self.tail_bed[len] * dx + self.tail_shear[len]),
            linear: true,
        };
        self.tails = [
            if lo > 0 {
                tail(lo, self.w[lo])
            } else {
                Tail::default()
            },
            if hi < n {
                tail(n - hi, self.w[hi - 1])
            } else {
                Tail::default()
            },
        ];
        self.extent = (a, z);
    }

    /// First half of a Newton step over the core [lo, hi): the tridiagonal system of the free
    /// nodes at the current w (rows of the active nodes: identity; the tails eliminated into
    /// the edge rows), assembled and eliminated forward (Thomas) in one sweep, from the p and
    /// tangent kept at w. Keeps per row the eliminated right-hand side and upper coefficient,
    /// both over the pivot, so that the back substitution is one multiply-add a row. Returns
    /// the largest residual (MPa).
    fn eliminate(&mut self, c: f64, dx: f64, lo: usize, hi: usize) -> f64 {
        let n = self.w.len();
        let g = self.g;
        let (end_w, end_e, end_on) = (&self.end_w, &self.end_e, &self.end_on);
        let [left, right] = self.tails;
        // The core's rows as slices of one length: no bounds checks in the sweep.
        let len = hi - lo;
        let (w, p) = (&self.w[lo..hi][..len], &self.p[lo..hi][..len]);
        let (tangent, active) = (&self.tangent[lo..hi][..len], &self.active[lo..hi][..len]);
        let (upper, rhs_out) = (&mut self.upper[lo..hi][..len], &mut self.rhs[lo..hi][..len]);
        let mut worst: f64 = 0.0;
        // The previous row after elimination: 1 / its pivot (one division a row, the chain's
        // only one), its upper coefficient and its right-hand side.
        let (mut inv, mut up, mut y) = (1.0, 0.0, 0.0);
        for k in 0..len {
            if active[k] {
                (inv, up, y) = (1.0, 0.0, 0.0);
                upper[k] = 0.0;
                rhs_out[k] = 0.0;
                continue;
            }
            let j = lo + k;
            // Free edge: ghost node mirrors the neighbour (w' = 0).
            let (cl, cu) = match (j == 0, j + 1 == n) {
                (true, true) => (0.0, 0.0),
                (true, false) => (0.0, 2.0 * c),
                (false, true) => (2.0 * c, 0.0),
                _ => (c, c),
            };
            let wj = w[k];
            // At the core's edges the outer neighbour is the tail's.
            let (wm, lk) = if k > 0 {
                (w[k - 1], 0.0)
            } else {
                (
                    left.out_ref + left.ratio * (wj - left.edge_ref),
                    cl * left.ratio,
                )
            };
            let (wp, uk) = if k + 1 < len {
                (w[k + 1], 0.0)
            } else {
                (
                    right.out_ref + right.ratio * (wj - right.edge_ref),
                    cu * right.ratio,
                )
            };
            // A touching end in a link stands in for the neighbour across it: a known value
            // at its part of the link, no coupling to the neighbour.
            let (mut cl, mut cu, mut wm, mut wp, mut lk, mut uk) = (cl, cu, wm, wp, lk, uk);
            let (mut coupled_l, mut coupled_r) = (true, true);
            if j > 0 && end_on[j - 1] {
                cl = g / (dx * cut_parts(dx, end_e[j - 1]).1);
                (wm, lk, coupled_l) = (end_w[j - 1], 0.0, false);
            }
            if j + 1 < n && end_on[j] {
                cu = g / (dx * cut_parts(dx, end_e[j]).0);
                (wp, uk, coupled_r) = (end_w[j], 0.0, false);
            }
            let r = p[k] + (cl + cu) * wj - cl * wm - cu * wp;
            // A plain select, not f64::max: the same for these numbers (a NaN keeps worst).
            worst = if r.abs() > worst { r.abs() } else { worst };
            // Row j is (-cl, t + cl + cu - tails, -cu | -r); the core's first row has nothing
            // before it.
            let f = if k > 0 && coupled_l { -cl * inv } else { 0.0 };
            let pivot = tangent[k] + cl + cu - lk - uk - f * up;
            up = if coupled_r { -cu } else { 0.0 };
            let rhs = -r - f * y;
            // Keep the sweep out of subnormal numbers (see FLUSH_MM).
            y = if rhs.abs() < 1e-200 { 0.0 } else { rhs };
            inv = 1.0 / pivot;
            upper[k] = up * inv;
            rhs_out[k] = y * inv;
        }
        worst
    }

    /// Second half of the Newton step: back substitution, the update of w and of the law
    /// there, in one sweep. Returns the residual left, which is the law's curvature over the
    /// step, p(w + dw) - p(w) - t dw (the rest of the system is linear and solved exactly):
    /// whether the step converged is known without assembling again.
    fn substitute(&mut self, law: &KaoLaw, lo: usize, hi: usize) -> f64 {
        // The core's rows as slices of one length: no bounds checks in the sweep.
        let len = hi - lo;
        let w = &mut self.w[lo..hi][..len];
        let (p, tangent) = (&mut self.p[lo..hi][..len], &mut self.tangent[lo..hi][..len]);
        let base = &mut self.base[lo..hi][..len];
        let active = &self.active[lo..hi][..len];
        let (rhs, upper) = (&self.rhs[lo..hi][..len], &self.upper[lo..hi][..len]);
        let mut worst: f64 = 0.0;
        let mut next = 0.0;
        for k in (0..len).rev() {
            let dw = rhs[k] - upper[k] * next;
            let dw = if dw.abs() < 1e-200 { 0.0 } else { dw };
            next = dw;
            if active[k] {
                continue;
            }
            let wk = w[k] + dw;
            // Far from every contact the dish decays to nothing: flush it to zero before it
            // reaches subnormal numbers, which are a hundred times slower.
            w[k] = if wk.abs() < FLUSH_MM { 0.0 } else { wk };
            let (pk, tk) = expand(law, w[k], &mut base[k]);
            // A plain select, not f64::max: the same for these numbers (a NaN keeps worst).
            let r = (pk - p[k] - tangent[k] * dw).abs();
            worst = if r > worst { r } else { worst };
            (p[k], tangent[k]) = (pk, tk);
        }
        worst
    }

    /// Energy of the layer (N mm): the springs and the shear, summed in the core, from the
    /// force on its edge nodes in the tails.
    pub fn energy(&self, law: &KaoLaw, dx: f64, width: f64) -> f64 {
        let (lo, hi) = self.core;
        if lo >= hi {
            return 0.0;
        }
        let n = self.w.len();
        let mut e: f64 = (lo..hi)
            .filter(|&j| self.w[j] != 0.0)
            .map(|j| self.cell(j) * dx * law.energy_from(self.w[j], self.p[j]))
            .sum();
        e += self.w[lo..hi]
            .windows(2)
            .map(|p| 0.5 * self.g * (p[1] - p[0]).powi(2) / dx)
            .sum::<f64>();
        // A touching end bends its link: both parts instead of the straight link.
        for &l in &self.end_links {
            let l = l as usize;
            if self.end_on[l] && l >= lo && l + 1 < hi {
                let (a, z, w) = (self.w[l], self.w[l + 1], self.end_w[l]);
                let (pe, ps) = self.end_parts(dx, l);
                e += 0.5
                    * self.g
                    * ((w - a).powi(2) / pe + (z - w).powi(2) / ps - (z - a).powi(2) / dx);
            }
        }
        let k = self.g / dx;
        for (t, edge, present) in [
            (&self.tails[0], self.w[lo], lo > 0),
            (&self.tails[1], self.w[hi - 1], hi < n),
        ] {
            if present {
                let dw = edge - t.edge_ref;
                e += t.energy_ref
                    + k * ((t.edge_ref - t.out_ref) * dw + 0.5 * (1.0 - t.ratio) * dw * dw);
            }
        }
        width * e
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::foundation::law::TAYLOR;

    #[test]
    fn taylor_extension_stays_within_its_bound() {
        // m of the Winkler and shear-layer calibrations and two far from them.
        for m in [0.5, 0.87, 1.16, 2.5] {
            let law = KaoLaw::new(0.01, m, 1e-3);
            let mut layer = ShearLayer::new(1.0, 1);
            for w0 in [-3.0, 0.004, 0.5, 12.0] {
                layer.w[0] = w0;
                layer.law_at(&law, 0);
                for f in [-1.0, -0.5, 0.3, 1.0] {
                    let w = w0 * (1.0 + f * TAYLOR);
                    layer.w[0] = w;
                    let (p, t) = layer.law_at(&law, 0);
                    let (pe, te) = law.bonded_and_tangent(w);
                    // Bounds of the doc comment: 1e-9 of p, 1e-5 of the tangent.
                    assert!((p - pe).abs() <= 1e-9 * pe.abs(), "m {m} w {w}: {p} {pe}");
                    assert!((t - te).abs() <= 1e-5 * te, "m {m} w {w}: {t} {te}");
                    layer.w[0] = w0;
                }
            }
        }
    }

    /// A flat punch over the nodes `under` at depth d (spacing 0.5 mm), and its force (N/mm).
    fn punch(
        layer: &mut ShearLayer,
        law: &KaoLaw,
        d: f64,
        under: std::ops::RangeInclusive<usize>,
    ) -> f64 {
        let (dx, n) = (0.5, layer.len());
        let mut b = vec![0.0; n];
        b[under.clone()].fill(d);
        let list: Vec<u32> = under.clone().map(|j| j as u32).collect();
        layer.solve(law, dx, &b, &list);
        under.map(|j| layer.pressure(dx, j) * dx).sum()
    }

    /// A flat punch over [a, b] at depth d on a 220 mm row of spacing dx whose first node is
    /// at `x0`; with `ends`, its two ends are nodes of the layer. The layer after the solve
    /// and the punch's force (N/mm of width).
    fn punch_between(
        dx: f64,
        x0: f64,
        (a, b): (f64, f64),
        d: f64,
        ends: bool,
    ) -> (ShearLayer, f64) {
        let law = KaoLaw::new(0.007299, 1.158403, 0.01);
        let n = ((220.0 - x0) / dx) as usize + 1;
        let mut layer = ShearLayer::new(3.0222, n);
        let x = |j: usize| x0 + j as f64 * dx;
        let list: Vec<u32> = (0..n)
            .filter(|&j| x(j) >= a && x(j) <= b)
            .map(|j| j as u32)
            .collect();
        let mut obstacle = vec![0.0; n];
        // Pressed in steps, as in a run: each solve starts from the last one's dish.
        for step in 1..=40 {
            let depth = d * step as f64 / 40.0;
            for &j in &list {
                obstacle[j as usize] = depth;
            }
            layer.clear_ends();
            if ends {
                for end in [a, b] {
                    let l = ((end - x0) / dx).floor() as usize;
                    let on = layer.end_on[l];
                    layer.insert_end(l, end - x(l), depth, on);
                }
            }
            layer.solve(&law, dx, &obstacle, &list);
        }
        let nodes: f64 = list
            .iter()
            .filter(|&&j| layer.active[j as usize])
            .map(|&j| layer.pressure(dx, j as usize) * dx)
            .sum();
        let at_ends: f64 = layer
            .end_links
            .iter()
            .filter(|&&l| layer.end_on[l as usize])
            .map(|&l| layer.end_force(dx, l as usize))
            .sum();
        (layer, nodes + at_ends)
    }

    #[test]
    fn face_ends_as_nodes_put_the_kink_where_the_end_is() {
        // A punch 20.3 mm wide, 10 mm deep: the layer's dish leaves each end with a slope
        // (a kink, physics.md's membrane force) over a decay length sqrt(G_p / k) ~ 16 mm.
        // Without the ends the kink sits at the last node inside, up to a spacing in: a
        // force error of first order in the spacing that depends on where the ends fall.
        // With them, only the lumping of the springs is left (second order).
        let punch = (90.1, 110.4);
        let (_, reference) = punch_between(0.05, -0.02, punch, 10.0, true);
        for dx in [1.0, 0.5, 0.25] {
            let (mut worst_ends, mut worst_inside): (f64, f64) = (0.0, 0.0);
            for k in 0..4 {
                let x0 = -(k as f64) * dx / 4.0;
                let (_, with) = punch_between(dx, x0, punch, 10.0, true);
                let (_, without) = punch_between(dx, x0, punch, 10.0, false);
                worst_ends = worst_ends.max((with / reference - 1.0).abs());
                worst_inside = worst_inside.max((without / reference - 1.0).abs());
            }
            eprintln!(
                "dx {dx}: largest error {worst_ends:.2e} with the ends, {worst_inside:.2e} without"
            );
            assert!(worst_ends < 1e-3, "dx {dx}: {worst_ends}");
            assert!(
                worst_inside > 2.0 * dx * 1e-3 && worst_inside > 10.0 * worst_ends,
                "dx {dx}: {worst_inside}"
            );
        }
    }

    #[test]
    fn a_touching_face_end_pushes_as_the_layer_stores() {
        // The punch's force, nodes and ends, is the derivative of the layer's energy in its
        // depth, the ends' cut links included (central difference, error ~ h^2 ~ 1e-8). The
        // layer without ends agrees to 1.4e-6 (its tails' linearisation, a 1e-5 matter): 1e-5
        // holds both, and leaving the cut links out of the energy is off by 3.7e-3.
        let (dx, punch, h) = (0.5, (90.1, 110.4), 1e-4);
        let law = KaoLaw::new(0.007299, 1.158403, 0.01);
        let (layer, f) = punch_between(dx, -0.2, punch, 10.0, true);
        assert!(layer.end_links.iter().all(|&l| layer.end_on[l as usize]));
        let energy = |d: f64| {
            punch_between(dx, -0.2, punch, d, true)
                .0
                .energy(&law, dx, 1.0)
        };
        let de = (energy(10.0 + h) - energy(10.0 - h)) / (2.0 * h);
        assert!((de / f - 1.0).abs() < 1e-5, "dE/dd {de}, force {f}");
    }

    #[test]
    fn free_nodes_carry_no_pressure_and_contact_nodes_push() {
        let law = KaoLaw::new(0.01, 1.1, 1e-3);
        let n = 201;
        let mut layer = ShearLayer::new(3.0, n);
        punch(&mut layer, &law, 1.0, 90..=110);
        for j in 0..n {
            let p = layer.pressure(0.5, j);
            if layer.active[j] {
                assert!(p >= -1e-9 && (layer.w[j] - 1.0).abs() < 1e-12);
            } else {
                assert!(p.abs() < 1e-8, "free node {j} p = {p}");
            }
        }
        // The dish: free nodes next to the punch are deflected, decaying away from it.
        assert!(layer.w[89] > 0.5 && layer.w[80] < layer.w[89] && layer.w[0] < layer.w[80]);
        // Symmetry.
        assert!((layer.w[50] - layer.w[150]).abs() < 1e-9);
    }

    #[test]
    fn a_cold_solve_of_a_deep_punch_settles_at_a_fine_spacing() {
        // From a flat layer, 10 mm deep at 0.1 mm: the dish spreads about 60 mm (600 nodes)
        // each side before it falls into the linear layer. A margin of fixed growth took in
        // at most 50 x 16 nodes a side and left the far dish unsolved (residuals 4e-2 MPa).
        let (law, dx, n) = (KaoLaw::new(0.007299, 1.158403, 0.01), 0.1, 2201);
        let mut layer = ShearLayer::new(3.0222, n);
        let under = 1000..=1200;
        let mut b = vec![0.0; n];
        b[under.clone()].fill(10.0);
        let list: Vec<u32> = under.map(|j| j as u32).collect();
        layer.solve(&law, dx, &b, &list);
        assert_eq!(layer.unsettled, 0);
        let (lo, hi) = layer.core;
        assert!(
            lo > 0 && hi < n,
            "core {lo}..{hi}: the dish reached the row's ends"
        );
        for j in (0..n).filter(|&j| !layer.active[j]) {
            let p = layer.pressure(dx, j);
            assert!(p.abs() < 1e-8, "free node {j}: p = {p} MPa");
        }
    }

    #[test]
    fn the_tails_beyond_the_core_are_the_free_layer() {
        // A punch in the middle of a 1 m row: the layer's dish falls inside the linear layer
        // well before the row ends, so the core is a fraction of the row.
        let (law, dx, n) = (KaoLaw::new(0.00728, 1.16, 0.01), 0.5, 2001);
        let mut layer = ShearLayer::new(3.0, n);
        punch(&mut layer, &law, 1.0, 990..=1010);
        let (lo, hi) = layer.core;
        assert!(hi - lo < n / 3 && lo > 0 && hi < n, "core {lo}..{hi}");
        // Every free node, in the core or in a tail, is in equilibrium: the tails written from
        // the decay ratios solve the same equations as the core.
        for j in 0..n {
            if !layer.active[j] {
                let p = layer.pressure(dx, j);
                assert!(p.abs() < 1e-9, "free node {j} p = {p}");
            }
        }
        // The tails' closed-form energies are the sums over their nodes.
        let (e, sum) = (layer.energy(&law, dx, 1.0), energy_sum(&layer, &law, dx));
        assert!((e - sum).abs() < 1e-10 * sum, "{e} {sum}");
        // Lifting the punch leaves the layer flat.
        layer.solve(&law, dx, &vec![0.0; n], &[]);
        assert!(layer.w.iter().all(|&w| w == 0.0) && layer.extent == (0, 0));
    }

    /// The layer's energy per mm of width summed node by node: each spring over its cell
    /// (half at the row's ends) and each link's shear.
    fn energy_sum(layer: &ShearLayer, law: &KaoLaw, dx: f64) -> f64 {
        let bed: f64 = (0..layer.len())
            .map(|j| layer.cell(j) * law.energy_from(layer.w[j], layer.p[j]))
            .sum();
        let shear: f64 = layer
            .w
            .windows(2)
            .map(|p| 0.5 * layer.g * ((p[1] - p[0]) / dx).powi(2) * dx)
            .sum();
        dx * bed + shear
    }

    #[test]
    fn a_linear_tail_that_reaches_the_rows_end_keeps_its_end_node_half_a_cell() {
        // A shallow punch 30 nodes from the row's end: every deflection is under the
        // regularisation depth, so the tail to the end is a linear one, written in closed form.
        // Its end node counts half a cell, as the equations' mirrored edge has it; counted
        // whole, the energy was 0.25 k dx w_0^2 over the sum (4e-3 of it here; a review).
        let (law, dx, n) = (KaoLaw::new(0.00728, 1.16, 0.01), 0.5, 441);
        let mut layer = ShearLayer::new(3.0, n);
        let force = punch(&mut layer, &law, 0.005, 30..=35);
        assert!(
            layer.core.0 > 0,
            "core {:?}: no tail at the end",
            layer.core
        );
        assert!(
            layer.w[0] > 1e-3 && layer.w[0] < 0.01,
            "w_0 = {}",
            layer.w[0]
        );
        let (e, sum) = (layer.energy(&law, dx, 1.0), energy_sum(&layer, &law, dx));
        assert!((e - sum).abs() < 1e-10 * sum, "{e} {sum}");
        // Linear throughout: Clapeyron, the energy is half the force times the depth.
        assert!(
            (e / (0.5 * force * 0.005) - 1.0).abs() < 1e-9,
            "{e} {force}"
        );
    }

    #[test]
    fn the_linearised_tails_follow_an_exact_solve() {
        let (law, dx) = (KaoLaw::new(0.00728, 1.16, 0.01), 0.5);
        let mut moved = ShearLayer::new(3.0, 2001);
        punch(&mut moved, &law, 1.0, 990..=1010);
        let (lo, _) = moved.core;
        assert!(!moved.tails[0].linear && moved.deflection(lo - 40) > law.w_reg);
        // 0.4% deeper: within the drift allowed, so the tails are the linearised ones.
        let refreshes = moved.refreshes;
        let f = punch(&mut moved, &law, 1.004, 990..=1010);
        assert_eq!(moved.refreshes, refreshes);
        let mut exact = ShearLayer::new(3.0, 2001);
        let f_exact = punch(&mut exact, &law, 1.004, 990..=1010);
        // The tails' error is second order in the drift: about m (m - 1) / 2 (0.004)^2 of
        // their pressures, 1.5e-6.
        assert!((f - f_exact).abs() < 1e-5 * f_exact, "{f} {f_exact}");
        let (e, e_exact) = (moved.energy(&law, dx, 1.0), exact.energy(&law, dx, 1.0));
        assert!((e - e_exact).abs() < 1e-5 * e_exact, "{e} {e_exact}");
        for j in [lo - 40, lo - 1, 1200, 1600] {
            let (w, w_exact) = (moved.deflection(j), exact.deflection(j));
            assert!(
                (w - w_exact).abs() < 1e-5 * w_exact,
                "node {j}: {w} {w_exact}"
            );
        }
        // 5% deeper is past the drift allowed: solved exactly again.
        punch(&mut moved, &law, 1.05, 990..=1010);
        assert_eq!(moved.refreshes, refreshes + 1);
    }
}
