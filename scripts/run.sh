#!/usr/bin/env bash
# Installs, builds, starts the daemon (demd, with its embedded SQLite store in ./data), submits
# the seed job (the paper's passive earth-pressure scene, d50 = 5 mm) and follows it.
# The web console is at the printed address. Ctrl-C stops the daemon cleanly.
#   DEMD_LISTEN=127.0.0.1:8080  DEMD_DATA=./data  scripts/run.sh
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
cd "$here"
DEMD_SKIP_BROWSER=${DEMD_SKIP_BROWSER:-1} bash scripts/setup.sh
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release > /dev/null
cmake --build build -j"$(nproc 2>/dev/null || echo 2)" --target demd dem

listen=${DEMD_LISTEN:-127.0.0.1:8080}
data=${DEMD_DATA:-$here/data}
mkdir -p "$data"
./build/server/demd --listen "$listen" --data "$data" --web "$here/web" &
pid=$!
trap 'kill -TERM $pid 2>/dev/null; wait $pid 2>/dev/null; exit 0' INT TERM
export DEMD_URL="http://$listen"
for _ in $(seq 1 50); do
  curl -fsS "$DEMD_URL/api/v1/health" > /dev/null 2>&1 && break
  sleep 0.2
done
./build/server/dem scene earth_pressure > "$data/seed_job.json"
id=$(./build/server/dem submit "$data/seed_job.json")
echo "demd: web console at $DEMD_URL/  (job $id; results in $data/jobs/$id/)"
./build/server/dem watch "$id" || true
echo "demd: the seed job has ended; the daemon keeps serving at $DEMD_URL/ (Ctrl-C to stop)"
wait $pid
