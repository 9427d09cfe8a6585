"""MuJoCo loads the MJCF and the physical URDF and agrees with Pinocchio on the same parameters.

MuJoCo is a third, independent rigid-body engine (its own parser, its own RNE and CRB), so this
checks the exported files, not only the library's internal models.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import mujoco
import numpy as np
import pytest

from puma_pin import AKB86, AKB86_PHYSICAL, ArmParameters, PinocchioDynamics
from puma_pin.dynamics.validate import random_states
from puma_pin.model.mjcf import check_mujoco_valid, mjcf_path, mjcf_string, write_mjcf
from puma_pin.model.urdf import urdf_path, urdf_string

ROOT = Path(__file__).resolve().parents[2]
TOL = 1e-9
SAMPLES = 40

PAYLOADS = {
    "no load": AKB86_PHYSICAL,
    "full load": AKB86_PHYSICAL.with_payload(2.3),
    "offset load": AKB86_PHYSICAL.with_payload(
        1.0, com=(0.01, -0.02, 0.1), inertia=(0.004, 0.005, 0.003, 0.0005, -0.0002, 0.0001)
    ),
}


def _full_mass_matrix(m: mujoco.MjModel, d: mujoco.MjData) -> np.ndarray:
    out = np.zeros((m.nv, m.nv))
    try:  # MuJoCo >= 3.3: mj_fullM(m, d, dst)
        mujoco.mj_fullM(m, d, out)
    except TypeError:  # older: mj_fullM(m, dst, qM)
        mujoco.mj_fullM(m, out, d.qM)
    return out


def _compare(m: mujoco.MjModel, params: ArmParameters) -> dict[str, float]:
    """Largest |MuJoCo - Pinocchio| of torque, M and gravity over random states."""
    # Joint limits would add constraint forces outside their range: compare the free arm.
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    d = mujoco.MjData(m)
    dyn = PinocchioDynamics(params)
    err = {"torque": 0.0, "mass_matrix": 0.0, "gravity": 0.0}
    for q, qd, qdd in zip(*random_states(6, SAMPLES, seed=7), strict=True):
        d.qpos[:], d.qvel[:], d.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(m, d)
        tau = d.qfrc_inverse.copy()
        mass = _full_mass_matrix(m, d)
        d.qvel[:], d.qacc[:] = 0.0, 0.0
        mujoco.mj_inverse(m, d)
        err["torque"] = max(
            err["torque"], float(np.abs(tau - dyn.inverse_dynamics(q, qd, qdd)).max())
        )
        err["mass_matrix"] = max(err["mass_matrix"], float(np.abs(mass - dyn.mass_matrix(q)).max()))
        err["gravity"] = max(err["gravity"], float(np.abs(d.qfrc_inverse - dyn.gravity(q)).max()))
    return err


def test_shipped_mjcf_is_generated() -> None:
    assert mjcf_path().read_text(encoding="utf-8") == mjcf_string(AKB86_PHYSICAL), (
        f"{mjcf_path()} is stale: run `puma-pin mjcf --out src/puma_pin/models/puma560.xml`"
    )
    assert (ROOT / "models" / "puma560.xml").resolve() == mjcf_path()


def test_shipped_mjcf_loads_without_rebalancing() -> None:
    m = mujoco.MjModel.from_xml_path(str(mjcf_path()))
    assert (m.nq, m.nv, m.nu) == (6, 6, 6)
    np.testing.assert_array_equal(m.dof_armature, AKB86.motor_inertias)
    np.testing.assert_array_equal(m.opt.gravity, [0.0, 0.0, -9.81])
    assert not m.dof_damping.any() and not m.dof_frictionloss.any()
    # The inertias are the parameter set's own (MuJoCo sorts the principal moments).
    for i, link in enumerate(AKB86_PHYSICAL.links, start=1):
        assert m.body_mass[i] == link.mass
        np.testing.assert_allclose(sorted(m.body_inertia[i]), sorted(link.inertia[:3]), rtol=1e-15)
    tool = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool0")
    assert m.site_bodyid[tool] == 6 and not m.site_pos[tool].any()


@pytest.mark.parametrize("load", list(PAYLOADS))
def test_mjcf_matches_pinocchio(load: str) -> None:
    params = PAYLOADS[load]
    err = _compare(mujoco.MjModel.from_xml_string(mjcf_string(params)), params)
    assert max(err.values()) <= TOL, err


@pytest.mark.parametrize("load", list(PAYLOADS))
def test_physical_urdf_matches_pinocchio_in_mujoco(load: str) -> None:
    params = PAYLOADS[load]
    text = urdf_path(physical=True).read_text() if load == "no load" else urdf_string(params)
    m = mujoco.MjModel.from_xml_string(text)
    assert m.nv == 6 and not m.dof_damping.any()
    m.dof_armature[:] = params.motor_inertias  # URDF has no field for it
    err = _compare(m, params)
    assert max(err.values()) <= TOL, err


def test_mjcf_joint_offsets_match_the_kinematics() -> None:
    # Angle offsets take the general quaternion path (Rx(alpha) Rz(theta)).
    from puma_pin.kinematics.forward import link_transforms

    offsets = (0.3, -1.2, 0.7, 2.9, -0.4, 1.6)
    params = AKB86_PHYSICAL.with_links(
        [
            dataclasses.replace(k, theta=t)
            for k, t in zip(AKB86_PHYSICAL.links, offsets, strict=True)
        ],
        "offsets",
    )
    m = mujoco.MjModel.from_xml_string(mjcf_string(params))
    d = mujoco.MjData(m)
    d.qpos[:] = [0.1, 0.2, -0.3, 0.4, -0.5, 0.6]
    mujoco.mj_kinematics(m, d)
    for i, t in enumerate(link_transforms(d.qpos.copy(), params), start=1):
        np.testing.assert_allclose(d.xpos[i], t[:3, 3], atol=1e-12)
        np.testing.assert_allclose(d.xmat[i].reshape(3, 3), t[:3, :3], atol=1e-12)


def test_published_akb86_is_refused_with_the_reason() -> None:
    with pytest.raises(ValueError, match=r"link 1 has mass 0 kg.*physical\(\)"):
        mjcf_string(AKB86)
    massive_link1 = AKB86.with_links(
        [dataclasses.replace(AKB86.links[0], mass=1.0), *AKB86.links[1:]], "m1"
    )
    with pytest.raises(ValueError, match=r"link 3 .*A \+ B >= C"):
        check_mujoco_valid(massive_link1)
    with pytest.raises(ValueError, match="inertia must satisfy"):  # MuJoCo's own refusal
        mujoco.MjModel.from_xml_string(urdf_string(massive_link1))


def test_write_mjcf_into_a_folder(tmp_path: Path) -> None:
    out = write_mjcf(tmp_path)
    assert out == tmp_path / "puma560.xml"
    assert out.read_text(encoding="utf-8") == mjcf_string()


def test_readme_states_the_measured_effect_of_the_physical_variant() -> None:
    # The guide's figures (once the README's), re-measured on the states it names (validate's,
    # 2000, seed 0).
    readme = (ROOT / "docs" / "guide" / "parameters.md").read_text(encoding="utf-8")
    states = list(zip(*random_states(6, 2000, seed=0), strict=True))
    published, physical = PinocchioDynamics(AKB86), PinocchioDynamics(AKB86_PHYSICAL)
    tau = np.array([physical.inverse_dynamics(*s) - published.inverse_dynamics(*s) for s in states])
    worst = np.abs(tau).max(axis=0)
    mass = max(
        float(np.abs(physical.mass_matrix(s[0]) - published.mass_matrix(s[0])).max())
        for s in states
    )
    gravity = max(
        float(np.abs(physical.gravity(s[0]) - published.gravity(s[0])).max()) for s in states
    )
    assert (
        f"at most **{worst.max():.2g} N m** (joints 2\nand 3; {worst[0]:.2g} N m at joint 1"
        in readme
    )
    assert worst[1:3].max() == worst.max() and worst[3:].max() < 1e-12 and gravity < 1e-12
    assert f"matrix by at most {mass:.2g} kg m^2" in readme

    # MuJoCo's own fix, balanceinertia, on AKB86 with link 1 given a mass so that it loads.
    loadable = AKB86.with_links(
        [dataclasses.replace(AKB86.links[0], mass=1.0), *AKB86.links[1:]], "m1"
    )
    text = urdf_string(loadable).replace(
        '<robot name="puma560">',
        '<robot name="puma560"><mujoco><compiler balanceinertia="true"/></mujoco>',
    )
    m = mujoco.MjModel.from_xml_string(text)
    m.dof_armature[:] = AKB86.motor_inertias
    m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
    d = mujoco.MjData(m)
    balanced = 0.0
    for q, qd, qdd in states:
        d.qpos[:], d.qvel[:], d.qacc[:] = q, qd, qdd
        mujoco.mj_inverse(m, d)
        balanced = max(
            balanced, float(np.abs(d.qfrc_inverse - published.inverse_dynamics(q, qd, qdd)).max())
        )
    mean = float(np.mean(AKB86.links[2].inertia[:3]))
    np.testing.assert_allclose(m.body_inertia[3], mean, rtol=1e-12)
    assert f"their mean, {mean:.3g})" in readme
    assert f"by up to **{balanced:.1g} N m**" in readme


def test_link1_mass_of_the_physical_variant_changes_no_torque() -> None:
    one, five = PinocchioDynamics(AKB86_PHYSICAL), PinocchioDynamics(AKB86.physical(5.0))
    for q, qd, qdd in zip(*random_states(6, 50, seed=3), strict=True):
        np.testing.assert_allclose(
            five.inverse_dynamics(q, qd, qdd), one.inverse_dynamics(q, qd, qdd), atol=1e-12
        )
        np.testing.assert_allclose(five.mass_matrix(q), one.mass_matrix(q), atol=1e-12)
