"""The commit a generated document's numbers were measured on, for the scripts that rewrite
tables in docs/ (perf_report.py, mcu_doc.py, leader_loss_table.py, bus_load_runs.py).

`measured_on(root, outputs)` is the short HEAD, with "+dirty" when a tracked file other than
the script's own outputs differs from it: the document being rewritten (and its figures) is
not what was measured, so it must not mark its own regeneration as dirty.
"""

import subprocess
from pathlib import Path


def measured_on(root, outputs=()):
    root = Path(root)
    head = subprocess.run(["git", "-C", str(root), "rev-parse", "--short", "HEAD"],
                          capture_output=True, text=True).stdout.strip() or "unknown"
    # Only outputs inside the tree can be left out: git refuses a pathspec outside it, and a
    # refusal must not read as "clean".
    inside = [Path(p).resolve() for p in outputs if Path(p).resolve().is_relative_to(root.resolve())]
    status = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no",
                             "--", ".", *[f":(exclude){p}" for p in inside]],
                            capture_output=True, text=True)
    if status.returncode != 0:
        return head + "+unknown"
    return head + ("+dirty" if status.stdout.strip() else "")
