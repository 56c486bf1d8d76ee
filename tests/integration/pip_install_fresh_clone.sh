#!/usr/bin/env bash
# The Python package as a newcomer installs it: a fresh clone of this
# repository's HEAD, a fresh venv on Debian's python3 (system site packages:
# numpy, setuptools), `pip install --no-build-isolation ./python` (offline),
# then the installed package used from outside the tree — a training run on
# the fake world, the MuJoCo task suite and a LIBERO scene from the packaged
# assets — and a wheel built with `python3 -m build --no-isolation --wheel`,
# holding each library once.
#   pip_install_fresh_clone.sh SOURCE_DIR WORK_DIR
set -euo pipefail
src="$1"; work="$2"
rm -rf "$work"; mkdir -p "$work"
git clone --quiet --depth 1 "file://$src" "$work/clone"
/usr/bin/python3 -m venv --system-site-packages "$work/venv"
export VIRESKILL_BUILD_DIR="$work/build"
( cd "$work" && "$work/venv/bin/pip" install --quiet --no-build-isolation --no-index "$work/clone/python" )
cd "$work"  # nowhere near a source tree or a build tree
"$work/venv/bin/python" - "$work" <<'PY'
import os, sys
import numpy as np
import vireskill, vireskill.sim, vireskill.testing
work = sys.argv[1]
assert vireskill.__file__.startswith(os.path.join(work, "venv")), vireskill.__file__
assert os.path.isdir(os.path.join(os.path.dirname(vireskill.__file__), "data", "tasks"))
assert len(vireskill.sim.tasks()) == 18, "the packaged task suite"
# LIBERO's object assets come with the package: a LIBERO scene builds from the
# installed package alone (the BDDL files are the user's, here the clone's).
assert os.environ["VIRESKILL_LIBERO_ASSETS"].startswith(os.path.join(work, "venv")), os.environ["VIRESKILL_LIBERO_ASSETS"]
if vireskill.sim.available:
    bddl = os.path.join(work, "clone", "tests", "data", "libero_bddl")
    libero = vireskill.sim.tasks(libero=bddl)
    assert len(libero) == 40, len(libero)
    scene = vireskill.sim.MujocoEnvironment(rendering=False, libero_directory=bddl).reset(libero[0], 1)
    assert scene.object_names, "a LIBERO scene with objects"
objects = [("red block", vireskill.Aabb([0.10, 0.10, 0.0], [0.14, 0.14, 0.04])),
           ("plate", vireskill.Aabb([-0.20, -0.20, 0.0], [-0.05, -0.05, 0.01]))]
world = lambda: vireskill.testing.FakeEnvironment(objects, fixtures=["plate"], goal=["on", "red block", "plate"])
task = vireskill.Task("pkg/block_on_plate", "put the red block on the plate", group="object")
report = vireskill.train([task], world, out=os.path.join(work, "run"), rounds=1, iterations=2, trials=1)
assert report.run("vireskill").records, report.table()
print("installed package OK:", vireskill.__version__, vireskill.__file__)
PY
# A wheel, from the same (now warm) build directory.
( cd "$work/clone/python" && /usr/bin/python3 -m build --no-isolation --wheel --outdir "$work/dist" . >/dev/null )
/usr/bin/python3 - "$work"/dist/vireskill-*.whl <<'PY'
import re, sys, zipfile
names = zipfile.ZipFile(sys.argv[1]).namelist()
for pattern in [r"vireskill/_core\..*\.so$", r"vireskill/libvireskill\.so\.0$", r"vireskill/data/tasks/.*\.json$",
                r"vireskill/data/libero_assets/registry\.json$", r"vireskill/_core/__init__\.pyi$",
                r"vireskill/py\.typed$"]:
    assert any(re.search(pattern, n) for n in names), f"the wheel lacks {pattern}"
# Each library once, under the SONAME the extension needs (a wheel cannot hold symlinks).
libraries = sorted(n for n in names if re.search(r"/lib[^/]*\.so", n))
assert all(re.search(r"\.so\.\d+$", n) for n in libraries), libraries
assert len({re.sub(r"\.so.*", "", n) for n in libraries}) == len(libraries), libraries
print("wheel OK:", sys.argv[1], len(names), "files")
PY
