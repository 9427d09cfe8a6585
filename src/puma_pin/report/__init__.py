"""Reports for people: text tables and, later, figures and the study's report.

Layer 6: may import every layer below (model, kinematics, dynamics, trajectory, control, sim,
study); nothing below imports it.
"""
