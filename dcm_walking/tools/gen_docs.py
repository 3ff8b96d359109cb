"""Generate the human-readable docs from the machine-readable sources (one source of truth).

    python -m dcm_walking.tools.gen_docs [--check]

- msgs_spec/README.md  from msgs_spec/contract.yaml (every topic: type, QoS, rate, who publishes
  and subscribes, frames, units, field meanings);
- params/README.md     from params/dcm_walking.yaml (every key of every node, value, type, and the
  comment written next to it) and the variant files.
--check exits 1 if a committed file differs from what would be generated (the test suite runs it).
"""
from __future__ import annotations

import argparse
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.normpath(os.path.join(HERE, '..', '..'))


def contract_markdown() -> str:
    import yaml
    with open(os.path.join(REPO, 'msgs_spec', 'contract.yaml')) as f:
        doc = yaml.safe_load(f)
    out = ['# Topic contract', '',
           'Generated from [`contract.yaml`](contract.yaml) by `python -m dcm_walking.tools.gen_docs`;'
           ' edit the YAML, not this file. The nodes take topic names, types and QoS from the YAML'
           ' (`dcm_walking.contract`), and `test/test_contract.py` checks every publisher and'
           ' subscriber in the code against it.', '',
           '## QoS profiles', '', '| profile | reliability | durability | history | depth |',
           '|---|---|---|---|---|']
    for name, q in doc['qos_profiles'].items():
        out.append('| %s | %s | %s | %s | %s |' % (name, q['reliability'], q['durability'], q['history'], q['depth']))
    out += ['', '## Topics', '', '| topic | type | QoS | rate (Hz) | publishers | subscribers |',
            '|---|---|---|---|---|---|']
    for name, t in doc['topics'].items():
        qos = t['qos'] + (' (depth %d)' % t['depth'] if 'depth' in t else '')
        rate = t.get('rate_hz', 0)
        out.append('| `%s` | `%s` | %s | %s | %s | %s |' % (
            name, t['type'], qos, 'on event' if not rate else rate, ', '.join(t.get('publishers', [])),
            ', '.join(t.get('subscribers', []))))
    for name, t in doc['topics'].items():
        out += ['', '### `%s`' % name, '', '`%s`' % t['type'] +
                (', frame: %s' % t['frame'] if 'frame' in t else '') +
                (', units: %s' % t['units'] if 'units' in t else '')]
        for field, meaning in (t.get('fields') or {}).items():
            if isinstance(meaning, list):
                meaning = '`[' + ', '.join(meaning) + ']`'
            out.append('- `%s`: %s' % (field, meaning))
    return '\n'.join(out) + '\n'


def _walk(node, prefix, rows):
    from ruamel.yaml.comments import CommentedMap
    for k, v in node.items():
        name = prefix + str(k)
        comment = ''
        ca = node.ca.items.get(k) if hasattr(node, 'ca') else None
        if ca:
            for tok in ca:
                if tok is not None and hasattr(tok, 'value'):
                    comment = tok.value.strip().lstrip('#').strip()
                    break
        if isinstance(v, CommentedMap):
            if comment:
                rows.append((name, '', '', comment))
            _walk(v, name + '.', rows)
        else:
            if isinstance(v, list):
                typ = 'list[%s]' % (_type_name(v[0]) if v else '?')
                val = '[' + ', '.join(str(x) for x in v) + ']'
            else:
                typ = _type_name(v)
                val = repr(str(v)) if isinstance(v, str) else str(v)
            rows.append((name, val, typ, comment))


def _type_name(v) -> str:
    """ROS 2 parameter type of a YAML scalar (ruamel's scalar subclasses included)."""
    if isinstance(v, bool):
        return 'bool'
    if isinstance(v, int):
        return 'integer'
    if isinstance(v, float):
        return 'double'
    if isinstance(v, str):
        return 'string'
    return type(v).__name__


def params_markdown() -> str:
    from ruamel.yaml import YAML
    y = YAML()
    out = ['# Parameters', '',
           'Generated from [`dcm_walking.yaml`](dcm_walking.yaml) and [`variants/`](variants/) by'
           ' `python -m dcm_walking.tools.gen_docs`; the comments in the YAML are the documentation.', '',
           'Rules (strict, stricter than rclpy):', '',
           '- every parameter a node declares must be set by a file or `-p name:=value`: there are no'
           ' silent defaults (only `use_sim_time` has one);',
           '- an unknown key, a wrong type (an integer for a double: write `1.0`), a missing file or a'
           ' missing value stops the start with one line naming file, node and key; `walk.py` checks'
           ' every node before it starts any process;',
           '- files are applied in order (later ones override): `dcm_walking.yaml`, then'
           ' `variants/<controller>_<mode>.yaml`, then the `--params` files of `walk.py`;',
           '- values shared by several nodes (control period, mode, posture, reference period, ...) are'
           ' set once, in the `/**` section (rcl\'s wildcard: each node takes the keys it declares);'
           ' `walk.py` refuses a node section that sets one again, and a shared key no node declares.', '']
    with open(os.path.join(REPO, 'params', 'dcm_walking.yaml')) as f:
        doc = y.load(f)
    for node, sect in doc.items():
        rows = []
        _walk(sect['ros__parameters'], '', rows)
        out += ['## `%s`' % node, '', '| parameter | value | type | meaning |', '|---|---|---|---|']
        for name, val, typ, com in rows:
            out.append('| `%s` | %s | %s | %s |' % (name, ('`%s`' % val) if val != '' else '', typ,
                                                  com.replace('|', '\\|')))
        out.append('')
    vdir = os.path.join(REPO, 'params', 'variants')
    out += ['## Variants (`params/variants/`)', '',
            'One file per architecture of the paper; only what differs between the four lives there.', '']
    for fn in sorted(os.listdir(vdir)):
        if not fn.endswith('.yaml'):
            continue
        with open(os.path.join(vdir, fn)) as f:
            vd = y.load(f)
        out += ['### `%s`' % fn, '', '| node | parameter | value | meaning |', '|---|---|---|---|']
        for node, sect in vd.items():
            rows = []
            _walk(sect['ros__parameters'], '', rows)
            for name, val, typ, com in rows:
                out.append('| %s | `%s` | %s | %s |' % (node, name, ('`%s`' % val) if val != '' else '',
                                                        com.replace('|', '\\|')))
        out.append('')
    return '\n'.join(out)


TARGETS = {os.path.join('msgs_spec', 'README.md'): contract_markdown,
           os.path.join('params', 'README.md'): params_markdown}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split('\n\n')[0])
    ap.add_argument('--check', action='store_true', help='exit 1 if a generated file is out of date')
    a = ap.parse_args(argv)
    stale = []
    for rel, fn in TARGETS.items():
        text = fn()
        path = os.path.join(REPO, rel)
        old = open(path).read() if os.path.isfile(path) else None
        if old != text:
            stale.append(rel)
            if not a.check:
                with open(path, 'w') as f:
                    f.write(text)
    if a.check and stale:
        print('out of date (run python -m dcm_walking.tools.gen_docs): %s' % ', '.join(stale))
        return 1
    for rel in TARGETS:
        print(('updated ' if rel in stale else 'up to date ') + rel)
    return 0


if __name__ == '__main__':
    sys.exit(main())
