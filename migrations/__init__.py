"""Alembic migrations of the job store (`workers.models`): env.py and versions/.

A package so that an installed hexarot-tune carries them; `workers.migrate` runs them
(`hexarot-tune db upgrade`), and the worker applies them when it starts.
"""
