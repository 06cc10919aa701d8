#!/bin/sh
# Starts the stack's Redis with its password read from a file (a compose or
# Kubernetes secret), never from the command line, which `ps` shows to
# anyone on the host: the password goes into a config file of mode 0600
# that redis-server reads, then the usual options.  A missing or empty
# password file is an error: this Redis never runs open.
#   REDIS_PASSWORD_FILE  default /run/secrets/redis-password (one line)
#   REDIS_CONF_DIR       where the config file is written, default /tmp
#   REDIS_DATA_DIR       the append-only file's directory, default /data
#   REDIS_MAXMEMORY      default 256mb (noeviction: a full Redis refuses
#                        writes, which the replicas report, rather than
#                        dropping jobs' keys)
set -eu
pw_file=${REDIS_PASSWORD_FILE:-/run/secrets/redis-password}
[ -r "$pw_file" ] || { echo "redis-start: cannot read the password file $pw_file" >&2; exit 1; }
pw=$(head -n 1 "$pw_file" | tr -d '\r')
[ -n "$pw" ] || { echo "redis-start: the password file $pw_file is empty" >&2; exit 1; }
conf=${REDIS_CONF_DIR:-/tmp}/redis-auth.conf
umask 077
# a quoted config value: backslash and double quote escaped
printf 'requirepass "%s"\n' "$(printf '%s' "$pw" | sed 's/\\/\\\\/g; s/"/\\"/g')" >"$conf"
unset pw
# protected mode stays on (it only matters without a password);
# appendfsync everysec: at most a second of acknowledged points lost on a
# crash of Redis itself (those points are computed again).
exec redis-server "$conf" --bind 0.0.0.0 --protected-mode yes --dir "${REDIS_DATA_DIR:-/data}" \
  --appendonly yes --appendfsync everysec --save "" \
  --maxmemory "${REDIS_MAXMEMORY:-256mb}" --maxmemory-policy noeviction "$@"
