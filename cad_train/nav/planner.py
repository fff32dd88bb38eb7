"""The local planner: a navigation function on the costmap window and a dynamic-window search.

As base_local_planner's DWA: the costmap is inflated (distance to the nearest lethal cell), a
wavefront (Dijkstra) from a local goal on the route gives every cell its path distance, and the
velocity pair within one control period's reach whose forward-simulated arc keeps the footprint
clear and ends lowest on that function wins. With no admissible arc the robot stops; after a
while it turns in place where that is admissible. The planner knows the route (a localised robot)
and nothing of the world but the costmap.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from pydantic import BaseModel, ConfigDict, Field
from scipy import ndimage
from scipy.sparse import csr_matrix
from scipy.sparse.csgraph import dijkstra

from cad_train.nav.costmap import OdomRaster
from cad_train.nav.robot import RobotSpec, RobotState


class PlannerParams(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)

    window: float = Field(7.0, gt=1.0, description="m, half side of the planning window")
    lookahead: float = Field(5.0, gt=0.5, description="m along the route to the local goal")
    horizon: float = Field(2.5, gt=0.2, description="s of forward simulation per arc")
    speed_samples: int = Field(7, ge=2)
    turn_samples: int = Field(15, ge=3)
    margin: float = Field(0.05, ge=0, description="m beyond the footprint an arc must keep clear (the cells' size)")
    safety: float = Field(0.3, gt=0, description="m beyond that margin over which closeness costs")
    inflation: float = Field(0.6, gt=0, description="m over which cost decays beyond the footprint")
    goal_tolerance: float = Field(0.3, gt=0, description="m; the planner stops this close")


@dataclass
class Plan:
    v: float
    w: float
    admissible: int  # arcs that kept the footprint clear
    local_goal: np.ndarray


class RouteFollower:
    def __init__(self, route: np.ndarray, spec: RobotSpec, params: PlannerParams | None = None):
        self.p = params or PlannerParams()
        self.spec = spec
        self.route = _densify(route, 0.1)
        self.progress = 0  # index of the route point reached, only grows
        self.blocked_since: float | None = None

    def _advance(self, xy: np.ndarray) -> None:
        ahead = self.route[self.progress : self.progress + 60]  # at most 6 m further
        self.progress += int(np.argmin(np.linalg.norm(ahead - xy, axis=1)))

    def plan(self, state: RobotState, odom_from_world, raster: OdomRaster, t: float, dt: float) -> Plan:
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
        lethal = raster.lethal[rows, cols] & ~_inside(raster.centres(rows, cols), spec, state)
        clearance = ndimage.distance_transform_edt(~lethal) * raster.resolution
        offsets, radius = spec.circles()
        needed = radius + p.margin
        graph, free = _graph(clearance, raster.resolution, spec.width / 2, p.inflation)
        reach = dijkstra(graph, indices=_nearest_free(free, _cell_of(here, raster, rows, cols)))
        local = self._local_goal(route, raster, rows, cols, clearance, needed, here, reach.reshape(free.shape))
        field = dijkstra(graph, indices=_nearest_free(free, _cell_of(local, raster, rows, cols))).reshape(free.shape)
        v, w, count = self._search(state, raster, rows, cols, clearance, field, offsets, needed, dt)
        if count == 0 or (v == 0.0 and w == 0.0):
            self.blocked_since = t if self.blocked_since is None else self.blocked_since
        else:
            self.blocked_since = None
        return Plan(v, w, count, local)

    def _local_goal(self, route, raster, rows, cols, clearance, needed, here, reach) -> np.ndarray:
        """The route point `lookahead` ahead, or the next one beyond it that has room for the robot
        and a way to it; with none, the reachable cell nearest the last route point in the window
        (the way round a stairwell the route runs over)."""
        p = self.p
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

    def _search(self, state, raster, rows, cols, clearance, field, offsets, needed, dt):
        p, spec = self.p, self.spec
        v_lo = max(0.0, state.v - spec.max_accel * dt)
        v_hi = min(spec.max_speed, state.v + spec.max_accel * dt)
        w_lo = max(-spec.max_turn_rate, state.w - spec.max_turn_accel * dt)
        w_hi = min(spec.max_turn_rate, state.w + spec.max_turn_accel * dt)
        vs, ws = np.meshgrid(np.linspace(v_lo, v_hi, p.speed_samples), np.linspace(w_lo, w_hi, p.turn_samples))
        vs, ws = vs.ravel(), ws.ravel()
        if self.blocked_since is not None:  # turning in place, as a recovery
            vs = np.concatenate([vs, [0.0, 0.0]])
            ws = np.concatenate([ws, [spec.max_turn_rate * 0.6, -spec.max_turn_rate * 0.6]])
        steps = int(round(p.horizon / 0.1))
        tt = 0.1 * np.arange(1, steps + 1)
        yaw = state.yaw + ws[:, None] * tt[None, :]
        # Arcs, integrated exactly for constant (v, w).
        with np.errstate(divide="ignore", invalid="ignore"):
            straight = np.abs(ws) < 1e-6
            rx = np.where(
                straight[:, None],
                vs[:, None] * tt * math.cos(state.yaw),
                vs[:, None] / ws[:, None] * (np.sin(yaw) - math.sin(state.yaw)),
            )
            ry = np.where(
                straight[:, None],
                vs[:, None] * tt * math.sin(state.yaw),
                -vs[:, None] / ws[:, None] * (np.cos(yaw) - math.cos(state.yaw)),
            )
        x, y = state.x + rx, state.y + ry
        worst = np.full(len(vs), np.inf)
        for off in offsets:  # the footprint's circles along each arc
            cx, cy = x + off * np.cos(yaw), y + off * np.sin(yaw)
            worst = np.minimum(worst, _sample(clearance, raster, rows, cols, cx, cy, np.inf).min(axis=1))
        # An arc that touches a lethal cell anywhere is out; the margin beyond the footprint is a cost.
        admissible = worst >= needed
        if not admissible.any():
            return 0.0, 0.0, 0
        end_cost = _sample(field, raster, rows, cols, x[:, -1:], y[:, -1:], np.inf)[:, 0]
        tight = np.maximum(needed + p.safety - worst, 0.0) / p.safety
        cost = end_cost + 1.0 * tight + 0.4 * (spec.max_speed - vs)
        cost[~admissible | ~np.isfinite(end_cost)] = np.inf
        if not np.isfinite(cost).any():
            return 0.0, 0.0, int(admissible.sum())
        best = int(np.argmin(cost))
        return float(vs[best]), float(ws[best]), int(admissible.sum())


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


def _graph(clearance: np.ndarray, resolution: float, half_width: float, inflation: float):
    """8-connected graph over the cells where the robot's half width fits, each step weighted by
    its length and an inflation penalty near obstacles; and that mask."""
    ny, nx = clearance.shape
    free = clearance > half_width
    penalty = 1.0 + 3.0 * np.exp(-np.maximum(clearance - half_width, 0.0) / inflation)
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
