#!/usr/bin/env bash
# The pg_cluster fixture's watchdog: a cluster started by a process that then ends without
# stopping it (ctest interrupted) is stopped and its folder removed. Started here by a shell
# that exits at once; the test waits, with a deadline, for the server to be gone.
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
state=$(mktemp -d /tmp/palp-pg-watchdog.XXXXXX)
trap 'PALP_PG_WATCH_PID=1 "$here/pg_cluster.sh" stop "$state" >/dev/null 2>&1 || true; rm -rf "$state"' EXIT

bash -c "'$here/pg_cluster.sh' start '$state' >/dev/null"  # its parent, this bash -c, ends now
dir=$(cat "$state/dir")
port=$(cat "$state/port")
[ -d "$dir/data" ] || { echo "FAIL: no cluster was started"; exit 1; }

for _ in $(seq 1 600); do
  if [ ! -e "$dir" ] && ! /usr/lib/postgresql/15/bin/pg_isready -q -h 127.0.0.1 -p "$port"; then
    echo "pg_cluster watchdog: the orphaned cluster on port $port was stopped and $dir removed"
    exit 0
  fi
  sleep 0.1
done
echo "FAIL: the cluster on port $port outlived the process that started it ($dir)"
exit 1
