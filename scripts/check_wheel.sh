#!/usr/bin/env bash
# The package as a user gets it: build the sdist and wheel (python -m build), install the wheel
# into a fresh venv, and in an empty folder run `ikopt --version`, `ikopt run quickstart`,
# `ikopt examples`, copy an example out and run it; copying it again must be refused (exit 2)
# with the copy left as it was. The wheel must hold every file of ikopt/data (the shipped
# problems, configs and examples) and the LICENSE.
#
# Run from anywhere, with `build` installed (the dev extra): scripts/check_wheel.sh
# The fresh venv takes its dependencies from pip's cache or index as usual.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
start=$SECONDS

python -m build --outdir "$work/dist" "$root" >"$work/build.log" 2>&1 || {
    cat "$work/build.log"; exit 1; }
wheel=$(ls "$work"/dist/ikopt-*.whl)
echo "built $(basename "$wheel") in $((SECONDS - start)) s"

# every file of ikopt/data and the licence are in the wheel
python - "$wheel" "$root" <<'PY'
import sys, zipfile
from pathlib import Path
wheel, root = sys.argv[1], Path(sys.argv[2])
names = set(zipfile.ZipFile(wheel).namelist())
data = root / "ikopt" / "data"
expected = {f"ikopt/data/{p.relative_to(data).as_posix()}" for p in data.rglob("*")
            if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"}
missing = sorted(expected - names)
if missing:
    sys.exit(f"the wheel lacks {len(missing)} shipped files, e.g. {missing[:5]}")
if not any(n.endswith(".dist-info/licenses/LICENSE") for n in names):
    sys.exit("the wheel lacks the LICENSE")
print(f"the wheel holds all {len(expected)} shipped files and the LICENSE")
PY

python -m venv "$work/venv"
"$work/venv/bin/pip" install -q "$wheel"
echo "installed into a fresh venv at $((SECONDS - start)) s"

mkdir "$work/empty"
cd "$work/empty"
export PATH="$work/venv/bin:$PATH"
unset PYTHONPATH
ikopt --version
ikopt run quickstart
test -f results/quickstart/result.json
ikopt examples >/dev/null
ikopt examples copy planar_local .
python planar_local.py
echo "# edited by the user" >>planar_local.py
before=$(sha256sum planar_local.py)
status=0
ikopt examples copy planar_local . 2>"$work/refused.txt" || status=$?
if [ "$status" -ne 2 ]; then
    echo "copying onto an existing file gave exit $status, not 2"; exit 1
fi
test "$(sha256sum planar_local.py)" = "$before"
cat "$work/refused.txt"
echo "wheel check passed in $((SECONDS - start)) s"
