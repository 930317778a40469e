#!/bin/sh
# The container's entry point: `pogrl ROLE OPTIONS...`.
# - actors get OMP_NUM_THREADS=1 and, without --index, the index of their replica
#   (python -m pogrl.services.cli_cluster actor-index: $POGRL_ACTOR_INDEX, the compose replica
#   number, or the pod's host name);
# - the final command is saved for the health check (pogrl-healthcheck reads it).
set -eu
role="${1:-}"
if [ "$role" = "actor" ]; then
    export OMP_NUM_THREADS=1
    has_index=no
    for arg in "$@"; do
        case "$arg" in --index|--index=*) has_index=yes ;; esac
    done
    if [ "$has_index" = no ]; then
        set -- "$@" --index "$(python -m pogrl.services.cli_cluster actor-index)"
    fi
fi
state="${POGRL_STATE_DIR:-/tmp/pogrl}"
mkdir -p "$state"
printf '%s\0' "$@" > "$state/command"
exec pogrl "$@"
