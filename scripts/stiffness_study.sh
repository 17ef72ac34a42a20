#!/usr/bin/env bash
# Does the contact stiffness set how fast K is mobilised? The default d50 = 5 mm job (seed 1)
# with the paper's E_c = 0.3 GPa and with contacts 10 and 100 times softer, two jobs at a time on
# one thread each; prints the shape of each K curve (scripts/k_curve.py).
#   scripts/stiffness_study.sh      (3 jobs: under a minute; finished runs in out/stiffness/ are reused)
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem > /dev/null
out=${DEMD_STIFFNESS_OUT:-out/stiffness}
mkdir -p "$out"
run() {  # name, E_c [Pa]; reused when its summary exists for the same job
  local job="{\"scene\": \"earth_pressure\", \"params\": {\"material\": {\"E_c\": $2}}}"
  if [ -s "$out/$1/summary.json" ] && [ "$(cat "$out/$1.json" 2>/dev/null)" = "$job" ]; then return 0; fi
  echo "$job" > "$out/$1.json"
  rm -rf "${out:?}/$1"
  build/server/dem run "$out/$1.json" --out "$out/$1" --threads 1 --quiet > /dev/null
}
run E_0.3GPa 0.3e9 &
run E_0.03GPa 0.03e9 &
wait
run E_0.003GPa 0.003e9
/usr/bin/python3 scripts/k_curve.py --params E_c \
  E_0.3GPa="$out/E_0.3GPa" E_0.03GPa="$out/E_0.03GPa" E_0.003GPa="$out/E_0.003GPa"
