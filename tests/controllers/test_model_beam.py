"""Property tests of the floating-frame B-spline beam (controllers.model.bspline_beam, paper eq. 1)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from controllers.model.bspline_beam import BSplineBeam, DeflectionProjector, project_deflection
from cooparm_mj.plant.params import load_preset

BETA_L = np.array([4.73004, 7.85320, 10.99561])  # clamped-clamped Euler-Bernoulli roots


def _beam(name: str, *, gravity: float | None = None, **kw) -> BSplineBeam:
    """The beam of a preset or of the steel_beam preset; ``gravity`` overrides the preset's (the
    soft preset moves in a horizontal plane, g = 0, but the model's gravity terms need testing)."""
    p = load_preset("steel_beam" if name == "steel" else name)
    g = p.gravity if gravity is None else gravity
    return BSplineBeam(p.beam.length, p.beam.EI, p.beam.rho_A, gravity=g, **kw)


def _euler_bernoulli(beam: BSplineBeam) -> np.ndarray:
    l = beam.length
    return BETA_L**2 / (2 * math.pi * l**2) * math.sqrt(beam.EI / beam.rho_A)


def _random_state(beam: BSplineBeam, rng: np.random.Generator, scale_f: float = 1e-3):
    x = np.concatenate(
        [rng.uniform(-1, 1, 2), rng.uniform(-math.pi, math.pi, 1), scale_f * rng.standard_normal(beam.n)]
    )
    dx = np.concatenate([rng.standard_normal(3), 100 * scale_f * rng.standard_normal(beam.n)])
    return x, dx


@pytest.mark.parametrize("degree", [2, 3, 4])
def test_basis_derivatives_match_finite_differences(degree):
    beam = _beam("paper", degree=degree, n_intervals=8)
    rng = np.random.default_rng(0)
    v = rng.uniform(-0.249, 0.249, 50)
    h = 1e-6
    for nu in (1, 2):
        fd = (beam.basis(v + h, nu - 1) - beam.basis(v - h, nu - 1)) / (2 * h)
        an = beam.basis(v, nu)
        # central-difference truncation ~ h^2 max|B'''| / 6 plus round-off ~ eps |B| / h: with knot
        # spacing 0.0625 m, |d^nu B| <= ~ 1e3 m^-nu, so 1e-5 of the scale is ample and still sharp.
        # (For degree 2 the FD of B' straddles a jump of B'' at knots; random points avoid them.)
        assert np.max(np.abs(fd - an)) <= 1e-5 * np.max(np.abs(an)) + 1e-6


def test_clamped_basis_vanishes_at_both_ends():
    beam = _beam("paper")
    ends = np.array([-beam.length / 2, beam.length / 2])
    assert np.max(np.abs(beam.basis(ends, 0))) == 0.0
    assert np.max(np.abs(beam.basis(ends, 1))) < 1e-9  # exact zero up to round-off of the recursion
    assert beam.n == 11


@pytest.mark.parametrize("name", ["paper", "steel"])
def test_frequencies_within_0p1_percent_and_converge(name):
    beam = _beam(name)  # 12 intervals, 11 flexible coordinates
    assert beam.n <= 11
    exact = _euler_bernoulli(beam)
    err12 = np.abs(beam.natural_frequencies(3) / exact - 1)
    assert np.all(err12 < 1e-3)
    # Galerkin eigenvalue error of degree-p splines falls as h^(2(p-1)) = h^4 for cubics: doubling
    # the knots should divide it by ~16; 8 leaves room for the pre-asymptotic higher modes. The
    # tabulated beta_n l carry 6 digits (relative error 2e-6 on f), below err at 24 intervals.
    err24 = np.abs(_beam(name, n_intervals=24).natural_frequencies(3) / exact - 1)
    assert np.all(err24 < err12 / 8)
    err6 = np.abs(_beam(name, n_intervals=6).natural_frequencies(3) / exact - 1)
    assert np.all(err12 < err6 / 8)


@pytest.mark.parametrize("name", ["paper", "steel", "soft"])
def test_static_sag_matches_euler_bernoulli(name):
    beam = _beam(name, gravity=9.81)
    exact = beam.rho_A * beam.gravity * beam.length**4 / (384 * beam.EI)
    assert abs(beam.static_sag() / exact - 1) < 5e-3
    if name == "paper":
        assert abs(exact - 29.27e-6) < 0.01e-6


def test_payload_adds_point_load_sag():
    """A centre point mass m_p adds the clamped-clamped point-load sag P l^3 / (192 EI)."""
    mp = 0.1
    beam = _beam("paper", payload_mass=mp)
    l, EI = beam.length, beam.EI
    exact = beam.rho_A * beam.gravity * l**4 / (384 * EI) + mp * beam.gravity * l**3 / (192 * EI)
    # the point load makes eps''' jump at v = 0; with a knot there (even spans) the C^2 cubics are
    # exact, otherwise close: 0.5 % covers both
    assert abs(beam.static_sag() / exact - 1) < 5e-3
    assert beam.integrals.mass == pytest.approx(beam.rho_A * l + mp)


def test_mass_matrix_symmetric_positive_definite():
    beam = _beam("paper")
    rng = np.random.default_rng(1)
    for _ in range(20):
        x, _ = _random_state(beam, rng, scale_f=1e-2)
        M = beam.mass_matrix(x)
        assert np.array_equal(M, M.T)
        assert np.linalg.eigvalsh(M).min() > 0


def test_rigid_mass_matrix_of_undeformed_beam():
    beam = _beam("paper")
    M = beam.mass_matrix(np.zeros(3 + beam.n))
    m = beam.rho_A * beam.length
    assert np.allclose(np.diag(M)[:3], [m, m, m * beam.length**2 / 12], rtol=1e-14)


def _fd_mdot(beam, x, dx, h=1e-6):
    return (beam.mass_matrix(x + h * dx) - beam.mass_matrix(x - h * dx)) / (2 * h)


def test_quadratic_velocity_is_lagrangian():
    """h = dM/dt qd - 1/2 d(qd^T M qd)/dq, both derivatives by central differences."""
    beam = _beam("paper")
    rng = np.random.default_rng(2)
    h = 1e-6
    for _ in range(10):
        x, dx = _random_state(beam, rng, scale_f=1e-2)
        grad = np.array(
            [
                (dx @ beam.mass_matrix(x + h * e) @ dx - dx @ beam.mass_matrix(x - h * e) @ dx) / (2 * h)
                for e in np.eye(x.size)
            ]
        )
        ref = _fd_mdot(beam, x, dx) @ dx - 0.5 * grad
        hv = beam.quadratic_velocity(x, dx)
        # M is at most quadratic in x, so central differences are exact up to round-off
        # ~ eps |M| |dx|^2 / h ~ 1e-10 of the scale of h.
        assert np.max(np.abs(hv - ref)) < 1e-7 * (np.max(np.abs(ref)) + 1)


def test_property2_skew_symmetry_of_beam():
    beam = _beam("paper")
    rng = np.random.default_rng(3)
    for _ in range(10):
        x, dx = _random_state(beam, rng, scale_f=1e-2)
        S = _fd_mdot(beam, x, dx) - 2 * beam.coriolis_matrix(x, dx)
        scale = np.max(np.abs(beam.coriolis_matrix(x, dx))) + 1e-12
        assert np.max(np.abs(S + S.T)) < 1e-8 * scale
        assert abs(dx @ S @ dx) < 1e-8 * scale * (dx @ dx)


def test_gravity_and_elastic_forces_are_potential_gradients():
    beam = _beam("paper")
    rng = np.random.default_rng(4)
    x, _ = _random_state(beam, rng)
    h = 1e-7
    grad = np.array(
        [(beam.potential_energy(x + h * e) - beam.potential_energy(x - h * e)) / (2 * h) for e in np.eye(x.size)]
    )
    force = beam.gravity_force(x) + beam.elastic_force(x)
    assert np.allclose(force, grad, rtol=1e-6, atol=1e-6 * np.max(np.abs(force)))


def test_free_beam_conserves_energy():
    """Unconstrained floating beam, gravity on, no damping: relative energy drift < 1e-6 over 1 s.

    Soft beam (f1 = 8 Hz) with 6 knot spans keeps the highest mode slow enough for an explicit
    8th-order integrator at rtol 1e-11; the drift is normalised by the largest kinetic energy."""
    beam = _beam("soft", n_intervals=6, gravity=9.81)
    rng = np.random.default_rng(5)
    x0 = np.concatenate([[0.0, 2.0, 0.3], 2e-3 * rng.standard_normal(beam.n)])
    dx0 = np.concatenate([[0.3, 0.5, 4.0], 2e-2 * rng.standard_normal(beam.n)])
    nx = x0.size

    def rhs(_t, y):
        return np.concatenate([y[nx:], beam.free_acceleration(y[:nx], y[nx:])])

    sol = solve_ivp(
        rhs,
        (0, 1),
        np.concatenate([x0, dx0]),
        method="DOP853",
        rtol=1e-11,
        atol=1e-13,
        dense_output=False,
        t_eval=np.linspace(0, 1, 51),
    )
    assert sol.success
    E = np.array([beam.kinetic_energy(y[:nx], y[nx:]) + beam.potential_energy(y[:nx]) for y in sol.y.T])
    T = np.array([beam.kinetic_energy(y[:nx], y[nx:]) for y in sol.y.T])
    assert np.max(np.abs(E - E[0])) / T.max() < 1e-6
    assert np.ptp(sol.y[6]) > 1e-4  # the flexible coordinates did move


def test_projection_recovers_coefficients():
    beam = _beam("paper")
    rng = np.random.default_rng(6)
    q = 1e-5 * rng.standard_normal(beam.n)
    v = np.linspace(-beam.length / 2, beam.length / 2, 17)  # e.g. the plant's rod vertices
    proj = DeflectionProjector(beam, v)
    assert np.allclose(proj(beam.deflection(v, q)), q, rtol=0, atol=1e-12 * 1e-5)
    assert np.allclose(project_deflection(beam, v, 3 * beam.deflection(v, q)), 3 * q, atol=1e-16)
    with pytest.raises(ValueError, match="rank"):
        DeflectionProjector(beam, v[:5])
    with pytest.raises(ValueError, match=r"eps has shape \(3,\), expected \(17,\)"):
        proj(np.zeros(3))


def test_shape_and_parameter_errors():
    beam = _beam("paper")
    with pytest.raises(ValueError, match=r"x has shape \(5,\), expected \(14,\)"):
        beam.mass_matrix(np.zeros(5))
    with pytest.raises(ValueError, match="EI"):
        BSplineBeam(0.5, -1.0, 0.4)
    with pytest.raises(ValueError, match="n_intervals"):
        BSplineBeam(0.5, 1.0, 0.4, n_intervals=1)
