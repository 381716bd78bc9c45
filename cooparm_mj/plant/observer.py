"""What the controller may know: the plant's sensors, turned into the model's coordinates.

Sensors (nothing else of ``mjData`` is read, and only through :class:`~cooparm_mj.plant.view.PlantView`):

* joint encoders: angles ``phi`` (6,) rad and rates ``dphi`` (6,) rad/s (``jointpos``/``jointvel``);
* the wrist force/torque sensors: ``f2 = (f_x, f_y, m)`` (N, N, N m), the wrench arm 2 applies to
  the beam at its jaw face, world frame (``PlantView.wrist_wrenches()[1]``; paper eq. 9 needs it), and
  ``f1`` the same for arm 1 (the internal force between the grasps needs both);
* the beam shape: positions and velocities of the rod's free vertices (a camera or strain-gauge array
  stands for it), expressed in the floating (chord) frame by ``PlantView.deflections()`` and
  ``deflection_rates()``.

Flexible coordinates. The deflections ``w_i`` normal to the chord are projected by least squares on the
model's clamped B-spline basis (:class:`controllers.model.bspline_beam.DeflectionProjector`,
``q_f = argmin sum_i (B(v_i) q_f - w_i)^2``), and the deflection rates likewise give ``qd_f`` (the map
is linear and fixed). The sample coordinates ``v_i`` are the free vertices' *undeformed* coordinates
``PlantView.layout.v_ref`` (material coordinates), not the current along-chord coordinates ``s_i`` that
``deflections()`` also returns. Reasons: (1) the model's ``eps(v)`` is indexed by the material coordinate
``v`` and carries no axial displacement (paper eq. 1: ``r(v) = p_o + R (v, eps(v))``), so the plant's
vertex with material coordinate ``v_i`` is the model's point ``v_i``; (2) ``s_i - v_i`` is the
second-order shortening of an inextensible rod, ``O(w^2 / l)``: about 1e-9 m for the paper beam's 30 um
sag and under 1 um for a 1 mm deflection, far below what it would change in ``q_f``; (3) with fixed
``v_i`` the pseudo-inverse is computed once and ``qd_f`` is exactly the projection of the rates (with
``s_i(t)`` it would need the derivative of the pseudo-inverse).

Noise and delay. :class:`NoiseSpec` (:mod:`controllers.estimation.noise`, so that the controllers'
estimator reads the same figures) gives per-channel standard deviations of zero-mean Gaussian noise,
drawn from ``numpy.random.default_rng(seed)`` (same seed, same noise). Vertex position noise is added to
``w_i``: isotropic in-plane noise of std ``sigma`` has normal component of std ``sigma``, and the
along-chord component does not enter the projection (fixed ``v_i``). A delay of ``k`` ticks returns, at
each call of :meth:`Observer.measure`, the sample taken ``k`` calls earlier (a ring buffer; one tick is
one call, which a loop makes once per control step); until ``k`` samples have been taken it returns the
oldest one it has.

End slopes (``end_slopes=True``, the default). The model's basis has ``eps = eps' = 0`` at both jaw faces
in the chord frame (paper eq. 1 with clamped ends: the grippers stay aligned with the chord). The plant's
grippers do not: each turns by ``delta_j = psi_j - gamma_j - theta_chord`` (about 4e-5 rad when held by a
joint PD, 4e-3 rad after 50 N m torque kicks at the paper preset), which bends the rod into the cubic
``delta_1 H_1(v) + delta_2 H_2(v)`` (Hermite shapes with unit end slope and zero end values). The clamped
basis cannot represent an end slope: a least-squares fit turns it into large high-mode content, whose
``K_q q_f`` (model modes up to 6 kHz) makes the model's flexible accelerations, and through eq. (7) its
``f_1``, wrong by orders of magnitude (measured, 50 N m kicks: arm acceleration error 160 % median
with the plain fit, 9 % with the cubic removed). The cubic has no interior elastic force (its fourth
derivative vanishes), so the observer subtracts it, with ``delta_j`` and their rates from the encoders
(gripper angles by forward kinematics, the chord from the two jaw positions), and projects the
remainder; ``end_slopes=False`` gives the plain projection.
"""

from __future__ import annotations

import math
from collections import deque

import numpy as np

from controllers.estimation import EstimatorContext
from controllers.estimation.noise import NoiseSpec
from controllers.laws import Measurement
from controllers.model.bspline_beam import BSplineBeam, DeflectionProjector
from controllers.model.closed_chain import ClosedChainModel
from cooparm_mj.plant.view import BeamSnapshot, PlantView

__all__ = ["Measurement", "NoiseSpec", "Observer"]


class Observer:
    """Sensors of ``plant_view`` in the coordinates of the model (see the module docstring).

    ``model_beam_or_model`` is the model's :class:`BSplineBeam` or a :class:`ClosedChainModel` (its
    ``beam`` is used); the basis, and so ``n = len(q_f)``, is the model's. ``delay_ticks`` >= 0;
    ``end_slopes`` removes the grippers' rotation relative to the chord before projecting.
    """

    def __init__(
        self,
        plant_view: PlantView,
        model_beam_or_model: BSplineBeam | ClosedChainModel,
        *,
        noise: NoiseSpec | None = None,
        delay_ticks: int = 0,
        seed: int = 0,
        end_slopes: bool = True,
    ) -> None:
        if isinstance(model_beam_or_model, ClosedChainModel):
            beam = model_beam_or_model.beam
        elif isinstance(model_beam_or_model, BSplineBeam):
            beam = model_beam_or_model
        else:
            raise TypeError(
                f"model_beam_or_model = {model_beam_or_model!r}: expected a BSplineBeam or a ClosedChainModel"
            )
        if not isinstance(delay_ticks, int) or isinstance(delay_ticks, bool) or delay_ticks < 0:
            raise ValueError(f"delay_ticks = {delay_ticks!r}: expected a non-negative integer number of ticks")
        if noise is not None and not isinstance(noise, NoiseSpec):
            raise TypeError(f"noise = {noise!r}: expected a NoiseSpec or None")
        length = plant_view.params.beam.length
        if not math.isclose(beam.length, length, rel_tol=1e-9):
            # A model with a scaled length keeps the plant's sample points inside its own span.
            scale = beam.length / length
        else:
            scale = 1.0
        self.view = plant_view
        self.beam = beam
        self.noise = noise if noise is not None and not noise.is_zero else None
        self.delay_ticks = delay_ticks
        self.rng = np.random.default_rng(seed)
        lay = plant_view.layout
        self.v = scale * np.asarray(lay.v_ref)[lay.free_vertices]
        self.projector = DeflectionProjector(beam, self.v)
        self.end_slopes = bool(end_slopes)
        x = (np.asarray(lay.v_ref)[lay.free_vertices] + 0.5 * length) / length  # 0 .. 1 along the span
        # Hermite cubics with zero end values and unit slope at v = -l/2 (H_1) and v = +l/2 (H_2), (2, m)
        self._hermite = length * np.stack([x - 2.0 * x**2 + x**3, x**3 - x**2])
        # the projection of both channels at once: (q_f, qd_f) = (w, dw)^T P^T - (delta, ddelta)^T (P H^T)^T
        self._PT = np.ascontiguousarray(self.projector.pinv.T)  # (m, n)
        self._HPT = self._hermite @ self._PT  # (2, n)
        self._m = len(self.v)
        self._PH = np.concatenate([self._PT, -self._HPT])  # (m + 2, n)
        self._X = np.zeros((2, self._m + 2))  # work row pair: (w, delta_1, delta_2), (dw, rates)
        self._Xw, self._Xf = self._X[:, : self._m], self._X.reshape(-1)  # views: the samples, all flat
        grasp = plant_view.params.arms.grasp_angle
        self._gamma = (grasp, math.pi - grasp)
        self._buffer: deque[Measurement] = deque(maxlen=delay_ticks + 1)

    @property
    def n_flex(self) -> int:
        return self.beam.n

    def estimator_context(
        self, model: ClosedChainModel, control_dt: float, options: dict | None = None
    ) -> EstimatorContext:
        """What an estimator of this observer's measurements is given.

        Args:
            model: the controller's model.
            control_dt: the control step, s (one tick of the delay).
            options: the estimator's options (a scenario's ``[estimator]`` table without ``kind``).

        Returns:
            A :class:`controllers.estimation.EstimatorContext` with this observer's delay, noise
            figures (zeros when it adds none) and projection of the vertex deflections on ``q_f``.
        """
        noise = self.noise if self.noise is not None else NoiseSpec()
        return EstimatorContext(
            model, float(control_dt), self.delay_ticks, noise, self.projector.pinv.copy(), dict(options or {})
        )

    def sample(self, snapshot: BeamSnapshot | None = None) -> Measurement:
        """The sensors now (noise added, no delay). Reads the current ``mjData`` sensors, which
        ``mj_forward``/``mj_step`` computed at the state they started from. ``snapshot``: the
        plant's :meth:`PlantView.beam_snapshot` for this state, when already computed."""
        view = self.view
        snap = snapshot if snapshot is not None else view.beam_snapshot()
        enc = snap.encoders  # angles, then rates: the Measurement's arrays are views of it
        phi, dphi = enc[:6], enc[6:]
        f1, f2 = snap.wrenches[0], snap.wrenches[1]
        wdw = snap.s_w_dw[1:]  # (2, m): w and dw
        nz = self.noise
        if nz is not None:
            r = self.rng
            phi = phi + nz.joint_angle * r.standard_normal(6)
            dphi = dphi + nz.joint_rate * r.standard_normal(6)
            f2 = f2 + np.array([nz.force, nz.force, nz.torque]) * r.standard_normal(3)
            m = wdw.shape[1]
            wdw = wdw + [nz.vertex_position * r.standard_normal(m), nz.vertex_velocity * r.standard_normal(m)]
            # drawn last, so that the other channels' noise is the same with or without this sensor
            f1 = f1 + np.array([nz.force, nz.force, nz.torque]) * r.standard_normal(3)
        # (q_f, qd_f) = (w, dw) P^T - (delta, ddelta) (P H^T)^T as one product: the samples and the
        # end slopes (zero without end_slopes) side by side in X, times (P^T; -(P H^T)^T)
        np.copyto(self._Xw, wdw)
        if self.end_slopes:
            psi1, psi2, om1, om2, th, thd = snap.angles
            Xf, m = self._Xf, self._m
            Xf[m] = math.remainder(psi1 - self._gamma[0] - th, 2.0 * math.pi)
            Xf[m + 1] = math.remainder(psi2 - self._gamma[1] - th, 2.0 * math.pi)
            Xf[2 * m + 2] = om1 - thd
            Xf[2 * m + 3] = om2 - thd
        q = np.dot(self._X, self._PH)  # (2, n): q_f, qd_f
        return Measurement(float(view.data.time), phi, dphi, q[0], q[1], f2, f1)

    def measure(self, snapshot: BeamSnapshot | None = None) -> Measurement:
        """One tick: take a sample and return the one taken ``delay_ticks`` ticks ago (the oldest
        available before the buffer has filled)."""
        self._buffer.append(self.sample(snapshot))
        return self._buffer[0]

    def reset(self, seed: int | None = None) -> None:
        """Empty the delay buffer (and reseed the noise when ``seed`` is given)."""
        self._buffer.clear()
        if seed is not None:
            self.rng = np.random.default_rng(seed)
