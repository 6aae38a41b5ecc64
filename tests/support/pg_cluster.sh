#!/usr/bin/env bash
# A throwaway PostgreSQL 15 cluster for the test suites:
#   pg_cluster.sh start STATE_DIR   initdb into a new folder under /tmp, start the server on a
#                                   socket in that folder and an OS-chosen 127.0.0.1 port, and
#                                   write STATE_DIR/uri (the test role's URI) and STATE_DIR/dir
#   pg_cluster.sh stop STATE_DIR    stop it (immediate) and remove its folder
#   pg_cluster.sh crash STATE_DIR   stop it as a lost server does (immediate), keeping its data
#   pg_cluster.sh restart STATE_DIR start a crashed cluster again, on the same port
# The server refuses to run as root, so as root it runs as the postgres system user. A watchdog
# stops the cluster when the process that started it (ctest) ends, so an interrupted run leaves
# no server behind. The server runs with fsync off (the suites need no durability against a
# power cut) unless PALP_PG_FSYNC=on, as a benchmark of commits wants it. Roles: palpate_test
# (trust on 127.0.0.1; owns the database palpate_test) and palpate_pw (password
# 'right-password', scram-sha-256), for the wrong-password test.
set -euo pipefail
cmd=${1:?start or stop}
state=${2:?state folder}
bin=/usr/lib/postgresql/15/bin

run_as=()
[ "$(id -u)" -eq 0 ] && run_as=(runuser -u postgres --)

stop_cluster() {
  local dir
  dir=$(cat "$state/dir" 2>/dev/null || true)
  if [ -n "$dir" ] && [ -d "$dir/data" ]; then
    "${run_as[@]}" "$bin/pg_ctl" -D "$dir/data" -m immediate -w stop >/dev/null 2>&1 || true
  fi
  [ -n "$dir" ] && case "$dir" in /tmp/palp-pg.*) rm -rf "$dir" ;; esac
  rm -f "$state/dir" "$state/uri" "$state/port"
}

server_options() {
  echo "-c listen_addresses=127.0.0.1 -c port=$1 -c unix_socket_directories=$2 -c fsync=${PALP_PG_FSYNC:-off} -c max_connections=200"
}

case "$cmd" in
  stop)
    stop_cluster
    ;;
  crash)
    dir=$(cat "$state/dir")
    "${run_as[@]}" "$bin/pg_ctl" -D "$dir/data" -m immediate -w stop >/dev/null
    ;;
  restart)
    dir=$(cat "$state/dir")
    port=$(cat "$state/port")
    "${run_as[@]}" "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 -o "$(server_options "$port" "$dir")" \
      start >/dev/null
    ;;
  start)
    stop_cluster
    mkdir -p "$state"
    dir=$(mktemp -d /tmp/palp-pg.XXXXXX)
    echo "$dir" >"$state/dir"
    [ "$(id -u)" -eq 0 ] && chown postgres: "$dir"
    "${run_as[@]}" "$bin/initdb" -D "$dir/data" -U postgres -A trust -E UTF8 --no-sync >"$dir/initdb.log" 2>&1 ||
      { cat "$dir/initdb.log" >&2; exit 1; }
    cat >"$dir/data/pg_hba.conf" <<HBA
local all all trust
host all palpate_pw 127.0.0.1/32 scram-sha-256
host all all 127.0.0.1/32 trust
HBA
    started=""
    for attempt in 1 2 3 4 5; do
      # A port the OS chose free a moment ago; another process may take it first, so retry.
      port=$(python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])')
      if "${run_as[@]}" "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 \
        -o "$(server_options "$port" "$dir")" \
        start >/dev/null 2>&1; then
        started=yes
        break
      fi
      echo "pg_cluster.sh: the server did not start on port $port (attempt $attempt)" >&2
    done
    [ -n "$started" ] || { cat "$dir/server.log" >&2; exit 1; }
    "${run_as[@]}" "$bin/psql" -q -h "$dir" -p "$port" -U postgres -d postgres -v ON_ERROR_STOP=1 >/dev/null <<SQL
CREATE ROLE palpate_test LOGIN;
CREATE DATABASE palpate_test OWNER palpate_test;
CREATE ROLE palpate_pw LOGIN PASSWORD 'right-password';
GRANT ALL ON DATABASE palpate_test TO palpate_pw;
SQL
    echo "$port" >"$state/port"
    echo "postgresql://palpate_test@127.0.0.1:$port/palpate_test" >"$state/uri"
    # The watchdog: when the starter (ctest) is gone, so is the cluster.
    # PALP_PG_WATCH_PID watches another process instead (e.g. a shell, to keep a cluster by hand).
    parent=${PALP_PG_WATCH_PID:-$PPID}
    setsid bash -c "while kill -0 $parent 2>/dev/null && [ -d '$dir/data' ]; do sleep 1; done; '$0' stop '$state'" \
      </dev/null >/dev/null 2>&1 &
    echo "pg_cluster.sh: PostgreSQL 15 on 127.0.0.1:$port (socket and data in $dir)"
    ;;
  *)
    echo "usage: pg_cluster.sh start|stop|crash|restart STATE_DIR" >&2
    exit 2
    ;;
esac
