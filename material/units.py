"""Unit constants of the edges. SI inside the code; these convert at the edges only."""

KELVIN = 273.15  # 0 °C in K: T_K = T_C + KELVIN
MPA = 1e6  # Pa per MPa
ABSOLUTE_ZERO_C = -KELVIN
