"""puma_pin: dynamics, simulation and control of the PUMA 560 arm, backed by Pinocchio.

Joints are indexed 0..5 in code (1..6 in the thesis and in AKB86). SI units, radians.

Every public name is importable from here; each is loaded from its subpackage on first use, so
``from puma_pin import ExplicitDynamics`` does not load Pinocchio. The layers, bottom up (imports
only go down): ``model`` < ``kinematics`` < ``dynamics``, ``trajectory`` < ``control`` < ``sim``
< ``identify`` < ``study`` < ``report`` < ``cli``.
"""

from __future__ import annotations

import importlib
from importlib import metadata
from typing import TYPE_CHECKING, Any

try:
    __version__ = metadata.version("puma_pin")
except metadata.PackageNotFoundError:  # pragma: no cover - running from a source tree
    __version__ = "0+unknown"

_PUBLIC: dict[str, str] = {
    # model
    "AKB86": "model.parameters",
    "AKB86_PHYSICAL": "model.parameters",
    "CONSENSUS": "model.parameters",
    "FULL_LOAD": "model.parameters",
    "HALF_LOAD": "model.parameters",
    "POSES": "model.parameters",
    "ArmParameters": "model.parameters",
    "Link": "model.parameters",
    "urdf_path": "model.urdf",
    "urdf_string": "model.urdf",
    "write_urdf": "model.urdf",
    "mjcf_path": "model.mjcf",
    "mjcf_string": "model.mjcf",
    "write_mjcf": "model.mjcf",
    # kinematics
    "link_transforms": "kinematics.forward",
    "tool_pose": "kinematics.forward",
    "potential_energy": "kinematics.forward",
    "IKSolutions": "kinematics.inverse",
    "UnreachablePose": "kinematics.inverse",
    "inverse_kinematics": "kinematics.inverse",
    "inverse_kinematics_euler": "kinematics.inverse",
    "jacobian": "kinematics.jacobian",
    "jacobian_dot": "kinematics.jacobian",
    "manipulability": "kinematics.jacobian",
    "singularities": "kinematics.jacobian",
    "Singularities": "kinematics.jacobian",
    "pose": "kinematics.rotations",
    "euler_zyx_to_matrix": "kinematics.rotations",
    "matrix_to_euler_zyx": "kinematics.rotations",
    # dynamics
    "Dynamics": "dynamics.interface",
    "LinearInParameters": "dynamics.interface",
    "DynamicsError": "dynamics.interface",
    "NonFiniteResult": "dynamics.interface",
    "SingularMassMatrix": "dynamics.interface",
    "coupling_coefficients": "dynamics.interface",
    "kinetic_energy": "dynamics.interface",
    "PinocchioDynamics": "dynamics.pinocchio_backend",
    "ExplicitConstants": "dynamics.explicit",
    "ExplicitDynamics": "dynamics.explicit",
    "NewtonEulerDynamics": "dynamics.recursive",
    "LagrangeEulerDynamics": "dynamics.lagrange_euler",
    "BACKENDS": "dynamics.backends",
    "make_backend": "dynamics.backends",
    "validate": "dynamics.validate",
    # trajectory
    "Quintic": "trajectory.paths",
    "LSPB": "trajectory.paths",
    "ViaPath": "trajectory.paths",
    "sample": "trajectory.paths",
    "thesis_path": "trajectory.paths",
    "straight_line": "trajectory.cartesian",
    "StraightLine": "trajectory.cartesian",
    "line_poses": "trajectory.cartesian",
    # control
    "Gains": "control.base",
    "Sensed": "control.base",
    "Reference": "control.base",
    "Controller": "control.base",
    "ControllerState": "control.base",
    "PD": "control.pid",
    "PID": "control.pid",
    "Feedforward": "control.feedforward",
    "ComputedTorque": "control.computed_torque",
    "ModelTerms": "control.computed_torque",
    "Adaptation": "control.adaptive",
    "CraigAdaptive": "control.adaptive",
    "SlotineLi": "control.slotine_li",
    "MRAC": "control.mrac",
    "MRACSettings": "control.mrac",
    "SelfTuning": "control.self_tuning",
    "SelfTuningSettings": "control.self_tuning",
    "LeeChung": "control.perturbation",
    "GuoAngeles": "control.perturbation",
    "PerturbationSettings": "control.perturbation",
    "ResolvedAcceleration": "control.resolved_acceleration",
    "ResolvedAccelerationSettings": "control.resolved_acceleration",
    "RLSSettings": "control.rls",
    "CONTROLLERS": "control.registry",
    "make_controller": "control.registry",
    # sim
    "INTEGRATORS": "sim.integrators",
    "Sensing": "sim.simulate",
    "SimulationSettings": "sim.simulate",
    "SimulationResult": "sim.simulate",
    "SimulationDiverged": "sim.simulate",
    "simulate": "sim.simulate",
    "run_trials": "sim.simulate",
    "max_abs_error": "sim.metrics",
    "final_error": "sim.metrics",
    "rms_error": "sim.metrics",
    # report
    "animate": "report.animation",
}
"""Public name -> the module (below ``puma_pin``) that defines it."""

_ALIASES = {"make_backend": "make"}

_SUBPACKAGES = (
    "model", "kinematics", "dynamics", "trajectory", "control", "sim", "identify", "study",
    "report", "cli",
)  # fmt: skip
"""The layers, bottom up; each is imported on first use as an attribute too."""

__all__ = ["__version__", *sorted(_PUBLIC)]


def __getattr__(name: str) -> Any:
    if name in _SUBPACKAGES:
        return importlib.import_module(f".{name}", __name__)
    try:
        module = _PUBLIC[name]
    except KeyError:
        raise AttributeError(f"module 'puma_pin' has no attribute {name!r}") from None
    value = getattr(importlib.import_module(f".{module}", __name__), _ALIASES.get(name, name))
    globals()[name] = value  # later look-ups skip this function
    return value


def __dir__() -> list[str]:
    """The public names and subpackages (``dir(puma_pin)``, tab completion), not this file's
    helpers and imports."""
    return sorted({*__all__, *_SUBPACKAGES})


if TYPE_CHECKING:  # static checkers see the names eagerly
    from .control.adaptive import Adaptation, CraigAdaptive
    from .control.base import Controller, ControllerState, Gains, Reference, Sensed
    from .control.computed_torque import ComputedTorque, ModelTerms
    from .control.feedforward import Feedforward
    from .control.mrac import MRAC, MRACSettings
    from .control.perturbation import GuoAngeles, LeeChung, PerturbationSettings
    from .control.pid import PD, PID
    from .control.registry import CONTROLLERS, make_controller
    from .control.resolved_acceleration import ResolvedAcceleration, ResolvedAccelerationSettings
    from .control.rls import RLSSettings
    from .control.self_tuning import SelfTuning, SelfTuningSettings
    from .control.slotine_li import SlotineLi
    from .dynamics.backends import BACKENDS
    from .dynamics.backends import make as make_backend
    from .dynamics.explicit import ExplicitConstants, ExplicitDynamics
    from .dynamics.interface import (
        Dynamics,
        DynamicsError,
        LinearInParameters,
        NonFiniteResult,
        SingularMassMatrix,
        coupling_coefficients,
        kinetic_energy,
    )
    from .dynamics.lagrange_euler import LagrangeEulerDynamics
    from .dynamics.pinocchio_backend import PinocchioDynamics
    from .dynamics.recursive import NewtonEulerDynamics
    from .dynamics.validate import validate
    from .kinematics.forward import link_transforms, potential_energy, tool_pose
    from .kinematics.inverse import (
        IKSolutions,
        UnreachablePose,
        inverse_kinematics,
        inverse_kinematics_euler,
    )
    from .kinematics.jacobian import (
        Singularities,
        jacobian,
        jacobian_dot,
        manipulability,
        singularities,
    )
    from .kinematics.rotations import euler_zyx_to_matrix, matrix_to_euler_zyx, pose
    from .model.mjcf import mjcf_path, mjcf_string, write_mjcf
    from .model.parameters import (
        AKB86,
        AKB86_PHYSICAL,
        CONSENSUS,
        FULL_LOAD,
        HALF_LOAD,
        POSES,
        ArmParameters,
        Link,
    )
    from .model.urdf import urdf_path, urdf_string, write_urdf
    from .report.animation import animate
    from .sim.integrators import INTEGRATORS
    from .sim.metrics import final_error, max_abs_error, rms_error
    from .sim.simulate import (
        Sensing,
        SimulationDiverged,
        SimulationResult,
        SimulationSettings,
        run_trials,
        simulate,
    )
    from .trajectory.cartesian import StraightLine, line_poses, straight_line
    from .trajectory.paths import LSPB, Quintic, ViaPath, sample, thesis_path
