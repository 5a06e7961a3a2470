#!/usr/bin/env bash
# Every slow test (deselected by default: long studies, IBGKP and the local methods on every
# spatial problem, the shipped Panda config); extra arguments go to pytest (e.g. -k spatial).
set -euo pipefail
cd "$(dirname "$0")/.."
python -m pytest -q -p no:cacheprovider -o addopts="" -m slow "$@"
