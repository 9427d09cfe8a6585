"""
A MuJoCo cross-check
====================

The shipped MJCF (the physical variant of AKB86, motor inertias as joint ``armature``) loaded in
MuJoCo, against ``PinocchioDynamics`` on the same parameters: the torques of
``mj_inverse`` and the mass matrix of ``mj_fullM`` over random states. Joint limits are
constraints in MuJoCo; they are switched off to compare the free arm.
"""

import matplotlib.pyplot as plt
import mujoco
import numpy as np

from puma_pin import AKB86_PHYSICAL, PinocchioDynamics, mjcf_path

m = mujoco.MjModel.from_xml_path(str(mjcf_path()))
m.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
d = mujoco.MjData(m)
pin = PinocchioDynamics(AKB86_PHYSICAL)
rng = np.random.default_rng(0)
torque, mass = [], []
for _ in range(200):
    d.qpos[:] = rng.uniform(-np.pi, np.pi, 6)
    d.qvel[:] = rng.uniform(-3, 3, 6)
    d.qacc[:] = rng.uniform(-10, 10, 6)
    mujoco.mj_inverse(m, d)
    M = np.zeros((6, 6))
    mujoco.mj_fullM(m, d, M)  # MuJoCo >= 3.3; older versions take (m, M, d.qM)
    torque.append(np.abs(d.qfrc_inverse - pin.inverse_dynamics(d.qpos, d.qvel, d.qacc)))
    mass.append(np.abs(M - pin.mass_matrix(d.qpos)).max())
torque = np.array(torque)
print(f"largest torque difference {torque.max():.1e} N m, mass matrix {max(mass):.1e} kg m^2")

# %%
# The largest difference per joint over the 200 states (N m), at rounding level:
fig, ax = plt.subplots(figsize=(6, 3), layout="constrained")
ax.bar(np.arange(1, 7), torque.max(axis=0))
ax.set(xlabel="joint", ylabel="max |tau_MuJoCo - tau_Pinocchio| (N m)", yscale="log")
ax.set_title("mj_inverse against PinocchioDynamics, physical variant")
