#!/bin/sh
# tools/setup.sh: install the Debian packages bhlsim needs (only the missing ones),
# then configure and build it in build/.
#
#   tools/setup.sh                 install what is missing, build (Release)
#   BHL_BUILD=build-asan BHL_CMAKE_ARGS="-DBHL_SANITIZE=ON" tools/setup.sh
#   BHL_NO_INSTALL=1 tools/setup.sh   build only, never touch packages
#   tools/setup.sh --peer          also the benchmarking-only packages (tools/packages-peer.txt:
#                                  MuJoCo for tools/peer/bench_peer; bhlsim never links them)
#
# Exit status: 0 built; 1 install or build failed.
set -eu
cd "$(dirname "$0")/.."
build=${BHL_BUILD:-build}
lists=tools/packages.txt
for arg in "$@"; do
    case "$arg" in
    --peer) lists="$lists tools/packages-peer.txt" ;;
    *) echo "usage: tools/setup.sh [--peer]" >&2; exit 1 ;;
    esac
done

# shellcheck disable=SC2086
want=$(cat $lists | sed -e 's/#.*//' -e '/^[[:space:]]*$/d' | awk '{print $1}')
missing=""
for p in $want; do
    st=$(dpkg-query -W -f='${Status}' "$p" 2>/dev/null || true)
    [ "$st" = "install ok installed" ] || missing="$missing $p"
done

if [ -n "$missing" ] && [ -z "${BHL_NO_INSTALL:-}" ]; then
    echo "setup: installing:$missing" >&2
    if [ "$(id -u)" = 0 ]; then sudo=""; elif command -v sudo >/dev/null; then sudo=sudo; else
        echo "setup: need root (or sudo) to install:$missing" >&2; exit 1
    fi
    export DEBIAN_FRONTEND=noninteractive
    $sudo apt-get update -qq >&2
    # shellcheck disable=SC2086
    $sudo apt-get install -y -qq --no-install-recommends $missing >&2
fi

jobs=$(nproc 2>/dev/null || echo 2)
# shellcheck disable=SC2086
cmake -S . -B "$build" -DCMAKE_BUILD_TYPE="${BHL_BUILD_TYPE:-Release}" ${BHL_CMAKE_ARGS:-} >&2
cmake --build "$build" -j "$jobs" >&2
echo "setup: built in $build/" >&2
