# Generated gRPC stubs for vigil.v1: made from proto/vigil/v1/vigil.proto at
# build or test time, never committed, so they always match the proto of the
# checkout (and the protoc that Debian ships, python3-grpc-tools).
#
# generate(out_dir) writes out_dir/vigil/v1/vigil_pb2{,_grpc}.py;
# load(stubs_dir) imports them. The directory comes from the caller, else
# the environment variable VIGIL_PY_STUBS.
#
# Run as `python3 client/python/vigil_client/stubs.py OUT_DIR [PROTO_DIR]`
# (what generate.sh does); it imports nothing of the package.
import importlib
import os
import subprocess
import sys

PROTO_FILE = "vigil/v1/vigil.proto"


def default_proto_dir():
    """VIGIL_PROTO_DIR, else the checkout's proto/ (this file is
    client/python/vigil_client/stubs.py)."""
    env = os.environ.get("VIGIL_PROTO_DIR")
    if env:
        return env
    here = os.path.dirname(os.path.abspath(__file__))
    return os.path.normpath(os.path.join(here, "..", "..", "..", "proto"))


def generate(out_dir, proto_dir=None, python=None):
    """Generates the stubs into out_dir (created if missing); returns out_dir.

    protoc runs in a child process: grpc_tools.protoc.main() in-process
    would leave its include state behind in the caller's interpreter.
    """
    proto_dir = proto_dir or default_proto_dir()
    source = os.path.join(proto_dir, PROTO_FILE)
    if not os.path.isfile(source):
        raise FileNotFoundError(f"{source}: no such proto (set VIGIL_PROTO_DIR to the checkout's proto/)")
    os.makedirs(out_dir, exist_ok=True)
    cmd = [python or sys.executable, "-m", "grpc_tools.protoc", f"-I{proto_dir}",
           f"--python_out={out_dir}", f"--grpc_python_out={out_dir}", source]
    run = subprocess.run(cmd, capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"protoc failed ({run.returncode}): {' '.join(cmd)}\n{run.stderr}")
    return out_dir


def load(stubs_dir=None):
    """Imports and returns (vigil_pb2, vigil_pb2_grpc) from stubs_dir, else
    $VIGIL_PY_STUBS.

    The generated _grpc module imports `vigil.v1.vigil_pb2` by that absolute
    name, so the directory has to go on sys.path.
    """
    stubs_dir = stubs_dir or os.environ.get("VIGIL_PY_STUBS")
    if not stubs_dir:
        raise RuntimeError("no generated stubs: pass stubs=DIR or set VIGIL_PY_STUBS "
                           "(make them with client/python/generate.sh DIR)")
    stubs_dir = os.path.abspath(stubs_dir)
    if not os.path.isfile(os.path.join(stubs_dir, "vigil", "v1", "vigil_pb2.py")):
        raise RuntimeError(f"{stubs_dir}: no vigil/v1/vigil_pb2.py in it "
                           "(make them with client/python/generate.sh DIR)")
    if stubs_dir not in sys.path:
        sys.path.insert(0, stubs_dir)
    pb2 = importlib.import_module("vigil.v1.vigil_pb2")
    loaded_from = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(pb2.__file__))))
    if loaded_from != stubs_dir:
        # One interpreter holds one vigil.v1 descriptor set; a second
        # directory would silently be ignored.
        raise RuntimeError(f"vigil stubs already loaded from {loaded_from}, not {stubs_dir}")
    pb2_grpc = importlib.import_module("vigil.v1.vigil_pb2_grpc")
    return pb2, pb2_grpc


def _main(argv):
    if len(argv) not in (1, 2):
        print("usage: stubs.py OUT_DIR [PROTO_DIR]", file=sys.stderr)
        return 2
    try:
        generate(argv[0], argv[1] if len(argv) == 2 else None)
    except (OSError, RuntimeError) as e:
        print(f"vigil_client: {e}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(_main(sys.argv[1:]))
