"""Static analysis of the thesis' §5.1: the wheel at its static load (Table 5.4)."""

from __future__ import annotations

import math

from .vehicle import Rover


def static_table(wheel_counts: tuple[int, ...] = (4, 6, 8)) -> list[dict[str, float]]:
    """One row per configuration: W0 [N], sinkage [m], entry angle [rad], contact
    length [m], Rc, Rb [N] and T_min [N m] of wheel 1 of the default rover."""
    rows = []
    for n in wheel_counts:
        point = Rover.default(n).static_points()[0]
        rows.append({"n_wheels": n, **point._asdict()})
    return rows


def format_static_table(rows: list[dict[str, float]]) -> str:
    header = f"{'N':>3} {'W0 [N]':>9} {'sinkage [mm]':>13} {'entry [deg]':>12} {'l [mm]':>8} {'Rc [N]':>8} {'Rb [N]':>8} {'T_min [N m]':>12}"
    lines = [header]
    for r in rows:
        lines.append(
            f"{r['n_wheels']:>3} {r['wheel_load']:>9.1f} {r['sinkage'] * 1e3:>13.1f} {math.degrees(r['entry_angle']):>12.2f} "
            f"{r['contact_length'] * 1e3:>8.1f} {r['Rc']:>8.1f} {r['Rb']:>8.1f} {r['minimum_torque']:>12.1f}"
        )
    return "\n".join(lines)
