"""The layers the README promises: the core and the node's engine run without rclpy, and
the tools talk to the node as clients, without its server module.

Each import is made in a fresh interpreter (a child process), so that what this test
process has imported already cannot hide a dependency.
"""
import ast
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
ROS_PACKAGES = ("rclpy", "rcl_interfaces", "rosidl_runtime_py", "rmw")


def modules_loaded_by(module: str) -> list[str]:
    """The ROS client-library modules in sys.modules after ``import module``."""
    code = (f"import json, sys, {module}\n"
            f"print(json.dumps(sorted(m for m in sys.modules "
            f"if m.split('.')[0] in {ROS_PACKAGES!r})))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True, timeout=120).stdout
    return json.loads(out.strip().splitlines()[-1])


@pytest.mark.parametrize("module", [
    "robust_equilibrium_ros.methods",                # the core: every method (registry)
    "robust_equilibrium_ros.forces",
    "robust_equilibrium_ros.dynamic",
    "robust_equilibrium_ros.cache",
    "robust_equilibrium_ros.ros.engine",             # what the node computes
    "robust_equilibrium_ros.ros.params",             # the parameter table and its checks
])
def test_imports_without_rclpy(module):
    assert modules_loaded_by(module) == []


def test_the_console_scripts_entry_points_import_nothing_heavy():
    """ros/entry_points.py (what the console scripts import first, to install their signal
    handlers) loads neither numpy, scipy nor any ROS module, nor the core: the package's
    public names are imported on first use."""
    code = ("import json, sys, robust_equilibrium_ros.ros.entry_points\n"
            "print(json.dumps(sorted(m for m in sys.modules if m.split('.')[0] in "
            "('numpy', 'scipy', 'highspy', 'rclpy', 'rcl_interfaces') or "
            "m.startswith('robust_equilibrium_ros.') and m != 'robust_equilibrium_ros.ros'"
            " and m != 'robust_equilibrium_ros.ros.entry_points')))")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True, timeout=120).stdout
    assert json.loads(out.strip().splitlines()[-1]) == []
    # control: the public names still arrive, with the core
    code = ("import sys; from robust_equilibrium_ros import ContactSet, build_model; "
            "print('numpy' in sys.modules, ContactSet.__module__, build_model.__module__)")
    out = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True,
                         text=True, check=True, timeout=120).stdout.split()
    assert out == ["True", "robust_equilibrium_ros.contacts", "robust_equilibrium_ros.methods"]


def test_the_check_sees_rclpy_where_it_is_imported():
    """Control: the descriptors module does need rcl_interfaces, and the check says so."""
    loaded = modules_loaded_by("robust_equilibrium_ros.ros.param_descriptors")
    assert "rcl_interfaces" in loaded and "rclpy" in loaded


def imported_modules(path: Path) -> set[str]:
    """Absolute names of the modules ``path`` imports (relative imports resolved)."""
    tree = ast.parse(path.read_text())
    folder = path.parent.relative_to(ROOT)
    package = ".".join(folder.parts) if folder.parts[:1] == ("robust_equilibrium_ros",) else ""
    names = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.rsplit(".", node.level - 1)[0] if package else ""
                module = f"{base}.{node.module}" if node.module else base
                names.add(module)
                names.update(f"{module}.{alias.name}" for alias in node.names)
            else:
                names.add(node.module)
                names.update(f"{node.module}.{alias.name}" for alias in node.names)
    return names


TOOLS = [ROOT / "robust_equilibrium_ros" / "ros" / "query_tool.py",
         ROOT / "robust_equilibrium_ros" / "ros" / "demo_client.py",
         *sorted((ROOT / "benchmarks").glob("*.py"))]
#: profilers that split the node's own callback by stubbing the calls it makes: they reach
#: the server module's internals by design (and say so in their docstring)
PROFILERS = {"node_stance_stages.py"}


@pytest.mark.parametrize("path", TOOLS, ids=lambda path: path.name)
def test_tools_are_clients_not_the_server(path):
    """equilibrium_query, the demo client and the benchmarks take the client side from
    ros/client.py (QoS, spin, the client class, status names); none borrows anything from
    the node's module (a benchmark that measures the node in-process imports the node
    class itself, EquilibriumNode, and nothing else from there)."""
    imported = imported_modules(path)
    borrowed = {name for name in imported
                if name.startswith("robust_equilibrium_ros.ros.node.")
                and name != "robust_equilibrium_ros.ros.node.EquilibriumNode"}
    if path.name in PROFILERS:  # the exception stays only as long as it is needed
        assert borrowed, f"{path.name} no longer needs to be in PROFILERS"
        return
    assert not borrowed, f"{path.name} imports {sorted(borrowed)} from the server module"
    if path.parent.name == "ros":  # the package's tools do not even load it
        assert "robust_equilibrium_ros.ros.node" not in imported, path.name


def test_the_import_scan_sees_the_server_module():
    """Control: the scan finds ros.node where it is imported (relative and absolute)."""
    assert "robust_equilibrium_ros.ros.node" in imported_modules(
        ROOT / "robust_equilibrium_ros" / "ros" / "entry_points.py")
    assert "robust_equilibrium_ros.ros.node.EquilibriumNode" in imported_modules(
        ROOT / "test" / "ros_fixtures.py")
