"""Collision proxies of the torso for the kinematic sweep: forward kinematics and certified
signed-distance bounds along a joint-space segment, compiled with numba when it is importable
(the same functions run as plain Python otherwise and give the same numbers, slowly).

Shapes. Every collision shape of the body model (`devrobot.sim.body_model`: boxes, capsules,
spheres) becomes an inner box (centre c, axes R, half extents h >= 0, zero along degenerate
axes) swept by a sphere of radius r, which is how Bullet itself sees them: a capsule is its
segment (h = (0, 0, L/2)) swept by its radius, a sphere a point swept by its radius, a box its
extents less Bullet's collision margin swept by that margin (`BULLET_BOX_MARGIN`: PyBullet
rounds a URDF box's edges by 1 mm inside its nominal extents). Radii are padded by `PAD` (URDF
text rounding, round-off), so each proxy holds the shape that PyBullet collides. The shapes of a
finger's phalanges form a cluster bounded by one capsule, every other shape is its own cluster
(its box), and each link has a bounding sphere: three levels of proxies.

Bounds. sigma is the signed distance of two shapes (m): their distance when apart, minus their
penetration depth when they overlap. For one pair of proxies, G <= sigma:
- two segment-like proxies (capsules, spheres): G = |p_A - p_B| - r_A - r_B with p_A, p_B the
  closest points of the two segments (exact, for distance and penetration alike);
- otherwise the separating-axis bound over candidate unit axes n,
      G = max_n g_n,   g_n = |n . (c_B - c_A)| - e_A(n) - e_B(n) - r_A - r_B,
      e(n) = sum_i h_i |n . R_i|                                          (support of a box)
  (g_n is the gap between the projections of the proxies on n: any axis bounds the distance
  from below, and -g_n >= penetration since one translation along n by -g_n separates them),
  over the box axes, their cross products and the direction between the closest points that a
  few alternating projections onto the two inner boxes reach (exact for face and edge
  contacts, close to exact otherwise).
A link pair's sigma is the minimum over its shape pairs (its depth is that of the deepest).

Motion. Along the segment j(s) = j0 + s dj (link-joint angles, rad; s in [0, 1]) only the joints
between a link pair's common ancestor link and each link change their relative position (the
others move both rigidly together). With d_j = |dj_j| and w_Lj bounding the distance of any
point of link L from joint j's axis (the path through the joint origins plus L's reach; each
hop is rigid, so it holds in every configuration), a point p of L moves relative to the
ancestor at a speed |p'| <= rho_L = sum_j d_j w_Lj, and
    |p''| <= M_L = sum_j d_j (2 Omega_<j w_Lj + sum_{k >= j} d_k w_Lk),              (eq. M)
Omega_<j = sum of d_k over the joints above j (p' = sum_j dj_j a_j x (p - o_j), differentiated
with a_j' = Omega_<j x a_j and o_j' from the joints above j). Per pair rho = rho_A + rho_B
bounds |d sigma / ds| (Lipschitz) and M = M_A + M_B the relative acceleration.

Certified step. From a point s with margin m = g_n + allowance > 0 along an axis n fixed to the
common ancestor, the gap cannot close before
    m - b d - M d^2 / 2 = 0,   b = sum_L (+-n . v_L + R_L |n x w_L|)                (eq. T)
(Taylor: v_L, w_L the velocity of the proxy's centre and the angular velocity of L relative to
the ancestor at s, R_L the proxy's radius about its centre), nor before m' / rho with m' the
best margin known at s (Lipschitz; at the walk's start PyBullet's own distance counts). The
allowance is 0 for a pair that must not touch and `max_depth` for a pair already touching at
the segment's start, which may slide but not sink deeper.

The walk (`CollisionProxies.walk`) advances by the least certified step over the link pairs
that move relative to each other, each bounded by its spheres first and refined (clusters,
then shapes) only while it could be the least; a pair stays certified up to the horizon of its
last refinement. Where the least step falls below the smallest step it takes that step blind
(as the stepped sweep does), and it stops where a shape pair's proxies overlap by more than
their padding (`STALL_SLACK`): there PyBullet decides.
"""

from __future__ import annotations

import math
import re
from typing import NamedTuple

import numpy as np

try:  # the compiled kernels; plain Python below computes the same numbers
    from numba import njit

    HAVE_NUMBA = True
except ImportError:  # pragma: no cover - exercised only without numba
    HAVE_NUMBA = False

    def njit(*args, **kwargs):
        if len(args) == 1 and callable(args[0]):
            return args[0]
        return lambda fn: fn


from devrobot.sim import body_model as bm

PAD = 2e-5  # m added to every proxy radius: URDF rounding (~5e-7 m) and round-off, with room
BULLET_BOX_MARGIN = 0.001  # m: PyBullet's URDF collision margin; a box is its inner box + this
STALL_SLACK = 2 * PAD  # m: a pair's proxies must overlap by more than their padding to stop
AP_ITERATIONS = 4  # alternating projections between two inner boxes (closest-point direction)
_SEGMENT_EPS = 1e-18
_PHALANX = re.compile(r"^(.*_(?:thumb|index|middle|ring|little))_\d$")

__all__ = ["PAD", "HAVE_NUMBA", "CollisionProxies", "segment_distance", "shape_pair_bound"]


# -- geometry kernels ----------------------------------------------------------------------------
@njit(cache=True)
def _clamp01(x):
    return 0.0 if x < 0.0 else (1.0 if x > 1.0 else x)


@njit(cache=True)
def _segment_closest(p1, q1, p2, q2):
    """Closest points of segments [p1, q1] and [p2, q2]: (x, y, z) = c2 - c1 (from the first
    segment to the second; its norm is their distance)."""
    d1x, d1y, d1z = q1[0] - p1[0], q1[1] - p1[1], q1[2] - p1[2]
    d2x, d2y, d2z = q2[0] - p2[0], q2[1] - p2[1], q2[2] - p2[2]
    rx, ry, rz = p1[0] - p2[0], p1[1] - p2[1], p1[2] - p2[2]
    a = d1x * d1x + d1y * d1y + d1z * d1z
    e = d2x * d2x + d2y * d2y + d2z * d2z
    f = d2x * rx + d2y * ry + d2z * rz
    if a <= _SEGMENT_EPS and e <= _SEGMENT_EPS:
        s = 0.0
        t = 0.0
    elif a <= _SEGMENT_EPS:
        s = 0.0
        t = _clamp01(f / e)
    else:
        c = d1x * rx + d1y * ry + d1z * rz
        if e <= _SEGMENT_EPS:
            t = 0.0
            s = _clamp01(-c / a)
        else:
            b = d1x * d2x + d1y * d2y + d1z * d2z
            denom = a * e - b * b
            s = _clamp01((b * f - c * e) / denom) if denom > 0.0 else 0.0
            t = (b * s + f) / e
            if t < 0.0:
                t = 0.0
                s = _clamp01(-c / a)
            elif t > 1.0:
                t = 1.0
                s = _clamp01((b - c) / a)
    return -(rx + d1x * s - d2x * t), -(ry + d1y * s - d2y * t), -(rz + d1z * s - d2z * t)


@njit(cache=True)
def segment_distance(p1, q1, p2, q2):
    """Distance (m) between segments [p1, q1] and [p2, q2] (closest points, clamped)."""
    x, y, z = _segment_closest(p1, q1, p2, q2)
    return math.sqrt(x * x + y * y + z * z)


@njit(cache=True)
def _closest_on_box(x0, x1, x2, c, rot, half):
    """Point of the box (centre c, axes = columns of rot, half extents) nearest to x."""
    y0, y1, y2 = c[0], c[1], c[2]
    for i in range(3):
        u = (x0 - c[0]) * rot[0, i] + (x1 - c[1]) * rot[1, i] + (x2 - c[2]) * rot[2, i]
        if u > half[i]:
            u = half[i]
        elif u < -half[i]:
            u = -half[i]
        y0 += u * rot[0, i]
        y1 += u * rot[1, i]
        y2 += u * rot[2, i]
    return y0, y1, y2


@njit(cache=True)
def _axis_gap(nx, ny, nz, ca, ra, ha, cb, rb, hb):
    """Gap between the projections of two inner boxes on the unit axis n (SAT)."""
    centre = abs(nx * (cb[0] - ca[0]) + ny * (cb[1] - ca[1]) + nz * (cb[2] - ca[2]))
    extent = 0.0
    for i in range(3):
        extent += ha[i] * abs(nx * ra[0, i] + ny * ra[1, i] + nz * ra[2, i])
        extent += hb[i] * abs(nx * rb[0, i] + ny * rb[1, i] + nz * rb[2, i])
    return centre - extent


@njit(cache=True)
def _bound_and_axis(ca, ra, ha, rad_a, seg_a, cb, rb, hb, rad_b, seg_b):
    """(G, nx, ny, nz): G <= signed distance (m) of two proxies (inner box c, R, h swept by a
    radius) and the unit axis n, pointing from A to B, along which the proxies' projections
    are G apart (n = 0 where there is none: crossing segments)."""
    if seg_a and seg_b:
        za, zb = ha[2], hb[2]
        p1 = (ca[0] - ra[0, 2] * za, ca[1] - ra[1, 2] * za, ca[2] - ra[2, 2] * za)
        q1 = (ca[0] + ra[0, 2] * za, ca[1] + ra[1, 2] * za, ca[2] + ra[2, 2] * za)
        p2 = (cb[0] - rb[0, 2] * zb, cb[1] - rb[1, 2] * zb, cb[2] - rb[2, 2] * zb)
        q2 = (cb[0] + rb[0, 2] * zb, cb[1] + rb[1, 2] * zb, cb[2] + rb[2, 2] * zb)
        x, y, z = _segment_closest(p1, q1, p2, q2)
        d = math.sqrt(x * x + y * y + z * z)
        if d > 1e-9:  # closest points of convex sets: a separating axis with gap d
            return d - rad_a - rad_b, x / d, y / d, z / d
        return d - rad_a - rad_b, 0.0, 0.0, 0.0
    x0, x1, x2 = cb[0], cb[1], cb[2]
    y0, y1, y2 = _closest_on_box(x0, x1, x2, ca, ra, ha)
    for _ in range(AP_ITERATIONS):
        x0, x1, x2 = _closest_on_box(y0, y1, y2, cb, rb, hb)
        y0, y1, y2 = _closest_on_box(x0, x1, x2, ca, ra, ha)
    best, bx, by, bz = -np.inf, 0.0, 0.0, 0.0
    dx, dy, dz = x0 - y0, x1 - y1, x2 - y2
    norm = math.sqrt(dx * dx + dy * dy + dz * dz)
    if norm > 1e-12:
        dx, dy, dz = dx / norm, dy / norm, dz / norm
        best, bx, by, bz = _axis_gap(dx, dy, dz, ca, ra, ha, cb, rb, hb), dx, dy, dz
    # Box axes (a segment has only its direction), then their cross products (edge pairs).
    for i in range(3):
        if not (seg_a and i < 2):
            g = _axis_gap(ra[0, i], ra[1, i], ra[2, i], ca, ra, ha, cb, rb, hb)
            if g > best:
                best, bx, by, bz = g, ra[0, i], ra[1, i], ra[2, i]
        if not (seg_b and i < 2):
            g = _axis_gap(rb[0, i], rb[1, i], rb[2, i], ca, ra, ha, cb, rb, hb)
            if g > best:
                best, bx, by, bz = g, rb[0, i], rb[1, i], rb[2, i]
    for i in range(3):
        if seg_a and i < 2:
            continue
        for k in range(3):
            if seg_b and k < 2:
                continue
            nx = ra[1, i] * rb[2, k] - ra[2, i] * rb[1, k]
            ny = ra[2, i] * rb[0, k] - ra[0, i] * rb[2, k]
            nz = ra[0, i] * rb[1, k] - ra[1, i] * rb[0, k]
            norm = math.sqrt(nx * nx + ny * ny + nz * nz)
            if norm > 1e-6:
                nx, ny, nz = nx / norm, ny / norm, nz / norm
                g = _axis_gap(nx, ny, nz, ca, ra, ha, cb, rb, hb)
                if g > best:
                    best, bx, by, bz = g, nx, ny, nz
    if bx * (cb[0] - ca[0]) + by * (cb[1] - ca[1]) + bz * (cb[2] - ca[2]) < 0.0:
        bx, by, bz = -bx, -by, -bz  # B on the + side
    return best - rad_a - rad_b, bx, by, bz


@njit(cache=True)
def shape_pair_bound(ca, ra, ha, rad_a, seg_a, cb, rb, hb, rad_b, seg_b):
    """G <= signed distance (m) of two proxies (inner box c, R, h swept by a radius)."""
    return _bound_and_axis(ca, ra, ha, rad_a, seg_a, cb, rb, hb, rad_b, seg_b)[0]


# -- forward kinematics and the certified walk ---------------------------------------------------
class Tables(NamedTuple):
    """The static arrays of the kernels (see `CollisionProxies`); link slot n is the base."""

    parent: np.ndarray  # (n,) parent slot of each link (the base is n)
    fixed_r: np.ndarray  # (n, 3, 3) joint frame at angle 0 in the parent's frame
    fixed_t: np.ndarray  # (n, 3)
    axis: np.ndarray  # (n, 3) unit joint axes (joint frame)
    jcol: np.ndarray  # (n,) index of each link's joint in the link-joint vector
    link_sphere: np.ndarray  # (n + 1, 4) bounding sphere per link slot: centre (link frame), r
    pair_a: np.ndarray  # (pairs,) link slots
    pair_b: np.ndarray
    pair_clusters: np.ndarray  # (pairs + 1,) ranges into cluster_pairs
    chain_start: np.ndarray  # (pairs + 1,) ranges into chain_link
    chain_link: np.ndarray  # links below the pair's common ancestor, on A's or B's side
    chain_side: np.ndarray  # 0: on A's side, 1: on B's
    cluster_pairs: np.ndarray  # (cluster pairs, 2) cluster indices (A's, B's)
    cluster_shapes: np.ndarray  # (cluster pairs + 1,) ranges into shape_pairs
    shape_pairs: np.ndarray  # (shape pairs, 2) shape indices (A's, B's)
    cluster_link: np.ndarray  # (clusters,) link slot
    cluster_r: np.ndarray  # (clusters, 3, 3) bounding box axes in the link frame
    cluster_t: np.ndarray  # (clusters, 3) bounding box centre in the link frame
    cluster_half: np.ndarray  # (clusters, 3) half extents of the inner box
    cluster_radius: np.ndarray  # (clusters,) sweeping radius (a capsule around a finger)
    cluster_segment: np.ndarray  # (clusters,) bool: a capsule (its members all are)
    cluster_reach: np.ndarray  # (clusters,) bounding sphere radius about the centre
    shape_link: np.ndarray  # (shapes,) link slot
    shape_r: np.ndarray  # (shapes, 3, 3) inner box axes in the link frame
    shape_t: np.ndarray  # (shapes, 3) inner box centre in the link frame
    shape_half: np.ndarray  # (shapes, 3) inner box half extents
    shape_radius: np.ndarray  # (shapes,) sweeping radius (padded)
    shape_segment: np.ndarray  # (shapes,) bool: a segment or a point (capsule, sphere)
    shape_reach: np.ndarray  # (shapes,) bounding sphere radius about the centre
    pair_index: np.ndarray  # (n + 1, n + 1) pair number of PyBullet links (a + 1, b + 1), or -1
    link_weights: np.ndarray  # (n + 1, joints) w_Lj (m), row n the base
    side_joints: np.ndarray  # (pairs, 2, chain) joints below the common ancestor, from it down
    side_weights: np.ndarray  # (pairs, 2, chain) their w of the pair's link on that side


class Scratch(NamedTuple):
    """Work arrays of one walk (poses are computed on demand and flagged)."""

    world_r: np.ndarray  # (n + 1, 3, 3) link rotations, base last (fixed)
    world_t: np.ndarray  # (n + 1, 3)
    link_posed: np.ndarray  # (n + 1,) bool
    chain: np.ndarray  # (n + 1,) int: links to pose, deepest first
    centres: np.ndarray  # (shapes, 3) world inner box centres
    rotations: np.ndarray  # (shapes, 3, 3) world inner box axes
    shape_posed: np.ndarray  # (shapes,) bool
    box_centres: np.ndarray  # (clusters, 3) world cluster box centres
    box_rotations: np.ndarray  # (clusters, 3, 3)
    box_posed: np.ndarray  # (clusters,) bool
    q: np.ndarray  # (joints,)


@njit(cache=True)
def _pose_link(i, q, parent, jcol, axis, fixed_r, fixed_t, world_r, world_t, link_posed, chain):
    """World pose of link slot i at link-joint angles q (rad), posing its ancestors first.

    Link i: W_i = W_parent(i) F_i R(axis_i, q_i), R by Rodrigues' formula."""
    depth = 0
    while not link_posed[i]:
        chain[depth] = i
        depth += 1
        i = parent[i]
    for d in range(depth - 1, -1, -1):
        i = chain[d]
        p = parent[i]
        theta = q[jcol[i]]
        ax, ay, az = axis[i, 0], axis[i, 1], axis[i, 2]
        c, s = math.cos(theta), math.sin(theta)
        v = 1.0 - c  # R = c I + s [a]x + (1 - c) a a^T
        r00, r01, r02 = c + ax * ax * v, ax * ay * v - az * s, ax * az * v + ay * s
        r10, r11, r12 = ay * ax * v + az * s, c + ay * ay * v, ay * az * v - ax * s
        r20, r21, r22 = az * ax * v - ay * s, az * ay * v + ax * s, c + az * az * v
        for r in range(3):
            t = world_t[p, r]
            m0 = 0.0
            m1 = 0.0
            m2 = 0.0
            for k in range(3):
                w = world_r[p, r, k]
                t += w * fixed_t[i, k]
                m0 += w * fixed_r[i, k, 0]
                m1 += w * fixed_r[i, k, 1]
                m2 += w * fixed_r[i, k, 2]
            world_t[i, r] = t
            world_r[i, r, 0] = m0 * r00 + m1 * r10 + m2 * r20
            world_r[i, r, 1] = m0 * r01 + m1 * r11 + m2 * r21
            world_r[i, r, 2] = m0 * r02 + m1 * r12 + m2 * r22
        link_posed[i] = True


@njit(cache=True)
def _frame(slot, k, local_r, local_t, out_r, out_t, world_r, world_t):
    """World axes and centre (out_r[k], out_t[k]) of frame k given in link slot's frame."""
    for r in range(3):
        t = world_t[slot, r]
        for j in range(3):
            t += world_r[slot, r, j] * local_t[k, j]
            out_r[k, r, j] = (world_r[slot, r, 0] * local_r[k, 0, j]
                              + world_r[slot, r, 1] * local_r[k, 1, j]
                              + world_r[slot, r, 2] * local_r[k, 2, j])  # fmt: skip
        out_t[k, r] = t


@njit(cache=True)
def _twists(p, tw, dj, chain_start, chain_link, chain_side, jcol, axis, world_r, world_t):
    """Motion of link pair p's two links relative to their common ancestor, per unit s, at the
    current configuration: tw[6 side : 6 side + 3] = w = sum_j dj_j a_j and the next three
    V = -sum_j dj_j a_j x o_j, so a point c of the link moves at v = w x c + V (the joints j
    between the ancestor and the link, world axis a_j through the origin o_j)."""
    tw[:] = 0.0
    for c in range(chain_start[p], chain_start[p + 1]):
        i = chain_link[c]
        base = 6 * chain_side[c]
        rate = dj[jcol[i]]
        a0 = rate * (world_r[i, 0, 0] * axis[i, 0] + world_r[i, 0, 1] * axis[i, 1]
                     + world_r[i, 0, 2] * axis[i, 2])  # fmt: skip
        a1 = rate * (world_r[i, 1, 0] * axis[i, 0] + world_r[i, 1, 1] * axis[i, 1]
                     + world_r[i, 1, 2] * axis[i, 2])  # fmt: skip
        a2 = rate * (world_r[i, 2, 0] * axis[i, 0] + world_r[i, 2, 1] * axis[i, 1]
                     + world_r[i, 2, 2] * axis[i, 2])  # fmt: skip
        ox, oy, oz = world_t[i, 0], world_t[i, 1], world_t[i, 2]
        tw[base] += a0
        tw[base + 1] += a1
        tw[base + 2] += a2
        tw[base + 3] -= a1 * oz - a2 * oy
        tw[base + 4] -= a2 * ox - a0 * oz
        tw[base + 5] -= a0 * oy - a1 * ox


@njit(cache=True)
def _closing(tw, nx, ny, nz, cax, cay, caz, reach_a, cbx, cby, cbz, reach_b):
    """b of eq. T: bound on how fast the gap along the axis n (fixed to the pair's common
    ancestor) between a body within reach_a of c_a on link A and one within reach_b of c_b on
    link B closes, per unit s (m): +n . v_A + R_A |n x w_A| - n . v_B + R_B |n x w_B|, with
    v_L = w_L x c_L + V_L (`_twists`)."""
    b = 0.0
    for side in range(2):
        o = 6 * side
        wx, wy, wz = tw[o], tw[o + 1], tw[o + 2]
        if side == 0:
            cx, cy, cz, reach, sign = cax, cay, caz, reach_a, 1.0
        else:
            cx, cy, cz, reach, sign = cbx, cby, cbz, reach_b, -1.0
        vx = wy * cz - wz * cy + tw[o + 3]
        vy = wz * cx - wx * cz + tw[o + 4]
        vz = wx * cy - wy * cx + tw[o + 5]
        tx = ny * wz - nz * wy
        ty = nz * wx - nx * wz
        tz = nx * wy - ny * wx
        b += sign * (nx * vx + ny * vy + nz * vz) + reach * math.sqrt(tx * tx + ty * ty + tz * tz)
    return b


@njit(cache=True)
def _certified_step(m_axis, m_best, rho, b, curvature):
    """How far in s a margin certainly lasts: the longer of the Lipschitz step m_best / rho and
    the positive root of m_axis - b d - curvature d^2 / 2 (eq. T)."""
    step = m_best / rho if m_best > 0.0 else 0.0
    if m_axis > 0.0:
        root = math.sqrt(b * b + 2.0 * curvature * m_axis)
        if b >= 0.0:
            quad = 2.0 * m_axis / (b + root)
        elif curvature > 0.0:
            quad = (root - b) / curvature
        else:
            quad = np.inf
        if quad > step:
            step = quad
    return step


@njit(cache=True)
def _sphere(cax, cay, caz, ra, cbx, cby, cbz, rb):
    """(G, nx, ny, nz) of two spheres."""
    nx, ny, nz = cbx - cax, cby - cay, cbz - caz
    d = math.sqrt(nx * nx + ny * ny + nz * nz)
    if d > 1e-9:
        return d - ra - rb, nx / d, ny / d, nz / d
    return d - ra - rb, 0.0, 0.0, 0.0


@njit(cache=True)
def _certify(j0, dj, s0, min_step, active, rho, curvature, allowance, init_sigma, tb, sc):
    """See `CollisionProxies.certify`; returns (s_probe, s_safe, evaluations).

    Conservative advancement: at each point the walk takes the least certified step over the
    active link pairs; each pair is bounded by its links' spheres, and refined (its cluster
    pairs' spheres and boxes, then its shape pairs' spheres and exact bounds) only while its
    step could be the least; pairs are visited from the shortest sphere step. Below
    `min_step` it takes min_step blind (the stepped sweep's floor); it stops where a shape
    pair's margin is used up.
    """
    # The tables as plain arrays (cheap to pass to the helpers).
    parent, jcol, axis, fixed_r, fixed_t = tb.parent, tb.jcol, tb.axis, tb.fixed_r, tb.fixed_t
    link_sphere, pair_a, pair_b = tb.link_sphere, tb.pair_a, tb.pair_b
    pair_clusters, cluster_pairs = tb.pair_clusters, tb.cluster_pairs
    cluster_shapes = tb.cluster_shapes
    chain_start, chain_link, chain_side = tb.chain_start, tb.chain_link, tb.chain_side
    cluster_link, cluster_r, cluster_t = tb.cluster_link, tb.cluster_r, tb.cluster_t
    cluster_half, cluster_reach = tb.cluster_half, tb.cluster_reach
    cluster_radius, cluster_segment = tb.cluster_radius, tb.cluster_segment
    shape_pairs, shape_link, shape_r, shape_t = (
        tb.shape_pairs,
        tb.shape_link,
        tb.shape_r,
        tb.shape_t,
    )
    shape_half, shape_radius = tb.shape_half, tb.shape_radius
    shape_segment, shape_reach = tb.shape_segment, tb.shape_reach
    world_r, world_t, link_posed, chain, q = sc.world_r, sc.world_t, sc.link_posed, sc.chain, sc.q
    centres, rotations, shape_posed = sc.centres, sc.rotations, sc.shape_posed
    box_centres, box_rotations, box_posed = sc.box_centres, sc.box_rotations, sc.box_posed
    n = len(parent)
    n_active = len(active)
    order_key = np.empty(n_active)
    most = 1
    for p in range(len(pair_a)):
        most = max(most, pair_clusters[p + 1] - pair_clusters[p])
    cluster_key = np.empty(most)
    tw = np.empty(12)
    horizon = np.full(n_active, s0)  # each active pair is certified up to there
    # Poses kept from the last walk stay valid for links whose chain has the same angles now;
    # during this walk only the links whose chain moves (dj != 0) are posed again.
    moving = np.zeros(n + 1, dtype=np.bool_)
    for i in range(n):  # parents come first (PyBullet's link order)
        j = jcol[i]
        if q[j] != j0[j] + s0 * dj[j] or not link_posed[parent[i]]:
            link_posed[i] = False
        moving[i] = dj[j] != 0.0 or moving[parent[i]]
    for k in range(len(shape_link)):
        if not link_posed[shape_link[k]]:
            shape_posed[k] = False
    for k in range(len(cluster_link)):
        if not link_posed[cluster_link[k]]:
            box_posed[k] = False
    s = s0
    safe = s0
    evaluations = 0
    first = True
    while True:
        for i in range(len(j0)):
            q[i] = j0[i] + s * dj[i]
        for i in range(n):
            if moving[i]:
                link_posed[i] = False
        for k in range(len(shape_link)):
            if moving[shape_link[k]]:
                shape_posed[k] = False
        for k in range(len(cluster_link)):
            if moving[cluster_link[k]]:
                box_posed[k] = False
        for a in range(n_active):  # sphere Lipschitz steps: the visiting order
            p = active[a]
            ia, ib = pair_a[p], pair_b[p]
            for i in (ia, ib):
                if not link_posed[i]:
                    _pose_link(i, q, parent, jcol, axis, fixed_r, fixed_t, world_r, world_t,
                               link_posed, chain)  # fmt: skip
            d2 = 0.0
            for r in range(3):
                x = world_t[ia, r] - world_t[ib, r]
                for j in range(3):
                    x += (
                        world_r[ia, r, j] * link_sphere[ia, j]
                        - world_r[ib, r, j] * link_sphere[ib, j]
                    )
                d2 += x * x
            g = math.sqrt(d2) - link_sphere[ia, 3] - link_sphere[ib, 3] + allowance[p]
            if first:
                g = max(g, init_sigma[p] + allowance[p])
            # A pair stays certified up to the horizon of its last refinement.
            order_key[a] = max(g / rho[p], horizon[a] - s)
        order = np.argsort(order_key)
        best = 1.0 - s  # a step reaching the end is as good as any longer one
        least = np.inf  # least margin of the shape pairs bounded exactly
        for a in order:
            if order_key[a] >= best:
                break  # even its Lipschitz step on the spheres reaches past the least step
            p = active[a]
            evaluations += 1
            allow = allowance[p]
            start = init_sigma[p] + allow if first else -np.inf
            rho_p, curv_p = rho[p], curvature[p]
            ia, ib = pair_a[p], pair_b[p]
            # Level 0: the links' bounding spheres, Taylor step.
            _twists(p, tw, dj, chain_start, chain_link, chain_side, jcol, axis, world_r, world_t)
            cax, cay, caz = world_t[ia, 0], world_t[ia, 1], world_t[ia, 2]
            cbx, cby, cbz = world_t[ib, 0], world_t[ib, 1], world_t[ib, 2]
            for j in range(3):
                cax += world_r[ia, 0, j] * link_sphere[ia, j]
                cay += world_r[ia, 1, j] * link_sphere[ia, j]
                caz += world_r[ia, 2, j] * link_sphere[ia, j]
                cbx += world_r[ib, 0, j] * link_sphere[ib, j]
                cby += world_r[ib, 1, j] * link_sphere[ib, j]
                cbz += world_r[ib, 2, j] * link_sphere[ib, j]
            ra, rb = link_sphere[ia, 3], link_sphere[ib, 3]
            g, nx, ny, nz = _sphere(cax, cay, caz, ra, cbx, cby, cbz, rb)
            m = g + allow
            step = order_key[a]
            if m > 0.0 and (nx != 0.0 or ny != 0.0 or nz != 0.0):
                b = _closing(tw, nx, ny, nz, cax, cay, caz, ra, cbx, cby, cbz, rb)
                step = max(step, _certified_step(m, max(m, start), rho_p, b, curv_p))
            if step < best:
                # Its cluster pairs, from the shortest sphere step: one whose sphere step
                # reaches past the pair's least step so far cannot shorten it.
                lo, hi = pair_clusters[p], pair_clusters[p + 1]
                for c in range(lo, hi):
                    ka, kb = cluster_pairs[c, 0], cluster_pairs[c, 1]
                    for k in (ka, kb):
                        if not box_posed[k]:
                            _frame(cluster_link[k], k, cluster_r, cluster_t, box_rotations,
                                   box_centres, world_r, world_t)  # fmt: skip
                            box_posed[k] = True
                    d2 = 0.0
                    for r in range(3):
                        d2 += (box_centres[ka, r] - box_centres[kb, r]) ** 2
                    gc = math.sqrt(d2) - cluster_reach[ka] - cluster_reach[kb] + allow
                    gc = max(gc, start)
                    cluster_key[c - lo] = gc / rho_p if gc > 0.0 else 0.0
                corder = np.argsort(cluster_key[: hi - lo])
                finer = np.inf
                for ci in corder:
                    if cluster_key[ci] >= min(best, finer):
                        finer = min(finer, cluster_key[ci])  # and so are the rest
                        break
                    c = lo + ci
                    cs = _cluster_step(c, min(best, finer), allow, start, rho_p, curv_p, tw,
                                       cluster_pairs, cluster_half, cluster_radius,
                                       cluster_segment, cluster_reach, box_centres,
                                       box_rotations)  # fmt: skip
                    if cs < best and cs < finer:
                        shapes = np.inf
                        for k in range(cluster_shapes[c], cluster_shapes[c + 1]):
                            ks, mk = _shape_step(k, min(best, shapes), allow, start, rho_p,
                                                 curv_p, tw, shape_pairs, shape_link, shape_r,
                                                 shape_t, shape_half, shape_radius,
                                                 shape_segment, shape_reach, centres, rotations,
                                                 shape_posed, world_r, world_t)  # fmt: skip
                            least = min(least, mk)
                            shapes = min(shapes, ks)
                        cs = max(cs, shapes)
                    finer = min(finer, cs)
                step = max(step, finer)
            horizon[a] = max(horizon[a], s + step)
            best = min(best, step)
        if least <= -STALL_SLACK and not first:
            return s, safe, evaluations  # a margin is used up here: PyBullet decides
        if best > 0.0:
            safe = s
        if best >= 1.0 - s:
            return 1.0, (1.0 if best > 0.0 else safe), evaluations  # the rest is certified
        first = False
        s = s + best if best >= min_step else min(1.0, s + min_step)  # else blind (the floor)


@njit(cache=True)
def _motion_bounds(dj, side_joints, side_weights, link_weights):
    """(rho, curvature, max_travel) along a segment with link-joint change dj (rad): per link
    pair the Lipschitz bound of sigma and the relative acceleration bound (eq. M, m), and the
    longest travel bound of any link (m)."""
    n_pairs, _, chain = side_joints.shape
    n_joints = len(dj)
    speed = np.empty(n_joints + 1)
    for j in range(n_joints):
        speed[j] = abs(dj[j])
    speed[n_joints] = 0.0  # the padding of side_joints
    max_travel = 0.0
    for slot in range(link_weights.shape[0]):
        travel = 0.0
        for j in range(n_joints):
            travel += link_weights[slot, j] * speed[j]
        max_travel = max(max_travel, travel)
    rho = np.zeros(n_pairs)
    curvature = np.zeros(n_pairs)
    for p in range(n_pairs):
        for side in range(2):
            total = 0.0  # sum of d_k w_k over the side
            for c in range(chain):
                total += speed[side_joints[p, side, c]] * side_weights[p, side, c]
            above = 0.0  # Omega_<j
            done = 0.0  # sum of d_k w_k above j
            for c in range(chain):
                dk = speed[side_joints[p, side, c]]
                wk = side_weights[p, side, c]
                curvature[p] += dk * (2.0 * above * wk + total - done)  # eq. M
                above += dk
                done += dk * wk
            rho[p] += total
    return rho, curvature, max_travel


@njit(cache=True)
def _walk(j0, dj, s0, tolerance, max_depth, ids0, d0, ids, d, tb, sc):
    """See `CollisionProxies.walk`: the motion bounds of the segment (eq. M), the pairs
    touching at its start (ids0, d0: PyBullet's contact ids and distances there) and
    PyBullet's distances at s0 (ids, d), then `_certify`. Returns (s_probe, s_safe,
    evaluations, link_a, link_b): link_a, link_b = -2, -2, or the PyBullet links of a reported
    contact that no proxy pair covers (the walk is then not done)."""
    n_pairs = len(tb.pair_a)
    rho, curvature, max_travel = _motion_bounds(dj, tb.side_joints, tb.side_weights,
                                                tb.link_weights)  # fmt: skip
    if max_travel <= 0.0:
        return 1.0, 1.0, 0, -2, -2
    n_active = 0
    for p in range(n_pairs):
        if rho[p] > 0.0:
            n_active += 1
    active = np.empty(n_active, dtype=np.int64)
    n_active = 0
    for p in range(n_pairs):
        if rho[p] > 0.0:
            active[n_active] = p
            n_active += 1
    allowance = np.zeros(n_pairs)
    for k in range(len(d0)):
        p = tb.pair_index[ids0[k, 2] + 1, ids0[k, 3] + 1]
        if p < 0 or ids0[k, 0] != ids0[k, 1]:
            return 1.0, 1.0, 0, ids0[k, 2], ids0[k, 3]
        if d0[k] < 0.0:
            allowance[p] = max_depth  # touching at the start: may slide, not sink deeper
    init_sigma = np.full(n_pairs, np.inf)
    for k in range(len(d)):
        p = tb.pair_index[ids[k, 2] + 1, ids[k, 3] + 1]
        if p < 0 or ids[k, 0] != ids[k, 1]:
            return 1.0, 1.0, 0, ids[k, 2], ids[k, 3]
        init_sigma[p] = min(init_sigma[p], d[k])
    for p in range(n_pairs):
        if init_sigma[p] == np.inf:
            init_sigma[p] = -np.inf  # not reported: the bounds alone
    s_probe, s_safe, evaluations = _certify(j0, dj, s0, tolerance / max_travel, active, rho,
                                            curvature, allowance, init_sigma, tb, sc)  # fmt: skip
    return s_probe, s_safe, evaluations, -2, -2


@njit(cache=True)
def _cluster_step(c, limit, allow, start, rho_p, curv_p, tw, cluster_pairs, cluster_half,
                  cluster_radius, cluster_segment, cluster_reach, box_centres,
                  box_rotations):  # fmt: skip
    """A certified step of cluster pair c (its frames posed): its spheres (Lipschitz,
    Taylor), then its capsules or boxes while still below `limit`."""
    ka, kb = cluster_pairs[c, 0], cluster_pairs[c, 1]
    cax, cay, caz = box_centres[ka, 0], box_centres[ka, 1], box_centres[ka, 2]
    cbx, cby, cbz = box_centres[kb, 0], box_centres[kb, 1], box_centres[kb, 2]
    ra, rb = cluster_reach[ka], cluster_reach[kb]
    g, nx, ny, nz = _sphere(cax, cay, caz, ra, cbx, cby, cbz, rb)
    m = g + allow
    m_best = max(m, start)
    step = m_best / rho_p if m_best > 0.0 else 0.0
    if step < limit and m > 0.0 and (nx != 0.0 or ny != 0.0 or nz != 0.0):
        b = _closing(tw, nx, ny, nz, cax, cay, caz, ra, cbx, cby, cbz, rb)
        step = _certified_step(m, m_best, rho_p, b, curv_p)
    if step < limit:
        g, nx, ny, nz = _bound_and_axis(
            box_centres[ka], box_rotations[ka], cluster_half[ka], cluster_radius[ka],
            cluster_segment[ka], box_centres[kb], box_rotations[kb], cluster_half[kb],
            cluster_radius[kb], cluster_segment[kb],
        )  # fmt: skip
        m = g + allow
        m_best = max(m, start)
        box = m_best / rho_p if m_best > 0.0 else 0.0
        if box < limit and m > 0.0 and (nx != 0.0 or ny != 0.0 or nz != 0.0):
            b = _closing(tw, nx, ny, nz, cax, cay, caz, ra, cbx, cby, cbz, rb)
            box = _certified_step(m, m_best, rho_p, b, curv_p)
        step = max(step, box)
    return step


@njit(cache=True)
def _shape_step(k, limit, allow, start, rho_p, curv_p, tw, shape_pairs, shape_link, shape_r,
                shape_t, shape_half, shape_radius, shape_segment, shape_reach, centres,
                rotations, shape_posed, world_r, world_t):  # fmt: skip
    """(step, margin) of shape pair k: its spheres, then the exact bound while still below
    `limit`; margin +inf if it was not bounded exactly."""
    sa, sb = shape_pairs[k, 0], shape_pairs[k, 1]
    for sh in (sa, sb):
        if not shape_posed[sh]:
            _frame(shape_link[sh], sh, shape_r, shape_t, rotations, centres, world_r, world_t)
            shape_posed[sh] = True
    cax, cay, caz = centres[sa, 0], centres[sa, 1], centres[sa, 2]
    cbx, cby, cbz = centres[sb, 0], centres[sb, 1], centres[sb, 2]
    ra, rb = shape_reach[sa], shape_reach[sb]
    g, nx, ny, nz = _sphere(cax, cay, caz, ra, cbx, cby, cbz, rb)
    m = g + allow
    m_best = max(m, start)
    step = m_best / rho_p if m_best > 0.0 else 0.0
    if step < limit and m > 0.0 and (nx != 0.0 or ny != 0.0 or nz != 0.0):
        b = _closing(tw, nx, ny, nz, cax, cay, caz, ra, cbx, cby, cbz, rb)
        step = _certified_step(m, m_best, rho_p, b, curv_p)
    margin = np.inf
    if step < limit:
        g, nx, ny, nz = _bound_and_axis(
            centres[sa], rotations[sa], shape_half[sa], shape_radius[sa], shape_segment[sa],
            centres[sb], rotations[sb], shape_half[sb], shape_radius[sb], shape_segment[sb],
        )  # fmt: skip
        m = g + allow
        margin = m
        m_best = max(m, start)
        exact = m_best / rho_p if m_best > 0.0 else 0.0
        if exact < limit and m > 0.0 and (nx != 0.0 or ny != 0.0 or nz != 0.0):
            b = _closing(tw, nx, ny, nz, cax, cay, caz, ra, cbx, cby, cbz, rb)
            exact = _certified_step(m, m_best, rho_p, b, curv_p)
        step = max(step, exact)
    return step, margin


@njit(cache=True)
def _all_pair_bounds(q, tb, sc, out):
    """G of every link pair (min over its shape pairs) at link-joint angles q."""
    n = len(tb.parent)
    sc.link_posed[:n] = False
    for i in range(n):
        _pose_link(i, q, tb.parent, tb.jcol, tb.axis, tb.fixed_r, tb.fixed_t, sc.world_r,
                   sc.world_t, sc.link_posed, sc.chain)  # fmt: skip
    for k in range(len(tb.shape_link)):
        _frame(tb.shape_link[k], k, tb.shape_r, tb.shape_t, sc.rotations, sc.centres, sc.world_r,
               sc.world_t)  # fmt: skip
    for p in range(len(out)):
        g = np.inf
        for k in range(tb.cluster_shapes[tb.pair_clusters[p]],
                       tb.cluster_shapes[tb.pair_clusters[p + 1]]):  # fmt: skip
            sa, sb = tb.shape_pairs[k, 0], tb.shape_pairs[k, 1]
            value = _bound_and_axis(
                sc.centres[sa], sc.rotations[sa], tb.shape_half[sa], tb.shape_radius[sa],
                tb.shape_segment[sa], sc.centres[sb], sc.rotations[sb], tb.shape_half[sb],
                tb.shape_radius[sb], tb.shape_segment[sb],
            )[0]  # fmt: skip
            g = min(g, value)
        out[p] = g


def _compiled_entry(dispatcher):
    """The compiled function of a numba dispatcher with one signature, callable without the
    dispatcher's per-call type resolution (about 10 us for the walk's two named tuples of
    arrays); the dispatcher itself where numba is absent or its internals differ."""
    try:
        (signature,) = dispatcher.signatures
        return dispatcher.overloads[signature].entry_point
    except (AttributeError, KeyError, TypeError, ValueError):
        return dispatcher


# -- the tables ----------------------------------------------------------------------------------
class CollisionProxies:
    """Proxies, forward kinematics and pair tables of one `Torso` (alone in its world).

    Link slots: 0..n-1 are PyBullet link indices, slot n the base (PyBullet's -1).
    `pairs`: the link pairs PyBullet may collide, (a, b) with PyBullet indices, a < b;
    `pair_index[a + 1, b + 1]` (either order): the pair's number, -1 for links that never collide.
    """

    def __init__(self, torso) -> None:
        c = torso.backend.client
        body = torso.body
        n = len(torso.link_names)
        self.n_links = n
        infos = [c.getJointInfo(body, i) for i in range(n)]
        col = {int(j): k for k, j in enumerate(torso.joint_ids)}
        if sorted(col) != list(range(n)):
            raise ValueError(
                "collision proxies: every simulated link must hang on a revolute joint"
            )
        joints = {j.name: j for j in torso.model.joints}
        parent = np.array([int(info[16]) for info in infos], dtype=np.int64)
        fixed_r, fixed_t, axis = np.zeros((n, 3, 3)), np.zeros((n, 3)), np.zeros((n, 3))
        for i, info in enumerate(infos):
            joint = joints[info[1].decode()]
            parent_link, mount = torso.mount(joint.parent)
            if parent_link != parent[i]:
                raise ValueError(
                    f"collision proxies: link {i} hangs on {parent[i]} in PyBullet, on "
                    f"{parent_link} in the body model"
                )
            fixed = mount @ bm.joint_transform(joint, 0.0)  # then R(axis, q) (Rodrigues)
            fixed_r[i], fixed_t[i] = fixed[:3, :3], fixed[:3, 3]
            axis[i] = np.asarray(joint.axis, dtype=float) / np.linalg.norm(joint.axis)
        pos, rot = torso.link_world_poses([-1])
        self._base = (rot[0].copy(), pos[0].copy())
        shapes = self._shapes(torso)
        clusters = self._clusters(shapes)
        link_sphere, reach = self._link_bounds(shapes)
        self.pairs = self._pairs(torso, parent, shapes["link"])
        self.pair_index = np.full((n + 1, n + 1), -1, dtype=np.int64)
        pair_clusters, cluster_pairs, cluster_shapes, shape_pairs = [0], [], [0], []
        for p, (a, b) in enumerate(self.pairs):
            self.pair_index[a + 1, b + 1] = self.pair_index[b + 1, a + 1] = p
            for ka in np.flatnonzero(clusters["link"] == self._slot(a)):
                for kb in np.flatnonzero(clusters["link"] == self._slot(b)):
                    cluster_pairs.append((ka, kb))
                    shape_pairs += [
                        (x, y)
                        for x in np.flatnonzero(shapes["cluster"] == ka)
                        for y in np.flatnonzero(shapes["cluster"] == kb)
                    ]
                    cluster_shapes.append(len(shape_pairs))
            pair_clusters.append(len(cluster_pairs))
        chains = [self._chains(parent, self._slot(a), self._slot(b)) for a, b in self.pairs]
        self.tables = Tables(
            parent=np.where(parent == -1, n, parent),
            fixed_r=fixed_r,
            fixed_t=fixed_t,
            axis=axis,
            jcol=np.array([col[i] for i in range(n)], dtype=np.int64),
            link_sphere=link_sphere,
            pair_a=np.array([self._slot(a) for a, _ in self.pairs], dtype=np.int64),
            pair_b=np.array([self._slot(b) for _, b in self.pairs], dtype=np.int64),
            pair_clusters=np.array(pair_clusters, dtype=np.int64),
            chain_start=np.cumsum([0] + [len(c) for c in chains]).astype(np.int64),
            chain_link=np.array([link for c in chains for link, _ in c], dtype=np.int64),
            chain_side=np.array([side for c in chains for _, side in c], dtype=np.int64),
            cluster_pairs=np.array(cluster_pairs, dtype=np.int64).reshape(-1, 2),
            cluster_shapes=np.array(cluster_shapes, dtype=np.int64),
            shape_pairs=np.array(shape_pairs, dtype=np.int64).reshape(-1, 2),
            cluster_link=clusters["link"],
            cluster_r=clusters["r"],
            cluster_t=clusters["t"],
            cluster_half=clusters["half"],
            cluster_radius=clusters["radius"],
            cluster_segment=clusters["segment"],
            cluster_reach=clusters["reach"],
            shape_link=shapes["link"],
            shape_r=shapes["r"],
            shape_t=shapes["t"],
            shape_half=shapes["half"],
            shape_radius=shapes["radius"],
            shape_segment=shapes["segment"],
            shape_reach=shapes["reach"],
            pair_index=self.pair_index,
            link_weights=np.zeros((n + 1, len(col))),  # set by _motion_tables
            side_joints=np.zeros((len(self.pairs), 2, 1), dtype=np.int64),
            side_weights=np.zeros((len(self.pairs), 2, 1)),
        )
        self.scratch = self._new_scratch()
        self._walk_entry = None  # the compiled entry point after the first walk
        self._motion_tables(chains, reach)
        self.tables = self.tables._replace(
            pair_index=self.pair_index,
            link_weights=self.link_weights,
            side_joints=self._side_joints,
            side_weights=self._side_weights,
        )

    @property
    def n_pairs(self) -> int:
        return len(self.pairs)

    def _slot(self, link: int) -> int:
        return self.n_links if link == -1 else link

    def _shapes(self, torso) -> dict[str, np.ndarray]:
        """Every collision shape as an inner box (pose in its simulated link's frame, half
        extents) swept by a padded radius, and its cluster key (a finger's phalanges share
        one; every other shape is its own)."""
        links, poses, halves, radii, keys = [], [], [], [], []
        for link in torso.model.links:
            sim_link, mount = torso.mount(link.name)
            phalanx = _PHALANX.match(link.name)
            for k, shape in enumerate(link.shapes):
                pose = np.eye(4)
                pose[:3, :3] = bm.rpy_to_matrix(shape.rpy)
                pose[:3, 3] = shape.xyz
                if shape.kind == "box":  # Bullet's box: rounded by its collision margin
                    half = tuple(h - BULLET_BOX_MARGIN for h in shape.size)
                    radius = BULLET_BOX_MARGIN
                elif shape.kind == "capsule":  # size: radius, cylinder length along z
                    half, radius = (0.0, 0.0, shape.size[1] / 2), shape.size[0]
                elif shape.kind == "sphere":
                    half, radius = (0.0, 0.0, 0.0), shape.size[0]
                else:  # pragma: no cover - the body model has no other kinds
                    raise ValueError(f"collision proxies: unknown shape kind {shape.kind!r}")
                links.append(self._slot(sim_link))
                poses.append(mount @ pose)
                halves.append(half)
                radii.append(radius + PAD)
                keys.append((self._slot(sim_link), phalanx.group(1) if phalanx else (link.name, k)))
        pose = np.array(poses)
        half = np.array(halves, dtype=float)
        radius = np.array(radii)
        order = {key: i for i, key in enumerate(dict.fromkeys(keys))}
        return {
            "link": np.array(links, dtype=np.int64),
            "r": np.ascontiguousarray(pose[:, :3, :3]),
            "t": np.ascontiguousarray(pose[:, :3, 3]),
            "half": half,
            "radius": radius,
            "segment": (half[:, 0] == 0.0) & (half[:, 1] == 0.0),
            "reach": np.linalg.norm(half, axis=1) + radius,
            "cluster": np.array([order[key] for key in keys], dtype=np.int64),
        }

    @staticmethod
    def _support(shapes, members: np.ndarray, u: np.ndarray) -> tuple[float, float]:
        """(min, max) of u . x over the member shapes (exact: inner box support + radius)."""
        centre = shapes["t"][members] @ u
        extent = (np.abs(np.einsum("kji,j->ki", shapes["r"][members], u))
                  * shapes["half"][members]).sum(1) + shapes["radius"][members]  # fmt: skip
        return float((centre - extent).min()), float((centre + extent).max())

    def _clusters(self, shapes) -> dict[str, np.ndarray]:
        """A bounding proxy per cluster in its link's frame, axes by principal components of
        the inner boxes' corners: for capsules only (a finger), the capsule around the main
        axis that holds them all; else the box with the exact support of the shapes."""
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        n_clusters = int(shapes["cluster"].max()) + 1
        out = {"link": np.zeros(n_clusters, dtype=np.int64), "r": np.zeros((n_clusters, 3, 3)),
               "t": np.zeros((n_clusters, 3)), "half": np.zeros((n_clusters, 3)),
               "radius": np.zeros(n_clusters), "segment": np.zeros(n_clusters, dtype=bool),
               "reach": np.zeros(n_clusters)}  # fmt: skip
        for c in range(n_clusters):
            members = np.flatnonzero(shapes["cluster"] == c)
            corners = np.concatenate([
                signs * shapes["half"][k] @ shapes["r"][k].T + shapes["t"][k] for k in members
            ])  # fmt: skip
            spread = np.cov((corners - corners.mean(0)).T) if len(corners) > 1 else np.zeros((3, 3))
            if np.allclose(spread, 0.0):
                axes = np.eye(3)
            else:
                axes = np.linalg.eigh(spread)[1]
                if np.linalg.det(axes) < 0:
                    axes[:, 0] = -axes[:, 0]
            out["link"][c] = shapes["link"][members[0]]
            out["r"][c] = axes
            if shapes["segment"][members].all() and len(members) > 1:
                # Members' segment ends: within the axis' span, at most `perp` off the axis.
                u, origin = axes[:, 2], corners.mean(0)
                along = (corners - origin) @ u
                perp = np.linalg.norm(corners - origin - np.outer(along, u), axis=1)
                radii = np.repeat(shapes["radius"][members], len(signs))
                out["t"][c] = origin + u * (along.max() + along.min()) / 2
                out["half"][c] = (0.0, 0.0, (along.max() - along.min()) / 2)
                out["radius"][c] = float((perp + radii).max())
                out["segment"][c] = True
            else:
                lo_hi = np.array([self._support(shapes, members, axes[:, i]) for i in range(3)])
                out["t"][c] = axes @ lo_hi.mean(1)
                out["half"][c] = (lo_hi[:, 1] - lo_hi[:, 0]) / 2
            out["reach"][c] = max(
                float(np.linalg.norm(signs * shapes["half"][k] @ shapes["r"][k].T
                                     + shapes["t"][k] - out["t"][c], axis=1).max())
                + shapes["radius"][k]
                for k in members
            )  # fmt: skip
        return out

    def _link_bounds(self, shapes) -> tuple[np.ndarray, np.ndarray]:
        """Per link slot (m, link frame): a bounding sphere (centre, radius) and the reach
        (largest distance of a proxy point from the link origin)."""
        n = self.n_links
        reach = np.zeros(n + 1)
        spheres = np.zeros((n + 1, 4))
        signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], float)
        for slot in range(n + 1):
            mine = np.flatnonzero(shapes["link"] == slot)
            if not len(mine):
                continue
            corners = [
                (signs * shapes["half"][k] @ shapes["r"][k].T + shapes["t"][k], shapes["radius"][k])
                for k in mine
            ]
            reach[slot] = max(float(np.linalg.norm(pts, axis=1).max()) + r for pts, r in corners)
            lo = np.min([pts.min(0) - r for pts, r in corners], axis=0)
            hi = np.max([pts.max(0) + r for pts, r in corners], axis=0)
            centre = (lo + hi) / 2
            radius = max(
                float(np.linalg.norm(pts - centre, axis=1).max()) + r for pts, r in corners
            )
            spheres[slot] = (*centre, radius)
        return spheres, reach

    def _pairs(self, torso, parent: np.ndarray, shape_link: np.ndarray) -> list[tuple[int, int]]:
        """Every pair of links with shapes that PyBullet may collide: all but parent and child
        (URDF_USE_SELF_COLLISION_EXCLUDE_PARENT) and the filtered pairs
        (`Torso.filtered_pairs`). A superset is safe: a pair PyBullet skips only costs checks."""
        n = self.n_links
        shaped = sorted({-1 if s == n else int(s) for s in shape_link})
        filtered = {tuple(p) for p in torso.filtered_pairs}
        pairs = []
        for i, a in enumerate(shaped):
            for b in shaped[i + 1 :]:
                if (a, b) not in filtered and parent[b] != a:
                    pairs.append((a, b))
        return pairs

    def _path(self, parent: np.ndarray, slot: int) -> list[int]:
        """Slots from just below the base down to `slot`."""
        n = self.n_links
        out = []
        while slot != n:
            out.append(slot)
            slot = n if parent[slot] == -1 else int(parent[slot])
        return out[::-1]

    def _chains(self, parent: np.ndarray, a: int, b: int) -> list[tuple[int, int]]:
        """(link, side) for the links below the common ancestor of slots a and b, each side
        from the ancestor down: side 0 on a's path, 1 on b's (each such link's joint moves one
        of the two alone)."""
        pa, pb = self._path(parent, a), self._path(parent, b)
        common = set(pa) & set(pb)
        return [(x, 0) for x in pa if x not in common] + [(x, 1) for x in pb if x not in common]

    def _motion_tables(self, chains, reach: np.ndarray) -> None:
        """w[L, j]: bound on the distance of link L's proxy points from joint j's axis (the
        path through the joint origins plus L's reach), and per pair and side the joints below
        the common ancestor (from it down) with their w, for `pair_rates` (eq. M)."""
        tb = self.tables
        n, n_joints = self.n_links, len(tb.jcol)
        origins = self.forward(np.zeros(n_joints))[1]
        w = np.zeros((n + 1, n_joints))
        for link in range(n):
            path = 0.0
            node = link
            while node != n:
                w[link, tb.jcol[node]] = path + reach[link]
                up = int(tb.parent[node])
                if up != n:
                    path += float(np.linalg.norm(origins[node] - origins[up]))
                node = up
        self.link_weights = w  # (n + 1, joints), row n the base (never moves)
        longest = max([sum(1 for _, side in c if side == k) for c in chains for k in (0, 1)] + [1])
        # Padding points at an extra zero speed (column n_joints).
        self._side_joints = np.full((self.n_pairs, 2, longest), n_joints, dtype=np.int64)
        self._side_weights = np.zeros((self.n_pairs, 2, longest))
        for p, chain in enumerate(chains):
            link_of_side = (tb.pair_a[p], tb.pair_b[p])
            for side in (0, 1):
                mine = [link for link, sd in chain if sd == side]
                cols = [tb.jcol[link] for link in mine]
                self._side_joints[p, side, : len(cols)] = cols
                self._side_weights[p, side, : len(cols)] = w[link_of_side[side], cols]

    def _new_scratch(self) -> Scratch:
        tb = self.tables
        n, k, c = self.n_links, len(tb.shape_link), len(tb.cluster_link)
        world_r, world_t = np.zeros((n + 1, 3, 3)), np.zeros((n + 1, 3))
        world_r[n], world_t[n] = self._base
        link_posed = np.zeros(n + 1, dtype=np.bool_)
        link_posed[n] = True
        return Scratch(
            world_r=world_r,
            world_t=world_t,
            link_posed=link_posed,
            chain=np.zeros(n + 1, dtype=np.int64),
            centres=np.zeros((k, 3)),
            rotations=np.zeros((k, 3, 3)),
            shape_posed=np.zeros(k, dtype=np.bool_),
            box_centres=np.zeros((c, 3)),
            box_rotations=np.zeros((c, 3, 3)),
            box_posed=np.zeros(c, dtype=np.bool_),
            q=np.zeros(len(tb.jcol)),
        )

    # -- queries ---------------------------------------------------------------------------------
    def pair_rates(self, dj: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bounds along j0 + s dj (dj: link-joint change, rad) per link pair, as the walk uses
        them: rho (m) on |d sigma / ds|, and M (m) on the relative acceleration (eq. M)."""
        tb = self.tables
        rho, curvature, _ = _motion_bounds(np.asarray(dj, dtype=float), tb.side_joints,
                                           tb.side_weights, tb.link_weights)  # fmt: skip
        return rho, curvature

    def forward(self, joint_rad: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (links + 1, 3, 3) and origins (links + 1, 3) of the link frames at
        link-joint angles (rad), base last."""
        sc, tb = self._new_scratch(), self.tables
        sc.q[:] = joint_rad
        for slot in range(self.n_links):
            _pose_link(slot, sc.q, tb.parent, tb.jcol, tb.axis, tb.fixed_r, tb.fixed_t,
                       sc.world_r, sc.world_t, sc.link_posed, sc.chain)  # fmt: skip
        return sc.world_r, sc.world_t

    def pair_bounds(self, joint_rad: np.ndarray) -> np.ndarray:
        """(pairs,) G <= signed distance (m) of every link pair at link-joint angles (rad)."""
        out = np.zeros(self.n_pairs)
        _all_pair_bounds(np.asarray(joint_rad, dtype=float), self.tables, self._new_scratch(), out)
        return out

    def walk(
        self,
        j0: np.ndarray,
        dj: np.ndarray,
        s0: float,
        tolerance: float,
        max_depth: float,
        start: tuple[np.ndarray, np.ndarray],
        here: tuple[np.ndarray, np.ndarray],
    ) -> tuple[float, float, int]:
        """Walk j0 + s dj (link-joint angles, rad) from s0: (s_probe, s_safe, evaluations).

        `start`, `here`: PyBullet's contact ids (n, 4: body a, body b, link a, link b) and
        signed distances (m) at s = 0 (the pairs penetrating there may stay touching within
        `max_depth`; all others must stay apart) and at s0 (trusted there only). The smallest
        step is `tolerance` (m) over the largest travel of any link. Every s in [s0, s_safe] is
        certified; s_probe >= s_safe is where PyBullet must look: 1.0 when the rest of the
        segment is certified, else the first point where a margin is used up (at most the
        smallest step past a point where it was positive). With no motion: (1.0, 1.0, 0).
        """
        args = (j0, dj, float(s0), float(tolerance), float(max_depth), start[0], start[1],
                here[0], here[1], self.tables, self.scratch)  # fmt: skip
        if self._walk_entry is None:  # the first walk: compile (or load) it
            s_probe, s_safe, evaluations, a, b = _walk(*args)
            self._walk_entry = _compiled_entry(_walk)
        else:
            try:
                s_probe, s_safe, evaluations, a, b = self._walk_entry(*args)
            except TypeError:  # argument types other than the compiled ones
                s_probe, s_safe, evaluations, a, b = _walk(*args)
        if a != -2:
            raise RuntimeError(
                f"kinematic sweep: PyBullet reports links {a} and {b} in contact, a pair the "
                "collision proxies do not check"
            )
        return s_probe, s_safe, evaluations
