"""Whether each generation's best meets the job's constraints (`generations.feasible`).

A constrained job's best is the least infeasible individual until a feasible one appears, and
its J may then rise: the history says which rows are feasible. Rows written before this revision
were not told: they stay null, since their constraints' verdict was not stored and cannot be
recovered without simulating again.

Revision ID: 0006
Revises: 0005
Create Date: 2026-12-23
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

revision = "0006"
down_revision = "0005"
branch_labels = None
depends_on = None


def upgrade() -> None:
    # a nullable column without a default: no copy of `generations`, on SQLite either
    op.add_column("generations", sa.Column("feasible", sa.Boolean(), nullable=True))


def downgrade() -> None:
    with op.batch_alter_table("generations") as batch:
        batch.drop_column("feasible")
