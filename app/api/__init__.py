"""The hexarot-tune HTTP service: FastAPI over the `workers` library; it imports nothing of the CLI.

`main.create_app()` builds the app (a uvicorn factory: `uvicorn --factory app.api.main:create_app`)
and `main.run_server()` runs it; `routes/` holds one thin router per resource, `schemas` the
request and response bodies, `deps` the route dependencies, `errors` the error answers and
`settings` the service's settings on top of the workers'. The routes and shapes: docs/api.md.
"""
