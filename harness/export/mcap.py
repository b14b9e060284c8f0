"""A trial as an MCAP file that Foxglove opens and plays, on the trial's own clock.

Every step is stamped with its ``hand_s`` (the hand's clock when its frame was read: simulated
time in sim, the joint controller's time on the real hand), so playback runs at the speed the
real hand would have moved. Per step (channel: schema):

* ``/joint_states/measured``, ``/joint_states/commanded``: harness.JointState (ROS joint names)
* ``/tactile/<pad>/image``: foxglove.RawImage (mono8, one pixel a cell, 4095 counts = white)
* ``/tactile/<pad>/values``: harness.PadFrame (the counts themselves)
* ``/contacts``: harness.Contacts; ``/contacts/points``: foxglove.PointCloud (x, y, z, force_n)
* ``/object/estimated_pose`` and, in sim, ``/object/true_pose``: foxglove.PoseInFrame
* ``/tf``: foxglove.FrameTransform (``harness.export.frames``); ``/trial/step``: harness.Step

Once: ``/reconstruction/points`` (foxglove.PointCloud in ``object_start``, a ``finger`` field 1
or 2) and, in sim, ``/object/contour`` (the model in ``object_true``), at the first step's time
so that they are there from the start of playback. The trial's row is the ``trial`` metadata record.
"""

from __future__ import annotations

import base64
import json
from pathlib import Path
from typing import Any

import numpy as np
from mcap.writer import Writer

from harness import __version__, sdh2
from harness.export import frames, schemas
from harness.export.trial_data import TrialExport
from harness.pads import PADS

MAX_COUNT = 4095  # 12-bit cells


class _Channels:
    """Schemas and channels registered on first use, by topic."""

    def __init__(self, writer: Writer):
        self.writer = writer
        self.schemas: dict[str, int] = {}
        self.channels: dict[str, int] = {}

    def write(self, topic: str, schema: dict, message: dict, time_ns: int) -> None:
        if topic not in self.channels:
            title = schema["title"]
            if title not in self.schemas:
                self.schemas[title] = self.writer.register_schema(title, "jsonschema", json.dumps(schema).encode())
            self.channels[topic] = self.writer.register_channel(topic, "json", self.schemas[title])
        self.writer.add_message(self.channels[topic], log_time=time_ns, publish_time=time_ns,
                                data=json.dumps(message, separators=(",", ":")).encode())


def write_mcap(data: TrialExport, path: Path) -> None:
    with open(path, "wb") as out:
        writer = Writer(out)
        writer.start(profile="", library=f"harness {__version__}")
        writer.add_metadata("trial", {k: json.dumps(v) for k, v in data.trial_row.items()})
        channels = _Channels(writer)
        if data.steps:
            _once(channels, data, _ns(data.steps[0]["hand_s"]))
        alpha0 = data.steps[0]["true_theta"] if data.has_truth else None
        for step in data.steps:
            _step(channels, step, alpha0)
        writer.finish()


def _ns(seconds: float) -> int:
    return int(round(float(seconds) * 1e9))


def _stamp(time_ns: int) -> dict:
    return {"sec": time_ns // 1_000_000_000, "nsec": time_ns % 1_000_000_000}


def _once(channels: _Channels, data: TrialExport, t: int) -> None:
    first = data.steps[0]
    _transform(channels, t, frames.PALM, frames.GRASP, frames.palm_to_grasp())
    _transform(channels, t, frames.GRASP, frames.OBJECT_START, frames.planar_pose(first["s1"], 0.0))
    if data.reconstruction is not None:
        recon = data.reconstruction
        points = np.vstack([recon.f1, recon.f2])
        finger = np.concatenate([np.full(len(recon.f1), 1.0), np.full(len(recon.f2), 2.0)])
        channels.write("/reconstruction/points", schemas.POINT_CLOUD,
                       _cloud(t, frames.OBJECT_START, points, {"finger": finger}), t)
    if data.has_truth and len(data.contour_mm):
        contour = np.asarray(data.contour_mm, dtype=float) / 1000.0
        channels.write("/object/contour", schemas.POINT_CLOUD, _cloud(t, frames.OBJECT_TRUE, contour, {}), t)


def _step(channels: _Channels, step: dict[str, Any], alpha0: float | None) -> None:
    t = _ns(step["hand_s"])
    for topic, key in (("/joint_states/measured", "q"), ("/joint_states/commanded", "q_cmd")):
        channels.write(topic, schemas.JOINT_STATE, _joints(t, step[key]), t)
    start = 0
    for pad in PADS:
        n = pad.rows * pad.cols
        cells = np.asarray(step["frame"][start:start + n], dtype=np.uint16).reshape(pad.rows, pad.cols)
        start += n
        channels.write(f"/tactile/{pad.name}/image", schemas.RAW_IMAGE, _image(t, pad.name, cells), t)
        channels.write(f"/tactile/{pad.name}/values", schemas.PAD_FRAME, _pad_values(t, pad, cells), t)
    channels.write("/contacts", schemas.CONTACTS, _contacts(t, step), t)
    surface = np.array([step["s1"], step["s2"]])
    channels.write("/contacts/points", schemas.POINT_CLOUD,
                   _cloud(t, frames.GRASP, surface, {"force_n": np.array([step["f1"], step["f2"]])}, planar=False), t)
    if step["est_origin"] is not None:  # trials stored before the estimator's origin was kept have none
        estimate = frames.planar_pose(step["est_origin"], step["alpha"])
        channels.write("/object/estimated_pose", schemas.POSE_IN_FRAME,
                       {"timestamp": _stamp(t), "frame_id": frames.GRASP, "pose": estimate}, t)
        _transform(channels, t, frames.GRASP, frames.OBJECT_ESTIMATE, estimate)
    true_alpha = None
    if alpha0 is not None:
        truth = frames.planar_pose((step["true_x"], step["true_z"]), step["true_theta"])
        channels.write("/object/true_pose", schemas.POSE_IN_FRAME,
                       {"timestamp": _stamp(t), "frame_id": frames.GRASP, "pose": truth}, t)
        _transform(channels, t, frames.GRASP, frames.OBJECT_TRUE, truth)
        true_alpha = float(np.degrees(step["true_theta"] - alpha0))
    channels.write("/trial/step", schemas.STEP, {
        "timestamp": _stamp(t), "step": int(step["i"]), "direction": int(step["direction"]), "event": step["event"],
        "hand_s": float(step["hand_s"]), "alpha_deg": float(np.degrees(step["alpha"])),
        "alpha_paper_deg": float(np.degrees(step["alpha_paper"])), "true_alpha_deg": true_alpha,
        "force_n": float(step["force"]), "d_m": float(step["d"])}, t)


def _transform(channels: _Channels, t: int, parent: str, child: str, pose: dict) -> None:
    channels.write("/tf", schemas.FRAME_TRANSFORM, {
        "timestamp": _stamp(t), "parent_frame_id": parent, "child_frame_id": child,
        "translation": pose["position"], "rotation": pose["orientation"]}, t)


def _joints(t: int, q_deg) -> dict:
    q = [float(v) for v in q_deg]
    return {"timestamp": _stamp(t), "name": list(sdh2.URDF_JOINTS), "sdh_axis": list(sdh2.AXIS_NAMES),
            "position": [float(np.radians(v)) for v in q], "position_deg": q}


def _image(t: int, pad_name: str, cells: np.ndarray) -> dict:
    grey = np.round(np.clip(cells, 0, MAX_COUNT) * (255.0 / MAX_COUNT)).astype(np.uint8)
    rows, cols = grey.shape
    return {"timestamp": _stamp(t), "frame_id": f"{pad_name}_pad", "width": cols, "height": rows,
            "encoding": "mono8", "step": cols, "data": base64.b64encode(grey.tobytes()).decode("ascii")}


def _pad_values(t: int, pad, cells: np.ndarray) -> dict:
    return {"timestamp": _stamp(t), "pad": pad.name, "rows": pad.rows, "cols": pad.cols,
            "counts": [int(v) for v in cells.ravel()], "contact_cells": int(np.count_nonzero(cells)),
            "total_counts": int(cells.sum(dtype=np.int64))}


def _contacts(t: int, step: dict) -> dict:
    def point(xz):
        return {"x_m": float(xz[0]), "z_m": float(xz[1])}

    def contact(k: int) -> dict:
        return {"pad": step[f"pad{k}"], "pad_point": point(step[f"p{k}"]), "surface_point": point(step[f"s{k}"]),
                "normal": point(step[f"n{k}"]), "u_m": float(step[f"u{k}"]), "force_n": float(step[f"f{k}"])}

    return {"timestamp": _stamp(t), "frame_id": frames.GRASP, "f1": contact(1), "f2": contact(2),
            "force_n": float(step["force"]), "d_m": float(step["d"])}


def _cloud(t: int, frame_id: str, points_xz: np.ndarray, extra: dict[str, np.ndarray], planar: bool = True) -> dict:
    """A PointCloud of grasp-plane points: (x, y, 0) in an object frame (``planar``), else
    (x, 0, z) in the grasp frame; ``extra`` adds float32 fields."""
    points = np.asarray(points_xz, dtype=float).reshape(-1, 2)
    zeros = np.zeros(len(points))
    xyz = np.column_stack([points[:, 0], points[:, 1], zeros] if planar else [points[:, 0], zeros, points[:, 1]])
    columns = [xyz, *[np.asarray(v, dtype=float).reshape(-1, 1) for v in extra.values()]]
    packed = np.hstack(columns).astype("<f4")
    names = ["x", "y", "z", *extra]
    fields = [{"name": name, "offset": 4 * i, "type": schemas.FLOAT32} for i, name in enumerate(names)]
    identity = frames.pose(np.zeros(3), np.eye(3))
    return {"timestamp": _stamp(t), "frame_id": frame_id, "pose": identity, "point_stride": 4 * len(names),
            "fields": fields, "data": base64.b64encode(packed.tobytes()).decode("ascii")}
