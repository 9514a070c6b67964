#!/usr/bin/env bash
# Stops the daemons .ci/slurm-up.sh started (by the pids it recorded, nothing else) and
# removes its temporary folder.
set -uo pipefail

DIR="${DVTI_SLURM_DIR:-/tmp/dvti-slurm}"
[ -d "$DIR/pids" ] || exit 0
for name in slurmd slurmctld munged; do
  f="$DIR/pids/$name.pid"
  [ -f "$f" ] || continue
  pid="$(cat "$f")"
  if kill -0 "$pid" 2>/dev/null; then
    kill "$pid"
    for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
  fi
  rm -f "$f"
done
# Only the folder slurm-up.sh made (it holds its pids folder).
rm -rf "$DIR"
echo "slurm-down: stopped" >&2
