#!/usr/bin/env bash
# screenshots.sh: builds demd, starts it on a free loopback port with a temporary data folder,
# runs a small earth-pressure job through the web console in headless Chromium and saves
#   docs/img/jobs.png   the job list (live, while the job runs)
#   docs/img/job.png    the finished job (K and contacts against u/h, grains, heat maps)
#   docs/img/compare.png  it and a second job (cancelled, then retried) compared
# Needs /usr/bin/chromium and tests/web/node_modules (scripts/setup.sh installs both).
# Environment: BUILD_DIR (default build), OUT_DIR (default docs/img), DEMD_SCREENSHOT_JOB (JSON).
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${BUILD_DIR:-$root/build}"
out="${OUT_DIR:-$root/docs/img}"

[ -x /usr/bin/chromium ] || { echo "screenshots: no /usr/bin/chromium (apt-get install -y chromium)" >&2; exit 1; }
if [ ! -d "$root/tests/web/node_modules/playwright-core" ]; then
  (cd "$root/tests/web" && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm install --no-audit --no-fund --silent)
fi

cmake -S "$root" -B "$build" -DCMAKE_BUILD_TYPE=Release >/dev/null
cmake --build "$build" --target demd -j"$(nproc)"

data="$(mktemp -d)"
port="$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')"
"$build/server/demd" --listen "127.0.0.1:$port" --data "$data" --web "$root/web" --workers 2 \
  --threads-per-job 2 >"$data/demd.log" 2>&1 &
pid=$!
trap 'kill "$pid" 2>/dev/null; wait "$pid" 2>/dev/null; rm -rf "$data"' EXIT
for _ in $(seq 1 100); do
  curl -sf "http://127.0.0.1:$port/api/v1/health" >/dev/null && break
  kill -0 "$pid" 2>/dev/null || { cat "$data/demd.log" >&2; exit 1; }
  sleep 0.1
done

mkdir -p "$out"
(cd "$root/tests/web" && node screenshots.mjs "http://127.0.0.1:$port" "$out")
echo "screenshots: $out/jobs.png $out/job.png $out/compare.png"
