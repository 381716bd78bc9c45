"""Bad input reaches the user as one line naming field, value and expectation, with status 2."""

import json
import subprocess
import sys

import pytest


def cooparm(*args, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "cooparm_mj.cli", *args], capture_output=True, text=True, cwd=cwd, timeout=300
    )


BAD_CONFIGS = {
    "length": ("[beam]\nlength = -0.5\n", "beam.length"),
    "width": ("[beam]\nwidth = 0\n", "beam.width"),
    "thickness": ("[beam]\nthickness = -1e-3\n", "beam.thickness"),
    "young": ("[beam]\nyoung = 0\n", "beam.young"),
    "density": ("[beam]\ndensity = -2712\n", "beam.density"),
    "poisson": ("[beam]\npoisson = 0.5\n", "beam.poisson"),
    "segments": ("[plant]\nsegments = 3\n", "plant.segments"),
    "timestep": ("[plant]\ntimestep = 0\n", "plant.timestep"),
    "unreachable": ("[arms]\ninitial_beam_pose = [0.0, 5.0, 0.0]\n", "arms.initial_beam_pose"),
    "unknown key": ("[beam]\nlenght = 0.5\n", "beam.lenght"),
    "unknown section": ("[bean]\nlength = 0.5\n", "bean"),
}


@pytest.mark.parametrize("name", BAD_CONFIGS)
def test_bad_config_is_one_line_and_status_2(name, tmp_path):
    text, field = BAD_CONFIGS[name]
    path = tmp_path / "bad.toml"
    path.write_text(text)
    res = cooparm("verify", "--config", str(path))
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr
    assert field in lines[0]


def test_missing_file_is_one_line_and_status_2(tmp_path):
    res = cooparm("verify", "--config", str(tmp_path / "nope.toml"))
    assert res.returncode == 2 and len(res.stderr.strip().splitlines()) == 1
    assert "nope.toml" in res.stderr


def test_verify_json_has_rows():
    res = cooparm("verify", "--preset", "soft", "--json")
    assert res.returncode == 0, res.stderr
    out = json.loads(res.stdout)
    assert out["rows"] and {"case", "quantity", "exact", "plant", "plant_err_pct"} <= set(out["rows"][0])


def test_bench_json_rows():
    res = cooparm("bench", "--quick", "--only", "plant", "--json")
    assert res.returncode == 0, res.stderr
    rows = json.loads(res.stdout)["rows"]
    names = {r["name"] for r in rows}
    assert {"plant/paper/step", "plant/fast/real_time_factor"} <= names
    assert all(r["value"] > 0 and r["unit"] for r in rows)
