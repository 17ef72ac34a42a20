#!/usr/bin/env bash
# Time of the study routes on a study of 1000 members (25 wall speeds x 40 seeds of a tiny
# earth_pressure job): POST /api/v1/studies, GET (members, table, aggregates), DELETE (cancel
# all), POST .../retry, DELETE again, each as curl's time_total against a demd with one worker.
#   bench/study_timing.sh
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
cmake --build build -j2 --target demd > /dev/null
port=$((20000 + RANDOM % 20000))
data=$(mktemp -d)
build/server/demd --listen 127.0.0.1:$port --data "$data/data" --workers 1 --threads-per-job 1 \
  --max-queue 2000 2> "$data/demd.log" &
pid=$!
trap 'kill -TERM $pid 2>/dev/null; wait 2>/dev/null; rm -rf "$data"' EXIT
api=http://127.0.0.1:$port/api/v1
for _ in $(seq 1 50); do curl -fsS "$api/health" > /dev/null 2>&1 && break; sleep 0.2; done
/usr/bin/python3 - "$data/study.json" <<'PY'
import json, sys
base = {"scene": "earth_pressure", "params": {"d50": 0.01, "count": 150, "length": 0.15,
        "height": 0.1, "u_over_h_end": 0.05, "settle_max_time": 1.0}}
speeds = [round(0.05 + 0.01 * i, 2) for i in range(25)]
json.dump({"name": "timing", "base": base, "grid": {"/params/wall_velocity": speeds},
           "replicas": 40}, open(sys.argv[1], "w"))
PY
t() { curl -s -o "$data/out.json" -w "%{http_code} %{time_total}" "$@"; }
echo "POST 1000 members:   $(t -H 'Content-Type: application/json' --data @"$data/study.json" "$api/studies") s"
id=$(/usr/bin/python3 -c "import json, sys; print(json.load(open(sys.argv[1]))['id'])" "$data/out.json")
echo "GET the study:       $(t "$api/studies/$id") s"
echo "DELETE (cancel all): $(t -X DELETE "$api/studies/$id") s"
echo "POST retry:          $(t -X POST -d '' "$api/studies/$id/retry") s"
echo "DELETE again:        $(t -X DELETE "$api/studies/$id") s"
