#!/bin/sh
# Generates vigil's Python gRPC stubs into OUT_DIR from the checkout's
# proto/ (or PROTO_DIR, or $VIGIL_PROTO_DIR). Needs python3-grpc-tools.
# Usage: client/python/generate.sh OUT_DIR [PROTO_DIR]
set -eu
here=$(cd "$(dirname "$0")" && pwd)
# stubs.py runs as a plain script: it imports nothing of the package.
exec /usr/bin/python3 "$here/vigil_client/stubs.py" "$@"
