# What .ci/run does, on a GitHub runner: a fresh venv, the test suite, and the reproduce check on
# SQLite and on the PostgreSQL of a service container (trust auth, database `test`, as the tests expect).
name: ci

on:
  push:
  pull_request:

jobs:
  test:
    runs-on: ubuntu-latest
    timeout-minutes: 30
    services:
      postgres:
        image: postgres:16
        env:
          POSTGRES_HOST_AUTH_METHOD: trust
          POSTGRES_DB: test
        ports:
          - 5432:5432
        options: >-
          --health-cmd "pg_isready -U postgres -d test"
          --health-interval 2s
          --health-timeout 3s
          --health-retries 30
    env:
      HEXAROT_TEST_POSTGRES_URL: postgresql+psycopg://postgres@127.0.0.1:5432/test
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: lint
        run: pipx run ruff==0.17.7 check .
      - name: docker compose config
        run: docker compose config --quiet
      - name: .ci/run (install, tests, reproduce check)
        run: bash .ci/run
