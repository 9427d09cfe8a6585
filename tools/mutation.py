"""Mutation testing with mutmut 3 (docs/mutation.md); not part of CI.

    python tools/mutation.py run [--workers 2] [--fresh]   # a sampled run, in mutants/
    python tools/mutation.py report [--markdown]          # killed / survived / equivalent
    python tools/mutation.py check                        # a planted mutant is caught
    python tools/mutation.py equivalents                  # the reviewed list, as Markdown
    python tools/mutation.py survivors [--only control]   # sampled survivors, not reviewed
    python tools/mutation.py kill NAME... TESTS... [--record]  # do these tests kill them?
    python tools/mutation.py show NAME...                 # mutmut show, with the layers' config
    python tools/mutation.py stale [--apply]              # results of since-changed code (void)
    python tools/mutation.py --layers upper run ...       # the same over study/, report/, cli/

``run`` lets mutmut generate every mutant of the modules ``[tool.mutmut] only_mutate`` names
(pyproject.toml), about 4,500, then runs a deterministic sample of them that fits the time
budget (about half an hour on two workers): the mutants numbered 1, 5, 9, ... of every function
(one in ``EVERY``), and one in ``2 * EVERY`` of the three functions holding the explicit model's
closed-form entries (850 one-term formula changes, caught or not by the same comparison with
Pinocchio). mutmut runs each mutant against the tests that execute the mutated function, with
the CI Hypothesis profile (derandomised), so a result is reproducible. Mutants that already have
a result are not run again unless named by ``--rerun survived`` (after adding tests).

``check`` proves the set-up tests the mutated copy, not an installed checkout: with
``mutants/src`` first on the path, a planted mutant (``PLANTED``: the Coulomb term of
``friction_torque`` subtracted instead of added) must fail its test file, and the same file must
pass with no mutant active.

``report`` reads mutmut's result files under ``mutants/`` and the reviewed survivors of
``tools/mutation_equivalent.toml``: its ``[equivalent]`` table (mutant name -> one-line reason:
no test can tell the mutant from the original) and its ``[untestable]`` table (code that runs
when the module is imported, before mutmut switches a mutant on). It prints per module the
killed, survived (including "no tests"), equivalent and untestable counts and the score over the
mutants that are neither.

Two sets of layers, each with its own mutmut configuration and its own copy: ``numerics`` (the
default; ``[tool.mutmut]`` in pyproject.toml, copied to ``mutants/``) and ``upper`` (the study,
the report and the command line: ``[tool.mutmut.upper]`` overrides keys of ``[tool.mutmut]``,
copied to ``mutants-upper/``). mutmut reads only ``[tool.mutmut]``, so for ``upper`` it is started
in-process with its configuration reader pointed at the merged table (``_mutmut``).
"""

from __future__ import annotations

import argparse
import ast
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

PLANTED = (
    "puma_pin.dynamics.interface.x_friction_torque__mutmut_2",
    "tests/dynamics/test_interface.py",
)
"""A mutant and a test file that must catch it (``mutmut show`` prints the change)."""

LAYERS = {
    "numerics": (BOOTSTRAP, PLANTED),
    "upper": (
        "puma_pin.study.findings.x_verdict__mutmut_1",
        ("puma_pin.study.findings.x_verdict__mutmut_1", "tests/study/test_findings.py"),
    ),
}
"""Per set of layers: the bootstrap mutant and the planted mutant with the test that catches it."""
LAYER = "numerics"
"""The set of layers of this invocation (``--layers``); ``MUTANTS`` is its copy."""

_LAUNCH = """
import sys, tomllib
from pathlib import Path
import mutmut.configuration as configuration
table = tomllib.loads(Path(sys.argv[1]).read_text())["tool"]["mutmut"]
merged = {**table, **table[sys.argv[2]]}
configuration._config_reader = lambda: lambda key, default: merged.get(key, default)
from mutmut.__main__ import cli
sys.argv = ["mutmut", *sys.argv[3:]]
cli()
"""


def _config() -> dict[str, object]:
    """``[tool.mutmut]`` with the current layers' overrides applied."""
    tool = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]
    table: dict[str, object] = tool["mutmut"]
    overrides = table.get(LAYER, {}) if LAYER != "numerics" else {}
    assert isinstance(overrides, dict)
    return {**table, **overrides}


_WORDS = re.compile(r"[A-Za-z]{2,}\s+[A-Za-z]{2,}")
"""Prose: two words. A string literal holding it is a sentence, a help text or a message."""


def _fields(node: ast.AST) -> tuple[object, ...]:
    return (type(node), *(v for f, v in ast.iter_fields(node) if not isinstance(v, ast.AST | list)))


def text_mutants(where: Path | None = None) -> set[str]:
    """The mutants whose only change is the wording of one prose literal (``_WORDS``): mutmut's
    ``XX`` around it or its case changed, in a sentence of a report, a help text or a message.
    Found by comparing each mutant's function with the original, node by node."""
    out = set()
    for path in sorted((where or MUTANTS).glob("src/**/*.py")):
        if not path.with_name(path.name + ".meta").exists():
            continue
        module = ".".join(path.relative_to((where or MUTANTS) / "src").with_suffix("").parts)
        funcs = {
            n.name: n
            for n in ast.walk(ast.parse(path.read_text()))
            if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef) and "__mutmut_" in n.name
        }
        for name, node in funcs.items():
            orig = funcs.get(name.rsplit("__mutmut_", 1)[0] + "__mutmut_orig")
            if orig is None or node is orig:
                continue
            a, b = list(ast.walk(orig))[1:], list(ast.walk(node))[1:]  # the names differ
            if len(a) != len(b):
                continue
            changed = [(x, y) for x, y in zip(a, b, strict=True) if _fields(x) != _fields(y)]
            if (
                len(changed) == 1
                and isinstance(changed[0][0], ast.Constant)
                and isinstance(changed[0][0].value, str)
                and _WORDS.search(changed[0][0].value)
            ):
                out.add(f"{module}.{name}")
    return out


def _mutated_modules() -> tuple[str, ...]:
    """Module-name prefixes of the files the current layers mutate (``only_mutate``)."""
    patterns = _config()["only_mutate"]
    assert isinstance(patterns, list)
    return tuple(
        p.removeprefix("src/").removesuffix("*").removesuffix(".py").replace("/", ".")
        for p in patterns
    )


def _ignored_users() -> list[str]:
    """Test files the layers' test selection (``pytest_add_cli_args_test_selection``) leaves
    out although they import a mutated package (by name, or ``cli`` from ``puma_pin``)."""
    selection = _config().get("pytest_add_cli_args_test_selection", [])
    assert isinstance(selection, list)
    ignored = [a.removeprefix("--ignore=") for a in selection if a.startswith("--ignore=")]
    packages = "|".join(re.escape(m.rstrip(".")) for m in _mutated_modules())
    uses = re.compile(rf"({packages})\b|from puma_pin import [^\n]*\bcli\b")
    return [name for name in ignored if uses.search((ROOT / name).read_text())]


def _mutmut(*args: str) -> list[str]:
    """The command running mutmut ``args`` with the current layers' configuration."""
    if LAYER == "numerics":
        return ["mutmut", *args]
    return [sys.executable, "-c", _LAUNCH, str(ROOT / "pyproject.toml"), LAYER, *args]


SAMPLED = {
    "puma_pin.dynamics.explicit.x__mass_entries",
    "puma_pin.dynamics.explicit.x__velocity_entries",
    "puma_pin.dynamics.explicit.x__gravity_entries",
}
"""Functions whose mutants are sampled more thinly (one in ``2 * EVERY``)."""
EVERY = 4

KILLED = {1, 3, 36, 24, -24, 152, 255}  # a failing test, a pytest error, a timeout (SIGXCPU)
TIMEOUT = {36, 24, -24, 152, 255}  # killed by mutmut's time limit: reported on their own
SURVIVED = {0, 5, 33}  # every selected test passed, or no test executes the function
_NAME = re.compile(r"^(?P<func>.+)__mutmut_(?P<num>\d+)$")


def _results(where: Path | None = None) -> dict[str, int | None]:
    out: dict[str, int | None] = {}
    for meta in sorted((where or MUTANTS).glob("src/**/*.py.meta")):
        out.update(json.loads(meta.read_text())["exit_code_by_key"])
    return out


def selected(names: list[str], residue: int = 1) -> list[str]:
    """The mutants a run checks: those numbered ``residue`` modulo ``EVERY`` in each function
    (modulo ``2 EVERY`` in the SAMPLED ones). Residue 1 is the sample of record; another residue
    is a disjoint hold-out sample, a check that tests written against the first generalise."""
    out = []
    for name in names:
        m = _NAME.match(name)
        every = 2 * EVERY if m is not None and m["func"] in SAMPLED else EVERY
        if m is None or int(m["num"]) % every == residue:
            out.append(name)
    return out


def module_of(name: str) -> str:
    """``puma_pin.dynamics.explicit.x_f__mutmut_3`` -> ``puma_pin.dynamics.explicit``."""
    return name.split(".x", 1)[0] if ".x" in name else name.rsplit(".", 1)[0]


def run(
    workers: int, fresh: bool, rerun: str | None, residue: int, only: list[str] | None = None
) -> None:
    # CI: the CI Hypothesis profile (derandomised). PUMA_PIN_COMPILED=0: numba cannot compile
    # mutmut's trampolines around the explicit model's formula functions (the NumPy path runs).
    env = {**os.environ, "CI": "true", "PUMA_PIN_COMPILED": "0"}
    for name in _ignored_users():
        print(f"warning: {name} imports the mutated layers but the test selection leaves it out")
    if fresh and MUTANTS.exists():
        shutil.rmtree(MUTANTS)
    MUTANTS.mkdir(exist_ok=True)
    if not (MUTANTS / "models").is_symlink():  # as in the checkout: models -> src/puma_pin/models
        if (MUTANTS / "models").exists():
            shutil.rmtree(MUTANTS / "models")
        (MUTANTS / "models").symlink_to(Path("src") / "puma_pin" / "models")
    if not _results():
        subprocess.run(
            _mutmut("run", "--max-children", str(workers), LAYERS[LAYER][0]),
            cwd=ROOT,
            env=env,
            check=True,
        )
    results = _results()
    names = [
        n
        for n in selected(sorted(results), residue)
        if (results[n] is None or (rerun == "survived" and results[n] in SURVIVED))
        and (not only or any(module_of(n).startswith("puma_pin." + m) for m in only))
    ]
    if not names:
        print("every selected mutant has a result; see `python tools/mutation.py report`")
        return
    subprocess.run(
        _mutmut("run", "--max-children", str(workers), *names), cwd=ROOT, env=env, check=True
    )


def check() -> None:
    name, test = LAYERS[LAYER][1]
    env = {**os.environ, "CI": "true", "PUMA_PIN_COMPILED": "0", "PYTHONPATH": str(MUTANTS / "src")}
    code = "import puma_pin; print(puma_pin.__file__)"
    where = subprocess.run(
        [sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True
    ).stdout.strip()
    if not where.startswith(str(MUTANTS)):
        sys.exit(f"the tests would import {where}, not the mutated copy in {MUTANTS}")
    pytest = [sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", test]
    clean = subprocess.run(pytest, cwd=MUTANTS, env=env, capture_output=True)
    planted = subprocess.run(
        pytest, cwd=MUTANTS, env={**env, "MUTANT_UNDER_TEST": name}, capture_output=True
    )
    print(f"imports {where}; clean run exit {clean.returncode}, {name}: exit {planted.returncode}")
    if clean.returncode != 0 or planted.returncode == 0:
        sys.exit("the planted mutant was not caught (or the clean tests fail): set-up broken")


def survivors(only: list[str] | None, residue: int) -> None:
    """The sampled mutants that survived and are not reviewed, one name per line."""
    results = _results()
    reviewed = tomllib.loads(EQUIVALENT.read_text()) if EQUIVALENT.exists() else {}
    known = set(reviewed.get("equivalent", {})) | set(reviewed.get("untestable", {}))
    prefixes = tuple(reviewed.get("untestable_code", {}))
    for name in selected(sorted(results), residue):
        if (
            results[name] in SURVIVED
            and name not in known
            and not name.startswith(prefixes)
            and (not only or any(module_of(name).startswith("puma_pin." + m) for m in only))
        ):
            print(name)


_KILL = """
import json, os, signal, sys
import pytest
import importlib, pkgutil, hypothesis, matplotlib.pyplot, puma_pin
for m in pkgutil.walk_packages(puma_pin.__path__, "puma_pin."):  # imported once; a run forks
    if m.name.startswith(("puma_pin.cli", "puma_pin.report", "puma_pin.study")):
        importlib.import_module(m.name)
from mutmut.mutation.trampoline import set_mutant_under_test
timeout, args, names = int(sys.argv[1]), json.loads(sys.argv[2]), sys.argv[3:]
for name in ["", *names]:
    pid = os.fork()
    if pid == 0:
        set_mutant_under_test(name)
        sys.stdout = sys.stderr = open(os.devnull, "w")
        signal.alarm(timeout)  # SIGALRM ends the child: a timeout counts as a kill
        os._exit(int(pytest.main(args)))
    _, status = os.waitpid(pid, 0)
    print(name or "clean", os.waitstatus_to_exitcode(status), flush=True)
"""


def kill(items: list[str], record: bool, timeout: int) -> None:
    """Run some tests (paths, from any checkout) on the mutated copy with each named mutant
    active in turn, and once with none: do these tests kill these survivors? ``items`` are
    mutant names then test paths. One process imports the package once and forks a pytest run
    per mutant (as mutmut does). With ``record`` each result is written to the mutant's ``.meta``
    file (:func:`_record`)."""
    names = [i for i in items if "__mutmut_" in i]
    tests = [str(Path(t).resolve()) for t in items if "__mutmut_" not in t]
    if not names or not tests:
        sys.exit("kill takes mutant names, then test paths")
    env = {**os.environ, "CI": "true", "PUMA_PIN_COMPILED": "0", "PYTHONPATH": str(MUTANTS / "src")}
    args = _config()["pytest_add_cli_args"]
    assert isinstance(args, list)
    selection = [a for a in args if not a.startswith("--ignore")]
    pytest = json.dumps(["-x", *selection, *tests])
    with subprocess.Popen(
        [sys.executable, "-c", _KILL, str(timeout), pytest, *names],
        cwd=MUTANTS, env=env, stdout=subprocess.PIPE, text=True,
    ) as child:  # fmt: skip
        assert child.stdout is not None
        for line in child.stdout:  # one line per run, as it ends
            name, code = line.split()
            if name == "clean" and code != "0":
                child.kill()
                sys.exit("the tests fail with no mutant active")
            if name != "clean":
                print(f"{name}: {'killed' if code != '0' else 'SURVIVED'}", flush=True)
                if record:
                    _record(name, 0 if code == "0" else 1)


def _record(name: str, code: int) -> None:
    """Write mutant ``name``'s result to its ``.meta`` file as mutmut would: 1 (a test failed,
    a timeout included) or 0 (every test passed; on a mutant that had no result the tests
    given are then the only ones it was run against, so the score is a lower bound)."""
    for meta in sorted(MUTANTS.glob("src/**/*.py.meta")):
        data = json.loads(meta.read_text())
        if name in data["exit_code_by_key"]:
            data["exit_code_by_key"][name] = code
            meta.write_text(json.dumps(data, indent=4))
            return


def _functions(path: Path) -> dict[str, str]:
    """The functions of a module, by mutmut's mangled name (``x_f``, ``xǁClassǁm``), each as
    its code without its docstring (a mutated copy's ``__mutmut_orig`` under the plain name)."""
    out = {}
    for node in ast.parse(path.read_text()).body:
        pairs = [("x_", node)] if isinstance(node, ast.FunctionDef) else []
        if isinstance(node, ast.ClassDef):
            pairs = [(f"xǁ{node.name}ǁ", n) for n in node.body if isinstance(n, ast.FunctionDef)]
        for prefix, f in pairs:
            body = f.body[1:] if ast.get_docstring(f) is not None else f.body
            code = ast.dump(ast.Module(body=body, type_ignores=[]))
            if f.name.endswith("__mutmut_orig"):  # over the trampoline of the same name
                out[f.name.removesuffix("__mutmut_orig")] = code
            elif "__mutmut_" not in f.name:
                out.setdefault(prefix + f.name, code)
    return out


def stale(apply: bool) -> None:
    """The mutants of functions whose code (docstring aside) differs between the mutated copy
    and the checkout: their results describe code that no longer exists. With ``apply`` their
    results are voided (not run), as mutmut does on its next run for a changed function."""
    results = _results()
    for meta in sorted(MUTANTS.glob("src/**/*.py.meta")):
        source = ROOT / meta.relative_to(MUTANTS).with_suffix("")
        old, new = _functions(meta.with_suffix("")), _functions(source)
        data = json.loads(meta.read_text())
        void = []
        for name, code in data["exit_code_by_key"].items():
            f = name.rsplit(".", 1)[1].rsplit("__mutmut_", 1)[0]
            if code is not None and old.get(f) != new.get(f):
                void.append(name)
        for name in void:
            print(name, results[name])
        if apply and void:
            data["exit_code_by_key"].update(dict.fromkeys(void))
            meta.write_text(json.dumps(data, indent=4))


def report(markdown: bool, residue: int, where: Path | None) -> None:
    """Per module (and, beyond the numerics, per layer) the counts and the score. Beyond the
    numerics the surviving text mutants (:func:`text_mutants`) have a column of their own and
    a second score counts them as survived."""
    results = _results(where)
    reviewed = tomllib.loads(EQUIVALENT.read_text()) if EQUIVALENT.exists() else {}
    equivalent, untestable = reviewed.get("equivalent", {}), reviewed.get("untestable", {})
    prefixes = tuple(reviewed.get("untestable_code", {}))
    ours = _mutated_modules()
    listed = {n for n in set(equivalent) | set(untestable) if n.startswith(ours)}
    stale = sorted(listed - set(results))
    if stale:
        sys.exit(f"equivalent mutants that no longer exist (review the list): {stale}")
    with_text = LAYER != "numerics"
    text = text_mutants(where) if with_text else set()
    rows: dict[str, Counter[str]] = {}
    for name in selected(sorted(results), residue):
        code = results[name]
        c = rows.setdefault(module_of(name), Counter())
        if code in KILLED:
            c["killed"] += 1
            c["timeout"] += code in TIMEOUT
            if name in equivalent or name in untestable:
                print(f"warning: {name} is listed as equivalent or untestable but was killed")
        elif name in equivalent:
            c["equivalent"] += 1
        elif name in untestable or name.startswith(prefixes):
            c["untestable"] += 1
        elif code in SURVIVED:
            c["text" if name in text else "survived"] += 1
        else:
            c["not run" if code is None else "other"] += 1
    total: Counter[str] = Counter()
    layers: dict[str, Counter[str]] = {}
    lines = []
    head = ("module", "killed", "(timeout)", "survived", "equivalent", "untestable", "not run",
            "score")  # fmt: skip
    if with_text:
        head = (*head[:4], "text", *head[4:], "text as survived")
    for module, c in sorted(rows.items()):
        total.update(c)
        layers.setdefault(".".join(module.split(".")[:2]), Counter()).update(c)
        lines.append((module, *_cells(c, with_text)))
    if with_text:
        bold = "**{}**" if markdown else "{}"
        lines += [
            (bold.format(k + " (layer)"), *_cells(c, True)) for k, c in sorted(layers.items())
        ]
    lines.append(("**all**" if markdown else "all", *_cells(total, with_text)))
    if markdown:
        print("| " + " | ".join(head) + " |")
        print("|" + "---|" * len(head))
        for row in lines:
            print("| " + " | ".join(row) + " |")
    else:
        for row in [head, *lines]:
            print(f"{row[0]:<40}" + "".join(f"{x:>11}" for x in row[1:]))


def equivalents() -> None:
    """The reviewed survivors as a Markdown list, for docs/mutation.md."""
    reviewed = tomllib.loads(EQUIVALENT.read_text())
    for table in ("equivalent", "untestable", "untestable_code"):
        if not reviewed.get(table):
            continue
        print(f"\n{table.capitalize().replace('_', ' ')}:\n")
        for name, reason in reviewed.get(table, {}).items():
            print(f"* `{name.removeprefix('puma_pin.')}`: {reason}")


def _cells(c: Counter[str], with_text: bool = False) -> tuple[str, ...]:
    def score(*survived: str) -> str:
        scored = c["killed"] + sum(c[k] for k in survived)
        return f"{100.0 * c['killed'] / scored:.1f} %" if scored else "-"

    survived = str(c["survived"] + c["other"])
    rest = (str(c["equivalent"]), str(c["untestable"]), str(c["not run"]))
    if with_text:
        return (str(c["killed"]), str(c["timeout"]), survived, str(c["text"]), *rest,
                score("survived", "other"), score("survived", "other", "text"))  # fmt: skip
    return (str(c["killed"]), str(c["timeout"]), survived, *rest, score("survived", "other"))


def main() -> None:
    global LAYER, MUTANTS
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--layers", choices=sorted(LAYERS), default="numerics",
                        help="which set of layers (each has its own copy and results)")  # fmt: skip
    sub = parser.add_subparsers(dest="command", required=True)
    r = sub.add_parser("run")
    r.add_argument("--workers", type=int, default=2)
    r.add_argument("--fresh", action="store_true", help="delete mutants/ first")
    r.add_argument("--rerun", choices=["survived"], help="run the survivors again")
    r.add_argument("--residue", type=int, default=1, help="which sample (1: of record)")
    r.add_argument("--only", nargs="+", help="module prefixes, e.g. control sim model.urdf")
    sub.add_parser("check")
    v = sub.add_parser("survivors", help="the sampled survivors not yet reviewed")
    v.add_argument("--only", nargs="+", help="module prefixes")
    v.add_argument("--residue", type=int, default=1)
    k = sub.add_parser("kill", help="run some tests against some mutants")
    k.add_argument("items", nargs="+", metavar="NAME... TESTS...")
    k.add_argument("--record", action="store_true", help="write the results to the .meta files")
    k.add_argument("--timeout", type=int, default=120, help="seconds per mutant")
    sub.add_parser("equivalents")
    t = sub.add_parser("stale", help="results of functions changed since the copy was made")
    t.add_argument("--apply", action="store_true", help="void them (not run)")
    w = sub.add_parser("show", help="mutmut show, with these layers' configuration")
    w.add_argument("names", nargs="+")
    p = sub.add_parser("report")
    p.add_argument("--markdown", action="store_true")
    p.add_argument("--residue", type=int, default=1, help="which sample (1: of record)")
    p.add_argument("--results", type=Path, help="a kept copy of mutants/ (or mutants-upper/)")
    args = parser.parse_args()
    LAYER = args.layers
    MUTANTS = ROOT / str(_config().get("mutants_dir", "mutants"))
    if args.command == "run":
        run(args.workers, args.fresh, args.rerun, args.residue, args.only)
    elif args.command == "survivors":
        survivors(args.only, args.residue)
    elif args.command == "kill":
        kill(args.items, args.record, args.timeout)
    elif args.command == "check":
        check()
    elif args.command == "equivalents":
        equivalents()
    elif args.command == "stale":
        stale(args.apply)
    elif args.command == "show":
        for name in args.names:
            subprocess.run(_mutmut("show", name), cwd=ROOT, check=True)
    else:
        report(args.markdown, args.residue, args.results)


if __name__ == "__main__":
    main()
