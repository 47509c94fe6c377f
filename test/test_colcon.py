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


def clean_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k not in ("AMENT_PREFIX_PATH", "PYTHONPATH",
                                                            "WC_VIBRATION_CONFIG_DIR")}
    env["PATH"] = f"{VENV_BIN}{os.pathsep}{env['PATH']}"
    return env


def sourced(ws: Path, command: str) -> subprocess.CompletedProcess:
    """Run ``command`` in bash after ``source install/setup.bash``, outside the repo."""
    return subprocess.run(["bash", "-c", f"source install/setup.bash && {command}"], cwd=ws, env=clean_env(),
                          capture_output=True, text=True, timeout=120)


def test_ament_index_finds_the_package(workspace):
    result = sourced(workspace, "python -c 'from ament_index_python.packages import get_package_prefix as g; "
                                "print(g(\"wc_vibration\"))'")
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()) == workspace / "install" / "wc_vibration"


def test_executables_in_lib_and_share_holds_package_xml_and_config(workspace):
    prefix = workspace / "install" / "wc_vibration"
    for name in ("wc-vibration", "vibration_node", "bag_replay"):
        exe = prefix / "lib" / "wc_vibration" / name
        assert exe.is_file() and os.access(exe, os.X_OK)
    share = prefix / "share" / "wc_vibration"
    assert (share / "package.xml").read_text() == (REPO / "package.xml").read_text()
    shipped = sorted(p.name for p in (REPO / "config").iterdir() if p.suffix in (".yaml", ".xml", ".json"))
    assert sorted(p.name for p in (share / "config").iterdir()) == shipped  # the layouts and analyzers too


def test_installed_package_reads_its_installed_config(workspace):
    result = sourced(workspace, "python -c 'import wc_vibration.core.config as c; print(c.config_dir())'")
    assert result.returncode == 0, result.stderr
    assert Path(result.stdout.strip()) == workspace / "install" / "wc_vibration" / "share" / "wc_vibration" / "config"


def test_installed_executable_runs_as_ros2_run_would(workspace):
    result = sourced(workspace, 'exe="$(python -c \'from ament_index_python.packages import get_package_prefix as g; '
                                'print(g("wc_vibration"))\')/lib/wc_vibration/wc-vibration"; "$exe" cushions --json')
    assert result.returncode == 0, result.stderr
    assert '"roho_high_profile"' in result.stdout
    # and the replayer: a missing bag is its one-line error, exit 2, before any ROS set-up
    result = sourced(workspace, 'exe="$(python -c \'from ament_index_python.packages import get_package_prefix as g; '
                                'print(g("wc_vibration"))\')/lib/wc_vibration/bag_replay"; "$exe" /no/such/bag')
    assert result.returncode == 2 and "bag_replay: error: /no/such/bag: no such file" in result.stderr, result.stderr


def test_installed_node_runs_with_the_shipped_params_file(workspace, rclpy_context, tmp_path):
    """`ros2 run wc_vibration vibration_node --ros-args --params-file share/.../vibration_node.yaml`."""
    import rclpy
    from rclpy.parameter_client import AsyncParameterClient
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from std_msgs.msg import Float64MultiArray

    from harness import answer, node_process, spin_until
    from wc_vibration.core import cushions

    shipped = workspace / "install" / "wc_vibration" / "share" / "wc_vibration" / "config" / "vibration_node.yaml"
    params = tmp_path / "params.yaml"
    params.write_text(shipped.read_text().replace("preset: roho_high_profile", "preset: comfort_mate_foam"))
    script = ('source install/setup.bash && exec "$(python -c \'from ament_index_python.packages import '
              'get_package_prefix as g; print(g("wc_vibration"))\')/lib/wc_vibration/vibration_node" '
              f'--ros-args --params-file {shipped} --params-file {params}')
    with node_process(command=["bash", "-c", script], cwd=workspace, env=clean_env()) as proc:
        node = rclpy.create_node("probe_colcon")
        try:
            client = AsyncParameterClient(node, "wc_vibration")
            assert client.wait_for_services(timeout_sec=30.0), "installed node never came up"
            values = answer(node, lambda: client.get_parameters(["cushion.preset", "cushion.stiffness", "input.type"]),
                            proc).values
            assert values[0].string_value == "comfort_mate_foam"
            assert values[1].double_value == cushions.get("comfort_mate_foam").stiffness
            assert values[2].string_value == "imu"
            models = []
            latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                                 durability=DurabilityPolicy.TRANSIENT_LOCAL)
            node.create_subscription(Float64MultiArray, "wc_vibration/transmissibility/model", models.append, latched)
            assert spin_until(node, lambda: bool(models), 10, proc)
        finally:
            node.destroy_node()


def test_launch_file_is_installed_and_names_installed_things(workspace):
    """ros2 launch is not installable here: check what the launch file relies on instead. It is installed
    where `ros2 launch wc_vibration wc_vibration.launch.py` looks, it is valid Python that defines
    generate_launch_description, and the package, executable and params file it names are installed."""
    import ast

    share = workspace / "install" / "wc_vibration" / "share" / "wc_vibration"
    installed = share / "launch" / "wc_vibration.launch.py"
    assert installed.read_text() == (REPO / "launch" / "wc_vibration.launch.py").read_text()
    tree = ast.parse(installed.read_text())
    assert "generate_launch_description" in {f.name for f in tree.body if isinstance(f, ast.FunctionDef)}
    strings = {n.value for n in ast.walk(tree) if isinstance(n, ast.Constant) and isinstance(n.value, str)}
    assert {"wc_vibration", "vibration_node", "vibration_node.yaml", "config"} <= strings
    assert (share / "config" / "vibration_node.yaml").is_file()
    assert (workspace / "install" / "wc_vibration" / "lib" / "wc_vibration" / "vibration_node").is_file()
    arguments = {n.args[0].value for n in ast.walk(tree) if isinstance(n, ast.Call)
                 and getattr(n.func, "id", "") == "DeclareLaunchArgument"}
    assert arguments == {"namespace", "use_sim_time", "excitation", "input_type", "input_point", "cushion",
                         "params_file"}
    # the arguments it passes on as parameters name parameters the node declares
    mapping = next(n.value for n in ast.walk(tree) if isinstance(n, ast.Assign)
                   and getattr(n.targets[0], "id", "") == "PARAMETERS")
    from wc_vibration.nodes.vibration import cushion_params
    from wc_vibration.nodes.vibration import parameters as node_parameters
    declared = {p.name for p in node_parameters.PARAMETERS} | cushion_params.OWNED
    assert {v.value for v in mapping.values} <= declared


def test_the_report_templates_are_installed_with_the_package(workspace):
    """`wc-vibration report` loads its page from the installed package's templates/ (package data)."""
    found = sorted((workspace / "install" / "wc_vibration").rglob("templates/*.j2"))
    assert {p.name for p in found} == {"report.html.j2", "index.html.j2"}, found
    result = sourced(workspace, "python -c 'import jinja2; print(jinja2.PackageLoader(\"wc_vibration\", "
                                "\"templates\").list_templates())'")
    assert result.returncode == 0 and "report.html.j2" in result.stdout, result.stderr
