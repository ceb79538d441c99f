"""Markdown tables of a parameter set beside the paper's: Table 3 (stage 1) and Table 7.

Values are in edge units, keyed as in Stage1Result.values and the TOML presets (A_MPa, ...,
plus s, gamma0, c0_m_per_s for Table 7). The paper's values are the presets ``table3`` and
``table7``, which carry exactly the paper's numbers. A value missing from ``fitted`` (stage 1
fits no EOS) shows as a dash.
"""

from __future__ import annotations

from material.params import Material, jc_values, load

LABELS = {
    "A_MPa": "A [MPa]", "B_MPa": "B [MPa]", "n": "n [-]", "m": "m [-]", "C": "C [-]",
    "theta_trans_K": "θ_trans [K]", "theta_melt_K": "θ_melt [K]", "eps0_per_s": "ε̇0 [1/s]",
    "s": "s [-]", "gamma0": "Γ0 [-]", "c0_m_per_s": "c0 [m/s]",
}
TABLE3_KEYS = ("A_MPa", "B_MPa", "n", "m", "C", "theta_trans_K", "theta_melt_K", "eps0_per_s")
TABLE7_KEYS = (*TABLE3_KEYS, "s", "gamma0", "c0_m_per_s")
DASH = "—"


def material_values(material: Material) -> dict[str, float]:
    """Every Table 7 value of a parameter set, edge units (c0: as given, else Eq. 7)."""
    return {**jc_values(material), "s": material.eos.s, "gamma0": material.eos.gamma0,
            "c0_m_per_s": material.c0_m_per_s}


def table3_markdown(fitted: dict[str, float], paper: dict[str, float] | None = None) -> str:
    """Table 3 rows (A, B, n, m, C, θ_trans, θ_melt, ε̇0): paper, ours, difference in %."""
    return _markdown(TABLE3_KEYS, fitted, material_values(load("table3")) if paper is None
                     else paper)


def table7_markdown(fitted: dict[str, float], paper: dict[str, float] | None = None) -> str:
    """Table 7 rows (Table 3's and s, Γ0, c0): paper, ours, difference in %."""
    return _markdown(TABLE7_KEYS, fitted, material_values(load("table7")) if paper is None
                     else paper)


def _number(value: float | None, digits: int) -> str:
    return DASH if value is None else f"{value:.{digits}g}"


def comparison_rows(keys: tuple[str, ...], fitted: dict[str, float],
                    paper: dict[str, float]) -> list[dict]:
    """One row a key: label, paper, ours and the difference in % of the paper's (None where
    a value is missing or the paper's is zero)."""
    rows = []
    for key in keys:
        ours, theirs = fitted.get(key), paper.get(key)
        diff = None if ours is None or not theirs else 100.0 * (ours - theirs) / abs(theirs)
        rows.append({"key": key, "label": LABELS[key], "paper": theirs, "ours": ours,
                     "difference_pct": diff})
    return rows


def _markdown(keys: tuple[str, ...], fitted: dict[str, float], paper: dict[str, float]) -> str:
    lines = ["| parameter | paper | this work | difference [%] |", "|---|---:|---:|---:|"]
    for row in comparison_rows(keys, fitted, paper):
        diff = DASH if row["difference_pct"] is None else f"{row['difference_pct']:+.2f}"
        # 7 digits show the paper's numbers as printed (703.4755); 6 are plenty for ours
        lines.append(f"| {row['label']} | {_number(row['paper'], 7)} | "
                     f"{_number(row['ours'], 6)} | {diff} |")
    return "\n".join(lines) + "\n"
