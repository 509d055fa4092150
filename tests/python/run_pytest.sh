#!/usr/bin/env bash
# Runs one file of the Python tests: run_pytest.sh PYTHON MODULE_DIR CLIMBSIM
# TEST_FILE. pytest's exit code 5 (no test collected) is a failure here: a
# test file whose tests all vanished must not pass.
set -uo pipefail
python="$1" module_dir="$2" climbsim="$3" file="$4"
cd "$(dirname "${BASH_SOURCE[0]}")"
PYTHONPATH="$module_dir${PYTHONPATH:+:$PYTHONPATH}" CLIMBSIM="$climbsim" \
  "$python" -m pytest -q -p no:cacheprovider "$file"
rc=$?
if [ "$rc" -eq 5 ]; then
  echo "run_pytest.sh: pytest collected no tests from $file" >&2
  exit 1
fi
exit "$rc"
