"""colcon build of msg_defs/ and the package, over the PyPI ROS 2 Jazzy wheels of this venv.

What README "Building with colcon on a system ROS 2 Jazzy" documents, run here: a workspace with
`src/turnout-twin` (the git-tracked files of this checkout, as they are in the work tree), then
`colcon build --paths src/turnout-twin/msg_defs src/turnout-twin` and `source install/setup.bash`.
In place of `source /opt/ros/jazzy/setup.bash` the underlay is the venv: its bin/ first on PATH,
VIRTUAL_ENV (CMake's FindPython3 then takes the venv's interpreter), CMAKE_PREFIX_PATH and
AMENT_PREFIX_PATH set to the venv prefix (as scripts/bootstrap.sh does for msg_defs/), and the
LD_LIBRARY_PATH the wheels' bootstrapper gives this interpreter. colcon is the one of the venv
(requirements.in: colcon-core, colcon-ros, colcon-cmake, colcon-python-setup-py, colcon-bash).
"""
from __future__ import annotations

import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from turnout_twin.interfaces import MESSAGE_NAMES, MSG_PACKAGE

BUILD_TIMEOUT_S = 1200          # ~90 s on an idle 2-core box, 3 min beside a CI run: CMake + rosidl for msg_defs/
pytestmark = [pytest.mark.slow, pytest.mark.ros, pytest.mark.timeout(BUILD_TIMEOUT_S + 300)]

ROOT = Path(__file__).resolve().parents[1]
VENV = Path(sys.prefix)
COLCON = VENV / "bin" / "colcon"
PKG = "turnout_twin"


def _underlay_env() -> dict[str, str]:
    env = {k: v for k, v in os.environ.items()
           if not k.startswith(("COLCON_", "AMENT_", "CMAKE_", "PYTHON")) and k not in ("VIRTUAL_ENV",)}
    env.update(PATH=f"{VENV / 'bin'}{os.pathsep}{env.get('PATH', '/usr/bin:/bin')}", VIRTUAL_ENV=str(VENV),
               CMAKE_PREFIX_PATH=str(VENV), AMENT_PREFIX_PATH=str(VENV))
    # the wheels' ros_wheels_bootstrapper re-executes every interpreter of the venv with its ROS library
    # folders on LD_LIBRARY_PATH and marks that it did; this process carries both, and so do the children
    env["LD_LIBRARY_PATH"] = os.environ.get("LD_LIBRARY_PATH", str(VENV / "lib"))
    return env


def _bash(ws: Path, script: str, cwd: Path, timeout: float = 300) -> subprocess.CompletedProcess:
    """`script` in bash after `source install/setup.bash` (colcon-bash), as README says."""
    return subprocess.run(["bash", "-c", f'set -e; source "{ws}/install/setup.bash"; {script}'], cwd=cwd,
                          env=_underlay_env(), capture_output=True, text=True, timeout=timeout)


def _tracked_files() -> list[str]:
    try:
        out = subprocess.run(["git", "ls-files", "-z"], cwd=ROOT, capture_output=True, check=True, timeout=60).stdout
    except (OSError, subprocess.CalledProcessError) as exc:
        pytest.skip(f"not a git checkout ({exc}): the workspace is a copy of the git-tracked files")
    return [p for p in out.decode().split("\0") if p]


@pytest.fixture(scope="module")
def workspace(tmp_path_factory):
    """The built workspace: (path, colcon's output)."""
    if not COLCON.is_file():
        pytest.skip(f"{COLCON} missing: `make setup` installs colcon from requirements.lock")
    ws = tmp_path_factory.mktemp("colcon_ws")
    src = ws / "src" / "turnout-twin"
    for rel in _tracked_files():
        f = ROOT / rel
        if f.is_file() or f.is_symlink():          # a tracked file deleted in the work tree is left out
            (src / rel).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(f, src / rel, follow_symlinks=False)
    cmd = [str(COLCON), "build", "--paths", "src/turnout-twin/msg_defs", "src/turnout-twin"]
    r = subprocess.run(cmd, cwd=ws, env=_underlay_env(), capture_output=True, text=True, timeout=BUILD_TIMEOUT_S)
    if r.returncode != 0:
        logs = "".join(f"\n--- {p}\n{p.read_text(errors='replace')[-3000:]}"
                       for p in sorted((ws / "log").glob("latest_build/*/stdout_stderr.log")))
        pytest.fail(f"colcon build failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}{logs}")
    return ws, r.stdout + r.stderr


def test_colcon_builds_the_interfaces_then_the_package(workspace):
    ws, output = workspace
    # colcon read turnout_twin_msgs as a dependency of turnout_twin from package.xml: built first
    lines = output.splitlines()
    finished = [ln.split(" [")[0] for ln in lines if ln.startswith("Finished <<< ")]
    assert finished == [f"Finished <<< {MSG_PACKAGE}", f"Finished <<< {PKG}"], output[-2000:]
    assert lines.index(f"Starting >>> {PKG}") > lines.index(next(ln for ln in lines if ln.startswith(finished[0])))
    deps = (ws / "install" / PKG / "share" / "colcon-core" / "packages" / PKG).read_text().split(":")
    assert MSG_PACKAGE in deps
    for name in (PKG, MSG_PACKAGE):        # what `ros2 pkg list` and ament_index find
        assert (ws / "install" / name / "share" / "ament_index" / "resource_index" / "packages" / name).is_file()


def test_installed_interfaces_import_and_serialize_from_the_install(workspace, tmp_path):
    """With setup.bash sourced, turnout_twin_msgs comes from install/ (not the venv's own build by the
    bootstrap), its typesupport libraries too, and every message round-trips through rclpy."""
    ws, _ = workspace
    probe = f"""
import json, turnout_twin_msgs.msg as m
from rclpy.serialization import deserialize_message, serialize_message
for name in {list(MESSAGE_NAMES)!r}:
    cls = getattr(m, name)
    assert deserialize_message(serialize_message(cls()), cls) == cls(), name
b = m.SensorBlock(sensor_kind="geophone", channel_ids=["B047-cess"], sample_rate_hz=500.0, samples_per_channel=2,
                  data=[1.0, -2.0])
assert deserialize_message(serialize_message(b), m.SensorBlock) == b
libs = sorted({{line.split()[-1] for line in open("/proc/self/maps") if "turnout_twin_msgs" in line}})
print(json.dumps({{"module": m.__file__, "libs": libs}}))
"""
    (tmp_path / "probe.py").write_text(probe)
    r = _bash(ws, "python probe.py", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    doc = json.loads(r.stdout.strip().splitlines()[-1])
    inst = str(ws / "install" / MSG_PACKAGE)
    assert doc["module"].startswith(f"{inst}/lib/python3.11/site-packages/{MSG_PACKAGE}/msg/")
    assert any("rosidl_typesupport_fastrtps_c" in lib for lib in doc["libs"])
    assert all(lib.startswith(inst) for lib in doc["libs"]), doc["libs"]
    share = ws / "install" / MSG_PACKAGE / "share" / MSG_PACKAGE
    assert (share / "package.xml").read_text() == (ROOT / "msg_defs" / "package.xml").read_text()
    for name in MESSAGE_NAMES:
        assert (share / "msg" / f"{name}.msg").read_text() == (ROOT / "msg_defs" / "msg" / f"{name}.msg").read_text()


def test_install_holds_the_executables_package_xml_launch_and_configs(workspace):
    ws, _ = workspace
    from turnout_twin.nodes.graph import NODE_MODULES

    prefix = ws / "install" / PKG
    share = prefix / "share" / PKG
    script = prefix / "bin" / "turnout-twin"     # setup.py console_scripts
    assert script.is_file() and os.access(script, os.X_OK)
    for name in NODE_MODULES:                    # `ros2 run turnout_twin <name>_node`: lib/<package>/
        exe = prefix / "lib" / PKG / f"{name}_node"
        assert os.access(exe, os.X_OK), exe
        assert exe.read_text() == (ROOT / "scripts" / "ros" / f"{name}_node").read_text()
    assert (share / "package.xml").read_text() == (ROOT / "package.xml").read_text()
    assert (share / "launch" / "turnout_twin.launch.py").is_file()
    tracked = [p for p in _tracked_files() if p.startswith(("config/", "bags/"))]
    assert "config/graph/default.yaml" in tracked
    missing = [p for p in tracked if not (share / p).is_file()]
    assert not missing, f"not installed under share/{PKG}: {missing}"
    assert yaml.safe_load((share / "config" / "graph" / "default.yaml").read_text())


def test_console_script_and_nodes_run_from_the_install(workspace, tmp_path):
    """`turnout-twin` on PATH is the install's; it finds its configs and the demo bag under
    share/turnout_twin (not the checkout); `bag-info` reads that bag; the node modules the
    lib/turnout_twin executables import load from the install; the ament index resolves the
    executables as `ros2 run` and launch_ros do (prefix of the package + lib/<package>/<name>)."""
    ws, _ = workspace
    prefix = ws / "install" / PKG
    share = prefix / "share" / PKG
    r = _bash(ws, "command -v turnout-twin; turnout-twin --help", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    assert r.stdout.splitlines()[0] == str(prefix / "bin" / "turnout-twin")
    assert "usage: turnout-twin" in r.stdout and "make-campaign" in r.stdout

    demo = share / "bags" / "demo_uk_site"
    r = _bash(ws, f'turnout-twin bag-info "{demo}" --json', cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    meta = yaml.safe_load((demo / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    counts = {t["topic_metadata"]["name"]: t["message_count"] for t in meta["topics_with_message_count"]}
    assert {t: v["count"] for t, v in json.loads(r.stdout)["topics"].items()} == counts

    from turnout_twin.nodes.graph import NODE_MODULES
    modules = {name: re.search(r"^from (\S+) import main$", (prefix / "lib" / PKG / f"{name}_node").read_text(),
                               re.M).group(1) for name in NODE_MODULES}
    probe = f"""
import importlib, json, turnout_twin
from ament_index_python.packages import get_package_prefix
from turnout_twin.config.paths import config_dirs
from turnout_twin.nodes.app import _demo_bag
mods = {{n: importlib.import_module(m).__file__ for n, m in {modules!r}.items()}}
print(json.dumps({{"pkg": turnout_twin.__file__, "prefix": get_package_prefix("{PKG}"), "config": str(config_dirs()[0]),
                  "demo": str(_demo_bag()), "modules": mods}}))
"""
    (tmp_path / "probe.py").write_text(probe)
    r = _bash(ws, "python probe.py", cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-3000:]
    doc = json.loads(r.stdout.strip().splitlines()[-1])
    site = f"{prefix}/lib/python3.11/site-packages/{PKG}/"
    assert doc["pkg"].startswith(site) and all(f.startswith(site) for f in doc["modules"].values()), doc
    assert doc["prefix"] == str(prefix)
    assert doc["config"] == str(share / "config") and doc["demo"] == str(demo)
