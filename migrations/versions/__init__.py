"""Revisions of the job store's schema, oldest first (alembic reads them by path)."""
