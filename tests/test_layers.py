"""The package's layering: imports only go down, Pinocchio stays in its backend, no cycles."""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

import puma_pin

ROOT = Path(puma_pin.__file__).resolve().parent

LAYERS = {
    "_checks": -1,  # private helpers every layer may use
    "_io": -1,
    "_table": -1,
    "model": 0,
    "kinematics": 1,
    "dynamics": 2,
    "trajectory": 2,
    "control": 3,
    "sim": 4,
    "identify": 5,
    "study": 6,
    "report": 7,
    "cli": 8,
    "__init__": 9,  # the package root re-exports everything, lazily
    "__main__": 9,
}
"""Top-level part of the package -> layer; a module may import only lower layers or its own part
(dynamics and trajectory are siblings: neither imports the other)."""

PINOCCHIO_ALLOWED = ("dynamics.pinocchio_backend", "dynamics.backends", "study", "cli")


def _modules() -> dict[str, Path]:
    out = {}
    for path in sorted(ROOT.rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__" and len(parts) > 1:
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


MODULES = _modules()


def _imports(name: str, path: Path) -> list[tuple[str, int]]:
    """(absolute module below puma_pin or an outside package, line) of every import."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = []
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            found += [(a.name, node.lineno) for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level == 0:
                base = node.module or ""
                if base == "puma_pin" or base.startswith("puma_pin."):
                    base = base.removeprefix("puma_pin").lstrip(".")
                    targets = [f"{base}.{a.name}".lstrip(".") for a in node.names]
                    found += [(t if t in MODULES else base, node.lineno) for t in targets]
                else:
                    found.append((base, node.lineno))
            else:
                up = package[: len(package) - (node.level - 1)]
                base = ".".join([*up, *([node.module] if node.module else [])])
                for a in node.names:
                    full = f"{base}.{a.name}".strip(".")
                    found.append((full if full in MODULES else base, node.lineno))
    return found


def _part(module: str) -> str:
    return module.split(".")[0]


def test_every_part_has_a_layer() -> None:
    assert {_part(m) for m in MODULES} <= set(LAYERS)


@pytest.mark.parametrize("name", sorted(MODULES))
def test_imports_go_down(name: str) -> None:
    here = _part(name)
    for target, line in _imports(name, MODULES[name]):
        if target not in MODULES and _part(target) not in LAYERS:
            continue  # outside the package
        there = _part(target)
        if there == here or LAYERS[there] < 0:
            continue
        assert LAYERS[there] < LAYERS[here], f"{name}:{line} imports {target} (layer {there})"


@pytest.mark.parametrize("name", sorted(MODULES))
def test_pinocchio_only_where_allowed(name: str) -> None:
    if name.startswith(PINOCCHIO_ALLOWED):
        return
    for target, line in _imports(name, MODULES[name]):
        assert not target.startswith("pinocchio"), f"{name}:{line} imports {target}"


def test_no_import_cycles() -> None:
    graph = {
        m: {t for t, _ in _imports(m, p) if t in MODULES and t != m} for m, p in MODULES.items()
    }
    state: dict[str, int] = {}

    def visit(m: str, trail: list[str]) -> None:
        state[m] = 1
        for t in graph[m]:
            if t.startswith(f"{m}."):
                continue  # a package importing its own submodules
            if state.get(t) == 1:
                cycle = trail[trail.index(t) :] if t in trail else [t]
                raise AssertionError(f"import cycle: {' -> '.join([*cycle, t])}")
            if t not in state:
                visit(t, [*trail, t])
        state[m] = 2

    for m in graph:
        if m not in state:
            visit(m, [m])


def test_the_test_sees_an_upward_import(tmp_path: Path) -> None:
    bad = tmp_path / "forward.py"
    bad.write_text("from ..dynamics.interface import Dynamics\n", encoding="utf-8")
    assert ("dynamics.interface", 1) in _imports("kinematics.forward", bad)


@pytest.mark.parametrize(
    "module",
    [
        "puma_pin",
        "puma_pin.dynamics.explicit",
        "puma_pin.dynamics.recursive",
        "puma_pin.dynamics.lagrange_euler",
        "puma_pin.kinematics.inverse",
        "puma_pin.trajectory.cartesian",
    ],
)
def test_importing_does_not_load_pinocchio(module: str) -> None:
    code = (
        f"import sys, {module}\n"
        "from puma_pin import ExplicitDynamics, NewtonEulerDynamics, inverse_kinematics\n"
        "sys.exit('pinocchio' in sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code], check=False).returncode == 0


def test_public_names_resolve_and_pinocchio_loads_on_use() -> None:
    for name in puma_pin.__all__:
        assert getattr(puma_pin, name) is not None
    with pytest.raises(AttributeError, match="no attribute 'nope'"):
        _ = puma_pin.nope  # type: ignore[attr-defined]
    assert puma_pin.__version__ and puma_pin.__version__[0].isdigit()
