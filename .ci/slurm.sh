#!/usr/bin/env bash
# Start the one-node Slurm that tests/slurm.rs runs against (a test fixture,
# not part of reach's runtime): munged, MariaDB, slurmdbd (so `sacct` answers),
# slurmctld and slurmd, all on this host, with the configuration in
# .ci/slurm/ rendered for this host's name and CPUs. Installs the Debian
# packages first when a command is missing (as root). Then waits until
# `sinfo` shows the node idle.
#
#   .ci/slurm.sh          start (does nothing if the node is already idle)
#   .ci/slurm.sh stop     stop the daemons it started
#
# The state lives in $REACH_SLURM_DIR (default /tmp/reach-slurm); clients
# find the configuration through SLURM_CONF=$REACH_SLURM_DIR/etc/slurm.conf,
# which .ci/run exports.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
dir="${REACH_SLURM_DIR:-/tmp/reach-slurm}"
export SLURM_CONF="$dir/etc/slurm.conf"

stop() {
  for d in slurmd slurmctld slurmdbd; do
    if [ -s "$dir/$d.pid" ]; then kill "$(cat "$dir/$d.pid")" 2>/dev/null || true; fi
  done
  if [ -s /run/mysqld/reach-mariadb.pid ]; then kill "$(cat /run/mysqld/reach-mariadb.pid)" 2>/dev/null || true; fi
}

if [ "${1:-}" = stop ]; then
  stop
  exit 0
fi

# the node already up with this configuration: nothing to do
if [ -f "$SLURM_CONF" ] && timeout 10 sinfo -h -N -o %T 2>/dev/null | grep -qx idle; then
  echo "== slurm: node idle already ($SLURM_CONF)"
  exit 0
fi

need=()
for c in sbatch squeue sacct sinfo slurmctld slurmd slurmdbd munged mariadbd; do
  command -v "$c" >/dev/null || need+=("$c")
done
if [ "${#need[@]}" -gt 0 ]; then
  echo "== slurm: installing (missing: ${need[*]})"
  export DEBIAN_FRONTEND=noninteractive
  apt-get update -qq
  apt-get install -y -qq slurmctld slurmd slurmdbd slurm-client munge mariadb-server >/dev/null
fi

stop
mkdir -p "$dir"/{etc,state,spool,log}
host="$(hostname -s)"
cpus="$(nproc)"
for f in slurm.conf slurmdbd.conf; do
  sed -e "s|@HOST@|$host|g" -e "s|@CPUS@|$cpus|g" -e "s|@DIR@|$dir|g" "$here/slurm/$f" > "$dir/etc/$f"
done
# slurmdbd refuses a configuration others can read (it may hold a password)
chmod 600 "$dir/etc/slurmdbd.conf"

wait_for() { # seconds, description, command…
  local n="$1" what="$2"
  shift 2
  for _ in $(seq "$((n * 5))"); do
    if "$@" >/dev/null 2>&1; then return 0; fi
    sleep 0.2
  done
  echo "== slurm: $what did not come up; logs in $dir/log" >&2
  tail -n 20 "$dir"/log/* >&2 || true
  exit 1
}

# munge: the key the package made (or a new one), munged as the munge user
if [ ! -s /etc/munge/munge.key ]; then mungekey --create --keyfile /etc/munge/munge.key; fi
chown munge:munge /etc/munge/munge.key
chmod 400 /etc/munge/munge.key
mkdir -p /run/munge
chown munge:munge /run/munge
if ! munge -n 2>/dev/null | unmunge >/dev/null 2>&1; then
  runuser -u munge -- munged
fi
wait_for 10 munged sh -c 'munge -n | unmunge'

# MariaDB on its socket only, for slurmdbd's accounting
mkdir -p /run/mysqld
chown mysql:mysql /run/mysqld
if ! mariadb-admin ping >/dev/null 2>&1; then
  setsid nohup mariadbd --user=mysql --skip-networking --socket=/run/mysqld/mysqld.sock \
    --pid-file=/run/mysqld/reach-mariadb.pid >"$dir/log/mariadb.log" 2>&1 < /dev/null &
fi
wait_for 30 mariadbd mariadb-admin ping

slurmdbd
wait_for 30 slurmdbd sacctmgr -n show cluster
slurmctld
slurmd
wait_for 60 "the node" sh -c 'sinfo -h -N -o %T | grep -qx idle'
echo "== slurm: node $host idle with $cpus CPUs; export SLURM_CONF=$SLURM_CONF"
