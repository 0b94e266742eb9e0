#!/usr/bin/env bash
# The quickstart in one command: a virtual environment with the package, then the default tuning
# job end to end: the service and one worker as real processes on a fresh SQLite store, the
# client submits the job and watches it to completion, prints the best gains and the cost, and
# writes the convergence plot. Everything this script starts is stopped when it ends, fails or
# is interrupted (Ctrl-C).
#
#   bash scripts/quickstart.sh            # from the repository's root, with Python 3.11 or newer
#   PYTHON=python3.12 bash scripts/quickstart.sh
#
# Output goes to out/quickstart/: jobs.db (the store), serve.log, worker.log, convergence.png.
set -euo pipefail
cd "$(dirname "$0")/.."
root=$PWD
python=${PYTHON:-python3}
out="$root/out/quickstart"

step() { printf '\n==> %s\n' "$*"; }

if ! "$python" -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; then
    echo "quickstart: needs Python 3.11 or newer as '$python'; set PYTHON, e.g. PYTHON=python3.11" >&2
    exit 1
fi

step "virtual environment .venv and the package (pip install -e '.[test]')"
if [ ! -x .venv/bin/python ]; then
    "$python" -m venv .venv
fi
.venv/bin/python -m pip install --quiet --upgrade pip
.venv/bin/python -m pip install -qq -e '.[test]'   # -qq: no setuptools chatter; errors still show
cli=.venv/bin/hexarot-tune

# the simulation kernel's numba cache is one default place (NUMBA_CACHE_DIR if set, else
# $XDG_CACHE_HOME/hexarot-tune/numba) that the service, every worker and the tests share
mkdir -p "$out"
rm -f "$out"/jobs.db "$out"/jobs.db-wal "$out"/jobs.db-shm
export HEXAROT_DATABASE_URL="sqlite:///$out/jobs.db"
port=$(.venv/bin/python -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
export HEXAROT_URL="http://127.0.0.1:$port"

pids=()
stop_all() {
    local status=$?
    trap - EXIT INT TERM
    if [ ${#pids[@]} -gt 0 ]; then
        echo "==> stopping the service and the worker"
        kill -TERM "${pids[@]}" 2>/dev/null || true   # the worker finishes its generation, then exits
        wait "${pids[@]}" 2>/dev/null || true
    fi
    if [ "$status" -eq 130 ]; then
        echo "quickstart interrupted" >&2
    elif [ "$status" -ne 0 ]; then
        echo "quickstart failed (exit $status); logs: $out/serve.log, $out/worker.log" >&2
    fi
    exit "$status"
}
trap stop_all EXIT
trap 'exit 130' INT TERM

step "the simulation kernel (compiled once, then loaded from its cache by every process)"
.venv/bin/python -m sim.engines.warm

step "job store $out/jobs.db"
"$cli" db upgrade

step "the service on $HEXAROT_URL and one worker"
"$cli" serve --port "$port" >"$out/serve.log" 2>&1 &
serve_pid=$!
pids+=($serve_pid)
"$cli" worker >"$out/worker.log" 2>&1 &
pids+=($!)
# wait for the service to answer, but not for one that has already exited
until "$cli" health >/dev/null 2>&1; do
    if ! kill -0 "$serve_pid" 2>/dev/null; then
        echo "the service exited; the end of $out/serve.log:" >&2
        tail -n 20 "$out/serve.log" >&2
        exit 1
    fi
    sleep 0.2
done
"$cli" health

step "submitting the default job: model_based on the spiral, population 100, 20 generations"
job=$("$cli" submit --quiet)
"$cli" watch "$job"

step "result of job $job"
"$cli" result "$job" --toml "$out/gains.toml"

step "plot"
"$cli" plot "$job" --output "$out/convergence.png"

echo
echo "done: the convergence plot is $out/convergence.png, the tuned gains $out/gains.toml"
