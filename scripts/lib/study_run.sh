# scripts/lib/study_run.sh: sourced by the study scripts (preparation, boundary, stiffness,
# layer) and by scripts/validation.sh, as `. "$(dirname "$0")/lib/study_run.sh"`.
# study_setup OUT: goes to the repository root, builds the dem CLI (Release) and makes the
# folder OUT for the runs; sets $out to it.
study_setup() {
  cd "$(dirname "${BASH_SOURCE[0]}")/../.."
  cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
  cmake --build build -j2 --target dem > /dev/null
  out=$1
  mkdir -p "$out"
}
# study_run OUT NAME JOB [THREADS]: runs the job JOB (JSON text) with the dem CLI into OUT/NAME,
# on THREADS engine threads (default 1), unless OUT/NAME already holds the result of the same job
# (OUT/NAME.json holds the job text). A job the stability guard stops is not an error of the
# study: its message is kept in OUT/NAME.err, which scripts/k_curve.py prints in its row.
study_run() {
  local out=$1 name=$2 job=$3 threads=${4:-1}
  if { [ -s "$out/$name/summary.json" ] || [ -s "$out/$name.err" ]; } &&
     [ "$(cat "$out/$name.json" 2>/dev/null)" = "$job" ]; then
    return 0
  fi
  echo "$job" > "$out/$name.json"
  rm -rf "${out:?}/$name" "$out/$name.err"
  build/server/dem run "$out/$name.json" --out "$out/$name" --threads "$threads" --quiet \
    > "$out/$name.sum" 2> "$out/$name.log" || mv "$out/$name.log" "$out/$name.err"
  rm -f "$out/$name.log"
}
