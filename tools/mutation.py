"""Mutation testing of the numerics with mutmut 3 (docs/mutation.md); not part of CI.

    python tools/mutation.py run [--workers 2] [--fresh]   # a sampled run, in mutants/
    python tools/mutation.py report [--markdown]          # killed / survived / equivalent

``run`` lets mutmut generate every mutant of the modules ``[tool.mutmut] only_mutate`` names
(pyproject.toml), about 4,500, then runs a deterministic sample of them that fits the time
budget (about half an hour on two workers): the mutants numbered 1, 5, 9, ... of every function
(one in ``EVERY``), and one in ``2 * EVERY`` of the three functions holding the explicit model's
closed-form entries (850 one-term formula changes, caught or not by the same comparison with
Pinocchio). mutmut runs each mutant against the tests that execute the mutated function, with
the CI Hypothesis profile (derandomised), so a result is reproducible. Mutants that already have
a result are not run again unless named by ``--rerun survived`` (after adding tests).

``report`` reads mutmut's result files under ``mutants/`` and the reviewed equivalent mutants of
``tools/mutation_equivalent.toml`` (mutant name -> one-line reason) and prints per module the
killed, survived (including "no tests") and equivalent counts and the score over the
non-equivalent mutants.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
from collections import Counter
from pathlib import Path

import tomllib

ROOT = Path(__file__).resolve().parents[1]
MUTANTS = ROOT / "mutants"
EQUIVALENT = ROOT / "tools" / "mutation_equivalent.toml"
BOOTSTRAP = "puma_pin.dynamics.vec3.x_add__mutmut_1"  # a cheap mutant: its run generates all

SAMPLED = {
    "puma_pin.dynamics.explicit.x__mass_entries",
    "puma_pin.dynamics.explicit.x__velocity_entries",
    "puma_pin.dynamics.explicit.x__gravity_entries",
}
"""Functions whose mutants are sampled more thinly (one in ``2 * EVERY``)."""
EVERY = 4

KILLED = {1, 3, 36, 24, -24, 152, 255}  # a failing test, a pytest error, a timeout (SIGXCPU)
SURVIVED = {0, 5, 33}  # every selected test passed, or no test executes the function
_NAME = re.compile(r"^(?P<func>.+)__mutmut_(?P<num>\d+)$")


def _results() -> dict[str, int | None]:
    out: dict[str, int | None] = {}
    for meta in sorted(MUTANTS.glob("src/**/*.py.meta")):
        out.update(json.loads(meta.read_text())["exit_code_by_key"])
    return out


def selected(names: list[str]) -> list[str]:
    """The mutants a run checks: one in ``EVERY`` per function, one in ``2 EVERY`` if SAMPLED."""
    out = []
    for name in names:
        m = _NAME.match(name)
        every = 2 * EVERY if m is not None and m["func"] in SAMPLED else EVERY
        if m is None or int(m["num"]) % every == 1:
            out.append(name)
    return out


def module_of(name: str) -> str:
    """``puma_pin.dynamics.explicit.x_f__mutmut_3`` -> ``puma_pin.dynamics.explicit``."""
    return name.split(".x", 1)[0] if ".x" in name else name.rsplit(".", 1)[0]


def run(workers: int, fresh: bool, rerun: str | None) -> None:
    env = {**os.environ, "CI": "true"}  # the CI Hypothesis profile: derandomised
    if fresh and MUTANTS.exists():
        shutil.rmtree(MUTANTS)
    if not _results():
        subprocess.run(
            ["mutmut", "run", "--max-children", str(workers), BOOTSTRAP],
            cwd=ROOT,
            env=env,
            check=True,
        )
    results = _results()
    names = [
        n
        for n in selected(sorted(results))
        if results[n] is None or (rerun == "survived" and results[n] in SURVIVED)
    ]
    if not names:
        print("every selected mutant has a result; see `python tools/mutation.py report`")
        return
    subprocess.run(
        ["mutmut", "run", "--max-children", str(workers), *names], cwd=ROOT, env=env, check=True
    )


def report(markdown: bool) -> None:
    results = _results()
    equivalent = tomllib.loads(EQUIVALENT.read_text()) if EQUIVALENT.exists() else {}
    stale = sorted(set(equivalent) - set(results))
    if stale:
        sys.exit(f"equivalent mutants that no longer exist (review the list): {stale}")
    rows: dict[str, Counter[str]] = {}
    for name in selected(sorted(results)):
        code = results[name]
        c = rows.setdefault(module_of(name), Counter())
        if name in equivalent:
            c["equivalent"] += 1
        elif code in KILLED:
            c["killed"] += 1
        elif code in SURVIVED:
            c["survived"] += 1
        else:
            c["not run" if code is None else "other"] += 1
    total: Counter[str] = Counter()
    lines = []
    head = ("module", "killed", "survived", "equivalent", "not run", "score")
    for module, c in sorted(rows.items()):
        total.update(c)
        lines.append((module, *_cells(c)))
    lines.append(("**all**" if markdown else "all", *_cells(total)))
    if markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for row in lines:
            print("| " + " | ".join(row) + " |")
    else:
        for row in [head, *lines]:
            print(f"{row[0]:<40}" + "".join(f"{x:>12}" for x in row[1:]))


def _cells(c: Counter[str]) -> tuple[str, ...]:
    scored = c["killed"] + c["survived"] + c["other"]
    score = f"{100.0 * c['killed'] / scored:.1f} %" if scored else "-"
    return (str(c["killed"]), str(c["survived"] + c["other"]), str(c["equivalent"]),
            str(c["not run"]), score)  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--fresh", action="store_true", help="delete mutants/ first")
    r.add_argument("--rerun", choices=["survived"], help="run the survivors again")
    p = sub.add_parser("report")
    p.add_argument("--markdown", action="store_true")
    args = parser.parse_args()
    if args.command == "run":
        run(args.workers, args.fresh, args.rerun)
    else:
        report(args.markdown)


if __name__ == "__main__":
    main()
