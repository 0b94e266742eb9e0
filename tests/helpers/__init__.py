"""What the tests share besides fixtures, each module for one kind of test.

`plant` (the sim tests' gains and poses), `jobs` (small specs, the queue settings, waiting, logs),
`service` (the app in this process and a worker for it), `fake_service` (the CLI's fake REST
service), `processes` (starting and stopping `hexarot-tune` processes), `stack` (a real service
and worker for the end-to-end tests), `faults` (a throwaway PostgreSQL server and the checks of a
job that rode out a fault), `recorded` (numbers recorded on another machine, compared to 1e-9).

Tests import these modules; a conftest holds fixtures only and is never imported (pytest loads it
itself, and importing it again as a module would make a second copy of everything in it).
"""
