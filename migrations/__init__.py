"""Alembic migrations of the job store (`workers.store.models`): env.py and versions/.

A package so that an installed hexarot-tune carries them; `workers.store.migrate` runs them
(`hexarot-tune db upgrade`), and the worker applies them when it starts.
"""
