#!/bin/sh
# cluster.sh start|stop DIR: a one-node Slurm cluster (munged, slurmctld, slurmd) in DIR, as root
# and without systemd, from tests/slurm/slurm.conf.in. `start` writes DIR/slurm.conf (free ports
# of its own, so that two clusters on one machine do not meet), starts slurmctld and slurmd in the
# foreground (-D) as background jobs (their PIDs in DIR/*.pid.own), waits until the node is up
# and prints the line to export SLURM_CONF. `stop` ends slurmctld and slurmd by those PIDs.
# munged, one per machine, is started when none runs and left running. Exits 1, saying why, when
# Slurm is not installed (scripts/setup.sh installs it) or does not start.
set -u
cmd="${1:-}"; dir="${2:-}"
here="$(cd "$(dirname "$0")" && pwd)"
if [ -z "$cmd" ] || [ -z "$dir" ]; then echo "usage: cluster.sh start|stop DIR" >&2; exit 2; fi

stop_pid() {  # name: ends the process whose PID DIR/NAME.pid.own holds, waits up to 10 s
  f="$dir/$1.pid.own"
  [ -f "$f" ] || return 0
  pid=$(cat "$f")
  if kill "$pid" 2>/dev/null; then
    i=0
    while kill -0 "$pid" 2>/dev/null && [ $i -lt 100 ]; do sleep 0.1; i=$((i + 1)); done
    kill -9 "$pid" 2>/dev/null
  fi
  rm -f "$f"
}

case "$cmd" in
stop)
  stop_pid slurmd
  stop_pid slurmctld
  exit 0
  ;;
start) ;;
*) echo "usage: cluster.sh start|stop DIR" >&2; exit 2 ;;
esac

for p in slurmctld slurmd munged munge sbatch squeue scancel sinfo; do
  if ! command -v "$p" >/dev/null 2>&1 && [ ! -x "/usr/sbin/$p" ]; then
    echo "cluster.sh: Slurm is not installed ($p is missing): run scripts/setup.sh, which installs slurmctld slurmd slurm-client munge" >&2
    exit 1
  fi
done
if [ "$(id -u)" -ne 0 ]; then
  echo "cluster.sh: this test cluster runs its daemons as root (SlurmUser=root); run as root" >&2
  exit 1
fi
PATH="$PATH:/usr/sbin"
mkdir -p "$dir/ctld" "$dir/d" "$dir/log"
free_port() {
  /usr/bin/python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])'
}
ctld_port=$(free_port); d_port=$(free_port)
while [ "$d_port" = "$ctld_port" ]; do d_port=$(free_port); done
sed -e "s|@DIR@|$dir|g" -e "s|@CTLD_PORT@|$ctld_port|" -e "s|@D_PORT@|$d_port|" \
  "$here/slurm.conf.in" > "$dir/slurm.conf"
SLURM_CONF="$dir/slurm.conf"; export SLURM_CONF

# munged: one per machine (its socket is /run/munge), shared by every cluster on it; started when
# none runs and left running (another cluster may use it)
if ! munge -n >/dev/null 2>&1; then
  if [ ! -f /etc/munge/munge.key ]; then
    echo "cluster.sh: /etc/munge/munge.key is missing (the munge package makes it)" >&2; exit 1
  fi
  mkdir -p /run/munge && chown munge:munge /run/munge
  runuser -u munge -- munged || { echo "cluster.sh: munged did not start" >&2; exit 1; }
  i=0
  until munge -n >/dev/null 2>&1; do
    sleep 0.1; i=$((i + 1))
    [ $i -lt 50 ] || { echo "cluster.sh: munged does not answer" >&2; exit 1; }
  done
fi
# await TENTHS WHY LOG1 LOG2 COMMAND...: until COMMAND succeeds; past TENTHS tenths of a second
# says WHY with the logs' ends, stops what was started and exits 1
await() {
  n="$1"; why="$2"; log1="$3"; log2="$4"; shift 4
  i=0
  until "$@" >/dev/null 2>&1; do
    sleep 0.1; i=$((i + 1))
    if [ $i -ge "$n" ]; then
      echo "cluster.sh: $why; the logs:" >&2
      tail -n 20 "$log1" "$log2" >&2
      "$0" stop "$dir"; exit 1
    fi
  done
}
# idle, or mix/alloc where its state folder held running jobs
node_up() { sinfo -h -o %t 2>/dev/null | grep -qx 'idle\|mix\|alloc'; }
slurmctld -D -f "$SLURM_CONF" > "$dir/log/slurmctld.out" 2>&1 &
echo $! > "$dir/slurmctld.pid.own"
await 150 "slurmctld did not answer within 15 s" "$dir/log/ctld.log" "$dir/log/slurmctld.out" \
  scontrol ping
slurmd -D -f "$SLURM_CONF" > "$dir/log/slurmd.out" 2>&1 &
echo $! > "$dir/slurmd.pid.own"
await 200 "the node did not come up within 20 s" "$dir/log/d.log" "$dir/log/slurmd.out" node_up
echo "export SLURM_CONF=$SLURM_CONF"
