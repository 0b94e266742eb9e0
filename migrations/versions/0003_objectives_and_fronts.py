"""Spec version 2: the generations' objective value, validation cost and pareto figures; the fronts.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-15

A generation written before this revision belonged to a job with the paper's objective, so its
objective value is its best cost; it had no validation and no front (those columns stay null).
Every generation written since has an objective value; the column is nullable only so that SQLite
adds it without rebuilding the table.
Jobs, specs, results and checkpoints are not rewritten: version-1 specs keep their meaning, old
results are read as they are (`workers.spec.records.TuningResult.from_stored`), and a checkpoint of the
old format makes its job start afresh (`workers.tuning.tuner.Tuner.resume`).
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

from workers.store.models import UTCDateTime

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None

_NEW_COLUMNS = ("validation_cost", "front_size", "hypervolume", "best_effort")


def upgrade() -> None:
    # new columns only, nullable, so that SQLite adds them without rebuilding the table
    op.add_column("generations", sa.Column("objective_value", sa.Double(), nullable=True))
    op.add_column("generations", sa.Column("validation_cost", sa.Double(), nullable=True))
    op.add_column("generations", sa.Column("front_size", sa.Integer(), nullable=True))
    op.add_column("generations", sa.Column("hypervolume", sa.Double(), nullable=True))
    op.add_column("generations", sa.Column("best_effort", sa.Double(), nullable=True))
    op.execute("UPDATE generations SET objective_value = best_cost")
    op.create_table(
        "fronts",
        sa.Column("job_id", sa.Integer(), nullable=False),
        sa.Column("generation", sa.Integer(), nullable=False),
        sa.Column("attempt", sa.Integer(), nullable=False),
        sa.Column("points", sa.JSON(), nullable=False),
        sa.Column("created_at", UTCDateTime(), nullable=False),
        sa.ForeignKeyConstraint(["job_id"], ["jobs.id"], name=op.f("fk_fronts_job_id_jobs"), ondelete="CASCADE"),
        sa.PrimaryKeyConstraint("job_id", name=op.f("pk_fronts")),
    )


def downgrade() -> None:
    op.drop_table("fronts")
    for name in ("objective_value", *_NEW_COLUMNS):
        op.drop_column("generations", name)
