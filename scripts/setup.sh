#!/usr/bin/env bash
# Installs what swirl needs from Debian 12 packages. Idempotent: quick when everything is present.
# Optional: --with-plots adds gnuplot-nox, which `swirl study accuracy` runs to draw its PNG plots (the study
# and the tests work without it: the study then writes the gnuplot script and its data only), and
# python3-matplotlib for the plot of examples/dam_break_surge.py (it prints its table without it).
# Optional: --with-blender adds blender (Debian 12: 3.4.1, Cycles without OpenImageDenoise) for
# scripts/render_blender.py and the `blender`-labelled ctest (docs/gallery.md); it is large, so not by default.
# pybind11-dev, python3-dev and python3-numpy build `import swirl` (python/, docs/python.md) and its tests.
# libopenmpi-dev and openmpi-bin build the distributed layer (distributed/, docs/scale-out.md) and run its mpirun tests.
set -euo pipefail
packages=(
  build-essential cmake pkg-config
  libeigen3-dev libtbb-dev
  libbullet-dev libassimp-dev
  libopenvdb-dev libblosc-dev libboost-iostreams-dev libimath-dev
  nlohmann-json3-dev libcli11-dev
  libgtest-dev libbenchmark-dev libpng-dev
  pybind11-dev python3-dev python3-numpy
  libopenmpi-dev openmpi-bin
)
for arg in "$@"; do
  case "$arg" in
    --with-plots) packages+=(gnuplot-nox python3-matplotlib) ;;
    --with-blender) packages+=(blender) ;;
    *) echo "setup: unknown option $arg (known: --with-plots, --with-blender)" >&2; exit 2 ;;
  esac
done
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages present"
  exit 0
fi
echo "setup: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -q
$SUDO apt-get install -y -q --no-install-recommends "${missing[@]}"
