"""The study's controller models: the link parameters of a biased model are the arm's with
masses, inertias and motor inertias times ``1 + bias`` and gravity divided by it, so that
their explicit constants are the arm's constants ``scaled(bias)``."""

from __future__ import annotations

import numpy as np
import pytest

from puma_pin import AKB86, ExplicitConstants
from puma_pin.study.run import _biased


@pytest.mark.parametrize("bias", [0.1, -0.2])
def test_a_biased_model_scales_every_link_and_divides_gravity(bias: float) -> None:
    f = 1.0 + bias
    out = _biased(AKB86, bias)
    assert out.gravity == pytest.approx(AKB86.gravity / f)
    assert out.name == f"{AKB86.name} inertia x {f:g}"
    for a, b in zip(AKB86.links, out.links, strict=True):
        assert b.mass == pytest.approx(f * a.mass)
        np.testing.assert_allclose(b.inertia, f * np.asarray(a.inertia))
        assert b.motor_inertia == pytest.approx(f * a.motor_inertia)
        assert (b.com, b.alpha, b.a, b.d, b.viscous, b.coulomb) == (
            a.com, a.alpha, a.a, a.d, a.viscous, a.coulomb,
        )  # fmt: skip
    np.testing.assert_allclose(
        ExplicitConstants.from_parameters(out).vector,
        ExplicitConstants.from_parameters(AKB86).scaled(bias).vector,
        rtol=1e-12,
        atol=1e-15,
    )
