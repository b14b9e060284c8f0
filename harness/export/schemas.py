"""JSON schemas of the MCAP channels: Foxglove's own message types, and four of the harness's.

The ``foxglove.*`` schemas follow the published JSON schema files of the Foxglove SDK
(``schemas/jsonschema/*.json``): same titles, fields and types, built here from their shared parts
(time, Vector3, Quaternion, Pose) so that Foxglove recognises the messages and draws them (an
image panel for ``RawImage``, the 3D panel for ``FrameTransform``, ``PoseInFrame`` and
``PointCloud``). Binary fields are base64 strings, as Foxglove's JSON encoding wants.

The ``harness.*`` schemas carry what has no Foxglove type: joint states with the SDH2's ROS
joint names (``sensor_msgs/JointState``'s fields: name, position in rad; plus the SDH axis names
and degrees), a pad's cell values, the contacts with their forces, and the per-step estimates.
Every numeric field's name says its unit.
"""

from __future__ import annotations

from typing import Any

SchemaDict = dict[str, Any]

TIME: SchemaDict = {"type": "object", "title": "time", "properties": {
    "sec": {"type": "integer", "minimum": 0}, "nsec": {"type": "integer", "minimum": 0, "maximum": 999_999_999}}}


def _xyz(title: str, keys: str) -> SchemaDict:
    return {"title": title, "type": "object", "properties": {k: {"type": "number"} for k in keys},
            "required": list(keys)}


VECTOR3 = _xyz("foxglove.Vector3", "xyz")
QUATERNION = _xyz("foxglove.Quaternion", "xyzw")
POSE: SchemaDict = {"title": "foxglove.Pose", "type": "object", "properties": {"position": VECTOR3,
                                                                              "orientation": QUATERNION},
                    "required": ["position", "orientation"]}
BYTES: SchemaDict = {"type": "string", "contentEncoding": "base64"}


def _message(title: str, description: str, properties: dict[str, SchemaDict]) -> SchemaDict:
    return {"title": title, "description": description, "type": "object", "properties": properties,
            "required": list(properties)}


RAW_IMAGE = _message("foxglove.RawImage", "A raw image", {
    "timestamp": TIME, "frame_id": {"type": "string"}, "width": {"type": "integer", "minimum": 0},
    "height": {"type": "integer", "minimum": 0}, "encoding": {"type": "string"},
    "step": {"type": "integer", "minimum": 0}, "data": BYTES})

FRAME_TRANSFORM = _message("foxglove.FrameTransform", "A transform between two reference frames in 3D space", {
    "timestamp": TIME, "parent_frame_id": {"type": "string"}, "child_frame_id": {"type": "string"},
    "translation": VECTOR3, "rotation": QUATERNION})

POSE_IN_FRAME = _message("foxglove.PoseInFrame", "A timestamped pose for an object or reference frame in 3D space", {
    "timestamp": TIME, "frame_id": {"type": "string"}, "pose": POSE})

_NUMERIC_TYPE: SchemaDict = {"title": "foxglove.NumericType", "oneOf": [
    {"title": name, "const": i} for i, name in enumerate(
        ("UNKNOWN", "UINT8", "INT8", "UINT16", "INT16", "UINT32", "INT32", "FLOAT32", "FLOAT64"))]}
_PACKED_FIELD: SchemaDict = {"title": "foxglove.PackedElementField", "type": "object", "properties": {
    "name": {"type": "string"}, "offset": {"type": "integer", "minimum": 0}, "type": _NUMERIC_TYPE},
    "required": ["name", "offset", "type"]}
FLOAT32 = 7

POINT_CLOUD = _message("foxglove.PointCloud", "A collection of N-dimensional points", {
    "timestamp": TIME, "frame_id": {"type": "string"}, "pose": POSE, "point_stride": {"type": "integer", "minimum": 0},
    "fields": {"type": "array", "items": _PACKED_FIELD}, "data": BYTES})

_NUMBERS: SchemaDict = {"type": "array", "items": {"type": "number"}}
_NAMES: SchemaDict = {"type": "array", "items": {"type": "string"}}

JOINT_STATE = _message("harness.JointState", "SDH2 joint angles (sensor_msgs/JointState's name and position)", {
    "timestamp": TIME, "name": _NAMES, "sdh_axis": _NAMES, "position": _NUMBERS, "position_deg": _NUMBERS})

PAD_FRAME = _message("harness.PadFrame", "One tactile pad's cells, 12-bit counts, row-major (row 0 at the joint)", {
    "timestamp": TIME, "pad": {"type": "string"}, "rows": {"type": "integer"}, "cols": {"type": "integer"},
    "counts": {"type": "array", "items": {"type": "integer"}}, "contact_cells": {"type": "integer"},
    "total_counts": {"type": "integer"}})

_POINT_2D: SchemaDict = {"type": "object", "properties": {"x_m": {"type": "number"}, "z_m": {"type": "number"}}}
_CONTACT: SchemaDict = {"type": "object", "properties": {
    "pad": {"type": "string"}, "pad_point": _POINT_2D, "surface_point": _POINT_2D, "normal": _POINT_2D,
    "u_m": {"type": "number"}, "force_n": {"type": "number"}}}

CONTACTS = _message("harness.Contacts", "The two fingers' contacts in the grasp frame (x, z) and their pad forces", {
    "timestamp": TIME, "frame_id": {"type": "string"}, "f1": _CONTACT, "f2": _CONTACT,
    "force_n": {"type": "number"}, "d_m": {"type": "number"}})

STEP = _message("harness.Step", "One manipulation step: the decision and the rotation estimates", {
    "timestamp": TIME, "step": {"type": "integer"}, "direction": {"type": "integer"}, "event": {"type": "string"},
    "hand_s": {"type": "number"}, "alpha_deg": {"type": "number"}, "alpha_paper_deg": {"type": "number"},
    "true_alpha_deg": {"type": ["number", "null"]}, "force_n": {"type": "number"}, "d_m": {"type": "number"}})
