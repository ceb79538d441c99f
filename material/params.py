"""Material parameter sets: frozen dataclasses (SI inside), TOML (units in the key names).

TOML layout (every key has its unit in its name; MPa for stresses)::

    name = "table7"
    [johnson_cook]  A_MPa B_MPa n C m theta_trans_K theta_melt_K eps0_per_s
    [elasticity]    T_K = [...]  E_MPa = [...]  nu  rho_kg_per_m3
    [eos]           s  gamma0  c0_m_per_s (optional: Eq. 7 from E at the first T point)
    [thermal]       cp_J_per_kgK beta latent_heat_J_per_kg T_solidus_K T_liquidus_K T_ref_K
                    vaporization_enthalpy_J_per_kg vaporization_onset_K vaporization_end_K
                    (optional: vaporization, off at enthalpy 0, material/thermal.py)
    [extensions.NAME]  coefficient = value ...   (see material.extensions.REGISTRY)
    [network]       G_ref_MPa T_ref_K relaxation_time_ref_s activation_energy_kJ_per_mol
                    decomposition_onset_K decomposition_end_K   (material/network.py)
                    melt_onset_K melt_end_K   (optional: the melt window; off when absent)
    [network.sources]  one string per [network] key: where its value comes from
    [network.ranges]   [low, high] per uncertain [network] key, in its unit: the plausible
                       range its source gives (the robustness study, sph_impact/robustness.py)
"""

from __future__ import annotations

import dataclasses
import math
import tomllib
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import tomli_w

from material import extensions, layout
from material.elasticity import p_wave_speed, youngs_modulus
from material.fileio import InputError, atomic_write_text
from material.units import MPA

PRESET_DIR = Path(__file__).resolve().parent / "presets"


class ParameterError(InputError):
    """A parameter set is malformed; the message is one line naming source and key."""


@dataclass(frozen=True)
class JohnsonCook:
    """Paper Eqs. 1–2. Stresses in Pa, temperatures in K, eps0 in 1/s."""

    A_Pa: float
    B_Pa: float
    n: float
    C: float
    m: float
    theta_trans_K: float
    theta_melt_K: float
    eps0_per_s: float


@dataclass(frozen=True)
class Elasticity:
    """E(T) table (paper Table 2), held constant outside its range; constant nu."""

    T_K: tuple[float, ...]
    E_Pa: tuple[float, ...]
    nu: float
    rho_kg_per_m3: float


@dataclass(frozen=True)
class EquationOfState:
    """Mie–Grüneisen with Us = c0 + s Up. c0 None means Eq. 7 from E(T_K[0]) and nu."""

    s: float
    gamma0: float
    c0_m_per_s: float | None = None


@dataclass(frozen=True)
class Thermal:
    """Heat capacity, inelastic heat fraction and latent heat over the melting range (Table 5),
    and the enthalpy of vaporization over its range (0, the default, switches it off; the
    range's defaults are the network's decomposition window).

    cp = 2300 J/(kg K) is a polyethylene proxy: the paper gives no cp for Surlyn 8940.
    """

    cp_J_per_kgK: float = 2300.0
    beta: float = 0.9
    latent_heat_J_per_kg: float = 20800.0
    T_solidus_K: float = 296.0
    T_liquidus_K: float = 367.0
    T_ref_K: float = 296.0
    vaporization_enthalpy_J_per_kg: float = 0.0
    vaporization_onset_K: float = 620.0
    vaporization_end_K: float = 720.0

    @property
    def vaporizes(self) -> bool:
        return self.vaporization_enthalpy_J_per_kg > 0.0


@dataclass(frozen=True)
class Network:
    """The transient network beside Johnson–Cook (material/network.py). G_ref_Pa = 0 (the
    default) switches it off; the other defaults are the estimates of the preset
    ``table7_network``. sources: where each value comes from (TOML key -> text); ranges: the
    plausible range of each uncertain value (TOML key -> (low, high), in the key's unit)."""

    G_ref_Pa: float = 0.0
    T_ref_K: float = 463.0
    relaxation_time_ref_s: float = 0.01
    activation_energy_J_per_mol: float = 60e3
    decomposition_onset_K: float = 620.0
    decomposition_end_K: float = 720.0
    # the melt window: 0 and 0 (the default) leave the network on at every temperature
    melt_onset_K: float = 0.0
    melt_end_K: float = 0.0
    sources: dict[str, str] = field(default_factory=dict, compare=False)
    ranges: dict[str, tuple[float, float]] = field(default_factory=dict, compare=False)

    @property
    def active(self) -> bool:
        return self.G_ref_Pa > 0.0


# [network] key -> (Network field, factor from the key's unit to SI)
NETWORK_KEYS = {"G_ref_MPa": ("G_ref_Pa", MPA), "T_ref_K": ("T_ref_K", 1.0),
                "relaxation_time_ref_s": ("relaxation_time_ref_s", 1.0),
                "activation_energy_kJ_per_mol": ("activation_energy_J_per_mol", 1e3),
                "decomposition_onset_K": ("decomposition_onset_K", 1.0),
                "decomposition_end_K": ("decomposition_end_K", 1.0),
                "melt_onset_K": ("melt_onset_K", 1.0), "melt_end_K": ("melt_end_K", 1.0)}


@dataclass(frozen=True)
class Material:
    name: str
    johnson_cook: JohnsonCook
    elasticity: Elasticity
    eos: EquationOfState
    thermal: Thermal = Thermal()
    extensions: dict[str, dict[str, float]] = field(default_factory=dict)
    network: Network = Network()

    @property
    def c0_m_per_s(self) -> float:
        """The EOS bulk sound speed: as given, else paper Eq. 7 from E(T_K[0])."""
        if self.eos.c0_m_per_s is not None:
            return self.eos.c0_m_per_s
        return self.c0_eq7_m_per_s

    @property
    def c0_eq7_m_per_s(self) -> float:
        el = self.elasticity
        return p_wave_speed(el.E_Pa[0], el.nu, el.rho_kg_per_m3)

    def replace_jc(self, **changes: float) -> Material:
        return dataclasses.replace(
            self, johnson_cook=dataclasses.replace(self.johnson_cook, **changes)
        )

    def with_extension(self, name: str, **coefficients: float) -> Material:
        """A copy with extension `name` switched on (missing coefficients take defaults)."""
        merged = {k: dict(v) for k, v in self.extensions.items()}
        merged.setdefault(name, {}).update(coefficients)
        out = dataclasses.replace(self, extensions=merged)
        validate(out, f"extension {name}")
        return out

    def packed(self) -> np.ndarray:
        """The float64 array the Numba kernels take (slots in :mod:`material.layout`)."""
        jc, el, th = self.johnson_cook, self.elasticity, self.thermal
        p = np.zeros(extensions.PACKED_SIZE)
        p[: layout.EPS0 + 1] = (jc.A_Pa, jc.B_Pa, jc.n, jc.C, jc.m, jc.theta_trans_K,
                                jc.theta_melt_K, jc.eps0_per_s)
        p[layout.NU], p[layout.RHO] = el.nu, el.rho_kg_per_m3
        p[layout.CP: layout.T_REF + 1] = (th.cp_J_per_kgK, th.beta, th.latent_heat_J_per_kg,
                                          th.T_solidus_K, th.T_liquidus_K, th.T_ref_K)
        p[layout.VAP_LATENT: layout.VAP_END + 1] = (
            th.vaporization_enthalpy_J_per_kg, th.vaporization_onset_K, th.vaporization_end_K)
        p[layout.EOS_C0], p[layout.EOS_S] = self.c0_m_per_s, self.eos.s
        p[layout.EOS_GAMMA0] = self.eos.gamma0
        k = len(el.T_K)
        p[layout.N_E_POINTS] = k
        p[layout.E_T0: layout.E_T0 + k] = el.T_K
        p[layout.E_E0: layout.E_E0 + k] = el.E_Pa
        net = self.network
        p[layout.NET_G_REF: layout.NET_DECOMP_END + 1] = (
            net.G_ref_Pa, net.T_ref_K, net.relaxation_time_ref_s,
            net.activation_energy_J_per_mol, net.decomposition_onset_K,
            net.decomposition_end_K)
        p[layout.NET_MELT_ONSET], p[layout.NET_MELT_END] = net.melt_onset_K, net.melt_end_K
        p[layout.EXTENSIONS_START:] = extensions.defaults()
        for name, coefs in self.extensions.items():
            for coef, value in coefs.items():
                p[extensions.slot(name, coef)] = value
        return p


def _check(ok: bool, source: str, key: str, expected: str, got: object) -> None:
    if not ok:
        raise ParameterError(f"{source}: {key}: expected {expected}, got {got!r}")


def validate(mat: Material, source: str = "parameters") -> None:
    """Raise ParameterError naming the first bad value."""
    jc, el, eos, th = mat.johnson_cook, mat.elasticity, mat.eos, mat.thermal
    for key, value in {**dataclasses.asdict(jc), **dataclasses.asdict(th),
                       "nu": el.nu, "rho_kg_per_m3": el.rho_kg_per_m3,
                       "s": eos.s, "gamma0": eos.gamma0}.items():
        _check(isinstance(value, int | float) and math.isfinite(value), source, key,
               "a finite number", value)
    _check(jc.A_Pa > 0, source, "johnson_cook.A_MPa", "A > 0", jc.A_Pa / MPA)
    _check(jc.B_Pa >= 0, source, "johnson_cook.B_MPa", "B >= 0", jc.B_Pa / MPA)
    _check(jc.n > 0, source, "johnson_cook.n", "n > 0", jc.n)
    _check(jc.C >= 0, source, "johnson_cook.C", "C >= 0", jc.C)
    _check(jc.m > 0, source, "johnson_cook.m", "m > 0", jc.m)
    _check(jc.theta_trans_K > 0, source, "johnson_cook.theta_trans_K", "> 0 K",
           jc.theta_trans_K)
    _check(jc.theta_melt_K > jc.theta_trans_K, source, "johnson_cook.theta_melt_K",
           f"theta_melt > theta_trans = {jc.theta_trans_K} K", jc.theta_melt_K)
    _check(jc.eps0_per_s > 0, source, "johnson_cook.eps0_per_s", "> 0", jc.eps0_per_s)
    _check(0.0 < el.nu < 0.5, source, "elasticity.nu", "nu in (0, 0.5)", el.nu)
    _check(el.rho_kg_per_m3 > 0, source, "elasticity.rho_kg_per_m3", "> 0", el.rho_kg_per_m3)
    k = len(el.T_K)
    _check(1 <= k <= layout.MAX_E_POINTS and len(el.E_Pa) == k, source, "elasticity.E_MPa",
           f"1 to {layout.MAX_E_POINTS} values, as many as T_K ({k})", len(el.E_Pa))
    _check(all(e > 0 for e in el.E_Pa), source, "elasticity.E_MPa", "all > 0",
           [e / MPA for e in el.E_Pa])
    _check(all(b > a for a, b in zip(el.T_K, el.T_K[1:], strict=False)), source,
           "elasticity.T_K", "strictly increasing temperatures", list(el.T_K))
    _check(eos.s >= 0, source, "eos.s", ">= 0", eos.s)
    _check(eos.gamma0 >= 0, source, "eos.gamma0", ">= 0", eos.gamma0)
    _check(eos.c0_m_per_s is None or eos.c0_m_per_s > 0, source, "eos.c0_m_per_s", "> 0",
           eos.c0_m_per_s)
    _check(th.cp_J_per_kgK > 0, source, "thermal.cp_J_per_kgK", "> 0", th.cp_J_per_kgK)
    _check(0 <= th.beta <= 1, source, "thermal.beta", "in [0, 1]", th.beta)
    _check(th.latent_heat_J_per_kg >= 0, source, "thermal.latent_heat_J_per_kg", ">= 0",
           th.latent_heat_J_per_kg)
    _check(th.T_liquidus_K > th.T_solidus_K, source, "thermal.T_liquidus_K",
           f"> T_solidus_K = {th.T_solidus_K}", th.T_liquidus_K)
    _check(th.vaporization_enthalpy_J_per_kg >= 0, source,
           "thermal.vaporization_enthalpy_J_per_kg", ">= 0 (0: no vaporization)",
           th.vaporization_enthalpy_J_per_kg)
    if th.vaporizes:  # the ranges must not overlap: temperature_from_energy inverts in turn
        _check(th.vaporization_onset_K >= th.T_liquidus_K, source,
               "thermal.vaporization_onset_K", f">= T_liquidus_K = {th.T_liquidus_K}",
               th.vaporization_onset_K)
        _check(th.vaporization_end_K > th.vaporization_onset_K, source,
               "thermal.vaporization_end_K", f"> vaporization_onset_K = "
               f"{th.vaporization_onset_K}", th.vaporization_end_K)
    net = mat.network
    for key, (attr, _) in NETWORK_KEYS.items():
        value = getattr(net, attr)
        _check(isinstance(value, int | float) and math.isfinite(value), source,
               f"network.{key}", "a finite number", value)
    _check(net.G_ref_Pa >= 0, source, "network.G_ref_MPa", ">= 0 (0: no network)",
           net.G_ref_Pa / MPA)
    for key in ("T_ref_K", "relaxation_time_ref_s", "decomposition_onset_K"):
        attr, factor = NETWORK_KEYS[key]
        _check(getattr(net, attr) > 0, source, f"network.{key}", "> 0",
               getattr(net, attr) / factor)
    _check(net.activation_energy_J_per_mol >= 0, source, "network.activation_energy_kJ_per_mol",
           ">= 0", net.activation_energy_J_per_mol / 1e3)
    _check(net.decomposition_end_K > net.decomposition_onset_K, source,
           "network.decomposition_end_K",
           f"> decomposition_onset_K = {net.decomposition_onset_K}", net.decomposition_end_K)
    if net.melt_onset_K != 0.0 or net.melt_end_K != 0.0:
        _check(net.melt_onset_K > 0, source, "network.melt_onset_K",
               "> 0 (or melt_onset_K and melt_end_K both absent: no melt window)",
               net.melt_onset_K)
        _check(net.melt_end_K > net.melt_onset_K, source, "network.melt_end_K",
               f"> melt_onset_K = {net.melt_onset_K}", net.melt_end_K)
        _check(net.melt_end_K <= net.decomposition_onset_K, source, "network.melt_end_K",
               f"<= decomposition_onset_K = {net.decomposition_onset_K}", net.melt_end_K)
    for key, text in net.sources.items():
        _check(key in NETWORK_KEYS and isinstance(text, str) and text.strip() != "", source,
               f"network.sources.{key}", f"a text for one of {sorted(NETWORK_KEYS)}", text)
    for key, (low, high) in net.ranges.items():
        _check(key in NETWORK_KEYS, source, f"network.ranges.{key}",
               f"one of {sorted(NETWORK_KEYS)}", key)
        attr, factor = NETWORK_KEYS[key]
        value = getattr(net, attr) / factor
        _check(low <= value <= high, source, f"network.ranges.{key}",
               f"[low, high] around the set's value {value:g}", [low, high])
    for name, coefs in mat.extensions.items():
        _check(name in extensions.REGISTRY, source, f"extensions.{name}",
               f"one of {sorted(extensions.REGISTRY)}", name)
        spec = {c.name: c for c in extensions.REGISTRY[name].coefficients}
        for coef, value in coefs.items():
            _check(coef in spec, source, f"extensions.{name}.{coef}", f"one of {sorted(spec)}",
                   coef)
            c = spec[coef]
            _check(isinstance(value, int | float) and c.lower <= value <= c.upper, source,
                   f"extensions.{name}.{coef}", f"a number in [{c.lower}, {c.upper}]", value)


_SECTIONS = {
    "johnson_cook": {"A_MPa", "B_MPa", "n", "C", "m", "theta_trans_K", "theta_melt_K",
                     "eps0_per_s"},
    "elasticity": {"T_K", "E_MPa", "nu", "rho_kg_per_m3"},
    "eos": {"s", "gamma0", "c0_m_per_s"},
    "thermal": {f.name for f in dataclasses.fields(Thermal)},
}
_REQUIRED = {"johnson_cook": _SECTIONS["johnson_cook"], "elasticity": _SECTIONS["elasticity"],
             "eos": {"s", "gamma0"}, "thermal": set()}


def from_dict(doc: dict, source: str) -> Material:
    """Build and validate a Material from a parsed TOML document."""
    for key in doc:
        _check(key in _SECTIONS or key in {"name", "description", "extensions", "network",
                                           "derived"},
               source, key, f"a table among {sorted(_SECTIONS)}, extensions or network", key)
    tables = {}
    for section, allowed in _SECTIONS.items():
        table = doc.get(section, {})
        _check(isinstance(table, dict), source, section, "a table", table)
        for key in table:
            _check(key in allowed, source, f"{section}.{key}", f"one of {sorted(allowed)}", key)
        for key in sorted(_REQUIRED[section] - set(table)):
            raise ParameterError(f"{source}: {section}.{key}: missing")
        tables[section] = table
    jc_t, el_t = tables["johnson_cook"], tables["elasticity"]
    try:
        jc = JohnsonCook(
            A_Pa=float(jc_t["A_MPa"]) * MPA, B_Pa=float(jc_t["B_MPa"]) * MPA,
            n=float(jc_t["n"]), C=float(jc_t["C"]), m=float(jc_t["m"]),
            theta_trans_K=float(jc_t["theta_trans_K"]),
            theta_melt_K=float(jc_t["theta_melt_K"]), eps0_per_s=float(jc_t["eps0_per_s"]))
        el = Elasticity(T_K=tuple(float(t) for t in _as_list(el_t["T_K"])),
                        E_Pa=tuple(float(e) * MPA for e in _as_list(el_t["E_MPa"])),
                        nu=float(el_t["nu"]), rho_kg_per_m3=float(el_t["rho_kg_per_m3"]))
        eos_t = tables["eos"]
        c0 = eos_t.get("c0_m_per_s")
        eos = EquationOfState(s=float(eos_t["s"]), gamma0=float(eos_t["gamma0"]),
                              c0_m_per_s=None if c0 is None else float(c0))
        th = Thermal(**{k: float(v) for k, v in tables["thermal"].items()})
    except (TypeError, ValueError) as exc:
        raise ParameterError(f"{source}: expected numbers: {exc}") from None
    ext = doc.get("extensions", {})
    _check(isinstance(ext, dict) and all(isinstance(v, dict) for v in ext.values()), source,
           "extensions", "tables [extensions.NAME]", ext)
    mat = Material(name=str(doc.get("name", Path(source).stem)), johnson_cook=jc,
                   elasticity=el, eos=eos, thermal=th,
                   extensions={k: dict(v) for k, v in ext.items()},
                   network=_network(doc.get("network", {}), source))
    validate(mat, source)
    return mat


def _network(table: object, source: str) -> Network:
    _check(isinstance(table, dict), source, "network", "a table", table)
    assert isinstance(table, dict)
    sources = table.get("sources", {})
    _check(isinstance(sources, dict), source, "network.sources", "a table of texts", sources)
    ranges = table.get("ranges", {})
    _check(isinstance(ranges, dict), source, "network.ranges", "a table of [low, high]", ranges)
    for key, pair in ranges.items():
        _check(key in NETWORK_KEYS, source, f"network.ranges.{key}",
               f"one of {sorted(NETWORK_KEYS)}", key)
        _check(isinstance(pair, list) and len(pair) == 2 and all(
            isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x)
            for x in pair) and pair[0] < pair[1], source, f"network.ranges.{key}",
            "[low, high], two numbers with low < high", pair)
    values = {}
    for key, value in table.items():
        if key in ("sources", "ranges"):
            continue
        _check(key in NETWORK_KEYS, source, f"network.{key}",
               f"one of {sorted(NETWORK_KEYS)}, sources or ranges", key)
        _check(isinstance(value, int | float) and not isinstance(value, bool), source,
               f"network.{key}", "a number", value)
        attr, factor = NETWORK_KEYS[key]
        values[attr] = float(value) * factor
    return Network(**values, sources={k: v for k, v in sources.items()},
                   ranges={k: (float(lo), float(hi)) for k, (lo, hi) in ranges.items()})


def _as_list(value: object) -> list:
    return list(value) if isinstance(value, list | tuple) else [value]


def load(name_or_path: str | Path, extension_specs: Sequence[str] = ()) -> Material:
    """A preset name (table3, table7, ...) or the path of a TOML file, with the extensions of
    ``extension_specs`` switched on (``NAME:coef=value,...``, see :func:`parse_extension`)."""
    mat = _load(name_or_path)
    for spec in extension_specs:
        name, coefficients = parse_extension(spec)
        mat = mat.with_extension(name, **coefficients)
    return mat


def parse_extension(spec: str) -> tuple[str, dict[str, float]]:
    """``NAME[:coef=value,...]`` -> (name, coefficients); ParameterError naming the spec."""
    name, _, rest = spec.partition(":")
    if name not in extensions.REGISTRY:
        raise ParameterError(f"--extension {spec}: expected one of "
                             f"{', '.join(sorted(extensions.REGISTRY))}")
    coefficients = {}
    for pair in filter(None, rest.split(",")):
        key, _, value = pair.partition("=")
        try:
            coefficients[key.strip()] = float(value)
        except ValueError:
            raise ParameterError(f"--extension {spec}: expected NAME:coef=value,...") from None
    return name, coefficients


def _load(name_or_path: str | Path) -> Material:
    path = Path(name_or_path)
    if not path.suffix and not path.exists():
        path = PRESET_DIR / f"{name_or_path}.toml"
        if not path.exists():
            presets = sorted(p.stem for p in PRESET_DIR.glob("*.toml"))
            raise ParameterError(
                f"{name_or_path}: expected a preset name ({', '.join(presets)}) or a TOML file")
    if not path.is_file():
        raise ParameterError(f"{path}: file not found")
    try:
        doc = tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as exc:
        raise ParameterError(f"{path}: not valid TOML: {exc}") from None
    return from_dict(doc, str(path))


def to_dict(mat: Material) -> dict:
    """The TOML document of a parameter set (MPa and units in key names)."""
    jc, el, th = mat.johnson_cook, mat.elasticity, mat.thermal
    eos = {"s": mat.eos.s, "gamma0": mat.eos.gamma0}
    if mat.eos.c0_m_per_s is not None:
        eos["c0_m_per_s"] = mat.eos.c0_m_per_s
    doc = {
        "name": mat.name,
        "johnson_cook": {"A_MPa": jc.A_Pa / MPA, "B_MPa": jc.B_Pa / MPA, "n": jc.n, "C": jc.C,
                         "m": jc.m, "theta_trans_K": jc.theta_trans_K,
                         "theta_melt_K": jc.theta_melt_K, "eps0_per_s": jc.eps0_per_s},
        "elasticity": {"T_K": list(el.T_K), "E_MPa": [e / MPA for e in el.E_Pa], "nu": el.nu,
                       "rho_kg_per_m3": el.rho_kg_per_m3},
        "eos": eos,
        "thermal": {k: v for k, v in dataclasses.asdict(th).items()
                    if th.vaporizes or not k.startswith("vaporization_")},
    }
    if mat.extensions:
        doc["extensions"] = {k: dict(v) for k, v in mat.extensions.items()}
    if mat.network != Network():
        windowed = mat.network.melt_end_K != 0.0
        net = {key: getattr(mat.network, attr) / factor
               for key, (attr, factor) in NETWORK_KEYS.items()
               if windowed or not key.startswith("melt_")}
        if mat.network.sources:
            net["sources"] = dict(mat.network.sources)
        if mat.network.ranges:
            net["ranges"] = {k: list(v) for k, v in mat.network.ranges.items()}
        doc["network"] = net
    return doc


def derived(mat: Material) -> dict[str, float]:
    """Values computed from the set: Eq. 7's c0 and the moduli at 296 K."""
    E = float(youngs_modulus(mat.packed(), 296.0))
    nu = mat.elasticity.nu
    return {
        "c0_m_per_s": mat.c0_eq7_m_per_s,
        "c0_used_by_eos_m_per_s": mat.c0_m_per_s,
        "E_296K_MPa": E / MPA,
        "shear_modulus_296K_MPa": E / (2 * (1 + nu)) / MPA,
        "bulk_modulus_296K_MPa": E / (3 * (1 - 2 * nu)) / MPA,
    }


def dumps(mat: Material, with_derived: bool = True) -> str:
    doc = to_dict(mat)
    if with_derived:
        doc["derived"] = derived(mat)
    return tomli_w.dumps(doc)


def save(mat: Material, path: str | Path, source: str | None = None) -> Path:
    """Write the set as TOML atomically (no derived table: it is recomputed on load).
    source: where its values came from (a fit's data, SYNTHETIC where they were), written as
    the file's ``description``, which loading ignores."""
    path = Path(path)
    doc = to_dict(mat)
    if source is not None:
        doc = {"description": " ".join(source.split()), **doc}
    atomic_write_text(path, tomli_w.dumps(doc))
    return path


# Johnson–Cook values at the edge (MPa, K, 1/s; the keys of the TOML [johnson_cook] table and
# of every fit's values) -> (JohnsonCook field, factor to SI).
EDGE_UNITS = {"A_MPa": ("A_Pa", MPA), "B_MPa": ("B_Pa", MPA), "n": ("n", 1.0),
              "m": ("m", 1.0), "C": ("C", 1.0), "theta_trans_K": ("theta_trans_K", 1.0),
              "theta_melt_K": ("theta_melt_K", 1.0), "eps0_per_s": ("eps0_per_s", 1.0)}


def with_jc_values(material: Material, values: dict[str, float]) -> Material:
    """``material`` with Johnson–Cook values given in edge units (keys of EDGE_UNITS)."""
    unknown = sorted(set(values) - set(EDGE_UNITS))
    if unknown:
        raise ValueError(f"Johnson–Cook values: expected keys among {sorted(EDGE_UNITS)}, "
                         f"got {unknown}")
    return material.replace_jc(**{EDGE_UNITS[k][0]: float(v) * EDGE_UNITS[k][1]
                                  for k, v in values.items()})


def jc_values(material: Material) -> dict[str, float]:
    """The Johnson–Cook values of ``material`` in edge units (keys of EDGE_UNITS)."""
    jc = material.johnson_cook
    return {k: getattr(jc, name) / factor for k, (name, factor) in EDGE_UNITS.items()}
