"""viz stage (lands with its issue)."""
