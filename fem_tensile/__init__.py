"""fem_tensile package."""
