#!/usr/bin/env bash
# The wheel as a Python user without Rust meets it: a fresh virtual environment, a PATH with no
# cargo or rustc on it, `pip install` of the wheel (binaries only, so that nothing can be built
# from source), then the README's Python example run as written from the repository's root.
# Usage: scripts/wheel-test.sh WHEEL (from `cargo xtask wheel`).
set -euo pipefail
cd "$(dirname "$0")/.."
wheel=$(cd "$(dirname "${1:?usage: scripts/wheel-test.sh WHEEL}")" && pwd)/$(basename "$1")
venv=target/wheel-test-venv
rm -rf "$venv"
python3 -m venv "$venv"
venv=$(cd "$venv" && pwd)
bare_path="$venv/bin:/usr/bin:/bin"
for tool in cargo rustc; do
  if PATH="$bare_path" command -v "$tool" >/dev/null; then
    echo "$tool is on $bare_path: this is not a machine without Rust" >&2
    exit 1
  fi
done
PATH="$bare_path" pip --disable-pip-version-check install --quiet --only-binary=:all: "$wheel"
example=target/wheel-test-example.py
"$venv/bin/python" - "$example" <<'PY'
import re, sys
text = open("README.md").read()
section = text[text.index("## Python\n"):]
section = section[: section.index("\n## ", 1)]
(code,) = re.findall(r"```python\n(.*?)```", section, re.S)
open(sys.argv[1], "w").write(code)
PY
out=$(PATH="$bare_path" PYTHONPATH= "$venv/bin/python" "$example")
echo "$out"
# 20 frames of int32 labels whose consistency is that of the command, and the embedding's shape.
echo "$out" | head -1 | grep -Eq '^20 int32 0\.9[89]'
echo "$out" | tail -1 | grep -q '^(2597, 3)'
echo "the wheel installs and runs the README's example with no Rust toolchain on the PATH"
