#!/usr/bin/env bash
# Installs every Debian package slowfeat needs on a fresh machine (SPEC section 1).
# Idempotent: prints nothing and changes nothing when all packages are present.
#
#   tools/setup.sh          build, test and run dependencies
#   tools/setup.sh --peers  also the peer libraries for reference data and benchmarks
#                           (PyTorch, MDP, scikit-learn, OpenBLAS), needed by tools/reference
#                           and tools/bench only, never by the tests
set -euo pipefail

packages=(
  cmake ninja-build g++ pkg-config
  libeigen3-dev libbox2d-dev libccd-dev libgtest-dev libgmock-dev libbenchmark-dev
  libcli11-dev nlohmann-json3-dev libpng-dev
  gcc-arm-none-eabi libnewlib-arm-none-eabi libstdc++-arm-none-eabi-newlib binutils-arm-none-eabi
  qemu-system-arm
  python3 python3-numpy python3-matplotlib
  python3-dev pybind11-dev python3-pybind11
)
peer_packages=(python3-torch python3-mdp python3-sklearn python3-threadpoolctl libopenblas0-pthread)

for arg in "$@"; do
  case "$arg" in
    --peers) packages+=("${peer_packages[@]}") ;;
    -h|--help) sed -n '2,9p' "$0"; exit 0 ;;
    *) echo "setup.sh: unknown option '$arg' (see --help)" >&2; exit 2 ;;
  esac
done

missing=()
for p in "${packages[@]}"; do
  status=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
  [ "$status" = "install ok installed" ] || missing+=("$p")
done
[ ${#missing[@]} -eq 0 ] && exit 0

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup.sh: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  sudo="sudo"
fi
echo "setup.sh: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
if ! $sudo apt-get update -qq >/tmp/slowfeat-apt-update.log 2>&1; then
  echo "setup.sh: apt-get update failed (log: /tmp/slowfeat-apt-update.log)" >&2
  tail -n 5 /tmp/slowfeat-apt-update.log >&2
  exit 1
fi
if ! $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/tmp/slowfeat-apt-install.log 2>&1; then
  echo "setup.sh: could not install: ${missing[*]} (log: /tmp/slowfeat-apt-install.log)" >&2
  tail -n 10 /tmp/slowfeat-apt-install.log >&2
  exit 1
fi
# The arm-none-eabi packages create /usr/lib/arm-none-eabi links only at the very end of the
# install; check they are there before anyone builds.
if [ ! -e /usr/lib/arm-none-eabi/newlib/thumb/v7e-m+dp/hard/libc_nano.a ] &&
   [ ! -d /usr/lib/arm-none-eabi/lib ]; then
  echo "setup.sh: arm-none-eabi newlib is not where the toolchain expects it" >&2
  exit 1
fi
echo "setup.sh: done"
