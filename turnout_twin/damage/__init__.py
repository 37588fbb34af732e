"""damage stage (lands with its issue)."""
