"""The package's config comes from its config directory only: files named like it in the working folder
(a saved library called cushions.yaml, a stray model.yaml) never replace it; a user's file is read where
the user names it."""

from __future__ import annotations

import json
import subprocess

import pytest
import rclpy
from rcl_interfaces.srv import GetParameters

from harness import VENV_BIN, call, node_process, output
from wc_vibration.core import cushions
from wc_vibration.core.config import ConfigError, config_dir, load_yaml, read_yaml

LIBRARY = """\
presets:
  my_cushion:
    label: My cushion
    damping: 1300.0
    stiffness: 70000.0
    mass: 0.5
"""


@pytest.fixture
def cluttered(tmp_path):
    """A working folder as a user leaves it: a library saved as cushions.yaml and a broken model.yaml."""
    (tmp_path / "cushions.yaml").write_text(LIBRARY, encoding="utf-8")
    (tmp_path / "model.yaml").write_text("bounds: [1, 2]\n", encoding="utf-8")
    return tmp_path


def cli(*args: str, cwd) -> subprocess.CompletedProcess:
    return subprocess.run([str(VENV_BIN / "wc-vibration"), *args], capture_output=True, text=True, cwd=cwd,
                          timeout=120)


def test_load_yaml_takes_bare_names_of_the_config_directory_only(cluttered, monkeypatch):
    monkeypatch.chdir(cluttered)
    assert load_yaml("cushions.yaml") == read_yaml(config_dir() / "cushions.yaml")
    assert "meridian_wave" in load_yaml("cushions.yaml")["presets"]
    with pytest.raises(ConfigError, match="bare file name"):
        load_yaml("sub/cushions.yaml")


def test_commands_in_a_folder_with_cushions_and_model_yaml_use_the_package_config(cluttered):
    listed = cli("cushions", "--json", cwd=cluttered)
    assert listed.returncode == 0, listed.stderr
    names = [row["cushion"] for row in json.loads(listed.stdout)]
    assert names == list(cushions.preset_names())
    table = cli("transmissibility", "--cushion", "meridian_wave", "--json", cwd=cluttered)
    assert table.returncode == 0, table.stderr
    # the library is used where it is named, beside the presets
    named = cli("cushions", "--json", "--cushion-library", "cushions.yaml", cwd=cluttered)
    assert named.returncode == 0, named.stderr
    assert [row["cushion"] for row in json.loads(named.stdout)] == [*cushions.preset_names(), "my_cushion"]


def test_the_node_started_in_such_a_folder_runs_on_the_package_default(cluttered, rclpy_context):
    with node_process("-p", "input.type:=accel", cwd=cluttered) as proc:
        node = rclpy.create_node("probe_config_cwd")
        get = node.create_client(GetParameters, "/wc_vibration/get_parameters")
        try:
            assert get.wait_for_service(timeout_sec=20.0), output(proc)
            preset, stiffness = call(node, get, GetParameters.Request(names=["cushion.preset", "cushion.stiffness"]),
                                     proc).values
            default = cushions.get(cushions.default_preset())
            assert preset.string_value == default.name
            assert stiffness.double_value == default.stiffness
        finally:
            node.destroy_node()
