#!/usr/bin/env bash
# The triaxial job (`dem scene triaxial`: compaction to sigma_3, then the shear to 15% axial
# strain, 1,000 grains, the general 3D step) run by another commit's engine (OLD) and by this
# tree's, in turns, ROUNDS times, on THREADS engine threads; prints each run's throughput (the
# summary's particle_steps_per_s), its compaction and shear times, and its peak friction angle
# (equal bits show the same trajectory), then the medians and the median ratio new / old; on
# two threads, before each round, the machine's own two-thread figure (bench/lib/two_cores.sh).
#   bench/triaxial_compare.sh OLD [ROUNDS] [THREADS]     e.g. bench/triaxial_compare.sh main 3 1
# OLD's `dem` is built in a git worktree /tmp/demd_commit_SHA (bench/lib/commit_build.sh), this
# tree's in build/. Both run this tree's default triaxial job with the lateral servo
# proportional only (servo_integral_steps 0, the servo of the first engine with the scene,
# f52e6bf); the fields an older engine's schema does not know (`dem validate`) are left out of
# its copy, so that both run the same test where the older engine has no newer feature:
#   bench/triaxial_compare.sh f52e6bf 3 1    the 3D step of e641569 (f52e6bf changed no step)
# SCENE=biaxial runs the biaxial job (the one-grain layer) the same way.
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
[ $# -ge 1 ] || { echo "usage: bench/triaxial_compare.sh OLD [ROUNDS] [THREADS]" >&2; exit 2; }
rounds=${2:-3}
threads=${3:-1}
source bench/lib/commit_build.sh
source bench/lib/two_cores.sh
commit_build "$1" dem
old=$commit_dir/build/server/dem
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j2 --target dem > /dev/null
work=$(mktemp -d /tmp/demd_triaxial_compare.XXXXXX)
build/server/dem scene "${SCENE:-triaxial}" | /usr/bin/python3 -c "
import json, sys
j = json.load(sys.stdin)
j['numerics']['threads'] = $threads
j['params']['servo_integral_steps'] = 0
json.dump(j, open('$work/job.json', 'w'))"
# OLD's copy: without the fields its schema reports as unknown (one JSON pointer per line)
/usr/bin/python3 - "$old" "$work" <<'PY'
import json, re, subprocess, sys
old, work = sys.argv[1], sys.argv[2]
j = json.load(open(work + '/job.json'))
for _ in range(20):
    json.dump(j, open(work + '/job_old.json', 'w'))
    r = subprocess.run([old, 'validate', work + '/job_old.json'], capture_output=True, text=True)
    unknown = re.findall(r'^\s*(/\S+): unknown field', r.stdout + r.stderr, re.M)
    if r.returncode == 0 or not unknown:
        break
    for ptr in unknown:
        keys = ptr.strip('/').split('/')
        node = j
        for k in keys[:-1]:
            node = node[k]
        node.pop(keys[-1], None)
        print('left out of the old engine\'s job:', ptr)
if r.returncode != 0:
    sys.exit('the old engine rejects the job: ' + r.stdout + r.stderr)
PY
out=$work/runs.csv
for r in $(seq "$rounds"); do
  [ "$threads" = 1 ] || echo "round $r: $(two_cores)"
  for v in old new; do
    b=$old; job=$work/job_old.json
    [ $v = new ] && { b=build/server/dem; job=$work/job.json; }
    rm -rf "$work/$v"
    "$b" run "$job" --out "$work/$v" > "$work/$v.json" 2> /dev/null
    /usr/bin/python3 -c "
import json
d = json.load(open('$work/$v.json'))
t = d['timing_s']
print('round $r $v: %.4g particle-steps/s, compaction %.2f s, shear %.2f s, phi_peak %r deg'
      % (d['particle_steps_per_s'], t['compact'], t['shear'], d['element_test']['phi_peak_deg']))
open('$out', 'a').write('$r,$v,$threads,%r\n' % d['particle_steps_per_s'])"
  done
done
echo "old = $1 ($(git rev-parse --short "$1")), new = this tree ($(git rev-parse --short HEAD)$(git diff --quiet HEAD -- core api || echo ', modified')); ${SCENE:-triaxial} job, $threads thread(s)"
/usr/bin/python3 bench/in_turns.py "$out" new old
rm -rf "$work"
