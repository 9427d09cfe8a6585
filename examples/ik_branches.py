"""
Inverse kinematics: the eight branches
======================================

One flange pose, all eight closed-form solutions (the thesis's IKPUMA re-derived for the AKB86
frames), labelled *shoulder/elbow/wrist*: *left* when the wrist centre is in front of the
shoulder, *up* when the elbow is above the line from the shoulder to the wrist centre, *noflip*
when ``sin q5 >= 0``. Each is drawn as a stick figure through its frame origins, with the tool
axis ``z6`` (red) and the wrist's ``x4`` axis (blue: it turns half a turn between *noflip* and
*flip*) from the wrist centre; every one puts the flange on the same pose.
"""

import matplotlib.pyplot as plt
import numpy as np

from puma_pin import inverse_kinematics, link_transforms, tool_pose

q = np.array([0.3, -0.8, 2.0, 0.4, 0.9, -0.5])
target = tool_pose(q)
sol = inverse_kinematics(target)
np.set_printoptions(precision=2, suppress=True)
for label, qi, ok in zip(sol.labels, sol.q, sol.within_limits(), strict=True):
    miss = np.abs(tool_pose(qi) - target).max()
    print(f"{label:>18} {qi} {'in' if ok else 'out of'} limits, pose off by {miss:.0e}")
print("closest to q:", sol.closest(q).round(3))

# %%
# The arm on each branch (frames 0, 2, 3 and the wrist centre):
fig = plt.figure(figsize=(11, 5.6), layout="constrained")
for k, (label, qi) in enumerate(zip(sol.labels, sol.q, strict=True)):
    T = link_transforms(qi)
    points = np.array([[0, 0, 0], T[1, :3, 3], T[2, :3, 3], T[3, :3, 3]])
    wrist = T[5, :3, 3]
    tool = np.array([wrist, wrist + 0.15 * T[5, :3, 2]])
    x4 = np.array([wrist, wrist + 0.12 * T[3, :3, 0]])
    ax = fig.add_subplot(2, 4, k + 1, projection="3d")
    ax.plot(*points.T, "o-", color="0.3", lw=3)
    ax.plot(*tool.T, color="tab:red", lw=2)
    ax.plot(*x4.T, color="tab:blue", lw=2)
    ax.plot([0, 0], [0, 0], [-0.6, 0], color="0.6", lw=6)  # the pedestal
    ax.set(xlim=(-0.6, 0.6), ylim=(-0.6, 0.6), zlim=(-0.6, 0.6), title=label)
    ax.set_box_aspect((1, 1, 1))
    ax.view_init(elev=20, azim=-50)
    ax.set(xticklabels=[], yticklabels=[], zticklabels=[])
