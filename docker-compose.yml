# The service, a scalable pool of workers and PostgreSQL:
#
#   docker compose up --build --scale worker=4
#   HEXAROT_URL=http://127.0.0.1:8000 hexarot-tune submit --wait
#
# The API runs without a token (HEXAROT_ALLOW_NO_TOKEN=1 declares the compose network trusted),
# so its port is published on 127.0.0.1 only. Set HEXAROT_API_TOKEN in the api's environment
# (and in the client's) before publishing it anywhere else.

x-hexarot: &hexarot
  build: .
  image: hexarot-tune:latest
  environment: &hexarot-env
    HEXAROT_DATABASE_URL: postgresql+psycopg://hexarot:hexarot@postgres:5432/hexarot
    HEXAROT_LOG_LEVEL: INFO
  restart: unless-stopped

services:
  postgres:
    image: postgres:16
    environment:
      POSTGRES_USER: hexarot
      POSTGRES_PASSWORD: hexarot
      POSTGRES_DB: hexarot
    volumes:
      - pgdata:/var/lib/postgresql/data
    healthcheck:
      test: ["CMD-SHELL", "pg_isready -U hexarot -d hexarot"]
      interval: 2s
      timeout: 3s
      retries: 30
    restart: unless-stopped

  # applies the job store's migrations once, before the api and the workers start
  migrate:
    <<: *hexarot
    command: ["hexarot-tune", "db", "upgrade"]
    restart: "no"
    depends_on:
      postgres:
        condition: service_healthy

  api:
    <<: *hexarot
    command: ["hexarot-tune", "serve", "--host", "0.0.0.0", "--port", "8000"]
    environment:
      <<: *hexarot-env
      HEXAROT_ALLOW_NO_TOKEN: "1"
    ports:
      - "127.0.0.1:8000:8000"
    depends_on:
      migrate:
        condition: service_completed_successfully
    healthcheck:
      test: ["CMD", "python", "-c", "import urllib.request; urllib.request.urlopen('http://127.0.0.1:8000/healthz', timeout=3)"]
      interval: 5s
      timeout: 5s
      retries: 12
      start_period: 10s

  # scalable: `docker compose up --scale worker=N`; no name and no port, so N copies can run
  worker:
    <<: *hexarot
    command: ["hexarot-tune", "worker"]
    depends_on:
      migrate:
        condition: service_completed_successfully
    # SIGTERM: the worker finishes its generation, hands the job back and exits; give it time
    stop_grace_period: 2m
    healthcheck:
      # the worker has no port: healthy while its store answers
      test: ["CMD", "python", "-c", "from workers.store.migrate import check_schema; from workers.store.database import Store; check_schema(Store.from_settings())"]
      interval: 30s
      timeout: 10s
      retries: 3
      start_period: 20s

volumes:
  pgdata:
