"""docs/presets.md presets and the specimen parameterisation of the sweeps."""

import math

# docs/presets.md: the three feedforward gains that differ.
PRESETS = {
    "tuned": {"A_I": 0.0369, "V_I": 0.177, "B": 0.025},
    "paper": {"A_I": 0.008, "V_I": 0.12, "B": 0.25},
}

# Table 1: the table's moving mass (the plant FMU's start value of M_t).
M_T = 2700.0
# Table 1's specimens have damping ratio 0.001 (docs/paper-reading.md).
ZETA_PAPER = 0.001


def specimen_parameters(f_hz, mass_ratio, zeta, m_t=M_T):
    """(M_b, K_b, C_b) of a linear specimen with fixed-base natural frequency
    f_hz, mass M_b = mass_ratio * M_t and damping ratio zeta:
    K_b = M_b (2 pi f)^2, C_b = 2 zeta sqrt(K_b M_b)."""
    m_b = float(mass_ratio) * float(m_t)
    k_b = m_b * (2.0 * math.pi * float(f_hz)) ** 2
    c_b = 2.0 * float(zeta) * math.sqrt(k_b * m_b)
    return m_b, k_b, c_b
