#!/usr/bin/env bash
# Soak test of long runs: EPISODES episodes of the paper scenario with a
# checkpoint every EVERY, killed twice with SIGKILL and resumed, must equal an
# uninterrupted run (metrics.csv, policy.json, summary.json but its timings);
# and the uninterrupted run's peak memory must stay within 10% of a run of
# EVERY episodes (memory flat with the episode count).
#
#   scripts/soak.sh [SKYCELL_BINARY] [EPISODES] [EVERY]
#
# Defaults: target/release/skycell, 1000000 episodes, 10000 per checkpoint
# (the full size; scripts/test runs a small one; README, "Robustness").
# SOAK_CHECK_MEMORY=0 skips the memory check.
set -euo pipefail
BIN="${1:-target/release/skycell}"
EPISODES="${2:-1000000}"
EVERY="${3:-10000}"
WORK="$(mktemp -d)"
trap 'rm -rf "$WORK"' EXIT
common=(train --quiet --no-replay --episodes "$EPISODES" --checkpoint-every "$EVERY" --set eval.flights=20)

rows() { [ -f "$1/metrics.csv" ] && echo $(( $(wc -l < "$1/metrics.csv") - 1 )) || echo 0; }

# Starts a run (or a resume) and kills it with SIGKILL once it is past
# `after` rows of metrics.csv and a checkpoint exists.
kill_after() {
  local after="$1"; shift
  "$BIN" "$@" &
  local pid=$!
  while kill -0 "$pid" 2>/dev/null; do
    if [ "$(rows "$WORK/b")" -ge "$after" ] && [ -f "$WORK/b/checkpoint.json" ]; then
      kill -9 "$pid"; wait "$pid" 2>/dev/null || true
      echo "soak: killed at $(rows "$WORK/b") rows"
      return 0
    fi
    sleep 0.05
  done
  wait "$pid" || true
  echo "soak: the run ended before it could be killed (make EPISODES larger)" >&2
  return 1
}

start=$(date +%s)
"$BIN" "${common[@]}" --out "$WORK/a"
echo "soak: uninterrupted run of $EPISODES episodes in $(( $(date +%s) - start )) s"
kill_after $(( EPISODES / 3 )) "${common[@]}" --out "$WORK/b"
kill_after $(( 2 * EPISODES / 3 )) train --quiet --no-replay --resume "$WORK/b"
"$BIN" train --quiet --no-replay --resume "$WORK/b"

cmp "$WORK/a/metrics.csv" "$WORK/b/metrics.csv"
cmp "$WORK/a/policy.json" "$WORK/b/policy.json"
strip() { python3 -c "import json,sys;s=json.load(open(sys.argv[1]));[s['train'].pop(k) for k in ('wall_s','env_steps_per_s','peak_memory_mb')];print(json.dumps(s,sort_keys=True))" "$1"; }
[ "$(strip "$WORK/a/summary.json")" = "$(strip "$WORK/b/summary.json")" ] || { echo "soak: summary.json differs" >&2; exit 1; }
echo "soak: killed twice with SIGKILL, resumed: metrics.csv, policy.json and summary.json equal the uninterrupted run's"

"$BIN" train --quiet --no-replay --episodes "$EVERY" --set eval.flights=20 --out "$WORK/c"
peak() { python3 -c "import json,sys;print(json.load(open(sys.argv[1]))['train']['peak_memory_mb'])" "$1"; }
small=$(peak "$WORK/c/summary.json"); big=$(peak "$WORK/a/summary.json")
echo "soak: peak memory $small MiB at $EVERY episodes, $big MiB at $EPISODES"
if [ "${SOAK_CHECK_MEMORY:-1}" = 1 ]; then
  python3 -c "import sys; s,b=float(sys.argv[1]),float(sys.argv[2]); sys.exit(0 if b <= 1.10*s else 'soak: memory grew by more than 10%')" "$small" "$big"
else
  echo "soak: memory check skipped (SOAK_CHECK_MEMORY=0)"
fi
echo "soak: passed"
