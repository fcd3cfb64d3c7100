"""launch/equilibrium.launch.py (issue 15, item 6): its arguments, the node it starts and
the files it needs, checked statically (the launch packages are not on PyPI, so the venv
has none) and, where ``launch_ros`` is importable, through the launch API itself.
"""
import ast
import importlib.util
import re
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[1]
LAUNCH_FILE = ROOT / "launch" / "equilibrium.launch.py"
PACKAGE = "robust_equilibrium_ros"
ARGUMENTS = {"params_file", "namespace", "node_name"}


def calls(tree: ast.AST, name: str) -> list[ast.Call]:
    """Every call of ``name(...)`` in ``tree``."""
    return [node for node in ast.walk(tree) if isinstance(node, ast.Call) and (
        getattr(node.func, "id", None) == name or getattr(node.func, "attr", None) == name)]


def keyword(call: ast.Call, name: str) -> ast.expr:
    return next(k.value for k in call.keywords if k.arg == name)


def console_scripts() -> set[str]:
    """The console script names setup.py installs (its entry points, parsed)."""
    tree = ast.parse((ROOT / "setup.py").read_text())
    entry_points = ast.literal_eval(keyword(calls(tree, "setup")[0], "entry_points"))
    return {line.split("=")[0].strip() for line in entry_points["console_scripts"]}


def installed_data_files() -> dict[str, list[str]]:
    """setup.py's data_files: install directory -> the glob patterns / files put there."""
    text = (ROOT / "setup.py").read_text()
    pairs = re.findall(r'\("share/" \+ PACKAGE( \+ "[^"]*")?, (?:glob\()?\[?"([^"\]]+)"', text)
    installed: dict[str, list[str]] = {}
    for directory, pattern in pairs:
        installed.setdefault(directory.strip(' +"'), []).append(pattern)
    return installed


TREE = ast.parse(LAUNCH_FILE.read_text())


def test_the_launch_file_declares_params_file_namespace_and_node_name():
    declared = {ast.literal_eval(call.args[0]): call for call in
                calls(TREE, "DeclareLaunchArgument")}
    assert set(declared) == ARGUMENTS
    assert ast.literal_eval(keyword(declared["namespace"], "default_value")) == ""
    assert ast.literal_eval(keyword(declared["node_name"], "default_value")) == (
        "robust_equilibrium")
    for call in declared.values():  # `ros2 launch -s` shows what each one does
        assert ast.literal_eval(keyword(call, "description")).strip()


def test_the_node_it_starts_is_the_installed_console_script_with_those_arguments():
    (node,) = calls(TREE, "Node")
    constants = {"PACKAGE": PACKAGE}
    package = keyword(node, "package")
    assert constants.get(getattr(package, "id", None), getattr(package, "value", None)) == (
        PACKAGE)
    executable = ast.literal_eval(keyword(node, "executable"))
    assert executable == "equilibrium_node" and executable in console_scripts()
    configured = {name: ast.literal_eval(keyword(node, name).args[0])
                  for name in ("name", "namespace")}
    assert configured == {"name": "node_name", "namespace": "namespace"}
    (params,) = keyword(node, "parameters").elts
    assert ast.literal_eval(params.args[0]) == "params_file"


def test_the_default_params_file_and_the_launch_file_are_installed():
    """The default params_file is <share>/config/params.yaml: setup.py installs
    config/*.yaml there (and the launch file into share/.../launch), and that file's keys
    sit under /** so they apply under any namespace:=, node_name:=."""
    (join,) = calls(TREE, "PathJoinSubstitution")
    parts = join.args[0].elts
    assert calls(parts[0], "FindPackageShare")
    assert [ast.literal_eval(p) for p in parts[1:]] == ["config", "params.yaml"]
    installed = installed_data_files()
    assert "config/*.yaml" in installed["/config"]
    assert "launch/*.launch.py" in installed["/launch"]
    assert sorted(ROOT.glob("launch/*.launch.py")) == [LAUNCH_FILE]
    params = yaml.safe_load((ROOT / "config" / "params.yaml").read_text())
    assert list(params) == ["/**"] and params["/**"]["ros__parameters"]


def test_with_launch_ros_the_description_holds_the_node_and_its_arguments():
    pytest.importorskip("launch_ros", reason="launch_ros is not on PyPI: needs a ROS install")
    from launch.actions import DeclareLaunchArgument
    from launch_ros.actions import Node
    spec = importlib.util.spec_from_file_location("equilibrium_launch", LAUNCH_FILE)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    entities = module.generate_launch_description().entities
    declared = {e.name for e in entities if isinstance(e, DeclareLaunchArgument)}
    assert declared == ARGUMENTS
    (node,) = [e for e in entities if isinstance(e, Node)]
    assert node.node_package == PACKAGE and node.node_executable == "equilibrium_node"
