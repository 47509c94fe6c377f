"""Every module the package imports at run time is declared where its install path needs it.

requirements.txt is the plain-venv path; on a ROS install rclpy and the messages come from ROS and the rest
from the README's pip line, which setup.py's extras repeat. The environment test builds a fresh interpreter
environment holding only the distributions requirements.txt pulls in (their files linked from this venv,
nothing downloaded) and imports every module of the package there: an import that works here only because
a test requirement happens to be installed fails.
"""

from __future__ import annotations

import ast
import importlib.metadata as md
import os
import re
import subprocess
import sys
import venv
from pathlib import Path

import pytest
from packaging.markers import default_environment
from packaging.requirements import Requirement

from harness import REPO
PACKAGE = REPO / "wc_vibration"


def imported_top_levels() -> dict[str, str]:
    """Third-party top-level modules imported anywhere in the package -> one module that imports it."""
    found: dict[str, str] = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                names = [node.module]
            else:
                continue
            for name in names:
                top = name.split(".")[0]
                if top not in sys.stdlib_module_names and top != "wc_vibration" and top != "__future__":
                    found.setdefault(top, str(path.relative_to(REPO)))
    return found


def requirement_lines(path: Path) -> list[Requirement]:
    lines = [re.sub(r"#.*", "", line).strip() for line in path.read_text(encoding="utf-8").splitlines()]
    return [Requirement(line) for line in lines if line and not line.startswith("-")]


def closure(requirements: list[Requirement]) -> set[str]:
    """Normalised names of the distributions ``requirements`` install, with everything they require."""
    env = default_environment()
    seen: set[str] = set()
    todo = list(requirements)
    while todo:
        req = todo.pop()
        name = md.distribution(req.name).metadata["Name"].lower().replace("_", "-")
        extras = set(req.extras)
        if name in seen and not extras:
            continue
        seen.add(name)
        for text in md.requires(req.name) or []:
            sub = Requirement(text)
            if sub.marker is None or any(sub.marker.evaluate({**env, "extra": e}) for e in extras or {""}):
                todo.append(sub)
    return seen


def distribution_of(module: str) -> set[str]:
    return {d.lower().replace("_", "-") for d in md.packages_distributions().get(module, [])}


def test_every_third_party_import_is_in_requirements_txt():
    runtime = closure(requirement_lines(REPO / "requirements.txt"))
    missing = {m: where for m, where in imported_top_levels().items() if not distribution_of(m) & runtime}
    assert not missing, f"imported but not installed by requirements.txt: {missing}"


def test_setup_extras_declare_the_bag_readers_modules():
    text = (REPO / "setup.py").read_text(encoding="utf-8")
    extras = ast.literal_eval(re.search(r"extras_require=(\{.*?\})", text, re.S).group(1))
    install = set(ast.literal_eval(re.search(r"install_requires=(\[.*?\])", text, re.S).group(1)))
    declared = install | {r for reqs in extras.values() for r in reqs}
    ros = {"rclpy", "std_msgs", "sensor_msgs", "geometry_msgs", "diagnostic_msgs", "rcl_interfaces", "std_srvs",
           "rosgraph_msgs", "builtin_interfaces", "ament_index_python", "launch", "launch_ros"}
    pip_names = {"yaml": "pyyaml", "dask": "dask[distributed]", "distributed": "dask[distributed]"}
    for module, where in imported_top_levels().items():
        if module in ros:
            continue
        assert pip_names.get(module, module) in declared, f"{module} ({where}) is in no setup.py requirement"


@pytest.fixture(scope="module")
def runtime_env(tmp_path_factory) -> Path:
    """A venv (no pip) whose site-packages links exactly the files of requirements.txt's distributions."""
    root = tmp_path_factory.mktemp("runtime") / "venv"
    venv.EnvBuilder(with_pip=False, symlinks=True).create(root)
    site = Path(subprocess.check_output([str(root / "bin" / "python"), "-c",
                                         "import sysconfig; print(sysconfig.get_paths()['purelib'])"], text=True).strip())
    for name in sorted(closure(requirement_lines(REPO / "requirements.txt"))):
        dist = md.distribution(name)
        for file in dist.files or []:
            source = Path(dist.locate_file(file))
            if not source.is_file():
                continue
            target = Path(os.path.normpath(site / file))  # libraries and scripts beside site-packages too
            if root not in target.parents:
                continue
            target.parent.mkdir(parents=True, exist_ok=True)
            if not target.exists():
                os.symlink(source, target)
    return root


def test_every_module_imports_with_the_runtime_requirements_alone(runtime_env):
    modules = sorted(".".join(p.relative_to(REPO).with_suffix("").parts).removesuffix(".__init__")
                     for p in PACKAGE.rglob("*.py") if p.name != "__main__.py")  # __main__ runs the CLI
    script = "import importlib, sys\nfor m in sys.argv[1:]:\n    importlib.import_module(m)\nprint('ok', len(sys.argv) - 1)"
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "LD_LIBRARY_PATH") and
           not k.startswith("_ROS_WHEELS")}
    env["PYTHONPATH"] = str(REPO)
    done = subprocess.run([str(runtime_env / "bin" / "python"), "-c", script, *modules], capture_output=True,
                          text=True, env=env, timeout=300, cwd=runtime_env)
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.split()[-2:] == ["ok", str(len(modules))]
    # the check would see a missing module: pytest is a test requirement only
    missing = subprocess.run([str(runtime_env / "bin" / "python"), "-c", "import pytest"], capture_output=True,
                             text=True, env=env, timeout=60)
    assert missing.returncode != 0 and "No module named 'pytest'" in missing.stderr
