#!/bin/sh
# run_test.sh DEMD_BIN [OUT_DIR]: runs the browser test of web/ (console_test.mjs), or exits 77
# (skipped) when node, chromium or tests/web/node_modules (npm install; scripts/setup.sh) is missing.
here=$(cd "$(dirname "$0")" && pwd)
if ! command -v node >/dev/null 2>&1; then echo "SKIP: node is not installed"; exit 77; fi
if [ ! -x "${CHROMIUM:-/usr/bin/chromium}" ]; then echo "SKIP: no ${CHROMIUM:-/usr/bin/chromium} (apt-get install -y chromium)"; exit 77; fi
if [ ! -d "$here/node_modules/playwright-core" ]; then echo "SKIP: run 'npm install' in $here (scripts/setup.sh does)"; exit 77; fi
exec node "$here/console_test.mjs" "$@"
