# One image for the service and the workers: `hexarot-tune serve` or `hexarot-tune worker`.
FROM python:3.11-slim

ENV PYTHONDONTWRITEBYTECODE=1 \
    PYTHONUNBUFFERED=1 \
    PIP_NO_CACHE_DIR=1 \
    PIP_DISABLE_PIP_VERSION_CHECK=1 \
    NUMBA_CACHE_DIR=/var/cache/hexarot-tune/numba

WORKDIR /src
COPY pyproject.toml README.md LICENSE ./
COPY sim ./sim
COPY workers ./workers
COPY app ./app
COPY report ./report
COPY migrations ./migrations
RUN pip install . \
    && useradd --system --home-dir /var/lib/hexarot-tune --create-home hexarot \
    && mkdir -p "$NUMBA_CACHE_DIR" \
    # compile the simulation kernel into the image: containers start warm instead of compiling
    && python -c "import sim.engines.compiled as c; c.warm_up()" \
    && chown -R hexarot "$NUMBA_CACHE_DIR"

USER hexarot
WORKDIR /var/lib/hexarot-tune
EXPOSE 8000
CMD ["hexarot-tune", "serve", "--host", "0.0.0.0", "--port", "8000"]
