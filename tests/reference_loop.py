"""Loop-by-loop NumPy port of the reference MATLAB UAV path code (duongpm/SPSO).

Independent of the project's vectorised implementation; used as a test oracle.
Each function mirrors one MATLAB file statement by statement, with MATLAB's
1-based indices shifted to 0-based, in float64 unless noted.
"""

import math

import numpy as np


def _mround(v):
    """MATLAB round: half away from zero."""
    return int(math.copysign(math.floor(abs(v) + 0.5), v))


def _atan2d(y, x):
    """MATLAB atan2d (degrees); atan2d(0, 0) = 0 as math.atan2 gives."""
    return math.degrees(math.atan2(y, x))


def decode(start, omega, lower, upper):
    """Port of SphericalToCart.m.

    start: (3,) start point; omega: (N, 3) rows (r, psi, phi);
    lower/upper: (3,) bounds (xmin, ymin, zmin) / (xmax, ymax, zmax).
    Returns the free nodes as an (N, 3) float64 array. Each node is the
    previous one (the start for node 1) plus r*(cos psi sin phi,
    cos psi cos phi, sin psi), each coordinate clamped in turn (max then min).
    """
    omega = np.asarray(omega, dtype=np.float64)
    nodes = np.zeros((omega.shape[0], 3))
    prev = [float(c) for c in start]
    for i in range(omega.shape[0]):
        r, psi, phi = (float(c) for c in omega[i])
        step = (
            r * math.cos(psi) * math.sin(phi),
            r * math.cos(psi) * math.cos(phi),
            r * math.sin(psi),
        )
        for k in range(3):
            c = prev[k] + step[k]
            if c > upper[k]:
                c = float(upper[k])
            if c < lower[k]:
                c = float(lower[k])
            nodes[i, k] = c
        prev = [float(c) for c in nodes[i]]
    return nodes


def _dist_p2s(x, a, b):
    """Port of DistP2S.m: distance from 2-D point x to segment [a, b]."""
    d_ab = math.sqrt((a[0] - b[0]) ** 2 + (a[1] - b[1]) ** 2)
    d_ax = math.sqrt((a[0] - x[0]) ** 2 + (a[1] - x[1]) ** 2)
    d_bx = math.sqrt((b[0] - x[0]) ** 2 + (b[1] - x[1]) ** 2)
    if d_ab != 0:
        dot1 = (a[0] - b[0]) * (x[0] - b[0]) + (a[1] - b[1]) * (x[1] - b[1])
        dot2 = (b[0] - a[0]) * (x[0] - a[0]) + (b[1] - a[1]) * (x[1] - a[1])
        if dot1 * dot2 >= 0:
            # det([b-a; x-a]) written out
            det = (b[0] - a[0]) * (x[1] - a[1]) - (b[1] - a[1]) * (x[0] - a[0])
            return abs(det) / d_ab
        return min(d_ax, d_bx)
    return d_ax  # a and b identical


def cost_terms(nodes, start, goal, threats, H, zmin, zmax, drone_size=1.0, danger_dist=10.0):
    """Port of MyCost.m: returns (J1, J2, J3, J4) as Python floats.

    nodes: (N, 3) free nodes (z above ground), start/goal excluded.
    threats: (K, 4) rows x, y, z, R (K may be 0). H: terrain heights
    (rows = y, columns = x), negatives already set to 0.
    Ground heights are added in float64: tests/data/cost_cases.csv
    matches that to ~1e-15 (a float32 sum misses J4 by up to 1e-5).
    """
    nodes = np.asarray(nodes, dtype=np.float64)
    n = nodes.shape[0]
    pts = (
        [[float(c) for c in start]]
        + [list(map(float, p)) for p in nodes]
        + [[float(c) for c in goal]]
    )
    x_all = [p[0] for p in pts]
    y_all = [p[1] for p in pts]
    z_all = [p[2] for p in pts]
    N = len(pts)  # full path length
    # Altitude wrt sea level = z relative + ground level
    z_abs = [0.0] * N
    for i in range(N):
        h = H[_mround(y_all[i]) - 1, _mround(x_all[i]) - 1]
        z_abs[i] = z_all[i] + float(h)
    # J1 - path length
    J1 = 0.0
    for i in range(N - 1):
        dx, dy = x_all[i + 1] - x_all[i], y_all[i + 1] - y_all[i]
        dz = z_abs[i + 1] - z_abs[i]
        J1 += math.sqrt(dx * dx + dy * dy + dz * dz)
    # J2 - threats
    J2 = 0.0
    for t in np.asarray(threats, dtype=np.float64).reshape(-1, 4):
        tx, ty, tr = float(t[0]), float(t[1]), float(t[3])
        for j in range(N - 1):
            dist = _dist_p2s((tx, ty), (x_all[j], y_all[j]), (x_all[j + 1], y_all[j + 1]))
            if dist > tr + drone_size + danger_dist:
                threat_cost = 0.0  # no collision
            elif dist < tr + drone_size:
                threat_cost = math.inf  # collision
            else:
                threat_cost = (tr + drone_size + danger_dist) - dist  # danger
            J2 += threat_cost
    # J3 - altitude (z relative to ground), free nodes only
    J3 = 0.0
    for i in range(n):
        z = float(nodes[i, 2])
        J3 += math.inf if z < 0 else abs(z - (zmax + zmin) / 2)
    # J4 - smoothness
    J4 = 0.0
    turning_max = climb_max = 45.0
    for i in range(N - 2):  # MATLAB i = 1:N-2 -> i0 = i-1
        # back to the last non-degenerate projected segment (j = i:-1:1)
        for j in range(i, -1, -1):
            s1 = (x_all[j + 1] - x_all[j], y_all[j + 1] - y_all[j])
            if s1[0] != 0 or s1[1] != 0:
                break
        # forward to the next non-degenerate projected segment (j = i:N-2)
        for j in range(i, N - 2):
            s2 = (x_all[j + 2] - x_all[j + 1], y_all[j + 2] - y_all[j + 1])
            if s2[0] != 0 or s2[1] != 0:
                break
        climb1 = _atan2d(z_abs[i + 1] - z_abs[i], math.sqrt(s1[0] ** 2 + s1[1] ** 2))
        climb2 = _atan2d(z_abs[i + 2] - z_abs[i + 1], math.sqrt(s2[0] ** 2 + s2[1] ** 2))
        turning = _atan2d(abs(s1[0] * s2[1] - s1[1] * s2[0]), s1[0] * s2[0] + s1[1] * s2[1])
        if abs(turning) > turning_max:
            J4 += abs(turning)
        if abs(climb2 - climb1) > climb_max:
            J4 += abs(climb2 - climb1)
    return float(J1), float(J2), float(J3), float(J4)


def weighted_cost(terms, weights=(5.0, 1.0, 10.0, 1.0)):
    """Overall cost of MyCost.m: b1*J1 + b2*J2 + b3*J3 + b4*J4."""
    return float(sum(w * t for w, t in zip(weights, terms, strict=True)))
