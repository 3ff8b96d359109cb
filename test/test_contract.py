"""The topic contract and the parameter files, checked against the code (no node graph).

- every topic of msgs_spec/contract.yaml has a known message type and a defined QoS profile;
- the endpoints every node really creates (its constructor run in this process, on an isolated
  DDS domain with no peer) are the contract's: topic, role, type and QoS, both ways;
- values duplicated between node sections of params/dcm_walking.yaml agree (also after each
  variant), and the variants only override existing keys with the same type;
- a bad parameter file (unknown key, wrong type, missing key) is refused by the preflight
  (dcm_walking/nodes/preflight.py) naming file, node and key, and `scripts/walk.py --params BAD`
  exits 2 naming the key, before anything is started;
- the generated docs (msgs_spec/README.md, params/README.md) are up to date.
"""
import copy
import glob
import importlib
import json
import os
import subprocess
import time

import pytest
import yaml

from helpers_graph import GRAPH_NODES, PARAMS, PY, ROOT, VARIANTS_DIR, WALK, graph_env, ros_domain

from dcm_walking import contract
from dcm_walking import ros
from dcm_walking.messages.tf import tf2_msgs_available
from dcm_walking.nodes.preflight import check_node
from dcm_walking.ros._params import _flatten, type_of_value

CONTRACT_YAML = os.path.join(ROOT, 'msgs_spec', 'contract.yaml')
#: publishers / subscribers in the contract that are not graph nodes (tools and people)
EXTERNAL_ACTORS = {'scenario', 'user', 'send_goal', 'replay', 'viewer'}
#: node name -> (module, class) of the five graph nodes
NODE_CLASSES = {'recorder': 'Recorder', 'planner': 'PlannerNode', 'dcm_controller': 'DcmControllerNode',
                'wbc': 'WbcNode', 'sim_bridge': 'SimBridge'}
#: parameters each node sets for itself (the same name in two sections may legitimately differ)
PER_NODE = {'use_sim_time', 'startup_wait_subscribers', 'startup_timeout_s', 'diagnostics_every_ticks',
            'reference_wait_timeout_s', 'lockstep_timeout_s'}
#: values that must agree although their names differ: (node, key) == (node, key)
CROSS = [(('dcm_controller', 'com_height'), ('sim_bridge', 'posture.com_height')),
         (('planner', 'plan.dcm.com_height'), ('sim_bridge', 'posture.com_height')),
         (('planner', 'plan.dcm.zmp_offset_x'), ('sim_bridge', 'posture.com_x_offset')),
         (('planner', 'plan.footsteps.nominal_step_width'), ('sim_bridge', 'posture.foot_width')),
         (('planner', 'plan.dcm.gravity'), ('dcm_controller', 'gravity'))]


def _yaml(path):
    with open(path) as f:
        return yaml.safe_load(f)


def _flat_sections(doc) -> dict:
    out = {}
    for node, body in doc.items():
        flat = {}
        _flatten(body['ros__parameters'] or {}, '', flat, node)
        out[node] = flat
    return out


WILD = '/**'   #: the shared section (every node takes the keys it declares)


def _merged(*paths) -> dict:
    """{node: its effective flat parameters} of the files applied in order: the shared section's
    values under each node's own (rcl: a node's section overrides the wildcard one)."""
    raw = {}
    for p in paths:
        for node, flat in _flat_sections(_yaml(p)).items():
            raw.setdefault(node, {}).update(flat)
    wild = raw.pop(WILD, {})
    return {node: {**wild, **own} for node, own in raw.items()}


VARIANTS = sorted(glob.glob(os.path.join(VARIANTS_DIR, '*.yaml')))


# ------------------------------------------------------------------------------ topics
def test_every_topic_has_a_known_type_and_qos_profile():
    from rosbags.typesys import Stores, get_typestore
    doc = _yaml(CONTRACT_YAML)
    profiles = doc['qos_profiles']
    ts = get_typestore(Stores.ROS2_JAZZY)
    allowed = {'type', 'qos', 'depth', 'publishers', 'subscribers', 'rate_hz', 'frame', 'units', 'fields'}
    assert doc['topics'], 'empty contract'
    for name, t in doc['topics'].items():
        assert name.startswith('/'), name
        assert set(t) <= allowed, (name, set(t) - allowed)
        assert t['qos'] in profiles, '%s: unknown QoS profile %r' % (name, t['qos'])
        q = ros.qos_from_contract(name)          # valid ROS QoS (QoSProfile checks the values)
        assert q.depth >= 1 and q.history == 'keep_last'
        if 'depth' in t:
            assert isinstance(t['depth'], int) and q.depth == t['depth'], name
        assert t['type'] in ts.types, '%s: type %s unknown to the Jazzy typestore' % (name, t['type'])
        if t['type'] != 'tf2_msgs/msg/TFMessage' or tf2_msgs_available():
            cls = ros.get_message(t['type'])         # the rosidl message class
            assert ros.deserialize(ros.serialize(cls()), t['type']) == cls()
        assert t.get('publishers') and t.get('subscribers'), '%s: nobody publishes or reads it' % name
        actors = set(t['publishers']) | set(t['subscribers'])
        assert actors <= set(GRAPH_NODES) | EXTERNAL_ACTORS, (name, actors - set(GRAPH_NODES) - EXTERNAL_ACTORS)
        assert float(t.get('rate_hz', 0)) >= 0
        if t['type'] == 'trajectory_msgs/msg/MultiDOFJointTrajectory':
            assert contract.reference_joint_names(name), name
    for pname, p in profiles.items():
        assert p['reliability'] in ('reliable', 'best_effort') and p['depth'] >= 1, pname


def _endpoints(node, nodename):
    """{(node, 'pub'|'sub', topic): (type, QoSProfile)} of a constructed node."""
    out = {}
    for role, eps in (('pub', node.publishers), ('sub', node.subscriptions)):
        for p in eps:
            if p.topic_name in ('/rosout', '/parameter_events'):   # rclpy's own
                continue
            out.setdefault((nodename, role, p.topic_name), set()).add(
                (ros.full_name(p.msg_type), ros.from_rclpy_qos(p.qos_profile)))
    return out


def _construct(names, argv, tmp_path):
    """Run the constructors of `names` in this process (isolated DDS domain); their endpoints."""
    eps = {}
    with ros_domain(ros.pick_domain_id(), 'contract_test') as r:
        r.shutdown()
        r.init(['contract_test', '--ros-args', '--params-file', PARAMS] + argv +
               ['-p', 'recorder:bag_path:=%s' % (tmp_path / ('bag_%d' % len(os.listdir(tmp_path)))),
                # no graph here to wait for: the recorder subscribes /joint_states at once
                '-p', 'recorder:startup_wait.timeout_s:=0.0'])
        for name in names:
            obj = getattr(importlib.import_module(GRAPH_NODES[name]), NODE_CLASSES[name])()
            try:
                assert obj.node.get_name() == name
                for k, v in _endpoints(obj.node, name).items():
                    eps.setdefault(k, set()).update(v)
            finally:
                if hasattr(obj, 'close'):
                    obj.close()
                obj.node.destroy_node()
    return eps


def test_node_endpoints_match_the_contract(tmp_path):
    eps = _construct(list(GRAPH_NODES), [], tmp_path)
    # the optional inputs of dcm_controller (the IMU for the step adjustment's tilt DCM, ground-truth base)
    eps_opt = _construct(['dcm_controller'], ['-p', 'dcm_controller:estimation.step_dcm_tilt.enabled:=true',
                                              '-p', 'dcm_controller:estimation.base_source:=ground_truth'],
                         tmp_path)
    # and the planner's with step adjustment (the measured DCM)
    eps_opt.update(_construct(['planner'], ['-p', 'planner:step_adjustment.enabled:=true'], tmp_path))
    for k, v in eps_opt.items():
        eps.setdefault(k, set()).update(v)
    spec = contract.load()
    problems = []
    # code -> contract: topic, role, type and QoS of every endpoint created
    for (node, role, topic), kinds in sorted(eps.items()):
        if topic not in spec:
            problems.append('%s %ss %s, which is not in the contract' % (node, role, topic))
            continue
        s = spec[topic]
        listed = s.publishers if role == 'pub' else s.subscribers
        if node not in listed:
            problems.append('%s %ss %s but the contract lists %s as its %sers: %s'
                            % (node, role, topic, topic, 'publish' if role == 'pub' else 'subscrib',
                               ', '.join(listed)))
        want_q = ros.qos_from_contract(topic)
        for type_name, q in kinds:
            if type_name != s.type:
                problems.append('%s %s %s: type %s, contract %s' % (node, role, topic, type_name, s.type))
            if role == 'sub' and (node == 'recorder' or (node, topic) in (('planner', '/imu/data'),
                                                                           ('planner', '/walking/measured'))):
                # these readers keep a deeper history than the contract's (they must not lose
                # samples when they fall behind): same policies, depth >= the contract's
                same = (q.reliability, q.durability, q.history) == (want_q.reliability, want_q.durability,
                                                                   want_q.history)
                if not same or q.depth < want_q.depth:
                    problems.append('%s %s %s: QoS %s, contract %s' % (node, role, topic, q, want_q))
            elif q != want_q:
                problems.append('%s %s %s: QoS %s, contract %s' % (node, role, topic, q, want_q))
    # contract -> code: every graph node the contract names does create that endpoint
    for topic, s in spec.items():
        for role, names in (('pub', s.publishers), ('sub', s.subscribers)):
            for node in names:
                live_tf = topic not in ('/tf', '/tf_static') or tf2_msgs_available()
                if node in GRAPH_NODES and live_tf and (node, role, topic) not in eps:
                    problems.append('the contract lists %s as a %s of %s; the node does not create it'
                                    % (node, 'publisher' if role == 'pub' else 'subscriber', topic))
    assert not problems, '\n'.join(problems)
    # the check looked at real endpoints
    assert ('sim_bridge', 'pub', '/joint_states') in eps and ('wbc', 'sub', '/walking/com_command') in eps


# ------------------------------------------------------------------------------ parameters
def shared_disagreements(flat: dict) -> list:
    """One line per value duplicated between node sections (same key, or a CROSS pair) that
    differs; PER_NODE keys excepted."""
    by_key = {}
    for node, f in flat.items():
        for k, v in f.items():
            by_key.setdefault(k, {})[node] = v
    shared = {k: d for k, d in by_key.items() if len(d) > 1 and k not in PER_NODE}
    bad = ['%s: %s' % (k, d) for k, d in sorted(shared.items()) if len({repr(v) for v in d.values()}) > 1]
    for (n1, k1), (n2, k2) in CROSS:
        if flat[n1][k1] != flat[n2][k2]:
            bad.append('%s.%s = %r but %s.%s = %r' % (n1, k1, flat[n1][k1], n2, k2, flat[n2][k2]))
    return bad


def variant_problems(base: dict, var: dict) -> list:
    """One line per node section / key of a variant that the base file does not have, or whose
    type differs."""
    out = []
    for node, f in var.items():
        if node not in base:
            out.append('node section %s not in the base file' % node)
            continue
        for k, v in f.items():
            if k not in base[node]:
                out.append('%s.%s is not a key of the base file' % (node, k))
            elif type_of_value(v) != type_of_value(base[node][k]):
                out.append('%s.%s: %r has another type than %r' % (node, k, v, base[node][k]))
    return out


@pytest.mark.parametrize('variant', [None] + VARIANTS,
                         ids=['base'] + [os.path.basename(v)[:-5] for v in VARIANTS])
def test_shared_parameters_are_set_once_and_agree(variant):
    files = [PARAMS] + ([variant] if variant else [])
    raw = [_flat_sections(_yaml(f)) for f in files]
    # set once: these keys are in the shared section, and no node section repeats one
    shared = set().union(*(r.get(WILD, {}) for r in raw))
    for k in ('control_period', 'lockstep', 'reference_period', 'robot_name', 'mode', 'prepare_duration',
              'posture.com_height', 'posture.foot_width', 'posture.com_x_offset', 'posture.torso_pitch',
              'posture.seed_joints', 'posture.seed_values'):
        assert k in shared, k
    for r in raw:
        for node, flat in r.items():
            if node != WILD:
                assert not shared & set(flat), (node, shared & set(flat))
    # and what is still duplicated (per-node keys, values under other names) agrees
    flat = _merged(*files)
    bad = shared_disagreements({n: {k: v for k, v in f.items() if k not in shared} | {
        k: f[k] for k in f if k in shared and any(k == c[1] for pair in CROSS for c in pair)} for n, f in flat.items()})
    assert not bad, 'shared parameters disagree (%s):\n%s' % (variant or PARAMS, '\n'.join(bad))


def test_walk_refuses_a_shared_key_set_again_or_misspelt(tmp_path):
    from dcm_walking.nodes.preflight import shared_key_errors
    f = tmp_path / 'over.yaml'
    f.write_text('wbc:\n  ros__parameters:\n    posture: {com_height: 0.5}\n'
                 '/**:\n  ros__parameters:\n    contrl_period: 0.01\n')
    declared = {'wbc': {'posture.com_height', 'control_period'}, 'planner': {'control_period'}}
    errs = shared_key_errors([PARAMS, str(f)], declared)
    assert any('contrl_period: declared by no node' in e for e in errs), errs
    assert any('node wbc: key posture.com_height is shared' in e for e in errs), errs
    assert not [e for e in shared_key_errors([PARAMS], {n: set(v) for n, v in _merged(PARAMS).items()})]


def test_shared_parameter_check_catches_disagreements():
    flat = _merged(PARAMS)
    for node, key, value in (('wbc', 'control_period', 0.02), ('planner', 'posture.com_height', 0.55),
                             ('wbc', 'mode', 'velocity'), ('dcm_controller', 'com_height', 0.5),
                             ('sim_bridge', 'posture.seed_values', [0.0] * 12)):
        bad_flat = copy.deepcopy(flat)
        bad_flat[node][key] = value
        bad = shared_disagreements(bad_flat)
        assert bad and any(key in b for b in bad), (node, key, bad)
    # per-node values may differ
    ok = copy.deepcopy(flat)
    ok['wbc']['startup_wait_subscribers'] = 7
    assert shared_disagreements(ok) == []


@pytest.mark.parametrize('variant', VARIANTS, ids=[os.path.basename(v)[:-5] for v in VARIANTS])
def test_variant_only_overrides_existing_keys(variant):
    assert len(VARIANTS) == 4
    base = _flat_sections(_yaml(PARAMS))
    var = _flat_sections(_yaml(variant))
    assert var, variant
    assert variant_problems(base, var) == []
    # and the default file + variant is accepted by every node (the preflight's positive case)
    argv = ['x', '--ros-args', '--params-file', PARAMS, '--params-file', variant,
            '-p', 'recorder:bag_path:=/nonexistent/bag']
    for node, module in GRAPH_NODES.items():
        assert check_node(module, argv) is None, node


def test_variant_check_catches_new_keys_and_types():
    base = _flat_sections(_yaml(PARAMS))
    bad = {WILD: {'mode': 'position', 'modee': 'velocity'}, 'dcm_controler': {'controller': 'x'},
           'dcm_controller': {'controller': 1}}
    problems = variant_problems(base, bad)
    assert len(problems) == 3 and any('modee' in p for p in problems) and \
        any('dcm_controler' in p for p in problems) and any('dcm_controller.controller' in p for p in problems)


def _write(tmp_path, name, doc):
    p = tmp_path / name
    p.write_text(yaml.safe_dump(doc, sort_keys=False))
    return str(p)


def _bad_files(tmp_path):
    """(case, node, key, path, argv-files) of bad parameter files."""
    out = []
    p = _write(tmp_path, 'unknown.yaml', {'planner': {'ros__parameters': {
        'plan': {'footsteps': {'max_step_lenght': 0.3}}}}})
    out.append(('unknown_key', 'planner', 'plan.footsteps.max_step_lenght', p, [PARAMS, p]))
    p = _write(tmp_path, 'wrong_type.yaml', {'wbc': {'ros__parameters': {'velocity_posture_gain': 'fast'}}})
    out.append(('wrong_type', 'wbc', 'velocity_posture_gain', p, [PARAMS, p]))
    p = _write(tmp_path, 'int_for_float.yaml', {'dcm_controller': {'ros__parameters': {'com_height': 1}}})
    out.append(('int_for_float', 'dcm_controller', 'com_height', p, [PARAMS, p]))
    full = _yaml(PARAMS)
    missing = copy.deepcopy(full)
    del missing['sim_bridge']['ros__parameters']['fall_base_height']
    p = _write(tmp_path, 'missing.yaml', missing)
    out.append(('missing_key', 'sim_bridge', 'fall_base_height', p, [p]))
    missing2 = copy.deepcopy(full)
    del missing2['wbc']['ros__parameters']['osqp']['eps_abs']
    p = _write(tmp_path, 'missing_nested.yaml', missing2)
    out.append(('missing_nested_key', 'wbc', 'osqp.eps_abs', p, [p]))
    return out


def test_preflight_refuses_bad_parameter_files(tmp_path):
    cases = _bad_files(tmp_path)
    for case, node, key, path, files in cases:
        argv = ['x', '--ros-args'] + sum((['--params-file', f] for f in files), []) + \
            ['-p', 'recorder:bag_path:=/nonexistent/bag']
        err = check_node(GRAPH_NODES[node], argv)
        assert err is not None, '%s accepted by the preflight of %s' % (case, node)
        for word in (path, node, key):
            assert word in err, '%s: %r does not name %r' % (case, err, word)
        # the other nodes are not concerned by that file's error (their sections are good)
        other = 'planner' if node != 'planner' else 'wbc'
        if case != 'missing_key' and case != 'missing_nested_key':
            assert check_node(GRAPH_NODES[other], argv) is None, (case, other)


def _walk_refuses(tmp_path, bad_paths, words):
    out = tmp_path / 'runs'
    t0 = time.monotonic()
    p = subprocess.run([PY, WALK, '--params', *bad_paths, '--out', str(out), '--name', 'bad', '--quiet',
                        '--duration', '1'], env=graph_env(), capture_output=True, text=True, timeout=120,
                       cwd=ROOT)
    wall = time.monotonic() - t0
    assert p.returncode == 2, (p.returncode, p.stdout, p.stderr)
    for w in words:
        assert w in p.stderr, (w, p.stderr)
    assert 'nothing started' in p.stderr
    # nothing started: no run folder, no domain announced (printed just before the nodes start)
    assert not os.path.exists(out / 'bad'), os.listdir(out)
    assert 'domain id' not in p.stdout
    assert wall < 60, wall
    return p.stderr


def test_walk_refuses_bad_params_before_starting(tmp_path):
    cases = {c[0]: c for c in _bad_files(tmp_path)}
    # one bad file: exit 2, the key, node and file named
    _, node, key, path, _ = cases['unknown_key']
    _walk_refuses(tmp_path, [path], [key, node, path])
    # several bad files at once (wrong types for two nodes, a section for a node that does not
    # exist -- a misspelt node name must not be ignored silently): every problem is named
    typo = _write(tmp_path, 'typo_node.yaml', {'dcm_contoller': {'ros__parameters': {'com_height': 0.6}}})
    paths = [cases['wrong_type'][3], cases['int_for_float'][3], typo]
    err = _walk_refuses(tmp_path, paths, paths + ['wbc', 'velocity_posture_gain', 'dcm_controller', 'com_height',
                                                  'dcm_contoller'])
    assert len([ln for ln in err.splitlines() if ln.startswith('error: ')]) == 4, err


# ------------------------------------------------------------------------------ docs
def test_generated_docs_are_up_to_date():
    p = subprocess.run([PY, '-m', 'dcm_walking.tools.gen_docs', '--check'], env=graph_env(), cwd=ROOT,
                       capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stdout + p.stderr


def test_start_barrier_counts_the_sensor_readers_of_the_run():
    """walk.py sets the bridge's start-barrier counts of /imu/data, each foot's wrench and
    /ground_truth/odom from the nodes' own parameters: the recorder (when it records the topic),
    the planner (IMU: heading hold and fall detection, always), the dcm_controller (wrenches
    always, the IMU with roll/pitch, the odometry with base_source ground_truth); the bridge waits
    for all of them before tick 0 (a wrench lost at tick 0 held a lockstep run 60 s)."""
    from dcm_walking.tools import walk
    files = [PARAMS, os.path.join(VARIANTS_DIR, 'instantaneous_position.yaml')]
    ov = {n: {} for n in walk.NODES}

    def readers():
        configs, errors = walk.node_configs(files, ov)
        assert errors == []
        r = walk.sensor_readers(configs)
        return (r['startup_wait_imu_subscribers'], r['startup_wait_wrench_subscribers'],
                r['startup_wait_odom_subscribers'])
    assert readers() == (2, 2, 1)
    ov['planner']['heading.enabled'] = False
    assert readers() == (2, 2, 1)
    ov['dcm_controller']['estimation.use_imu_roll_pitch'] = True
    assert readers() == (3, 2, 1)
    ov['dcm_controller']['estimation.base_source'] = 'ground_truth'    # roll/pitch from it, no IMU
    assert readers() == (2, 2, 2)
    ov['recorder']['topics'] = ['/joint_states']
    assert readers() == (1, 1, 1)
    ov['recorder']['topics'] = ['/joint_states', '/ft/l_foot/wrench']    # one count for both feet:
    assert readers() == (1, 1, 1)                 # never a reader of /ft/r_foot/wrench that is not there


def test_foxglove_layout_names_only_contract_topics_and_measured_fields():
    """docs/foxglove_layout.json: every topic it names is in the contract, and its plot paths
    index /walking/measured by the contract's joint_names (dcm, dcm_ref, zmp, zmp_des)."""
    import re
    with open(os.path.join(ROOT, 'docs', 'foxglove_layout.json')) as f:
        layout = json.load(f)
    spec = contract.load()
    named = set()

    def walk(x):
        if isinstance(x, dict):
            for k, v in x.items():
                if isinstance(k, str) and k.startswith('/'):
                    named.add(k)
                walk(v)
        elif isinstance(x, list):
            for v in x:
                walk(v)
        elif isinstance(x, str) and x.startswith('/'):
            named.add(x.split('.', 1)[0])
    walk(layout)
    assert named and named <= set(spec), named - set(spec)
    assert {'/walking/markers', '/tf', '/robot_description', '/walking/measured'} <= named
    names = contract.reference_joint_names('/walking/measured')
    plots = [c for k, c in layout['configById'].items() if k.startswith('Plot!')]
    seen = set()
    for c in plots:
        for p in c['paths']:
            m = re.fullmatch(r'/walking/measured\.points\[0\]\.transforms\[(\d+)\]\.translation\.[xy]',
                             p['value'])
            assert m, p['value']
            label = names[int(m.group(1))]
            seen.add(label)
            assert ('ref' in p['label'] or 'desired' in p['label']) == (label in ('dcm_ref', 'zmp_des')), p
    assert seen == {'dcm', 'dcm_ref', 'zmp', 'zmp_des'}
    # every panel of the tree is configured
    def leaves(node):
        return [node] if isinstance(node, str) else leaves(node['first']) + leaves(node['second'])
    assert set(leaves(layout['layout'])) == set(layout['configById'])
