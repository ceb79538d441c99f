"""The diagnosis of a tensile dataset: what Johnson–Cook gets wrong, which extension explains
it, and the gain on curves the fit did not see (docs/diagnose.md). ``select.Diagnoser`` runs
it; ``report.write_diagnosis`` writes it."""
