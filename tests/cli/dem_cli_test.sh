#!/bin/sh
# dem_cli_test.sh DEM_BIN: the local subcommands of the dem CLI, as a user calls them.
# Prints one line per check and a closing "N passed, N failed" line; exits 1 on any failure.
dem="$1"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
export DEMD_CACHE_DIR="$tmp/cache"  # the settled-packing cache of this test, not the user's
pass=0; fail=0
check() {  # description, command...
  d="$1"; shift
  if "$@"; then echo "ok - $d"; pass=$((pass + 1)); else echo "not ok - $d"; fail=$((fail + 1)); fi
}
"$dem" scene earth_pressure > "$tmp/default.json"
check "dem scene prints the complete default job" grep -q '"d50": 0.005' "$tmp/default.json"
check "the default job validates" "$dem" validate "$tmp/default.json"
echo '{"scene":"earth_pressure","params":{"d50":-1,"bogus":2}}' > "$tmp/bad.json"
"$dem" run "$tmp/bad.json" --out "$tmp/o1" > /dev/null 2> "$tmp/bad.err"; rc=$?
check "an invalid job exits 2" test "$rc" -eq 2
check "... naming each field" grep -q "/params/d50: must be in" "$tmp/bad.err"
check "... including unknown ones" grep -q "/params/bogus: unknown field" "$tmp/bad.err"
printf '{"scene":' > "$tmp/trunc.json"
"$dem" run "$tmp/trunc.json" --out "$tmp/o2" > /dev/null 2> "$tmp/trunc.err"; rc=$?
check "truncated JSON exits 2" test "$rc" -eq 2
check "... saying where it is not valid" grep -q "not valid JSON" "$tmp/trunc.err"
"$dem" run "$tmp/missing.json" --out "$tmp/o3" > /dev/null 2>&1; rc=$?
check "a missing file exits 2" test "$rc" -eq 2
"$dem" scene nope > /dev/null 2>&1; rc=$?
check "an unknown scene exits 2" test "$rc" -eq 2
echo '{"scene":"box_settle","params":{"count":60,"box":[0.02,0.04,0.02],"duration":0.01}}' > "$tmp/box.json"
"$dem" run "$tmp/box.json" --out "$tmp/box" --threads 1 > "$tmp/box.out" 2> "$tmp/box.err"; rc=$?
check "a small job runs and exits 0" test "$rc" -eq 0
for key in steps particles wall_s particle_steps_per_s; do
  check "the stdout line has $key" grep -q "\"$key\"" "$tmp/box.out"
done
check "the progress bar went to stderr" grep -q "%" "$tmp/box.err"
GOMP_SPINCOUNT=7 "$dem" run "$tmp/box.json" --out "$tmp/box7" --threads 1 --quiet > "$tmp/box7.out" 2>&1
check "the summary records the OpenMP wait settings it ran with" grep -q '"GOMP_SPINCOUNT":"7"' "$tmp/box7.out"
check "... null where unset" grep -q '"OMP_WAIT_POLICY":null' "$tmp/box7.out"
check "the result file was written" test -s "$tmp/box/result.h5"
# Ctrl-C keeps a checkpoint; --resume continues from it to the end
echo '{"scene":"box_settle","params":{"count":200,"box":[0.03,0.06,0.03],"duration":1.0}}' > "$tmp/long.json"
"$dem" run "$tmp/long.json" --out "$tmp/long" --threads 1 --quiet > /dev/null 2> "$tmp/long.err" &
pid=$!
sleep 1
kill -INT "$pid"
wait "$pid"; rc=$?
check "an interrupted run exits 1" test "$rc" -eq 1
check "... keeps its checkpoint" test -s "$tmp/long/checkpoint.bin"
check "... and says how to continue" grep -q -- "--resume" "$tmp/long.err"
"$dem" run "$tmp/long.json" --out "$tmp/long" --threads 1 --quiet --resume > "$tmp/long.out" 2>&1; rc=$?
check "--resume finishes the run" test "$rc" -eq 0
check "... from the checkpoint" grep -q '"resumed":true' "$tmp/long.out"
# a second job of the same settling starts from the first one's settled packing
ep='{"scene":"earth_pressure","params":{"d50":0.01,"count":150,"length":0.15,"height":0.1,"u_over_h_end":0.005,"settle_max_time":1.0,"wall_velocity":VEL},"output":{"frames_at":[],"frame_every":0}}'
echo "$ep" | sed 's/VEL/0.2/' > "$tmp/ep1.json"
echo "$ep" | sed 's/VEL/0.1/' > "$tmp/ep2.json"
"$dem" run "$tmp/ep1.json" --out "$tmp/ep1" --threads 1 --quiet > "$tmp/ep1.out" 2> "$tmp/ep1.err"; rc=$?
check "an earth-pressure run stores its settled packing" grep -q '"stored":true' "$tmp/ep1.out"
"$dem" run "$tmp/ep2.json" --out "$tmp/ep2" --threads 1 --quiet > "$tmp/ep2.out" 2> "$tmp/ep2.err"; rc=$?
check "... which the next run of the same settling reuses" grep -q '"reused":true' "$tmp/ep2.out"
check "... saying so, and from which run" grep -q "settled packing of $tmp/ep1 is reused" "$tmp/ep2.err"
"$dem" run "$tmp/ep2.json" --out "$tmp/ep3" --threads 1 --quiet --no-cache > "$tmp/ep3.out" 2>&1; rc=$?
check "--no-cache settles again" grep -q '"cache":"off"' "$tmp/ep3.out"
# an element test prints its summary's element_test block, and its progress the axial strain
echo '{"scene":"triaxial","params":{"count":150,"axial_strain_end":0.02},"output":{"frames_at":[],"frame_every":0}}' > "$tmp/tri.json"
"$dem" run "$tmp/tri.json" --out "$tmp/tri" --threads 1 > "$tmp/tri.out" 2> "$tmp/tri.err"; rc=$?
check "a triaxial run exits 0" test "$rc" -eq 0
check "... its summary has the element_test block" grep -q '"element_test":{.*"phi_peak_deg"' "$tmp/tri.out"
check "... and its progress the axial strain" grep -q "eps_a" "$tmp/tri.err"
echo '{"scene":"biaxial","params":{"compaction_max_time":0.001},"output":{"frames_at":[],"frame_every":0}}' > "$tmp/bi.json"
"$dem" run "$tmp/bi.json" --out "$tmp/bi" --threads 1 --quiet > "$tmp/bi.out" 2> "$tmp/bi.err"; rc=$?
check "a compaction that cannot end fails the run" test "$rc" -eq 1
check "... saying why" grep -q "compaction did not reach" "$tmp/bi.err"
echo "$pass passed, $fail failed"
test "$fail" -eq 0
