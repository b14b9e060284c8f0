"""The lazy backend registry and the frozen, validated specs."""

import sys

import pytest

from harness import backends
from harness.errors import BackendError, ConfigError
from harness.spec import TrialSpec, load_trial_spec


def test_sim_is_registered_and_loads_by_name():
    assert "sim" in backends.available()
    cls = backends.load("sim")
    assert cls.backend == "sim"


def test_an_unknown_backend_lists_the_installed_ones():
    with pytest.raises(BackendError, match="installed backends: .*sim"):
        backends.load("tachyon")


def test_database_commands_do_not_import_pybullet():
    import subprocess

    code = "import harness.cli, harness.recognition.models, harness.backends, sys; print('pybullet' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def test_toml_file_then_overrides(tmp_path):
    config = tmp_path / "trial.toml"
    config.write_text("[grasp]\nforce_desired_n = 2.5\n[sensor]\nnoise_counts = 0\n")
    spec = load_trial_spec(config, {"grasp.delta_theta_deg": 0.5})
    assert spec.grasp.force_desired_n == 2.5 and spec.grasp.delta_theta_deg == 0.5
    assert spec.sensor.noise_counts == 0.0
    assert spec.to_dict()["grasp"]["force_desired_n"] == 2.5


@pytest.mark.parametrize("text, message", [
    ("[grasp]\nforce = 2\n", "grasp.force is not a setting; known in grasp: delta_theta_deg"),
    ("[grasp]\nforce_desired_n = 'strong'\n", "finite number"),
    ("[grasp]\nforce_desired_n = -1\n", "positive"),
    ("[grasp\n", "not valid TOML"),
    ("[sensor]\ndistal_u_bias = [[1.0, 2.0, 3.0]]\n", "distal_u_bias must be a list of \\[position, value\\] pairs"),
    ("[sensor]\ndistal_u_bias = 'abc'\n", "distal_u_bias must be a list of"),
    ("[sensor]\ndistal_u_bias = [[1.0, 'x']]\n", "distal_u_bias must be a list of"),
    ("[sensor]\ndistal_u_bias = [[2.0, 0.1], [1.0, 0.1]]\n", "needs increasing positions"),
])
def test_bad_config_is_a_config_error(tmp_path, text, message):
    config = tmp_path / "bad.toml"
    config.write_text(text)
    with pytest.raises(ConfigError, match=message):
        load_trial_spec(config)


def test_specs_are_frozen():
    spec = TrialSpec()
    with pytest.raises(Exception):
        spec.grasp.force_desired_n = 5.0  # type: ignore[misc]
