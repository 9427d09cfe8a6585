"""The explicit model in SIMD lanes: many arms at once, the arm index innermost (numba).

The compiled path (:mod:`.compiled`) runs one arm after another, scalar code per arm. Here the
same arithmetic runs over *lanes*: structure of arrays, one arm per lane, so each formula is
applied to 4 arms per AVX2 instruction. Nothing here holds a formula either:

* the unique entries are the explicit model's own formula functions (``_mass_entries``,
  ``_velocity_entries``, ``_gravity_entries``), compiled unchanged by numba for one lane;
* the contractions are the explicit model's plans, the source :mod:`.explicit` runs in Python
  (``_contraction_source``), with ``tau[i]`` turned into a local accumulator (:class:`_Locals`);
* the Cholesky solve is :func:`~.interface.cholesky_solve`'s own generated source, its "not
  positive definite" exit turned into a flag, so that the lane loop has no branch;
* one generated loop per driver calls them lane by lane; numba inlines them and LLVM vectorises
  the loop (``inspect_asm`` shows packed ``vmulpd``/``vfmadd...pd`` on ``ymm`` registers: see
  ``benchmarks/RESULTS.md``). The trigonometry runs first, in a loop of its own.

Two variants come from the same generator:

* **exact** (:class:`LaneKernel`'s default, the engine's): libm's ``sin`` and ``cos`` (scalar:
  calls cannot be vectorised) and no fast-math flag at all. The same operations in the same
  order as the NumPy path, so the same numbers, bit for bit (tests prove it): a study's or a
  run's numbers do not depend on whether its arms ran in lanes;
* **fast** (the engine's with ``PUMA_PIN_LANES=fast``, :data:`ENVIRONMENT_VARIABLE`): ``sin``
  and ``cos`` by :func:`sincos`, a branch-free Cody-Waite reduction and the
  fdlibm kernels, which the vectoriser widens (libm's calls cost more than the rest of the
  model), lanes with ``|q| >`` :data:`TRIG_LIMIT` redone by the compiled path's one-arm calls;
  and the formulas (never the Cholesky) compiled with ``fastmath={"contract"}``: products and
  sums fuse into FMA instructions. No other fast-math flag: NaN, infinities and signed zeros
  keep IEEE semantics. The results equal the NumPy path to about 1e-15 relative (the tests
  hold them to 1e-12).

Either way a lane's numbers do not depend on which arms share its batch (the vectorised body
and the scalar remainder perform the same operations; tested).

Without numba the lanes are not available (:func:`available`); the callers keep the compiled or
NumPy path.
"""

from __future__ import annotations

import ast
import functools
import hashlib
import inspect
import os
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from .._checks import FloatArray
from . import compiled as _compiled
from . import explicit as _explicit
from .explicit import CompiledExplicitKernel
from .interface import SingularMassMatrix, _cholesky_source

__all__ = [
    "ENVIRONMENT_VARIABLE",
    "TRIG_LIMIT",
    "LaneKernel",
    "available",
    "build",
    "enabled",
    "fast",
    "lane_functions",
    "sincos",
]

TRIG_LIMIT = 1.0e5
"""Joint angles (rad) beyond which a lane's trigonometry is libm's (the short reduction of
:func:`sincos` is accurate below it)."""


def available() -> bool:
    """Whether numba can be imported (the lanes need it, as the compiled path does)."""
    return _compiled.available()


# fdlibm (e_rem_pio2.c, k_sin.c, k_cos.c): 2/pi, pi/2 in a 33-bit head and its tail, and the
# minimax coefficients of sin and cos on [-pi/4, pi/4].
_INV_PIO2 = 6.36619772367581382433e-01
_PIO2_1 = 1.57079632673412561417e00
_PIO2_1T = 6.07710050650619224932e-11
_S = (
    -1.66666666666666324348e-01,
    8.33333333332248946124e-03,
    -1.98412698298579493134e-04,
    2.75573137070700676789e-06,
    -2.50507602534068634195e-08,
    1.58969099521155010221e-10,
)
_C = (
    4.16666666666666019037e-02,
    -1.38888888888741095749e-03,
    2.48015872894767294178e-05,
    -2.75573143513906633035e-07,
    2.08757232129817482790e-09,
    -1.13596475577881948265e-11,
)


def sincos(x: float) -> tuple[float, float]:
    """``(sin x, cos x)`` without a branch: ``x = n pi/2 + r``, fdlibm's kernels on ``r``, the
    quadrant ``n mod 4`` chosen by selects. Within 4.4e-16 (two units in the last place of
    1.0) of libm's for ``|x| <=`` :data:`TRIG_LIMIT`; NaN for NaN and infinities.

    >>> s, c = sincos(2.0)
    >>> bool(abs(s - np.sin(2.0)) < 1e-15), bool(abs(c - np.cos(2.0)) < 1e-15)
    (True, True)
    """
    n = np.floor(x * _INV_PIO2 + 0.5)
    r = (x - n * _PIO2_1) - n * _PIO2_1T
    z = r * r
    s1, s2, s3, s4, s5, s6 = _S
    sin_r = r + r * z * (s1 + z * (s2 + z * (s3 + z * (s4 + z * (s5 + z * s6)))))
    c1, c2, c3, c4, c5, c6 = _C
    hz = 0.5 * z
    w = 1.0 - hz
    cos_r = w + (
        ((1.0 - w) - hz) + z * z * (c1 + z * (c2 + z * (c3 + z * (c4 + z * (c5 + z * c6)))))
    )
    quadrant = n - 4.0 * np.floor(0.25 * n)  # 0, 1, 2 or 3
    odd = (quadrant == 1.0) | (quadrant == 3.0)
    s = cos_r if odd else sin_r
    c = sin_r if odd else cos_r
    s = -s if quadrant >= 2.0 else s
    c = -c if (quadrant == 1.0) | (quadrant == 2.0) else c
    return s, c


class _Locals(ast.NodeTransformer):
    """``tau[i]`` -> ``t{i}`` (a local, so lanes keep their accumulators in registers)."""

    def visit_Subscript(self, node: ast.Subscript) -> ast.AST:
        self.generic_visit(node)
        if isinstance(node.value, ast.Name) and node.value.id == "tau":
            assert isinstance(node.slice, ast.Constant) and isinstance(node.slice.value, int)
            return ast.Name(id=f"t{node.slice.value}", ctx=node.ctx)
        return node


def _lane_contraction(text: str) -> str:
    """A contraction's source (``name(tau, values, motion)``, in place) as a function of
    tuples returning the new ``tau``: the same operations in the same order."""
    tree = ast.parse(text)
    fn = tree.body[0]
    assert isinstance(fn, ast.FunctionDef)
    fn.body = [
        ast.parse(", ".join(f"t{i}" for i in range(6)) + ", = tau").body[0],
        *_Locals().visit(tree).body[0].body,
        ast.parse("return (" + ", ".join(f"t{i}" for i in range(6)) + ",)").body[0],
    ]
    return ast.unparse(ast.fix_missing_locations(tree)) + "\n"


class _Flag(ast.NodeTransformer):
    """``if not s > 0.0: return None`` -> ``ok = ok & (s > 0.0)``; ``return [x...]`` ->
    ``return (x...), ok``."""

    def visit_If(self, node: ast.If) -> ast.AST:
        test = node.test
        assert isinstance(test, ast.UnaryOp) and isinstance(test.op, ast.Not)
        return ast.parse(f"ok = ok & ({ast.unparse(test.operand)})").body[0]

    def visit_Return(self, node: ast.Return) -> ast.AST:
        assert isinstance(node.value, ast.List)
        items = ", ".join(ast.unparse(e) for e in node.value.elts)
        return ast.parse(f"return ({items},), ok").body[0]


def _lane_cholesky(n: int) -> str:
    """:func:`~.interface.cholesky_solve`'s source for n x n floats, without its branch:
    ``solve_n(a, b) -> (x, ok)``; the same operations in the same order."""
    tree = ast.parse(_cholesky_source(n, rows=False))
    fn = tree.body[0]
    assert isinstance(fn, ast.FunctionDef)
    fn.body = [ast.parse("ok = True").body[0], *_Flag().visit(tree).body[0].body]
    return ast.unparse(ast.fix_missing_locations(tree)) + "\n"


Map = Sequence[tuple[str, int, int, int, float]]

_OPTIONS = 'error_model="numpy", boundscheck=False'
_DRIVER = '@njit("{sig}", cache=True, ' + _OPTIONS + ', fastmath={{"contract"}})'
_FAST = f'@njit({_OPTIONS}, fastmath={{"contract"}}, forceinline=True)'
_STRICT = f"@njit({_OPTIONS}, forceinline=True)"
"""The drivers (loops over lanes, cached on disk), the functions they inline (not cached: a
function loaded from numba's cache is machine code, which LLVM cannot inline), and the Cholesky
solve (inlined too, without fast-math flags)."""


def _tuple(items: Sequence[str]) -> str:
    return "(" + ", ".join(items) + ",)"


def _loads(name: str, rows: Sequence[int], lane: str = "i") -> str:
    return _tuple([f"{name}[{r}, {lane}]" for r in rows])


_LANE = f"""
{_FAST}
def inverse_lane(t, kk, qd, qdd, v, c, cn, friction):
    m = motion(qd, qdd)
    tau = friction_lane(qd, v, c, cn, friction)
    tau = contract_mass(tau, mass_entries(t, kk), m)
    tau = contract_velocity(tau, velocity_entries(t, kk), m)
    return contract_gravity(tau, gravity_entries(t, kk), m)


{_FAST}
def bias_lane(t, kk, qd, v, c, cn, friction):
    m = motion(qd, (0.0, 0.0, 0.0, 0.0, 0.0, 0.0))
    tau = friction_lane(qd, v, c, cn, friction)
    tau = contract_velocity(tau, velocity_entries(t, kk), m)
    return contract_gravity(tau, gravity_entries(t, kk), m)


{_FAST}
def forward_lane(t, kk, qd, tau, v, c, cn, friction):
    h = bias_lane(t, kk, qd, v, c, cn, friction)
    b = (tau[0] - h[0], tau[1] - h[1], tau[2] - h[2], tau[3] - h[3], tau[4] - h[4], tau[5] - h[5])
    return solve_6(mass_tuple(mass_entries(t, kk)), b)
"""

_ARGS = {
    "qd": "qd{s} = " + _loads("qd", range(6)),
    "qdd": "qdd{s} = " + _loads("qdd", range(6)),
    "tau": "tau{s} = " + _loads("tau", range(6)),
    "f": "; ".join(f"{x}{{s}} = " + _loads(x, range(6), "{j}") for x in ("v", "c", "cn")),
}


_A2 = "f8[:, ::1]"
_ONE = "q[:, i].copy(), qd[:, i].copy()"
_ONE_F = "k[:, j].copy(), v[:, j].copy(), np.concatenate((c[:, j], cn[:, j])), friction"
_ONE_ROW = "q[:, i].copy().reshape((1, 6)), k[:, j].copy().reshape((1, 33))"
"""The arguments of the compiled path's one-arm calls at lane i (constants and friction j)."""


def _loop(
    head: str, needs: Sequence[str], call: str, store: Sequence[str], fix: Sequence[str],
    exact: bool,
) -> list[str]:  # fmt: skip
    """A driver: the trigonometry of every lane, ``call`` for every lane (constants and
    friction shared or per lane, index ``j``), then (fast lanes only) ``fix`` for the lanes whose
    angles exceed :data:`TRIG_LIMIT` (the compiled path's one-arm functions, libm's
    trigonometry). Arrays are read and written here only: the functions called see floats (so
    the loop has no reference counting)."""

    def body(j: str, s: str) -> tuple[list[str], list[str]]:
        """(the loads of constants and friction, the loop's body): each loop its own names
        (numba wants one definition of a tuple per name)."""
        per_arm = ["kk{s} = " + _loads("k", range(33), "{j}")] + (["{f}"] if "f" in needs else [])
        lines = ["t{s} = " + _loads("tt", range(10))]
        lines += [_ARGS[x] for x in needs if x != "f"] + [f"r{{s}} = {call}", *store]
        fmt = {"s": s, "j": j}
        return [x.format(f=_ARGS["f"], **fmt).format(**fmt) for x in per_arm], [
            x.format(**fmt) for x in lines
        ]

    shared, own = body("0", "_a"), body("i", "_b")
    args = head[head.index("(") + 1 : head.index(")")].split(", ")
    types = {"friction": "boolean", "ok": "b1[::1]"}
    if head.startswith("def mass"):
        types["out"] = "f8[:, :, ::1]"
    sig = "void(" + ", ".join(types.get(a, _A2) for a in args) + ")"
    return [
        _DRIVER.format(sig=sig),
        head,
        "    n = q.shape[1]",
        "    tt = np.empty((10, n))  # the trigonometry first: libm's calls are not vectorised",
        "    for i in range(n):",
        "        t = trig(q[1, i], q[2, i], q[3, i], q[4, i])",
        *(f"        tt[{r}, i] = t[{r}]" for r in range(10)),
        "    if k.shape[1] == 1:  # shared: loaded once",
        *(f"        {x}" for x in shared[0]),
        "        for i in range(n):",
        *(f"            {x}" for x in shared[1]),
        "    else:",
        "        for i in range(n):",
        *(f"            {x}" for x in own[0] + own[1]),
        *([] if exact else [
            "    for i in range(n):",
            "        if not (abs(q[1, i]) <= LIMIT and abs(q[2, i]) <= LIMIT"
            " and abs(q[3, i]) <= LIMIT and abs(q[4, i]) <= LIMIT):",
            "            j = 0 if k.shape[1] == 1 else i",
            *(f"            {x}" for x in fix),
        ]),
        "",
    ]  # fmt: skip


# Rows (N, n) in, rows out: the engine's layout, transposed to lanes and back in compiled loops
# (NumPy's transposing copies would cost half as much as the model).
_ROWS = """
@njit({OPT})
def lanes_of(x):
    n, m = x.shape
    out = np.empty((m, n))
    for i in range(n):
        for r in range(m):
            out[r, i] = x[i, r]
    return out


@njit({OPT})
def rows_of(x):
    m, n = x.shape
    out = np.empty((n, m))
    for i in range(n):
        for r in range(m):
            out[i, r] = x[r, i]
    return out


@njit("{C}({R}, {R}, {R}, {K})", {OPT})
def inverse_rows(q, qd, qdd, k, v, c, cn, friction):
    out = np.empty((6, q.shape[0]))
    inverse_lanes(lanes_of(q), lanes_of(qd), lanes_of(qdd), k, v, c, cn, friction, out)
    return rows_of(out)


@njit("{C}({R}, {R}, {K})", {OPT})
def bias_rows(q, qd, k, v, c, cn, friction):
    out = np.empty((6, q.shape[0]))
    bias_lanes(lanes_of(q), lanes_of(qd), k, v, c, cn, friction, out)
    return rows_of(out)


@njit("Tuple(({C}, i8))({R}, {R}, {R}, {K})", {OPT})
def forward_rows(q, qd, tau, k, v, c, cn, friction):
    \"\"\"(qdd (n, 6), index of the first row whose mass matrix is not SPD, or -1).\"\"\"
    n = q.shape[0]
    out, ok = np.empty((6, n)), np.empty(n, np.bool_)
    forward_lanes(lanes_of(q), lanes_of(qd), lanes_of(tau), k, v, c, cn, friction, out, ok)
    for i in range(n):
        if not ok[i]:
            return rows_of(out), i
    return rows_of(out), -1


@njit("{C}({R}, {C})", {OPT})
def gravity_rows(q, k):
    out = np.empty((6, q.shape[0]))
    gravity_lanes(lanes_of(q), k, out)
    return rows_of(out)


@njit("f8[:, :, ::1]({R}, {C})", {OPT})
def mass_rows(q, k):
    n = q.shape[0]
    out = np.empty((6, 6, n))
    mass_lanes(lanes_of(q), k, out)
    a = np.empty((n, 6, 6))
    for i in range(n):
        for r in range(6):
            for s in range(6):
                a[i, r, s] = out[r, s, i]
    return a
"""


def _source(
    contractions: Sequence[str],
    a_map: Map,
    g_map: Map,
    pairs: Sequence[tuple[int, int]],
    exact: bool,
) -> str:
    """The generated lane module (see the module docstring); deterministic text. ``exact``:
    libm's trigonometry and no fast-math flag at all (the NumPy path's numbers, bit for bit)."""
    a = [["0.0"] * 6 for _ in range(6)]
    for _, i, j, u, f in a_map:
        a[i][j] = f"e[{u}]" if f == 1.0 else f"{f!r} * e[{u}]"
    g = ["0.0"] * 6
    for _, i, _, u, f in g_map:
        g[i] = f"r{{s}}[{u}]" if f == 1.0 else f"{f!r} * r{{s}}[{u}]"
    trig = "    return (s0, c0, s1, c1, s2, c2, s3, c3, s0 * c1 + c0 * s1, c0 * c1 - s0 * s1)"
    lines = [
        '"""Generated by puma_pin.dynamics.lanes from the explicit model; do not edit."""',
        "import math",
        "import numpy as np",
        "from numba import njit",
        "",
        "# injected before execution: mass_entries, velocity_entries, gravity_entries, sincos",
        "# (numba dispatchers of the explicit model's formula functions and lanes.sincos), LIMIT,",
        "# one_inverse, one_forward, one_mass, one_gravity (the compiled path's, compiled.build).",
        "",
    ]
    for text in contractions:
        lines += [_FAST, _lane_contraction(text)]
    lines += [_STRICT, _lane_cholesky(6)]
    lines += [
        _FAST,
        "def trig(a0, a1, a2, a3):",
        *(
            [
                "    s0, s1, s2, s3 = math.sin(a0), math.sin(a1), math.sin(a2), math.sin(a3)",
                "    c0, c1, c2, c3 = math.cos(a0), math.cos(a1), math.cos(a2), math.cos(a3)",
            ]
            if exact
            else [f"    s{r}, c{r} = sincos(a{r})" for r in range(4)]
        ),
        trig,
        "",
        _FAST,
        "def motion(qd, qdd):",
        "    return "
        + _tuple(
            [f"qdd[{r}]" for r in range(6)]
            + [f"qd[{j}] * qd[{k}]" for j, k in pairs]
            + [f"qd[{r}] * qd[{r}]" for r in range(6)]
            + ["1.0"]
        ),
        "",
        _FAST,
        "def coulomb(x, c, cn):",
        "    # as compiled.coulomb: c for x > 0, -cn for x < 0, 0 at rest",
        "    return c if x > 0.0 else (-cn if x < 0.0 else 0.0)",
        "",
        _FAST,
        "def friction_lane(qd, v, c, cn, friction):",
        "    if not friction:",
        "        return (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)",
        "    return "
        + _tuple([f"v[{r}] * qd[{r}] + coulomb(qd[{r}], c[{r}], cn[{r}])" for r in range(6)]),
        "",
        _FAST,
        "def mass_tuple(e):",
        "    return (" + ", ".join(_tuple(row) for row in a) + ",)",
        "",
        _LANE,
        *_loop(
            "def inverse_lanes(q, qd, qdd, k, v, c, cn, friction, out):",
            ("qd", "qdd", "f"),
            "inverse_lane(t{s}, kk{s}, qd{s}, qdd{s}, v{s}, c{s}, cn{s}, friction)",
            [f"out[{r}, i] = r{{s}}[{r}]" for r in range(6)],
            ["out[:, i] = one_inverse(" + _ONE + ", qdd[:, i].copy(), " + _ONE_F + ", True)"],
            exact,
        ),
        *_loop(
            "def bias_lanes(q, qd, k, v, c, cn, friction, out):",
            ("qd", "f"),
            "bias_lane(t{s}, kk{s}, qd{s}, v{s}, c{s}, cn{s}, friction)",
            [f"out[{r}, i] = r{{s}}[{r}]" for r in range(6)],
            ["out[:, i] = one_inverse(" + _ONE + ", np.zeros(6), " + _ONE_F + ", False)"],
            exact,
        ),
        *_loop(
            "def forward_lanes(q, qd, tau, k, v, c, cn, friction, out, ok):",
            ("qd", "tau", "f"),
            "forward_lane(t{s}, kk{s}, qd{s}, tau{s}, v{s}, c{s}, cn{s}, friction)",
            [*(f"out[{r}, i] = r{{s}}[0][{r}]" for r in range(6)), "ok[i] = r{s}[1]"],
            [
                "x, ok[i] = one_forward(" + _ONE + ", tau[:, i].copy(), " + _ONE_F + ")",
                "out[:, i] = x",
            ],
            exact,
        ),
        *_loop(
            "def mass_lanes(q, k, out):",
            (),
            "mass_tuple(mass_entries(t{s}, kk{s}))",
            [f"out[{r}, {c}, i] = r{{s}}[{r}][{c}]" for r in range(6) for c in range(6)],
            [f"out[:, :, i] = one_mass({_ONE_ROW})[0]"],
            exact,
        ),
        *_loop(
            "def gravity_lanes(q, k, out):",
            (),
            "gravity_entries(t{s}, kk{s})",
            [f"out[{r}, i] = {g[r]}" for r in range(6)],
            [f"out[:, i] = one_gravity({_ONE_ROW})[0]"],
            exact,
        ),
        _ROWS.format(
            R="f8[:, :]",
            C=_A2,
            K=f"{_A2}, {_A2}, {_A2}, {_A2}, boolean",
            OPT="cache=True, boundscheck=False",
        ),
    ]
    text = "\n".join(lines)
    return text.replace(', fastmath={"contract"}', "") if exact else text


def build(
    formulas: tuple[Callable[..., Any], Callable[..., Any], Callable[..., Any]],
    contractions: Sequence[str],
    a_map: Map,
    g_map: Map,
    pairs: Sequence[tuple[int, int]],
    scalar: Any,
    exact: bool = True,
) -> Any:
    """The lane functions of the explicit model given by its formulas and plans (the arguments
    of :func:`.compiled.build`), and ``scalar``, the compiled path's module of the same model
    (:func:`.compiled.build`: the lanes beyond :data:`TRIG_LIMIT` are its one-arm calls); built
    once per process, cached on disk by numba.

    Returns
    -------
    module
        ``inverse_lanes``, ``bias_lanes``, ``forward_lanes``, ``mass_lanes``, ``gravity_lanes``
        on ``(…, N)`` arrays (arm index last, contiguous).

    Raises
    ------
    puma_pin.dynamics.compiled.CompiledPathUnavailable
        Without numba.
    """
    if not available():
        raise _compiled.CompiledPathUnavailable(
            "the lane kernel needs numba: pip install 'puma_pin[fast]'"
        )
    source = _source(contractions, a_map, g_map, pairs, exact)
    digest = hashlib.sha256(source.encode())
    for f in (*formulas, sincos):
        digest.update(inspect.getsource(f).encode())
    digest.update(scalar.__name__.encode())  # the compiled module's own hash
    return _built(digest.hexdigest()[:16], source, formulas, scalar, exact)


@functools.cache
def _built(
    key: str, source: str, formulas: tuple[Callable[..., Any], ...], scalar: Any, exact: bool
) -> Any:
    import llvmlite.binding as llvm  # type: ignore[import-untyped]
    from numba import njit

    path = _compiled._cache_dir() / f"explicit_lanes_{key}.py"
    if not path.exists() or path.read_text(encoding="utf-8") != source:
        tmp = path.with_suffix(f".{os.getpid()}.tmp")
        tmp.write_text(source, encoding="utf-8")
        os.replace(tmp, path)
    # as _FAST: inlined, so not cached
    flags = set() if exact else {"contract"}
    jit = njit(fastmath=flags, error_model="numpy", boundscheck=False, forceinline=True)
    names = ("mass_entries", "velocity_entries", "gravity_entries")
    injected: dict[str, Any] = {n: jit(f) for n, f in zip(names, formulas, strict=True)}
    injected["sincos"] = jit(sincos)
    injected["LIMIT"] = TRIG_LIMIT
    injected.update(one_inverse=scalar.inverse_one, one_forward=scalar.forward_one,
                    one_mass=scalar.mass_rows, one_gravity=scalar.gravity_rows)  # fmt: skip
    # The drivers compile (or load from numba's cache) as the module runs: their signatures are
    # given. Numba passes arrays without "noalias", so LLVM's vectoriser must check at run time
    # that the (…, N) rows do not overlap: hundreds of checks (once per call), more than its
    # default cap of 128 allows. The cap is raised for these compilations only.
    llvm.set_option("", f"-vectorize-memory-check-threshold={_MEMORY_CHECKS}")
    try:
        return _compiled._load(path, f"puma_pin_explicit_lanes_{key}", injected)
    finally:
        llvm.set_option("", "-vectorize-memory-check-threshold=128")


_MEMORY_CHECKS = 4096
"""LLVM's cap on the run-time overlap checks of a vectorised loop while the lanes compile."""


ENVIRONMENT_VARIABLE = "PUMA_PIN_LANES"
"""Set to ``0`` to keep the engine off the lanes (the compiled path's rows instead), to
``fast`` for the fast lanes (the NumPy path's numbers to about 1e-15 relative, not bit for bit:
a closed loop that amplifies round-off, an adaptive law's, then moves further)."""


def enabled() -> bool:
    """Whether the engine may use the lanes: the compiled path enabled and not switched off."""
    return os.environ.get(ENVIRONMENT_VARIABLE, "1").strip() != "0" and _compiled.enabled()


def fast() -> bool:
    """Whether the engine's lanes are the fast ones (``PUMA_PIN_LANES=fast``); else exact."""
    return os.environ.get(ENVIRONMENT_VARIABLE, "1").strip().lower() == "fast"


@functools.cache
def lane_functions(exact: bool = True) -> Any:
    """The explicit model's lane functions (:func:`build` of its formulas and plans), exact (the
    NumPy path's numbers, bit for bit) or fast (:func:`sincos`, fused multiply-adds).

    Raises
    ------
    puma_pin.dynamics.compiled.CompiledPathUnavailable
        Without numba.
    """
    from . import explicit as e

    names = ("contract_mass", "contract_velocity", "contract_gravity")
    return build(
        (e._mass_entries, e._velocity_entries, e._gravity_entries),
        tuple(e._contraction_source(p, n) for p, n in zip(e._PLANS, names, strict=True)),
        e.A_MAP,
        e.G_MAP,
        e.PAIRS,
        e.compiled_functions(),
        exact,
    )


class LaneKernel(CompiledExplicitKernel):
    """A compiled explicit kernel whose batch methods run in lanes (one-state calls, the
    regressor's columns and everything else as :class:`~.explicit.CompiledExplicitKernel`).

    The lane arrays are the kernel's constants and friction transposed, ``(33, R)``, ``(6, R)``
    (R = 1 shared, or one per arm), kept in step with :meth:`set_parameters`.
    """

    fast: bool
    _fl: Any
    _kl: FloatArray
    _vl: FloatArray
    _cl: FloatArray
    _cnl: FloatArray

    @classmethod
    def of(cls, kernel: CompiledExplicitKernel, fast: bool = False) -> LaneKernel:
        """The lane kernel of ``kernel``'s arms and parameters (a shallow copy); ``fast``: the
        fast lanes (to about 1e-15 relative), else the exact ones (bit for bit)."""
        out = object.__new__(cls)
        out.__dict__.update(kernel.__dict__)
        out._lane_view = None  # its batches are its own lanes'
        out.fast = bool(fast)
        out._fl = lane_functions(exact=not fast)
        out._lane_tables()
        return out

    def _lane_tables(self) -> None:
        rows = max(self._table.shape[0], self._v2.shape[0], self._c2.shape[0])
        self._kl = np.broadcast_to(self._table, (rows, 33)).T.copy()  # own, writable, C order
        self._vl = np.broadcast_to(self._v2, (rows, 6)).T.copy()
        c = np.broadcast_to(self._c2, (rows, self._c2.shape[1])).T.copy()
        self._cl, self._cnl = c[:6], c[6:] if c.shape[0] == 12 else c[:6]

    def _load(self, table: FloatArray) -> None:
        super()._load(table)
        self._lane_tables()

    def _set_constants(self, idx: np.ndarray[Any, Any], values: FloatArray) -> None:
        super()._set_constants(idx, values)
        self._kl[idx, :] = np.broadcast_to(self._table[:, idx], (self._kl.shape[1], len(idx))).T

    def _lanes(self) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray, bool]:
        return self._kl, self._vl, self._cl, self._cnl, self.has_friction

    def inverse_dynamics_batch(self, q: FloatArray, qd: FloatArray, qdd: FloatArray) -> FloatArray:
        self._batch_rows(q)
        out: FloatArray = self._fl.inverse_rows(q, qd, qdd, *self._lanes())
        return out

    def bias_torques_batch(self, q: FloatArray, qd: FloatArray) -> FloatArray:
        self._batch_rows(q)
        out: FloatArray = self._fl.bias_rows(q, qd, *self._lanes())
        return out

    def mass_matrix_batch(self, q: FloatArray) -> FloatArray:
        self._batch_rows(q)
        out: FloatArray = self._fl.mass_rows(q, self._kl)
        return out

    def gravity_batch(self, q: FloatArray) -> FloatArray:
        self._batch_rows(q)
        out: FloatArray = self._fl.gravity_rows(q, self._kl)
        return out

    def forward_dynamics_batch(self, q: FloatArray, qd: FloatArray, tau: FloatArray) -> FloatArray:
        self._batch_rows(q)
        out, bad = self._fl.forward_rows(q, qd, tau, *self._lanes())
        if bad >= 0:
            raise SingularMassMatrix(
                f"a mass matrix of the batch is not positive definite (row {bad})"
            )
        qdd: FloatArray = out
        return qdd


def _view(kernel: CompiledExplicitKernel, view: LaneKernel | None) -> LaneKernel | None:
    """A compiled kernel's view in lanes for its batches (:data:`.explicit.LANE_VIEW`): ``view``
    while it is still the kind asked for (exact, or fast with ``PUMA_PIN_LANES=fast``), else a
    new one; ``None`` with the lanes off."""
    if not enabled():
        return None
    want = fast()
    return view if view is not None and view.fast == want else LaneKernel.of(kernel, want)


_explicit.LANE_VIEW = _view
