"""Test stances and independent reference computations.

Nothing here uses the package's cones, wrench matrices, solvers or polygons: the friction
generators, the equilibrium LP (paper eq. 5, robust per Section V) and the polygon
distances below are written from the paper and the documented API (README, "Use: the
library") so that tests compare the package against a second, independent computation.
The rotations come from robust_equilibrium_ros.examples (geometry of the inputs only).

Random stances follow the protocol of the paper's Section VI: rectangular contacts (4
corner points each, half sizes 0.1 x 0.05 m) placed in a 1 x 1 x 0.5 m box with random
orientations tilted up to ``max_tilt`` from the vertical, mu = 0.3 unless told otherwise,
mass 54 kg; CoMs are drawn in a box slightly bigger than the contacts' xy hull. This is the
tests' own draw (all centres first, explicit tangents, corners computed here, friction that
may vary per rectangle); the benchmarks' draw is examples.random_stance. Both keep their
seeds' numbers, which the tests' and the benchmarks' recorded figures depend on.
"""
from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

from robust_equilibrium_ros import ContactSet
from robust_equilibrium_ros.examples import random_tilted_rotation, rotation_about

GRAVITY = 9.81
MASS = 54.0
HALF_SIZES = (0.1, 0.05)
FEET_BOX = (1.0, 1.0, 0.5)


# --------------------------------------------------------------------------- geometry

def rectangle_corners(position, rotation, half_sizes=HALF_SIZES) -> np.ndarray:
    """(4, 3) corners of a rectangle in its frame's xy plane (independent of the package)."""
    hx, hy = half_sizes
    local = np.array([[hx, hy, 0], [-hx, hy, 0], [-hx, -hy, 0], [hx, -hy, 0]], dtype=float)
    return np.asarray(position, float) + local @ np.asarray(rotation, float).T


@dataclass
class Stance:
    """Raw arrays of a stance, plus the ContactSet built from them."""

    points: np.ndarray
    normals: np.ndarray
    tangents: np.ndarray
    friction: np.ndarray
    mass: float = MASS

    def contact_set(self, friction=None, mass=None) -> ContactSet:
        return ContactSet(self.points, self.normals,
                          friction=self.friction if friction is None else friction,
                          mass=self.mass if mass is None else mass, tangents=self.tangents)


def rectangles_stance(positions, rotations, friction=0.3, half_sizes=HALF_SIZES,
                      mass=MASS) -> Stance:
    points, normals, tangents = [], [], []
    for position, rotation in zip(positions, rotations):
        points.append(rectangle_corners(position, rotation, half_sizes))
        normals.append(np.tile(rotation[:, 2], (4, 1)))
        tangents.append(np.tile(rotation[:, 0], (4, 1)))
    points = np.vstack(points)
    friction = np.broadcast_to(np.asarray(friction, float), (points.shape[0],)).copy()
    return Stance(points, np.vstack(normals), np.vstack(tangents), friction, mass)


def random_rectangles_stance(rng: np.random.Generator, contacts: int = 2,
                             max_tilt: float = np.radians(30), friction=0.3,
                             box=FEET_BOX, half_sizes=HALF_SIZES, mass=MASS) -> Stance:
    """``contacts`` rectangles, centres uniform in ``box`` (centred on the origin in x, y;
    z in [0, box_z]), each tilted up to ``max_tilt``; ``friction`` is one value for all
    points, or a callable rng -> value drawn once per rectangle."""
    box = np.asarray(box, float)
    positions = rng.uniform([-box[0] / 2, -box[1] / 2, 0.0], [box[0] / 2, box[1] / 2, box[2]],
                            size=(contacts, 3))
    rotations = [random_tilted_rotation(rng, max_tilt) for _ in range(contacts)]
    if callable(friction):
        mu = np.repeat([friction(rng) for _ in range(contacts)], 4)
    else:
        mu = friction
    return rectangles_stance(positions, rotations, mu, half_sizes, mass)


def com_box(points: np.ndarray, n: int, rng: np.random.Generator, grow: float = 0.1,
            z: float = 0.8) -> np.ndarray:
    """(n, 3) CoMs uniform in the contacts' xy bounding box grown by ``grow`` [m] per side."""
    low = points[:, :2].min(axis=0) - grow
    high = points[:, :2].max(axis=0) + grow
    xy = rng.uniform(low, high, size=(n, 2))
    return np.column_stack([xy, np.full(n, z)])


# ----------------------------------------------------- independent friction generators

def frame_of(normals, tangents):
    """Unit n, t1 (orthogonalized against n) and t2 = n x t1 per point."""
    n = np.asarray(normals, float)
    n = n / np.linalg.norm(n, axis=1, keepdims=True)
    t1 = np.asarray(tangents, float)
    t1 = t1 - np.sum(t1 * n, axis=1, keepdims=True) * n
    t1 = t1 / np.linalg.norm(t1, axis=1, keepdims=True)
    return n, t1, np.cross(n, t1)


def linprog_feasible(result, what: str = "reference LP") -> bool:
    """The verdict of a feasibility LP (zero cost) that scipy's linprog solved: status 0
    (optimal) True, 2 (infeasible) False; anything else is a failure, never a verdict."""
    if result.status not in (0, 2):
        raise RuntimeError(f"{what} failed: {result.message}")
    return result.status == 0


def reference_generators(normals, tangents, friction, m: int) -> np.ndarray:
    """(k, m, 3) contract generators normalize(n + mu (cos phi_j t1 + sin phi_j t2)),
    phi_j = pi/4 + 2 pi j / m, computed with a plain loop."""
    n, t1, t2 = frame_of(normals, tangents)
    mu = np.broadcast_to(np.asarray(friction, float), (n.shape[0],))
    out = np.empty((n.shape[0], m, 3))
    for i in range(n.shape[0]):
        for j in range(m):
            phi = np.pi / 4 + 2 * np.pi * j / m
            v = n[i] + mu[i] * (np.cos(phi) * t1[i] + np.sin(phi) * t2[i])
            out[i, j] = v / np.linalg.norm(v)
    return out


# ------------------------------------------------- independent equilibrium LP (eq. 5)

class ReferenceLP:
    """Static equilibrium of paper eq. (5) with scipy's linprog, in span form.

    Unknowns beta >= 0 (one per generator) with f_i = l_i + sum_j beta_ij v_ij, where
    l_i = emax (sqrt(2) + mu_i) / mu_i n_i (Section V-B; zero for emax = 0). Newton-Euler
    at rest, gravity (0, 0, -g):  sum_i f_i = (0, 0, W)  and  sum_i p_i x f_i = W (c_y,
    -c_x, 0), W = m g. Rows are divided by W.
    """

    def __init__(self, points, normals, tangents, friction, m: int, mass=MASS,
                 emax: float = 0.0, gravity=GRAVITY):
        points = np.asarray(points, float)
        gens = reference_generators(normals, tangents, friction, m).reshape(-1, 3)
        arms = np.repeat(points, m, axis=0)
        self.weight = mass * gravity
        self.V = np.vstack([gens.T, np.cross(arms, gens).T])          # (6, k m)
        n, _, _ = frame_of(normals, tangents)
        mu = np.broadcast_to(np.asarray(friction, float), (n.shape[0],))
        offsets = (emax * (np.sqrt(2) + mu) / mu)[:, None] * n          # l_i [N]
        self.shift = np.concatenate([offsets.sum(axis=0),
                                     np.cross(points, offsets).sum(axis=0)])

    @classmethod
    def of(cls, stance: Stance, m: int, emax: float = 0.0, friction=None):
        return cls(stance.points, stance.normals, stance.tangents,
                   stance.friction if friction is None else friction, m, stance.mass, emax)

    def rhs(self, xy) -> np.ndarray:
        W = self.weight
        return (np.array([0, 0, W, W * xy[1], -W * xy[0], 0.0]) - self.shift) / W

    def feasible(self, xy) -> bool:
        return linprog_feasible(linprog(np.zeros(self.V.shape[1]), A_eq=self.V / self.weight,
                                        b_eq=self.rhs(xy), bounds=(0, None), method="highs"))

    def feasible_many(self, xys) -> np.ndarray:
        return np.array([self.feasible(xy) for xy in np.asarray(xys)[:, :2]])

    def forces_only_feasible(self) -> bool:
        """Can the force rows alone be satisfied (any CoM)? False => region empty."""
        return linprog_feasible(linprog(np.zeros(self.V.shape[1]), A_eq=self.V[:3] / self.weight,
                                        b_eq=self.rhs((0.0, 0.0))[:3], bounds=(0, None),
                                        method="highs"), "reference force-rows LP")

    def support(self, direction, cap: float = 1e3):
        """max direction . c over the region (LP in beta and c_xy), with |c| <= cap.

        Returns the value, or -inf if the region is empty. A value at the cap means the
        region is unbounded in that direction.
        """
        k = self.V.shape[1]
        W = self.weight
        # V beta - D c = rhs(0):  D c rows: moment_x = c_y, moment_y = -c_x (after / W)
        D = np.zeros((6, 2))
        D[3, 1] = 1.0
        D[4, 0] = -1.0
        A = np.hstack([self.V / W, -D])
        cost = np.concatenate([np.zeros(k), -np.asarray(direction, float)])
        bounds = [(0, None)] * k + [(-cap, cap)] * 2
        res = linprog(cost, A_eq=A, b_eq=self.rhs((0.0, 0.0)), bounds=bounds, method="highs")
        if res.status == 2:
            return -np.inf
        if res.status != 0:
            raise RuntimeError(f"reference support LP failed: {res.message}")
        return -res.fun


# ------------------------------------------------------ independent polygon distances

def signed_distance_to_hull(vertices_xy, points_xy) -> np.ndarray:
    """Signed Euclidean distance (+ inside) from points to the convex hull of vertices,
    via scipy's ConvexHull and point-to-segment distances."""
    vertices_xy = np.asarray(vertices_xy, float)
    points_xy = np.asarray(points_xy, float)[:, :2]
    hull = ConvexHull(vertices_xy)
    ring = vertices_xy[hull.vertices]
    a, b = ring, np.roll(ring, -1, axis=0)
    ab = b - a
    rel = points_xy[:, None, :] - a[None]
    t = np.clip(np.einsum("nej,ej->ne", rel, ab) / np.einsum("ej,ej->e", ab, ab), 0, 1)
    nearest = rel - t[..., None] * ab[None]
    distance = np.sqrt(np.einsum("nej,nej->ne", nearest, nearest).min(axis=1))
    # hull.equations: normal . x + offset <= 0 inside
    inside = np.all(points_xy @ hull.equations[:, :2].T + hull.equations[:, 2] <= 0, axis=1)
    return np.where(inside, distance, -distance)


def hausdorff(a, b) -> float:
    """Hausdorff distance between two finite point sets (vertex sets)."""
    a, b = np.asarray(a, float), np.asarray(b, float)
    d = np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2)
    return float(max(d.min(axis=1).max(), d.min(axis=0).max()))


def polygon_hausdorff(vertices_a, vertices_b, samples: int = 50) -> float:
    """Hausdorff distance between the boundaries of two convex polygons, by sampling each
    boundary densely and measuring distances to the other's segments."""
    def boundary(v):
        v = np.asarray(v, float)
        w = np.roll(v, -1, axis=0)
        t = np.linspace(0, 1, samples, endpoint=False)[None, :, None]
        return (v[:, None, :] + t * (w - v)[:, None, :]).reshape(-1, 2)

    def to_segments(points, v):
        v = np.asarray(v, float)
        w = np.roll(v, -1, axis=0)
        ab = w - v
        rel = points[:, None, :] - v[None]
        denom = np.maximum(np.einsum("ej,ej->e", ab, ab), 1e-300)
        t = np.clip(np.einsum("nej,ej->ne", rel, ab) / denom, 0, 1)
        nearest = rel - t[..., None] * ab[None]
        return np.sqrt(np.einsum("nej,nej->ne", nearest, nearest).min(axis=1))

    return float(max(to_segments(boundary(vertices_a), vertices_b).max(),
                     to_segments(boundary(vertices_b), vertices_a).max()))


def polygon_area(vertices) -> float:
    """Shoelace area, positive for counter-clockwise vertices."""
    x, y = np.asarray(vertices, float).T
    return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))


# ------------------------------------------------------------- shared, cached suites
# Tests in several modules (and benchmarks) use the same seeded stances; the pp models and
# the lp/pp answers on them are computed once per process.

SUITE_SEED = 2016
SUITE_STANCES = 200
SUITE_COMS = 100
SUITE_MAX_TILT = np.radians(35)


def varied_friction(rng: np.random.Generator) -> float:
    """mu = 0.3 (the paper's value) for most rectangles, sometimes 0.5, 0.8 or 1.2."""
    return 0.3 if rng.random() < 0.6 else float(rng.choice([0.5, 0.8, 1.2]))


@functools.lru_cache(maxsize=None)
def random_suite(contacts: int, count: int = SUITE_STANCES, seed: int = SUITE_SEED,
                 coms: int = SUITE_COMS, max_tilt: float = SUITE_MAX_TILT):
    """``count`` seeded random stances of ``contacts`` rectangles, each with its CoMs.

    Returns a tuple of (Stance, (coms, 3) array) pairs.
    """
    rng = np.random.default_rng([seed, contacts])
    out = []
    for _ in range(count):
        stance = random_rectangles_stance(rng, contacts, max_tilt, friction=varied_friction)
        out.append((stance, com_box(stance.points, coms, rng)))
    return tuple(out)


@functools.lru_cache(maxsize=None)
def quasi_flat_suite(count: int = 60, seed: int = 64, coms: int = 100):
    """Seeded quasi-flat stances of 2-3 rectangles: every normal within 0.9 atan(mu) of the
    vertical, so that -g lies inside even a 64-sided inner pyramid."""
    rng = np.random.default_rng(seed)
    out = []
    for index in range(count):
        mu = 0.3 if index % 2 == 0 else float(rng.choice([0.5, 1.0]))
        stance = random_rectangles_stance(rng, 2 + index % 2, 0.9 * np.arctan(mu), friction=mu)
        out.append((stance, com_box(stance.points, coms, rng)))
    return tuple(out)


_MODELS: dict = {}


def shared_model(stance: Stance, method: str, generators: int, emax: float = 0.0):
    """A cached stateless model (lp, pp, qf) of a suite stance; do not use for ip/ipr."""
    from robust_equilibrium_ros import build_model

    key = (id(stance), method, generators, float(emax))
    if key not in _MODELS:
        _MODELS[key] = (stance, build_model(stance.contact_set(), method, generators, emax))
    return _MODELS[key][1]


@functools.lru_cache(maxsize=None)
def suite_answers(contacts: int, generators: int, emax: float = 0.0, count: int = SUITE_STANCES,
                  methods: tuple = ("pp", "lp")):
    """Verdicts and margins of ``methods`` on a random suite: dict method ->
    (equilibrium (count, coms) bool, margin (count, coms) float)."""
    suite = random_suite(contacts)[:count]
    out = {}
    for method in methods:
        verdicts, margins = [], []
        for stance, coms in suite:
            result = shared_model(stance, method, generators, emax).check(coms)
            verdicts.append(result.equilibrium)
            margins.append(result.margin)
        out[method] = (np.array(verdicts), np.array(margins))
    return out


# ------------------------------------------------------- hand-derived special stances

def flat_biped(z=0.0, friction=0.3):
    yaw = rotation_about([0, 0, 1], 0.3)
    return rectangles_stance([[0.0, 0.12, z], [0.15, -0.12, z]], [yaw, yaw.T], friction)


def sloped_stances_that_cannot_hold_gravity():
    """Rectangles tilted 45 degrees the same way with mu = 0.3: the force sum must be
    vertical, but every friction cone (half-angle 16.7 deg) leans 45 deg off it."""
    tilt = rotation_about([0, 1, 0], np.radians(45))
    one = rectangles_stance([[0, 0, 0]], [tilt], 0.3)
    two = rectangles_stance([[0, 0.2, 0], [0.3, -0.2, 0.25]], [tilt, tilt], 0.3)
    wall = rectangles_stance([[0, 0, 1.0]], [rotation_about([0, 1, 0], np.pi / 2)], 0.9)
    return {"one_45deg": one, "two_45deg": two, "one_wall": wall}


def facing_walls(friction=1.0):
    """Hands on two facing walls x = -0.5 (normal +x) and x = +0.5 (normal -x)."""
    left = rotation_about([0, 1, 0], np.pi / 2)       # z column = +x
    right = rotation_about([0, 1, 0], -np.pi / 2)     # z column = -x
    return rectangles_stance([[-0.5, 0, 1.0], [0.5, 0, 1.0]], [left, right], friction)


def facing_point_contacts(friction=1.0):
    """Two point contacts on facing walls at y = 0, z = 1 (x = -0.5 and +0.5).

    By hand: force balance gives equal normal forces N and f_y,left = -f_y,right; the
    x-moment is 0 (both points on the x axis) so c_y = 0; the y-moment gives
    f_z,left = W (1/2 - c_x), f_z,right = W (1/2 + c_x), and the z-moment f_y = 0. With
    N as large as needed every c_x works: the region is the line c_y = 0."""
    points = np.array([[-0.5, 0.0, 1.0], [0.5, 0.0, 1.0]])
    return Stance(points, np.array([[1.0, 0, 0], [-1.0, 0, 0]]),
                  np.tile([0, 1.0, 0], (2, 1)), np.full(2, friction))
