"""``cooparm verify``: the plant's beam (and the model's) against beam theory, with a verdict.

Exit status 0 when every judged row is within its tolerance, 1 when one is not (the table says
which), 2 on bad input. ``--family N --seed S`` checks N beams of the seeded family
(:mod:`cooparm_mj.experiments.beam_family`) at the configuration's resolution and step instead.

The plant is ``--plant FILE`` (a plant file), ``--preset NAME`` or the plant of ``--scenario
FILE|NAME``; the older ``--config FILE`` still works for this release (one deprecation line).
"""

from __future__ import annotations

import argparse
import json

from controllers.config import check_integer
from cooparm_mj.cli.common import add_plant_args, add_progress_arg, params_from_args, progress_bar
from cooparm_mj.plant.params import PlantConfig
from cooparm_mj.provenance import provenance

__all__ = ["add_parser", "cmd_verify"]

_COLUMNS = (
    ("linear", "linear"),
    ("reference", "reference"),
    ("plant", "plant"),
    ("plant_err_pct", "err % ref"),
    ("linear_err_pct", "err % lin"),
    ("model", "model"),
    ("tolerance", "tolerance"),
    ("verdict", "verdict"),
)


def _verification(params: PlantConfig, convergence: bool) -> dict:
    from cooparm_mj.experiments import verify
    from cooparm_mj.plant.geometry import closed_chain_ik

    # the two-arm rows need the initial pose reachable: refuse before any work if it is not
    closed_chain_ik(params, params.arms.initial_beam_pose, what="arms.initial_beam_pose")
    rows = verify.extra_rows(params, verify.verification_rows(params))
    reg = verify.regime(params)
    out = {
        "config": params.name,
        "plant": {k: getattr(params.plant, k) for k in ("segments", "timestep", "axial", "planar")},
        "regime": {**reg._asdict(), "description": reg.describe},
        "method": verify.METHOD,
        "passed": verify.passed(rows),
        "rows": [r.as_dict() for r in rows],
        "provenance": provenance(),
    }
    if convergence:
        out["convergence"] = verify.convergence_rows(params)
    return out


def _summary_line(rows: list[dict]) -> str:
    judged = [r for r in rows if r["verdict"] in ("pass", "FAIL")]
    failed = [f"{r['case']} {r['quantity']}" for r in judged if r["verdict"] == "FAIL"]
    if failed:
        return f"verdict: FAIL, {len(failed)} of {len(judged)} judged rows out of tolerance: {'; '.join(failed)}"
    return f"verdict: pass, all {len(judged)} judged rows within tolerance"


def _print_verification(params: PlantConfig, result: dict) -> None:
    rows = result["rows"]
    pl = result["plant"]
    print(
        f"Beam verification, config {params.name!r} (segments {pl['segments']}, time step {pl['timestep']:g} s, "
        f"axial {pl['axial']}, planar {str(pl['planar']).lower()})"
    )
    print(result["regime"]["description"])
    print(result["method"])
    print(f"{'case':<16} {'quantity':<30}" + "".join(f"{title:>12}" for _, title in _COLUMNS) + "  note")
    for r in rows:
        cells = "".join(f"{_cell(r, key):>12}" for key, _ in _COLUMNS)
        print(f"{r['case']:<16} {r['quantity']:<30}{cells}  {r['note']}")
    conv = result.get("convergence")
    if conv:
        print("\nConvergence (clamped-clamped, time step 1e-5 s): error in % against the finite-E*A reference")
        keys = list(conv[0])
        print("".join(f"{k:>14}" for k in keys))
        for r in conv:
            print("".join(f"{_fmt(r[k]):>14}" for k in keys))
    print(_summary_line(rows))


def _family(params: PlantConfig, n: int, seed: int, bar=None) -> dict:
    from cooparm_mj.experiments import verify
    from cooparm_mj.experiments.beam_family import beam_family

    beams = []
    for p in beam_family(n, seed, base=params):
        rows = verify.verification_rows(p)
        b = p.beam
        beams.append(
            {
                "name": p.name,
                "beam": {k: getattr(b, k) for k in ("length", "width", "thickness", "young", "density")},
                "regime": verify.regime(p)._asdict(),
                "passed": verify.passed(rows),
                "rows": [r.as_dict() for r in rows],
            }
        )
        if bar is not None:
            bar.update(1)
    return {
        "family": {"n": n, "seed": seed, "base": params.name},
        "plant": {k: getattr(params.plant, k) for k in ("segments", "timestep", "axial", "planar")},
        "passed": all(b["passed"] for b in beams),
        "beams": beams,
        "provenance": provenance(),
    }


# (row case, quantity) -> column title of the family table
_FAMILY_COLUMNS = (
    ("clamped-clamped", "static midspan sag [m]", "sag"),
    ("clamped-clamped", "f1 [Hz]", "f1"),
    ("clamped-clamped", "f2 [Hz]", "f2"),
    ("clamped-clamped", "f3 [Hz]", "f3"),
    ("cantilever", "static tip sag [m]", "cant sag"),
    ("cantilever", "f1 [Hz]", "cant f1"),
    ("clamped-clamped", "axial stretch at 10 N [m]", "stretch"),
)


def _print_family(result: dict) -> None:
    fam, pl = result["family"], result["plant"]
    print(
        f"Beam family: {fam['n']} beams, seed {fam['seed']}, on {fam['base']!r} (segments {pl['segments']}, time step "
        f"{pl['timestep']:g} s, axial {pl['axial']}). Plant error in % against the reference that applies "
        "(clamped-clamped: finite E*A; cantilever: linear; stretch: F l/(E A)); '*' marks a row out of tolerance, "
        "'-' a row not judged."
    )
    head = f"{'beam':<28}{'l [m]':>7}{'t [mm]':>8}{'l/t':>6}{'sag/t':>8}{'f1 [Hz]':>9}"
    print(head + "".join(f"{title:>10}" for *_, title in _FAMILY_COLUMNS) + "  verdict")
    for beam in result["beams"]:
        rows = {(r["case"], r["quantity"]): r for r in beam["rows"]}
        b = beam["beam"]
        f1 = rows[("clamped-clamped", "f1 [Hz]")]["reference"]
        line = (
            f"{beam['name']:<28}{b['length']:>7.3f}{1e3 * b['thickness']:>8.2f}{b['length'] / b['thickness']:>6.0f}"
            f"{beam['regime']['sag_over_thickness']:>8.3f}{f1:>9.1f}"
        )
        for case, quantity, _ in _FAMILY_COLUMNS:
            r = rows.get((case, quantity))
            if r is None or r["verdict"] not in ("pass", "FAIL"):
                line += f"{'-':>10}"
            else:
                line += f"{r['plant_err_pct']:>+9.2f}{'*' if r['verdict'] == 'FAIL' else ' '}"
        print(line + ("  pass" if beam["passed"] else "  FAIL"))
    failed = [b["name"] for b in result["beams"] if not b["passed"]]
    print(
        f"verdict: FAIL, {len(failed)} of {len(result['beams'])} beams: {', '.join(failed)}"
        if failed
        else f"verdict: pass, all {len(result['beams'])} beams within tolerance"
    )


def cmd_verify(args: argparse.Namespace) -> int:
    params = params_from_args(args)
    if args.family is not None:
        check_integer("--family", args.family, minimum=1, what="the number of beams")
        check_integer("--seed", args.seed, minimum=0, what="the family's seed")
        bar = progress_bar(args, args.family, unit="beam", desc="verify --family")
        try:
            result = _family(params, args.family, args.seed, bar)
        finally:
            if bar is not None:
                bar.close()
        show = _print_family
    else:
        result = _verification(params, args.convergence)

        def show(res: dict) -> None:
            _print_verification(params, res)

    if args.json:
        print(json.dumps(result, indent=1, allow_nan=False))
    else:
        show(result)
    return 0 if result["passed"] else 1


def _cell(row: dict, key: str) -> str:
    """A table cell; a tolerance reads "2 %" against a non-zero reference, else absolute."""
    if key == "tolerance" and row[key] is not None and row["reference"]:
        return f"{row[key]:g} %"
    return _fmt(row[key])


def _fmt(x) -> str:
    if isinstance(x, str):
        return x
    if x is None or x != x:
        return "-"
    return f"{x:.5g}"


def add_parser(sub) -> None:
    p = sub.add_parser(
        "verify",
        help="the plant's beam (and the model's) against beam theory; exit 1 when a judged row is out of tolerance",
    )
    add_plant_args(p, scenario=True)
    add_progress_arg(p)
    p.add_argument("--json", action="store_true", help="one JSON object with a list 'rows' (or 'beams')")
    p.add_argument("--convergence", action="store_true", help="also the error over segment counts 8, 16, 32")
    p.add_argument("--family", type=int, metavar="N", help="check N beams of the seeded family instead")
    p.add_argument("--seed", type=int, default=0, help="seed of --family (default 0)")
    p.set_defaults(func=cmd_verify)
