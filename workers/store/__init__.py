"""The job store: the tables, their migrations and the reads and writes of jobs and workers.

Owns the SQLAlchemy models (`models`), the `Store` and the jobs' reads and writes (`database`),
the engines per backend (`connections`: SQLite's pragmas, PostgreSQL's pool), the classification
of store faults (`faults`), the Alembic migrations' runner (`migrate`, over the `migrations`
scripts) and the workers seen (`registry`).

May import: `workers.spec` (a stored job is a spec and its records), `workers.errors`,
`workers.settings`, SQLAlchemy and Alembic. Not `workers.tuning`: the store never simulates.
"""
