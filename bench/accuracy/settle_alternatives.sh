#!/usr/bin/env bash
# settle_alternatives.sh D50_MM SEEDS VARIANT...: what the settling of the earth-pressure scene
# costs and what packing it gives, for alternatives to its standard settings.
# Each run is `dem run` of the seed scene stopped right after the settling (u_over_h_end 1e-4,
# no frames, no cache), one engine thread, one run at a time. A VARIANT is a name below or
# NAME=JSON, the JSON merged into the job's "params" over the standard settling's three fields:
#   standard    deposition at 10 g, gravity back to 1 g at once, grains generated at 40% area
#   g30         deposition at 30 g (settle_gravity_factor)
#   release     gravity back to 1 g over 10 ms (settle_release_time)
#   dense_start grains generated at 55% area (generation_area_fraction)
#   g30_release g30 and release
#   quick       all three (what the d50_1mm preset sets)
# Prints, per run, the settling's steps (deposition / the rest), its simulated and wall time and
# the packing's statistics: e0 (3D, the layer's void ratio), coordination (contacts per free
# grain, walls included), height [m] and the grains removed above h; then a table: per variant
# the median steps, the packing's means over the seeds and the mean difference to the first
# variant on the same seed with its 95% interval, beside the scatter between the seeds.
#   bench/accuracy/settle_alternatives.sh 5 1,2,3,4,5,6,7 standard g30 release dense_start g30_release quick
#   bench/accuracy/settle_alternatives.sh 1 1 standard quick    (about an hour on 2 cores)
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
d50="$1"; seeds="$2"; shift 2
dem="$here/build/server/dem"
[ -x "$dem" ] || { echo "build first: cmake --build build (no $dem)"; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
: > "$tmp/rows.jsonl"
for v in "$@"; do
  name="${v%%=*}"
  case "$v" in
    *=*) extra="${v#*=}" ;;
    standard) extra='{}' ;;
    g30) extra='{"settle_gravity_factor": 30}' ;;
    release) extra='{"settle_release_time": 0.01}' ;;
    dense_start) extra='{"generation_area_fraction": 0.55}' ;;
    g30_release) extra='{"settle_gravity_factor": 30, "settle_release_time": 0.01}' ;;
    quick) extra='{"settle_gravity_factor": 30, "settle_release_time": 0.01, "generation_area_fraction": 0.55}' ;;
    *) echo "unknown variant $v (a name of the list above, or NAME=JSON)"; exit 2 ;;
  esac
  for seed in ${seeds//,/ }; do
    /usr/bin/python3 - "$d50" "$seed" "$extra" > "$tmp/job.json" <<'PY'
import json, sys
params = {"preset": "d50_%smm" % sys.argv[1], "seed": int(sys.argv[2]), "u_over_h_end": 0.0001,
          "settle_gravity_factor": 10, "settle_release_time": 0, "generation_area_fraction": 0.40}
params.update(json.loads(sys.argv[3]))
print(json.dumps({"scene": "earth_pressure", "params": params,
                  "output": {"frames_at": [], "frame_every": 0}}))
PY
    "$dem" run "$tmp/job.json" --out "$tmp/run" --threads 1 --no-cache --quiet > "$tmp/sum.json"
    /usr/bin/python3 - "$tmp/sum.json" "$name" "$seed" >> "$tmp/rows.jsonl" <<'PY'
import json, sys
s = json.load(open(sys.argv[1])); st = s["settle"]
dep = next((x["steps"] for x in st.get("stages", []) if x["stage"] == "deposition"), 0)
print(json.dumps({"variant": sys.argv[2], "seed": int(sys.argv[3]), "steps": st["steps"],
                  "deposition_steps": dep, "time_s": st["time_s"], "wall_s": s["timing_s"]["settle"],
                  "e0": st["e0_3d"], "z": st["coordination"], "height": st["height_m"],
                  "removed": st["grains_removed_above_h"], "eq": st["reached_equilibrium"]}))
PY
    tail -1 "$tmp/rows.jsonl"
  done
done
/usr/bin/python3 - "$tmp/rows.jsonl" "$d50" <<'PY'
import json, math, statistics as st, sys
rows = [json.loads(l) for l in open(sys.argv[1])]
variants = list(dict.fromkeys(r["variant"] for r in rows))
base = {r["seed"]: r for r in rows if r["variant"] == variants[0]}
T95 = {1: 12.71, 2: 4.30, 3: 3.18, 4: 2.78, 5: 2.57, 6: 2.45, 7: 2.36, 8: 2.31, 9: 2.26}
def paired(rs, k):
    d = [r[k] - base[r["seed"]][k] for r in rs if r["seed"] in base]
    if len(d) < 2: return "%+.4f" % d[0] if d else "-"
    return "%+.4f +- %.4f" % (st.mean(d), T95.get(len(d) - 1, 2.0) * st.stdev(d) / math.sqrt(len(d)))
b = list(base.values())
print("\nd50 = %s mm, one thread, seeds %s. Steps: medians; the packing: the mean over the seeds, "
      "then the mean difference to %s on the same seed with its 95%% interval" % (
      sys.argv[2], ",".join(str(r["seed"]) for r in b), variants[0]))
if len(b) > 1:
    print("scatter between the seeds of %s (sd): e0 %.4f, coordination %.3f, height %.4f m" % (
        variants[0], st.stdev(r["e0"] for r in b), st.stdev(r["z"] for r in b), st.stdev(r["height"] for r in b)))
print("| variant | steps (deposition + rest) | steps / %s | wall [s] | e0 | difference | coordination | difference | height [m] | difference | removed | equilibrium |" % variants[0])
print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
for v in variants:
    rs = [r for r in rows if r["variant"] == v]
    med = lambda k: st.median(r[k] for r in rs)
    mean = lambda k: st.mean(r[k] for r in rs)
    rel = st.median(r["steps"] / base[r["seed"]]["steps"] for r in rs if r["seed"] in base)
    print("| %s | %d (%d + %d) | %.2f | %.0f | %.4f | %s | %.3f | %s | %.4f | %s | %d | %d of %d |" % (
        v, med("steps"), med("deposition_steps"), med("steps") - med("deposition_steps"), rel,
        med("wall_s"), mean("e0"), paired(rs, "e0"), mean("z"), paired(rs, "z"), mean("height"), paired(rs, "height"),
        med("removed"), sum(r["eq"] for r in rs), len(rs)))
print("machine: %d cores, %s" % (__import__("os").cpu_count(),
      open("/proc/cpuinfo").read().split("model name")[1].split("\n")[0].strip(": \t")))
PY
