"""A fingerprint of the package's answers, to prove that a refactor changed no behaviour.

    python -m benchmarks.fingerprint [--out FILE]            # record (default: stdout summary)
    python -m benchmarks.fingerprint --compare FILE          # record now, compare with FILE

It runs a fixed, seeded set of stances through every method and records the answers
exactly (floats as ``float.hex``, so "identical" means bit for bit), then drives the
node's engine without DDS through a recorded set of messages and records the result
bytes. The JSON file holds, per section, the SHA-256 of the section's items and the items
themselves; ``--compare`` names every section that differs and its first differing item,
and exits 1 on any difference (0 when identical).

Sections:
    stances     the inputs: points, normals, tangents, friction, mass of every stance.
    check       per stance x method x generators x emax: check() verdicts and margins on
                a seeded CoM batch (ip, ipr: then converge() and the same batch again).
    polygon     support_polygon() of every model with a region: normals, offsets,
                vertices, rays, flags, the SHA-256 of the boundary pieces' bytes (ip,
                ipr: after the checks).
    counters    model.stats.as_dict() after the checks (wall-clock fields dropped) and
                model.revision: LP counts, pivots, traces, generators used...
    dynamic     on one generator count per variant (8; certified: its 4): pp and lp
                check(accelerations=) (one shared acceleration, mixed rows, zero rows,
                vertical only, one CoM), support_polygon(acceleration=, height=),
                acceleration_polygon, max_acceleration; the others' refusals.
    forces      contact_forces (static and with an acceleration) and force_margin on a
                few CoMs, every method.
    arrays      build_from_arrays (the one-call C path) for pp and qf.
    errors      what bad input and unanswerable requests raise (type and message).
    node_inputs the recorded message bytes (CDR) fed to the engine.
    node_results the engine's result bytes (None where it answers nothing), per engine
                configuration and message.
    node_state  after each engine run: its counters (latencies dropped), the model's
                counters, the published polygon, polygon_note(), the log lines.

Every failure of a call is recorded as an answer (``"raises TypeName: message"``).
With ``--compare``, the engine is driven with the *recorded* message bytes of FILE (the
recorded query set), so its results answer the very same bytes.

Public API used: ``robust_equilibrium_ros`` (build_model, build_from_arrays, ContactSet,
available_methods), ``robust_equilibrium_ros.examples`` (stance generators, rotations).
Internals used (the fewest names that reach the node's engine without DDS):
``robust_equilibrium_ros.ros.engine.EquilibriumEngine`` (its ``on_contacts``,
``on_query``, ``on_trajectory``, ``polygon_due``, ``polygon_note``, ``model_stats``,
``counters``), the engine's ``NodeConfig`` (looked up on the engine module, else in
``ros.params``), and ``robust_equilibrium_ros.ros.cdr`` (``Header``,
``encode_pose_array``, ``encode_multidof_trajectory``) with
``ros.conversions.contact_poses`` to build the messages.
"""
from __future__ import annotations

import argparse
import hashlib
import importlib
import importlib.util
import json
import os
import sys
import time

import numpy as np

from robust_equilibrium_ros import ContactSet, available_methods, build_from_arrays, build_model
from robust_equilibrium_ros.examples import biped_stance, random_coms, random_stance, rotation_about

HERE = os.path.dirname(os.path.abspath(__file__))
ROOT = os.path.dirname(HERE)

FORMAT = 1
SEED = 16
CONTACT_COUNTS = (2, 3, 4, 6)
STANCES_PER_COUNT = 2
COMS_PER_STANCE = 24
QUASI_FLAT_STANCES = 2
QUASI_FLAT_TILT = np.radians(5.0)     # well inside atan(0.3) = 16.7 degrees
GENERATORS = (4, 8, 16)
EMAXES = (0.0, 20.0)
#: every variant of every method: (label, build_model keyword arguments)
VARIANTS = (("lp", {"method": "lp"}), ("pp", {"method": "pp"}),
            ("pp_cdd", {"method": "pp", "projection": "cdd"}),
            ("pp_outer", {"method": "pp", "linearization": "outer"}),
            ("pp_certified", {"method": "pp", "linearization": "certified", "tolerance": 2e-3}),
            ("ip", {"method": "ip"}), ("ipr", {"method": "ipr"}), ("qf", {"method": "qf"}))
#: the variants whose cost grows fast with the generators: fewer configurations
COSTLY = {"pp_cdd": 8, "pp_certified": 4, "lp": 8}
#: the dynamic answers (big polygons) on one generator count per variant (certified: 4)
DYNAMIC_GENERATORS = 8


# --------------------------------------------------------------------------- encoding

def fhex(value) -> str:
    """A float exactly (hex), or the repr of anything else."""
    value = float(value)
    return value.hex() if np.isfinite(value) else repr(value)


def array(values) -> object:
    """A numpy array exactly: floats as hex, bools and ints as such, with the shape."""
    values = np.asarray(values)
    if values.dtype == bool:
        flat = [bool(v) for v in values.ravel()]
    elif np.issubdtype(values.dtype, np.integer):
        flat = [int(v) for v in values.ravel()]
    else:
        flat = [fhex(v) for v in values.ravel()]
    return {"shape": list(values.shape), "values": flat}


def plain(value):
    """Any answer as JSON data, floats exactly."""
    if value is None or isinstance(value, (bool, str)):
        return value
    if isinstance(value, (int, np.integer)) and not isinstance(value, np.bool_):
        return int(value)
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, (float, np.floating)):
        return fhex(value)
    if isinstance(value, np.ndarray):
        return array(value)
    if isinstance(value, (bytes, bytearray)):
        return {"bytes": bytes(value).hex()}
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [plain(v) for v in value]
    return repr(value)


def polygon_data(polygon) -> dict:
    return {"empty": bool(polygon.empty), "bounded": bool(polygon.bounded),
            "aligned": bool(polygon.aligned), "normals": array(polygon.normals),
            "offsets": array(polygon.offsets), "vertices": array(polygon.vertices),
            "rays": array(polygon.unbounded_directions),
            # the boundary pieces follow from the rest: their bytes' digest keeps the file small
            "pieces": {"shape": list(polygon.pieces.shape), "sha256": hashlib.sha256(
                np.ascontiguousarray(polygon.pieces, dtype="<f8").tobytes()).hexdigest()}}


def attempt(function, *args, **kwargs):
    """``function(...)``, or what it raised, as an answer."""
    try:
        return function(*args, **kwargs)
    except Exception as error:  # noqa: BLE001 - a refusal is an answer too
        return f"raises {type(error).__name__}: {error}"


def answered(function, *args, convert=plain, **kwargs):
    result = attempt(function, *args, **kwargs)
    return result if isinstance(result, str) else convert(result)


def stats_data(model) -> dict:
    stats = model.stats.as_dict()
    data = {k: v for k, v in stats.items() if "seconds" not in k}
    data["revision"] = model.revision
    return plain(data)


class Sections:
    """Items (key, value) in the order they are recorded, per section."""

    def __init__(self):
        self.items: dict[str, list] = {}

    def add(self, section: str, key: str, value) -> None:
        self.items.setdefault(section, []).append([key, plain(value)])

    def as_json(self) -> dict:
        return {name: {"sha256": digest(items), "items": items}
                for name, items in self.items.items()}


def digest(items) -> str:
    text = json.dumps(items, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()


# --------------------------------------------------------------------------- stances

def degenerate_stances() -> dict[str, ContactSet]:
    """Hand-made stances with an empty, a line-shaped or an unbounded region."""
    tilt = rotation_about([0, 1, 0], np.radians(45))
    left = rotation_about([0, 1, 0], np.pi / 2)     # normal +x
    right = rotation_about([0, 1, 0], -np.pi / 2)   # normal -x

    def rectangles(centres, rotations, friction):
        corners = np.array([[0.1, 0.05, 0], [-0.1, 0.05, 0], [-0.1, -0.05, 0], [0.1, -0.05, 0]])
        points = np.vstack([np.asarray(c) + corners @ r.T for c, r in zip(centres, rotations)])
        normals = np.vstack([np.tile(r[:, 2], (4, 1)) for r in rotations])
        tangents = np.vstack([np.tile(r[:, 0], (4, 1)) for r in rotations])
        return ContactSet(points, normals, friction=friction, mass=54.0, tangents=tangents)

    return {
        "slope45_empty": rectangles([[0, 0.2, 0], [0.3, -0.2, 0.25]], [tilt, tilt], 0.3),
        "facing_walls": rectangles([[-0.5, 0, 1.0], [0.5, 0, 1.0]], [left, right], 1.0),
        "facing_points_line": ContactSet(np.array([[-0.5, 0.0, 1.0], [0.5, 0.0, 1.0]]),
                                         np.array([[1.0, 0, 0], [-1.0, 0, 0]]), friction=1.0,
                                         mass=54.0, tangents=np.tile([0, 1.0, 0], (2, 1))),
        "single_foot": ContactSet(*biped_stance(single_support=True)[:2], friction=0.3,
                                  mass=54.0),
    }


def stance_set() -> list[tuple[str, ContactSet, np.ndarray]]:
    """(name, stance, CoMs) of every stance, seeded."""
    out = []
    points, normals, tangents = biped_stance()
    flat = ContactSet(points, normals, friction=0.3, mass=54.0, tangents=tangents)
    rng = np.random.default_rng([SEED, 0])
    out.append(("flat_biped", flat, random_coms(rng, flat, COMS_PER_STANCE)))
    for contacts in CONTACT_COUNTS:
        rng = np.random.default_rng([SEED, contacts])
        for index in range(STANCES_PER_COUNT):
            stance = random_stance(rng, contacts)
            out.append((f"random{contacts}_{index}", stance,
                        random_coms(rng, stance, COMS_PER_STANCE)))
    rng = np.random.default_rng([SEED, 50])
    for index in range(QUASI_FLAT_STANCES):      # qf answers only these (and the flat ones)
        stance = random_stance(rng, 2 + index, max_tilt=QUASI_FLAT_TILT)
        out.append((f"quasi_flat{2 + index}", stance, random_coms(rng, stance, COMS_PER_STANCE)))
    rng = np.random.default_rng([SEED, 99])
    for name, stance in degenerate_stances().items():
        low = stance.points[:, :2].min(axis=0) - 0.3
        high = stance.points[:, :2].max(axis=0) + 0.3
        xy = rng.uniform(low, high, size=(COMS_PER_STANCE, 2))
        xy[:4, 1] = 0.0     # on the line of the line-shaped region
        out.append((name, stance, np.column_stack([xy, np.full(len(xy), 0.8)])))
    return out


def stance_data(stance: ContactSet) -> dict:
    return {"points": stance.points, "normals": stance.normals, "tangents": stance.tangents,
            "friction": stance.friction, "mass": stance.mass, "gravity": stance.gravity}


# --------------------------------------------------------------------------- the core

def record_core(sections: Sections) -> None:
    methods = available_methods()
    sections.add("stances", "available_methods", list(methods))
    for name, stance, coms in stance_set():
        sections.add("stances", name, {"stance": stance_data(stance), "coms": coms})
        rng = np.random.default_rng([SEED, len(name), stance.points.shape[0]])
        accelerations = rng.uniform(-3.0, 3.0, size=(len(coms), 3))
        accelerations[::3] = 0.0                       # static rows inside a moving batch
        for label, options in VARIANTS:
            for generators in GENERATORS:
                if generators > COSTLY.get(label, 64):
                    continue
                for emax in EMAXES:
                    key = f"{name}/{label}/m{generators}/e{emax:g}"
                    dynamic = generators == min(DYNAMIC_GENERATORS, COSTLY.get(label, 64))
                    record_model(sections, key, stance, coms, accelerations,
                                 dict(options, generators=generators, emax=emax), dynamic)
        for method in ("pp", "qf"):
            key = f"{name}/{method}"
            model = attempt(build_from_arrays, stance.points, stance.normals, stance.friction,
                            stance.mass, stance.tangents, stance.gravity, method=method)
            if isinstance(model, str):
                sections.add("arrays", key, model)
                continue
            sections.add("arrays", key, {"check": answered(model.check, coms,
                                                           convert=check_data),
                                         "polygon": answered(model.support_polygon,
                                                             convert=polygon_data),
                                         "counters": stats_data(model)})


def check_data(result) -> dict:
    return {"equilibrium": array(result.equilibrium), "margin": array(result.margin)}


def record_model(sections: Sections, key: str, stance, coms, accelerations, options,
                 dynamic: bool) -> None:
    model = attempt(build_model, stance, **options)
    if isinstance(model, str):
        sections.add("check", key, model)
        return
    entry = {"margin_kind": str(getattr(model.margin_kind, "value", model.margin_kind)),
             "has_region": bool(model.has_region),
             "answers_accelerations": bool(model.answers_accelerations),
             "first": answered(model.check, coms, convert=check_data),
             "one_by_one": [answered(model.check, com[None], convert=check_data)
                            for com in coms[:4]]}
    if hasattr(model, "converge"):                       # ip, ipr
        entry["converged"] = answered(model.converge, 1e-3, 200)
        entry["after_converge"] = answered(model.check, coms, convert=check_data)
    sections.add("check", key, entry)
    if model.has_region:
        sections.add("polygon", key, answered(model.support_polygon, convert=polygon_data))
    if dynamic:
        record_dynamic(sections, key, model, coms, accelerations)
    record_forces(sections, key, model, coms, accelerations)
    sections.add("counters", key, stats_data(model))


def record_dynamic(sections: Sections, key: str, model, coms, accelerations) -> None:
    shared = np.tile([0.8, -0.5, 1.5], (len(coms), 1))
    vertical = np.tile([0.0, 0.0, -2.0], (len(coms), 1))
    entry = {
        "mixed": answered(model.check, coms, accelerations=accelerations, convert=check_data),
        "shared": answered(model.check, coms, accelerations=shared, convert=check_data),
        "vertical": answered(model.check, coms, accelerations=vertical, convert=check_data),
        "zero": answered(model.check, coms, accelerations=np.zeros_like(coms),
                         convert=check_data),
        "one": answered(model.check, coms[:1], accelerations=accelerations[1:2],
                        convert=check_data),
    }
    if model.has_region:
        entry["polygon_horizontal"] = answered(model.support_polygon, acceleration=[1.0, 0.5, 0.0],
                                               height=0.8, convert=polygon_data)
        entry["polygon_vertical"] = answered(model.support_polygon, acceleration=[0, 0, 2.0],
                                             convert=polygon_data)
    entry["acceleration_polygon"] = answered(model.acceleration_polygon, coms[1], -3.0,
                                             convert=polygon_data)
    entry["max_acceleration"] = [answered(model.max_acceleration, com, direction)
                                 for com in coms[:3]
                                 for direction in ([1.0, 0, 0], [0, -1.0, 0.5], [0, 0, 1.0])]
    sections.add("dynamic", key, entry)


def record_forces(sections: Sections, key: str, model, coms, accelerations) -> None:
    entry = {"static": [answered(model.contact_forces, com) for com in coms[:4]],
             "moving": [answered(model.contact_forces, com, acceleration=a)
                        for com, a in zip(coms[:3], accelerations[1:4])],
             "other_emax": answered(model.contact_forces, coms[0], emax=5.0),
             "margin": answered(model.force_margin, coms[:8]),
             "margin_moving": answered(model.force_margin, coms[:6],
                                       accelerations=accelerations[:6])}
    sections.add("forces", key, entry)


def record_errors(sections: Sections) -> None:
    points, normals, tangents = biped_stance()
    stance = ContactSet(points, normals, friction=0.3, mass=54.0, tangents=tangents)
    cases = {
        "unknown_method": lambda: build_model(stance, "xx"),
        "bad_generators": lambda: build_model(stance, "pp", 2),
        "bad_emax": lambda: build_model(stance, "pp", emax=-1.0),
        "bad_projection": lambda: build_model(stance, "pp", projection="nope"),
        "certified_ipr": lambda: build_model(stance, "ipr", linearization="certified"),
        "qf_robust": lambda: build_model(stance, "qf", emax=1.0),
        "nan_com": lambda: build_model(stance).check([[np.nan, 0, 0.8]]),
        "bad_shape": lambda: build_model(stance).check(np.zeros((2, 4))),
        "ipr_acceleration": lambda: build_model(stance, "ipr").check(
            [[0, 0, 0.8]], accelerations=[[1.0, 0, 0]]),
        "no_height": lambda: build_model(stance).support_polygon(acceleration=[1.0, 0, 0]),
        "zero_direction": lambda: build_model(stance).max_acceleration([0, 0, 0.8], [0, 0, 0]),
        "lp_polygon": lambda: build_model(stance, "lp").support_polygon(),
        "bad_contact_set": lambda: ContactSet(points, normals[:-1]),
        "arrays_bad": lambda: build_from_arrays(points, normals, friction=-1.0),
    }
    for name, case in cases.items():
        result = attempt(case)
        sections.add("errors", name, result if isinstance(result, str) else "no error")


# --------------------------------------------------------------------------- the node

def ros_names():
    """The engine, its configuration class and the message encoders (see the docstring)."""
    engine = importlib.import_module("robust_equilibrium_ros.ros.engine")
    config = getattr(engine, "NodeConfig", None)
    if config is None:
        config = importlib.import_module("robust_equilibrium_ros.ros.params").NodeConfig
    cdr = importlib.import_module("robust_equilibrium_ros.ros.cdr")
    conversions = importlib.import_module("robust_equilibrium_ros.ros.conversions")
    return engine.EquilibriumEngine, config, cdr, conversions.contact_poses


#: engine configurations: (label, NodeConfig fields)
ENGINES = (("pp", {"method": "pp"}), ("pp_force_margin", {"method": "pp",
                                                          "report_force_margin": True}),
           ("pp_cdd", {"method": "pp", "pp_projection": "cdd"}),
           ("pp_certified", {"method": "pp", "cone_linearization": "certified"}),
           ("pp_robust", {"method": "pp", "force_error_bound": 20.0}),
           ("lp", {"method": "lp"}), ("lp_force_margin", {"method": "lp",
                                                          "report_force_margin": True}),
           ("ip", {"method": "ip"}), ("ipr", {"method": "ipr"}),
           ("ipr_force_margin", {"method": "ipr", "report_force_margin": True}),
           ("qf", {"method": "qf"}), ("qf_force_margin", {"method": "qf",
                                                          "report_force_margin": True}))
MAX_BATCH = 64


def node_inputs() -> list[tuple[str, str, bytes]]:
    """The recorded message set: (name, callback, bytes), in the order they are fed."""
    _, _, cdr, contact_poses = ros_names()
    rng = np.random.default_rng([SEED, 7])

    def stance(sec, points, normals, tangents=None, frame="world"):
        return cdr.encode_pose_array(cdr.Header(sec, 5, frame),
                                     contact_poses(points, normals, tangents))

    def query(nanosec, coms, frame="world"):
        return cdr.encode_pose_array(cdr.Header(100, nanosec, frame), np.asarray(coms, float))

    def trajectory(nanosec, coms, accelerations=None, frame="world"):
        return cdr.encode_multidof_trajectory(cdr.Header(200, nanosec, frame),
                                              np.asarray(coms, float), accelerations)

    biped = biped_stance(step_length=0.1)
    random3 = random_stance(np.random.default_rng([SEED, 3]), 3)
    coms = np.column_stack([rng.uniform(-0.35, 0.35, 40), rng.uniform(-0.3, 0.3, 40),
                            np.full(40, 0.9)])
    with_nan = coms[:10].copy()
    with_nan[2, 0] = np.nan
    with_nan[5, 2] = np.inf
    accelerations = rng.uniform(-2.0, 2.0, size=(12, 3))
    accelerations[::4] = 0.0
    bad_accelerations = accelerations.copy()
    bad_accelerations[1, 1] = np.nan
    bad_accelerations[2, 0] = 1e5
    far = coms[:12].copy()
    far[:, 2] = np.nan           # a static trajectory point with a NaN height
    return [
        ("query_before_stance", "query", query(1, coms[:5])),
        ("stance_biped", "contacts", stance(1, *biped)),
        ("static", "query", query(2, coms)),
        ("one_com", "query", query(3, coms[:1])),
        ("empty", "query", query(4, coms[:0])),
        ("nan_points", "query", query(5, with_nan)),
        ("oversize", "query", query(6, np.tile(coms, (2, 1))[:MAX_BATCH + 1])),
        ("at_max_batch", "query", query(7, np.tile(coms, (2, 1))[:MAX_BATCH])),
        ("foreign_frame", "query", query(8, coms[:6], frame="map")),
        ("undecodable_query", "query", b"\x00\x01\x00\x00garbage"),
        ("trajectory_static", "trajectory", trajectory(1, coms[:12])),
        ("trajectory_moving", "trajectory", trajectory(2, coms[:12], accelerations)),
        ("trajectory_bad", "trajectory", trajectory(3, coms[:12], bad_accelerations)),
        ("trajectory_nan_height", "trajectory", trajectory(4, far)),
        ("trajectory_frame", "trajectory", trajectory(5, coms[:4], accelerations[:4], "map")),
        ("undecodable_trajectory", "trajectory", b"\x00\x01\x00\x00\x01"),
        ("stance_repeated", "contacts", stance(1, *biped)),
        ("stance_restamped", "contacts", stance(2, *biped)),
        ("static_restamped", "query", query(9, coms)),
        ("stance_random3", "contacts", stance(3, random3.points, random3.normals,
                                              random3.tangents)),
        ("static_random3", "query", query(10, coms)),
        ("trajectory_random3", "trajectory", trajectory(6, coms[:12], accelerations)),
        ("stance_map_frame", "contacts", stance(4, *biped, frame="map")),
        ("query_refused_stance", "query", query(11, coms[:5], frame="map")),
        ("undecodable_stance", "contacts", b"\x00\x01"),
        ("query_after_garbage", "query", query(12, coms[:5], frame="map")),
        ("stance_biped_again", "contacts", stance(5, *biped)),
        ("static_last", "query", query(13, coms)),
    ]


def record_node(sections: Sections, inputs: list[tuple[str, str, bytes]]) -> None:
    engine_class, config_class, _, _ = ros_names()
    for name, callback, data in inputs:
        sections.add("node_inputs", name, {"callback": callback, "bytes": data})
    for label, fields in ENGINES:
        logged = []
        engine = engine_class(config_class(max_batch_size=MAX_BATCH, **fields),
                              lambda level, message, logged=logged: logged.append(
                                  [level, message]))
        polygons = []
        for step, (name, callback, data) in enumerate(inputs):
            if callback == "contacts":
                result = attempt(engine.on_contacts, data, now=10.0 * step)
                result = None if result is None else (result if isinstance(result, str)
                                                      else "stance")
                polygons.append([name, answered(engine.polygon_due, 10.0 * step, True,
                                                convert=lambda p: None if p is None
                                                else polygon_data(p)),
                                 attempt(engine.polygon_note)])
            elif callback == "query":
                result = attempt(engine.on_query, data)
            else:
                result = attempt(engine.on_trajectory, data)
            sections.add("node_results", f"{label}/{name}", result)
        counters = attempt(lambda: engine.counters.as_dict() if hasattr(
            engine.counters, "as_dict") else {k: v for k, v in vars(engine.counters).items()
                                              if k != "latencies"})
        model_stats = attempt(engine.model_stats)
        if isinstance(model_stats, dict):
            model_stats = {k: v for k, v in model_stats.items() if "seconds" not in k}
        sections.add("node_state", label, {"counters": counters, "model_stats": model_stats,
                                           "polygons": polygons, "log": logged})


def recorded_inputs(baseline: dict) -> list[tuple[str, str, bytes]]:
    return [(name, value["callback"], bytes.fromhex(value["bytes"]["bytes"]))
            for name, value in baseline["sections"]["node_inputs"]["items"]]


# --------------------------------------------------------------------------- compare

def first_difference(old, new, path=""):
    """The path and values of the first difference between two JSON values."""
    if type(old) is not type(new):
        return path, old, new
    if isinstance(old, dict):
        for key in sorted(set(old) | set(new)):
            if key not in old or key not in new:
                return f"{path}/{key}", old.get(key, "<absent>"), new.get(key, "<absent>")
            found = first_difference(old[key], new[key], f"{path}/{key}")
            if found:
                return found
        return None
    if isinstance(old, list):
        for index, (a, b) in enumerate(zip(old, new)):
            found = first_difference(a, b, f"{path}[{index}]")
            if found:
                return found
        if len(old) != len(new):
            return f"{path} (length)", len(old), len(new)
        return None
    return None if old == new else (path, old, new)


def describe(value) -> str:
    text = json.dumps(value)
    if isinstance(value, str) and value.startswith(("0x", "-0x")):
        text += f" = {float.fromhex(value)!r}"
    return text if len(text) < 300 else text[:300] + "..."


def byte_difference(where: str, was: str, now: str):
    """Two hex byte strings -> the offset of their first differing byte and 8 bytes there."""
    old, new = bytes.fromhex(was), bytes.fromhex(now)
    offset = next((i for i, (a, b) in enumerate(zip(old, new)) if a != b),
                  min(len(old), len(new)))
    return (f"{where} byte {offset} (lengths {len(old)}, {len(new)})",
            old[offset:offset + 8].hex(), new[offset:offset + 8].hex())


def compare(baseline: dict, current: dict) -> int:
    old, new = baseline["sections"], current["sections"]
    print(f"baseline recorded on {baseline.get('recorded', {}).get('code', 'unknown')}, "
          f"this run on {current['recorded']['code']}")
    differing = 0
    for name in list(old) + [n for n in new if n not in old]:
        if name not in old or name not in new:
            print(f"section {name}: only in the {'new' if name in new else 'baseline'} run")
            differing += 1
            continue
        if digest(old[name]["items"]) != old[name]["sha256"]:
            print(f"section {name}: the baseline's items do not match its sha256 (edited?); "
                  "comparing the items")
        if digest(old[name]["items"]) == new[name]["sha256"]:
            print(f"section {name}: identical ({len(new[name]['items'])} items)")
            continue
        differing += 1
        old_items, new_items = old[name]["items"], new[name]["items"]
        changed = sum(1 for a, b in zip(old_items, new_items) if a != b)
        changed += abs(len(old_items) - len(new_items))
        print(f"section {name}: DIFFERS ({changed} of {len(old_items)} items)")
        for a, b in zip(old_items, new_items):
            if a != b:
                found = first_difference(a[1], b[1]) if a[0] == b[0] else ("key", a[0], b[0])
                where, was, now = found
                if where.endswith("/bytes") and isinstance(was, str) and isinstance(now, str):
                    where, was, now = byte_difference(where, was, now)
                print(f"  first: item {a[0]!r} at {where}:\n    baseline {describe(was)}\n"
                      f"    now      {describe(now)}")
                break
        else:
            print(f"  item count {len(old_items)} -> {len(new_items)}")
    print("identical" if not differing else f"{differing} section(s) differ")
    return 1 if differing else 0


# --------------------------------------------------------------------------- main

def fingerprint(inputs=None) -> dict:
    sections = Sections()
    started = time.perf_counter()
    record_core(sections)
    record_errors(sections)
    core_seconds = time.perf_counter() - started
    record_node(sections, node_inputs() if inputs is None else inputs)
    if inputs is not None:     # the generated messages are part of the fingerprint too
        generated = Sections()
        for name, callback, data in node_inputs():
            generated.add("node_inputs", name, {"callback": callback, "bytes": data})
        sections.items["node_inputs"] = generated.items["node_inputs"]
    seconds = time.perf_counter() - started
    print(f"fingerprint: core {core_seconds:.1f} s, node {seconds - core_seconds:.1f} s",
          file=sys.stderr)
    return {"format": FORMAT, "recorded": provenance(), "sections": sections.as_json()}


def provenance() -> dict:
    """What the fingerprint was recorded on (informative: never compared)."""
    import platform
    import subprocess
    from importlib.metadata import PackageNotFoundError, version
    try:
        code = subprocess.run(["git", "-C", ROOT, "describe", "--always", "--dirty"],
                              capture_output=True, text=True, timeout=10).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        code = ""
    versions = {}
    for name in ("numpy", "scipy", "highspy", "pycddlib", "proxsuite"):
        try:
            versions[name] = version(name)
        except PackageNotFoundError:
            versions[name] = "absent"
    return {"code": code or "unknown", "python": platform.python_version(),
            "machine": platform.machine(), "versions": versions}


def write(path: str, fingerprint_data: dict) -> None:
    """The JSON file, one item per line (so that git diffs show which items changed)."""
    compact = {"separators": (",", ":")}
    lines = ["{", f'"format":{fingerprint_data["format"]},',
             f'"recorded":{json.dumps(fingerprint_data.get("recorded", {}))},', '"sections":{']
    sections = list(fingerprint_data["sections"].items())
    for index, (name, section) in enumerate(sections):
        lines.append(f'{json.dumps(name)}:{{"sha256":{json.dumps(section["sha256"])},"items":[')
        items = section["items"]
        lines += [json.dumps(item, **compact) + ("," if i + 1 < len(items) else "")
                  for i, item in enumerate(items)]
        lines.append("]}" + ("," if index + 1 < len(sections) else ""))
    lines += ["}", "}"]
    with open(path, "w") as handle:
        handle.write("\n".join(lines) + "\n")


def kernel_file() -> str:
    """Where the C extension comes from (a stale build elsewhere gives other answers)."""
    spec = importlib.util.find_spec("robust_equilibrium_ros._kernel")
    return "not found" if spec is None else str(spec.origin)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--out", help="write the fingerprint (JSON) here")
    parser.add_argument("--compare", help="a fingerprint file to compare with (exit 1 on "
                        "any difference)")
    args = parser.parse_args(argv)
    print(f"fingerprint: C extension {kernel_file()}", file=sys.stderr)
    baseline = None
    if args.compare:
        with open(args.compare) as handle:
            baseline = json.load(handle)
    current = fingerprint(None if baseline is None else recorded_inputs(baseline))
    if args.out:
        write(args.out, current)
    if baseline is not None:
        return compare(baseline, current)
    for name, section in current["sections"].items():
        print(f"{name}: {len(section['items'])} items, sha256 {section['sha256']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
