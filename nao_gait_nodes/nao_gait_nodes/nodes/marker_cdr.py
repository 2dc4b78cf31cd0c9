"""The ``/gait/markers`` MarkerArray (viz.plan_shapes) and its wire bytes without building it.

:func:`marker_array` builds the message (the gait node's reference form, as it always did).
:func:`markers_to_cdr` writes the same bytes from a :class:`plan_cdr.MarkedTemplate` per shape
layout (which shapes, their ids, colours and point counts), made once from a real
:func:`marker_array` message: only the points, box poses, sizes and stamps change from plan to
plan (issue 11: building and converting the MarkerArray took about a third of the gait
node's CPU). tests/test_plan_cdr.py compares both against rclpy's serialization.
"""
from __future__ import annotations

import math
from typing import Dict, List

from nao_gait_nodes.nodes import trajectory_codec as tc
from nao_gait_nodes.nodes.plan_cdr import MarkedTemplate

#: Most shape layouts kept (a walk has a handful: the count of distinct planned sole poses
#: varies); beyond that the cache starts again (an assumption: a bound, not a tuning).
TEMPLATES_MAX = 64
_TEMPLATES: Dict[tuple, MarkedTemplate] = {}


def marker_array(shapes: List[dict], stamp):
    """The shapes of ``viz.plan_shapes`` as a visualization_msgs/MarkerArray stamped ``stamp``
    (builtin_interfaces/Time): a DELETEALL first, then line strips and sole boxes."""
    from geometry_msgs.msg import Point
    from visualization_msgs.msg import Marker, MarkerArray
    arr = MarkerArray(markers=[Marker(action=Marker.DELETEALL)])
    for sh in shapes:
        m = Marker(ns=sh["ns"], id=sh.get("id", 0), action=Marker.ADD)
        m.header.frame_id, m.header.stamp = "world", stamp
        m.color.r, m.color.g, m.color.b, m.color.a = sh["color"]
        m.pose.orientation.w = 1.0
        if sh["kind"] == "line":
            m.type, m.scale.x = Marker.LINE_STRIP, 0.004
            m.points = [Point(x=float(x), y=float(y), z=float(z)) for x, y, z in sh["points"]]
        else:
            m.type = Marker.CUBE
            m.pose.position.x, m.pose.position.y, m.pose.position.z = sh["xyz"]
            m.pose.orientation.z, m.pose.orientation.w = math.sin(sh["yaw"] / 2), math.cos(sh["yaw"] / 2)
            m.scale.x, m.scale.y, m.scale.z = sh["size"]
        arr.markers.append(m)
    return arr


def _layout(shapes) -> tuple:
    return tuple((sh["ns"], sh["kind"], sh.get("id", 0), tuple(sh["color"]),
                  len(sh["points"]) if sh["kind"] == "line" else 0) for sh in shapes)


def _template(shapes) -> MarkedTemplate:
    from builtin_interfaces.msg import Time
    arr = marker_array(shapes, Time())
    fields, times = [], []
    for m, sh in zip(arr.markers[1:], shapes):
        m.header.stamp = Time()          # one object per marker (marker_array shares one)
        times.append(m.header.stamp)
        if sh["kind"] == "line":
            fields += [(p, a) for p in m.points for a in "xyz"]
        else:
            fields += [(m.pose.position, a) for a in "xyz"] + [(m.pose.orientation, "z"), (m.pose.orientation, "w")]
            fields += [(m.scale, a) for a in "xyz"]
    return MarkedTemplate(arr, fields, times)


def markers_to_cdr(shapes: List[dict], t_s: float) -> bytes:
    """The wire bytes of ``marker_array(shapes, trajectory_codec.time_msg(t_s))``."""
    key = _layout(shapes)
    t = _TEMPLATES.get(key)
    if t is None:
        if len(_TEMPLATES) >= TEMPLATES_MAX:
            _TEMPLATES.clear()
        t = _TEMPLATES[key] = _template(shapes)
    values: List[float] = []
    for sh in shapes:
        if sh["kind"] == "line":
            values += [float(v) for p in sh["points"] for v in p]
        else:
            x, y, z = sh["xyz"]
            sx, sy, sz = sh["size"]
            values += [float(x), float(y), float(z), math.sin(sh["yaw"] / 2), math.cos(sh["yaw"] / 2),
                       float(sx), float(sy), float(sz)]
    st = tc.time_msg(t_s)
    return t.bytes(values, [(st.sec, st.nanosec)] * len(shapes))
