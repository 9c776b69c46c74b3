"""The ground ahead of the robot: flat, a slope, a step, or rough ground (the thesis's future work, §4.8, ch. 6).

A terrain is given as text (``ground.terrain``; ``--terrain`` on the commands), SI inside, centimetres
and degrees at this edge:

* ``flat``: the floor plane of every thesis reproduction;
* ``slope:DEG``: from ``x = SLOPE_START`` on, the ground rises (DEG > 0) or falls (DEG < 0) at DEG;
* ``step:HEIGHT_CM@X_M``: from ``x = X_M`` on, the ground is HEIGHT_CM higher (up) or lower (down);
* ``rough:RMS_CM[:SEED]``: a height field of ``CELL`` square cells whose heights are seeded Gaussian noise,
  smoothed over ``CORRELATION`` and scaled to RMS_CM, faded in over ``FADE`` from ``x = ROUGH_START``.

The robot starts standing at ``x = 0`` on level ground, which every terrain keeps around the start. The
surface preset (friction and softness, :mod:`rhex.model.surfaces`) applies to every terrain geom.
:meth:`Terrain.height` is the ground's height at a point, for stop conditions; the analyses measure
clearances against the terrain's geoms themselves (:mod:`rhex.simulation.log`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from rhex.errors import InputError

SLOPE_START = 1.0           # m: a slope begins this far ahead of the start (chosen: clear of the standing robot)
MIN_FEATURE_X = 0.5         # m: nearest a step may be (the body is 0.4 m long, Table 9)
LENGTH = 60.0               # m: the course ahead of the start (a 30 s run at 1.3 m/s is 39 m)
BEHIND = 2.0                # m: ground behind the start
HALF_WIDTH = 3.0            # m: the course's half width (the 3D model's toes are 0.26 m apart; it drifts sideways)
DEPTH = 1.0                 # m: thickness of the terrain's boxes
CELL = 0.02                 # m: rough ground's cell (the "no smaller than 2 cm")
CORRELATION = 0.04          # m: rough ground's smoothing length, two cells (chosen: a toe is 2 cm across)
ROUGH_START, FADE = 0.5, 0.5    # m: rough ground fades in from 0.5 m to 1 m ahead of the start
KINDS = ("flat", "slope", "step", "rough")
FORMS = "flat, slope:DEG, step:HEIGHT_CM@X_M or rough:RMS_CM[:SEED]"


@dataclass(frozen=True)
class Terrain:
    """A parsed terrain (SI): ``kind`` in ``KINDS``; slope ``angle`` (rad); step ``height`` (m) at ``x`` (m);
    rough ``rms`` (m) and ``seed``."""

    kind: str = "flat"
    angle: float = 0.0
    rise: float = 0.0
    x: float = 0.0
    rms: float = 0.0
    seed: int = 0

    @property
    def flat(self) -> bool:
        return self.kind == "flat"

    def height(self, x: np.ndarray | float, y: np.ndarray | float = 0.0) -> np.ndarray:
        """The ground's height (m) at ``(x, y)`` (m)."""
        x = np.asarray(x, dtype=float)
        if self.kind == "slope":
            return np.where(x > SLOPE_START, (x - SLOPE_START) * math.tan(self.angle), 0.0)
        if self.kind == "step":
            return np.where(x >= self.x, self.rise, 0.0)
        if self.kind == "rough":
            return self._surface(x, y)
        return np.zeros_like(x)

    @property
    def lowest(self) -> float:
        """The ground's lowest height on the course, m (a body centre below it has gone through the ground)."""
        if self.kind == "slope":
            return min(0.0, (LENGTH - SLOPE_START) * math.tan(self.angle))
        if self.kind == "step":
            return min(0.0, self.rise)
        if self.kind == "rough":
            return float(self._grid().min())
        return 0.0

    def sphere_clearance(self, centre: np.ndarray, radius: float) -> np.ndarray:
        """Rough ground: the gap (m, <= 0 in contact) between spheres of ``radius`` (less than a cell) at
        ``centre`` (..., 3) and the height field: the distance to the nearest of the triangles of the cells
        the sphere overhangs, less the radius."""
        grid, (x0, y0) = self._grid(), self.origin()
        c = np.asarray(centre, dtype=float).reshape(-1, 3)
        j0 = np.clip(np.floor((c[:, 0] - radius - x0) / CELL).astype(int), 0, grid.shape[1] - 2)
        i0 = np.clip(np.floor((c[:, 1] - radius - y0) / CELL).astype(int), 0, grid.shape[0] - 2)
        best = np.full(len(c), np.inf)
        for di in (0, 1):
            for dj in (0, 1):
                i, j = np.minimum(i0 + di, grid.shape[0] - 2), np.minimum(j0 + dj, grid.shape[1] - 2)
                corner = [np.stack([x0 + (j + a) * CELL, y0 + (i + b) * CELL, grid[i + b, j + a]], axis=-1)
                          for a, b in ((0, 0), (1, 0), (1, 1), (0, 1))]
                for tri in ((0, 1, 2), (0, 2, 3)):            # across the (i, j)-(i+1, j+1) diagonal, as MuJoCo
                    best = np.minimum(best, _point_triangle(c, *(corner[t] for t in tri)))
        below = c[:, 2] < self._surface(c[:, 0], c[:, 1])             # a centre under the surface: negative
        return (np.where(below, -best, best) - radius).reshape(np.shape(centre)[:-1])

    def _surface(self, x: np.ndarray, y: np.ndarray | float) -> np.ndarray:
        """Rough ground's height at (x, y): MuJoCo's height field splits each cell into two triangles across its
        (i, j)-(i+1, j+1) diagonal (here as there)."""
        grid, (x0, y0) = self._grid(), self.origin()
        gx = np.clip((np.asarray(x, dtype=float) - x0) / CELL, 0, grid.shape[1] - 1.000001)
        gy = np.clip((np.asarray(y, dtype=float) - y0) / CELL, 0, grid.shape[0] - 1.000001)
        i, j = np.floor(gy).astype(int), np.floor(gx).astype(int)
        u, v = gx - j, gy - i
        h00, h10, h01, h11 = grid[i, j], grid[i, j + 1], grid[i + 1, j], grid[i + 1, j + 1]
        lower = u >= v                                   # the triangle (0, 0), (1, 0), (1, 1)
        return h00 + np.where(lower, u * (h10 - h00) + v * (h11 - h10), v * (h01 - h00) + u * (h11 - h01))

    def origin(self) -> tuple[float, float]:
        """(x, y) of the rough ground's first grid point, m."""
        return -BEHIND, -HALF_WIDTH

    def _grid(self) -> np.ndarray:
        """:meth:`grid` as MuJoCo holds it (its height field stores float32), computed once."""
        cached = self.__dict__.get("_heights")
        if cached is None:
            grid = self.grid()
            low, high = grid.min(), grid.max()
            cached = low + (high - low) * ((grid - low) / (high - low)).astype(np.float32).astype(float)
            object.__setattr__(self, "_heights", cached)
        return cached

    def grid(self) -> np.ndarray:
        """Rough ground's heights (m) on its grid points, rows along y: seeded, smoothed, scaled, faded in."""
        from scipy.ndimage import gaussian_filter

        nx, ny = round((LENGTH + BEHIND) / CELL) + 1, round(2 * HALF_WIDTH / CELL) + 1
        noise = np.random.default_rng(self.seed).standard_normal((ny, nx))
        smooth = gaussian_filter(noise, CORRELATION / CELL, mode="wrap")
        x = self.origin()[0] + CELL * np.arange(nx)
        fade = np.clip((x - ROUGH_START) / FADE, 0.0, 1.0)
        full = fade >= 1.0
        smooth *= self.rms / smooth[:, full].std()
        return smooth * fade


def parse_terrain(text: str, name: str = "ground.terrain") -> Terrain:
    """The terrain ``text`` names (module docstring); InputError naming ``name`` and the forms allowed."""
    def bad(why: str) -> InputError:
        return InputError(f"{name} = {text!r} {why}; allowed: {FORMS}")

    kind, _, rest = str(text).strip().partition(":")
    if kind not in KINDS:
        raise bad(f"is not a terrain ({kind!r})")
    if kind == "flat":
        if rest:
            raise bad("takes no value")
        return Terrain()
    try:
        if kind == "slope":
            degrees = float(rest)
            if not (math.isfinite(degrees) and abs(degrees) <= 30.0):
                raise bad("is out of range (slope: -30 to 30 deg)")
            return Terrain("slope", angle=math.radians(degrees))
        if kind == "step":
            height, at, x = rest.partition("@")
            height_m, x_m = float(height) / 100, float(x)
            if not (at and math.isfinite(height_m) and 0 < abs(height_m) <= 0.1):
                raise bad("is out of range (step: a height of -10 to 10 cm, not 0, @ a distance in m)")
            if not (math.isfinite(x_m) and MIN_FEATURE_X <= x_m <= LENGTH):
                raise bad(f"is out of range (step: at {MIN_FEATURE_X:g} to {LENGTH:g} m ahead)")
            return Terrain("step", rise=height_m, x=x_m)
        rms, _, seed = rest.partition(":")
        rms_m = float(rms) / 100
        if not (math.isfinite(rms_m) and 0 < rms_m <= 0.05):
            raise bad("is out of range (rough: an RMS of more than 0 and at most 5 cm)")
        if seed.count(":"):
            raise bad("has more parts than rough:RMS_CM:SEED")
        if seed and not (seed.isdigit()):
            raise bad("has a seed that is not a whole number, 0 or more")
        return Terrain("rough", rms=rms_m, seed=int(seed) if seed else 0)
    except InputError:
        raise
    except ValueError:
        raise bad("is not of the form") from None


def _point_triangle(p: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(N,) distance from points ``p`` to triangles ``abc`` (each (N, 3)): to the face where the point projects
    inside it, else to the nearest edge."""
    normal = np.cross(b - a, c - a)
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    height = np.einsum("ij,ij->i", p - a, normal)
    foot = p - height[:, None] * normal
    inside = np.ones(len(p), dtype=bool)
    for u, v in ((a, b), (b, c), (c, a)):
        inside &= np.einsum("ij,ij->i", np.cross(v - u, foot - u), normal) >= 0.0
    edges = [_point_segment(p, u, v) for u, v in ((a, b), (b, c), (c, a))]
    return np.where(inside, np.abs(height), np.minimum.reduce(edges))


def _point_segment(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """(N,) distance from points ``p`` to segments ``ab``."""
    ab = b - a
    t = np.clip(np.einsum("ij,ij->i", p - a, ab) / np.einsum("ij,ij->i", ab, ab), 0.0, 1.0)
    return np.linalg.norm(p - (a + t[:, None] * ab), axis=1)
