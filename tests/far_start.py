"""Starting values off the answer in every Johnson–Cook value, for the recovery tests."""

from __future__ import annotations

import numpy as np

from material.params import Material, jc_values


def far_start(material: Material, draw: int) -> dict[str, float]:
    """Johnson–Cook values off ``material``'s in every one: A, B, n, C, m by 10-30 % with
    signs drawn, theta_trans by 4-8 K (numpy's default_rng(draw))."""
    rng = np.random.default_rng(draw)
    truth = jc_values(material)
    keys = ("A_MPa", "B_MPa", "n", "C", "m")
    signs = rng.choice([-1.0, 1.0], len(keys) + 1)
    off = {k: truth[k] * (1 + s * rng.uniform(0.1, 0.3))
           for k, s in zip(keys, signs[:-1], strict=True)}
    off["theta_trans_K"] = truth["theta_trans_K"] + signs[-1] * rng.uniform(4.0, 8.0)
    return off
