"""Realistic bugs planted one at a time in a temporary copy of ``src/``: the suite must catch each.

    python tools/planted_bugs.py

The complement of the mutation run (docs/mutation.md): mutmut changes one operator or constant
at a time; these are the bugs of issue 14's classes written by hand (a sign in the parallel-axis
term, friction coefficients swapped, a structural check removed, a pass flag or a maximum
overwritten). Each runs the whole suite (CI Hypothesis profile) on the copy, stopping at the
first failure; the script exits 1 if any bug is missed.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

BUGS: tuple[tuple[str, str, str, str], ...] = (
    ("parallel-axis sign", "model/parameters.py",
     "- np.outer(r, r))", "+ np.outer(r, r))"),
    ("friction swapped in with_friction", "model/parameters.py",
     "replace(k, viscous=vi, coulomb=ci)", "replace(k, viscous=ci, coulomb=vi)"),
    ("friction swapped in friction_torque", "dynamics/interface.py",
     "viscous * qd + coulomb * np.sign(qd)", "coulomb * qd + viscous * np.sign(qd)"),
    ("payload centre of mass ignored", "model/parameters.py",
     "+ mass * c_load) / total", "+ mass * c_link) / total"),
    ("payload Ixz and Iyz swapped", "model/parameters.py",
     "float(i_total[0, 2]),\n                float(i_total[1, 2]),",
     "float(i_total[1, 2]),\n                float(i_total[0, 2]),"),
    ("rx3 check removed", "dynamics/explicit.py",
     '_require(links[2].com[0] == 0.0, "rx3 = 0")', "pass"),
    ("Ixx6 = Iyy6 check removed", "dynamics/explicit.py",
     '_require(abs(links[5].inertia[0] - links[5].inertia[1]) < 1e-15, "Ixx6 = Iyy6")', "pass"),
    ("spherical-wrist check removed", "model/dh.py",
     "if not links[4].a == links[4].d == links[5].a == links[5].d == 0.0:", "if False:"),
    ("pass flag of the last backend only", "dynamics/validate.py",
     "for b in self.backends for e in b.max_abs.values())",
     "for e in self.backends[-1].max_abs.values())"),
    ("largest error overwritten by the last", "dynamics/validate.py",
     "max_abs[key] = max(max_abs.get(key, 0.0), diff)", "max_abs[key] = diff"),
    ("largest relative error overwritten", "dynamics/validate.py",
     "max_rel[key] = max(max_rel.get(key, 0.0), rel)", "max_rel[key] = rel"),
    ("Ixx4 for Iyy4 in I6", "dynamics/explicit.py",
     '"I6": izz3 + ixx4 +', '"I6": izz3 + iyy4 +'),
    ("angle offsets ignored by Walker-Orin 3", "dynamics/walker_orin.py",
     "q[i] if link.theta == 0.0 else q[i] + link.theta))", "q[i]))"),
)  # fmt: skip
"""(what, file under src/puma_pin, original text, buggy text)."""


def main() -> None:
    missed = []
    for title, rel, old, new in BUGS:
        with tempfile.TemporaryDirectory() as tmp:
            copy = Path(tmp)
            shutil.copytree(ROOT / "src", copy / "src")
            shutil.copytree(ROOT / "models", copy / "models")  # the URDF beside src/, as here
            path = copy / "src" / "puma_pin" / rel
            text = path.read_text()
            if text.count(old) != 1:
                sys.exit(f"{title}: the original text is not found once in {rel}; update BUGS")
            path.write_text(text.replace(old, new))
            env = {**os.environ, "CI": "true", "PYTHONPATH": str(copy / "src")}
            cmd = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", "tests"]
            result = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True)
        caught = result.returncode != 0
        print(f"{'caught' if caught else 'MISSED'}  {title}")
        if not caught:
            missed.append(title)
    if missed:
        sys.exit(f"{len(missed)} of {len(BUGS)} planted bugs missed: {missed}")
    print(f"all {len(BUGS)} planted bugs caught")


if __name__ == "__main__":
    main()
