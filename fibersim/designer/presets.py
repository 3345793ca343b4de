"""Real fibers and a channel to start a design from, each number with its source."""

from __future__ import annotations

from .populations import Channel, Fiber

_GITTES = "Gittes, Mickey, Nettleton & Howard, J. Cell Biol. 120, 923 (1993)"

#: fibers with published properties (SI units); the source names where each number comes from
PRESETS: dict[str, Fiber] = {
    "pdms-10um": Fiber(
        "pdms-10um",
        length=101e-6,
        diameter=10e-6,
        youngs_modulus=1.32e6,
        source=(
            "E = 1.32 MPa: Sylgard 184 PDMS (10:1) cured at 25 °C, Johnston, McCluskey, Tan & Tracey, "
            "J. Micromech. Microeng. 24, 035017 (2014); diameter 10 µm and length 101 µm (N = 10) are design choices"
        ),
    ),
    "actin": Fiber(
        "actin",
        length=1.0e-6,
        diameter=7e-9,
        bending_rigidity=7.3e-26,
        source=(
            f"EI = 7.3e-26 N·m² (phalloidin-stabilised F-actin, persistence length 17.7 µm): {_GITTES}; diameter "
            "≈ 7 nm: Holmes, Popp, Gebhard & Kabsch, Nature 347, 44 (1990); length 1 µm is a choice (short, capped "
            "filaments)"
        ),
    ),
    "microtubule": Fiber(
        "microtubule",
        length=2.0e-6,
        diameter=25e-9,
        bending_rigidity=2.2e-23,
        source=(
            f"EI = 2.2e-23 N·m² (taxol-stabilised microtubules): {_GITTES}; outer diameter 25 nm: "
            "Alberts et al., Molecular Biology of the Cell; length 2 µm is a choice"
        ),
    ),
}

#: channels to start from (SI units)
PRESET_CHANNELS: dict[str, Channel] = {
    "glycerol-500um": Channel(
        width=500e-6,
        max_speed=0.3,
        viscosity=1.41,
        density=1261.0,
        name="glycerol-500um",
        source=(
            "pure glycerol at 20 °C: η = 1.41 Pa·s (Segur & Oberstar, Ind. Eng. Chem. 43, 2117, 1951), "
            "ρ = 1261 kg/m³ (CRC Handbook of Chemistry and Physics); width 500 µm (h = 50 for 10 µm fibers) and "
            "v_max = 0.3 m/s (A ≈ 0.49 for pdms-10um) are design choices"
        ),
    ),
}
