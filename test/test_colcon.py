"""The ament_python layout builds with colcon and installs what `ros2 run` and `--params-file` use.

`ros2 run PKG EXE` is `ament_index_python.get_package_prefix(PKG)` + an executable in
`PREFIX/lib/PKG/`; `--params-file` users take the YAML from `share/PKG/config/`.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import REPO

VENV_BIN = Path(sys.executable).parent
IGNORE = shutil.ignore_patterns(".venv", ".git", "build", "install", "log", "out", "__pycache__", "*.egg-info",
                                ".pytest_cache")


@pytest.fixture(scope="module")
def workspace(tmp_path_factory) -> Path:
    ws = tmp_path_factory.mktemp("colcon_ws")
    shutil.copytree(REPO, ws / "src" / "wc_vibration", ignore=IGNORE)
    env = {**os.environ, "PATH": f"{VENV_BIN}{os.pathsep}{os.environ['PATH']}"}
    result = subprocess.run([str(VENV_BIN / "colcon"), "build", "--base-paths", "src"], cwd=ws, env=env,
                            capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr
    return ws


def sourced(ws: Path, command: str) -> subprocess.CompletedProcess:
    """Run ``command`` in bash after ``source install/setup.bash``, outside the repo."""
    env = {k: v for k, v in os.environ.items() if k not in ("AMENT_PREFIX_PATH", "PYTHONPATH",
                                                            "WC_VIBRATION_CONFIG_DIR")}
    env["PATH"] = f"{VENV_BIN}{os.pathsep}{env['PATH']}"
    return subprocess.run(["bash", "-c", f"source install/setup.bash && {command}"], cwd=ws, env=env,
                          capture_output=True, text=True, timeout=120)


def test_ament_index_finds_the_package(workspace):
    result = sourced(workspace, "python -c 'from ament_index_python.packages import get_package_prefix as g; "
                                "print(g(\"wc_vibration\"))'")
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()) == workspace / "install" / "wc_vibration"


def test_executables_in_lib_and_share_holds_package_xml_and_config(workspace):
    prefix = workspace / "install" / "wc_vibration"
    exe = prefix / "lib" / "wc_vibration" / "wc-vibration"
    assert exe.is_file() and os.access(exe, os.X_OK)
    share = prefix / "share" / "wc_vibration"
    assert (share / "package.xml").read_text() == (REPO / "package.xml").read_text()
    shipped = sorted(p.name for p in (REPO / "config").glob("*.yaml"))
    assert sorted(p.name for p in (share / "config").glob("*.yaml")) == shipped


def test_installed_package_reads_its_installed_config(workspace):
    result = sourced(workspace, "python -c 'import wc_vibration.core.config as c; print(c.config_dir())'")
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()) == workspace / "install" / "wc_vibration" / "share" / "wc_vibration" / "config"


def test_installed_executable_runs_as_ros2_run_would(workspace):
    result = sourced(workspace, 'exe="$(python -c \'from ament_index_python.packages import get_package_prefix as g; '
                                'print(g("wc_vibration"))\')/lib/wc_vibration/wc-vibration"; "$exe" cushions --json')
    assert result.returncode == 0, result.stderr
    assert '"roho_high_profile"' in result.stdout
