#!/usr/bin/env bash
# Every test: the Rust workspace; the Slurm job array of examples/slurm on a local cluster; the
# Python package, built as a wheel, installed into a fresh virtual environment and tested there
# against the command line (python/tests); the browser app, built (scripts/web.sh) and driven
# in headless Chromium against the command line (web/test/e2e.mjs).
set -euo pipefail
cd "$(dirname "$0")/.."

cargo test --workspace

cargo build --release -p vibrobot-cli
venv=target/py-test-venv
rm -rf "$venv" target/wheels
python3 -m venv "$venv"
"$venv/bin/python" -m pip install -q --disable-pip-version-check -r python/requirements-test.txt
(cd python && "../$venv/bin/maturin" build --release --quiet -o ../target/wheels)
"$venv/bin/python" -m pip install -q --disable-pip-version-check target/wheels/vibrobot-*.whl
# The Slurm job array on a single-node cluster on loopback, where Slurm is installed (.ci/run
# installs it).
if command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v munged >/dev/null; then
    bash scripts/slurm-test.sh target/release/vibrobot
else
    echo "slurm: not installed (apt-get install slurmctld slurmd slurm-client munge): job-array test skipped"
fi

VIBROBOT_CLI="$PWD/target/release/vibrobot" \
    "$venv/bin/python" -m pytest -p no:cacheprovider -q python/tests

# The browser app in Debian's Chromium, where it is installed (.ci/run installs it); the page
# is built either way, so its build is tested everywhere.
bash scripts/web.sh
if command -v chromium >/dev/null; then
    (cd web && VIBROBOT_CLI="$PWD/../target/release/vibrobot" npm test)
else
    echo "web: chromium not installed (apt-get install chromium): browser test skipped"
fi
