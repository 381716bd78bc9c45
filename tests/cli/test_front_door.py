"""The front door: one flag per kind of file, the shipped TOML in one tree found by discovery, a
user's own beam from ``verify`` to ``run``, the run's summary at a glance, and the subcommands that
replaced the feature scripts. Small, fast inputs; commands run in this process (``cli.main``)."""

from __future__ import annotations

import fnmatch
import json
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest
from support import ROOT

from controllers.errors import ConfigError
from cooparm_mj import cli, configs
from cooparm_mj.closedloop.scenario import load_scenario, scenario_names
from cooparm_mj.plant.params import load_preset, preset_names, register_preset

PLANT = "[beam]\nlength = 0.6\nwidth = 0.025\nthickness = 0.004\nyoung = 2.1e11\ndensity = 7850.0\npoisson = 0.29\n"


@pytest.fixture
def own(tmp_path: Path) -> dict[str, Path]:
    """A user's beam and a scenario on it (``plant = "my_beam.toml"``, relative to the scenario)."""
    beam = tmp_path / "my_beam.toml"
    beam.write_text(PLANT)
    text = configs.shipped("scenarios", "point-to-point.toml").read_text()
    lines = [line for line in text.splitlines() if not line.startswith("preset")]
    scenario = tmp_path / "my_scenario.toml"
    scenario.write_text('plant = "my_beam.toml"\n' + "\n".join(lines) + "\n")
    return {"plant": beam, "scenario": scenario}


def _run(capsys, argv) -> tuple[int, str, list[str]]:
    status = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err.strip().splitlines()


# ------------------------------------------------------------------ one config tree, by discovery
def test_every_shipped_toml_lives_in_the_config_tree():
    package = ROOT / "cooparm_mj"
    stray = [p for p in package.rglob("*.toml") if configs.shipped("plants").parent not in map(Path, p.parents)]
    assert not stray, stray
    assert not (ROOT / "configs").exists()
    data = tomllib.loads((ROOT / "pyproject.toml").read_text())["tool"]["setuptools"]["package-data"]
    globs = data["cooparm_mj.configs"]
    root = Path(str(configs.shipped("plants").parent))
    for path in root.rglob("*.toml"):
        assert any(fnmatch.fnmatch(str(path.relative_to(root)), g) for g in globs), path


@pytest.mark.parametrize("name", scenario_names())
def test_every_toml_in_the_scenarios_folder_is_a_scenario(name):
    assert configs.file_kind(configs.read("scenarios", name)) == "scenario"
    assert load_scenario(name).name == name


@pytest.mark.parametrize("name", preset_names())
def test_every_toml_in_the_plants_folder_is_a_preset(name):
    assert configs.file_kind(configs.read("plants", name)) == "plant"
    assert load_preset(name).name == name


def test_presets_register_by_file_or_parameters_and_files_go_where_names_do(own):
    register_preset("my-beam", own["plant"], replace=True)
    assert "my-beam" in preset_names()
    by_name, by_file = load_preset("my-beam"), load_preset(own["plant"])
    assert by_name.beam == by_file.beam and by_file.beam.length == 0.6
    register_preset("my-beam-copy", by_file.replace(beam={"length": 0.7}), replace=True)
    assert load_preset("my-beam-copy").beam.length == 0.7 and load_preset("my-beam-copy").name == "my-beam-copy"
    with pytest.raises(ConfigError, match="exists already"):
        register_preset("paper", own["plant"])
    with pytest.raises(ConfigError, match="expected one of .*'paper'.* or a plant file"):
        load_preset("no-such-preset")


# ------------------------------------------------------------------ one meaning per flag
def test_a_scenario_names_its_plant_file_relative_to_itself(own, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path.parent)  # the plant's path is the scenario's folder's, not the working one
    s = load_scenario(own["scenario"])
    assert s.params.beam.length == 0.6 and s.params.beam.young == 2.1e11
    both = tmp_path / "both.toml"
    both.write_text('preset = "soft"\n' + own["scenario"].read_text())
    with pytest.raises(ConfigError, match="preset = 'soft' and plant = 'my_beam.toml': expected one of them"):
        load_scenario(both)


def test_verify_then_run_then_export_one_beam(own, tmp_path, capsys):
    status, out, err = _run(capsys, ["verify", "--plant", own["plant"], "--json"])
    assert status in (0, 1) and not err, err
    assert json.loads(out)["config"] == "my_beam"
    status, out, err = _run(capsys, ["verify", "--scenario", own["scenario"], "--json"])
    assert json.loads(out)["config"] == "my_scenario" and not err
    status, out, err = _run(capsys, ["export-mjcf", "--plant", own["plant"], "--out", tmp_path / "b.xml"])
    assert status == 0 and (tmp_path / "b.xml").exists() and not err


@pytest.mark.parametrize(
    "argv, needle",
    [
        (["run", "--scenario", "{plant}"], "pass it as --plant FILE"),
        (["run", "--config", "{plant}"], "pass it as --plant FILE"),
        (["verify", "--plant", "{scenario}"], "pass it as --scenario FILE"),
        (["verify", "--config", "{scenario}"], "pass it as --scenario FILE"),
        (["export-mjcf", "--plant", "{scenario}"], "pass it as --scenario FILE"),
    ],
)
def test_the_wrong_kind_of_file_is_one_line_naming_the_flag(argv, needle, own, tmp_path, capsys):
    argv = [a.format(**own) for a in argv] + ["--out", str(tmp_path / ("o.xml" if argv[0] == "export-mjcf" else "o"))]
    if argv[0] == "verify":
        argv = argv[:-2]
    status, _, err = _run(capsys, argv)
    assert status == 2 and len(err) == 1 and needle in err[0], err


def test_the_old_config_flag_works_with_one_deprecation_line(own, tmp_path, capsys):
    status, _, err = _run(capsys, ["export-mjcf", "--config", own["plant"], "--out", tmp_path / "b.xml"])
    assert status == 0 and len(err) == 1 and "--config FILE is deprecated" in err[0] and "--plant FILE" in err[0]


def test_run_help_shows_the_file_factory_form(capsys):
    with pytest.raises(SystemExit):
        cli.main(["run", "--help"])
    assert "file.py:factory" in capsys.readouterr().out


# ------------------------------------------------------------------ output at a glance
def test_run_summary_says_the_bound_then_the_saturation(own, tmp_path, capsys):
    status, out, _ = _run(capsys, ["run", "--scenario", own["scenario"], "--duration", "0.05", "--no-log",
                                   "--out", tmp_path / "r"])  # fmt: skip
    lines = out.splitlines()
    assert status == 0
    assert lines[0].startswith("tracking bound: ") and ("MET" in lines[0] or "MISSED" in lines[0])
    assert lines[1].startswith("torque limits: ")
    metrics = json.loads((tmp_path / "r" / "metrics.json").read_text())
    if metrics["saturated_ticks"]:
        assert f"{metrics['saturated_ticks']} ticks" in lines[1] and "arm " in lines[1]
    assert "None" not in out and "mm" in out and "deg" in out
    # a law without a gain design says it has no bound to meet
    status, out, _ = _run(capsys, ["run", "--controller", "ct", "--duration", "0.02", "--no-log",
                                   "--out", tmp_path / "ct"])  # fmt: skip
    assert out.splitlines()[0].startswith("tracking bound: none (ct declares no gain design")


def test_sweep_announces_only_what_it_wrote_and_labels_references_by_factory(tmp_path):
    from cooparm_mj.cli.sweep import written
    from cooparm_mj.experiments.sweep.table import format_summary

    for name in ("runs.jsonl", "summary.json", "error_vs_payload.png"):
        (tmp_path / name).write_text("")
    assert written(tmp_path) == ["runs.jsonl", "summary.json", "error_vs_payload.png"]
    quantiles = {"q50": 1e-4, "q95": 2e-4, "q100": 3e-4}
    entry = {"runs": 2, "meets_bound": 1, "success_rate": 0.5, "failed": 0,
             "rms_position_error_m": quantiles, "rms_theta_error_rad": quantiles}  # fmt: skip
    long = "/a/very/long/path/to/somebody/elses/laws/my_law.py:make_my_law"
    text = format_summary({"smc-sat": entry, long: entry})
    head, *rows = text.splitlines()
    assert "[mm]" in head and "[deg]" in head and long not in text and "make_my_law" in rows[1]
    assert len({len(line) for line in (head, *rows)}) == 1  # the columns line up
    assert "0.1/0.2/0.3" in rows[0]  # metres shown in mm


def test_progress_bar_only_on_a_terminal_or_when_asked(monkeypatch, capsys):
    import argparse

    from cooparm_mj.cli.common import progress_bar

    monkeypatch.setattr(sys.stderr, "isatty", lambda: False)
    assert progress_bar(argparse.Namespace(progress=False), 3) is None
    bar = progress_bar(argparse.Namespace(progress=True), 3, desc="x")
    bar.update(3)
    bar.close()
    assert "3/3" in capsys.readouterr().err


def test_quickstart_refuses_an_unknown_extra_before_any_set_up():
    res = subprocess.run([sys.executable, str(ROOT / "scripts" / "quickstart.py"), "run", "--extras", "vidoe"],
                         capture_output=True, text=True, timeout=60)  # fmt: skip
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 2 and len(lines) == 1 and "'vidoe'" in lines[0] and "video" in lines[0]
    assert "installing" not in res.stdout


def test_a_missing_video_encoder_points_at_quickstart(monkeypatch):
    import builtins

    from cooparm_mj.closedloop import video

    real = builtins.__import__

    def no_imageio(name, *args, **kwargs):
        if name.startswith("imageio"):
            raise ImportError(name=name)
        return real(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_imageio)
    why = video.video_unavailable()
    assert "python3 scripts/quickstart.py run --extras video" in why and "pip install" not in why


# ------------------------------------------------------------------ the subcommands
def test_mismatch_table(tmp_path, capsys):
    cases = tmp_path / "cases.toml"
    cases.write_text('[case.nominal]\n[case."mass x1.3"]\nlink_mass = 1.3\n')
    status, out, _ = _run(capsys, ["mismatch", "--duration", "0.03", "--controllers", "smc-sat,ct", "--cases", cases,
                                   "--workers", "1", "--json", tmp_path / "t.json"])  # fmt: skip
    rows = json.loads((tmp_path / "t.json").read_text())
    assert status == 0 and [(r["controller"], r["case"]) for r in rows] == [
        ("smc-sat", "nominal"), ("smc-sat", "mass x1.3"), ("ct", "nominal"), ("ct", "mass x1.3")
    ]  # fmt: skip
    head = out.splitlines()[0]
    assert "pos RMS mm" in head and "th RMS deg" in head and len(out.splitlines()) == 1 + len(rows) + 1


def test_compare_pairs_the_same_runs(tmp_path, capsys):
    rows = [{"index": i, "controller": law, "status": "ok",
             "metrics": {"rms_position_error_m": 1e-3 * (i + 1) * f, "chattering_Nm_per_s": 10.0 * f}}
            for i in range(3) for law, f in (("a", 1.0), ("b", 2.0))]  # fmt: skip
    path = tmp_path / "runs.jsonl"
    path.write_text("\n".join(json.dumps(r) for r in rows))
    status, out, _ = _run(capsys, ["compare", path, "--a", "a", "--b", "b"])
    lines = out.splitlines()
    assert status == 0 and lines[0].startswith("3 pairs where both ran")
    assert "a <= b in 3 of 3 pairs" in lines[1] and "median ratio 0.5" in lines[1] and "[mm]" in lines[1]
    status, _, err = _run(capsys, ["compare", tmp_path / "nope.jsonl"])
    assert status == 2 and len(err) == 1


@pytest.mark.parametrize("group", ["law-cost", "plant-levers"])
def test_bench_groups_that_were_scripts(group, capsys):
    from cooparm_mj import bench

    assert group not in bench.DEFAULT_GROUPS  # on request only
    status, out, _ = _run(capsys, ["bench", "--only", group, "--quick", "--json"])
    rows = json.loads(out)["rows"]
    assert status == 0 and rows and all(r["name"].startswith(f"{group}/") for r in rows)
    assert all(r["value"] > 0 for r in rows if r["unit"] in ("us", "x"))


def test_evaluate_env(capsys):
    status, out, _ = _run(capsys, ["evaluate-env", "--preset", "fast", "--episodes", "1", "--time-limit", "0.05",
                                   "--tasks", "hold", "--policies", "zero,ct"])  # fmt: skip
    lines = out.splitlines()
    assert status == 0 and "rms err mm" in lines[1]
    assert [line.split()[:2] for line in lines[3:]] == [["hold", "zero"], ["hold", "ct"]]


def test_evaluate_records_the_plant_it_ran_on(own):
    from cooparm_mj.experiments.evaluate import _tasks, load_benchmark

    bench = load_benchmark()
    assert "plant" not in bench.identity()
    on = bench.on(plant=own["plant"], scenario=own["scenario"])
    assert on.identity()["plant"] == str(own["plant"].resolve()) and on.identity()["scenario"] == "my_scenario"
    task = _tasks(on, "smc-sat")[0]
    assert load_scenario(task["scenario"], path=task["scenario_file"], plant=task["plant"]).params.beam.length == 0.6


@pytest.mark.parametrize("name", configs.names("experiments"))
def test_every_shipped_experiments_file_loads_by_its_name(name):
    from cooparm_mj.experiments.evaluate import load_benchmark
    from cooparm_mj.experiments.mismatch import load_cases
    from cooparm_mj.experiments.sweep import load_sweep_config

    data = configs.read("experiments", name)
    loader = load_benchmark if "benchmark" in data else load_sweep_config if "sweep" in data else load_cases
    assert loader(name) and configs.file_kind(data) == "other"
