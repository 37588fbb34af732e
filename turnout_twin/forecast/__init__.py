"""forecast stage (lands with its issue)."""
