"""The README's snippet reads a recording back with the installed rerun-sdk, and what it reads is
the run's own signal in the unit the entity path names (the angle error in mrad)."""

import re
from pathlib import Path

import numpy as np
import pytest

from cooparm_mj.closedloop.run import simulate
from cooparm_mj.closedloop.scenario import load_scenario

README = Path(__file__).resolve().parents[2] / "README.md"


def test_readme_snippet_reads_the_recording(tmp_path, capsys):
    rrd = tmp_path / "run.rrd"
    run = simulate(load_scenario("paper").replace(duration=0.6), recording=rrd)
    code = re.search(r"<!-- read-rrd -->\s*```python\n(.*?)```", README.read_text(), re.S).group(1)
    scope: dict = {}
    exec(code.replace("runs/paper/run.rrd", str(rrd)), scope)  # noqa: S102 - the README's own code
    t, e = scope["t"], scope["e_theta"]
    assert "steady-state RMS" in capsys.readouterr().out
    sig = run.result.signals
    every = 5  # the recorder's series decimation
    np.testing.assert_allclose(t, sig["t"][::every], atol=1e-9)
    np.testing.assert_allclose(e, 1e3 * (sig["q_r_d"][::every, 2] - sig["q_r"][::every, 2]), rtol=1e-12, atol=1e-12)
    assert np.abs(e).max() == pytest.approx(3.49, abs=0.2)  # the scenario's 0.2 deg start offset, in mrad
