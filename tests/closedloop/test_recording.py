"""The documentation's snippet (docs/viewing.md) reads a recording back with the installed rerun-sdk,
and what it reads is the run's own signal in the unit the entity path names (the angle error in mrad)."""

import re
from pathlib import Path

import numpy as np
import pytest

from cooparm_mj.closedloop.recording import scene_eyes
from cooparm_mj.closedloop.run import simulate
from cooparm_mj.closedloop.scenario import load_scenario

PAGE = Path(__file__).resolve().parents[2] / "docs" / "viewing.md"


def test_the_documented_snippet_reads_the_recording(tmp_path, capsys):
    rrd = tmp_path / "run.rrd"
    run = simulate(load_scenario("paper").replace(duration=0.6), recording=rrd)
    code = re.search(r"<!-- read-rrd -->\s*```python\n(.*?)```", PAGE.read_text(), re.S).group(1)
    scope: dict = {}
    exec(code.replace("runs/paper/run.rrd", str(rrd)), scope)  # noqa: S102 - the page's own code
    t, e = scope["t"], scope["e_theta"]
    assert "steady-state RMS" in capsys.readouterr().out
    sig = run.result.signals
    every = 5  # the recorder's series decimation
    np.testing.assert_allclose(t, sig["t"][::every], atol=1e-9)
    np.testing.assert_allclose(e, 1e3 * (sig["q_r_d"][::every, 2] - sig["q_r"][::every, 2]), rtol=1e-12, atol=1e-12)
    assert np.abs(e).max() == pytest.approx(3.49, abs=0.2)  # the scenario's 0.2 deg start offset, in mrad


def _camera(eye):
    """An eye's position, and its screen right, up and forward unit vectors (up: world z projected)."""
    pos = np.asarray(eye.position.as_arrow_array().to_pylist()[0])
    target = np.asarray(eye.look_target.as_arrow_array().to_pylist()[0])
    fwd = (target - pos) / np.linalg.norm(target - pos)
    right = np.cross(fwd, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    return pos, right, np.cross(right, fwd), fwd


def _angles(eye, points):
    """Each point's horizontal and vertical angle off the eye's axis (rad)."""
    pos, right, up, fwd = _camera(eye)
    d = np.asarray(points) - pos
    depth = d @ fwd
    assert np.all(depth > 0), "a point is behind the eye"
    return np.arctan2(d @ right, depth), np.arctan2(d @ up, depth)


def test_scene_eyes_frame_the_arms_and_separate_plant_model_reference():
    """The whole-scene eye sees every corner of the paper's workspace (arms from the floor to the beam,
    x within +-1.3 m: the start pose's arm points) within 25 deg vertically and 35 deg horizontally of
    its axis, i.e. inside a 50 deg vertical field of view at the views' 1.4 aspect; the close-up's
    eye sees the beam's ends within 25 deg; and the model's and the reference's offsets toward the
    viewer (5 and 10 cm, so that they never overlap the plant) show on screen as vertical steps of at
    least 60 % of the offset (a head-on eye would stack the three exactly)."""
    box, centre, length = (-1.3, 1.3, 0.0, 2.1), (0.0, 2.0), 0.5
    whole, beam = scene_eyes(box, centre, length)
    corners = [[x, 0.0, z] for x in box[:2] for z in box[2:]]
    h, v = _angles(whole, corners)
    assert np.abs(v).max() < np.radians(25) and np.abs(h).max() < np.radians(35)
    ends = [[centre[0] + s * 0.5 * length, 0.0, centre[1]] for s in (-1, 1)]
    h, v = _angles(beam, ends)
    assert np.abs(np.concatenate([h, v])).max() < np.radians(25)
    _, _, up, fwd = _camera(beam)
    for depth in (0.05, 0.10):
        step = np.array([0.0, -depth, 0.0])  # toward the viewer, Rerun -y
        assert -(step @ up) >= 0.6 * depth  # drawn lower on screen, by at least 60 % of the offset


def _recorded(rrd) -> dict[str, tuple[np.ndarray, list]]:
    """Every temporal entity of a recording: its times (s) and its rows, in time order."""
    import rerun.chunk as chunk

    parts: dict[str, list] = {}
    for c in chunk.RrdReader(str(rrd)).store().stream():
        if c.is_static or c.entity_path.startswith("/__"):
            continue
        batch = c.to_record_batch()
        data = [n for n in batch.schema.names if n.endswith(("Scalars:scalars", ":strips"))]
        if data:
            t = batch.column("sim_time").cast("int64").to_numpy() * 1e-9
            parts.setdefault(c.entity_path, []).append((t, batch.column(data[0]).to_pylist()))
    out = {}
    for path, chunks in parts.items():
        t = np.concatenate([c[0] for c in chunks])
        rows = [r for c in chunks for r in c[1]]
        order = np.argsort(t, kind="stable")
        out[path] = (t[order], [rows[i] for i in order])
    return out


def test_the_recording_holds_the_runs_own_signals(tmp_path):
    """What the buffered recorder sends is the run's own record, decimated: every time series equals
    the run's signal at every 5th tick in the unit its path names (copies and the errors exactly;
    the internal force, computed again from the wrenches, to round-off), and every scene strip at
    every 20th tick is what the plant, the measurement and the reference of that tick draw, one
    sample at a time (as float32, the strips' type); blocks flushed in the middle of the run
    (``flush_every`` 7) change none of it."""
    from cooparm_mj.closedloop.loop import run_closed_loop
    from cooparm_mj.closedloop.recording import ARM_NAMES, JOINTS, Recorder

    scenario = load_scenario("paper").replace(duration=0.2)
    rec = Recorder(tmp_path / "run.rrd", params=scenario.params, flush_every=7)
    drawn = []  # per scene tick: the plant's points and what the model and the reference draw

    def tick(t, plant, meas, ref, out, q_r_d):
        if round(t / scenario.control_dt) % 20 == 0:  # the default decimation
            view, pose = plant.view, plant.tick_snapshot.frame.pose
            drawn.append((view.arm_points(), view.vertex_positions(), view.deflections(), meas.q_f.copy(), pose, q_r_d))
        rec.tick(t, plant, meas, ref, out, q_r_d)

    try:
        sig = run_closed_loop(scenario, progress=False, on_tick=tick, on_start=rec.start).signals
    finally:
        rec.close()
    got = _recorded(tmp_path / "run.rrd")
    every = slice(None, None, 5)
    want = {}
    for i, nm in enumerate(("p_ox", "p_oy")):
        want[f"/series/position/{nm}"] = sig["q_r"][every, i]
        want[f"/series/position/{nm}_ref"] = sig["q_r_d"][every, i]
        want[f"/series/error/position/{nm}"] = 1e3 * (sig["q_r_d"] - sig["q_r"])[every, i]
    want["/series/angle/theta"], want["/series/angle/theta_ref"] = sig["q_r"][every, 2], sig["q_r_d"][every, 2]
    want["/series/error/angle/theta"] = 1e3 * (sig["q_r_d"] - sig["q_r"])[every, 2]
    for k in range(sig["q_f"].shape[1]):
        want[f"/series/q_f/{k + 1}"], want[f"/series/dq_f/{k + 1}"] = sig["q_f"][every, k], sig["dq_f"][every, k]
    for a, arm in enumerate(ARM_NAMES):
        for j, jn in enumerate(JOINTS):
            want[f"/series/tau/{jn}/{arm}"] = sig["tau"][every, 3 * a + j]
            want[f"/series/r/{arm}/{jn}"] = sig["r"][every, 3 * a + j]
    for i, nm in enumerate(("force/fx", "force/fy", "moment/m")):
        want[f"/series/f2/{nm}"] = sig["f2"][every, i]
    for i, nm in enumerate(("force/T", "force/S", "moment/M")):
        want[f"/series/internal/{nm}_setpoint"] = sig["f_int_d"][every, i]
    for path, values in want.items():
        t, rows = got[path]
        np.testing.assert_allclose(t, sig["t"][every], rtol=0, atol=1e-9)  # the timeline counts ns
        np.testing.assert_array_equal(np.concatenate(rows), values, err_msg=path)
    for i, nm in enumerate(("force/T", "force/S", "moment/M")):
        rows = np.concatenate(got[f"/series/internal/{nm}"][1])
        np.testing.assert_allclose(rows, sig["f_int"][every, i], rtol=1e-12, atol=1e-12)

    # the scene, one sample at a time: (x, z) of the plane drawn at depth y in Rerun 3D
    def xz(p, y=0.0):
        return np.stack([p[..., 0], np.full(p.shape[:-1], y), p[..., 1]], axis=-1)

    half, mag = 0.5 * scenario.params.beam.length, rec.magnify
    want = {path: [] for path in rec.STYLE}
    for arms, vertices, (s, w), q_f, pose, q_r_d in drawn:
        th, thd = pose[2], q_r_d[2]
        eps = rec.basis_draw @ q_f
        model = pose[:2] + np.outer(rec.v_draw, [np.cos(th), np.sin(th)]) + np.outer(eps, [-np.sin(th), np.cos(th)])
        td = np.array([np.cos(thd), np.sin(thd)])
        want["world/arms/arm1"].append(xz(arms[0]))
        want["world/arms/arm2"].append(xz(arms[1]))
        want["world/beam/plant"].append(xz(vertices))
        want["world/beam/model"].append(xz(model, -0.05))
        want["world/beam/reference"].append(xz(np.array([q_r_d[:2] - half * td, q_r_d[:2] + half * td]), -0.10))
        want["magnified/plant"].append(np.stack([s, -mag * w], axis=-1))
        want["magnified/model"].append(np.stack([rec.v_draw, -mag * eps], axis=-1))
    assert len(drawn) == -(-len(sig["t"]) // 20)
    for path, samples in want.items():
        t, strips = got["/" + path]
        np.testing.assert_allclose(t, sig["t"][::20], rtol=0, atol=1e-9)
        assert all(len(row) == 1 for row in strips)  # one strip per sample
        np.testing.assert_array_equal(np.array([row[0] for row in strips]), np.float32(samples), err_msg=path)


def _chunks(rrd) -> dict[str, tuple]:
    """Every temporal entity of a recording: its fields (name, type, ``rerun:*`` metadata but the
    sort flag) and its columns' values, the row ids and the log time left out (they differ per send)."""
    import rerun.chunk as chunk

    out = {}
    for c in chunk.RrdReader(str(rrd)).store().stream():
        if c.is_static or c.entity_path.startswith("/__"):
            continue
        batch = c.to_record_batch()
        kept = [f for f in batch.schema if f.name not in ("rerun.controls.RowId", "log_time")]
        fields = [(f.name, f.type, {k: v for k, v in f.metadata.items() if k != b"rerun:is_sorted"}) for f in kept]
        values = [batch.column(f.name).cast("int64") if f.name == "sim_time" else batch.column(f.name) for f in kept]
        out[c.entity_path] = (fields, [v.to_pylist() for v in values])
    return out


def test_a_block_sent_as_one_record_batch_equals_one_send_columns_per_entity(tmp_path):
    """The recorder sends each block as one record batch; Rerun splits it into one chunk per entity,
    and each chunk has the fields (component, archetype, component type, index) and the values that
    ``send_columns`` gives that entity: scalars and 2D and 3D line strips, one strip per sample."""
    import rerun as rr

    from cooparm_mj.closedloop.recording import _component_column, _field_of, _send_block

    rng = np.random.default_rng(3)
    t = np.arange(11) * 5e-3
    scalars = {f"/series/s/{i}": rng.standard_normal(len(t)) for i in range(3)}
    strips = {
        "/world/a": (rr.LineStrips3D, rng.standard_normal((len(t), 4, 3))),
        "/flat/b": (rr.LineStrips2D, rng.standard_normal((len(t), 5, 2))),
    }
    one_row_each = np.ones(len(t), dtype=int)

    per_entity = rr.RecordingStream("cooparm-test")
    per_entity.save(str(tmp_path / "per_entity.rrd"))
    times = rr.TimeColumn("sim_time", duration=t)
    for path, values in scalars.items():
        per_entity.send_columns(path, indexes=[times], columns=rr.Scalars.columns(scalars=values))
    for path, (kind, points) in strips.items():
        per_entity.send_columns(path, indexes=[times], columns=kind.columns(strips=points).partition(one_row_each))
    per_entity.disconnect()

    batched = rr.RecordingStream("cooparm-test")
    batched.save(str(tmp_path / "batched.rrd"))
    _send_block(
        batched, t, _component_column(list(scalars), rr.Scalars.descriptor_scalars(), np.array(list(scalars.values())))
    )
    columns = []
    for path, (kind, points) in strips.items():
        (col,) = kind.columns(strips=points).partition(one_row_each)
        columns.append(_field_of(path, col.component_descriptor(), col.as_arrow_array()))
    _send_block(batched, t, columns)
    batched.disconnect()

    want, got = _chunks(tmp_path / "per_entity.rrd"), _chunks(tmp_path / "batched.rrd")
    assert sorted(got) == sorted([*scalars, *strips])
    assert got == want
