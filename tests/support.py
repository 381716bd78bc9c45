"""What several test modules share (instead of importing each other): reference solutions built
independently of the code under test, and the repository's paths."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from controllers.model.closed_chain import grasp_jacobian, grasp_jacobian_dot

ROOT = Path(__file__).resolve().parents[1]  # the repository


def solve_full_constrained(model, q_r, dq_r, q_f, dq_f, phi, dphi, tau):
    """``(phidd, f_1, f_2)`` of :func:`solve_full_constrained_all`."""
    phidd, _, f1, f2 = solve_full_constrained_all(model, q_r, dq_r, q_f, dq_f, phi, dphi, tau)
    return phidd, f1, f2


def solve_full_constrained_all(model, q_r, dq_r, q_f, dq_f, phi, dphi, tau):
    """Unknowns z = (phidd_1, phidd_2, qdd_r, qdd_f, f_1, f_2), 15 + n of them, from
    arm j:  M_j phidd_j + J_j^T f_j = tau_j - N_j phid_j - G_j                  (eq. 2)
    beam:   M_b (qdd_r, qdd_f) - (R01^T f_1 + R02^T f_2, 0) = -h - c - (0, K q_f)  (eq. 1)
    grasp:  J_j phidd_j - R0j qdd_r = Rd0j qd_r - Jd_j phid_j                  (d/dt of x_j = g_j(q_r))
    built from the readable per-subsystem matrices, not from the reduction under test; returns
    ``(phidd, (qdd_r, qdd_f), f_1, f_2)``."""
    n = model.n_flex
    N = 15 + n
    K = np.zeros((N, N))
    r = np.zeros(N)
    beam, L = model.beam, model.length
    x = np.concatenate([q_r, q_f])
    dx = np.concatenate([dq_r, dq_f])
    i_b, i_f = 6, 9 + n  # column offsets of (qdd_r, qdd_f) and of (f_1, f_2)
    for j in (0, 1):
        arm = model.arms[j]
        pj, dpj = phi[3 * j : 3 * j + 3], dphi[3 * j : 3 * j + 3]
        J = arm.jacobian(pj)
        R, Rd = grasp_jacobian(j + 1, q_r, L), grasp_jacobian_dot(j + 1, q_r, dq_r, L)
        rows = slice(3 * j, 3 * j + 3)
        K[rows, rows] = arm.mass_matrix(pj)
        K[rows, i_f + 3 * j : i_f + 3 * j + 3] = J.T
        r[rows] = tau[3 * j : 3 * j + 3] - arm.coriolis_matrix(pj, dpj) @ dpj - arm.gravity_torque(pj)
        K[i_b : i_b + 3, i_f + 3 * j : i_f + 3 * j + 3] = -R.T
        crow = slice(9 + n + 3 * j, 12 + n + 3 * j)
        K[crow, rows] = J
        K[crow, i_b : i_b + 3] = -R
        r[crow] = Rd @ dq_r - arm.jacobian_dot(pj, dpj) @ dpj
    K[i_b : i_b + 3 + n, i_b : i_b + 3 + n] = beam.mass_matrix(x)
    r[i_b : i_b + 3 + n] = -beam.quadratic_velocity(x, dx) - beam.gravity_force(x) - beam.elastic_force(x)
    z = np.linalg.solve(K, r)
    return z[:6], z[i_b:i_f], z[i_f : i_f + 3], z[i_f + 3 : i_f + 6]


def one_line(capsys, argv) -> str:
    """Run ``cooparm argv`` in this process; assert status 2 and exactly one line ``cooparm: error: ...``
    on stderr (``capsys``, pytest's fixture), and return that line."""
    from cooparm_mj import cli

    status = cli.main([str(a) for a in argv])
    err = capsys.readouterr().err
    lines = err.strip().splitlines()
    assert status == 2, err
    assert len(lines) == 1 and lines[0].startswith("cooparm: error: "), lines
    return lines[0]
