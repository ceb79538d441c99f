"""run_tensile: one simulated tensile test, the entry point that calibration calls in-process.

Outputs (all whole-specimen quantities, SI inside):
- engineering strain = crosshead displacement / 22 mm; engineering stress = force / initial
  gauge section (4.8 mm x thickness);
- true strain at the gauge centre = ln of the axial stretch of the elements touching x = 0,
  true stress = force / current area of the x = 0 section;
- gauge temperature = mean over the narrow section's quadrature points (and the maximum).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from fem_tensile.discretization import discretize
from fem_tensile.solver import ConvergenceError, LoadStepper, SolverOptions, StepRecord
from fem_tensile.specimen import Specimen, dogbone, mirror_to_whole, prismatic_bar
from material.fileio import InputError
from material.params import Material
from material.units import ABSOLUTE_ZERO_C, KELVIN

THERMAL_MODES = ("isothermal", "adiabatic", "prescribed")


@dataclass(frozen=True)
class TensileCondition:
    """A test: initial temperature [°C], crosshead speed [mm/min], final engineering strain."""

    temperature_C: float
    crosshead_mm_per_min: float
    max_strain: float = 2.0
    thermal: str = "adiabatic"
    # (engineering strain, temperature °C) for thermal = "prescribed"
    temperature_history: tuple[tuple[float, ...], tuple[float, ...]] | None = None

    def __post_init__(self) -> None:
        if not self.temperature_C > ABSOLUTE_ZERO_C:
            raise InputError(f"temperature: expected above absolute zero "
                             f"({ABSOLUTE_ZERO_C:g} °C), got {self.temperature_C} °C")
        if self.thermal not in THERMAL_MODES:
            raise InputError(f"thermal: expected one of {THERMAL_MODES}, got {self.thermal!r}")
        if not self.crosshead_mm_per_min > 0:
            raise InputError(f"crosshead speed: expected > 0 mm/min, got "
                             f"{self.crosshead_mm_per_min}")
        if not self.max_strain > 0:
            raise InputError(f"max strain: expected > 0, got {self.max_strain}")
        if self.thermal == "prescribed" and self.temperature_history is None:
            raise InputError("thermal 'prescribed' needs a temperature history")


@dataclass(frozen=True)
class TensileOptions:
    # "dogbone": its quarter where the mesh has a mid-thickness plane (coarse, fine), else the
    # whole half-width mesh (fem_tensile/specimen.py); "half_dogbone": the whole half-width
    # mesh on any mesh, the paper's model, what the quarter is checked against (four times
    # slower on the coarse and fine meshes); "bar": prismatic, for verification
    specimen: str = "dogbone"
    mesh: str = "default"
    thickness_mm: float = 2.0
    solver: SolverOptions = field(default_factory=SolverOptions)
    fields_at_strain: tuple[float, ...] = ()  # engineering strains at which VTU fields are kept
    bar_elements: tuple[int, int, int] = (16, 3, 2)

    def __post_init__(self) -> None:
        if not self.thickness_mm > 0:
            raise InputError(f"thickness: expected > 0 mm, got {self.thickness_mm}")


@dataclass(frozen=True, eq=False)
class TensileResult:
    strain_eng: np.ndarray
    stress_eng_Pa: np.ndarray
    strain_true: np.ndarray
    stress_true_Pa: np.ndarray
    temperature_K: np.ndarray  # gauge mean
    temperature_max_K: np.ndarray
    plastic_strain_gauge: np.ndarray  # mean over the narrow section
    steps: int
    newton_iterations: int
    wall_s: float
    completed: bool
    message: str
    fields: dict = field(default_factory=dict)  # eng strain -> meshio.Mesh
    tangent_factorizations: int = 0  # of converged and failed attempts alike


def _specimen(options: TensileOptions) -> Specimen:
    if options.specimen == "bar":
        n = options.bar_elements
        return prismatic_bar(thickness_mm=options.thickness_mm, n_length=n[0], n_width=n[1],
                             n_thickness=n[2])
    if options.specimen in ("dogbone", "half_dogbone"):
        return dogbone(options.mesh, options.thickness_mm,
                       symmetric_part=options.specimen == "dogbone")
    raise InputError(f"specimen: expected 'dogbone', 'half_dogbone' or 'bar', got "
                     f"{options.specimen!r}")


def _fields(spec: Specimen, rec: StepRecord):
    """The whole specimen's fields at a step (the model mirrored through its symmetry
    planes): displacements as the model has them (from the specimen's centre for the
    quarter, from the clamped end for the whole half-width mesh), and per element."""
    from skfem import MeshHex  # noqa: PLC0415 - only needed when fields are asked for
    from skfem.io.meshio import to_meshio  # noqa: PLC0415 (skfem's node order -> VTK's)

    u = rec.u.reshape(-1, 3)
    points, cells, nodes, elems = mirror_to_whole(
        spec, spec.mesh.p.T + u, {"displacement_m": u},
        {"plastic_strain": rec.state.eps_p.mean(axis=1),
         "temperature_C": rec.state.T.mean(axis=1) - KELVIN,
         "von_mises_kirchhoff_MPa": rec.state.q.mean(axis=1) / 1e6})
    whole = MeshHex(np.ascontiguousarray(points.T), np.ascontiguousarray(cells.T))
    return to_meshio(whole, point_data=nodes,
                     cell_data={key: [value] for key, value in elems.items()},
                     encode_cell_data=False)


def check_request(condition: TensileCondition, options: TensileOptions) -> None:
    """InputError for what each is valid alone but not together: a field asked for at a
    strain the test does not reach (refused before the run, not found missing after it)."""
    outside = [s for s in options.fields_at_strain if not 0 <= s <= condition.max_strain]
    if outside:
        raise InputError(f"fields at strain: expected engineering strains in [0, max strain "
                         f"{condition.max_strain:g}], got {outside[0]:g}")


def run_tensile(material: Material, condition: TensileCondition,
                options: TensileOptions | None = None,
                progress: Callable[[float], None] | None = None) -> TensileResult:
    """Simulate one tensile test. Never raises on non-convergence: the result says
    ``completed=False`` with the message and holds the curve computed so far.

    progress, when given, is called with the engineering strain after each converged step.
    """
    options = options or TensileOptions()
    check_request(condition, options)
    t0 = time.perf_counter()
    spec = _specimen(options)
    disc = discretize(spec.mesh)
    history = None
    if condition.thermal == "prescribed":
        h_strain, h_T = (np.asarray(a, float) for a in condition.temperature_history)

        def history(strain: float) -> float:
            return float(np.interp(strain, h_strain, h_T)) + KELVIN

    end_speed_m_per_s = spec.crosshead_share * condition.crosshead_mm_per_min * 1e-3 / 60.0
    stepper = LoadStepper(disc, spec, material.packed(), end_speed_m_per_s, condition.thermal,
                          options.solver, history)
    # elements touching the centre plane, for the local axial stretch
    centre_nodes = np.unique(spec.centre_faces)
    centre_el = np.flatnonzero(np.isin(spec.mesh.t, centre_nodes).any(axis=0))
    vol = disc.w[centre_el].sum(axis=1)
    gauge = spec.gauge_elements
    x0 = spec.mesh.p
    T0 = history(0.0) if history is not None else condition.temperature_C + KELVIN
    rows = [(0.0, 0.0, 0.0, 0.0, T0, T0, 0.0)]
    fields = {}
    wanted = sorted(options.fields_at_strain)

    def on_step(rec: StepRecord) -> None:
        strain = rec.delta_m / spec.travel_per_strain_m
        u = rec.u.reshape(-1, 3).T
        area = spec.centre_area(x0 + u)
        ue = disc.gather(rec.u)[centre_el]
        column = np.einsum("eac,ea->ec", ue, disc.dN_c[centre_el, :, 0])  # F e_x - e_x
        column[:, 0] += 1.0
        stretch = np.linalg.norm(column, axis=1)
        true_strain = float(np.sum(vol * np.log(stretch)) / vol.sum())
        Tg = rec.state.T[gauge]
        rows.append((strain, rec.force_N / spec.section_m2, true_strain,
                     rec.force_N / (spec.symmetry_factor * area), float(Tg.mean()),
                     float(Tg.max()), float(rec.state.eps_p[gauge].mean())))
        while wanted and strain >= wanted[0] - 1e-9:
            fields[wanted.pop(0)] = _fields(spec, rec)
        if progress is not None:
            progress(strain)

    completed, message = True, "completed"
    try:
        stepper.run(condition.max_strain, condition.temperature_C + KELVIN, on_step)
    except ConvergenceError as exc:
        completed, message = False, str(exc)
    steps, iters = stepper.steps, stepper.newton_iterations
    arr = np.array(rows)
    return TensileResult(*arr.T, steps, iters, time.perf_counter() - t0, completed, message, fields,
                         stepper.factorizations)
