"""The docs point at files that exist, and the nodes stay thin (issue 15).

- every repository path named in README.md, docs/*.md, the packages' READMEs and the code
  (`dcm_walking/...`, `scripts/...`, `docs/...`, a markdown link) exists;
- the README has at most 250 lines;
- each file of dcm_walking/nodes/ and sim_bridge/node.py has at most 150 lines, or
  docs/design.md names it with the reason.
"""
import glob
import os
import re

from helpers_graph import ROOT

TOP = ('dcm_walking', 'sim_bridge', 'scripts', 'test', 'params', 'msgs_spec', 'docs', 'resource', '.ci')
EXT = r'(?:py|yaml|md|json|png|svg|sh|js|txt|xml|cfg|toml)'
#: a repository path: top-level folder / ... / name.ext (no wildcard, no placeholder)
PATH_RE = re.compile(r'(?<![\w./<-])((?:%s)/[\w./-]*?\w\.%s)\b' % ('|'.join(re.escape(t) for t in TOP), EXT))
#: package-relative forms used in prose, e.g. `nodes/` + `wbc.py` (resolved under dcm_walking/)
SUBPKG = tuple(d for d in os.listdir(os.path.join(ROOT, 'dcm_walking'))
               if os.path.isdir(os.path.join(ROOT, 'dcm_walking', d)) and not d.startswith('_'))
SUB_RE = re.compile(r'(?<![\w./<-])((?:%s)/\w+\.py)\b' % '|'.join(SUBPKG))
LINK_RE = re.compile(r'\]\(([^)#\s]+)(?:#[^)]*)?\)')


def _texts():
    files = ['README.md'] + sorted(glob.glob(os.path.join(ROOT, 'docs', '*.md')))
    files += sorted(glob.glob(os.path.join(ROOT, '*', 'README.md')))
    files += sorted(glob.glob(os.path.join(ROOT, '*', '**', '*.py'), recursive=True))
    files += sorted(glob.glob(os.path.join(ROOT, 'scripts', '*.py')))
    seen = set()
    for f in files:
        f = os.path.join(ROOT, f) if not os.path.isabs(f) else f
        rel = os.path.relpath(f, ROOT)
        if rel in seen or rel.split(os.sep)[0].startswith('.venv') or 'node_modules' in rel:
            continue
        seen.add(rel)
        with open(f, encoding='utf-8') as fh:
            yield rel, fh.read()


def _exists(path, here):
    path = path.rstrip('.')
    if re.fullmatch(r'[A-Z_]+', os.path.splitext(os.path.basename(path))[0]):
        return True                     # a placeholder (scripts/scenarios/NAME.yaml)
    return any(os.path.exists(os.path.join(base, path)) for base in (ROOT, os.path.join(ROOT, here),
                                                                    os.path.join(ROOT, 'dcm_walking')))


def test_every_named_repository_file_exists():
    missing, checked = [], 0
    for rel, text in _texts():
        here = os.path.dirname(rel)
        names = set(PATH_RE.findall(text)) | set(SUB_RE.findall(text))
        if rel.endswith('.md'):
            names |= {m for m in LINK_RE.findall(text) if '://' not in m and not m.startswith('mailto:')}
        for name in sorted(names):
            checked += 1
            if not _exists(name, here):
                missing.append('%s names %s' % (rel, name))
    assert checked > 50, checked
    assert not missing, 'named files that do not exist:\n' + '\n'.join(missing)


def test_readme_is_short():
    with open(os.path.join(ROOT, 'README.md'), encoding='utf-8') as f:
        n = len(f.read().splitlines())
    assert n <= 250, 'README.md has %d lines (at most 250; details go to docs/)' % n


def test_nodes_are_thin_or_say_why():
    with open(os.path.join(ROOT, 'docs', 'design.md'), encoding='utf-8') as f:
        design = f.read()
    files = sorted(glob.glob(os.path.join(ROOT, 'dcm_walking', 'nodes', '*.py')))
    files.append(os.path.join(ROOT, 'sim_bridge', 'node.py'))
    long_unexplained = []
    for f in files:
        with open(f, encoding='utf-8') as fh:
            n = len(fh.read().splitlines())
        rel = os.path.relpath(f, ROOT)
        short = rel.replace('dcm_walking/', '', 1)
        if n > 150 and not re.search(r'`%s` \(%d\)' % (re.escape(short), n), design):
            long_unexplained.append('%s: %d lines' % (rel, n))
    assert not long_unexplained, ('node files above 150 lines that docs/design.md does not list '
                                  'as "`path` (lines)" with a reason:\n' + '\n'.join(long_unexplained))
