"""Optimal Reciprocal Collision Avoidance (ORCA), compiled: one agent's new velocity.

Reference: J. van den Berg, S. J. Guy, M. Lin and D. Manocha, "Reciprocal n-body collision
avoidance", Robotics Research (ISRR 2009), Springer Tracts in Advanced Robotics 70, 2011,
pp. 3-19 (vdB11 below), and its reference implementation RVO2 (``Agent::computeNewVelocity``,
``linearProgram1/2/3``), which this module follows line by line (double precision).

An agent A at ``p_A`` with velocity ``v_A``, radius ``r_A`` and preferred velocity ``v_pref``
chooses the velocity closest to ``v_pref`` inside the speed disc ``|v| <= v_max`` and inside
one half-plane per neighbour (vdB11 Section 4, Eq. 5-6):

* another agent B: the velocity obstacle of B for horizon ``tau`` (the truncated cone
  ``VO = {v : exists t in [0, tau], |t (v - v_B) - (p_B - p_A)| < r_A + r_B}`` , vdB11 Eq. 2)
  gives ``u`` = the vector from ``v_A - v_B`` to the nearest point of the cone's boundary, and
  ORCA's half-plane is ``{v : (v - (v_A + c u)) . n >= 0}`` with ``n`` the outward normal
  (vdB11 Eq. 5). ``c = 1/2`` is the reciprocal share (both agents run ORCA); ``c = 1`` takes
  full responsibility (the other one does not react). Overlapping agents use the cut-off
  circle of one time step (RVO2).
* a static obstacle edge (polygon vertices counter-clockwise, as RVO2): the velocity obstacle
  for horizon ``tau_obst`` with ``c = 1`` and ``v_B = 0`` (vdB11 Section 5.2), built from the
  edge's cut-off line, the legs from its end vertices and the neighbouring edges' directions
  (RVO2's "foreign legs"); edges already covered by earlier half-planes are skipped.

Each half-plane is stored as a line ``(point, direction)``; the permitted side is the left
one, ``det(direction, point - v) <= 0``. The program (vdB11 Section 5.1, Eq. 6) is solved
incrementally by :func:`linear_program2` (randomised-incremental 2-D LP without the shuffle,
as RVO2; :func:`linear_program1` solves on one line). When it is infeasible,
:func:`linear_program3` finds the velocity that minimises the largest violation of the agent
half-planes while keeping the obstacle ones hard (vdB11 Section 5.3, the 3-D LP projected on
each violated line).

Neighbour data: ``nbr`` rows ``x, y, vx, vy, radius`` with ``resp`` the share ``c`` per row;
obstacles: vertex rows ``ov = x, y, ux, uy, convex`` (``u`` the unit direction to the next
vertex) with ``onext`` / ``oprev`` indices; :func:`rect_obstacles` builds them from
axis-aligned rectangles and :func:`segment_obstacles` from free-standing segments. The
half-planes go to a caller-supplied buffer ``lines`` (rows ``px, py, dx, dy``) so a test can
check them (:func:`orca_velocity` returns how many there are).
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

__all__ = [
    "RVO_EPSILON",
    "linear_program1",
    "linear_program2",
    "linear_program3",
    "orca_lines_agents",
    "orca_lines_obstacles",
    "orca_velocity",
    "rect_obstacles",
    "segment_obstacles",
    "select_neighbors",
    "select_obstacle_edges",
]

#: RVO2's tolerance for parallel lines and covered obstacles
RVO_EPSILON = 1e-5


@njit(cache=True, inline="always")
def _det(ax, ay, bx, by):
    return ax * by - ay * bx


@njit(cache=True)
def linear_program1(lines, line_no, radius, optx, opty, direction_opt):
    """The best point on line ``line_no`` within the disc ``radius`` and the lines before it.

    RVO2 ``linearProgram1``. Returns ``(ok, x, y)``; ``ok`` is False when infeasible.
    ``direction_opt``: maximise along ``(optx, opty)`` instead of the nearest point to it.
    """
    px, py, dx, dy = lines[line_no, 0], lines[line_no, 1], lines[line_no, 2], lines[line_no, 3]
    dot = px * dx + py * dy
    disc = dot * dot + radius * radius - (px * px + py * py)
    if disc < 0.0:
        return False, 0.0, 0.0  # the speed disc lies wholly outside this half-plane
    sq = math.sqrt(disc)
    t_left = -dot - sq
    t_right = -dot + sq
    for i in range(line_no):
        den = _det(dx, dy, lines[i, 2], lines[i, 3])
        num = _det(lines[i, 2], lines[i, 3], px - lines[i, 0], py - lines[i, 1])
        if abs(den) <= RVO_EPSILON:
            if num < 0.0:
                return False, 0.0, 0.0  # parallel and on the wrong side
            continue
        t = num / den
        if den >= 0.0:
            t_right = min(t_right, t)
        else:
            t_left = max(t_left, t)
        if t_left > t_right:
            return False, 0.0, 0.0
    if direction_opt:
        t = t_right if optx * dx + opty * dy > 0.0 else t_left
    else:
        t = dx * (optx - px) + dy * (opty - py)
        t = min(max(t, t_left), t_right)
    return True, px + t * dx, py + t * dy


@njit(cache=True)
def linear_program2(lines, n, radius, optx, opty, direction_opt):
    """The point of the disc ``radius`` within the first ``n`` half-planes nearest ``opt``.

    RVO2 ``linearProgram2`` (vdB11 Section 5.1). Returns ``(fail, x, y)``: ``fail == n`` when
    feasible, else the index of the line that made it infeasible (``(x, y)`` then the best
    point for the lines before it).
    """
    if direction_opt:
        rx, ry = optx * radius, opty * radius
    elif optx * optx + opty * opty > radius * radius:
        s = radius / math.sqrt(optx * optx + opty * opty)
        rx, ry = optx * s, opty * s
    else:
        rx, ry = optx, opty
    for i in range(n):
        if _det(lines[i, 2], lines[i, 3], lines[i, 0] - rx, lines[i, 1] - ry) > 0.0:
            ok, x, y = linear_program1(lines, i, radius, optx, opty, direction_opt)
            if not ok:
                return i, rx, ry
            rx, ry = x, y
    return n, rx, ry


@njit(cache=True)
def linear_program3(lines, n, n_obst, begin, radius, rx, ry, proj):
    """The velocity minimising the largest violation of lines ``n_obst:n`` (obstacle lines hard).

    RVO2 ``linearProgram3`` (vdB11 Section 5.3); ``proj`` is a scratch buffer of at least
    ``n`` rows. Starts from ``(rx, ry)`` (the result of the failed :func:`linear_program2`).
    """
    distance = 0.0
    for i in range(begin, n):
        dix, diy = lines[i, 2], lines[i, 3]
        if _det(dix, diy, lines[i, 0] - rx, lines[i, 1] - ry) <= distance:
            continue
        m = 0
        for j in range(n_obst):
            for c in range(4):
                proj[m, c] = lines[j, c]
            m += 1
        for j in range(n_obst, i):
            djx, djy = lines[j, 2], lines[j, 3]
            det = _det(dix, diy, djx, djy)
            if abs(det) <= RVO_EPSILON:
                if dix * djx + diy * djy > 0.0:
                    continue  # same direction
                qx = 0.5 * (lines[i, 0] + lines[j, 0])
                qy = 0.5 * (lines[i, 1] + lines[j, 1])
            else:
                s = _det(djx, djy, lines[i, 0] - lines[j, 0], lines[i, 1] - lines[j, 1]) / det
                qx = lines[i, 0] + s * dix
                qy = lines[i, 1] + s * diy
            ex, ey = djx - dix, djy - diy
            el = math.sqrt(ex * ex + ey * ey)
            proj[m, 0], proj[m, 1], proj[m, 2], proj[m, 3] = qx, qy, ex / el, ey / el
            m += 1
        fail, x, y = linear_program2(proj, m, radius, -diy, dix, True)
        if fail >= m:  # else floating-point trouble: keep the current result (RVO2)
            rx, ry = x, y
        distance = _det(dix, diy, lines[i, 0] - rx, lines[i, 1] - ry)
    return rx, ry


@njit(cache=True, inline="always")
def _legs(rpx, rpy, dist2, r):
    """Left and right leg directions of the cone from the origin tangent to the disc ``r`` at ``rp``."""
    leg = math.sqrt(max(dist2 - r * r, 0.0))
    lx = (rpx * leg - rpy * r) / dist2
    ly = (rpx * r + rpy * leg) / dist2
    qx = (rpx * leg + rpy * r) / dist2
    qy = (-rpx * r + rpy * leg) / dist2
    return lx, ly, qx, qy


@njit(cache=True, inline="always")
def _put(lines, n, px, py, dx, dy):
    lines[n, 0], lines[n, 1], lines[n, 2], lines[n, 3] = px, py, dx, dy
    return n + 1


@njit(cache=True)
def orca_lines_obstacles(px, py, vx, vy, r, tau_obst, ov, onext, oprev, edges, ne, lines):
    """The obstacle half-planes of one agent into ``lines`` (RVO2 ``computeNewVelocity``, first part;
    vdB11 Section 5.2). ``edges[:ne]``: the edges (start-vertex indices) to consider, nearest
    first (:func:`select_obstacle_edges`). Returns how many lines were written.

    Long on purpose (~100 lines): RVO2's case analysis of one edge (covered, collision with a
    vertex or the segment, oblique view, foreign legs, cut-off circles / line / legs) shares
    the edge's geometry throughout; it is kept in one piece so it reads against RVO2.
    """
    inv = 1.0 / tau_obst
    n = 0
    rr = r * r
    for e in range(ne):
        o1 = edges[e]
        o2 = onext[o1]
        r1x, r1y = ov[o1, 0] - px, ov[o1, 1] - py
        r2x, r2y = ov[o2, 0] - px, ov[o2, 1] - py
        covered = False
        for j in range(n):
            a = _det(inv * r1x - lines[j, 0], inv * r1y - lines[j, 1], lines[j, 2], lines[j, 3]) - inv * r
            b = _det(inv * r2x - lines[j, 0], inv * r2y - lines[j, 1], lines[j, 2], lines[j, 3]) - inv * r
            if a >= -RVO_EPSILON and b >= -RVO_EPSILON:
                covered = True
                break
        if covered:
            continue
        d1 = r1x * r1x + r1y * r1y
        d2 = r2x * r2x + r2y * r2y
        obx, oby = ov[o2, 0] - ov[o1, 0], ov[o2, 1] - ov[o1, 1]
        s = (-r1x * obx - r1y * oby) / (obx * obx + oby * oby)
        lx_, ly_ = -r1x - s * obx, -r1y - s * oby
        dline = lx_ * lx_ + ly_ * ly_
        if s < 0.0 and d1 <= rr:  # collision with the left vertex
            if ov[o1, 4] > 0.5:
                ln = math.sqrt(d1)
                n = _put(lines, n, 0.0, 0.0, -r1y / ln, r1x / ln)
            continue
        if s > 1.0 and d2 <= rr:  # collision with the right vertex
            if ov[o2, 4] > 0.5 and _det(r2x, r2y, ov[o2, 2], ov[o2, 3]) >= 0.0:
                ln = math.sqrt(d2)
                n = _put(lines, n, 0.0, 0.0, -r2y / ln, r2x / ln)
            continue
        if s >= 0.0 and s < 1.0 and dline <= rr:  # collision with the segment
            n = _put(lines, n, 0.0, 0.0, -ov[o1, 2], -ov[o1, 3])
            continue
        if s < 0.0 and dline <= rr:  # seen obliquely: the left vertex defines the VO
            if ov[o1, 4] < 0.5:
                continue
            o2 = o1
            llx, lly, rlx, rly = _legs(r1x, r1y, d1, r)
        elif s > 1.0 and dline <= rr:  # seen obliquely: the right vertex defines the VO
            if ov[o2, 4] < 0.5:
                continue
            o1 = o2
            llx, lly, rlx, rly = _legs(r2x, r2y, d2, r)
        else:
            if ov[o1, 4] > 0.5:
                llx, lly, _, _ = _legs(r1x, r1y, d1, r)
            else:
                llx, lly = -ov[o1, 2], -ov[o1, 3]
            if ov[o2, 4] > 0.5:
                _, _, rlx, rly = _legs(r2x, r2y, d2, r)
            else:
                rlx, rly = ov[o1, 2], ov[o1, 3]
        # legs never point into the neighbouring edge at a convex vertex (foreign legs)
        ln_ = oprev[o1]
        left_foreign = False
        right_foreign = False
        if ov[o1, 4] > 0.5 and _det(llx, lly, -ov[ln_, 2], -ov[ln_, 3]) >= 0.0:
            llx, lly = -ov[ln_, 2], -ov[ln_, 3]
            left_foreign = True
        if ov[o2, 4] > 0.5 and _det(rlx, rly, ov[o2, 2], ov[o2, 3]) <= 0.0:
            rlx, rly = ov[o2, 2], ov[o2, 3]
            right_foreign = True
        lcx, lcy = inv * (ov[o1, 0] - px), inv * (ov[o1, 1] - py)
        rcx, rcy = inv * (ov[o2, 0] - px), inv * (ov[o2, 1] - py)
        cvx, cvy = rcx - lcx, rcy - lcy
        same = o1 == o2
        t = 0.5 if same else ((vx - lcx) * cvx + (vy - lcy) * cvy) / (cvx * cvx + cvy * cvy)
        t_left = (vx - lcx) * llx + (vy - lcy) * lly
        t_right = (vx - rcx) * rlx + (vy - rcy) * rly
        if (t < 0.0 and t_left < 0.0) or (same and t_left < 0.0 and t_right < 0.0):
            wx, wy = vx - lcx, vy - lcy  # project on the left cut-off circle
            wl = math.sqrt(wx * wx + wy * wy)
            wx, wy = wx / wl, wy / wl
            n = _put(lines, n, lcx + r * inv * wx, lcy + r * inv * wy, wy, -wx)
            continue
        if t > 1.0 and t_right < 0.0:
            wx, wy = vx - rcx, vy - rcy  # project on the right cut-off circle
            wl = math.sqrt(wx * wx + wy * wy)
            wx, wy = wx / wl, wy / wl
            n = _put(lines, n, rcx + r * inv * wx, rcy + r * inv * wy, wy, -wx)
            continue
        big = np.inf
        if t < 0.0 or t > 1.0 or same:
            dcut = big
        else:
            dcut = (vx - lcx - t * cvx) ** 2 + (vy - lcy - t * cvy) ** 2
        dleft = big if t_left < 0.0 else (vx - lcx - t_left * llx) ** 2 + (vy - lcy - t_left * lly) ** 2
        dright = big if t_right < 0.0 else (vx - rcx - t_right * rlx) ** 2 + (vy - rcy - t_right * rly) ** 2
        if dcut <= dleft and dcut <= dright:  # the cut-off line
            dx, dy = -ov[o1, 2], -ov[o1, 3]
            n = _put(lines, n, lcx + r * inv * (-dy), lcy + r * inv * dx, dx, dy)
        elif dleft <= dright:  # the left leg
            if not left_foreign:
                n = _put(lines, n, lcx + r * inv * (-lly), lcy + r * inv * llx, llx, lly)
        elif not right_foreign:  # the right leg
            dx, dy = -rlx, -rly
            n = _put(lines, n, rcx + r * inv * (-dy), rcy + r * inv * dx, dx, dy)
    return n


@njit(cache=True)
def orca_lines_agents(px, py, vx, vy, r, tau, dt, nbr, resp, nn, lines, n):
    """Append one half-plane per neighbour ``nbr[:nn]`` (rows ``x, y, vx, vy, radius``, share
    ``resp``) to ``lines`` after row ``n`` (RVO2 ``computeNewVelocity``, second part; vdB11
    Section 4, Eq. 5); returns the new count."""
    inv = 1.0 / tau
    for k in range(nn):
        rpx, rpy = nbr[k, 0] - px, nbr[k, 1] - py
        rvx, rvy = vx - nbr[k, 2], vy - nbr[k, 3]
        d2 = rpx * rpx + rpy * rpy
        cr = r + nbr[k, 4]
        if d2 > cr * cr:
            wx, wy = rvx - inv * rpx, rvy - inv * rpy  # from the cut-off centre to v_A - v_B
            wl2 = wx * wx + wy * wy
            dot1 = wx * rpx + wy * rpy
            if dot1 < 0.0 and dot1 * dot1 > cr * cr * wl2:  # project on the cut-off circle
                wl = math.sqrt(wl2)
                ux, uy = wx / wl, wy / wl
                dx, dy = uy, -ux
                ux, uy = (cr * inv - wl) * ux, (cr * inv - wl) * uy
            else:  # project on a leg
                llx, lly, rlx, rly = _legs(rpx, rpy, d2, cr)
                if _det(rpx, rpy, wx, wy) > 0.0:
                    dx, dy = llx, lly
                else:
                    dx, dy = -rlx, -rly
                dot2 = rvx * dx + rvy * dy
                ux, uy = dot2 * dx - rvx, dot2 * dy - rvy
        else:  # overlapping: the cut-off circle of one time step
            invs = 1.0 / dt
            wx, wy = rvx - invs * rpx, rvy - invs * rpy
            wl = math.sqrt(wx * wx + wy * wy)
            if wl < 1e-12:
                wx, wy, wl = 1.0, 0.0, 1.0
            ux, uy = wx / wl, wy / wl
            dx, dy = uy, -ux
            ux, uy = (cr * invs - wl) * ux, (cr * invs - wl) * uy
        c = resp[k]
        n = _put(lines, n, vx + c * ux, vy + c * uy, dx, dy)
    return n


@njit(cache=True)
def orca_velocity(px, py, vx, vy, r, vmax, prefx, prefy, nbr, resp, nn, ov, onext, oprev, edges, ne,
                  tau, tau_obst, dt, lines, proj, turn=0.0, slow=0.5):
    """One agent's ORCA velocity (RVO2 ``computeNewVelocity``; vdB11 Sections 4-5).

    Args:
        px, py, vx, vy, r, vmax: the agent's position, current velocity, radius and top speed.
        prefx, prefy: its preferred velocity.
        nbr, resp, nn: neighbours (rows ``x, y, vx, vy, radius``), their shares ``c`` (1/2
            reciprocal, 1 full responsibility) and how many rows to use (nearest first).
        ov, onext, oprev, edges, ne: obstacle vertices and the edges to consider (nearest first).
        tau, tau_obst: time horizons (s) for agents and obstacles; dt: the time step (s), used
            when already overlapping a neighbour.
        lines, proj: scratch buffers, at least ``ne + nn`` rows of 4 (``lines`` keeps the
            half-planes: obstacle lines first, then one per neighbour).
        turn, slow: the keep-right deadlock rule (not RVO2; ``turn = 0``, the default, is RVO2):
            when the ORCA velocity is slower than ``slow`` times ``|v_pref|`` because of the
            reciprocating neighbours (share < 1: the obstacle half-planes and those of
            neighbours that do not reciprocate alone would allow that speed), the program is
            solved again for ``v_pref`` turned clockwise by ``turn`` (rad).

    Why the rule: in an exactly symmetric scene (a head-on pair, a 4-way cross, agents on a
    circle) the agents start in the cut-off regime of each other's velocity obstacles and, with
    no inertia, settle at a vertex of the permitted region; there the optimum does not depend on
    small changes of ``v_pref``, so RVO2's random perturbation of it does not break the symmetry
    and the agents approach each other ever slower (a test shows the deadlock). Turning the
    preference by more than the vertex's normal cone (1.2 rad, about 69 deg, in the people's
    defaults) moves the optimum along the right-hand constraint: everyone steps to their right,
    a roundabout, like pedestrians keeping right. The half-planes are the same, so the result is
    still an ORCA velocity.

    Returns:
        ``(vx_new, vy_new, n_lines, n_obstacle_lines, feasible)``; ``feasible`` is False when
        :func:`linear_program3` had to relax the agent half-planes.
    """
    n_obst = orca_lines_obstacles(px, py, vx, vy, r, tau_obst, ov, onext, oprev, edges, ne, lines)
    n = orca_lines_agents(px, py, vx, vy, r, tau, dt, nbr, resp, nn, lines, n_obst)
    x, y, feasible = _solve(lines, n, n_obst, vmax, prefx, prefy, proj)
    p2 = prefx * prefx + prefy * prefy
    if turn != 0.0 and nn > 0 and x * x + y * y < slow * slow * p2:
        m = n_obst  # the walls and the neighbours that do not reciprocate, in proj
        for k in range(n):
            if k < n_obst or resp[k - n_obst] >= 1.0:
                for c in range(4):
                    proj[m if k >= n_obst else k, c] = lines[k, c]
                if k >= n_obst:
                    m += 1
        _, ox, oy = linear_program2(proj, m, vmax, prefx, prefy, False)
        if ox * ox + oy * oy >= slow * slow * p2:  # held up by reciprocating neighbours
            c, s = math.cos(-turn), math.sin(-turn)
            qx, qy = c * prefx - s * prefy, s * prefx + c * prefy
            x, y, feasible = _solve(lines, n, n_obst, vmax, qx, qy, proj)
    return x, y, n, n_obst, feasible


@njit(cache=True)
def _solve(lines, n, n_obst, vmax, prefx, prefy, proj):
    """:func:`linear_program2`, then :func:`linear_program3` when infeasible: ``(x, y, feasible)``."""
    fail, x, y = linear_program2(lines, n, vmax, prefx, prefy, False)
    feasible = fail >= n
    if not feasible:
        x, y = linear_program3(lines, n, n_obst, fail, vmax, x, y, proj)
    return x, y, feasible


@njit(cache=True, inline="always")
def _insert_sorted(dist, out, k, d2, item):
    """Insert ``item`` with key ``d2`` into the ascending ``dist[:k]`` / ``out[:k]``, shifting larger keys
    one place on (the entry at ``k`` is overwritten): RVO2's insertion of a neighbour."""
    while k > 0 and dist[k - 1] > d2:
        dist[k] = dist[k - 1]
        out[k] = out[k - 1]
        k -= 1
    dist[k] = d2
    out[k] = item


@njit(cache=True)
def select_neighbors(px, py, pos, self_index, neighbor_dist, max_neighbors, out):
    """Indices of the ``max_neighbors`` rows of ``pos`` nearest ``(px, py)`` strictly within
    ``neighbor_dist`` (row ``self_index`` excluded; -1 excludes none), nearest first, into
    ``out``; returns how many (RVO2 ``insertAgentNeighbor``)."""
    m = 0
    lim = neighbor_dist * neighbor_dist
    dist = np.empty(max(max_neighbors, 1))
    for j in range(pos.shape[0]):
        if j == self_index:
            continue
        d2 = (pos[j, 0] - px) ** 2 + (pos[j, 1] - py) ** 2
        if d2 >= lim or max_neighbors == 0:
            continue
        if m == max_neighbors and d2 >= dist[m - 1]:
            continue
        _insert_sorted(dist, out, m if m < max_neighbors else m - 1, d2, j)
        if m < max_neighbors:
            m += 1
    return m


@njit(cache=True, inline="always")
def _seg_dist2(ax, ay, bx, by, px, py):
    ex, ey = bx - ax, by - ay
    l2 = ex * ex + ey * ey
    t = 0.0 if l2 <= 0.0 else min(max(((px - ax) * ex + (py - ay) * ey) / l2, 0.0), 1.0)
    return (ax + t * ex - px) ** 2 + (ay + t * ey - py) ** 2


@njit(cache=True)
def select_obstacle_edges(px, py, range_sq, ov, onext, cand, nc, out, dist):
    """The edges among ``cand[:nc]`` (start-vertex indices) that face ``(px, py)`` (the point lies on
    their right, i.e. outside a counter-clockwise polygon) within ``sqrt(range_sq)``, nearest first,
    into ``out`` (``dist``: scratch of the same size); returns how many (RVO2's obstacle query and
    ``insertObstacleNeighbor``; RVO2 uses ``range_sq = (tau_obst v_max + r)^2``)."""
    m = 0
    for q in range(nc):
        a = cand[q]
        b = onext[a]
        ax, ay, bx, by = ov[a, 0], ov[a, 1], ov[b, 0], ov[b, 1]
        if _det(bx - ax, by - ay, px - ax, py - ay) >= 0.0:  # on the left (inside) or on the line
            continue
        d2 = _seg_dist2(ax, ay, bx, by, px, py)
        if d2 >= range_sq:
            continue
        _insert_sorted(dist, out, m, d2, a)
        m += 1
    return m


def _finish(pts: np.ndarray, nxt: np.ndarray, prv: np.ndarray, convex: np.ndarray):
    ov = np.zeros((pts.shape[0], 5))
    ov[:, 0:2] = pts
    d = pts[nxt] - pts
    ln = np.hypot(d[:, 0], d[:, 1])
    if np.any(ln <= 0.0):
        raise ValueError("obstacle edges must have positive length (repeated vertex)")
    ov[:, 2:4] = d / ln[:, None]
    ov[:, 4] = convex
    return ov, nxt.astype(np.int64), prv.astype(np.int64)


def rect_obstacles(rects) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ORCA obstacles of axis-aligned rectangles ``(N, 4)`` rows ``x0, y0, x1, y1``: four convex
    vertices each, counter-clockwise; rectangle ``i``'s edges start at vertices ``4i .. 4i+3``.
    Returns ``(ov, onext, oprev)``."""
    r = np.asarray(rects, dtype=np.float64).reshape(-1, 4)
    if not np.isfinite(r).all() or np.any(r[:, 2] <= r[:, 0]) or np.any(r[:, 3] <= r[:, 1]):
        raise ValueError("rects must be finite rows x0, y0, x1, y1 with x1 > x0 and y1 > y0")
    pts = np.stack([r[:, [0, 1]], r[:, [2, 1]], r[:, [2, 3]], r[:, [0, 3]]], axis=1).reshape(-1, 2)
    base = np.repeat(np.arange(r.shape[0]) * 4, 4)
    k = np.tile(np.arange(4), r.shape[0])
    return _finish(pts, base + (k + 1) % 4, base + (k + 3) % 4, np.ones(pts.shape[0]))


def segment_obstacles(segments) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """ORCA obstacles of free-standing segments ``(N, 4)`` rows ``ax, ay, bx, by`` (RVO2's
    two-vertex obstacles: both directions are edges, both vertices convex); segment ``i``'s
    edges start at vertices ``2i`` (a to b) and ``2i + 1`` (b to a). Returns ``(ov, onext, oprev)``."""
    s = np.asarray(segments, dtype=np.float64).reshape(-1, 4)
    if not np.isfinite(s).all():
        raise ValueError("segments must be finite rows ax, ay, bx, by")
    pts = s.reshape(-1, 2)
    idx = np.arange(pts.shape[0])
    other = idx ^ 1
    return _finish(pts, other, other, np.ones(pts.shape[0]))
