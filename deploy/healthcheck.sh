#!/bin/sh
# Docker HEALTHCHECK: checks the service this container runs (the command saved by the entry point).
set -eu
state="${POGRL_STATE_DIR:-/tmp/pogrl}"
exec python -m pogrl.services.cli_cluster health --command-file "$state/command" --timeout-s 10
