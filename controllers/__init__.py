"""The model side of cooparm: the analytic B-spline beam, the arm dynamics, the closed-chain
reduction phi_dd = A + B tau, and the sliding-mode law with its baselines.

This package imports numpy and scipy only, never mujoco, dm_control or cooparm_mj: the controller's
model of the world stays independent of the plant it is tested against.
"""
