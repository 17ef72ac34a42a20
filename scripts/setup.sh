#!/usr/bin/env bash
# Installs every build and test dependency of demd from Debian packages.
# Idempotent and non-interactive: packages already present are skipped quickly.
set -euo pipefail
PKGS=(build-essential cmake pkg-config
      libeigen3-dev libcpp-httplib-dev nlohmann-json3-dev libhdf5-dev
      libgtest-dev libgmock-dev libsqlite3-dev
      curl python3 python3-numpy python3-matplotlib python3-h5py
      python3-setuptools python3-pip python3-requests python3-pandas python3-xarray python3-tqdm
      python3-pytest python3-jsonschema
      slurmctld slurmd slurm-client munge)   # the Slurm executor's test cluster (tests/slurm/)
# Web tests need a real browser (Debian chromium) and node.
if [ "${DEMD_SKIP_BROWSER:-0}" != "1" ]; then
  PKGS+=(chromium)
  command -v node >/dev/null 2>&1 || PKGS+=(nodejs)
  command -v npm >/dev/null 2>&1 || PKGS+=(npm)
fi

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
SUDO=""; [ "$(id -u)" -ne 0 ] && SUDO="sudo"
if ((${#missing[@]})); then
  echo "setup: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  $SUDO apt-get update -q
  $SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
else
  echo "setup: all Debian packages present" >&2
fi

# Browser test driver (playwright-core, no bundled browser download) from npm.
here="$(cd "$(dirname "$0")/.." && pwd)"
if [ "${DEMD_SKIP_BROWSER:-0}" != "1" ] && [ -f "$here/tests/web/package.json" ]; then
  if [ ! -d "$here/tests/web/node_modules/playwright-core" ]; then
    (cd "$here/tests/web" && npm install --no-audit --no-fund --silent)
  fi
fi
