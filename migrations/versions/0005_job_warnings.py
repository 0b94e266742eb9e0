"""A job's warnings: what its owner should know that does not stop it (`jobs.warnings`).

A JSON list of `{"code", "message"}` (`workers.spec.records.JobWarning`), set at submission (such
as a path whose inverse dynamics need more than τ_max) and appended to by the worker when the job
finishes. Jobs stored before this revision had none: the column's default, `[]`, fills them.

Revision ID: 0005
Revises: 0004
Create Date: 2026-12-16
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op
from sqlalchemy.dialects.postgresql import JSONB

revision = "0005"
down_revision = "0004"
branch_labels = None
depends_on = None


def upgrade() -> None:
    # ADD COLUMN with a constant default: no copy of `jobs`, on SQLite either
    # jsonb on PostgreSQL (`workers.store.models.WARNINGS_JSON`, spelled here too: a migration must not
    # change with the code), whose json type has no equality for the default to be compared with
    kind = sa.JSON().with_variant(JSONB(), "postgresql")
    op.add_column("jobs", sa.Column("warnings", kind, server_default="[]", nullable=False))


def downgrade() -> None:
    with op.batch_alter_table("jobs") as batch:
        batch.drop_column("warnings")
