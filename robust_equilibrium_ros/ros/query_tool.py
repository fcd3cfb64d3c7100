"""``equilibrium_query``: ask the running equilibrium node from a terminal, readably.

    equilibrium_query 0,0 0.05,0.1,0.9 0.3,0      # one line per CoM: yes/no, margin, status
    equilibrium_query --json 0,0                  # a JSON list, for scripts
    equilibrium_query --stance config/biped_stance.yaml 0,0 --plot stance.png
    equilibrium_query --stance config/biped_stance.yaml --latch   # hold it (latched)
    equilibrium_query --watch                     # every result on ~/result, whoever asked
    equilibrium_query --node /robot1/robust_equilibrium 0,0
    equilibrium_query --accel 1.0,0,0 0.05,0,0.9 0.1,0,0.9 --plot a.png   # dynamic
    equilibrium_query --trajectory config/com_trajectory.yaml             # CoMs with accelerations

CoMs are ``X,Y`` or ``X,Y,Z`` [m] in the stance's frame (by default the frame of the node's
latched support polygon, else ``world``; ``--frame`` sets it). ``--stance`` publishes a
stance file (reliable, transient local, as the node expects) before asking; ``--latch``
keeps that publisher up, so that a node started or restarted later gets the stance.
``--plot`` draws the contacts of the stance the node answers on (its ``~/stance``).
With ``--accel AX,AY,AZ`` [m/s^2] (one acceleration for every CoM) or ``--trajectory
FILE.yaml`` (points with ``com`` and ``acc``, see trajectory_file.py) the CoMs go to
``~/query_trajectory`` (dynamic equilibrium; the height matters there); ``--plot`` then
also draws the region of CoMs at the first CoM's height that balance the ``--accel``
acceleration, computed here with the node's parameters.
Exit codes: 0 answered (``--watch``, ``--latch``: also when stopped by Ctrl-C or
SIGTERM); 1 no node answered within ``--timeout`` or the node refused the stance;
2 bad command line; 3 the node has no stance (publish one on ``~/contacts``);
130 / 143 interrupted by SIGINT / SIGTERM before the answer.
"""
from __future__ import annotations

import argparse
import json
import math
import queue
import re
import signal
import sys
import time

import numpy as np
import rclpy
from geometry_msgs.msg import PoseArray

from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python

from . import cdr
from .client import (NODE_NAME, EquilibriumClient, latched_qos, result_text,
                     spin_in_background, stance_name, status_name)
from .conversions import contact_poses
from .engine import EquilibriumEngine, Status
from .params import SPECS, NodeConfig
from .stance_file import StanceSpec, load_stance
from .trajectory_file import TrajectorySpec, load_trajectory

EXIT_OK, EXIT_NO_ANSWER, EXIT_USAGE, EXIT_NO_STANCE = 0, 1, 2, 3
EXIT_SIGNAL_BASE = 128  # interrupted: 128 + the signal number, as shells report it


class Interrupted(Exception):
    """SIGINT or SIGTERM arrived (raised in the main thread by the signal handler)."""

    def __init__(self, signum: int):
        super().__init__(signal.Signals(signum).name)
        self.signum = signum


def _interrupt(signum, frame):
    raise Interrupted(signum)


def _finite(value) -> float | None:
    """A float for JSON: NaN and inf are not JSON, they become null."""
    value = float(value)
    return value if math.isfinite(value) else None


def parse_com(text: str) -> tuple[float, float, float]:
    """``"X,Y"`` or ``"X,Y,Z"`` [m] -> (x, y, z); z defaults to 0 (it plays no role)."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) not in (2, 3):
        raise argparse.ArgumentTypeError(f"{text!r}: a CoM is X,Y or X,Y,Z in metres")
    return (values[0], values[1], values[2] if len(values) == 3 else 0.0)


def parse_acceleration(text: str) -> tuple[float, float, float]:
    """``"AX,AY,AZ"`` [m/s^2] -> (ax, ay, az), finite."""
    try:
        values = [float(v) for v in text.split(",")]
    except ValueError:
        values = []
    if len(values) != 3 or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(f"{text!r}: an acceleration is AX,AY,AZ in m/s^2")
    return values[0], values[1], values[2]


_COM_TOKEN = re.compile(r"^[-+]?(\d|\.\d|nan|inf)[^,]*(,[^,]+){1,2}$", re.IGNORECASE)


def coms_last(argv: list[str]) -> list[str]:
    """The arguments with every CoM moved, in order, behind ``--``: argparse would take
    ``-0.1,0`` for an option."""
    if "--" in argv:
        return argv
    # the value of --accel looks like a CoM: it stays behind its option
    is_com = [bool(_COM_TOKEN.match(a)) and (i == 0 or argv[i - 1] != "--accel")
              for i, a in enumerate(argv)]
    coms = [a for a, com in zip(argv, is_com) if com]
    return [a for a, com in zip(argv, is_com) if not com] + (["--"] + coms if coms else [])


def node_path(name: str) -> str:
    """``robust_equilibrium`` or ``/robot1/robust_equilibrium`` -> an absolute name."""
    return name if name.startswith("/") else "/" + name


def points_as_dicts(cloud: cdr.ResultCloud, forces: list | None = None) -> list[dict]:
    """The result points as JSON-ready objects (NaN/inf coordinates and margins -> null);
    with ``forces`` (one (k, 3) array [N] or None per point) each has ``forces``: a list
    of [fx, fy, fz] per contact, or null when the CoM is not in equilibrium."""
    rows = [{"x": _finite(p["x"]), "y": _finite(p["y"]), "z": _finite(p["z"]),
             "equilibrium": bool(p["equilibrium"]),
             "margin": _finite(p["margin"]),
             "status": int(p["status"]), "status_name": status_name(p["status"]),
             "stance_sec": int(p["stance_sec"]), "stance_nanosec": int(p["stance_nanosec"])}
            for p in cloud.points]
    if forces is not None:
        for row, force in zip(rows, forces):
            row["forces"] = None if force is None else [[float(v) for v in f] for f in force]
    return rows


def node_config(client, timeout: float) -> NodeConfig:
    """The node's parameters (its get_parameters service) as a NodeConfig."""
    names = [spec.name for spec in SPECS]
    service = client.create_client(GetParameters, f"{client.server}/get_parameters")
    try:
        if not service.wait_for_service(timeout_sec=timeout):
            raise TimeoutError(f"{client.server}/get_parameters not available")
        future = service.call_async(GetParameters.Request(names=names))
        deadline = time.monotonic() + timeout
        while not future.done():
            if time.monotonic() > deadline:
                raise TimeoutError(f"{client.server}/get_parameters did not answer")
            time.sleep(0.005)
        values = {name: parameter_value_to_python(value)
                  for name, value in zip(names, future.result().values)}
    finally:
        client.destroy_client(service)
    return NodeConfig(**{name: value for name, value in values.items() if value is not None})


def contact_forces(client, cloud: cdr.ResultCloud, timeout: float,
                   accelerations: np.ndarray | None = None) -> list | None:
    """``--forces``: per result point, the (k, 3) contact forces [N] of a CoM in
    equilibrium (None otherwise), from the core with the node's parameters on the stance
    that answered (its ~/stance), with each point's acceleration [m/s^2] when given (a
    trajectory); None when that stance or the parameters are unknown."""
    points = cloud.points
    if not len(points) or not points["equilibrium"].any():
        return [None] * len(points)
    stamp = cdr.Header(int(points["stance_sec"][0]), int(points["stance_nanosec"][0]), "")
    stance = client.wait_stance(stamp, timeout)
    if stance is None:
        return None
    engine = EquilibriumEngine(node_config(client, timeout))
    engine.on_contacts(cdr.encode_pose_array(stance.header, stance.poses))
    if engine.stance is None or engine.stance.model is None:
        return None
    model = engine.stance.model
    return [model.contact_forces(np.array([p["x"], p["y"], p["z"]]),
                                 None if accelerations is None else accelerations[index])
            if p["equilibrium"] and p["status"] == Status.ANSWERED else None
            for index, p in enumerate(points)]


def to_json(value) -> str:
    """Strict JSON (``allow_nan=False``: a NaN that slipped through is a bug, not output)."""
    return json.dumps(value, allow_nan=False)


class QueryClient(EquilibriumClient):
    """The demo's client, plus a queue of every result (``--watch``) and the stances the
    node answers on, from its ``~/stance`` (for ``--plot``)."""

    def __init__(self, name: str, server: str, frame_id: str, watch: bool):
        super().__init__(name, server=server, frame_id=frame_id)
        self.server = server
        self.watched: queue.Queue[cdr.ResultCloud] | None = queue.Queue() if watch else None
        self._stances: list[cdr.PoseArrayView] = []
        self.create_subscription(PoseArray, f"{server}/stance", self._on_stance,
                                 latched_qos(), raw=True)

    def _on_result(self, data: bytes) -> None:
        if self.watched is None:
            super()._on_result(data)
            return
        try:
            self.watched.put(cdr.decode_result_cloud(data))
        except cdr.CdrError as error:  # another publisher's cloud on the topic
            print(f"(a result that is not the node's layout: {error})", file=sys.stderr)

    def _on_stance(self, data: bytes) -> None:
        try:
            stance = cdr.decode_pose_array(data)
        except cdr.CdrError:
            return
        with self._arrived:
            self._stances.append(stance)
            del self._stances[:-16]
            self._arrived.notify_all()

    def wait_stance(self, stamp: cdr.Header | None, timeout: float) -> cdr.PoseArrayView | None:
        """The node's ~/stance with ``stamp``'s stamp (None: the latest one), waiting up
        to ``timeout`` [s]; None if it did not come."""
        deadline = time.monotonic() + timeout
        with self._arrived:
            while True:
                matching = [s for s in self._stances if stamp is None or (
                    s.header.sec, s.header.nanosec) == (stamp.sec, stamp.nanosec)]
                if matching:
                    return matching[-1]
                remaining = deadline - time.monotonic()
                if remaining <= 0:
                    return None
                self._arrived.wait(remaining)


def build_parser() -> argparse.ArgumentParser:
    """The command line, one argument group per concern (a new mode gets its options in
    the "what to do" group and its step in :func:`run`)."""
    parser = argparse.ArgumentParser(
        prog="equilibrium_query", formatter_class=argparse.RawDescriptionHelpFormatter,
        description="Ask the robust_equilibrium node whether CoMs are in static "
                    "equilibrium on its current stance.", epilog=__doc__.split("\n\n")[1])
    parser.add_argument("coms", nargs="*", type=parse_com, metavar="X,Y[,Z]",
                        help="CoM positions [m] in the stance's frame")
    node = parser.add_argument_group("the node")
    node.add_argument("--node", default="/" + NODE_NAME, type=node_path,
                      help="the node's name with its namespace (default: %(default)s)")
    node.add_argument("--timeout", type=float, default=5.0, metavar="SECONDS",
                      help="how long to wait for the node (default: %(default)s)")
    stance = parser.add_argument_group("the stance")
    stance.add_argument("--stance", metavar="FILE.yaml",
                        help="publish this stance first (see config/biped_stance.yaml)")
    stance.add_argument("--latch", action="store_true",
                        help="with --stance: keep publishing it (transient local) until "
                             "Ctrl-C, so that a node (re)started later gets it")
    stance.add_argument("--frame", default=None,
                        help="frame of the CoMs (default: the stance's frame)")
    todo = parser.add_argument_group("what to do")
    todo.add_argument("--forces", action="store_true",
                      help="also print the contact forces [N] of each CoM in equilibrium "
                           "(minimum sum of squares, computed here with the node's "
                           "parameters on the stance that answered; in --json: 'forces')")
    todo.add_argument("--json", action="store_true",
                      help="print strict JSON: a list of {x, y, z, equilibrium, margin, "
                           "status, ...} (NaN and inf as null)")
    todo.add_argument("--watch", action="store_true",
                      help="print every result on ~/result until Ctrl-C")
    todo.add_argument("--count", type=int, default=0, metavar="N",
                      help="with --watch: stop after N results")
    todo.add_argument("--plot", metavar="FILE.png",
                      help="draw the support polygon, the contacts and the CoMs")
    todo.add_argument("--accel", type=parse_acceleration, metavar="AX,AY,AZ",
                      help="one CoM acceleration [m/s^2] for every CoM: dynamic "
                           "equilibrium on ~/query_trajectory")
    todo.add_argument("--trajectory", metavar="FILE.yaml",
                      help="CoMs with accelerations from a file (points: com, acc) on "
                           "~/query_trajectory")
    return parser


def main(args=None) -> int:
    """Console script ``equilibrium_query``."""
    parser = build_parser()
    argv = sys.argv[1:] if args is None else list(args)
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []
    options = parser.parse_args(coms_last(argv[:len(argv) - len(ros_args)]))
    if options.accel is not None and not options.coms:
        parser.error("--accel needs CoMs (X,Y,Z) to apply to")
    if not (options.coms or options.stance or options.watch or options.trajectory):
        parser.error("give CoMs (X,Y[,Z]), --trajectory FILE.yaml, --stance FILE.yaml or "
                     "--watch")
    if options.trajectory and options.coms:
        parser.error("give CoMs or --trajectory FILE.yaml, not both")
    if options.latch and not options.stance:
        parser.error("--latch keeps a stance published: give --stance FILE.yaml")
    if options.plot and not _have_matplotlib():
        print("equilibrium_query: --plot needs matplotlib (pip install matplotlib)",
              file=sys.stderr)
        return EXIT_USAGE
    try:
        stance = load_stance(options.stance) if options.stance else None
        options.trajectory_spec = (load_trajectory(options.trajectory)
                                   if options.trajectory else None)
    except ValueError as error:
        print(f"equilibrium_query: {error}", file=sys.stderr)
        return EXIT_USAGE
    # Ctrl-C and SIGTERM raise Interrupted wherever the main thread waits; rclpy's own
    # handlers would only shut its context down and leave a wait hanging (--watch).
    for number in (signal.SIGINT, signal.SIGTERM):
        signal.signal(number, _interrupt)
    client = spinner = executor = None
    try:
        rclpy.init(args=["equilibrium_query"] + ros_args,
                   signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
        client = QueryClient(f"equilibrium_query_{time.time_ns() % 10**9}", options.node,
                             options.frame or (stance.frame_id if stance else None)
                             or _trajectory_frame(options) or "world",
                             options.watch)
        executor, spinner = spin_in_background(client)
        return run(client, options, stance)
    except Interrupted as interrupt:
        if options.watch or options.latch:  # that is how those modes end
            return EXIT_OK
        print(f"equilibrium_query: interrupted ({interrupt})", file=sys.stderr)
        return EXIT_SIGNAL_BASE + interrupt.signum
    except TimeoutError as error:
        print(f"equilibrium_query: {error}", file=sys.stderr)
        return EXIT_NO_ANSWER
    finally:
        for number in (signal.SIGINT, signal.SIGTERM):  # the clean-up is not interrupted
            signal.signal(number, signal.SIG_IGN)
        rclpy.try_shutdown()  # wakes the spinning executor
        if spinner is not None:
            spinner.join(timeout=2.0)
        if executor is not None:
            executor.shutdown(timeout_sec=0.5)
        if client is not None:
            client.destroy_node()


def run(client: QueryClient, options, stance: StanceSpec | None) -> int:
    """What the options ask for, in order: stance, query, plot, watch, latch. Each step
    returns an exit code to stop with, or None to go on."""
    try:
        client.wait_for_server(options.timeout)
    except TimeoutError:
        raise TimeoutError(
            f"no node {options.node} answered within {options.timeout:g} s. Is "
            "equilibrium_node running on this ROS_DOMAIN_ID? A renamed or namespaced "
            "node needs --node /namespace/name.") from None
    publish_stance(client, options, stance)
    cloud = None
    spec: TrajectorySpec | None = getattr(options, "trajectory_spec", None)
    if options.coms or stance is not None or spec is not None:
        cloud, code = ask(client, options, stance)
        if code is not None:
            return code
    if options.plot:  # the stance probe is not drawn: only the CoMs asked about
        shown = cloud if (options.coms or spec is not None) else None
        plot(options.plot, client, shown, stance, options.timeout,
             getattr(options, "accel", None), options.node)
    if options.watch:
        watch(client, options.json, options.count)
    if options.latch:
        latch(options, stance)
    return EXIT_OK


def publish_stance(client: QueryClient, options, stance: StanceSpec | None) -> None:
    """``--stance``: publish it and wait for its polygon; else take the node's frame."""
    if stance is not None:
        stamp = client.stamp()
        header = client.publish_stance_poses(
            contact_poses(stance.points, stance.normals, stance.tangents),
            cdr.Header(stamp.sec, stamp.nanosec, stance.frame_id))
        client.wait_polygon(header, options.timeout)
        if not options.json:
            print(f"stance {stance_name(header.sec, header.nanosec)}: "
                  f"{len(stance.points)} contacts in frame {stance.frame_id!r} published",
                  flush=True)
    elif options.frame is None:  # ask in the frame of the stance the node has
        polygon = client.latest_polygon(timeout=min(0.5, options.timeout))
        if polygon is not None and polygon.header.frame_id:
            client.frame_id = polygon.header.frame_id


def ask(client: QueryClient, options, stance: StanceSpec | None):
    """The CoMs (or, with only ``--stance``, one probe) asked and printed.

    Returns (the result cloud, an exit code to stop with or None)."""
    spec: TrajectorySpec | None = getattr(options, "trajectory_spec", None)
    acceleration = getattr(options, "accel", None)
    accelerations = None
    if spec is not None:       # CoMs with accelerations: ~/query_trajectory
        accelerations = spec.accelerations
        cloud = client.wait_result(client.send_trajectory(spec.coms, spec.accelerations),
                                   options.timeout)
    elif options.coms and acceleration is not None:
        coms = np.array(options.coms, dtype=float)
        accelerations = np.tile(acceleration, (len(coms), 1))
        cloud = client.wait_result(client.send_trajectory(coms, accelerations),
                                   options.timeout)
    else:
        coms = np.array(options.coms or [_probe(stance)], dtype=float)
        cloud = client.query(coms, options.timeout)
    if options.coms or spec is not None:
        forces = (contact_forces(client, cloud, options.timeout, accelerations)
                  if options.forces else None)
        if options.forces and forces is None:
            print("equilibrium_query: --forces: the answering stance or the node's "
                  "parameters did not arrive; no forces", file=sys.stderr)
        print(to_json(points_as_dicts(cloud, forces)) if options.json
              else result_text(cloud, forces), flush=True)
    statuses = set(cloud.points["status"].tolist())
    if statuses == {Status.NO_STANCE}:
        print(f"equilibrium_query: the node has no stance yet (status 2). Publish one on "
              f"{options.node}/contacts, e.g. equilibrium_query --stance "
              "config/biped_stance.yaml, or from your controller (geometry_msgs/PoseArray, "
              "reliable, transient local)", file=sys.stderr)
        return cloud, EXIT_NO_STANCE
    refused = {Status.STANCE_INVALID, Status.INTERNAL_ERROR} & statuses
    if stance is not None and refused:
        print("equilibrium_query: the node refused this stance (status "
              f"{status_name(min(refused))}); its log says why", file=sys.stderr)
        return cloud, EXIT_NO_ANSWER
    return cloud, None


def _trajectory_frame(options) -> str | None:
    spec = getattr(options, "trajectory_spec", None)
    return spec.frame_id if spec is not None else None


def dynamic_region(client: QueryClient, server: str, contacts_poses: np.ndarray,
                   acceleration, height: float, timeout: float):
    """The CoMs at ``height`` [m] that balance ``acceleration`` [m/s^2] on the answering
    stance, computed here with the node's own parameters (its GetParameters service) and
    the core; pp when the node's method answers static equilibrium only. None when the
    node's parameters cannot be had."""
    from dataclasses import replace

    from rcl_interfaces.srv import GetParameters
    from rclpy.parameter import parameter_value_to_python

    from ..contacts import ContactSet
    from ..methods import METHODS, build_model
    from .conversions import contact_frames
    from .params import MODEL_PARAMETERS, NodeConfig

    service = client.create_client(GetParameters, f"{server}/get_parameters")
    try:
        if not service.wait_for_service(timeout_sec=timeout):
            return None
        names = sorted(MODEL_PARAMETERS)
        future = service.call_async(GetParameters.Request(names=names))
        deadline = time.monotonic() + timeout
        while not future.done() and time.monotonic() < deadline:
            time.sleep(0.01)
        if not future.done() or future.result() is None:
            return None
        values = {name: parameter_value_to_python(value)
                  for name, value in zip(names, future.result().values)}
    finally:
        client.destroy_client(service)
    config = NodeConfig(**values)
    settings = config.model_settings
    if not getattr(METHODS.get(settings.method), "answers_accelerations", False):
        settings = replace(settings, method="pp")
    points, normals, tangents = contact_frames(contacts_poses)
    stance = ContactSet(points, normals, config.friction_coefficient, config.mass, tangents,
                        config.gravity)
    return build_model(stance, settings).support_polygon(acceleration=acceleration,
                                                         height=height)


def _probe(stance: StanceSpec) -> tuple[float, float, float]:
    """One CoM above the contacts' centroid: its status says whether the stance is used."""
    centre = stance.points.mean(axis=0)
    return float(centre[0]), float(centre[1]), float(centre[2]) + 0.9


def watch(client: QueryClient, as_json: bool, count: int) -> None:
    """Print results as they arrive (``count`` of them, or until Ctrl-C / SIGTERM)."""
    seen = 0
    while not count or seen < count:
        try:
            cloud = client.watched.get(timeout=0.2)
        except queue.Empty:
            continue
        seen += 1
        if as_json:
            print(to_json({"stamp": [cloud.header.sec, cloud.header.nanosec],
                           "frame_id": cloud.header.frame_id,
                           "points": points_as_dicts(cloud)}), flush=True)
        else:
            print(result_text(cloud) + "\n", flush=True)


def latch(options, stance: StanceSpec) -> None:
    """``--latch``: hold the stance publisher (its sample stays latched) until stopped."""
    if not options.json:
        print(f"holding the stance on {options.node}/contacts (transient local); Ctrl-C "
              "to stop", flush=True)
    while True:
        time.sleep(0.2)


def _have_matplotlib() -> bool:
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return False
    return True


def plot(path: str, client: QueryClient, cloud: cdr.ResultCloud | None,
         stance: StanceSpec | None, timeout: float, acceleration=None,
         server: str = "/" + NODE_NAME) -> None:
    """Draw the support polygon of the answering stance, its contacts and the CoMs
    coloured by verdict, top view, to ``path`` (PNG); with an ``acceleration``, also the
    region of CoMs at the first CoM's height that balance it."""
    import matplotlib
    matplotlib.use("Agg")  # files only: no display needed
    import matplotlib.pyplot as plt

    polygon = None
    if cloud is not None and len(cloud.points):
        answering = cdr.Header(int(cloud.points["stance_sec"][0]),
                               int(cloud.points["stance_nanosec"][0]))
        try:
            polygon = client.wait_polygon(answering, min(timeout, 2.0))
        except TimeoutError:
            polygon = None
    else:
        polygon = client.latest_polygon(min(timeout, 1.0))
    # the contacts of the stance that answered, as the node republishes it on ~/stance
    answering_stamp = (cdr.Header(int(cloud.points["stance_sec"][0]),
                                  int(cloud.points["stance_nanosec"][0]))
                       if cloud is not None and len(cloud.points) else None)
    if answering_stamp is None and polygon is not None:
        answering_stamp = cdr.Header(polygon.header.stamp.sec, polygon.header.stamp.nanosec)
    node_stance = client.wait_stance(answering_stamp, min(timeout, 2.0))
    if node_stance is not None:
        contacts = node_stance.positions
    elif stance is not None:
        contacts = stance.points
    else:
        contacts = np.zeros((0, 3))
    figure, axes = plt.subplots(figsize=(6, 6))
    region_note = _draw_dynamic_region(axes, client, server, cloud, stance, node_stance,
                                       acceleration, timeout)
    if polygon is not None and polygon.polygon.points:
        xy = np.array([[p.x, p.y] for p in polygon.polygon.points])
        axes.fill(xy[:, 0], xy[:, 1], color="tab:blue", alpha=0.2,
                  label="support polygon (static)" if region_note else "support polygon")
        axes.plot(*np.vstack([xy, xy[:1]]).T, color="tab:blue")
    if len(contacts):
        axes.plot(contacts[:, 0], contacts[:, 1], "kx", label="contacts")
    if cloud is not None and len(cloud.points):
        points = cloud.points
        answered = points["status"] == Status.ANSWERED
        drawable = np.isfinite(points["x"]) & np.isfinite(points["y"])
        for mask, colour, label in (
                (answered & (points["equilibrium"] == 1), "tab:green", "in equilibrium"),
                (answered & (points["equilibrium"] == 0), "tab:red", "not in equilibrium"),
                (~answered & drawable, "tab:gray", "not answered")):
            if mask.any():
                axes.scatter(points["x"][mask], points["y"][mask], c=colour, label=label,
                             zorder=3)
    title = "support polygon: none received"
    if polygon is not None:
        title = (f"stance {stance_name(polygon.header.stamp.sec, polygon.header.stamp.nanosec)}"
                 f" ({polygon.header.frame_id})")
    axes.set_title(title + region_note, fontsize="small" if region_note else None)
    axes.set_xlabel("x [m]")
    axes.set_ylabel("y [m]")
    axes.set_aspect("equal", adjustable="datalim")
    axes.grid(True, alpha=0.3)
    if axes.get_legend_handles_labels()[0]:
        axes.legend(loc="best", fontsize="small")
    figure.savefig(path, dpi=100, bbox_inches="tight")
    plt.close(figure)
    drawn = [f"support polygon of {title.split(' (')[0]}" if polygon is not None
             else "no support polygon",
             f"{len(contacts)} contacts" + (" (the node's ~/stance)" if node_stance is not None
                                            else " (the stance file)" if len(contacts) else ""),
             f"{len(cloud.points) if cloud is not None else 0} CoM(s)"]
    print(f"plot: {path}: {', '.join(drawn)}", file=sys.stderr)



def _draw_dynamic_region(axes, client, server, cloud, stance, node_stance, acceleration,
                         timeout) -> str:
    """With a non-zero ``acceleration``: fill the region of CoMs at the first CoM's height
    that balance it (dynamic_region); returns the title's note ('' without one)."""
    if acceleration is None or not any(acceleration) or cloud is None or not len(
            cloud.points):
        return ""
    poses = (node_stance.poses if node_stance is not None else
             contact_poses(stance.points, stance.normals, stance.tangents)
             if stance is not None else None)
    height = float(cloud.points["z"][0])
    region = None
    if poses is not None and math.isfinite(height):
        try:
            region = dynamic_region(client, server, poses, acceleration, height,
                                    min(timeout, 2.0))
        except Exception as error:  # noqa: BLE001 - a plot must still be written
            print(f"(no dynamic region: {type(error).__name__}: {error})", file=sys.stderr)
    note = f"; a = ({', '.join(f'{v:g}' for v in acceleration)}) m/s², z = {height:g} m"
    if region is not None and region.empty:
        return note + ": no CoM balances it"
    if region is not None and region.vertices.shape[0]:
        xy = region.vertices
        axes.fill(xy[:, 0], xy[:, 1], color="tab:orange", alpha=0.25,
                  label="region for the acceleration")
        axes.plot(*np.vstack([xy, xy[:1]]).T, color="tab:orange")
    return note


if __name__ == "__main__":
    sys.exit(main())
