#!/usr/bin/env bash
# Every test, Rust and Python: the README's test command and what CI runs after fmt and clippy.
set -euo pipefail
cd "$(dirname "$0")"
cargo test --release
python/run-tests.sh
