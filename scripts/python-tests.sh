#!/usr/bin/env bash
# The Python package's tests: a fresh virtual environment (VENV, default target/py-tests-venv),
# the wheel built and installed by `pip install crates/protseg-py` (maturin, as the README
# says), then pytest on crates/protseg-py/tests against the `protseg` command in
# PROTSEG_BIN (default: the workspace's debug build, made if missing). Needs Debian's chromium
# and chromedriver for the viewer test (.ci/run installs them).
set -euo pipefail
cd "$(dirname "$0")/.."
venv=${VENV:-target/py-tests-venv}
rm -rf "$venv"
python3 -m venv "$venv"
venv=$(cd "$venv" && pwd)
pip() { "$venv/bin/pip" --disable-pip-version-check "$@"; }
pip install --quiet -r scripts/requirements-python.txt -r scripts/requirements-sklearn.txt
pip install --quiet crates/protseg-py
if [ -z "${PROTSEG_BIN:-}" ]; then
  cargo build --quiet -p protseg
  export PROTSEG_BIN="$PWD/target/debug/protseg"
fi
# From the tests' folder, so that `import protseg` is the installed wheel, not the sources.
cd crates/protseg-py/tests
"$venv/bin/python" -m pytest -q -p no:cacheprovider "$@"
