"""The local planner: a navigation function on the costmap window, a trajectory rollout, and
the walkers' motion read off the costmap.

As base_local_planner: the costmap is inflated (distance to the nearest lethal cell), a wavefront
(Dijkstra) from a local goal on the route gives every cell its path distance, and of the velocity
targets, each driven towards at the acceleration limits for a few seconds, the one whose
trajectory keeps the footprint clear and ends lowest on that function (scored a little ahead of
the robot, as DWA's forward point) wins. As TEB with costmap_converter's dynamic obstacles, small
blobs that move are tracked (cad_train.nav.motion) and a trajectory that meets one where it is
going soon is out, one that meets it later costs. With no admissible trajectory the robot stops.
The planner knows the route (a localised robot) and nothing of the world but the costmap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import Field
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from cad_train.common.strict import Strict
from cad_train.nav.contact import MOVING
from cad_train.nav.costmap import OdomRaster
from cad_train.nav.motion import MotionTracker, Moving
from cad_train.nav.robot import RobotSpec, RobotState


class PlannerParams(Strict):
    window: float = Field(7.0, gt=1.0, description="m, half side of the planning window")
    lookahead: float = Field(5.0, gt=0.5, description="m along the route to the local goal")
    horizon: float = Field(2.5, gt=0.2, description="s of forward simulation per arc")
    speed_samples: int = Field(11, ge=2)
    turn_samples: int = Field(15, ge=3)
    margin: float = Field(0.05, ge=0, description="m beyond the footprint an arc must keep clear (the cells' size)")
    safety: float = Field(0.3, gt=0, description="m beyond that margin over which closeness costs")
    inflation: float = Field(0.6, gt=0, description="m over which cost decays beyond the footprint")
    goal_tolerance: float = Field(0.3, gt=0, description="m; the planner stops this close")
    path_weight: float = Field(0.6, ge=0, description="cost per metre (up to one) the end lies off the route")
    forward: float = Field(0.35, ge=0, description="m ahead of a trajectory's end where its heading is scored")
    align: float = Field(0.5, ge=0, description="weight of that point's field beyond the end's")
    track_motion: bool = Field(True, description="keep arcs clear of where moving blobs are going")
    personal_space: float = Field(0.3, ge=0, description="m more an arc keeps from a walker than from a wall")
    social_range: float = Field(1.0, gt=0, description="m past the personal space over which nearness costs")
    social_weight: float = Field(2.0, ge=0, description="cost of driving at the personal space's edge")
    predict_hard: float = Field(1.5, ge=0, description="s; a predicted conflict this soon rules an arc out")
    predict_weight: float = Field(2.0, ge=0, description="cost of a conflict at the arc's start, fading to its end")


@dataclass
class Plan:
    v: float
    w: float
    admissible: int  # arcs that kept the footprint clear
    local_goal: np.ndarray


@dataclass(frozen=True)
class Window:
    """One control period's view: the costmap window around the robot (`rows`, `cols` of `raster`),
    each cell's clearance from lethal cells (m), and the footprint's circles (`offsets` along the
    heading) with the clearance they need (`needed`: circle radius plus margin)."""

    raster: OdomRaster
    rows: slice
    cols: slice
    clearance: np.ndarray
    offsets: np.ndarray
    needed: float

    def cell_of(self, xy: np.ndarray) -> tuple[int, int]:
        return _cell_of(xy, self.raster, self.rows, self.cols)


class RouteFollower:
    def __init__(self, route: np.ndarray, spec: RobotSpec, params: PlannerParams | None = None):
        self.p = params or PlannerParams()
        self.spec = spec
        self.route = _densify(route, 0.1)
        self.progress = 0  # index of the route point reached, only grows
        self.motion = MotionTracker()

    def _advance(self, xy: np.ndarray) -> None:
        ahead = self.route[self.progress : self.progress + 60]  # at most 6 m further
        self.progress += int(np.argmin(np.linalg.norm(ahead - xy, axis=1)))

    def plan(self, state: RobotState, odom_from_world, raster: OdomRaster, t: float) -> Plan:
        """One control period. `odom_from_world` maps (N, 2) world points into the odom frame (the
        localisation); `state` holds the odom pose and the current velocities."""
        p, spec = self.p, self.spec
        here = np.array([state.x, state.y])
        route = odom_from_world(self.route)
        self._advance(here)
        goal = route[-1]
        if np.linalg.norm(goal - here) < p.goal_tolerance:
            return Plan(0.0, 0.0, 0, goal)
        rows, cols = raster.window(state.x, state.y, p.window)
        centres = raster.centres(rows, cols)
        lethal = raster.lethal[rows, cols] & ~_inside(centres, spec, state)
        clearance = ndimage.distance_transform_edt(~lethal) * raster.resolution
        offsets, radius = spec.circles()
        needed = radius + p.margin
        view = Window(raster, rows, cols, clearance, offsets, needed)
        graph, free = _graph(clearance, raster.resolution, needed, p.inflation)
        reach = dijkstra(graph, indices=_nearest_free(free, view.cell_of(here)))
        local = self._local_goal(route, view, here, reach.reshape(free.shape))
        field = dijkstra(graph, indices=_nearest_free(free, view.cell_of(local))).reshape(free.shape)
        moving = None
        if p.track_motion:
            self.motion.update(raster, rows, cols, centres, t)
            moving = self.motion.moving()
            moving = moving if len(moving.radii) else None
        near = route[self.progress : self.progress + int(2 * p.window / 0.1)]  # the route in the window
        v, w, count = self._search(state, view, field, moving, t, near)
        return Plan(v, w, count, local)

    def _local_goal(self, route, view: Window, here, reach) -> np.ndarray:
        """The route point `lookahead` ahead, or the next one beyond it that has room for the robot
        and a way to it; with none, the reachable cell nearest the last route point in the window
        (the way round a stairwell the route runs over)."""
        p, raster, rows, cols = self.p, view.raster, view.rows, view.cols
        clearance, needed = view.clearance, view.needed
        ahead = route[self.progress :]
        inside = np.all(np.abs(ahead - here) < p.window - 0.5, axis=1)
        ahead = ahead[: np.argmin(inside)] if not inside.all() else ahead
        if len(ahead) == 0:
            return route[min(len(route) - 1, self.progress)]
        candidates = ahead[min(len(ahead) - 1, int(p.lookahead / 0.1)) :]
        r, c = _cells_of(candidates, raster, rows, cols)
        ok = np.isfinite(reach[r, c]) & (clearance[r, c] >= needed)
        if ok.any():
            return candidates[int(np.argmax(ok))]
        reachable = np.argwhere(np.isfinite(reach) & (clearance >= needed))
        if len(reachable) == 0:
            return candidates[0]
        target = np.array(_cell_of(ahead[-1], raster, rows, cols))
        best = reachable[np.argmin(np.hypot(*(reachable - target).T))]
        return raster.centres(
            slice(rows.start + best[0], rows.start + best[0] + 1), slice(cols.start + best[1], cols.start + best[1] + 1)
        )[0, 0]

    def _search(self, state, view: Window, field, moving: Moving | None, t, near):
        p, spec = self.p, self.spec
        raster, rows, cols, clearance = view.raster, view.rows, view.cols, view.clearance
        offsets, needed = view.offsets, view.needed
        # Trajectory rollout (base_local_planner without dwa): targets over the whole range, each
        # reached at the acceleration limits. Arcs of constant velocity cannot brake: at speed they
        # all run into a walker's way, and the robot would have no choice but to run beside them.
        vs, ws = np.meshgrid(
            np.linspace(0.0, spec.max_speed, p.speed_samples),
            np.linspace(-spec.max_turn_rate, spec.max_turn_rate, p.turn_samples),
        )
        vs, ws = vs.ravel(), ws.ravel()
        steps = int(round(p.horizon / 0.1))
        tt = 0.1 * np.arange(1, steps + 1)
        x, y, yaw, speed = _rollout(state, spec, vs, ws, steps, 0.1)

        def clearance_at(px, py, pyaw):
            """The least clearance of the footprint's circles at poses (any shape)."""
            out = np.full(np.shape(px), np.inf)
            for cx, cy in _circle_centres(px, py, pyaw, offsets):
                out = np.minimum(out, _sample(clearance, raster, rows, cols, cx, cy, np.inf))
            return out

        worst = clearance_at(x, y, yaw).min(axis=1)  # along each arc
        # An arc that comes within `needed` of a lethal cell is out, unless the robot is that close
        # already and the arc never gets closer and ends farther (the way out of a tight spot, e.g. a
        # start beside a tree); beyond `needed`, closeness costs.
        here = float(clearance_at(np.array([state.x]), np.array([state.y]), np.array([state.yaw]))[0])
        admissible = worst >= needed
        if here < needed:
            admissible |= (worst >= here) & (clearance_at(x[:, -1], y[:, -1], yaw[:, -1]) > here + 0.5 * p.margin)
        if not admissible.any():
            return 0.0, 0.0, 0
        dynamic = np.zeros(len(vs))
        if moving is not None:
            # Standing still stays allowed: it is the fallback, and a robot that stands hits nobody.
            reach = needed + p.personal_space
            first, gap = _walker_gaps(moving, state, x, y, yaw, speed >= MOVING, tt, t - moving.t, offsets, reach)
            admissible &= first > p.predict_hard
            dynamic = np.where(np.isfinite(first), p.predict_weight * (1.0 - first / tt[-1]), 0.0)
            # Driving beside a walker costs, so yielding (braking and letting them by) can win.
            dynamic += p.social_weight * np.clip(1.0 - np.maximum(gap, 0.0) / p.social_range, 0.0, 1.0)
            if not admissible.any():
                return 0.0, 0.0, 0
        end_cost = _sample(field, raster, rows, cols, x[:, -1:], y[:, -1:], np.inf)[:, 0]
        # As DWA's forward point: the field a little ahead of the arc's end scores its heading, so
        # turning towards the way on is worth something even where turning moves the robot nowhere.
        fx, fy = x[:, -1] + p.forward * np.cos(yaw[:, -1]), y[:, -1] + p.forward * np.sin(yaw[:, -1])
        front = _sample(field, raster, rows, cols, fx, fy, np.inf)
        # (an end off the field stays inf; the guard only keeps inf - inf out of the arithmetic)
        end_cost = end_cost + p.align * np.where(np.isfinite(front), front - np.minimum(end_cost, 1e9), 3.0 * p.forward)
        tight = np.maximum(needed + p.safety - worst, 0.0) / p.safety
        # base_local_planner's path distance: off the route costs, up to a metre (beyond, the way
        # round a blocked route is the wavefront's business), so yielding beats swerving.
        off_route = np.min(np.hypot(x[:, -1:] - near[None, :, 0], y[:, -1:] - near[None, :, 1]), axis=1)
        cost = (
            end_cost + 1.0 * tight + 0.4 * (spec.max_speed - vs) + dynamic + p.path_weight * np.minimum(off_route, 1.0)
        )
        cost[~admissible | ~np.isfinite(end_cost)] = np.inf
        if not np.isfinite(cost).any():
            return 0.0, 0.0, int(admissible.sum())
        best = int(np.argmin(cost))
        return float(vs[best]), float(ws[best]), int(admissible.sum())


def _rollout(state: RobotState, spec: RobotSpec, vs: np.ndarray, ws: np.ndarray, steps: int, dt: float):
    """Poses and speeds (N, steps) of the robot driving towards each target (vs, ws) from its
    present velocities at the acceleration limits, as robot.step moves it."""
    v = np.full(len(vs), state.v)
    w = np.full(len(vs), state.w)
    px, py, pyaw = np.full(len(vs), state.x), np.full(len(vs), state.y), np.full(len(vs), state.yaw)
    out = np.empty((4, len(vs), steps))
    for k in range(steps):
        v = v + np.clip(vs - v, -spec.max_accel * dt, spec.max_accel * dt)
        w = w + np.clip(ws - w, -spec.max_turn_accel * dt, spec.max_turn_accel * dt)
        mid = pyaw + 0.5 * w * dt
        px, py, pyaw = px + v * dt * np.cos(mid), py + v * dt * np.sin(mid), pyaw + w * dt
        out[:, :, k] = px, py, pyaw, v
    return out[0], out[1], out[2], out[3]


def _circle_centres(x, y, yaw, offsets):
    """The centres (cx, cy) of the footprint's covering circles at poses of any shape, circle by circle."""
    for off in offsets:
        yield x + off * np.cos(yaw), y + off * np.sin(yaw)


def _walker_gaps(moving: Moving, state, x, y, yaw, driving, tt, lag: float, offsets, reach: float):
    """Per trajectory (rows of x, y, yaw: (N, T) poses at times tt (T,) from now), over the poses
    where it is `driving`: the time of the first whose footprint circles come within `reach` plus
    a track's radius of where that track is predicted then (the tracks were seen `lag` s ago) and
    nearer than the robot is to it now (the way away from a walker stays open), inf for none; and
    the least gap between circles and tracks beyond `reach`. A robot that stands hits nobody, and
    standing is the fallback."""
    now = moving.at(np.array([lag]))[:, 0]  # (K, 2)
    near = np.full(len(now), np.inf)
    for cx, cy in _circle_centres(state.x, state.y, state.yaw, offsets):
        near = np.minimum(near, np.hypot(cx - now[:, 0], cy - now[:, 1]))
    ahead = moving.at(tt + lag)  # (K, T, 2)
    hit = np.zeros(x.shape, bool)
    gap = np.full(x.shape, np.inf)
    for cx, cy in _circle_centres(x, y, yaw, offsets):
        d = np.hypot(cx[None] - ahead[:, None, :, 0], cy[None] - ahead[:, None, :, 1])  # (K, N, T)
        beyond = d - (reach + moving.radii[:, None, None])
        hit |= np.any((beyond < 0) & (d < near[:, None, None]), axis=0)
        gap = np.minimum(gap, beyond.min(axis=0))
    hit &= driving
    first = np.where(hit.any(axis=1), tt[np.argmax(hit, axis=1)], np.inf)
    return first, np.where(driving, gap, np.inf).min(axis=1)


def _inside(cells: np.ndarray, spec: RobotSpec, state: RobotState) -> np.ndarray:
    """The cells under the footprint: costmap_2d clears them (footprint_clearing_enabled), since
    nothing can stand where the robot stands."""
    c, s = math.cos(state.yaw), math.sin(state.yaw)
    dx, dy = cells[..., 0] - state.x, cells[..., 1] - state.y
    return (np.abs(c * dx + s * dy) <= spec.length / 2) & (np.abs(-s * dx + c * dy) <= spec.width / 2)


def _densify(route: np.ndarray, step: float) -> np.ndarray:
    out = [route[0]]
    for a, b in zip(route[:-1], route[1:], strict=True):
        n = max(1, int(np.ceil(np.linalg.norm(b - a) / step)))
        out.extend(a + (b - a) * (k / n) for k in range(1, n + 1))
    return np.asarray(out)


def _window_index(raster, rows, cols, x, y) -> tuple[np.ndarray, np.ndarray]:
    """Window (row, col) of points, unclipped: the raster's cells less the window's corner."""
    r, c, _ = raster.index(np.stack([x, y], axis=-1))
    return r - rows.start, c - cols.start


def _sample(grid, raster, rows, cols, x, y, outside):
    r, c = _window_index(raster, rows, cols, x, y)
    ok = (r >= 0) & (r < grid.shape[0]) & (c >= 0) & (c < grid.shape[1])
    out = np.full(x.shape, outside, np.float64)
    out[ok] = grid[r[ok], c[ok]]
    return out


def _cells_of(xy: np.ndarray, raster, rows, cols) -> tuple[np.ndarray, np.ndarray]:
    """Window (row, col) of points (N, 2), clipped into the window."""
    r, c = _window_index(raster, rows, cols, xy[:, 0], xy[:, 1])
    return np.clip(r, 0, rows.stop - rows.start - 1), np.clip(c, 0, cols.stop - cols.start - 1)


def _cell_of(xy: np.ndarray, raster, rows, cols) -> tuple[int, int]:
    r, c = _cells_of(np.asarray(xy, np.float64).reshape(1, 2), raster, rows, cols)
    return int(r[0]), int(c[0])


def _nearest_free(free: np.ndarray, cell: tuple[int, int]) -> int:
    """Flat index of the cell, or of the free cell nearest it (the robot squeezed against a wall,
    a goal inside one)."""
    if not free[cell]:
        candidates = np.argwhere(free)
        if len(candidates):
            cell = tuple(candidates[np.argmin(np.hypot(*(candidates - np.array(cell)).T))])
    return int(cell[0] * free.shape[1] + cell[1])


def _graph(clearance: np.ndarray, resolution: float, needed: float, inflation: float):
    """8-connected graph over the cells where the footprint's circles fit (the clearance the arcs
    are held to: a wavefront through gaps the arcs cannot take leaves the robot in front of them),
    each step weighted by its length and an inflation penalty near obstacles; and that mask."""
    ny, nx = clearance.shape
    free = clearance >= needed
    penalty = 1.0 + 3.0 * np.exp(-np.maximum(clearance - needed, 0.0) / inflation)
    index = np.arange(ny * nx).reshape(ny, nx)
    src, dst, weight = [], [], []
    for dr, dc in ((0, 1), (1, 0), (1, 1), (1, -1)):
        a = index[: ny - dr, max(0, -dc) : nx - max(0, dc)].ravel()
        b = index[dr:, max(0, dc) : nx - max(0, -dc)].ravel()
        ok = free.ravel()[a] & free.ravel()[b]
        w = resolution * math.hypot(dr, dc) * 0.5 * (penalty.ravel()[a] + penalty.ravel()[b])
        src.append(a[ok])
        dst.append(b[ok])
        weight.append(w[ok])
    src, dst, weight = np.concatenate(src), np.concatenate(dst), np.concatenate(weight)
    graph = csr_matrix(
        (np.concatenate([weight, weight]), (np.concatenate([src, dst]), np.concatenate([dst, src]))),
        shape=(ny * nx, ny * nx),
    )
    return graph, free
