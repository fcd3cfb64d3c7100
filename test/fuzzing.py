"""Fuzz generators and oracles, shared by the tests and the benchmarks (issue 5, item 3).

Two fuzzers, each a generator of messages and an oracle that raises on the first violation
with a reproducer.

``fuzz_decoders(messages, seed)``: the CDR decoders of robust_equilibrium_ros/ros/cdr.py.
Every decoder gets random and mutated byte strings: valid messages (random headers,
0..300 poses / result points), then truncated, bit-flipped, byte-overwritten, with
garbage inserted or appended, with a forged length or count field, and pure random
bytes. A decoder may return a result or raise ``CdrError`` (a ValueError); anything
else (another exception type, a crash, a hang) is a failure. A returned result must be
consistent: the right types and shapes, and the pose/point count it reports fits in
the bytes it was given.

``fuzz_node(messages, seed, verify_every)``: the node's callbacks, the engine's
``on_contacts`` / ``on_query`` / ``reconfigure`` (robust_equilibrium_ros/ros/engine.py),
i.e. everything the node does with a message after DDS hands it the bytes.

Messages are random stances and CoM batches that decode fine but carry odd content
(0..20 contacts, duplicated, collinear or far points, random or degenerate quaternions of
any scale, NaN/inf/1e300/denormals anywhere, other frames, batches around
``max_batch_size``), the same messages mutated at the byte level (``mutate``),
and now and then a parameter change (method, friction, generators, emax, cache size,
batch limit). The oracle, for every message:

- no callback raises; a query gets a result iff its bytes decode, with the query's header,
  one point per CoM in order, the CoMs echoed bit for bit;
- statuses follow the contract: > max_batch_size -> all 6; no stance -> all 2; a refused
  stance -> its status (3 or 5) for all; other frame -> all 4; else NaN/inf CoM -> 1 and
  the others 0 (or 5 with a logged error); a point not answered has equilibrium 0 and
  margin NaN;
- the stance's status agrees with the core on the same content: ``ContactSet`` raising
  ValueError <-> status 3; otherwise a model (status 0) or a reported failure (status 5);
- every ``--verify-every``-th answered query: verdicts equal a fresh core model of the same
  method on the same stance (``build_model(...).check``), away from the boundary
  (|margin| > 1e-6 where the core gives one);
- every 500 messages a canary (a good biped stance + probe CoMs) gets the core's answer:
  nothing the fuzz did corrupted the cached models.

test/test_ros_fuzz_decoders.py and test/test_ros_fuzz.py run both with fixed seeds and bounded
counts in ``make test``; test/test_ros_fuzz_long.py (``pytest -m long``) runs the long ones.
benchmarks/fuzz_decoders.py and benchmarks/fuzz_node.py are command-line wrappers that import
this module (benchmarks may import test helpers; tests never import benchmarks) and write
benchmarks/results/fuzz_*.md.
"""
from __future__ import annotations

import collections
import dataclasses
import struct
import time
import warnings

import numpy as np

from robust_equilibrium_ros import ContactSet, available_methods, build_model
from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros import cdr
from robust_equilibrium_ros.ros.conversions import contact_frames, contact_poses
from robust_equilibrium_ros.ros.engine import EquilibriumEngine, Status
from robust_equilibrium_ros.ros.params import NodeConfig


# ================================================================== decoders

MUTATIONS = ("valid", "truncate", "bitflip", "overwrite", "insert", "append", "count",
             "strlen", "random", "empty_or_tiny", "big_endian_header")


def random_any_header(rng: np.random.Generator) -> cdr.Header:
    length = int(rng.choice([0, 1, 5, 9, 31, 200]))
    alphabet = "abcxyz_/019 é"
    frame = "".join(rng.choice(list(alphabet), size=length))
    return cdr.Header(int(rng.integers(-2 ** 31, 2 ** 31)), int(rng.integers(0, 2 ** 32)),
                      frame)


def valid_message(rng: np.random.Generator, kind: str) -> bytes:
    header = random_any_header(rng)
    n = int(rng.choice([0, 1, 2, 7, 100, 300]))
    if kind == "pose_array":
        poses = rng.standard_normal((n, 7))
        if n and rng.random() < 0.2:
            poses.flat[rng.integers(0, poses.size)] = rng.choice([np.nan, np.inf, -np.inf])
        return cdr.encode_pose_array(header, poses)
    coms = rng.standard_normal((n, 3))
    return cdr.encode_result_cloud(header, coms, rng.integers(0, 2, n), rng.standard_normal(n),
                                   rng.integers(0, 6, n))


def mutate(rng: np.random.Generator, data: bytes, how: str) -> bytes:
    buffer = bytearray(data)
    if how == "valid":
        return data
    if how == "truncate":
        return bytes(buffer[:int(rng.integers(0, len(buffer)))])
    if how == "bitflip":
        for _ in range(int(rng.integers(1, 9))):
            position = int(rng.integers(0, len(buffer)))
            buffer[position] ^= 1 << int(rng.integers(0, 8))
        return bytes(buffer)
    if how == "overwrite":
        start = int(rng.integers(0, len(buffer)))
        size = int(rng.integers(1, 17))
        buffer[start:start + size] = rng.integers(0, 256, size, dtype=np.uint8).tobytes()
        return bytes(buffer)
    if how == "insert":
        position = int(rng.integers(0, len(buffer) + 1))
        junk = rng.integers(0, 256, int(rng.integers(1, 64)), dtype=np.uint8).tobytes()
        return bytes(buffer[:position]) + junk + bytes(buffer[position:])
    if how == "append":
        return data + rng.integers(0, 256, int(rng.integers(1, 200)), dtype=np.uint8).tobytes()
    if how in ("count", "strlen"):
        # forge a uint32 field: the string length at byte 12, or any 4-aligned word
        words = max(1, (len(buffer) - 4) // 4)
        position = 12 if how == "strlen" else 4 + 4 * int(rng.integers(0, words))
        if position + 4 <= len(buffer):
            value = int(rng.choice([0, 1, 2 ** 31, 2 ** 32 - 1, int(rng.integers(0, 2 ** 32)),
                                    len(buffer), len(buffer) // 56 + 1]))
            struct.pack_into("<I", buffer, position, value)
        return bytes(buffer)
    if how == "random":
        return rng.integers(0, 256, int(rng.integers(0, 2000)), dtype=np.uint8).tobytes()
    if how == "empty_or_tiny":
        return bytes(buffer[:int(rng.integers(0, 13))])
    if how == "big_endian_header":
        buffer[1] = 0  # claim big endian: every field now reads byte-swapped
        return bytes(buffer)
    raise ValueError(how)


def check_pose_array(view, data: bytes) -> None:
    assert isinstance(view, cdr.PoseArrayView)
    assert isinstance(view.header, cdr.Header) and isinstance(view.header.frame_id, str)
    assert view.poses.dtype == np.float64 and view.poses.ndim == 2
    assert view.poses.shape[1] == 7
    assert view.poses.shape[0] * 56 <= len(data)
    assert isinstance(view.header_bytes, bytes)


def check_result_cloud(cloud, data: bytes) -> None:
    assert isinstance(cloud, cdr.ResultCloud)
    assert isinstance(cloud.header.frame_id, str)
    assert cloud.points.dtype == cdr.RESULT_DTYPE and cloud.points.ndim == 1
    assert cloud.points.shape[0] * cdr.RESULT_POINT_STEP <= len(data)


DECODERS = {
    "pose_array": (cdr.decode_pose_array, check_pose_array),
    "result_cloud": (cdr.decode_result_cloud, check_result_cloud),
}


def fuzz_decoders(messages: int, seed: int) -> dict:
    """Run ``messages`` decodes; returns counters. Raises AssertionError on the first
    failure (a non-CdrError exception or an inconsistent result), with a reproducer."""
    rng = np.random.default_rng(seed)
    counts = collections.Counter()
    kinds = list(DECODERS)
    started = time.perf_counter()
    for index in range(messages):
        kind = kinds[index % len(kinds)]
        how = MUTATIONS[int(rng.integers(0, len(MUTATIONS)))]
        data = mutate(rng, valid_message(rng, kind), how)
        decode, check = DECODERS[kind]
        for also in ("header",) if index % 7 == 0 else ():
            try:
                cdr.decode_header(data)
            except cdr.CdrError:
                pass
        try:
            result = decode(data)
        except cdr.CdrError:
            counts[(kind, how, "CdrError")] += 1
            continue
        except Exception as error:  # noqa: BLE001 - this is what the fuzz looks for
            raise AssertionError(f"{kind} decoder raised {type(error).__name__}: {error} on "
                                 f"{how} bytes {data.hex()}") from error
        try:
            check(result, data)
        except AssertionError as error:
            raise AssertionError(f"{kind} decoder returned an inconsistent result on {how} "
                                 f"bytes {data.hex()}") from error
        counts[(kind, how, "decoded")] += 1
    counts["seconds"] = time.perf_counter() - started
    return counts


# ============================================================ node callbacks

BYTE_MUTATIONS = ("truncate", "bitflip", "overwrite", "insert", "append", "count", "strlen",
                  "random", "empty_or_tiny", "big_endian_header")
ODD_VALUES = (np.nan, np.inf, -np.inf, 1e9, -1e9, 1e300, -1.7e308, 5e-324, -0.0, 1e-300)
FRAMES = ("world", "world", "world", "world", "odom", "", "World", "w" * 200, "wörld")
CANARY_STANCE = biped_stance(step_length=0.1)
CANARY_COMS = np.column_stack([np.linspace(-0.35, 0.45, 25), np.linspace(0.3, -0.3, 25),
                               np.full(25, 0.9)])


# ---------------------------------------------------------------- generators

def random_unit(rng, k) -> np.ndarray:
    v = rng.standard_normal((k, 3))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def random_stance_poses(rng) -> np.ndarray:
    """(k, 7) contact poses of an odd stance (k may be 0)."""
    kind = rng.choice(["biped", "biped", "random", "duplicate", "collinear", "single",
                       "far", "tiny"])
    if kind == "biped":
        points, normals, tangents = biped_stance(step_length=rng.uniform(-0.4, 0.4),
                                                 stance_width=rng.uniform(0.0, 0.5),
                                                 single_support=rng.random() < 0.3)
        poses = contact_poses(points, normals, tangents)
        if rng.random() < 0.3:  # tilt the normals a little
            poses = contact_poses(points, normals + 0.3 * rng.standard_normal(normals.shape))
    else:
        k = int(rng.choice([0, 1, 2, 3, 4, 6, 8, 12, 20]))
        if k == 0:
            return np.zeros((0, 7))
        scale = {"random": 0.3, "duplicate": 0.3, "collinear": 0.5, "single": 0.1,
                 "far": 1e5, "tiny": 1e-4}[kind]
        points = rng.uniform(-scale, scale, (k, 3))
        if kind == "duplicate":
            points = points[rng.integers(0, max(1, k // 3), k)]
        elif kind == "collinear":
            points = np.outer(rng.uniform(-1, 1, k), random_unit(rng, 1)[0]) * scale
        elif kind == "single":
            points = points[:1]
        up = np.array([0.0, 0.0, 1.0])
        normals = (random_unit(rng, len(points)) if rng.random() < 0.25
                   else up + 0.2 * rng.standard_normal((len(points), 3)))
        normals[np.linalg.norm(normals, axis=1) < 1e-3] = up
        poses = contact_poses(points, normals)
    if rng.random() < 0.25:  # quaternions of any scale (normalized by the node)
        poses[:, 3:] *= 10.0 ** rng.uniform(-5, 200, (len(poses), 1))
    if rng.random() < 0.1:  # degenerate quaternion
        poses[int(rng.integers(0, len(poses))), 3:] = rng.choice([0.0, 1e-12])
    if rng.random() < 0.1:  # one odd number anywhere
        poses.flat[int(rng.integers(0, poses.size))] = rng.choice(ODD_VALUES)
    return poses


def random_coms(rng, max_batch: int) -> np.ndarray:
    n = int(rng.choice([0, 1, 1, 2, 3, 5, 10, 20, 40, 100, max_batch, max_batch + 1,
                        int(rng.integers(0, 300))]))
    if n <= max_batch:
        n = min(n, 120)  # lp costs ~0.4 ms per CoM
    coms = np.column_stack([rng.uniform(-0.6, 0.6, (n, 2)), rng.uniform(-1, 2, n)])
    if n and rng.random() < 0.3:
        count = int(rng.integers(1, min(n, 5) + 1))
        coms.flat[rng.integers(0, coms.size, count)] = rng.choice(ODD_VALUES, count)
    return coms


def random_header(rng, stamp: int) -> cdr.Header:
    frame = str(rng.choice(FRAMES))
    return cdr.Header(int(rng.integers(-2 ** 31, 2 ** 31)), stamp % 2 ** 32, frame)


def random_config(rng, config: NodeConfig) -> NodeConfig:
    """A run-time parameter change of one or two model or limit parameters."""
    choices = {
        "method": lambda: str(rng.choice(available_methods())),
        "friction_coefficient": lambda: float(rng.choice([1e-6, 0.05, 0.3, 0.7, 10.0])),
        "generators_per_contact": lambda: int(rng.choice([3, 4, 8, 16])),
        "force_error_bound": lambda: float(rng.choice([0.0, 0.0, 5.0, 50.0, 1e4])),
        "cache_size": lambda: int(rng.choice([1, 2, 8, 32])),
        "max_batch_size": lambda: int(rng.choice([1, 25, 100, 100, 1000])),
        "mass": lambda: float(rng.choice([1e-3, 54.0, 500.0])),
        "frame_id": lambda: str(rng.choice(["world", "world", ""])),
    }
    names = rng.choice(list(choices), size=int(rng.integers(1, 3)), replace=False)
    return dataclasses.replace(config, **{str(name): choices[str(name)]() for name in names})


# ---------------------------------------------------------------- oracle

class Failure(AssertionError):
    pass


def _expect(condition: bool, message: str) -> None:
    if not condition:
        raise Failure(message)


def _decodes(data: bytes):
    try:
        return cdr.decode_pose_array(data)
    except cdr.CdrError:
        return None


def reference_stance(engine: EquilibriumEngine, view) -> tuple[str, ContactSet | None]:
    """What the core says about a stance's content: 'invalid' (ValueError) or 'valid'."""
    config = engine.config
    if config.frame_id and view.header.frame_id != config.frame_id:
        return "invalid", None
    try:
        with np.errstate(all="ignore"):
            points, normals, tangents = contact_frames(view.poses)
            return "valid", ContactSet(points, normals, config.friction_coefficient,
                                       config.mass, tangents, config.gravity)
    except ValueError:
        return "invalid", None


def check_stance(engine, view, counts) -> None:
    stance = engine.stance
    _expect(stance is not None and stance.header == view.header, "stance not taken")
    verdict, contact_set = reference_stance(engine, view)
    if verdict == "invalid":
        _expect(stance.status == Status.STANCE_INVALID, f"core refuses the stance, node has "
                f"status {stance.status}")
    elif stance.status == Status.STANCE_INVALID:  # only if the core refuses to build it
        settings = engine.config.model_settings
        try:
            with np.errstate(all="ignore"):
                build_model(contact_set, method=settings.method, generators=settings.generators,
                            emax=settings.force_error_bound,
                            linearization=settings.linearization)
        except ValueError:
            counts["stance refused by build_model (ValueError)"] += 1
        else:
            raise Failure(f"the core builds the stance, node refused it: {stance.reason}")
    else:
        _expect(stance.status in (Status.ANSWERED, Status.INTERNAL_ERROR),
                f"core accepts the stance, node has status {stance.status}: {stance.reason}")
    _expect((stance.model is None) == (stance.status != Status.ANSWERED), "model/status")
    counts[f"stance status {int(stance.status)}"] += 1


def check_query(engine, data: bytes, result, view, counts) -> np.ndarray | None:
    """Returns the result points (None when the bytes did not decode)."""
    if view is None:
        _expect(result is None, "undecodable query answered")
        counts["query undecodable"] += 1
        return None
    _expect(result is not None, "decodable query got no result (silently dropped)")
    cloud = cdr.decode_result_cloud(result)
    points, coms = cloud.points, view.positions
    _expect(cloud.header == view.header, "header not copied")
    _expect(len(points) == len(coms), "one point per CoM")
    echoed = np.column_stack([points["x"], points["y"], points["z"]]) if len(points) else coms
    _expect(echoed.astype("<f8").tobytes() == np.ascontiguousarray(coms, "<f8").tobytes(),
            "CoMs not echoed bit for bit")
    status = points["status"]
    _expect(bool(np.all(status <= max(Status))), "unknown status")
    undone = status != Status.ANSWERED
    _expect(not points["equilibrium"][undone].any(), "unanswered point claims equilibrium")
    _expect(bool(np.isnan(points["margin"][undone]).all()), "unanswered point has a margin")
    stance, n = engine.stance, len(coms)
    if n > engine.config.max_batch_size:
        expected = {Status.BATCH_TOO_LARGE}
        counts["query over max_batch_size"] += 1
    elif stance is None:
        expected = {Status.NO_STANCE}
    elif stance.status != Status.ANSWERED:
        expected = {int(stance.status)}
    elif view.header.frame_id != stance.header.frame_id:
        expected = {Status.FRAME_MISMATCH}
    else:
        finite = np.isfinite(coms).all(axis=1)
        _expect(bool(np.all(status[~finite] == Status.INVALID_COM)), "NaN CoM not status 1")
        _expect(bool(np.all(np.isin(status[finite], [0, 5]))), "finite CoM status not 0/5")
        if (status[finite] == 5).any():
            counts["query check failed (status 5)"] += 1
        counts["query answered"] += 1
        return points
    _expect(set(status.tolist()) <= {int(s) for s in expected},
            f"statuses {set(status.tolist())}, expected {expected}")
    counts[f"query status {sorted(expected)[0]}"] += 1
    return points


def verify_against_core(engine, view, points, counts) -> None:
    """Verdicts of the answered points equal a fresh core model's (away from the boundary)."""
    stance = engine.stance
    ok = points["status"] == Status.ANSWERED
    if not ok.any():
        return
    coms = view.positions[ok]
    settings = engine.config.model_settings
    try:
        with np.errstate(all="ignore"):
            model = build_model(stance.contact_set, method=settings.method,
                                generators=settings.generators,
                                emax=settings.force_error_bound,
                                linearization=settings.linearization)
            truth = model.check(coms)
    except Exception:  # noqa: BLE001 - the core itself cannot say: nothing to compare
        counts["verify skipped (core failed)"] += 1
        return
    clear = ~(np.abs(truth.margin) <= 1e-6)  # NaN margin (lp): compare every point
    if settings.method == "lp":
        # the core's lp says "in equilibrium" for some CoMs beyond ~1e15 m (reported, see
        # results/fuzz_node.md): no truth there
        far = np.abs(coms[:, :2]).max(axis=1) > 1e6
        counts["lp CoMs beyond 1e6 m not compared"] += int(far.sum())
        clear &= ~far
    got = points["equilibrium"][ok].astype(bool)
    _expect(bool(np.array_equal(got[clear], truth.equilibrium[clear])),
            f"verdicts differ from the core ({settings.method}) on "
            f"{int((got[clear] != truth.equilibrium[clear]).sum())} CoMs")
    counts["verified against the core"] += 1


def canary(engine: EquilibriumEngine, stamp: int, counts) -> None:
    """A good stance and query: the core's answer under the current parameters."""
    config = engine.config
    settings = config.model_settings
    header = cdr.Header(stamp, 0, config.frame_id or "world")
    coms = CANARY_COMS[:max(1, min(len(CANARY_COMS), config.max_batch_size))]
    engine.on_contacts(cdr.encode_pose_array(header, contact_poses(*CANARY_STANCE)))
    try:
        truth = build_model(ContactSet(*CANARY_STANCE[:2], config.friction_coefficient,
                                       config.mass, CANARY_STANCE[2], config.gravity),
                            method=settings.method, generators=settings.generators,
                            emax=settings.force_error_bound,
                            linearization=settings.linearization).check(coms)
    except ValueError:  # e.g. qf with emax > 0: the core refuses, so must the node
        _expect(engine.stance.status == Status.STANCE_INVALID, "canary: core refuses, node "
                f"has status {engine.stance.status}")
        counts["canary refused like the core"] += 1
        return
    _expect(engine.stance.status in (Status.ANSWERED, Status.INTERNAL_ERROR),
            f"canary stance refused: {engine.stance.reason}")
    if engine.stance.status != Status.ANSWERED:
        counts["canary status 5"] += 1
        return
    result = engine.on_query(cdr.encode_pose_array(header, coms))
    points = cdr.decode_result_cloud(result).points
    _expect(bool((points["status"] == 0).all()), "canary query not answered")
    clear = ~(np.abs(truth.margin) <= 1e-6)
    _expect(bool(np.array_equal(points["equilibrium"].astype(bool)[clear],
                                truth.equilibrium[clear])), "canary: verdicts differ")
    counts["canary"] += 1


# ---------------------------------------------------------------- the run

def fuzz_node(messages: int, seed: int, verify_every: int = 10,
              progress=None) -> dict:
    """Feed ``messages`` messages to one engine. Raises Failure on the first violation
    (the message says which step); returns the counters."""
    rng = np.random.default_rng(seed)
    counts = collections.Counter()
    engine = EquilibriumEngine(NodeConfig(method="ipr", cache_size=8, max_batch_size=100),
                               lambda level, message: counts.__setitem__(
                                   f"log {level}", counts[f"log {level}"] + 1))
    started = time.perf_counter()
    slowest = [0.0]
    for step in range(messages):
        try:
            roll = rng.random()
            if roll < 0.005:
                engine.reconfigure(random_config(rng, engine.config))
                counts["parameter change"] += 1
                continue
            if step % 500 == 499:
                canary(engine, step, counts)
                continue
            topic = "contacts" if roll < 0.04 else "query"
            if topic == "contacts":
                poses = random_stance_poses(rng)
            else:
                poses = random_coms(rng, engine.config.max_batch_size)
            data = cdr.encode_pose_array(random_header(rng, step) if rng.random() < 0.2
                                         else cdr.Header(step, 0, engine.config.frame_id
                                                         or "world"), poses)
            how = "valid" if rng.random() < 0.75 else str(rng.choice(BYTE_MUTATIONS))
            data = mutate(rng, data, how)
            counts[f"{topic} {'valid' if how == 'valid' else 'mutated'}"] += 1
            view = _decodes(data)
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # numpy overflow warnings on odd values
                before = engine.stance
                if topic == "contacts":
                    returned = engine.on_contacts(data)
                    if view is None:
                        _expect(returned is None and engine.stance is before,
                                "undecodable contacts replaced the stance")
                        counts["contacts undecodable"] += 1
                    else:
                        check_stance(engine, view, counts)
                else:
                    began = time.perf_counter()
                    result = engine.on_query(data)
                    spent = time.perf_counter() - began
                    slowest[0] = max(slowest[0], spent)
                    if spent > 0.1:
                        counts["query callbacks > 100 ms"] += 1
                    points = check_query(engine, data, result, view, counts)
                    if (points is not None and verify_every
                            and counts["query answered"] % verify_every == 0):
                        verify_against_core(engine, view, points, counts)
        except Failure as failure:
            raise Failure(f"seed {seed} step {step}: {failure}") from None
        except Exception as error:  # noqa: BLE001 - a crash of a callback
            raise Failure(f"seed {seed} step {step}: callback raised "
                          f"{type(error).__name__}: {error}") from error
        if progress and step and step % 10000 == 0:
            progress(step, time.perf_counter() - started, counts)
    counts["messages"] = messages
    counts["seconds"] = round(time.perf_counter() - started, 1)
    counts["cache entries at end"] = len(engine.cache)
    counts["cache evictions"] = engine.cache.stats.evictions
    counts["slowest query callback [ms]"] = round(slowest[0] * 1e3, 1)
    return dict(counts)
