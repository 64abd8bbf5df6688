#!/usr/bin/env python3
"""How the embedded parts of neighbouring scales couple through the substrate, in plane-strain
linear elasticity: a check of the refined anchor's premise (README, "Model variants": the
interference acts on the rotation relative to the neighbours, so a row turning together is
softer). Not part of squama; needs numpy and scipy (pip install numpy scipy).

Each embedded part is a rigid strip l_e long and t thick, running back and down at theta from
its exit point on the free surface y = 0; exit points delta apart. Strip 0 is turned tip-down
about the midpoint of its embedded length (the anchor's pivot) with no translation, and:
  free  the neighbours are held by the substrate alone: how do they turn and move?
  held  the neighbours are fixed: the torque on strip 0;
  row   every strip turned alike (translations fixed): the torque on the middle one;
  alone no neighbours: the torque on strip 0.
Q4 elements on a square grid, selective reduced integration (volumetric part at one point, so
a near-incompressible solid does not lock), strips as rigid master-slave bodies; bottom and
sides fixed. Usage: python3 docs/strip_coupling.py [delta,theta ...] (default: the thesis').
"""
import math
import sys

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla


def element_stiffness(h, nu):
    """8x8 stiffness of an h x h square (unit E, unit width), deviatoric part at 2x2 Gauss points
    and volumetric part at the centre."""
    lam = nu / ((1 + nu) * (1 - 2 * nu))
    mu = 1 / (2 * (1 + nu))
    vol = (lam + 2 * mu / 3) * np.array([[1, 1, 0], [1, 1, 0], [0, 0, 0.0]])
    dev = mu * np.array([[4 / 3, -2 / 3, 0], [-2 / 3, 4 / 3, 0], [0, 0, 1.0]])

    def b(xi, eta):
        dn = 0.5 / h * np.array([[-(1 - eta), 1 - eta, 1 + eta, -(1 + eta)],
                                 [-(1 - xi), -(1 + xi), 1 + xi, 1 - xi]])
        m = np.zeros((3, 8))
        m[0, 0::2], m[1, 1::2] = dn[0], dn[1]
        m[2, 0::2], m[2, 1::2] = dn[1], dn[0]
        return m

    jac = (h / 2) ** 2
    g = 1 / math.sqrt(3)
    ke = sum(b(x, y).T @ dev @ b(x, y) * jac for x in (-g, g) for y in (-g, g))
    return ke + b(0, 0).T @ vol @ b(0, 0) * 4 * jac


def solve(delta, theta_deg, mode="free", neighbours=1, le=11.0, t=1.0, h=0.2, half_width=60.0,
          depth=40.0, nu=0.49):
    """Rotations (as fractions of strip 0's) and translations (mm per rad) of every strip, and
    the torque on strip 0 per unit E and unit width (N mm per rad per MPa per mm)."""
    th = math.radians(theta_deg)
    nx, ny = round(2 * half_width / h), round(depth / h)
    x, y = np.meshgrid(np.linspace(-half_width, half_width, nx + 1), np.linspace(-depth, 0, ny + 1),
                       indexing="ij")
    x, y = x.ravel(), y.ravel()
    n_nodes = x.size
    i, j = (a.ravel() for a in np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij"))
    node = lambda a, c: a * (ny + 1) + c  # noqa: E731
    conn = np.stack([node(i, j), node(i + 1, j), node(i + 1, j + 1), node(i, j + 1)], 1)
    dofs = np.stack([2 * conn, 2 * conn + 1], 2).reshape(-1, 8)
    ke = element_stiffness(h, nu)
    k = sp.coo_matrix((np.tile(ke.ravel(), len(dofs)),
                       (np.repeat(dofs, 8, 1).ravel(), np.tile(dofs, (1, 8)).ravel())),
                      shape=(2 * n_nodes, 2 * n_nodes)).tocsr()

    back = np.array([-math.cos(th), -math.sin(th)])  # along the strip, into the substrate
    normal = np.array([math.sin(th), -math.cos(th)])
    strips = list(range(-neighbours, neighbours + 1)) if mode != "alone" else [0]
    body = -np.ones(n_nodes, int)
    pivots = []
    for b_i, s in enumerate(strips):
        rx, ry = x - s * delta, y
        along, across = rx * back[0] + ry * back[1], rx * normal[0] + ry * normal[1]
        inside = (along >= -1e-9) & (along <= le + 1e-9) & (np.abs(across) <= t / 2 + 1e-9)
        assert not np.any(body[inside] >= 0), "strips overlap"
        body[inside] = b_i
        pivots.append(np.array([s * delta, 0.0]) + back * le / 2)
    fixed = (np.abs(y + depth) < 1e-9) | (np.abs(np.abs(x) - half_width) < 1e-9)
    free = np.where((body < 0) & ~fixed)[0]
    n_free, n_body = 2 * len(free), 3 * len(strips)

    # Full displacements from the reduced unknowns: free nodes, then (u_x, u_y, w) per strip.
    rows = [2 * free, 2 * free + 1]
    cols = [np.arange(0, n_free, 2), np.arange(1, n_free, 2)]
    vals = [np.ones(len(free)), np.ones(len(free))]
    for b_i, (px, py) in enumerate(pivots):
        nodes = np.where(body == b_i)[0]
        base = n_free + 3 * b_i
        for r, c, v in ((2 * nodes, base, 1.0), (2 * nodes, base + 2, -(y[nodes] - py)),
                        (2 * nodes + 1, base + 1, 1.0), (2 * nodes + 1, base + 2, x[nodes] - px)):
            rows.append(r)
            cols.append(np.full(len(nodes), c))
            vals.append(np.broadcast_to(v, nodes.shape).astype(float))
    tr = sp.coo_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                       shape=(2 * n_nodes, n_free + n_body)).tocsr()
    kr = (tr.T @ k @ tr).tocsc()

    w = -1e-3  # clockwise: tip down
    main = strips.index(0)
    prescribed = {n_free + 3 * main + d: 0.0 for d in range(3)}
    prescribed[n_free + 3 * main + 2] = w
    if mode in ("held", "row"):
        for b_i in range(len(strips)):
            for d in range(3):
                prescribed.setdefault(n_free + 3 * b_i + d, w if (d == 2 and mode == "row") else 0.0)
    p_idx = np.array(sorted(prescribed))
    p_val = np.array([prescribed[a] for a in p_idx])
    f_idx = np.setdiff1d(np.arange(n_free + n_body), p_idx)
    u = np.zeros(n_free + n_body)
    u[p_idx] = p_val
    u[f_idx] = spla.spsolve(kr[f_idx][:, f_idx], -kr[f_idx][:, p_idx] @ p_val)
    torque = (kr[n_free + 3 * main + 2, :] @ u).item() / w
    res = {s: (u[n_free + 3 * b + 2] / w, u[n_free + 3 * b:n_free + 3 * b + 2] / abs(w))
           for b, s in enumerate(strips)}
    return res, torque


def main():
    cases = [tuple(map(float, a.split(","))) for a in sys.argv[1:]] or [
        (20.0, 10.0), (15.0, 10.0), (10.0, 10.0), (15.0, 5.0), (4.0, 30.0)]
    for delta, theta in cases:
        free, t_free = solve(delta, theta, "free", neighbours=3)
        _, t_alone = solve(delta, theta, "alone")
        _, t_held = solve(delta, theta, "held", neighbours=3)
        _, t_row = solve(delta, theta, "row", neighbours=3)
        offset = delta * math.cos(math.radians(theta))
        print(f"delta {delta:g} mm, theta {theta:g} deg (offset along the strips {offset:.1f} mm, "
              f"l_e 11): free neighbours turn {free[-1][0]:+.3f} (-x) and {free[1][0]:+.3f} (+x) "
              f"of the turn, move {np.round(free[-1][1], 2)} and {np.round(free[1][1], 2)} mm/rad;"
              f" torque alone {t_alone:.1f} N mm/rad per MPa per mm, x{t_free / t_alone:.3f} "
              f"with free neighbours, x{t_held / t_alone:.3f} held, x{t_row / t_alone:.3f} "
              f"the row turning together", flush=True)


if __name__ == "__main__":
    main()
