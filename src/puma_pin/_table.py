"""The one table formatter of the package (plain text for a terminal, or Markdown).

Private, like ``_checks`` and ``_io``, so that every layer may use it: ``str(ArmParameters)`` in
the model layer prints a table, and so do the reports (:mod:`puma_pin.report.text`) behind the
command line. A header may hold a line break: ``"mass\\n[kg]"`` puts the unit on a second header
line in plain text and reads ``mass [kg]`` in Markdown, so tables carry units and stay narrow.
"""

from __future__ import annotations

from collections.abc import Sequence

__all__ = ["format_table", "num"]


def num(x: float, digits: int = 4) -> str:
    """``x`` in ``digits`` significant figures; round-off below 1e-12 in magnitude reads ``0``.

    >>> num(0.130000001), num(-3e-17), num(12345.6)
    ('0.13', '0', '1.235e+04')
    """
    x = float(x)
    return "0" if abs(x) < 1e-12 else f"{x:.{digits}g}"


def format_table(
    headers: Sequence[str],
    rows: Sequence[Sequence[str]],
    *,
    align: str | None = None,
    markdown: bool = False,
    indent: str = "",
) -> str:
    """A table of text cells.

    Parameters
    ----------
    headers : sequence of str
        Column headers; a ``"\\n"`` splits one into lines (name, then unit).
    rows : sequence of sequences of str
        Cells, already formatted (see :func:`num`); each row as long as ``headers``.
    align : str, optional
        One letter per column, ``"l"`` or ``"r"``; default: first column left, the rest right.
    markdown : bool
        A GitHub-flavoured Markdown table instead of plain columns.
    indent : str
        Prefix of every plain-text line.

    >>> print(format_table(["joint", "mass\\n[kg]"], [["1", "0"], ["2", "17.4"]]))
    joint  mass
           [kg]
    -----  ----
    1         0
    2      17.4
    >>> print(format_table(["joint", "mass\\n[kg]"], [["2", "17.4"]], markdown=True))
    | joint | mass [kg] |
    |---|---:|
    | 2 | 17.4 |
    >>> print(format_table(["x"], [["max |e|"]], markdown=True).splitlines()[-1])
    | max \\|e\\| |
    """
    n = len(headers)
    align = align if align is not None else "l" + "r" * (n - 1)
    if len(align) != n or set(align) - {"l", "r"}:
        raise ValueError(f"align must be {n} letters from 'l', 'r', got {align!r}")
    for row in rows:
        if len(row) != n:
            raise ValueError(f"every row must have {n} cells, got {len(row)}: {list(row)!r}")
    if markdown:  # a "|" inside a cell is escaped, or it would end the cell

        def cell(c: str) -> str:
            return c.replace("\n", " ").replace("|", "\\|")

        lines = ["| " + " | ".join(cell(h) for h in headers) + " |"]
        lines.append("|" + "|".join("---" if a == "l" else "---:" for a in align) + "|")
        lines += ["| " + " | ".join(cell(c) for c in row) + " |" for row in rows]
        return "\n".join(lines)
    head = [h.split("\n") for h in headers]
    depth = max(len(h) for h in head)
    head = [h + [""] * (depth - len(h)) for h in head]
    widths = [max([len(x) for x in head[j]] + [len(row[j]) for row in rows]) for j in range(n)]

    def line(cells: Sequence[str]) -> str:
        out = [
            c.ljust(w) if a == "l" else c.rjust(w)
            for c, w, a in zip(cells, widths, align, strict=True)
        ]
        return (indent + "  ".join(out)).rstrip()

    lines = [line([h[k] for h in head]) for k in range(depth)]
    lines.append(line(["-" * w for w in widths]))
    lines += [line(row) for row in rows]
    return "\n".join(lines)
