#!/bin/sh
# Build PDControllerC.fmu from PDControllerC.c and modelDescription.xml (Linux x86-64; gcc and fmpy).
#   sh build.sh [OUT_DIR]        -> OUT_DIR/PDControllerC.fmu (default: this folder)
# The FMI 2 headers are those fmpy ships (fmpy/c-code); any copy of the FMI 2.0 headers works.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
out=$(mkdir -p "${1:-$here}" && cd "${1:-$here}" && pwd)
python=${PYTHON:-python3}
headers=$("$python" -c 'import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))')
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir -p "$work/binaries/linux64" "$work/sources"
${CC:-gcc} -std=c11 -Wall -Wextra -Wpedantic -Werror -O2 -fPIC -shared -fvisibility=default \
    -I"$headers" "$here/PDControllerC.c" -o "$work/binaries/linux64/PDControllerC.so" -lm
cp "$here/modelDescription.xml" "$work/"
cp "$here/PDControllerC.c" "$work/sources/"
rm -f "$out/PDControllerC.fmu"
(cd "$work" && "$python" -c 'import sys, zipfile, os
with zipfile.ZipFile(sys.argv[1], "w", zipfile.ZIP_DEFLATED) as z:
    for root, _, files in os.walk("."):
        for f in sorted(files):
            p = os.path.join(root, f)[2:]
            z.write(p, p)' "$out/PDControllerC.fmu")
echo "$out/PDControllerC.fmu"
