"""Reports for people: text tables, the animation page and, later, figures and the study's report.

Layer 7: may import every layer below (model, kinematics, dynamics, trajectory, control, sim,
identify, study); nothing below imports it.

* :mod:`.text` -- parameter, constants and validation tables;
* :mod:`.tables` -- the study's tables (CSV, JSON, ``table.md``, ``SUMMARY.md``, ``RANKING.md``);
* :mod:`.markdown` -- the study's ``REPORT.md``;
* :mod:`.study` -- writing the study's files; :mod:`.figures` -- its figures;
* :mod:`.animation` -- :func:`animate`, a self-contained 3-D animation page of simulation results
  (the ``viz`` extra, MeshCat).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

__all__ = ["animate"]


def __getattr__(name: str) -> Any:
    if name == "animate":  # loaded on first use: text reports need none of the simulator
        from .animation import animate

        return animate
    raise AttributeError(f"module 'puma_pin.report' has no attribute {name!r}")


if TYPE_CHECKING:
    from .animation import animate
