"""ingest stage (lands with its issue)."""
