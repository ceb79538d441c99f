"""Slots of the packed float64 array of numerical constants that the compiled loops take."""

import numpy as np

ALPHA, BETA, ETA = 0, 1, 2  # Monaghan artificial viscosity
AS_EPS, AS_N, W_DX = 3, 4, 5  # Monaghan artificial stress: epsilon, exponent, W(dx, h)
FRICTION, CFL, R_PARTICLE = 6, 7, 8  # Coulomb coefficient, Courant number, contact radius
AV_SWITCH = 9  # 1: Balsara switch on the artificial viscosity, 0: plain Monaghan
SIZE = 10


def pack(alpha: float, beta: float, eta: float, as_eps: float, as_n: float, w_dx: float,
         friction: float, cfl: float, r_particle: float, av_switch: bool) -> np.ndarray:
    num = np.zeros(SIZE)
    num[[ALPHA, BETA, ETA, AS_EPS, AS_N, W_DX, FRICTION, CFL, R_PARTICLE, AV_SWITCH]] = (
        alpha, beta, eta, as_eps, as_n, w_dx, friction, cfl, r_particle, float(av_switch))
    return num
