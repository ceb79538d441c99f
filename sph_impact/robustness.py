"""How robust a network model's Table 6 verdicts are over its uncertain parameters.

A parameter set with ``[network.ranges]`` (material/params.py) names the plausible range of
each uncertain value of its network. :func:`variants` makes the one-at-a-time design: the set
itself ("base") and, for each ranged key, the set with that key at the low and at the high
end of its range, every other value the set's. Each variant is written as a TOML file and run
on the impact tests like any plate material (:func:`sph_impact.sweep.run_test` with the
file's path); :func:`verdict_rows` and :func:`robustness_markdown` then say, per test, over
which part of each range the base verdict holds and which parameters turn it, and
:func:`robustness_png` draws the test × variant grid of verdicts. Run by
``python bench/robustness.py``.
"""

from __future__ import annotations

import dataclasses
import io
import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

from material import params
from material.fileio import InputError, atomic_write_bytes
from material.params import NETWORK_KEYS, Material
from sph_impact.paper_tests import ImpactTest
from sph_impact.sweep import VERDICTS, matches_table6, verdict

BASE = "base"


@dataclass(frozen=True)
class Variant:
    """One parameter set of the design: the base set, or one key at one end of its range."""

    name: str  # "base", or "<key>@low" / "<key>@high"
    key: str | None = None  # the [network] key moved (its TOML name, unit in it)
    end: str | None = None  # "low" or "high"
    value: float | None = None  # the key's value there, in the key's unit


def variants(mat: Material) -> list[Variant]:
    """The base set and each ranged key at each end of its range, in the preset's order."""
    if not mat.network.active:
        raise InputError(f"{mat.name}: expected a set with a network (G_ref_MPa > 0)")
    if not mat.network.ranges:
        raise InputError(f"{mat.name}: expected a [network.ranges] table naming the "
                         "plausible range of at least one network value")
    out = [Variant(BASE)]
    for key, (low, high) in mat.network.ranges.items():
        out += [Variant(f"{key}@low", key, "low", low), Variant(f"{key}@high", key, "high",
                                                                  high)]
    return out


def variant_material(mat: Material, v: Variant) -> Material:
    """The base set with the variant's key at its value (the base set for "base")."""
    if v.key is None:
        return mat
    attr, factor = NETWORK_KEYS[v.key]
    network = dataclasses.replace(mat.network, **{attr: v.value * factor})
    moved = dataclasses.replace(mat, name=f"{mat.name}_{v.name.replace('@', '_')}",
                                network=network)
    params.validate(moved, f"{mat.name} with {v.key} = {v.value:g}")
    return moved


def write_variants(mat: Material, out_dir: Path) -> dict[str, Path]:
    """Each variant's parameter set as out_dir/<name>.toml; variant name -> path."""
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = {}
    for v in variants(mat):
        source = (f"{mat.name}" if v.key is None else
                  f"{mat.name} with {v.key} = {v.value:g}, the {v.end} end of its range")
        paths[v.name] = params.save(variant_material(mat, v), out_dir / f"{v.name}.toml",
                                    source=source)
    return paths


def verdict_rows(mat: Material, tests: Sequence[ImpactTest],
                 results: dict[str, dict[int, dict]]) -> list[dict]:
    """Per test: the measured outcome, the base verdict, and per ranged key the verdict at
    each end, whether the base verdict holds over the whole range, and the keys that turn it.
    Verdicts are sweep.VERDICTS. results: variant name -> test number -> result.json."""
    rows = []
    for t in tests:
        base = verdict(results[BASE][t.test])
        by_key, turns = {}, []
        for key in mat.network.ranges:
            ends = {end: verdict(results[f"{key}@{end}"][t.test]) for end in ("low", "high")}
            by_key[key] = ends
            turns += [f"{key}@{end}" for end, v in ends.items() if v != base]
        rows.append({"test": t.test, "measured_healed": t.healed, "base_verdict": base,
                     "base_matches": matches_table6(t, results[BASE][t.test]),
                     "ends": by_key, "turned_by": turns, "holds_over_all_ranges": not turns})
    return rows


def _word(healed: bool) -> str:
    return "healed" if healed else "open"


def _closure(result: dict) -> str:
    value = result.get("closure_time_us") if result["perforated"] else None
    return "" if value is None or not math.isfinite(value) else f" ({value:.0f} µs)"


def robustness_markdown(mat: Material, tests: Sequence[ImpactTest],
                        results: dict[str, dict[int, dict]], source: str) -> str:
    """The verdict of every test under every variant (closure time where healed), then per
    test whether the base verdict holds over every range and what turns it."""
    names = [v.name for v in variants(mat)]
    lines = [f"Table 6 verdicts of {mat.name} over its parameters' ranges, one at a time "
             f"({source}).", "",
             "| variant | value | " + " | ".join(f"test {t.test}" for t in tests) +
             " | matched |",
             "|---|---:|" + "---|" * len(tests) + "---:|"]
    by_name = {v.name: v for v in variants(mat)}
    for name in names:
        v = by_name[name]
        cells = [verdict(results[name][t.test]) + _closure(results[name][t.test])
                 for t in tests]
        matched = sum(matches_table6(t, results[name][t.test]) for t in tests)
        value = "set" if v.value is None else f"{v.value:g}"
        lines.append(f"| {name} | {value} | " + " | ".join(cells) + f" | {matched} of "
                     f"{len(tests)} |")
    lines += ["", "| test | measured | base | base matches | holds over every range | "
              "turned by |", "|---:|---|---|---|---|---|"]
    for row in verdict_rows(mat, tests, results):
        lines.append(f"| {row['test']} | {_word(row['measured_healed'])} | "
                     f"{row['base_verdict']} | {'yes' if row['base_matches'] else 'no'} "
                     f"| {'yes' if row['holds_over_all_ranges'] else 'no'} | "
                     f"{', '.join(row['turned_by']) or '–'} |")
    return "\n".join(lines) + "\n"


def robustness_png(path: Path, mat: Material, tests: Sequence[ImpactTest],
                   results: dict[str, dict[int, dict]], title: str) -> None:
    """The grid of verdicts: a row per test, a column per variant; green healed, red open,
    grey not perforated, a dot where the verdict matches Table 6's measurement."""
    import matplotlib  # noqa: PLC0415 - figures only when asked

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt  # noqa: PLC0415
    from matplotlib.colors import ListedColormap  # noqa: PLC0415

    names = [v.name for v in variants(mat)]
    grid = [[VERDICTS.index(verdict(results[n][t.test])) for n in names] for t in tests]
    fig, ax = plt.subplots(figsize=(1.0 + 0.55 * len(names), 1.2 + 0.45 * len(tests)),
                           dpi=120)
    ax.imshow(grid, cmap=ListedColormap(["#2ca02c", "#d62728", "#7f7f7f"]), vmin=0,
              vmax=len(VERDICTS) - 1, aspect="auto")
    for i, t in enumerate(tests):
        for j, n in enumerate(names):
            if matches_table6(t, results[n][t.test]):
                ax.plot(j, i, "o", color="white", markersize=5)
    ax.set_xticks(range(len(names)), names, rotation=60, ha="right", fontsize=7)
    ax.set_yticks(range(len(tests)), [f"test {t.test}" for t in tests], fontsize=8)
    ax.set_title(f"{title}\ngreen healed, red open, grey not perforated; dot: matches "
                 "Table 6", fontsize=8)
    fig.tight_layout()
    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    atomic_write_bytes(path, buf.getvalue())
