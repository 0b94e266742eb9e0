"""Counters of a job's store faults and lost leases; on PostgreSQL, a notification when a job is queued.

Until 0002, `attempts - releases` counted every claim that did not end cleanly, so a store outage
cost an attempt like a dead worker. `store_faults` counts the claims a store fault interrupted
(the job resumed from its checkpoint; they are not bounded) and `lost_leases` the claims whose
lease expired (their worker died; bounded by HEXAROT_MAX_ATTEMPTS). Existing jobs get the lost
leases the old counters imply: every claim neither released nor the job's current or last one.

On PostgreSQL a trigger sends `NOTIFY hexarot_jobs` (the payload: the job's id) whenever a job
becomes queued, submitted or handed back, so that idle workers listening there claim it at once.

Revision ID: 0004
Revises: 0003
Create Date: 2026-12-15
"""

from __future__ import annotations

import sqlalchemy as sa
from alembic import context, op

revision = "0004"
down_revision = "0003"
branch_labels = None
depends_on = None

# the channel `workers.runtime.wakeup` listens on; spelled here too, as a migration must not change with the code
_CHANNEL = "hexarot_jobs"


def upgrade() -> None:
    # ADD COLUMN with a constant default: no copy of `jobs`, on SQLite either
    op.add_column("jobs", sa.Column("store_faults", sa.Integer(), server_default="0", nullable=False))
    op.add_column("jobs", sa.Column("lost_leases", sa.Integer(), server_default="0", nullable=False))
    lost = "attempts - releases - CASE WHEN status = 'queued' THEN 0 ELSE 1 END"
    op.execute(f"UPDATE jobs SET lost_leases = {lost} WHERE {lost} > 0")
    if context.get_context().dialect.name == "postgresql":
        op.execute(
            f"""
            CREATE FUNCTION hexarot_notify_job_queued() RETURNS trigger LANGUAGE plpgsql AS $$
            BEGIN
                PERFORM pg_notify('{_CHANNEL}', NEW.id::text);
                RETURN NULL;
            END $$
            """
        )
        op.execute(
            """
            CREATE TRIGGER jobs_notify_queued AFTER INSERT OR UPDATE OF status ON jobs
            FOR EACH ROW WHEN (NEW.status = 'queued') EXECUTE FUNCTION hexarot_notify_job_queued()
            """
        )


def downgrade() -> None:
    if context.get_context().dialect.name == "postgresql":
        op.execute("DROP TRIGGER IF EXISTS jobs_notify_queued ON jobs")
        op.execute("DROP FUNCTION IF EXISTS hexarot_notify_job_queued()")
    with op.batch_alter_table("jobs") as batch:
        batch.drop_column("lost_leases")
        batch.drop_column("store_faults")
