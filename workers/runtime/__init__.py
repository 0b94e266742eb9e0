"""The worker runtime: the leased queue, the worker that runs claimed jobs, and its processes.

Owns the queue's fenced writes (`queue`: claim, renew, record a generation, finish, release), the
`Worker` (`worker`: claims, heartbeats, runs a `Tuner`, hands back on a fault or SIGTERM), the
generation writer that stores a generation while the next one simulates (`writer`), the idle
worker's wake-up (`wakeup`: PostgreSQL's LISTEN, SQLite's cheap look) and the pool of worker
processes (`process`).

May import: everything of `workers` below it (`spec`, `tuning`, `store`, `errors`, `settings`).
Above it only the package's table of names (`workers.Worker`); the command line's `worker` starts
it (`process.run_pool`).
"""
