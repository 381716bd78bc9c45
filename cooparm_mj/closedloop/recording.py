"""Rerun recording of a closed-loop run, on a ``sim_time`` timeline, with a default blueprint.

Entities (the paper's plane (x, y) is drawn as Rerun's (x, z); units SI unless the path says):

* ``world/arms/arm1``, ``world/arms/arm2``: each arm's links, shoulder to jaw face (plant truth);
  ``world/beam/plant``: the rod's vertices (orange, thick); ``world/beam/model``: the beam shape the
  controller's model reconstructs from the observer's q_f (blue, drawn 5 cm in front of the plant's);
  ``world/beam/reference``: the reference chord (green, 10 cm in front), so that the three never
  overlap on screen; shown twice, the whole scene and a close-up of the beam from above the front
  in which the three step down the screen (:func:`scene_eyes`); ``legend``: what each colour is (a
  text view);
* ``magnified/plant``, ``magnified/model``: the deflection relative to the chord, magnified by
  ``magnify`` (default: the static sag spans 3 cm), as 2D strips (chord coordinate in m, magnified
  deflection in m) shown head-on in a 2D (orthographic) view whose name states the factor;
* ``series/position/{p_ox,p_oy}`` [m] and ``..._ref``, ``series/angle/{theta,theta_ref}`` [rad],
  ``series/error/position/{p_ox,p_oy}`` [mm], ``series/error/angle/theta`` [mrad] (shown twice: the
  whole run, and from ``steady_from`` s on, where the steady-state error is readable),
  ``series/q_f/{1..n}`` [m] and ``series/dq_f/{1..n}`` [m/s] (every flexible coordinate; dq_f shown
  twice like the errors),
  ``series/tau/{shoulder,elbow,wrist}/{arm1,arm2}`` [N m] with ``.../upper_limit`` and ``.../lower_limit``
  (the motor limits), ``series/r/{arm1,arm2}/{shoulder,elbow,wrist}`` [rad/s] (shown twice), and
  ``series/f2/force/{fx,fy}`` [N], ``series/f2/moment/m`` [N m].

Each measured series and its reference share a hue (the reference lighter and thinner); no two
quantities of a view share a colour. The whole-run time-series views share one linked time axis.
3D entities are logged every ``decimation`` ticks (default 20:
50 Hz at 1 kHz control), the time series every ``series_decimation`` ticks (default 5: 200 Hz;
``timeseries.npz`` keeps every tick). A recorded tick copies what it reads off the plant, the
measurement and the reference into one row of a preallocated buffer (a series row, a scene row: one
or two numpy calls each); every ``flush_every`` samples (default 2000: 10 s of series at 200 Hz)
and at :meth:`Recorder.close` the buffered block is turned into the entities' values with
whole-block operations (the internal force, the errors, the scene's strips in Rerun 3D) and sent as
two Arrow record batches (``RecordingStream.send_record_batch``: the series, the scene), which
Rerun splits into the same chunks as one ``send_columns`` per entity, so that the loop's tick pays
for copies only and a block costs two calls, not one per entity. The file is written as the run goes
(``RecordingStream.save``); a run that stops early leaves its partial recording, flushed by
``close`` (which the run calls whatever happens). Reading it back: the README, *Rerun recording*.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pyarrow as pa
import rerun as rr
import rerun.blueprint as rrb

from controllers.config import check_integer
from controllers.model.internal_force import internal_force
from cooparm_mj.plant.view import chord_coordinates

__all__ = ["blueprint", "JOINTS", "POSE_NAMES", "Recorder", "scene_eyes", "series_paths"]

POSE_NAMES = ("p_ox", "p_oy", "theta")
JOINTS = ("shoulder", "elbow", "wrist")
ARM_NAMES = ("arm1", "arm2")
_FRONT = {"world/beam/model": -0.05, "world/beam/reference": -0.10}  # m toward the viewer (Rerun -y)
# qualitative colours (matplotlib's tab10): one per quantity in a view
_TAB = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75),
        (227, 119, 194), (127, 127, 127), (188, 189, 34), (23, 190, 207), (0, 0, 0)]  # fmt: skip
LEGEND = """**Beam**: **orange** the plant (MuJoCo rod vertices); **blue** the controller's model (the shape
it rebuilds from the observer's q_f), drawn 5 cm in front; **green** the reference chord, 10 cm in
front. The close-up looks from above the front, so the three step down the screen. Arms: grey-blue.
Magnified: plant orange, model blue.

**Series**: a quantity and its reference share a colour, the reference lighter and thinner.
Hover a curve for its name. Views without a legend:
q_f, dq_f: coordinates 1-11 blue, orange, green, red, purple, brown, pink, grey, olive, cyan, black;
r: arm1 shoulder, elbow, wrist blue, orange, green, arm2 red, purple, brown;
torques: arm1 blue, arm2 orange, motor limits grey."""


def _xz(points: np.ndarray, y: float = 0.0) -> np.ndarray:
    """Plane points (..., 2) to Rerun 3D (..., 3) at depth ``y``."""
    p = np.asarray(points, dtype=float)
    return np.stack([p[..., 0], np.full(p.shape[:-1], y), p[..., 1]], axis=-1)


def series_paths(n_flex: int) -> list[str]:
    """The time-series entities, in the order of a recorded row."""
    return (
        [f"series/position/{nm}" for nm in POSE_NAMES[:2]]
        + ["series/angle/theta"]
        + [f"series/position/{nm}_ref" for nm in POSE_NAMES[:2]]
        + ["series/angle/theta_ref"]
        + [f"series/error/position/{nm}" for nm in POSE_NAMES[:2]]
        + ["series/error/angle/theta"]
        + [f"series/q_f/{k + 1}" for k in range(n_flex)]
        + [f"series/dq_f/{k + 1}" for k in range(n_flex)]
        + [f"series/tau/{jn}/{arm}" for arm in ARM_NAMES for jn in JOINTS]
        + [f"series/r/{arm}/{jn}" for arm in ARM_NAMES for jn in JOINTS]
        + ["series/f2/force/fx", "series/f2/force/fy", "series/f2/moment/m"]
        + ["series/internal/force/T", "series/internal/force/S", "series/internal/moment/M"]
        + ["series/internal/force/T_setpoint", "series/internal/force/S_setpoint", "series/internal/moment/M_setpoint"]
    )


def _eye(target, distance: float, azimuth: float, elevation: float) -> rrb.EyeControls3D:
    """An orbital eye ``distance`` m from ``target`` (Rerun 3D), ``azimuth`` rad from the head-on
    direction (the viewer on Rerun -y, looking at the paper's plane) toward +x, ``elevation`` rad above."""
    c = np.asarray(target, dtype=float)
    d = distance * np.array(
        [np.sin(azimuth) * np.cos(elevation), -np.cos(azimuth) * np.cos(elevation), np.sin(elevation)]
    )
    return rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=c + d, look_target=c, eye_up=[0.0, 0.0, 1.0])


def scene_eyes(
    scene_box: tuple[float, float, float, float], beam_centre: tuple[float, float], length: float
) -> tuple[rrb.EyeControls3D, rrb.EyeControls3D]:
    """The two 3D views' eyes: the whole scene (``scene_box``: x_min, x_max, y_min, y_max in the
    paper's plane, m), from the front, a little to the right and above; and a close-up of the beam
    (centre ``beam_centre``, plane m) from 40 deg above the front, so that the model's and the
    reference's offsets toward the viewer (5 and 10 cm) show as steps down the screen. The distances
    are chosen for the view sizes of the README's screenshot (Rerun's default field of view): there
    the scene's height fills most of its view, the beam about half of its view's width."""
    x0, x1, y0, y1 = scene_box
    centre = (0.5 * (x0 + x1), 0.0, 0.5 * (y0 + y1))
    whole = _eye(centre, 0.65 * (y1 - y0) / np.tan(np.radians(27.5)), 0.25, 0.2)
    beam = _eye((beam_centre[0], _FRONT["world/beam/model"], beam_centre[1]), 1.25 * length, 0.2, 0.7)
    return whole, beam


def blueprint(
    n_flex_shown: int,
    *,
    magnify: float = 1.0,
    length: float = 0.5,
    steady_from: float = 0.5,
    scene_box: tuple[float, float, float, float] = (-1.5, 1.5, 0.0, 2.2),
    beam_centre: tuple[float, float] = (0.0, 2.0),
) -> rrb.Blueprint:
    """The default layout. ``scene_box`` (x_min, x_max, y_min, y_max in the paper's plane, m) is what
    the whole-scene 3D view frames; ``beam_centre`` (plane x, y, m) is where the beam close-up looks.

    A legend sits in a corner the paper run's data leave free (the beam pose: top right, where every
    move has ended; the whole-run position error: bottom right, under the settled error). Views
    where a legend would cover data have none: those of many series (q_f, dq_f: one per flexible
    coordinate; r: six; the torques with their limits, named by colour in the view's name), the
    steady-state error views (the whole-run view above each has the legend) and the one-series views.
    The legend text view gives their colours, and hovering a curve names it. dq_f, r and the errors
    are shown over the whole run and again from ``steady_from`` s on, each on its own y-scale, so
    that the first-50-ms transient does not flatten the rest. The beam position is one view per
    coordinate (p_ox and p_oy move by 0.25 m and 0.2 m about 0 and 2 m: together, each looked flat)."""
    del n_flex_shown  # every flexible coordinate is in its view
    steady = rrb.VisibleTimeRange(
        "sim_time", start=rrb.TimeRangeBoundary.absolute(seconds=steady_from), end=rrb.TimeRangeBoundary.infinite()
    )
    linked = rrb.TimeAxis(link=rrb.components.LinkAxis.LinkToGlobal)  # whole-run views share their x axis
    after = f"from t = {steady_from:g} s"

    def ts(origin: str, name: str, corner: str | None = "RightBottom", *, steady_only: bool = False, **kw):
        legend = (
            rrb.PlotLegend(visible=False) if corner is None else rrb.PlotLegend(corner=getattr(rrb.Corner2D, corner))
        )
        if steady_only:
            kw["time_ranges"] = steady
        else:
            kw["axis_x"] = linked
        return rrb.TimeSeriesView(origin=origin, name=name, plot_legend=legend, **kw)

    whole_eye, beam_eye = scene_eyes(scene_box, beam_centre, length)
    half = 0.6 * length
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial3DView(
                    origin="/world", name="arms and beam, whole scene", eye_controls=whole_eye, line_grid=False
                ),
                rrb.Spatial3DView(
                    origin="/world",
                    name="beam: plant orange, model blue, ref. green",
                    eye_controls=beam_eye,
                    line_grid=False,
                ),
                rrb.Spatial2DView(
                    origin="/magnified",
                    name=f"deflection x {magnify:.3g} off the chord [m]",
                    visual_bounds=rrb.VisualBounds2D(x_range=[-half, half], y_range=[-0.5 * half, 0.5 * half]),
                ),
                rrb.TextDocumentView(origin="/legend", name="legend"),
                row_shares=[2.5, 2.5, 1.7, 3.3],
            ),
            rrb.Vertical(
                ts(
                    "/series/position",
                    "beam position p_ox and reference [m]",
                    "RightTop",
                    contents=["/series/position/p_ox", "/series/position/p_ox_ref"],
                ),
                ts(
                    "/series/position",
                    "beam position p_oy and reference [m]",
                    "RightTop",
                    contents=["/series/position/p_oy", "/series/position/p_oy_ref"],
                ),
                ts("/series/angle", "beam angle and reference [rad]", "RightTop"),
                ts("/series/error/position", "position error, whole run [mm]"),
                ts("/series/error/position", f"position error {after} [mm]", None, steady_only=True),
                ts("/series/error/angle", "angle error, whole run [mrad]", None),
                ts("/series/error/angle", f"angle error {after} [mrad]", None, steady_only=True),
            ),
            rrb.Vertical(
                ts("/series/q_f", "flexible coordinates q_f [m]", None),
                ts("/series/dq_f", "flexible rates dq_f, whole run [m/s]", None),
                ts("/series/dq_f", f"flexible rates dq_f {after} [m/s]", None, steady_only=True),
                ts("/series/r", "sliding variables r, whole run [rad/s]", None),
                ts("/series/r", f"sliding variables r {after} [rad/s]", None, steady_only=True),
            ),
            rrb.Vertical(
                *(ts(f"/series/tau/{jn}", f"{jn} torque [N m]: arm1 blue, arm2 orange", None) for jn in JOINTS),
                ts("/series/f2/force", "wrist force f2 [N]: fx blue, fy orange", None),
                ts("/series/internal/force", "internal force T, S and setpoints [N]"),
                ts("/series/internal/moment", "internal moment M and setpoint [N m]"),
            ),
            column_shares=[1.0, 1.0, 1.0, 1.0],
        ),
        collapse_panels=True,
    )


def _field_of(entity: str, descriptor, array: pa.Array) -> tuple[pa.Field, pa.Array]:
    """One component column of a record batch: the Arrow field that names its entity and its
    component (the ``rerun:*`` metadata :meth:`rerun.RecordingStream.send_record_batch` reads), and
    its array (one row per sample)."""
    meta = {
        "rerun:kind": "data",
        "rerun:entity_path": entity,
        "rerun:archetype": descriptor.archetype,
        "rerun:component": descriptor.component,
        "rerun:component_type": descriptor.component_type,
    }
    return pa.field(f"{entity}:{descriptor.component}", array.type, metadata=meta), array


def _component_column(entities: list[str], descriptor, values: np.ndarray) -> list[tuple[pa.Field, pa.Array]]:
    """A column per entity of one-value rows (``values`` (entities, samples)): what
    ``rr.Scalars.columns(scalars=values[i])`` gives each entity, built with one offsets array."""
    offsets = pa.array(np.arange(values.shape[1] + 1, dtype=np.int32))
    return [
        _field_of(entity, descriptor, pa.ListArray.from_arrays(offsets, pa.array(row)))
        for entity, row in zip(entities, values, strict=True)
    ]


def _send_block(rec: rr.RecordingStream, t: np.ndarray, columns: list[tuple[pa.Field, pa.Array]]) -> None:
    """Send a block of samples at times ``t`` (s) on ``sim_time`` as one record batch, which Rerun
    splits into one chunk per entity: the same chunks as one ``send_columns`` per entity, in one call
    instead of one per entity (each of those cost 0.15 to 0.26 ms of Python, more than the data)."""
    times = rr.TimeColumn("sim_time", duration=t)
    name = times.timeline_name()
    index = pa.field(name, pa.duration("ns"), metadata={"rerun:kind": "index", "rerun:index_name": name})
    fields, arrays = zip(*columns, strict=True)
    batch = pa.RecordBatch.from_arrays([times.as_arrow_array(), *arrays], schema=pa.schema([index, *fields]))
    rec.send_record_batch(batch)


class _Buffer:
    """Rows of one preallocated (capacity, width) float array, handed out one at a time to be
    written in place, and taken back as a block."""

    def __init__(self, capacity: int, width: int) -> None:
        self.rows = np.empty((capacity, width))
        self.count = 0

    def next_row(self) -> np.ndarray:
        row = self.rows[self.count]
        self.count += 1
        return row

    def full(self) -> bool:
        return self.count == len(self.rows)

    def take(self) -> np.ndarray:
        """The rows written since the last take (a view: read it before writing the next row)."""
        block, self.count = self.rows[: self.count], 0
        return block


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
        flush_every: int = 2000,
        magnify: float | None = None,
        n_flex_shown: int | None = None,
        steady_from: float = 0.5,
        internal_force_setpoint=(0.0, 0.0, 0.0),
    ) -> None:
        for name, value in (
            ("decimation", decimation),
            ("series_decimation", series_decimation),
            ("flush_every", flush_every),
        ):
            check_integer(f"recording {name}", value, minimum=1)
        self.path, self.params = Path(path), params
        self.decimation, self.series_decimation, self.flush_every = decimation, series_decimation, flush_every
        length = params.beam.length
        sag = params.beam.rho_A * max(params.gravity, 1.0) * length**4 / (384 * params.beam.EI)
        self.magnify = magnify if magnify is not None else 0.03 / sag
        self.v_draw = np.linspace(-0.5 * length, 0.5 * length, 41)
        self._n_flex_asked = n_flex_shown  # None: every flexible coordinate
        self.steady_from = steady_from
        self.limits = np.asarray(params.arms.torque_limits, dtype=float)
        self.setpoint = np.asarray(internal_force_setpoint, dtype=float)
        self.rec = None

    def start(self, plant, model) -> None:
        """Open the recording for a run of ``plant`` whose controller uses ``model`` (its basis draws
        the model's beam shape from the observer's q_f, so it must be the loop's own model)."""
        self.model = model
        # what the 3D views frame: the arms and the beam as they start (the motion is a few cm)
        view = plant.view
        pts = np.concatenate([np.concatenate(view.arm_points()), view.vertex_positions()])
        scene_box = (pts[:, 0].min(), pts[:, 0].max(), min(pts[:, 1].min(), 0.0), pts[:, 1].max())
        beam_centre = tuple(view.chord_frame().pose[:2])
        self.basis_draw = model.beam.basis(self.v_draw)  # (41, n)
        self.n_flex_shown = n = model.n_flex if self._n_flex_asked is None else min(self._n_flex_asked, model.n_flex)
        self.rec = rr.RecordingStream("cooparm", recording_id=None)
        self.path.parent.mkdir(parents=True, exist_ok=True)
        bp = blueprint(
            n,
            magnify=self.magnify,
            length=self.params.beam.length,
            steady_from=self.steady_from,
            scene_box=scene_box,
            beam_centre=beam_centre,
        )
        self.rec.save(str(self.path), default_blueprint=bp)
        self._k = 0
        self._series_paths = ["/" + path for path in series_paths(n)]  # the entities, as Rerun names them
        # per-row scale to the units in the paths: errors in mm and mrad
        self._scale = np.ones(len(self._series_paths))
        self._scale[6:9] = 1e3
        self._t_last = 0.0
        # the buffers, one row per recorded tick; their columns are read by _series_values (t, the
        # pose, q_r_d, n q_f and n dq_f, tau, r, f2, two wrenches: 28 + 2 n) and _scene_strips
        self._series_buf = _Buffer(self.flush_every, 28 + 2 * n)
        self._scene_buf = _Buffer(self.flush_every, 7 + model.n_flex + 2 * view.n_drawing_points)
        self._n_rod = view.layout.nvert
        self.rec.set_time("sim_time", duration=0.0)
        self.rec.log("legend", rr.TextDocument(LEGEND, media_type=rr.MediaType.MARKDOWN), static=True)
        self._log_style()
        self._log_limits(0.0)

    def tick(self, t: float, plant, meas, ref, out, q_r_d) -> None:
        """Buffer this tick's row(s) (a series row every ``series_decimation`` ticks, a scene row
        every ``decimation``); send the buffers when one is full."""
        k = self._k
        self._k += 1
        series, scene = k % self.series_decimation == 0, k % self.decimation == 0
        if not (series or scene):
            return
        view = plant.view
        # the loop's own snapshot of this tick when there is one (the same chord pose and wrenches)
        snap = getattr(plant, "tick_snapshot", None)
        pose = (view.chord_frame() if snap is None else snap.frame).pose
        self._t_last = t
        if series:
            n = self.n_flex_shown
            wrenches = view.wrist_wrenches() if snap is None else snap.wrenches
            row = (t,), pose, q_r_d, meas.q_f[:n], meas.dq_f[:n], out.tau, out.r, meas.f2, wrenches.ravel()
            np.concatenate(row, out=self._series_buf.next_row())
        if scene:
            row = self._scene_buf.next_row()
            np.concatenate(((t,), pose, q_r_d, meas.q_f), out=row[: -2 * view.n_drawing_points])
            view.drawing_points(out=row[-2 * view.n_drawing_points :])
        if self._series_buf.full() or self._scene_buf.full():
            self.flush()

    def _series_values(self, block: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The times (s) and the values of every series (one row per entity of ``series_paths``, in
        its units) of a block of series rows: ``t, pose (3), q_r_d (3), q_f (n), dq_f (n), tau (6),
        r (6), f2 (3), both wrist wrenches (6)``. The internal force ``(T, S, M)`` of the wrenches in
        the chord frame is :func:`~controllers.model.internal_force.internal_force` on the block (what
        metrics.json reports, and the run's ``f_int``)."""
        n = self.n_flex_shown
        t, pose, q_r_d = block[:, 0], block[:, 1:4], block[:, 4:7]
        rest = block[:, 7 : 22 + 2 * n]  # q_f, dq_f, tau, r, f2
        f = block[:, 22 + 2 * n :]
        f_int = internal_force(f[:, :3], f[:, 3:], pose[:, 2], self.params.beam.length)
        setpoint = np.broadcast_to(self.setpoint, f_int.shape)
        values = self._scale * np.concatenate([pose, q_r_d, q_r_d - pose, rest, f_int, setpoint], axis=1)
        return t, np.ascontiguousarray(values.T)

    # entity: (radius m, colour); logged once as static, so that each tick sends only the strips
    STYLE = {
        "world/arms/arm1": (0.02, [140, 150, 180]),
        "world/arms/arm2": (0.02, [140, 150, 180]),
        "world/beam/plant": (0.012, [230, 130, 30]),
        "world/beam/model": (0.006, [40, 120, 230]),
        "world/beam/reference": (0.004, [40, 170, 60]),
        "magnified/plant": (0.003, [230, 130, 30]),
        "magnified/model": (0.0015, [40, 120, 230]),
    }

    def _series_styles(self) -> dict[str, tuple[tuple[int, int, int], float, str]]:
        """Each series' (colour, width, legend name): a quantity and its reference share a hue."""
        out = {}

        def light(c):
            return tuple(int(255 - 0.45 * (255 - v)) for v in c)

        for i, nm in enumerate(("p_ox", "p_oy")):
            out[f"series/position/{nm}"] = (_TAB[i], 2.0, nm)
            out[f"series/position/{nm}_ref"] = (light(_TAB[i]), 1.0, f"{nm} reference")
            out[f"series/error/position/{nm}"] = (_TAB[i], 1.5, nm)
        out["series/angle/theta"] = (_TAB[2], 2.0, "theta")
        out["series/angle/theta_ref"] = (light(_TAB[2]), 1.0, "theta reference")
        out["series/error/angle/theta"] = (_TAB[2], 1.5, "theta")
        for k in range(self.n_flex_shown):
            out[f"series/q_f/{k + 1}"] = (_TAB[k % len(_TAB)], 1.5, f"q_f{k + 1}")
            out[f"series/dq_f/{k + 1}"] = (_TAB[k % len(_TAB)], 1.5, f"dq_f{k + 1}")
        for a, arm in enumerate(ARM_NAMES):
            for jn in JOINTS:
                out[f"series/tau/{jn}/{arm}"] = (_TAB[a], 1.5, f"{arm} {jn}")
            for j, jn in enumerate(JOINTS):
                out[f"series/r/{arm}/{jn}"] = (_TAB[3 * a + j], 1.5, f"{arm} {jn}")
        for jn in JOINTS:
            out[f"series/tau/{jn}/upper_limit"] = ((120, 120, 120), 1.0, "+ limit")
            out[f"series/tau/{jn}/lower_limit"] = ((120, 120, 120), 1.0, "- limit")
        for i, nm in enumerate(("fx", "fy")):
            out[f"series/f2/force/{nm}"] = (_TAB[i], 1.5, nm)
        out["series/f2/moment/m"] = (_TAB[2], 1.5, "m")
        for i, (nm, what) in enumerate((("T", "axial"), ("S", "shear"))):
            out[f"series/internal/force/{nm}"] = (_TAB[i], 1.5, f"{nm} ({what})")
            out[f"series/internal/force/{nm}_setpoint"] = (light(_TAB[i]), 1.0, f"{nm} setpoint")
        out["series/internal/moment/M"] = (_TAB[2], 1.5, "M (bending)")
        out["series/internal/moment/M_setpoint"] = (light(_TAB[2]), 1.0, "M setpoint")
        return out

    def _log_style(self) -> None:
        for path, (radius, colour) in self.STYLE.items():
            kind = rr.LineStrips2D if path.startswith("magnified") else rr.LineStrips3D
            self.rec.log(path, kind.from_fields(radii=radius, colors=colour), static=True)
        for path, (colour, width, name) in self._series_styles().items():
            self.rec.log(path, rr.SeriesLines(colors=[colour], widths=[width], names=[name]), static=True)

    def _log_limits(self, t: float) -> None:
        """The motor limits as horizontal lines: one point at the start and one at the end."""
        self.rec.set_time("sim_time", duration=t)
        for jn, limit in zip(JOINTS, self.limits, strict=True):
            self.rec.log(f"series/tau/{jn}/upper_limit", rr.Scalars(limit))
            self.rec.log(f"series/tau/{jn}/lower_limit", rr.Scalars(-limit))

    def _scene_strips(self, block: np.ndarray) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """The times (s) and each scene entity's strip per sample, (samples, points, 3) in Rerun 3D
        ((samples, points, 2) for ``magnified``), of a block of scene rows: ``t, pose (3), q_r_d (3),
        q_f (the model's n), then the plant's drawing points`` (:meth:`PlantView.drawing_points`:
        8 arm points, the rod's vertices, the free vertices), plane coordinates in m."""
        m = len(block)
        t, pose, q_r_d = block[:, 0], block[:, 1:4], block[:, 4:7]
        q_f = block[:, 7 : 7 + self.model.n_flex]
        pts = block[:, 7 + self.model.n_flex :].reshape(m, -1, 2)
        n_rod = 8 + self._n_rod
        arms, rod, free = pts[:, :8], pts[:, 8:n_rod], pts[:, n_rod:]
        th = pose[:, 2]
        t_hat = np.stack([np.cos(th), np.sin(th)], axis=-1)[:, None, :]  # (m, 1, 2)
        n_hat = np.stack([-np.sin(th), np.cos(th)], axis=-1)[:, None, :]
        # one matrix-vector product per sample, as a single sample is drawn (the same rounding)
        eps = np.stack([self.basis_draw @ q for q in q_f])  # (m, 41)
        model_pts = pose[:, None, :2] + self.v_draw[:, None] * t_hat + eps[:, :, None] * n_hat
        thd = q_r_d[:, 2]
        td = np.stack([np.cos(thd), np.sin(thd)], axis=-1)
        half = 0.5 * self.params.beam.length
        ref = np.stack([q_r_d[:, :2] - half * td, q_r_d[:, :2] + half * td], axis=1)
        # magnified deflection in the chord frame, drawn about the origin (2D: y up in Rerun's 2D is
        # down on screen, so the deflection is drawn negated to keep "up" up); the chord coordinates
        # s and deflections w of the free vertices as PlantView.deflections computes them
        s_w = np.array([chord_coordinates(f, p) for f, p in zip(free, pose, strict=True)])  # (m, 2, nfree)
        strips = {
            "world/arms/arm1": _xz(arms[:, :4]),
            "world/arms/arm2": _xz(arms[:, 4:]),
            "world/beam/plant": _xz(rod),
            "world/beam/model": _xz(model_pts, _FRONT["world/beam/model"]),
            "world/beam/reference": _xz(ref, _FRONT["world/beam/reference"]),
            "magnified/plant": np.stack([s_w[:, 0], -self.magnify * s_w[:, 1]], axis=-1),
            "magnified/model": np.stack([np.broadcast_to(self.v_draw, eps.shape), -self.magnify * eps], axis=-1),
        }
        return t, strips

    def flush(self) -> None:
        """Send the buffered samples: the series block as one record batch, the scene block as
        another (:func:`_send_block`)."""
        if self._series_buf.count:
            t, values = self._series_values(self._series_buf.take())
            columns = _component_column(self._series_paths, rr.Scalars.descriptor_scalars(), values)
            _send_block(self.rec, t, columns)
        if self._scene_buf.count:
            t, strips = self._scene_strips(self._scene_buf.take())
            columns = []  # one per entity
            for path, points in strips.items():  # (samples, points, dim): one strip per sample
                kind = rr.LineStrips2D if path.startswith("magnified") else rr.LineStrips3D
                (col,) = kind.columns(strips=points).partition(np.ones(len(t), dtype=int))
                columns.append(_field_of("/" + path, col.component_descriptor(), col.as_arrow_array()))
            _send_block(self.rec, t, columns)

    def close(self) -> None:
        if self.rec is None:  # never started: nothing was written
            return
        self.flush()
        self._log_limits(self._t_last)
        self.rec.flush()
        self.rec.disconnect()
