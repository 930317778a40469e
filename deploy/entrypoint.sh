#!/bin/sh
# The container's entry point: `pogrl ROLE OPTIONS...`.
# - actors get OMP_NUM_THREADS=1 and, without --index, the index of their replica
#   (python -m pogrl.cli.cluster actor-index: $POGRL_ACTOR_INDEX, the compose replica
#   number, or the pod's host name);
# - the bus user of the container's role ($POGRL_BUS_USER unless set: actor-INDEX for actors, control for
#   the router's health check, else the role) is exported and saved for the health check;
# - the final command is saved for the health check (pogrl-healthcheck reads it).
set -eu
role="${1:-}"
index=""
if [ "$role" = "actor" ]; then
    export OMP_NUM_THREADS=1
    previous=""
    for arg in "$@"; do
        case "$arg" in
            --index=*) index="${arg#--index=}" ;;
        esac
        if [ "$previous" = "--index" ]; then index="$arg"; fi
        previous="$arg"
    done
    if [ -z "$index" ]; then
        index="$(python -m pogrl.cli.cluster actor-index)"
        set -- "$@" --index "$index"
    fi
fi
if [ -z "${POGRL_BUS_USER:-}" ]; then
    case "$role" in
        actor) POGRL_BUS_USER="actor-$index" ;;
        router) POGRL_BUS_USER=control ;;
        *) POGRL_BUS_USER="$role" ;;
    esac
    export POGRL_BUS_USER
fi
state="${POGRL_STATE_DIR:-/tmp/pogrl}"
mkdir -p "$state"
printf '%s\0' "$@" > "$state/command"
printf '%s\n' "$POGRL_BUS_USER" > "$state/bus_user"
exec pogrl "$@"
