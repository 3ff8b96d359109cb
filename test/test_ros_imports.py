"""Only dcm_walking/ros/ may import the middleware (rclpy, rmw, rosidl_runtime_py); nodes import
only the rosidl message packages."""
import ast
import os

from helpers_ros import ROOT

FORBIDDEN = ('rclpy', 'rosidl_runtime_py', 'rmw')
SKIP_DIRS = {'.venv', '.git', 'build', 'install', 'log', 'node_modules', '__pycache__', '.pytest_cache'}


def test_middleware_imports_confined_to_ros_package():
    ros_dir = os.path.join(ROOT, 'dcm_walking', 'ros')
    offenders, scanned = [], 0
    for dirpath, dirnames, filenames in os.walk(ROOT):
        dirnames[:] = [d for d in dirnames if d not in SKIP_DIRS and not d.startswith('.venv')]
        if os.path.abspath(dirpath).startswith(ros_dir):
            continue
        for fn in filenames:
            if not fn.endswith('.py'):
                continue
            path = os.path.join(dirpath, fn)
            with open(path, encoding='utf-8') as f:
                tree = ast.parse(f.read(), path)
            scanned += 1
            for node in ast.walk(tree):
                mods = []
                if isinstance(node, ast.Import):
                    mods = [a.name for a in node.names]
                elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
                    mods = [node.module]
                elif isinstance(node, ast.Call) and getattr(node.func, 'attr', getattr(node.func, 'id', '')) \
                        in ('import_module', '__import__') and node.args and isinstance(node.args[0], ast.Constant):
                    mods = [str(node.args[0].value)]
                for m in mods:
                    if m.split('.')[0] in FORBIDDEN:
                        offenders.append(f'{os.path.relpath(path, ROOT)}:{node.lineno}: {m}')
    assert scanned > 0
    assert not offenders, 'middleware imported outside dcm_walking/ros/:\n' + '\n'.join(offenders)
