"""Step 3 of the plane finder (model.md §5, `fibersim.planes.finder`): a stable plane confirmed from both sides.

The runs at the two ends of a stable zero's bracket are continued in rounds (`fibersim.planes.runs.Chain`);
each side's height is its last z_f, over a periodic orbit its last period's mean, over irregular tumbling the
mean of its last flips (`side_height`). The plane is settled when the two sides are within the budget's
tolerance and neither moved away from the other in its last round (`settled`); `finish_plane` then writes
its ``z_c`` (the midpoint), the paper's error bar (the larger of half the sides' gap and the oscillation
amplitude of z_f), Γ, the drift fit's zero and the irregularity.
"""

from __future__ import annotations

import math

import numpy as np

from .results import Plane
from .runs import BUDGETS, Budget, Chain
from .tumbling import IRREGULARITY_THRESHOLD, irregularity, oscillation_amplitude

#: an irregular side's height is the mean of its last flips (`side_height`); a plane is not settled before each
#: irregular side's mean has this many: its z_f wanders slowly over the attractor (lag-1 correlation ≈ 0.9
#: at the sd lower A = 0.05 plane), so that the means of fewer flips differ by more than a tolerance
IRREGULAR_WINDOW = 40


def irregular_window(b: Budget) -> int:
    """Flips each irregular side's mean needs before its plane is settled: `IRREGULAR_WINDOW` at the standard
    budget's tol, times (standard tol / tol)² for a tighter one (the mean's error falls as 1/√flips), at most
    the half of its rounds that a side's mean can reach: the ``full`` budget (tol 0.02) asks 150, so it runs an
    irregular plane's sides through all its rounds and judges ``converged`` after the last."""
    scaled = math.ceil(IRREGULAR_WINDOW * max(1.0, (BUDGETS["standard"].tol / b.tol) ** 2))
    return max(IRREGULAR_WINDOW, min(scaled, b.round_flips * b.max_rounds // 2))


def is_irregular(irr: dict) -> bool:
    """Whether an `irregularity` result is irregular tumbling: index above `IRREGULARITY_THRESHOLD`, no period."""
    return irr["period"] == 1 and irr["index"] > IRREGULARITY_THRESHOLD


def irregular_chain(ch: Chain) -> bool:
    """Whether a chain's flips are irregular tumbling (`is_irregular`)."""
    return is_irregular(irregularity(ch.series("t_f"), ch.series("z_f"), ch.series("kappa_f")))


def side_height(ch: Chain, b: Budget, drop: int = 0) -> tuple[float, int, bool] | None:
    """A side's height ``drop`` flips before its last, the number of flips it averages and whether it is irregular.

    The height is the last z_f; for a periodic orbit its last period's mean; for irregular tumbling the mean of
    the last half of its flips, none of its first round (the approach): there z_f wanders slowly over the
    attractor, so one flip is one sample of it. None without flips.
    """
    t, z, kappa = (ch.series(name) for name in ("t_f", "z_f", "kappa_f"))
    if drop:
        t, z, kappa = t[:-drop], z[:-drop], kappa[:-drop]
    if len(z) == 0:
        return None
    irr = irregularity(t, z, kappa)
    irregular = is_irregular(irr)
    window = max(1, min(len(z) // 2, len(z) - b.round_flips)) if irregular else irr["period"]
    return float(z[-window:].mean()), window, irregular


def side_end(ch: Chain, b: Budget, drop: int = 0) -> float | None:
    """A side's height (`side_height`), None without flips."""
    side = side_height(ch, b, drop)
    return None if side is None else side[0]


def settled(a: Chain, c: Chain, b: Budget) -> bool:
    """Both sides within ``tol`` of each other, neither (unless irregular) having moved away from the other by more
    than tol/2 in its last round: two sides drifting the same way can pass close by each other off the plane.
    An irregular side's mean must average at least `irregular_window` flips first."""
    sides = [side_height(ch, b) for ch in (a, c)]
    if None in sides:
        return False
    ends = [side[0] for side in sides]
    if abs(ends[1] - ends[0]) / 2 > b.tol:
        return False
    away = (-1.0, 1.0) if ends[0] <= ends[1] else (1.0, -1.0)  # moving away: the lower side down, the upper up
    for ch, (end, window, irregular), sign in zip((a, c), sides, away, strict=True):
        if irregular:
            if window < irregular_window(b):
                return False
            continue
        if len(ch.series("z_f")) <= b.round_flips:
            continue
        before = side_end(ch, b, drop=b.round_flips)
        if before is not None and sign * (end - before) > b.tol / 2:
            return False
    return True


def finish_plane(plane: Plane, a: Chain, c: Chain, b: Budget, h: float, A: float) -> None:
    """Write the plane's z_c, error bar, convergence, Γ, drift-fit zero and irregularity from its sides a, c."""
    za, zc = a.series("z_f"), c.series("z_f")
    plane.runs += [a.id, c.id]
    ends = [e for e in (side_end(a, b), side_end(c, b)) if e is not None]
    if not ends:
        plane.note = "confirmation runs produced no flips"
        return
    if len(ends) == 2:
        plane.z_c = float((ends[0] + ends[1]) / 2)
        half_gap = abs(ends[1] - ends[0]) / 2
    else:
        half_gap = abs(ends[0] - plane.z_c)
        plane.z_c = float(ends[0])
        plane.note = "confirmed from one side only"
    amp = max(oscillation_amplitude(za), oscillation_amplitude(zc))
    plane.error = float(max(half_gap, amp))
    plane.converged = settled(a, c, b)
    plane.gamma = (h / 2 - plane.z_c) / A
    # zero of a linear fit of drift vs z over the last flips of both sides
    zz, dd = [], []
    for z in (za, zc):
        z = z[-8:]
        if len(z) >= 3:
            zz += list(z[:-1])
            dd += list(np.diff(z))
    if len(zz) >= 4 and np.ptp(zz) > 0:
        slope, icpt = np.polyfit(zz, dd, 1)
        if slope < 0:
            plane.z_fit = float(-icpt / slope)
    irr = [irregularity(ch.series("t_f"), ch.series("z_f"), ch.series("kappa_f")) for ch in (a, c)]
    irr = [x for x in irr if not math.isnan(x["index"])]
    if irr:
        worst = max(irr, key=lambda x: x["index"])
        plane.irregularity = float(worst["index"])
        plane.period = int(worst["period"])
        plane.irregularity_parts = {k: round(v, 6) for k, v in worst.items() if k not in ("index", "period")}
    if a.last.event not in ("flips", "t_max") or c.last.event not in ("flips", "t_max"):
        plane.note = (plane.note + "; " if plane.note else "") + f"confirmation ended: {a.last.event}/{c.last.event}"
        plane.converged = False
