#!/bin/sh
# Docker HEALTHCHECK: checks the service this container runs (the command saved by the entry point), with
# the bus user the entry point saved (its password comes from the run config's credentials_file).
set -eu
state="${POGRL_STATE_DIR:-/tmp/pogrl}"
if [ -z "${POGRL_BUS_USER:-}" ] && [ -s "$state/bus_user" ]; then
    POGRL_BUS_USER="$(cat "$state/bus_user")"
    export POGRL_BUS_USER
fi
exec python -m pogrl.cli.cluster health --command-file "$state/command" --timeout-s 10
