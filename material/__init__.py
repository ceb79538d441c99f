"""material package."""
