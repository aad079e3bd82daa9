#!/bin/sh
# Records the kernels' cache traces and refreshes expected.json from pycachesim.
# Needs `pip install pycachesim`.
set -e
cd "$(dirname "$0")/../../../.."
MACHRT_CACHESIM_RECORD=1 cargo test --release -p machrt --test cachesim -- --nocapture
python3 emulator/cli/tests/cachesim/expected.py target/test-scratch/cachesim
cargo test --release -p machrt --test cachesim
