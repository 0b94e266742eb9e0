"""The job language: what a job asks for and what it reports, as JSON contracts.

Owns the versioned job spec (`jobspec`: `JobSpec`, its canonical JSON and `spec_hash`), its parts
(`goals`, `algorithms`), its named JSON types (`types`) and their base (`base`), the lists a client
needs without pydantic (`names`), the records a job writes back (`records`: `Job`, `HistoryRow`,
`TuningResult`, …), the job states and their allowed moves (`states`) and the JSON of non-finite
numbers (`jsonable`).

May import: `workers.errors` and the numpy-free `sim.names`;
pydantic. Nothing else of `workers`, and no numpy: the command line's client commands and the
schema of the HTTP service read these modules, and neither pays for the plant.
"""
