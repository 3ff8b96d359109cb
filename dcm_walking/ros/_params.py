"""ROS 2 command-line arguments and parameter files, with rclpy's typing and a stricter policy.

Pure Python: dcm_walking.ros.Node checks with it what rclpy then declares (rclpy parses the
same arguments and files itself), and walk.py's preflight runs every node's config on it before
any process starts.

Accepted ``--ros-args`` (until ``--`` or the end of argv; several ``--ros-args`` blocks allowed):
  --params-file FILE       YAML ``node: {ros__parameters: {...}}``; node keys may be ``name``,
                           ``/name``, ``/ns/name``, ``/**``, ``**`` or fnmatch-style patterns
  -p / --param NAME:=VAL   VAL parsed as a YAML scalar/list, like rcl (``-p node:NAME:=VAL``
                           targets one node)
  -r / --remap __node:=N   node name (``node:__node:=N`` targets one node); ``__ns:=/ns``
  --log-level LEVEL        accepted (``-r`` topic remaps other than __node/__ns are refused)
"""
from __future__ import annotations

import fnmatch
import os
import re
from dataclasses import dataclass, field
from typing import Any

import yaml

from dcm_walking import contract
from dcm_walking.errors import ConfigError

__all__ = ['ParameterError', 'ParameterType', 'RosArgs', 'parse_ros_args', 'load_params_file',
           'type_of_value', 'check_value', 'yaml_value', 'Parameter',
           'ParameterStore', 'ParameterNotDeclaredError']
# rclpy holds the values the nodes use; this module is the project's stricter policy on top
# (dcm_walking.ros.Node) and the middleware-free preflight of walk.py (nodes/preflight.py).


class ParameterError(ConfigError):
    """A parameter problem that must stop the node. str(e) is one line naming file, node, key."""


class _PT(str):
    """A parameter type; a str subclass ('float', 'int[]', ...) so messages read well."""


class ParameterType:
    """Static parameter types (as rclpy.Parameter.Type). Pass one as the `default` of
    declare_parameter to declare a typed parameter with no usable default (e.g. an array that
    may legitimately be empty)."""
    BOOL = _PT('bool')
    INTEGER = _PT('int')
    DOUBLE = _PT('float')
    STRING = _PT('str')
    BOOL_ARRAY = _PT('bool[]')
    INTEGER_ARRAY = _PT('int[]')
    DOUBLE_ARRAY = _PT('float[]')
    STRING_ARRAY = _PT('str[]')
    ALL = (BOOL, INTEGER, DOUBLE, STRING, BOOL_ARRAY, INTEGER_ARRAY, DOUBLE_ARRAY, STRING_ARRAY)


class ParameterNotDeclaredError(ParameterError):
    """get_parameter() of a name that was never declared."""


_SCALAR = {bool: ParameterType.BOOL, int: ParameterType.INTEGER, float: ParameterType.DOUBLE,
           str: ParameterType.STRING}


def _scalar_type(v):
    return _SCALAR.get(type(v))


def type_of_value(v) -> str | None:
    """The ParameterType of a Python value, or None when it has none (empty list, dict, None...)."""
    t = _scalar_type(v)
    if t is not None:
        return t
    if isinstance(v, (list, tuple)) and v:
        ts = {_scalar_type(x) for x in v}
        if len(ts) == 1 and None not in ts:
            return ts.pop() + '[]'
    return None


def check_value(v, ptype: str) -> Any:
    """Return v (lists as lists) if it has exactly type `ptype`, else raise TypeError with why.

    As rclpy: no int->float promotion, bool is not an int, an empty list fits any array type."""
    if ptype.endswith('[]'):
        if isinstance(v, (list, tuple)):
            v = list(v)
            if not v:
                return v
            t = type_of_value(v)
            if t == ptype:
                return v
            kinds = sorted({type(x).__name__ for x in v})
            raise TypeError(f'expected {ptype}, got a list of {"/".join(kinds)}')
        raise TypeError(f'expected {ptype}, got {type(v).__name__} {v!r}')
    t = _scalar_type(v)
    if t == ptype:
        return v
    raise TypeError(f'expected {ptype}, got {type(v).__name__} {v!r}')


# ------------------------------------------------------------------------- YAML like rcl
class _Loader(contract.SafeLoader):
    """contract.SafeLoader (libyaml's where PyYAML has it) whose float rule also takes '1e3' (rcl parses it as a double; YAML 1.1 not)."""


_Loader.add_implicit_resolver(
    'tag:yaml.org,2002:float',
    re.compile(r'''^(?:[-+]?(?:[0-9][0-9_]*)\.[0-9_]*(?:[eE][-+]?[0-9]+)?
                    |[-+]?(?:[0-9][0-9_]*)(?:[eE][-+]?[0-9]+)
                    |\.[0-9_]+(?:[eE][-+][0-9]+)?
                    |[-+]?\.(?:inf|Inf|INF)
                    |\.(?:nan|NaN|NAN))$''', re.X),
    list('-+0123456789.'))


def yaml_value(text: str):
    """Parse a -p value as rcl does (YAML scalar or flow list)."""
    if text == '':
        return ''
    return yaml.load(text, Loader=_Loader)


def _flatten(d: dict, prefix: str, out: dict, where: str):
    for k, v in d.items():
        if not isinstance(k, str):
            raise ParameterError(f'{where}: parameter key {k!r} is not a string')
        name = prefix + k
        if isinstance(v, dict):
            _flatten(v, name + '.', out, where)
        else:
            out[name] = v


@dataclass
class ParamsFile:
    path: str
    sections: dict  # node pattern -> {flat name: value}


def load_params_file(path: str) -> ParamsFile:
    if not os.path.isfile(path):
        raise ParameterError(f'params file {path}: no such file')
    try:
        with open(path) as f:
            doc = yaml.load(f, Loader=_Loader)
    except yaml.YAMLError as e:
        msg = ' '.join(str(e).split())
        raise ParameterError(f'params file {path}: YAML error: {msg}') from None
    if doc is None:
        doc = {}
    if not isinstance(doc, dict):
        raise ParameterError(f'params file {path}: top level must be a mapping of node names')
    sections = {}
    for node, body in doc.items():
        if not isinstance(body, dict) or set(body) != {'ros__parameters'} \
                or not isinstance(body['ros__parameters'], (dict, type(None))):
            raise ParameterError(f'params file {path}: node {node}: expected exactly '
                                 f'"{node}: {{ros__parameters: {{...}}}}"')
        flat = {}
        _flatten(body['ros__parameters'] or {}, '', flat, f'params file {path}: node {node}')
        for name, v in flat.items():   # rcl refuses these at init with a line number only
            if isinstance(v, list) and v and type_of_value(v) is None:
                kinds = sorted({type(x).__name__ for x in v})
                raise ParameterError(f'params file {path}: node {node}: key {name}: a list must hold '
                                     f'one type (rcl), got {"/".join(kinds)}')
        sections[str(node)] = flat
    return ParamsFile(path, sections)


def _node_matches(pattern: str, fqn: str) -> bool:
    """rcl's node-name matching: '/**' and '**' match all; else exact or fnmatch on the FQN."""
    if pattern in ('/**', '**'):
        return True
    p = pattern if pattern.startswith('/') else '/' + pattern
    if p == fqn:
        return True
    if '*' in p:
        p2 = p.replace('/**', '/*')
        return fnmatch.fnmatchcase(fqn, p2)
    return False


@dataclass
class RosArgs:
    params_files: list = field(default_factory=list)      # [path]
    overrides: list = field(default_factory=list)          # [(node or None, name, value)]
    node_name: list = field(default_factory=list)          # [(node or None, new name)]
    namespace: str | None = None
    log_level: str | None = None
    loaded: dict = field(default_factory=dict)             # path -> ParamsFile

    def resolved_name(self, name: str) -> str:
        out = name
        for target, new in self.node_name:
            if target is None or target == name:
                out = new
        return out

    def values_for(self, node_name: str, namespace: str = '/'):
        """{param: (value, source)} for the node; later files and -p override earlier ones,
        and within one file a node's own section overrides the wildcard ones."""
        ns = namespace if namespace.startswith('/') else '/' + namespace
        fqn = (ns.rstrip('/') + '/' + node_name)
        out = {}
        for path in self.params_files:
            pf = self.loaded.get(path) or load_params_file(path)
            self.loaded[path] = pf
            wild = [k for k in pf.sections if '*' in k and _node_matches(k, fqn)]
            exact = [k for k in pf.sections if '*' not in k and _node_matches(k, fqn)]
            for k in wild + exact:
                for name, v in pf.sections[k].items():
                    out[name] = (v, f'params file {path}: node {k}')
        for target, name, v in self.overrides:
            if target is None or target == node_name:
                out[name] = (v, f'-p {name}:= (command line), node {node_name}')
        return out


def is_wildcard_source(source: str) -> bool:
    """Whether a value's source (RosArgs.values_for) is a wildcard section of a params file."""
    return source.startswith('params file ') and '*' in source.rsplit(': node ', 1)[-1]


_ARG_RE = re.compile(r'^(?:([A-Za-z_][\w/]*):)?([^:=]+):=(.*)$', re.S)


def parse_ros_args(argv) -> RosArgs:
    """Parse every ``--ros-args ... [--]`` block of argv (argv[0] included or not)."""
    ra = RosArgs()
    argv = list(argv or [])
    i, in_ros = 0, False
    while i < len(argv):
        a = argv[i]
        if a == '--ros-args':
            in_ros = True
            i += 1
            continue
        if not in_ros:
            i += 1
            continue
        if a == '--':
            in_ros = False
            i += 1
            continue

        def nxt():
            if i + 1 >= len(argv):
                raise ParameterError(f'command line: {a} needs an argument')
            return argv[i + 1]
        if a == '--params-file':
            path = nxt()
            ra.params_files.append(path)
            ra.loaded[path] = load_params_file(path)
            i += 2
        elif a in ('-p', '--param'):
            m = _ARG_RE.match(nxt())
            if not m:
                raise ParameterError(f'command line: bad parameter rule {nxt()!r} (want name:=value)')
            target, name, text = m.groups()
            try:
                v = yaml_value(text)
            except yaml.YAMLError:
                raise ParameterError(f'command line: -p {name}: cannot parse value {text!r}') from None
            ra.overrides.append((target, name, v))
            i += 2
        elif a in ('-r', '--remap'):
            m = _ARG_RE.match(nxt())
            if not m:
                raise ParameterError(f'command line: bad remap rule {nxt()!r}')
            target, name, text = m.groups()
            if name == '__node' or name == '__name':
                ra.node_name.append((target, text))
            elif name == '__ns':
                ra.namespace = text
            else:
                raise ParameterError(f'command line: topic remapping {nxt()!r} is not supported '
                                     '(topic names come from msgs_spec/contract.yaml)')
            i += 2
        elif a == '--log-level':
            ra.log_level = nxt()
            i += 2
        elif a in ('--enclave', '-e'):
            i += 2
        else:
            raise ParameterError(f'command line: unsupported ROS argument {a!r}')
    return ra


# ------------------------------------------------------------------------- per-node store
class Parameter:
    """rclpy-like parameter: .name, .value, .type_ (a ParameterType)."""
    __slots__ = ('name', 'value', 'type_', 'description', 'source')

    def __init__(self, name, value=None, type_=None, description='', source=''):
        self.name, self.value, self.type_ = name, value, type_
        self.description, self.source = description, source

    def get_parameter_value(self):  # rclpy compatibility (rarely needed)
        return self.value

    def __repr__(self):
        return f'Parameter({self.name!r}, {self.value!r}, {self.type_})'


# Parameters that may fall back to their default (everything else must be given explicitly).
DEFAULTABLE = {'use_sim_time'}


class ParameterStore:
    """Statically typed, strict parameters of one node.

    `values` = {name: (value, source)} from RosArgs.values_for plus Node(parameter_overrides)."""

    def __init__(self, node_name: str, values: dict, files=()):
        self.node_name = node_name
        self.values = dict(values)
        self.files = list(files)
        self.params: dict = {}

    def declare(self, name: str, default, description: str = '') -> Parameter:
        node = self.node_name
        if name in self.params:
            raise ParameterError(f'node {node}: key {name}: declared twice')
        if isinstance(default, _PT):
            ptype, default = default, None
        else:
            ptype = type_of_value(default)
            if ptype is None:
                raise ParameterError(
                    f'node {node}: key {name}: cannot infer a type from default {default!r} '
                    '(pass a ParameterType, e.g. ParameterType.DOUBLE_ARRAY)')
        if name in self.values:
            value, source = self.values[name]
            try:
                value = check_value(value, ptype)
            except TypeError as e:
                raise ParameterError(f'{source}: key {name}: {e}') from None
        elif name in DEFAULTABLE and default is not None:
            value, source = default, 'default'
        else:
            where = ', '.join(self.files) if self.files else 'none given'
            raise ParameterError(f'node {node}: key {name}: required parameter not set by any params '
                                 f'file or -p override (params files: {where}); no silent defaults')
        p = Parameter(name, value, ptype, description, source)
        self.params[name] = p
        return p

    def get(self, name: str) -> Parameter:
        try:
            return self.params[name]
        except KeyError:
            raise ParameterNotDeclaredError(f'node {self.node_name}: key {name}: parameter not declared') from None

    def check_complete(self):
        """Refuse keys set for this node that it never declared, except those of a wildcard
        section (``/**``: shared keys, each node takes those it declares; walk.py checks that
        every shared key is declared by some node, nodes/preflight.py shared_key_errors)."""
        extra = [n for n in self.values if n not in self.params and not is_wildcard_source(self.values[n][1])]
        if extra:
            name = extra[0]
            more = f' (and {len(extra) - 1} more: {", ".join(extra[1:])})' if len(extra) > 1 else ''
            raise ParameterError(f'{self.values[name][1]}: key {name}: not declared by node '
                                 f'{self.node_name}{more}')
