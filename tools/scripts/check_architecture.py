#!/usr/bin/env python3
"""The house rules, checked: the module graph of src/nuoffset and the CLI is the layered DAG
written in README.md's "Architecture" section, and every source file has its own header.

Reads the layer table from the README (the fenced block after the line `<!-- layers -->`:
one line per layer, lowest first, `NAME: module module ...`). A module is a folder under
src/nuoffset/ (`shape/`, `volume/`, ...), a top-level header's stem (`errors`, `geometry`),
or `cli` for tools/vdb_nuoffset/. Then for every `#include "nuoffset/..."`:
  - the included module must sit in the same layer or a lower one (no upward include);
  - the graph of modules must have no cycle (within a layer too).
And for every .cpp under src/nuoffset/, a header of the same stem in the same folder.
Exit 1 with one line per violation; 0 when the house is in order.

Usage: tools/scripts/check_architecture.py [ROOT]      (ROOT: the repository, default: here)
"""
import os
import re
import sys

INCLUDE = re.compile(r'^\s*#\s*include\s+"nuoffset/([^"]+)"', re.M)


def read_layers(readme):
    text = open(readme, encoding='utf-8').read()
    m = re.search(r'<!-- layers -->\s*```[a-z]*\n(.*?)```', text, re.S)
    if not m:
        sys.exit(f'{readme}: no layer table (a fenced block after "<!-- layers -->")')
    layers = {}
    for rank, line in enumerate(l for l in m.group(1).splitlines() if l.strip()):
        name, _, mods = line.partition(':')
        if not mods.strip():
            sys.exit(f'{readme}: layer line "{line}" names no module')
        for mod in mods.split():
            mod = mod.strip('/,')
            if mod in layers:
                sys.exit(f'{readme}: module {mod} is in two layers')
            layers[mod] = (rank, name.strip())
    return layers


def module_of(rel):
    """Module of a path relative to src/nuoffset (or of an include's target)."""
    parts = rel.split('/')
    return parts[0] if len(parts) > 1 else os.path.splitext(parts[0])[0]


def main():
    root = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else '.')
    layers = read_layers(os.path.join(root, 'README.md'))
    src = os.path.join(root, 'src', 'nuoffset')
    cli = os.path.join(root, 'tools', 'vdb_nuoffset')
    problems = []
    edges = {}  # module -> {included module: first file that does it}

    files = []
    for base, mod_of in ((src, lambda r: module_of(r)), (cli, lambda r: 'cli')):
        for d, _, fs in os.walk(base):
            for f in sorted(fs):
                if f.endswith(('.h', '.cpp')):
                    p = os.path.join(d, f)
                    files.append((p, mod_of(os.path.relpath(p, base))))

    for path, mod in files:
        rel = os.path.relpath(path, root)
        if mod not in layers:
            problems.append(f'{rel}: module "{mod}" is in no layer of the README\'s table')
            continue
        text = open(path, encoding='utf-8', errors='replace').read()
        for target in INCLUDE.findall(text):
            tmod = module_of(target)
            if tmod == mod:
                continue
            if tmod not in layers:
                problems.append(f'{rel}: includes "nuoffset/{target}", module "{tmod}" is in no layer')
                continue
            if layers[tmod][0] > layers[mod][0]:
                problems.append(
                    f'{rel}: includes "nuoffset/{target}": {mod} ({layers[mod][1]}) may not '
                    f'include {tmod} ({layers[tmod][1]}), a higher layer')
            edges.setdefault(mod, {}).setdefault(tmod, rel)

    # Cycles: depth-first search over the module graph.
    state = {}
    stack = []

    def visit(m):
        state[m] = 1
        stack.append(m)
        for t in sorted(edges.get(m, {})):
            if state.get(t) == 1:
                cyc = stack[stack.index(t):] + [t]
                via = ', '.join(f'{a}->{b} ({edges[a][b]})' for a, b in zip(cyc, cyc[1:]))
                problems.append('cycle: ' + ' -> '.join(cyc) + ': ' + via)
            elif t not in state:
                visit(t)
        stack.pop()
        state[m] = 2

    for m in sorted(edges):
        if m not in state:
            visit(m)

    for d, _, fs in os.walk(src):
        for f in fs:
            if f.endswith('.cpp') and not os.path.exists(os.path.join(d, f[:-4] + '.h')):
                problems.append(f'{os.path.relpath(os.path.join(d, f), root)}: no header '
                                f'{f[:-4]}.h beside it (one header per source)')

    for p in problems:
        print('check_architecture: ' + p)
    n = len(files)
    if problems:
        print(f'check_architecture: {len(problems)} problem(s) in {n} files')
        return 1
    print(f'check_architecture: {n} files, {len(edges)} modules with includes, '
          f'{sum(len(v) for v in edges.values())} module edges: a layered DAG')
    return 0


if __name__ == '__main__':
    sys.exit(main())
