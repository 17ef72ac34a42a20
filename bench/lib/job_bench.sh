# Sourced by the bench scripts that time whole jobs (bench/spin_compare.sh, bench/thread_choice.sh)
# from the repository root: builds the CLI, makes a temporary folder $tmp, and with BUSY=1 starts
# a busy loop beside the jobs (another process holding a core); both are removed on exit.
cmake --build build -j2 --target dem > /dev/null
tmp=$(mktemp -d)
busy=""
cleanup() { [ -z "$busy" ] || kill "$busy" 2> /dev/null || true; rm -rf "$tmp"; }
trap cleanup EXIT
if [ "${BUSY:-0}" = 1 ]; then
  sh -c 'while :; do :; done' &
  busy=$!
fi
