"""Print the tables of docs/reproduction.md: the four cases and a sensitivity study.

    python scripts/reproduction_report.py > /tmp/report.md

Every number in docs/reproduction.md comes from this script (seed 0, dt = 1 ms
unless a row says otherwise).
"""
from dataclasses import replace

import numpy as np

import railslip.presets  # noqa: F401
from railslip import paper
from railslip.presets import paper_controller, paper_section7
from railslip.reproduce import findings, table5_rows
from railslip.simulation import simulate


def run_all(**options):
    return {case: simulate(paper_section7(*case, **options), record=False)
            for case in paper.CASES}


def fmt_case(case):
    return f"{case[0].upper()}-{case[1]}"


def main():
    base = run_all()
    rows = table5_rows(base)
    print("| case | distance [m] | paper [m] | diff | time [s] | paper [s] | diff | "
          "int T_b^2 dt [N^2 m^2 s] | brake work [MJ] | slip MAE | peak slip | locks |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        dd = r["braking_distance_m"] / r["paper_braking_distance_m"] - 1
        dtm = r["braking_time_s"] / r["paper_braking_time_s"] - 1
        print(f"| {r['controller'].upper()}-{r['design_model']} | {r['braking_distance_m']:.0f} | "
              f"{r['paper_braking_distance_m']:.0f} | {dd:+.1%} | {r['braking_time_s']:.1f} | "
              f"{r['paper_braking_time_s']:.1f} | {dtm:+.1%} | {r['braking_energy_N2m2s']:.2e} | "
              f"{r['brake_work_J'] / 1e6:.2f} | {r['slip_mae']:.4f} | "
              f"{r['peak_slip_ratio']:.2f} | {r['wheel_lock_events']} |")
    print()
    for name, ok in findings(rows).items():
        print(f"- {'yes' if ok else '**no**'}: {name}")
    print()

    seeds = {}
    for seed in range(10):
        for case, res in run_all(seed=seed).items():
            seeds.setdefault(case, []).append(res.metrics["braking_distance_m"])
    print("Seeds 0-9 (random adhesion force): braking distance mean +- std [m]: " + ", ".join(
        f"{fmt_case(c)} {np.mean(v):.0f} +- {np.std(v):.0f}" for c, v in seeds.items()))
    print()

    variants = [
        ("reconstruction as shipped", {}),
        ("no random adhesion force", dict(random_force_std=0.0)),
        ("random force std 500 N", dict(random_force_std=500.0)),
        ("N = M g after the mass step", dict(normal_force_follows_mass=True, normal_force=None)),
        ("wheel inertia 110 kg m^2", dict(_J=110.0)),
        ("ASMC with anti-windup, limit on rho int(e) 0.5 m/s",
         dict(_asmc=dict(integral_limit=0.5))),
        ("ASMC D, rho scaled for 45 deg margin at the peak (0.266, 0.271 1/s)",
         dict(_asmc=dict(reaching_d=0.2663, rho=0.2712))),
        ("ASMC boundary layer 0.2 m/s", dict(_asmc=dict(boundary_layer=0.2))),
        ("ASMC without adaptation", dict(_asmc=dict(adaptation_mass=0.0,
                                                     adaptation_viscous=0.0))),
    ]
    print("| variant | " + " | ".join(f"{fmt_case(c)} [m / s / MAE]" for c in paper.CASES) + " |")
    print("|---|" + "---|" * len(paper.CASES))
    for label, opts in variants:
        cells = []
        for case in paper.CASES:
            o = dict(opts)
            asmc = o.pop("_asmc", None)
            J = o.pop("_J", None)
            sc = paper_section7(*case, **o)
            if asmc and case[0] == "asmc":
                sc = sc.replace(controller=paper_controller("asmc", case[1], **asmc))
            if J is not None:
                sc = sc.replace(vehicle=replace(sc.vehicle, wheel_inertia=J))
            m = simulate(sc, record=False).metrics
            cells.append(f"{m['braking_distance_m']:.0f} / {m['braking_time_s']:.1f} / "
                         f"{m['slip_mae']:.3f}" if m["stopped"] else "did not stop")
        print(f"| {label} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
