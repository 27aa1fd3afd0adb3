#!/usr/bin/env bash
# Restore the committed criterion baseline (measured on commit 240ebac's tree plus the
# campaign benchmark, 2026-12-22, on the shared 2-core machine: docs/performance.md § v3)
# as criterion's baseline "committed", so that
#   cargo bench -p tst-sim --bench sim -- --noplot --baseline committed
# prints each benchmark's change against it. Wall times on a shared machine move by tens of
# per cent; `.ci/instructions` gives the instruction counts, which do not.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
target=${CARGO_TARGET_DIR:-$here/../../../target}/criterion
cd "$here"
for d in */*/; do
  mkdir -p "$target/$d/committed"
  cp "$d"*.json "$target/$d/committed/"
done
echo "restored the baseline 'committed' into $target"
