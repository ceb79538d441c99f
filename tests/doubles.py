"""A STAND-IN for the FE dog-bone behind the forward runner's interface, for tests.

The FE model takes minutes a run; the calibration and diagnosis logic around it does not
depend on what is inside. The stand-in is the homogeneous bar's engineering curve times a
necking factor that grows with plastic strain (so the defect F - H depends on the
parameters, as the FE one does), and its runs stop early at 60 °C (as the FE runs of
data/reference do). Data made with it are SYNTHETIC.
"""

from __future__ import annotations

import numpy as np

from calibration.data.conditions import crosshead_to_rate
from material.params import from_dict
from material.point import uniaxial_curve
from material.units import KELVIN

STOP_AT_60C = 0.7  # engineering strain where the stand-in "FE run" stops at 60 °C


class StandInFE:
    """Forward runner (``map`` and ``computed``) answering fe_fit's FE tasks with a cheap
    SYNTHETIC stand-in for the dog-bone model."""

    def __init__(self) -> None:
        self.computed = 0

    def map(self, tasks) -> list[dict]:
        self.computed = len(tasks)
        return [self.run(**t.kwargs) for t in tasks]

    @staticmethod
    def run(material: dict, condition: dict, options: dict) -> dict:
        mat = from_dict(material, "stand-in")
        end = condition["max_strain"]
        if condition["temperature_C"] >= 59.0:
            end = min(end, STOP_AT_60C)
        strain = np.linspace(0.0, end, 401)
        rate = crosshead_to_rate(condition["crosshead_mm_per_min"])
        true = np.log1p(strain)
        res = uniaxial_curve(mat, condition["temperature_C"] + KELVIN, rate, true,
                             condition["thermal"], time_s=strain / rate)
        eps_p = res.plastic_strain
        necking = 1.0 - 0.15 * eps_p**2 / (0.3 + eps_p**2)
        return {"strain_eng": strain, "stress_eng_MPa": res.stress_Pa * np.exp(-true) / 1e6
                * necking, "completed": end == condition["max_strain"], "message": "stand-in"}
