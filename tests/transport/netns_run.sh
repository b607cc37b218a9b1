#!/bin/bash
# Runs a command inside a fresh private network namespace that has only the loopback
# interface, with multicast on and 224.0.0.0/4 routed to it, so nothing a test sends can
# reach a real network. Usage: netns_run.sh <command> [args...]
set -euo pipefail
if [ "$#" -lt 1 ]; then
  echo "usage: $0 <command> [args...]" >&2
  exit 2
fi
exec unshare -n -- bash -c 'ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec "$@"' _ "$@"
