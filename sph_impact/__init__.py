"""sph_impact package."""
