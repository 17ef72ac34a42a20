#!/usr/bin/env bash
# replica_study.sh [REPLICAS] [PRESET]: a study of REPLICAS packings (seeds 1..N) of the default
# earth-pressure scene at an accuracy preset, through a demd of 2 workers x 1 thread on a free
# loopback port (a temporary data folder, so every packing settles), and the group's error bar:
# the study's wall time, K_max and residual K (mean, sd over the packings) and their quasi-static
# estimates with 95% intervals (aggregates.groups[].K_error, docs/api.md).
#   bench/accuracy/replica_study.sh          4 replicas of the fast preset
set -euo pipefail
here="$(cd "$(dirname "$0")/../.." && pwd)"
n="${1:-4}"
preset="${2:-fast}"
demd="$here/build/server/demd"
[ -x "$demd" ] || { echo "build first: cmake --build build (no $demd)"; exit 2; }
data=$(mktemp -d)
port=$(/usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
"$demd" --listen "127.0.0.1:$port" --data "$data" --workers 2 --threads-per-job 1 > "$data/demd.log" 2>&1 &
pid=$!
trap 'kill "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; rm -rf "$data"' EXIT
/usr/bin/python3 - "$port" "$n" "$preset" <<'PY'
import json, sys, time, urllib.request
port, n, preset = sys.argv[1], int(sys.argv[2]), sys.argv[3]
base = "http://127.0.0.1:%s/api/v1" % port
for _ in range(100):
    try:
        urllib.request.urlopen(base + "/health"); break
    except OSError:
        time.sleep(0.1)
body = {"name": "%d x %s" % (n, preset), "replicas": n,
        "base": {"scene": "earth_pressure", "numerics": {"preset": preset}}}
req = urllib.request.Request(base + "/studies", json.dumps(body).encode(), {"Content-Type": "application/json"})
t0 = time.time()
sid = json.load(urllib.request.urlopen(req))["id"]
while json.load(urllib.request.urlopen(base + "/studies/%s?table=false" % sid))["state"] in ("queued", "running"):
    time.sleep(0.5)
wall = time.time() - t0
s = json.load(urllib.request.urlopen(base + "/studies/" + sid))
g = s["aggregates"]["groups"][0]
print("study %s: %s, %d members, %.1f s" % (sid, s["state"], len(s["members"]), wall))
for k in ("K_max", "K_residual"):
    e = (g["K_error"] or {}).get(k)
    of = (e or {}).get("of", k)  # K_max: the averaged one that K_error judges
    v = g["values"][of]
    line = "%-10s mean %.3f sd %.3f" % (of, v["mean"], v["sd"] or 0)
    if e:
        iv = e["interval_95"]
        line += " -> quasi-static %.2f [%.2f, %.2f] (bias %+.1f%%)" % (e["quasi_static_mean"], iv[0], iv[1], e["bias_pct"])
    print(line)
PY
