"""RViz markers of the node's state (``~/markers``, opt-in with the ``markers`` parameter).

One ``visualization_msgs/MarkerArray`` with three markers, each replaced in place (fixed
namespace and id):

- ``support_polygon``: the polygon as a closed line strip at the lowest contact's height;
- ``coms``: the last query's CoMs as spheres, coloured by verdict and margin: red = not in
  equilibrium, yellow -> green = in equilibrium with 0 -> ``FULL_MARGIN`` m of room or more
  (green also when the method gives no margin), grey = not answered (status != 0);
- ``note``: a text saying what the polygon is (exact, an inner approximation, empty
  because the stance was refused, none for lp);
- ``contact_forces``: one arrow per contact point (ids 0..k-1), from the point along the
  minimum-norm contact force (``model.contact_forces``) of the first answered CoM of the
  last query that is in equilibrium, ``FORCE_SCALE`` m per newton; DELETE when there is
  none.
"""
from __future__ import annotations

import numpy as np
from geometry_msgs.msg import Point
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from ..polygon import SupportPolygon
from .engine import Reply

FULL_MARGIN = 0.05   # [m] margin drawn fully green
SPHERE = 0.04        # [m] CoM sphere diameter
LINE_WIDTH = 0.01    # [m]
RED = (1.0, 0.15, 0.1)
YELLOW = (1.0, 0.8, 0.0)
GREEN = (0.1, 0.8, 0.2)
GREY = (0.5, 0.5, 0.5)
BLUE = (0.2, 0.4, 1.0)
ORANGE = (1.0, 0.5, 0.0)
FORCE_SCALE = 1e-3   # [m/N]: a 54 kg robot's weight (530 N) is drawn 0.53 m long


def com_colours(reply: Reply) -> np.ndarray:
    """(n, 3) RGB in [0, 1] per CoM: by verdict, margin and status (see module doc)."""
    answer = reply.answer
    n = len(answer.status)
    room = np.nan_to_num(np.asarray(answer.margin, float), nan=FULL_MARGIN)
    t = np.clip(room / FULL_MARGIN, 0.0, 1.0)[:, None]
    colours = (1 - t) * np.array(YELLOW) + t * np.array(GREEN)
    colours[~np.asarray(answer.equilibrium, bool)] = RED
    colours[np.asarray(answer.status) != 0] = GREY
    return colours.reshape(n, 3)


def _marker(namespace: str, kind: int, frame_id: str) -> Marker:
    marker = Marker(ns=namespace, id=0, type=kind, action=Marker.ADD)
    marker.header.frame_id = frame_id  # stamp 0: RViz uses the latest transform
    marker.pose.orientation.w = 1.0
    return marker


def _rgba(rgb, alpha: float = 1.0) -> ColorRGBA:
    return ColorRGBA(r=float(rgb[0]), g=float(rgb[1]), b=float(rgb[2]), a=alpha)


def polygon_marker(polygon: SupportPolygon | None, frame_id: str, height: float) -> Marker:
    """The polygon as a closed line strip; DELETE when there is none or it is empty."""
    marker = _marker("support_polygon", Marker.LINE_STRIP, frame_id)
    if polygon is None or polygon.empty or len(polygon.vertices) < 2:
        marker.action = Marker.DELETE
        return marker
    vertices = np.vstack([polygon.vertices, polygon.vertices[:1]])
    marker.points = [Point(x=float(x), y=float(y), z=height) for x, y in vertices]
    marker.scale.x = LINE_WIDTH
    marker.color = _rgba(BLUE)
    return marker


def coms_marker(reply: Reply | None, frame_id: str) -> Marker:
    """The CoMs of the last query as a sphere list; DELETE when there is none."""
    marker = _marker("coms", Marker.SPHERE_LIST, reply.header.frame_id if reply else
                     frame_id)
    if reply is None or not len(reply.answer):
        marker.action = Marker.DELETE
        return marker
    coms = reply.query.coms
    finite = np.isfinite(coms).all(axis=1)
    colours = com_colours(reply)[finite]
    marker.points = [Point(x=float(x), y=float(y), z=float(z))
                     for x, y, z in coms[finite]]
    marker.colors = [_rgba(c) for c in colours]
    marker.scale.x = marker.scale.y = marker.scale.z = SPHERE
    marker.color = _rgba(GREY)
    return marker


def force_markers(points: np.ndarray, forces: np.ndarray | None, frame_id: str,
                  count: int | None = None) -> list[Marker]:
    """Arrows from each contact point (k, 3) [m] along its force (k, 3) [N]; ``forces``
    None gives DELETE for ids 0..count-1 (default k)."""
    arrows = []
    for index in range(len(points) if count is None else count):
        marker = _marker("contact_forces", Marker.ARROW, frame_id)
        marker.id = index
        if forces is None or index >= len(points):
            marker.action = Marker.DELETE
        else:
            start, end = points[index], points[index] + FORCE_SCALE * forces[index]
            marker.points = [Point(x=float(start[0]), y=float(start[1]), z=float(start[2])),
                             Point(x=float(end[0]), y=float(end[1]), z=float(end[2]))]
            marker.scale.x, marker.scale.y, marker.scale.z = 0.008, 0.016, 0.02
            marker.color = _rgba(ORANGE)
        arrows.append(marker)
    return arrows


def first_balanced_com(reply: Reply | None) -> np.ndarray | None:
    """The first CoM of the last query answered (status 0) and in equilibrium, or None."""
    if reply is None:
        return None
    answer = reply.answer
    chosen = np.flatnonzero((np.asarray(answer.status) == 0)
                            & np.asarray(answer.equilibrium, bool))
    return None if chosen.size == 0 else np.asarray(reply.query.coms[chosen[0]], float)


def note_marker(text: str, frame_id: str, position) -> Marker:
    """A text above ``position`` (x, y, z) [m]."""
    marker = _marker("note", Marker.TEXT_VIEW_FACING, frame_id)
    marker.pose.position.x, marker.pose.position.y, marker.pose.position.z = (
        float(position[0]), float(position[1]), float(position[2]))
    marker.scale.z = 0.05
    marker.color = _rgba((1.0, 1.0, 1.0))
    marker.text = text
    return marker


def markers(polygon: SupportPolygon | None, reply: Reply | None, note: str,
            frame_id: str, height: float, contact_points: np.ndarray | None = None,
            forces: np.ndarray | None = None) -> MarkerArray:
    """The whole array for the current state (see the module doc); ``contact_points``
    (k, 3) and ``forces`` (k, 3) or None for the contact-force arrows."""
    anchor = (0.0, 0.0)
    if polygon is not None and not polygon.empty and len(polygon.vertices):
        anchor = polygon.vertices.mean(axis=0)
    arrows = [] if contact_points is None else force_markers(contact_points, forces, frame_id)
    return MarkerArray(markers=[
        polygon_marker(polygon, frame_id, height), coms_marker(reply, frame_id),
        note_marker(note, frame_id, (anchor[0], anchor[1], height + 0.3))] + arrows)
