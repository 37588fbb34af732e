"""package.xml, setup.py and the launch file stay honest about the nodes (colcon on a system ROS)."""
from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _launch_nodes() -> tuple[str, ...]:
    tree = ast.parse((ROOT / "launch" / "turnout_twin.launch.py").read_text())
    for node in ast.walk(tree):
        if isinstance(node, ast.Assign) and getattr(node.targets[0], "id", "") == "NODES":
            return tuple(ast.literal_eval(node.value))
    raise AssertionError("launch file has no NODES")


def test_every_graph_node_has_a_ros2_run_executable_and_is_launched():
    from turnout_twin.nodes.graph import DEFAULT_NODES, NODE_MODULES

    assert set(_launch_nodes()) == set(DEFAULT_NODES)
    for name, (module, _) in NODE_MODULES.items():
        script = ROOT / "scripts" / "ros" / f"{name}_node"
        assert script.is_file() and script.stat().st_mode & 0o111, script
        assert f"from {module} import main" in script.read_text()


def test_ros_packages_imported_by_the_nodes_are_declared_in_package_xml():
    declared = set(re.findall(r"<exec_depend>([\w.-]+)</exec_depend>", (ROOT / "package.xml").read_text()))
    ros_pkgs = {"rclpy", "turnout_twin_msgs", "std_msgs", "builtin_interfaces", "diagnostic_msgs", "rosgraph_msgs",
                "std_srvs", "rcl_interfaces", "launch", "launch_ros", "ament_index_python"}
    used = set()
    for path in list((ROOT / "turnout_twin" / "nodes").glob("*.py")) + [ROOT / "launch" / "turnout_twin.launch.py"]:
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.module:
                used.add(node.module.split(".")[0])
            elif isinstance(node, ast.Import):
                used.update(a.name.split(".")[0] for a in node.names)
    missing = (used & ros_pkgs) - declared
    assert not missing, f"imported but not in package.xml: {sorted(missing)}"
