#!/usr/bin/env python3
"""The house check itself: tools/scripts/check_architecture.py passes on the tree as it is and
fails, naming the file, on a planted upward include, a planted cycle within a layer, a module
missing from the README's table and a source file without its header. Each plant goes into a
copy of README.md and src/ (and tools/vdb_nuoffset/) in a temporary folder."""
import os
import shutil
import subprocess
import sys
import tempfile

ROOT = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                       os.path.join(os.path.dirname(__file__), '..', '..'))
CHECK = os.path.join(ROOT, 'tools', 'scripts', 'check_architecture.py')
failures = 0


def tree():
    d = tempfile.mkdtemp(prefix='check_arch_')
    shutil.copy(os.path.join(ROOT, 'README.md'), d)
    shutil.copytree(os.path.join(ROOT, 'src'), os.path.join(d, 'src'))
    shutil.copytree(os.path.join(ROOT, 'tools', 'vdb_nuoffset'),
                    os.path.join(d, 'tools', 'vdb_nuoffset'))
    return d


def plant(d, rel, text):
    p = os.path.join(d, rel)
    with open(p, 'a') as f:
        f.write(text)


def run(d):
    r = subprocess.run([sys.executable, CHECK, d], capture_output=True, text=True)
    return r.returncode, r.stdout + r.stderr


def expect(name, d, code, needle):
    global failures
    got, out = run(d)
    ok = got == code and needle in out
    print(('ok   ' if ok else 'FAIL ') + name + ': exit ' + str(got))
    for line in out.strip().splitlines():
        print('     ' + line)
    if not ok:
        print('     expected exit %d and "%s"' % (code, needle))
        failures += 1
    shutil.rmtree(d)


expect('the tree as it is', tree(), 0, 'a layered DAG')

d = tree()
plant(d, 'src/nuoffset/shape/cure_shape.h', '\n#include "nuoffset/pipeline/compensate.h"\n')
expect('planted upward include shape -> pipeline', d, 1,
       'src/nuoffset/shape/cure_shape.h: includes "nuoffset/pipeline/compensate.h"')

d = tree()
plant(d, 'src/nuoffset/io/image.h', '\n#include "nuoffset/layers/svg.h"\n')
plant(d, 'src/nuoffset/layers/svg.h', '\n#include "nuoffset/io/image.h"\n')
expect('planted cycle layers <-> io (one layer)', d, 1, 'cycle: ')

d = tree()
os.makedirs(os.path.join(d, 'src/nuoffset/plugins'))
plant(d, 'src/nuoffset/plugins/loader.h', '#pragma once\n#include "nuoffset/errors.h"\n')
expect('module missing from the table', d, 1, 'module "plugins" is in no layer')

d = tree()
plant(d, 'src/nuoffset/mesh/orphan.cpp', '#include "nuoffset/mesh/triangle_mesh.h"\n')
expect('source without a header', d, 1, 'src/nuoffset/mesh/orphan.cpp: no header orphan.h')

d = tree()
plant(d, 'tools/vdb_nuoffset/cmd_slice.cpp', '\n')
plant(d, 'src/nuoffset/job/job_file.h', '\n#include "nuoffset/report/report.h"\n')
expect('include within a layer (job -> report) is allowed', d, 0, 'a layered DAG')

print('%d passed, %d failed' % (6 - failures, failures))
sys.exit(1 if failures else 0)
