"""Spec version 2: the generations' objective value, validation cost and pareto figures; the fronts.

Revision ID: 0003
Revises: 0002
Create Date: 2026-12-15

A generation written before this revision belonged to a job with the paper's objective, so its
objective value is its best cost; it had no validation and no front (those columns stay null).
Jobs, specs, results and checkpoints are not rewritten: version-1 specs keep their meaning, old
results are read as they are (`workers.records.TuningResult.from_stored`), and a checkpoint of the
old format makes its job start afresh (`workers.tuning.Tuner.resume`).
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import op

from workers.models import UTCDateTime

revision = "0003"
down_revision = "0002"
branch_labels = None
depends_on = None

_NEW_COLUMNS = ("validation_cost", "front_size", "hypervolume", "best_effort")


def _generations(objective_value_nullable: bool) -> sa.Table:
    """The generations table with this revision's columns, so that SQLite's rebuild of it in batch
    mode needs no reflection (and offline SQL can be rendered)."""
    return sa.Table(
        "generations",
        sa.MetaData(),
        sa.Column("job_id", sa.Integer(), nullable=False),
        sa.Column("generation", sa.Integer(), nullable=False),
        sa.Column("attempt", sa.Integer(), nullable=False),
        sa.Column("evaluations", sa.Integer(), nullable=False),
        sa.Column("best_cost", sa.Double(), nullable=False),
        sa.Column("mean_cost", sa.Double(), nullable=True),
        sa.Column("median_cost", sa.Double(), nullable=True),
        sa.Column("n_diverged", sa.Integer(), nullable=False),
        sa.Column("best_gains", sa.JSON(), nullable=False),
        sa.Column("elapsed_s", sa.Double(), nullable=False),
        sa.Column("created_at", UTCDateTime(), nullable=False),
        sa.Column("objective_value", sa.Double(), nullable=objective_value_nullable),
        sa.Column("validation_cost", sa.Double(), nullable=True),
        sa.Column("front_size", sa.Integer(), nullable=True),
        sa.Column("hypervolume", sa.Double(), nullable=True),
        sa.Column("best_effort", sa.Double(), nullable=True),
        sa.ForeignKeyConstraint(["job_id"], ["jobs.id"], name="fk_generations_job_id_jobs", ondelete="CASCADE"),
        sa.PrimaryKeyConstraint("job_id", "generation", name="pk_generations"),
    )


def upgrade() -> None:
    # added nullable, filled, then made NOT NULL (SQLite rebuilds the table for that last step)
    op.add_column("generations", sa.Column("objective_value", sa.Double(), nullable=True))
    op.add_column("generations", sa.Column("validation_cost", sa.Double(), nullable=True))
    op.add_column("generations", sa.Column("front_size", sa.Integer(), nullable=True))
    op.add_column("generations", sa.Column("hypervolume", sa.Double(), nullable=True))
    op.add_column("generations", sa.Column("best_effort", sa.Double(), nullable=True))
    op.execute("UPDATE generations SET objective_value = best_cost")
    with op.batch_alter_table("generations", copy_from=_generations(True)) as batch:
        batch.alter_column("objective_value", existing_type=sa.Double(), nullable=False)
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
    with op.batch_alter_table("generations", copy_from=_generations(False)) as batch:
        for name in ("objective_value", *_NEW_COLUMNS):
            batch.drop_column(name)
