#!/usr/bin/python3
"""Runs a notebook top to bottom in a Jupyter kernel of /usr/bin/python3 and
fails on the first cell that raises.   run_notebook.py NOTEBOOK WORK_DIR

The kernel is given its own kernelspec (argv = this interpreter), because the
default "python3" spec starts whatever `python3` is first on PATH."""
import json
import os
import sys
import tempfile

import nbformat
from nbclient import NotebookClient

notebook, work = sys.argv[1], sys.argv[2]
os.makedirs(work, exist_ok=True)
with tempfile.TemporaryDirectory() as jupyter:
    spec = os.path.join(jupyter, "kernels", "vireskill-python")
    os.makedirs(spec)
    with open(os.path.join(spec, "kernel.json"), "w") as f:
        json.dump({"argv": [sys.executable, "-m", "ipykernel_launcher", "-f", "{connection_file}"],
                   "display_name": "vireskill", "language": "python"}, f)
    os.environ["JUPYTER_PATH"] = jupyter
    os.environ["PYDEVD_DISABLE_FILE_VALIDATION"] = "1"  # ipykernel's debugger note about frozen modules
    os.environ["VIRESKILL_NOTEBOOK_OUT"] = work
    nb = nbformat.read(notebook, as_version=4)
    NotebookClient(nb, kernel_name="vireskill-python", timeout=300, resources={"metadata": {"path": work}}).execute()
    nbformat.write(nb, os.path.join(work, os.path.basename(notebook)))
    images = sum(1 for c in nb.cells for o in c.get("outputs", []) if "image/png" in o.get("data", {}))
    print(f"{len(nb.cells)} cells ran; {images} figures")
    if images < 2:  # quickstart: the learning curve and the failed rollout's frames
        sys.exit("expected the notebook's figures (a camera frame and the optimised path)")
