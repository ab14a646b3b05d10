#!/usr/bin/env bash
# make check-paraview (docs/hdf5-schema.md "Opening the snapshots in ParaView"):
# installs Debian's ParaView when pvpython or xvfb-run is missing, runs a short
# 2-rank run writing 5 snapshots, and has pvpython (offscreen, under xvfb-run)
# open its snapshots.xdmf and render a frame; check_xdmf.py checks both
# against the expectations expected.py reads from the run's HDF5 files.
# PARAVIEW_FRAME=PATH: also copy the frame there (the docs' picture:
# docs/figures/paraview-frame.png).  PARAVIEW_OUT=DIR: keep the run and the
# frame in DIR (default: a temporary directory, removed at the end).
source "$(dirname "$0")/../mpi/common.sh"
HERE="$ROOT/tests/paraview"

if ! command -v pvpython >/dev/null || ! command -v xvfb-run >/dev/null; then
    echo "check-paraview: installing Debian's paraview python3-paraview xvfb xauth"
    SUDO=""
    [[ $(id -u) -eq 0 ]] || SUDO=sudo
    export DEBIAN_FRONTEND=noninteractive
    $SUDO apt-get update -qq >/dev/null
    $SUDO apt-get install -y -qq --no-install-recommends paraview python3-paraview xvfb xauth >/dev/null
fi

OUT="${PARAVIEW_OUT:-$TMP}"
mkdir -p "$OUT"
rm -rf "$OUT/run"
# the default scene, steady shear: 0.04 strain after 0.01 of pre-shear, a snapshot every 0.01
"${MPIRUN[@]}" -np 2 "$BIN" --set run.progress_seconds=0 --set shear.mode=steady --set shear.J=0.05 \
    --set run.pre_strain=0.01 --set run.strain=0.04 --set run.sample_strain=0.005 \
    --set output.snapshot_strain=0.01 --set output.dir="$OUT/run" > "$OUT/run.log" 2>&1 \
    || { cat "$OUT/run.log"; fail "the 2-rank run"; }
"$PY" "$HERE/expected.py" "$OUT/run" "$ROOT/docs/hdf5-schema.md" > "$OUT/expected.json" \
    || fail "reading the expectations from $OUT/run"
check_xdmf() {
    rc=0
    xvfb-run -a pvpython "$HERE/check_xdmf.py" "$OUT/run/snapshots.xdmf" "$OUT/expected.json" \
        "$OUT/paraview-frame.png" 2>&1 | tee "$OUT/check.log" || rc=$?
}
check_xdmf
# Seen once on a loaded machine, right after the install (2026-12-22): the render found no X
# server at xvfb-run's display, and the same check passed when run again.  That failure is the
# virtual display's, not ParaView's reading of our files: one more try, for it only.
if [[ $rc -ne 0 ]] && grep -q "bad X server connection" "$OUT/check.log"; then
    echo "check-paraview: the virtual X server was not reachable; trying once more"
    check_xdmf
fi
[[ $rc -eq 0 ]] || fail "pvpython check_xdmf.py (exit code $rc)"
if [[ -n "${PARAVIEW_FRAME-}" ]]; then
    cp "$OUT/paraview-frame.png" "$PARAVIEW_FRAME"
    echo "check-paraview: frame copied to $PARAVIEW_FRAME"
fi
echo "check-paraview: ok ($(pvpython --version 2>/dev/null | head -n 1))"
