"""Slots of the packed float64 parameter array that every Numba kernel takes.

The frozen dataclasses of :mod:`material.params` are the face of a parameter set; this array
is its body, so kernels need no Python objects. All values are SI (Pa, K, kg/m3, J/kg, m/s).
Extension coefficients follow the fixed slots; :mod:`material.extensions` assigns them.
"""

A, B, N, C, M, THETA_TRANS, THETA_MELT, EPS0 = range(8)
NU, RHO = 8, 9
CP, BETA, LATENT, T_SOLIDUS, T_LIQUIDUS, T_REF = 10, 11, 12, 13, 14, 15
EOS_C0, EOS_S, EOS_GAMMA0 = 16, 17, 18
N_E_POINTS = 19
MAX_E_POINTS = 8
E_T0 = 20  # temperatures of the E(T) table, K
E_E0 = E_T0 + MAX_E_POINTS  # moduli of the E(T) table, Pa
# the transient network (material/network.py): G_ref = 0 switches it off
NET_G_REF = E_E0 + MAX_E_POINTS  # Pa
NET_T_REF = NET_G_REF + 1  # K
NET_RELAX_REF = NET_G_REF + 2  # relaxation time at NET_T_REF, s
NET_EA = NET_G_REF + 3  # flow activation energy, J/mol
NET_DECOMP_ONSET = NET_G_REF + 4  # K
NET_DECOMP_END = NET_G_REF + 5  # K
# vaporization (material/thermal.py): VAP_LATENT = 0 switches it off
VAP_LATENT = NET_G_REF + 6  # J/kg, taken up uniformly between VAP_ONSET and VAP_END
VAP_ONSET = NET_G_REF + 7  # K
VAP_END = NET_G_REF + 8  # K: a particle past it is vapour (sph_impact/departure.py)
# the network's melt window (material/network.py): NET_MELT_END = 0 leaves the network on at
# every temperature
NET_MELT_ONSET = NET_G_REF + 9  # K
NET_MELT_END = NET_G_REF + 10  # K
EXTENSIONS_START = NET_G_REF + 11
