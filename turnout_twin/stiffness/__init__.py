"""stiffness stage (lands with its issue)."""
