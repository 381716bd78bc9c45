"""Rerun recording of a closed-loop run, on a ``sim_time`` timeline, with a default blueprint.

Entities (the paper's plane (x, y) is drawn as Rerun's (x, z), y = 0):

* ``world/arms/arm{1,2}``: the links (plant truth); ``world/beam/plant``: the rod's vertices;
  ``world/beam/model``: the beam shape the model reconstructs from the observer's q_f;
  ``world/beam/reference``: the reference chord;
* ``magnified/plant``, ``magnified/model``: deflection relative to the chord, magnified by
  ``magnify`` (default chosen so that the static sag of the beam spans 3 cm on screen);
* ``series/pose/{p_ox,p_oy,theta}`` and ``.../{...}_ref``, ``series/error/...``, ``series/q_f/k``,
  ``series/dq_f/k``, ``series/tau/j``, ``series/r/j``, ``series/f2/{fx,fy,m}``.

3D entities are logged every ``decimation`` ticks (default 20: 50 Hz at 1 kHz control), the time
series every ``series_decimation`` ticks (default 5: 200 Hz; ``timeseries.npz`` keeps every tick).
Both are buffered and sent as columns (``send_columns``) every ``flush_every`` samples and at
:meth:`Recorder.close`: one ``rr.log`` per entity and tick costs about 0.1 ms, a buffered tick a few
microseconds. The file is written as the run goes (``RecordingStream.save``); a run that stops early
leaves its partial recording, flushed by ``close`` (which the run calls whatever happens).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from controllers.config import check_integer

__all__ = ["blueprint", "POSE_NAMES", "Recorder"]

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
    """Logs one run to ``path`` (.rrd). Call :meth:`start` with the plant and the controller's model
    once the loop is built (``run_closed_loop(on_start=recorder.start)``), :meth:`tick` after each
    control tick, :meth:`close` at the end. Nothing is written before :meth:`start`."""

    def __init__(
        self,
        path: str | Path,
        *,
        params,
        decimation: int = 20,
        series_decimation: int = 5,
        flush_every: int = 500,
        magnify: float | None = None,
        n_flex_shown: int = 3,
    ) -> None:
        for name, value in (("decimation", decimation), ("series_decimation", series_decimation)):
            check_integer(f"recording {name}", value, minimum=1)
        self.path, self.params = Path(path), params
        self.decimation, self.series_decimation, self.flush_every = decimation, series_decimation, flush_every
        length = params.beam.length
        sag = params.beam.rho_A * max(params.gravity, 1.0) * length**4 / (384 * params.beam.EI)
        self.magnify = magnify if magnify is not None else 0.03 / sag
        self.v_draw = np.linspace(-0.5 * length, 0.5 * length, 41)
        self._n_flex_asked = n_flex_shown
        self.rec = None

    def start(self, plant, model) -> None:
        """Open the recording for a run of ``plant`` whose controller uses ``model`` (its basis draws
        the model's beam shape from the observer's q_f, so it must be the loop's own model)."""
        del plant  # the scene is read from the plant's view at each tick
        self.model = model
        self.basis_draw = model.beam.basis(self.v_draw)  # (41, n)
        self.n_flex_shown = n = min(self._n_flex_asked, model.n_flex)
        self.rec = rr.RecordingStream("cooparm", recording_id=None)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        self.rec.save(str(self.path), default_blueprint=blueprint(n))
        self._k = 0
        self._series = (
            [f"series/pose/{nm}" for nm in POSE_NAMES]
            + [f"series/pose/{nm}_ref" for nm in POSE_NAMES]
            + [f"series/error/{nm}" for nm in POSE_NAMES]
            + [f"series/q_f/{k + 1}" for k in range(n)]
            + [f"series/dq_f/{k + 1}" for k in range(n)]
            + [f"series/tau/{j + 1}" for j in range(6)]
            + [f"series/r/{j + 1}" for j in range(6)]
            + [f"series/f2/{nm}" for nm in ("fx", "fy", "m")]
        )
        self._rows: list[np.ndarray] = []
        self._times: list[float] = []
        self._scene: dict[str, list[np.ndarray]] = {path: [] for path in self.STYLE}
        self._scene_times: list[float] = []
        self.rec.set_time("sim_time", duration=0.0)
        self.rec.log("magnified", rr.TextDocument(f"deflection x {self.magnify:.3g}"), static=True)
        self._log_style()

    def tick(self, t: float, plant, meas, ref, out, q_r_d) -> None:
        view = plant.view
        k = self._k
        self._k += 1
        scene = k % self.decimation == 0
        if k % self.series_decimation and not scene:
            return
        frame = view.chord_frame()
        if k % self.series_decimation == 0:
            n = self.n_flex_shown
            self._times.append(t)
            self._rows.append(
                np.concatenate(
                    [frame.pose, q_r_d, q_r_d - frame.pose, meas.q_f[:n], meas.dq_f[:n], out.tau, out.r, meas.f2]
                )
            )
        if scene:
            self._log_scene(t, view, frame, meas, q_r_d)
            if len(self._scene_times) >= self.flush_every:
                self.flush()
        if len(self._times) >= self.flush_every:
            self.flush()

    # entity: (radius m, colour); logged once as static, so that each tick sends only the strips
    STYLE = {
        "world/arms": (0.02, [140, 150, 180]),
        "world/beam/plant": (0.004, [220, 140, 50]),
        "world/beam/model": (0.002, [60, 160, 230]),
        "world/beam/reference": (0.001, [90, 200, 90]),
        "magnified/plant": (0.003, [220, 140, 50]),
        "magnified/model": (0.002, [60, 160, 230]),
    }

    def _log_style(self) -> None:
        for path, (radius, colour) in self.STYLE.items():
            self.rec.log(path, rr.LineStrips3D.from_fields(radii=radius, colors=colour), static=True)

    def _log_scene(self, t, view, frame, meas, q_r_d) -> None:
        """Buffer one scene sample: each entity's line strips, points in Rerun 3D."""
        buf = self._scene
        self._scene_times.append(t)
        buf["world/arms"].append(_xz(view.arm_points()))
        buf["world/beam/plant"].append(_xz(view.vertex_positions()))
        th = frame.pose[2]
        t_hat, n_hat = np.array([np.cos(th), np.sin(th)]), np.array([-np.sin(th), np.cos(th)])
        eps = self.basis_draw @ meas.q_f
        model_pts = frame.pose[:2] + np.outer(self.v_draw, t_hat) + np.outer(eps, n_hat)
        buf["world/beam/model"].append(_xz(model_pts))
        thd = q_r_d[2]
        td = np.array([np.cos(thd), np.sin(thd)])
        half = 0.5 * self.params.beam.length
        buf["world/beam/reference"].append(_xz(np.array([q_r_d[:2] - half * td, q_r_d[:2] + half * td])))
        # magnified deflection in the chord frame, drawn about the origin
        s, w = view.deflections(frame)
        buf["magnified/plant"].append(_xz(np.stack([s, self.magnify * w], axis=-1)))
        buf["magnified/model"].append(_xz(np.stack([self.v_draw, self.magnify * eps], axis=-1)))

    def flush(self) -> None:
        """Send the buffered samples as columns."""
        if self._times:
            times = rr.TimeColumn("sim_time", duration=np.asarray(self._times))
            values = np.asarray(self._rows)
            for i, name in enumerate(self._series):
                self.rec.send_columns(name, indexes=[times], columns=rr.Scalars.columns(scalars=values[:, i]))
            self._rows.clear()
            self._times.clear()
        if self._scene_times:
            times = rr.TimeColumn("sim_time", duration=np.asarray(self._scene_times))
            for path, samples in self._scene.items():
                # one sample is an array of strips (n_strips, n_points, 3) or a single strip (n_points, 3)
                strips = [x for smp in samples for x in (smp if smp.ndim == 3 else [smp])]
                lengths = [len(smp) if smp.ndim == 3 else 1 for smp in samples]
                cols = rr.LineStrips3D.columns(strips=strips).partition(lengths)
                self.rec.send_columns(path, indexes=[times], columns=cols)
                samples.clear()
            self._scene_times.clear()

    def close(self) -> None:
        if self.rec is None:  # never started: nothing was written
            return
        self.flush()
        self.rec.flush()
        self.rec.disconnect()
