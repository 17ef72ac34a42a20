#!/usr/bin/env bash
# Load figure of the daemon: requests/s and latency percentiles of GET /api/v1/jobs/{id} while
# two jobs run and 50 event streams are open. Needs wrk (Debian package `wrk`).
#   bench/load_test.sh [seconds]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
command -v wrk > /dev/null || { echo "load_test: install wrk (apt-get install wrk)" >&2; exit 1; }
cmake --build build -j2 --target demd dem > /dev/null
port=$((20000 + RANDOM % 20000))
data=$(mktemp -d)
build/server/demd --listen 127.0.0.1:$port --data "$data" --workers 2 --threads-per-job 1 2> "$data/demd.log" &
pid=$!
trap 'kill $(jobs -p) 2>/dev/null; kill -TERM $pid 2>/dev/null; wait 2>/dev/null; rm -rf "$data"' EXIT
export DEMD_URL=http://127.0.0.1:$port
for _ in $(seq 1 50); do curl -fsS "$DEMD_URL/api/v1/health" > /dev/null 2>&1 && break; sleep 0.2; done
echo '{"scene": "earth_pressure"}' > "$data/job.json"
a=$(build/server/dem submit "$data/job.json")
b=$(build/server/dem submit "$data/job.json")
for _ in $(seq 1 50); do curl -sN "$DEMD_URL/api/v1/events" > /dev/null 2>&1 & done
sleep 2
echo "load_test: jobs $a $b running, 50 event streams open; wrk on GET /api/v1/jobs/$a" >&2
wrk -t2 -c20 -d"${1:-15}"s --latency "$DEMD_URL/api/v1/jobs/$a"
curl -s "$DEMD_URL/api/v1/jobs/$a" | head -c 300; echo
