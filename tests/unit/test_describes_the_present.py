"""The repository describes the software as it is: no line of the docs or the code narrates
how it came to be (sessions, dates, issue numbers, "previously", speed-up logs). History is
git log; progress reports go on the issues."""

from __future__ import annotations

import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
CODE = ("material", "meshes", "fem_tensile", "sph_impact", "calibration", "ionoheal", "bench",
        "tests")
NARRATION = [re.compile(p, re.IGNORECASE) for p in (
    r"\bsessions?\s+\d+",
    r"\b20\d\d-\d\d-\d\d\b",  # a date
    r"\bissues?\s+#?\d+",
    r"\bSTATUS\.md\b",  # a development diary: history is git log
    r"\brounds?\s+\d+\s+of\s+work\b",
    r"\b(previously|no longer|formerly|originally|turned out|this session)\b",
    r"\bat first\b(?!\s+order)",
    r"\bwas\b[^.\n]{0,60}\bbefore\b",
    r"\d\s*(->|→)\s*\d[\d.]*\s*(s|ms|us|µs|%)(?!\w)",  # "43.8 -> 40.7 s"
)]


def _files() -> list[Path]:
    docs = [ROOT / "README.md", *ROOT.glob("docs/**/*.md"), *ROOT.glob("*/README.md"),
            *ROOT.glob("*/data/**/README.md"), *ROOT.glob("data/**/README.md")]
    code = [p for package in CODE for p in (ROOT / package).rglob("*.py")]
    return sorted({p for p in docs + code if p.resolve() != Path(__file__).resolve()})


def narration(text: str) -> list[tuple[int, str]]:
    return [(k, line.strip()) for k, line in enumerate(text.splitlines(), 1)
            if any(p.search(line) for p in NARRATION)]


def test_no_line_narrates_development_history() -> None:
    hits = [f"{path.relative_to(ROOT)}:{k}: {line}" for path in _files()
            for k, line in narration(path.read_text(encoding="utf-8"))]
    assert not hits, "lines that narrate history:\n" + "\n".join(hits)


def test_the_patterns_catch_the_narration_they_are_for() -> None:
    # (the examples are split so that this file does not read as narration to a grep)
    for line in ("measured in session" + " 14", "fixed on 2026-12" + "-18", "as issue" + " 5 asks",
                 "the run 49.2 -> 38.8 s on 2 cores", "previously it diverged",
                 "the wall was frictionless before that", "see docs/" + "STATUS.md"):
        assert narration(line), line
    for line in ("converged at first order in dt", "a 2-core machine, 24 GiB",
                 "stage1 -> stage2", "the value is used to set the step"):
        assert not narration(line), line
