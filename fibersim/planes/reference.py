"""Published reference values (model.md §5–6): the paper's N = 10 row with walls and its Γ thresholds."""

from __future__ import annotations

#: the paper's accumulation planes for N = 10 with walls: A -> list of (z_c, error or None)
PAPER_ZC_N10_WALLS: dict[float, list[tuple[float, float | None]]] = {
    0.05: [(22.2, 0.1), (10.1, 0.1)],
    0.125: [(19.33, 0.05)],
    0.2: [(14.45, 0.05)],
    0.25: [(12.4, 0.2)],
    0.38: [(8.9, None)],
    0.46: [(8.3, None)],
    0.5: [(8.2, 0.1)],
    1.0: [(7.5, 0.1)],
    2.0: [(6.4, 0.1)],
}

#: the paper's bounds on the mode thresholds of Γ = (h/2 - z_f)/A for N = 10
PAPER_GAMMA0 = (36.0, 42.0)
PAPER_GAMMA1 = (260.0, 298.0)

#: stiff fibers with A >= this leave the channel range without walls (N = 10)
PAPER_NO_WALL_ESCAPE_A_N10 = 0.46


def paper_points_n10() -> list[tuple[float, float, float | None]]:
    """The N = 10 reference planes as (A, z_c, error) triples, one per plane."""
    return [(a, z, e) for a, planes in PAPER_ZC_N10_WALLS.items() for z, e in planes]
