#!/usr/bin/env python3
"""Chattering of the pure sign law (smc) against the boundary layer (smc-sat) on the paper scenario:
torque total variation, torques and the beam's flexible rates over time, in one figure.

    python scripts/compare_chattering.py [--duration 2.0] [--out runs/chattering.png]
"""

from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

from cooparm_mj.closedloop.loop import run_closed_loop  # noqa: E402
from cooparm_mj.closedloop.report import compute_metrics  # noqa: E402
from cooparm_mj.closedloop.scenario import load_scenario  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=2.0)
    ap.add_argument("--out", type=Path, default=Path("runs/chattering.png"))
    args = ap.parse_args()
    scenario = dataclasses.replace(load_scenario("paper"), duration=args.duration)
    fig, axes = plt.subplots(3, 1, figsize=(8, 8), sharex=True)
    print(
        f"{'law':<8} {'TV N m/s':>12} {'|tau| max':>10} {'pos RMS mm':>11} {'defl peak um':>13} {'defl RMS 1s um':>15}"
    )
    for law in ("smc", "smc-sat"):
        res = run_closed_loop(scenario, controller=law, progress=False)
        m = compute_metrics(res, scenario="paper", seed=0, phi_layer=res.gains.vector("layer_width"))
        s = res.signals
        print(
            f"{law:<8} {m['chattering_Nm_per_s']:>12.4g} {m['max_abs_torque_Nm']:>10.4g} "
            f"{m['rms_position_error_m'] * 1e3:>11.4g} {m['peak_deflection_m'] * 1e6:>13.4g} "
            f"{m['rms_deflection_last_1s_m'] * 1e6:>15.4g}"
        )
        axes[0].plot(s["t"], s["tau"][:, 2], lw=0.6, label=f"{law}: tau_3 (wrist, arm 1)")
        axes[1].plot(s["t"], s["dq_f"][:, 0], lw=0.6, label=f"{law}: dq_f1")
        axes[2].plot(s["t"], s["max_deflection"] * 1e6, lw=0.6, label=f"{law}: max |w|")
    axes[0].set_ylabel("torque [N m]")
    axes[1].set_ylabel("dq_f1 [m/s]")
    axes[2].set_ylabel("deflection [um]")
    axes[2].set_xlabel("time [s]")
    for ax in axes:
        ax.grid(alpha=0.3)
        ax.legend(loc="upper right", fontsize=8)
    axes[0].set_title("Pure sign law (smc) against the boundary layer (smc-sat), paper scenario")
    fig.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=120)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
