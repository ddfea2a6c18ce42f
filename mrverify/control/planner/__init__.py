"""High-level planners: the tube MPC of Rosolia & Ames, its QPs, and the single-rate baselines.

What the closed loop needs of a planner is :mod:`mrverify.control.planner.protocol`.
"""
