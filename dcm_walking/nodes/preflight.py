"""Check the parameter files of every node before anything is started (walk.py).

Each node module exposes `NODE_NAME` and `read_config(P)`: the very function its node uses to read
and validate its parameters. Here it runs against a parameter store without any middleware, so a
bad file (unknown key, wrong type, missing value, gains outside the paper's bounds) is refused
with one line naming file, node and key, and no process is started.
"""
from __future__ import annotations

import importlib

from dcm_walking.errors import ConfigError
from dcm_walking.messages.common import load_config
from dcm_walking.ros._params import ParameterError, ParameterStore, parse_ros_args


class _ParamsOnlyNode:
    """The parameter part of a Node, with no middleware."""

    def __init__(self, name: str, argv: list):
        args = parse_ros_args(argv)
        self._name = args.resolved_name(name)
        self._params = ParameterStore(self._name, args.values_for(self._name, '/'), args.params_files)
        self._params.declare('use_sim_time', False)

    def get_name(self):
        return self._name

    def declare_parameter(self, name, value=None, descriptor=None):
        return self._params.declare(name, value, '')

    def get_parameter(self, name):
        return self._params.get(name)

    def check_parameters_complete(self):
        self._params.check_complete()


def read_node_config(module: str, argv: list, declared: set = None):
    """The validated config of the node `module` (its own `read_config`) from the parameters in
    argv (ROS arguments: --ros-args --params-file F ...); the names it declares are added to
    `declared`. Raises ConfigError."""
    mod = importlib.import_module(module)
    node = _ParamsOnlyNode(mod.NODE_NAME, argv)   # parses the files: YAML / layout errors
    try:
        return load_config(mod.read_config, node)
    finally:
        if declared is not None:
            declared.update(node._params.params)


def node_config(module: str, argv: list, declared: set = None):
    """(config, None) if the node `module` accepts its parameters in argv, else (None, the
    one-line error)."""
    try:
        return read_node_config(module, argv, declared), None
    except ConfigError as e:
        return None, '%s: %s' % (importlib.import_module(module).NODE_NAME, e)


def shared_key_errors(params_files, declared: dict) -> list:
    """The shared keys (wildcard sections, ``/**``) are set once: one error line per key of a
    wildcard section that no node declares (a misspelt key would be ignored by every node), and
    per key of a node's own section that a wildcard section of any file sets (two sources)."""
    from dcm_walking.ros._params import load_params_file
    errors, shared, files = [], {}, []
    for path in params_files:
        try:
            files.append((path, load_params_file(path)))
        except ParameterError:
            continue  # reported by check_node
    for path, pf in files:
        for section, values in pf.sections.items():
            if '*' in section:
                for k in values:
                    shared.setdefault(k, path)
                    if not any(k in d for d in declared.values()):
                        errors.append('params file %s: node %s: key %s: declared by no node' % (path, section, k))
    for path, pf in files:
        for section, values in pf.sections.items():
            if '*' not in section:
                for k in values:
                    if k in shared:
                        errors.append('params file %s: node %s: key %s is shared: set it once, in the /** '
                                      'section (as %s does)' % (path, section.lstrip('/'), k, shared[k]))
    return errors


def check_node(module: str, argv: list):
    """None if the node `module` accepts its parameters in argv, else the one-line error."""
    return node_config(module, argv)[1]


def check_sections(params_files, node_names) -> list:
    """One error line per node section of the files that applies to none of `node_names` (a
    misspelt node name would otherwise be ignored silently, with all its keys)."""
    from dcm_walking.ros._params import _node_matches, load_params_file
    errors = []
    for path in params_files:
        try:
            pf = load_params_file(path)
        except ParameterError:
            continue  # reported by check_node
        for section in pf.sections:
            if not any(_node_matches(section, '/' + n) for n in node_names):
                errors.append('params file %s: node %s: no such node (nodes: %s)'
                              % (path, section, ', '.join(node_names)))
    return errors
