"""Rerun recording of a closed-loop run, on a ``sim_time`` timeline, with a default blueprint.

Entities (the paper's plane (x, y) is drawn as Rerun's (x, z), y = 0):

* ``world/arms/arm{1,2}``: the links (plant truth); ``world/beam/plant``: the rod's vertices;
  ``world/beam/model``: the beam shape the model reconstructs from the observer's q_f;
  ``world/beam/reference``: the reference chord;
* ``magnified/plant``, ``magnified/model``: deflection relative to the chord, magnified by
  ``magnify`` (default chosen so that the static sag of the beam spans 3 cm on screen);
* ``series/pose/{p_ox,p_oy,theta}`` and ``.../{...}_ref``, ``series/error/...``, ``series/q_f/k``,
  ``series/dq_f/k``, ``series/tau/j``, ``series/r/j``, ``series/f2/{fx,fy,m}``.

3D entities are logged every ``decimation`` ticks; the time series are buffered and sent as
columns every ``flush_every`` ticks (``send_columns``), which keeps logging cheap. The file is
written as the run goes (``RecordingStream.save``), so a run that stops early leaves its partial
recording.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

POSE_NAMES = ("p_ox", "p_oy", "theta")


def _xz(points: np.ndarray) -> np.ndarray:
    """Plane points (..., 2) to Rerun 3D (..., 3) with y = 0."""
    p = np.asarray(points, dtype=float)
    return np.stack([p[..., 0], np.zeros(p.shape[:-1]), p[..., 1]], axis=-1)


def blueprint(n_flex_shown: int) -> rrb.Blueprint:
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(origin="/world", name="arms and beam (plant truth, model shape)"),
                rrb.Spatial3DView(origin="/magnified", name="deflection relative to the chord, magnified"),
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/series/pose", name="beam pose and reference"),
                rrb.TimeSeriesView(origin="/series/error", name="tracking errors"),
                rrb.TimeSeriesView(origin="/series/q_f", name="flexible coordinates q_f"),
                rrb.TimeSeriesView(origin="/series/dq_f", name="flexible rates dq_f"),
            ),
            rrb.Vertical(
                rrb.TimeSeriesView(origin="/series/tau", name="joint torques"),
                rrb.TimeSeriesView(origin="/series/r", name="sliding variables r"),
                rrb.TimeSeriesView(origin="/series/f2", name="wrist wrench f2"),
            ),
        ),
        collapse_panels=True,
    )


class Recorder:
    """Logs one run to ``path`` (.rrd). Call :meth:`tick` after each control tick, :meth:`close` at the end."""

    def __init__(
        self,
        path: str | Path,
        *,
        model,
        params,
        decimation: int = 10,
        flush_every: int = 200,
        magnify: float | None = None,
        n_flex_shown: int = 3,
    ) -> None:
        if decimation < 1:
            raise ValueError(f"decimation = {decimation!r}: expected an integer >= 1")
        self.rec = rr.RecordingStream("cooparm", recording_id=None)
        self.rec.save(str(path), default_blueprint=blueprint(n_flex_shown))
        self.model, self.params = model, params
        self.decimation, self.flush_every = decimation, flush_every
        length = params.beam.length
        sag = params.beam.rho_A * max(params.plant.gravity, 1.0) * length**4 / (384 * params.beam.EI)
        self.magnify = magnify if magnify is not None else 0.03 / sag
        self.v_draw = np.linspace(-0.5 * length, 0.5 * length, 41)
        self.basis_draw = model.beam.basis(self.v_draw)  # (41, n)
        self.n_flex_shown = min(n_flex_shown, model.n_flex)
        self._k = 0
        self._buf: dict[str, list] = {}
        self._times: list[float] = []
        self.rec.set_time("sim_time", duration=0.0)
        self.rec.log("magnified", rr.TextDocument(f"deflection x {self.magnify:.3g}"), static=True)

    def _push(self, name: str, value: float) -> None:
        self._buf.setdefault(name, []).append(float(value))

    def tick(self, t: float, plant, meas, ref, out, q_r_d) -> None:
        view = plant.view
        frame = view.chord_frame()
        self._times.append(t)
        for i, nm in enumerate(POSE_NAMES):
            self._push(f"series/pose/{nm}", frame.pose[i])
            self._push(f"series/pose/{nm}_ref", q_r_d[i])
            self._push(f"series/error/{nm}", q_r_d[i] - frame.pose[i])
        for k in range(self.n_flex_shown):
            self._push(f"series/q_f/{k + 1}", meas.q_f[k])
            self._push(f"series/dq_f/{k + 1}", meas.dq_f[k])
        for j in range(6):
            self._push(f"series/tau/{j + 1}", out.tau[j])
            self._push(f"series/r/{j + 1}", out.r[j])
        for i, nm in enumerate(("fx", "fy", "m")):
            self._push(f"series/f2/{nm}", meas.f2[i])
        if self._k % self.decimation == 0:
            self._log_scene(t, view, frame, meas, q_r_d)
        self._k += 1
        if len(self._times) >= self.flush_every:
            self.flush()

    def _log_scene(self, t, view, frame, meas, q_r_d) -> None:
        rec = self.rec
        rec.set_time("sim_time", duration=t)
        arms = view.arm_points()
        rec.log("world/arms", rr.LineStrips3D(_xz(arms), radii=0.02, colors=[[140, 150, 180], [140, 150, 180]]))
        rec.log(
            "world/beam/plant", rr.LineStrips3D([_xz(view.vertex_positions())], radii=0.004, colors=[[220, 140, 50]])
        )
        th = frame.pose[2]
        t_hat, n_hat = np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])
        eps = self.basis_draw @ meas.q_f
        model_pts = frame.pose[:2] + np.outer(self.v_draw, t_hat) + np.outer(eps, n_hat)
        rec.log("world/beam/model", rr.LineStrips3D([_xz(model_pts)], radii=0.002, colors=[[60, 160, 230]]))
        thd = q_r_d[2]
        td = np.array([np.cos(thd), np.sin(thd)])
        ends = np.array(
            [q_r_d[:2] - 0.5 * self.params.beam.length * td, q_r_d[:2] + 0.5 * self.params.beam.length * td]
        )
        rec.log("world/beam/reference", rr.LineStrips3D([_xz(ends)], radii=0.001, colors=[[90, 200, 90]]))
        # magnified deflection in the chord frame, drawn about the origin
        s, w = view.deflections()
        plant_m = np.stack([s, self.magnify * w], axis=-1)
        model_m = np.stack([self.v_draw, self.magnify * eps], axis=-1)
        rec.log("magnified/plant", rr.LineStrips3D([_xz(plant_m)], radii=0.003, colors=[[220, 140, 50]]))
        rec.log("magnified/model", rr.LineStrips3D([_xz(model_m)], radii=0.002, colors=[[60, 160, 230]]))

    def flush(self) -> None:
        if not self._times:
            return
        times = rr.TimeColumn("sim_time", duration=np.asarray(self._times))
        for name, values in self._buf.items():
            self.rec.send_columns(name, indexes=[times], columns=rr.Scalars.columns(scalars=np.asarray(values)))
        self._buf.clear()
        self._times.clear()

    def close(self) -> None:
        self.flush()
        self.rec.flush()
        self.rec.disconnect()
