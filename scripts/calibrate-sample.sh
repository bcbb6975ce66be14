#!/usr/bin/env bash
# Regenerates samples/range-bias-emulator.toml's [calibration.lms111.range_bias]: emulates the
# Moore Park tunnel (both scanners see its ceiling), measures the LMS111's range bias per beam
# angle against the LMS400 (`roadscan-workbench calibrate`) and prints the fragment (compare it
# with the table the emulator writes into its runs; no survey of a real vehicle carries it). The emulated unit's error is a property of the unit, not of
# the run's seed, so the table holds for every emulated run.
# Usage: scripts/calibrate-sample.sh [SEED] [target dir, default target/debug]  (from the root)
set -euo pipefail
SEED=${1:-1}
BIN=${2:-target/debug}
D=$(mktemp -d)
trap 'rm -rf "$D"' EXIT
[ -x "$BIN/roadscan" ] && [ -x "$BIN/roadscan-workbench" ] || cargo build -q --workspace
"$BIN/roadscan" sim --scene samples/scenes/moore-park-tunnel.toml --seed "$SEED" \
  --out "$D/tunnel.mcap" --truth "$D/tunnel.json" >&2
"$BIN/roadscan-workbench" calibrate "$D/tunnel.mcap" --out "$D/range-bias.toml" >&2
echo "# Emulated run: roadscan sim --scene samples/scenes/moore-park-tunnel.toml --seed $SEED"
cat "$D/range-bias.toml"
