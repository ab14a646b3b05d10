#!/usr/bin/env bash
# Installs what shearcell needs and is missing, quietly and idempotently:
# Debian packages (Open MPI, parallel HDF5, FFTW, GSL, inih, cmocka) and a
# project-local Python environment (.venv) with numpy, h5py, scipy,
# matplotlib and pytest.  Called by `make run` and `make test`.
set -euo pipefail
cd "$(dirname "$0")/.."

DEB_PACKAGES=(build-essential pkg-config openmpi-bin libopenmpi-dev libhdf5-openmpi-dev
              libfftw3-dev libgsl-dev libinih-dev libcmocka-dev python3 python3-venv)
# `--bench` adds the LAMMPS peer of ../shared/bench (make bench)
[[ "${1-}" == "--bench" ]] && DEB_PACKAGES+=(lammps)
missing=()
for p in "${DEB_PACKAGES[@]}"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# python3-venv is only needed when the python3 on PATH has no working venv
if [[ " ${missing[*]-} " == *" python3-venv "* ]] && python3 -m venv --help >/dev/null 2>&1; then
    missing=("${missing[@]/python3-venv}")
fi
if [[ " ${missing[*]-} " == *" python3 "* ]] && command -v python3 >/dev/null; then
    missing=("${missing[@]/python3}")
fi
pkgs=()
for p in "${missing[@]-}"; do [[ -n "$p" ]] && pkgs+=("$p"); done
if ((${#pkgs[@]})); then
    echo "install-deps: installing Debian packages: ${pkgs[*]}"
    SUDO=""
    if [[ $(id -u) -ne 0 ]]; then SUDO="sudo"; fi
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -qq >/dev/null
    $SUDO apt-get install -y -qq --no-install-recommends "${pkgs[@]}" >/dev/null
fi

# Python tools: a local venv, rebuilt only when the requirements changed
stamp=.venv/.requirements.stamp
if [[ ! -x .venv/bin/python ]] || ! cmp -s post/requirements.txt "$stamp"; then
    echo "install-deps: preparing the Python environment in .venv"
    [[ -x .venv/bin/python ]] || python3 -m venv .venv
    .venv/bin/python -m pip install -q --disable-pip-version-check -r post/requirements.txt
    cp post/requirements.txt "$stamp"
fi
