#!/usr/bin/env python3
"""Where the node's stance callback spends its CPU: ``node_stance_stages.py [METHOD [PAUSE]]``.

node_stance_cpu.py measures the whole callback (``EquilibriumNode._on_contacts`` then
``_flush_stance``); this splits it, on this checkout only (it reaches the node's and the
engine's internals). Distinct biped stances (8 contacts, 8 generators, every one a cache
miss), 5 ms apart (paced, as node_stance_cpu.py; PAUSE [s] sets the gap, 0 = back to
back), each stance given to one of the kinds below in turn, so that every kind sees the
machine in the same state; this thread's CPU time per stance [us], p50 per kind:

- ``callback``: the whole callback, as node_stance_cpu.py times it;
- ``python``: the same callback of a second node whose C calls and rclpy calls answer at
  once what they would answer (the stance reader and the build: precomputed answers; the
  publishes, the timer and the logger's level check: no-ops), i.e. the callback's own
  Python;
- each of those calls alone on a stance of its own: ``read_stance`` (the intake: twin
  filter, message, contact frames, in C), ``build`` (the model's one C call and the
  Python frame around it: methods/direct.frames_builder's), ``polygon_bytes`` (the
  polygon's message), ``publish_stance`` and ``publish_polygon`` (rcl, Fast DDS),
  ``timer`` (rclpy's reset then cancel of the outputs' timer), ``logger_check`` (rcutils:
  is debug on), and ``clock`` (the two clock reads alone).

Each part alone is the first thing after a pause, so it pays the cold start the callback
pays once (``clock`` shows its floor); the parts add up to more than ``callback``.
Prints one line of JSON. Set ROS_DOMAIN_ID / ROS_AUTOMATIC_DISCOVERY_RANGE and run it in a
network namespace of its own (it creates two nodes and publishes).
"""
from __future__ import annotations

import json
import os
import sys
import time

import numpy as np
import rclpy

from robust_equilibrium_ros.examples import biped_stance
from robust_equilibrium_ros.ros import cdr, engine as engine_module, node as node_module
from robust_equilibrium_ros.ros import stance_reader
from robust_equilibrium_ros.ros.conversions import contact_poses
from robust_equilibrium_ros.ros.node import EquilibriumNode, polygon_bytes

KINDS = ("callback", "python", "read_stance", "build", "polygon_bytes", "publish_stance",
         "publish_polygon", "timer", "logger_check", "clock")


class _Quiet:
    """A publisher and a timer that do nothing (the ``python`` kind's node)."""

    def publish(self, data) -> None:
        pass

    def reset(self) -> None:
        pass

    def cancel(self) -> None:
        pass


def messages(count: int) -> list[bytes]:
    rng = np.random.default_rng(7)
    out = []
    for index in range(count):
        points, normals, tangents = biped_stance(step_length=rng.uniform(-0.3, 0.3),
                                                 stance_width=rng.uniform(0.15, 0.35))
        out.append(cdr.encode_pose_array(cdr.Header(index + 1, 0, "world"),
                                         contact_poses(points, normals, tangents)))
    return out


def stages(method: str = "pp", per_kind: int = 150, pause: float = 0.005) -> dict:
    rclpy.init(args=["--ros-args", "-p", f"method:={method}", "-p", "cache_size:=4000"])
    real = EquilibriumNode(namespace="/real")
    quiet = EquilibriumNode(namespace="/quiet")
    data = messages(per_kind * len(KINDS))
    # what the C calls answer, precomputed on a separate table (the python kind's stubs)
    recipe = real.engine
    recipe._new_recipe()
    _, _, build, arguments = recipe._recipe_value
    reads, models, seen = {}, {}, {}
    for message in data:
        read = stance_reader.read_stance(message, None, seen, "contacts", 0.0, 2.0, 64)
        reads[message] = read
        models[read[6]] = build(read[6], len(read[5]) >> 7, *arguments)
    real_read, real_polygon_values = engine_module.read_stance, node_module.polygon_stamped_values
    quiet._stances = quiet._polygons = quiet._stance_outputs = _Quiet()
    quiet._enabled_for = lambda severity: False
    quiet_engine = quiet.engine
    quiet_engine._new_recipe()
    parameters, one_call, _, _ = quiet_engine._recipe_value
    quiet_engine._recipe_value = (parameters, one_call,
                                  lambda frames, k: models[frames], ())
    stance = recipe.on_contacts(data[0], "contacts")
    polygon = stance.model.support_polygon()
    polygon_message = polygon_bytes(polygon, stance)
    times: dict[str, list[int]] = {kind: [] for kind in KINDS}
    clock = time.thread_time_ns
    name = real._rcutils_name
    is_enabled_for = node_module._IS_ENABLED_FOR
    own_seen: dict = {}
    try:
        for index, message in enumerate(data[1:], 1):
            kind = KINDS[index % len(KINDS)]
            read = reads[message]
            if kind == "python":
                engine_module.read_stance = lambda data, *args: reads[data]
                node_module.polygon_stamped_values = lambda *args: b""
            time.sleep(pause)
            started = clock()
            if kind == "callback":
                real._on_contacts(message, "contacts")
                real._flush_stance()
            elif kind == "python":
                quiet._on_contacts(message, "contacts")
                quiet._flush_stance()
            elif kind == "read_stance":
                real_read(message, None, own_seen, "contacts", float(index), 2.0, 64)
            elif kind == "build":
                build(read[6], len(read[5]) >> 7, *arguments)
            elif kind == "polygon_bytes":
                polygon_bytes(polygon, stance)
            elif kind == "publish_stance":
                real._stances.publish(message)
            elif kind == "publish_polygon":
                real._polygons.publish(polygon_message)
            elif kind == "timer":
                real._stance_outputs.reset()
                real._stance_outputs.cancel()
            elif kind == "logger_check":
                is_enabled_for(name, 10)
            times[kind].append(clock() - started)
            engine_module.read_stance = real_read
            node_module.polygon_stamped_values = real_polygon_values
        assert real.engine.stance.model is not None, real.engine.stance.reason
        assert quiet.engine.stance.model is not None, quiet.engine.stance.reason
    finally:
        engine_module.read_stance = real_read
        node_module.polygon_stamped_values = real_polygon_values
        real.destroy_node()
        quiet.destroy_node()
        rclpy.try_shutdown()
    skip = per_kind // 10  # the first ones warm the interpreter's caches
    return {"method": method, "stances_per_kind": per_kind - 1 - skip, "pause_s": pause,
            "load_avg_1min": round(os.getloadavg()[0], 2),
            **{f"{kind}_cpu_us_p50": round(float(np.median(values[skip:])) / 1e3, 1)
               for kind, values in times.items()}}


if __name__ == "__main__":
    print(json.dumps(stages(sys.argv[1] if len(sys.argv) > 1 else "pp",
                            pause=float(sys.argv[2]) if len(sys.argv) > 2 else 0.005)))
