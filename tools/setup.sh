# Shared set-up of tools/demo and tools/test (sourced, not run): installs the Debian
# packages pm2d needs when they are missing (apt-get, when root), then configures and builds
# (Release) into build/. Idempotent: a second call installs nothing and rebuilds
# incrementally.
set -euo pipefail
PM2D_ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
PM2D_BUILD=${PM2D_BUILD:-$PM2D_ROOT/build}
PM2D_PACKAGES=(g++ cmake make libcgal-dev libgmp-dev libmpfr-dev libboost-dev libfmt-dev
               libtoml11-dev libcli11-dev zlib1g-dev libgtest-dev libbenchmark-dev python3
               python3-matplotlib python3-numpy parallel)

pm2d_install_packages() {
  local missing=()
  for p in "${PM2D_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if [ "$(id -u)" -ne 0 ]; then
    echo "pm2d: missing Debian packages: ${missing[*]}" >&2
    echo "pm2d: install them with: sudo apt-get install ${missing[*]}" >&2
    exit 1
  fi
  echo "pm2d: installing ${missing[*]}" >&2
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -q >&2
  apt-get install -y -q --no-install-recommends "${missing[@]}" >&2
}

pm2d_build() {
  local jobs
  jobs=$(nproc 2>/dev/null || echo 2)
  if [ ! -f "$PM2D_BUILD/CMakeCache.txt" ]; then
    cmake -S "$PM2D_ROOT" -B "$PM2D_BUILD" -DCMAKE_BUILD_TYPE=Release >&2
  fi
  cmake --build "$PM2D_BUILD" -j"$jobs" >&2
}

# Plots use Debian's python3 (with matplotlib), whatever python3 comes first on PATH.
PM2D_PYTHON=/usr/bin/python3

pm2d_install_packages
pm2d_build
