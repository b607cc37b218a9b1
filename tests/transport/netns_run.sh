#!/bin/bash
# Runs a command inside a fresh private network namespace that has only the loopback
# interface, with multicast on and 224.0.0.0/4 routed to it, so nothing a test sends can
# reach a real network. Usage: netns_run.sh <command> [args...]
set -euo pipefail
if [ "$#" -lt 1 ]; then
  echo "usage: $0 <command> [args...]" >&2
  exit 2
fi
# Root gets a plain network namespace; anyone else a user namespace mapped to root inside it
# (needs unprivileged user namespaces, the default on Debian 12).
if [ "$(id -u)" -eq 0 ]; then NS=(-n); else NS=(-r -n); fi
exec unshare "${NS[@]}" -- bash -c 'ip link set lo up && ip link set lo multicast on && ip route add 224.0.0.0/4 dev lo && exec "$@"' _ "$@"
