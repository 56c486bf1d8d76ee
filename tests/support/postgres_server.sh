#!/usr/bin/env bash
# A throwaway PostgreSQL server for the tests: initdb + pg_ctl in DIR, on a
# Unix socket in DIR/socket only (no TCP), trust authentication for the role
# "vireskill", database "vireskill_test".
#
#   postgres_server.sh start DIR [--durable]   (re)creates and starts it; prints its URL
#   postgres_server.sh stop DIR                stops it and removes DIR
#   postgres_server.sh restart DIR             a fast shutdown and start (clients lose their connections)
#   postgres_server.sh kill DIR                stops it at once (-m immediate), keeps DIR
#   postgres_server.sh resume DIR              starts a stopped server again, its data kept
#   postgres_server.sh url DIR                 prints the URL
#
# PostgreSQL refuses to run as root: as root, the server runs as the
# `postgres` user (runuser). Without --durable, fsync is off (fast tests; a
# clean shutdown still writes everything).
set -euo pipefail
cmd=${1:?usage: postgres_server.sh start|stop|restart|kill|resume|url DIR}
dir=${2:?usage: postgres_server.sh $cmd DIR}
durable=${3:-}

bindir=""
if command -v pg_config >/dev/null 2>&1 && [ -x "$(pg_config --bindir)/initdb" ]; then
  bindir=$(pg_config --bindir)
else
  for d in $(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V); do bindir=$d; done
fi
if [ -z "$bindir" ] || [ ! -x "$bindir/initdb" ]; then
  echo "postgres_server: PostgreSQL's server programs (initdb, pg_ctl) are not installed: apt install postgresql (scripts/setup)" >&2
  exit 1
fi

as_server() {
  if [ "$(id -u)" -eq 0 ]; then
    runuser -u postgres -- "$@"
  else
    "$@"
  fi
}

url() { echo "postgresql:///vireskill_test?host=$dir/socket&user=vireskill"; }

stop_server() {
  if [ -f "$dir/data/postmaster.pid" ]; then
    as_server "$bindir/pg_ctl" -D "$dir/data" -m "${1:-fast}" -w stop >/dev/null 2>&1 || true
  fi
}

case "$cmd" in
  start)
    stop_server immediate
    rm -rf "$dir"
    mkdir -p "$dir/socket"
    [ "$(id -u)" -eq 0 ] && chown -R postgres "$dir"
    as_server "$bindir/initdb" -D "$dir/data" -U vireskill --auth=trust -E UTF8 --locale=C --no-sync >"$dir/initdb.log" 2>&1 ||
      { cat "$dir/initdb.log" >&2; exit 1; }
    opts="-k $dir/socket -c listen_addresses='' -c max_connections=60"
    [ "$durable" = "--durable" ] || opts="$opts -c fsync=off -c full_page_writes=off"
    echo "$opts" >"$dir/opts"
    as_server "$bindir/pg_ctl" -D "$dir/data" -o "$opts" -l "$dir/server.log" -w -t 60 start >/dev/null ||
      { cat "$dir/server.log" >&2; exit 1; }
    as_server "$bindir/createdb" -h "$dir/socket" -U vireskill vireskill_test
    url
    ;;
  stop)
    stop_server fast
    rm -rf "$dir"
    ;;
  restart)
    as_server "$bindir/pg_ctl" -D "$dir/data" -m fast -w -t 60 restart >/dev/null
    ;;
  kill)
    stop_server immediate
    ;;
  resume)
    as_server "$bindir/pg_ctl" -D "$dir/data" -o "$(cat "$dir/opts")" -l "$dir/server.log" -w -t 60 start >/dev/null
    ;;
  url)
    url
    ;;
  *)
    echo "postgres_server: unknown command '$cmd'" >&2
    exit 2
    ;;
esac
