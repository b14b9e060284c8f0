"""``harness export``: MCAP read back with the mcap reader (channels, one message per step, the
trial's clock, images that match the values), npz with numpy.load (per-step frames), CSV with
units in its header; bad input is one line and writes nothing."""

import base64
import csv
import json
from collections import Counter

import numpy as np
import pytest
from conftest import run_cli
from mcap.reader import make_reader
from stored_trial import store_short_trial

from harness.pads import PADS
from harness.storage.db import open_db


@pytest.fixture(scope="module")
def stored(tmp_path_factory):
    """One short sim trial (1 cycle) in a database of its own."""
    path = tmp_path_factory.mktemp("export") / "trials.sqlite"
    trial = store_short_trial(path, "cylinder", 3)
    return path, trial["id"], trial


def _messages(path):
    with open(path, "rb") as f:
        reader = make_reader(f)
        out = [(channel.topic, schema.name, message.log_time, json.loads(message.data))
               for schema, channel, message in reader.iter_messages()]
    return out


def test_mcap_has_joint_and_tactile_channels_with_one_message_per_step(stored, tmp_path, capsys):
    db, trial_id, trial = stored
    out = tmp_path / "t.mcap"
    status, stdout, _ = run_cli(capsys, "export", str(trial_id), "--out", str(out), "--db", str(db))
    assert status == 0 and str(out) in stdout
    messages = _messages(out)
    counts = Counter(topic for topic, *_ in messages)
    n = len(trial["steps"])
    per_step = ["/joint_states/measured", "/joint_states/commanded", "/contacts", "/contacts/points",
                "/object/estimated_pose", "/object/true_pose", "/trial/step"]
    per_step += [f"/tactile/{pad.name}/{kind}" for pad in PADS for kind in ("image", "values")]
    assert {topic: counts[topic] for topic in per_step} == {topic: n for topic in per_step}
    schemas = {topic: schema for topic, schema, *_ in messages}
    assert schemas["/tactile/finger0_distal/image"] == "foxglove.RawImage"
    assert schemas["/object/true_pose"] == "foxglove.PoseInFrame"
    assert schemas["/tf"] == "foxglove.FrameTransform"
    assert schemas["/reconstruction/points"] == "foxglove.PointCloud"
    # the trial's own clock: each step's joint state is stamped with its stored hand_s
    stamps = [t for topic, _, t, _ in messages if topic == "/joint_states/measured"]
    assert stamps == [round(s["hand_s"] * 1e9) for s in trial["steps"]]
    joints = next(m for topic, _, _, m in messages if topic == "/joint_states/commanded")
    assert joints["name"][0] == "sdh_knuckle_joint"
    assert np.allclose(joints["position_deg"], trial["steps"][0]["q_cmd"])


def test_every_mcap_message_fits_its_channels_json_schema(stored, tmp_path, capsys):
    from jsonschema import Draft202012Validator

    db, trial_id, _ = stored
    out = tmp_path / "t.mcap"
    run_cli(capsys, "export", str(trial_id), "--out", str(out), "--db", str(db))
    with open(out, "rb") as f:
        checked = Counter()
        for schema, channel, message in make_reader(f).iter_messages():
            assert schema.encoding == "jsonschema" and channel.message_encoding == "json"
            validator = Draft202012Validator(json.loads(schema.data))
            validator.validate(json.loads(message.data))
            checked[schema.name] += 1
    assert {"foxglove.RawImage", "foxglove.PointCloud", "foxglove.PoseInFrame", "foxglove.FrameTransform",
            "harness.JointState", "harness.PadFrame", "harness.Contacts", "harness.Step"} <= set(checked)


def test_mcap_pad_images_show_the_values_of_the_same_frame(stored, tmp_path, capsys):
    db, trial_id, trial = stored
    out = tmp_path / "t.mcap"
    run_cli(capsys, "export", str(trial_id), "--out", str(out), "--db", str(db))
    messages = _messages(out)
    images = [m for topic, _, _, m in messages if topic == "/tactile/finger0_distal/image"]
    values = [m for topic, _, _, m in messages if topic == "/tactile/finger0_distal/values"]
    touched = [k for k, v in enumerate(values) if v["contact_cells"]]
    assert touched, "f1's distal pad touched the object in some step"
    k = touched[len(touched) // 2]
    pixels = np.frombuffer(base64.b64decode(images[k]["data"]), dtype=np.uint8)
    counts = np.array(values[k]["counts"])
    assert (images[k]["width"], images[k]["height"]) == (values[k]["cols"], values[k]["rows"])
    assert np.array_equal(pixels, np.round(counts * 255 / 4095).astype(np.uint8))
    recon = next(m for topic, _, _, m in messages if topic == "/reconstruction/points")
    assert len(base64.b64decode(recon["data"])) == recon["point_stride"] * 2 * len(trial["steps"])


def test_npz_holds_per_step_frames_and_units(stored, tmp_path, capsys):
    db, trial_id, trial = stored
    out = tmp_path / "t.npz"
    assert run_cli(capsys, "export", str(trial_id), "--out", str(out), "--db", str(db))[0] == 0
    data = np.load(out, allow_pickle=False)
    steps = trial["steps"]
    assert data["frames_counts"].shape == (len(steps), 486)
    assert np.array_equal(data["frames_counts"], np.array([s["frame"] for s in steps]))
    distal = data["frame_finger2_distal_counts"]
    assert distal.shape == (len(steps), 13, 6) and distal.sum() > 0
    assert np.allclose(data["q_deg"], [s["q"] for s in steps])
    assert np.allclose(data["alpha_rad"], [s["alpha"] for s in steps])
    assert np.allclose(data["true_theta_rad"], [s["true_theta"] for s in steps])
    meta = json.loads(str(data["metadata"]))
    assert meta["units"]["alpha_paper_rad"]["unit"] == "rad" and meta["units"]["force_n"]["unit"] == "N"
    assert meta["trial"]["id"] == trial_id and meta["ros_joints"][0] == "sdh_knuckle_joint"


def test_csv_header_names_units_and_rows_are_steps(stored, tmp_path, capsys):
    db, trial_id, trial = stored
    out = tmp_path / "t.csv"
    assert run_cli(capsys, "export", str(trial_id), "--out", str(out), "--db", str(db))[0] == 0
    with open(out, newline="") as f:
        rows = list(csv.DictReader(f))
    header = list(rows[0])
    for key in ("hand_s", "q_knuckle_deg", "q_cmd_finger2_distal_deg", "p1_x_m", "alpha_rad", "alpha_paper_rad",
                "force_n", "true_theta_rad"):
        assert key in header
    assert len(rows) == len(trial["steps"])
    assert np.allclose([float(r["alpha_rad"]) for r in rows], [s["alpha"] for s in trial["steps"]])


def test_several_trials_go_to_a_folder(stored, tmp_path, capsys):
    db, trial_id, _ = stored
    status, _, err = run_cli(capsys, "export", str(trial_id), str(trial_id), "--format", "npz", "--out",
                             str(tmp_path / "many"), "--db", str(db))
    assert status == 0, err
    assert sorted(p.name for p in (tmp_path / "many").iterdir()) == [f"trial-{trial_id}.npz"]


def _snapshot(db_path):
    db = open_db(db_path)
    return db["trials"].count, db["steps"].count, db["results"].count


@pytest.mark.parametrize("args, code", [
    (["99999", "--out", "{tmp}/x.mcap"], 1),  # unknown trial
    (["{id}", "99999", "--format", "csv", "--out", "{tmp}/both"], 1),  # one unknown among several
    (["{id}", "--out", "{tmp}/x.txt"], 1),  # no format, and the name does not say
    (["{id}", "--format", "tar", "--out", "{tmp}/x.tar"], 2),  # unknown format
    (["{id}", "--out", "{file}/under-a-file.mcap"], 1),  # unwritable
    (["{id}", "--format", "npz", "--out", "{tmp}/x.csv"], 1),  # the name says another format
])
def test_bad_input_is_one_line_and_writes_nothing(stored, tmp_path, capsys, args, code):
    db, trial_id, _ = stored
    (tmp_path / "a-file").write_text("x")
    before = _snapshot(db)
    argv = [a.format(tmp=tmp_path, id=trial_id, file=tmp_path / "a-file") for a in args]
    status, out, err = run_cli(capsys, "export", *argv, "--db", str(db))
    assert status == code
    assert err.startswith("harness: error: ") and err.count("\n") == 1 and "Traceback" not in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a-file"]
    assert _snapshot(db) == before


def test_a_trial_without_steps_still_exports_in_every_format(stored, tmp_path):
    """A trial whose grasp failed has a record and no steps: its files say so, they do not fail."""
    from dataclasses import replace

    from harness.export import writer
    from harness.export.trial_data import load_export

    db, trial_id, _ = stored
    empty = replace(load_export(open_db(db), trial_id), steps=[], reconstruction=None)
    for fmt in ("mcap", "npz", "csv"):
        writer(fmt)(empty, tmp_path / f"empty.{fmt}")
    assert np.load(tmp_path / "empty.npz")["frames_counts"].shape == (0, 486)
    assert _messages(tmp_path / "empty.mcap") == []
    assert (tmp_path / "empty.csv").read_text().count("\n") == 1  # the header alone


def test_mcap_frames_put_the_object_where_the_simulator_had_it(stored, tmp_path, capsys):
    """palm -> grasp -> object_true, composed from /tf, is the simulator's own palm-frame pose of
    the object (harness.sim.objects.PlanarPose.to_world) at that step."""
    from scipy.spatial.transform import Rotation

    from harness.sim.objects import PlanarPose

    db, trial_id, trial = stored
    out = tmp_path / "t.mcap"
    run_cli(capsys, "export", str(trial_id), "--out", str(out), "--db", str(db))
    tf = [m for topic, _, _, m in _messages(out) if topic == "/tf"]

    def matrix(message):
        r, t = message["rotation"], message["translation"]
        out = np.eye(4)
        out[:3, :3] = Rotation.from_quat([r["x"], r["y"], r["z"], r["w"]]).as_matrix()
        out[:3, 3] = [t["x"], t["y"], t["z"]]
        return out

    palm_grasp = matrix(next(m for m in tf if m["child_frame_id"] == "grasp"))
    truths = [m for m in tf if m["child_frame_id"] == "object_true"]
    k = len(truths) // 2
    step = trial["steps"][k]
    position, rotation = PlanarPose(step["true_x"], step["true_z"], step["true_theta"]).to_world()
    composed = palm_grasp @ matrix(truths[k])
    np.testing.assert_allclose(composed[:3, 3], position, atol=1e-9)
    np.testing.assert_allclose(composed[:3, :3], rotation, atol=1e-9)
