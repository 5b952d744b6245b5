# The Python client (the installed vigil_client) against a real vigild and
# vigil-worker on loopback, checked against the `vigil` CLI: the same
# sweep's report and CSV must come out the same whichever client asks.
#
# Environment: vigild_harness.py's, and
#   VIGIL_GRPC_PROTO_DIR   health/reflection protos (default
#                          /usr/share/grpc-proto, Debian grpc-proto)
import csv
import importlib.util
import io
import json
import os
import subprocess
import sys
import tempfile
import unittest
from pathlib import Path
from unittest import mock

import grpc
import pandas as pd

from vigil_client import Client, VigilError
from vigil_client import client as client_module
from vigil_client._stubs import vigil_pb2
from vigild_harness import ENV as _env, WAIT_SECONDS, VigildTestCase, load_env

# 7 k (0..6, N = 6) x 3 algorithms x 2 PM x 1 repeat on Cumberland: 42 short
# trials (onset moved before step 600 so 600 steps are a valid trial).
SPEC = {
    "name": "pyclient",
    "base_seed": 77,
    "repeats": 1,
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
    "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "pm": [True, False]},
    "fixed": {"steps": 600, "onset_min": 200, "onset_max": 300, "comm_range": 4},
}
SPEC_TRIALS = 7 * 3 * 2 * 1

_tmp = None
health_pb2 = None
reflection_pb2 = None


def _load_module(unique_name, path):
    # The generated grpc/health/... and grpc/reflection/... packages would
    # shadow the real `grpc` module on sys.path, so each generated file is
    # loaded by path under a name of its own (neither imports another).
    spec = importlib.util.spec_from_file_location(unique_name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def setUpModule():
    global _tmp, health_pb2, reflection_pb2
    load_env()
    _tmp = tempfile.TemporaryDirectory(prefix="vigil-pytest-")
    grpc_protos = os.environ.get("VIGIL_GRPC_PROTO_DIR", "/usr/share/grpc-proto")
    std = os.path.join(_tmp.name, "grpc-std")
    os.makedirs(std)
    files = ["grpc/health/v1/health.proto", "grpc/reflection/v1alpha/reflection.proto"]
    run = subprocess.run([sys.executable, "-m", "grpc_tools.protoc", f"-I{grpc_protos}", f"--python_out={std}",
                          *[os.path.join(grpc_protos, f) for f in files]], capture_output=True, text=True)
    if run.returncode != 0:
        raise RuntimeError(f"protoc of {files} under {grpc_protos} failed:\n{run.stderr}")
    health_pb2 = _load_module("vigil_test_health_pb2", os.path.join(std, "grpc/health/v1/health_pb2.py"))
    reflection_pb2 = _load_module("vigil_test_reflection_pb2",
                                  os.path.join(std, "grpc/reflection/v1alpha/reflection_pb2.py"))


def tearDownModule():
    if _tmp:
        _tmp.cleanup()


class SweepEndToEndTest(VigildTestCase):
    def test_submit_watch_results_and_export_match_the_cli(self):
        self.start_server()
        self.start_worker()
        c = self.client()

        sweep = c.submit(spec=SPEC)
        self.assertGreater(sweep["id"], 0)
        self.assertEqual(sweep["name"], "pyclient")
        self.assertEqual(sweep["total"], SPEC_TRIALS)
        self.assertIn(sweep["state"], ("queued", "running", "done"))
        self.assertEqual(json.loads(sweep["spec_json"]), SPEC)
        sid = sweep["id"]

        progress = list(c.watch(sid, timeout=WAIT_SECONDS))
        self.assertTrue(progress, "WatchSweep sent nothing")
        dones = [p["done"] for p in progress]
        self.assertEqual(dones, sorted(dones), f"progress went backwards: {dones}")
        for p in progress:
            self.assertEqual(p["id"], sid)
            self.assertEqual(p["total"], SPEC_TRIALS)
            self.assertLessEqual(p["done"] + p["failed"], p["total"])
            self.assertGreaterEqual(p["trials_per_second"], 0)
        final = progress[-1]
        self.assertEqual(final["state"], "done", f"{final}\n{self.logs()}")
        self.assertEqual(final["done"], final["total"])
        self.assertEqual(final["failed"], 0)

        got = c.wait(sid, timeout=WAIT_SECONDS)  # already over: returns at once
        self.assertEqual(got["state"], "done")
        self.assertEqual((got["done"], got["queued"], got["leased"], got["failed"]), (SPEC_TRIALS, 0, 0, 0))
        self.assertGreater(got["finished_unix_ms"], 0)
        self.assertEqual([s["id"] for s in c.list()], [sid])
        self.assertEqual(json.loads(self.cli("status", str(sid), "--format", "json"))["state"], "done")

        # The report: what the CLI prints, parsed, is what the client parsed.
        results = c.results(sid, bootstrap=200, seed=5)
        self.assertEqual(results["trials"], SPEC_TRIALS)
        self.assertIsInstance(results["report"], dict)
        self.assertTrue(results["report"], "empty report")
        self.assertTrue(results["table"].strip())
        cli_report = json.loads(self.cli("results", str(sid), "--format", "json", "--bootstrap", "200",
                                         "--seed", "5"))
        self.assertEqual(results["report"], cli_report)
        by_config = c.results(sid, bootstrap=100, seed=5, unit="configuration", aggregate="mean")
        self.assertEqual(by_config["report"]["unit"], "configuration")
        self.assertEqual(by_config["report"]["aggregate"], "mean")
        self.assertEqual(by_config["report"], json.loads(self.cli(
            "results", str(sid), "--format", "json", "--bootstrap", "100", "--seed", "5", "--unit", "configuration",
            "--aggregate", "mean")))

        # The CSV, header from the server: it must be `vigil export`'s file
        # byte for byte, and a local run's too (trials are pure functions of
        # their parameters).
        spec_file = os.path.join(self.dir, "spec.json")
        Path(spec_file).write_text(json.dumps(SPEC))
        local_csv = os.path.join(self.dir, "local.csv")
        run = subprocess.run([_env["VIGIL_CLI"], "sweep", "run", spec_file, "--out", local_csv, "--quiet",
                              "--threads", "1", "--map-path", _env["VIGIL_SHARED_MAPS_DIR"]],
                             capture_output=True, text=True, timeout=300)
        self.assertEqual(run.returncode, 0, run.stderr)

        py_csv = os.path.join(self.dir, "py.csv")
        cli_csv = os.path.join(self.dir, "cli.csv")
        self.assertEqual(c.export_csv(sid, py_csv), SPEC_TRIALS)
        self.cli("export", str(sid), "--out", cli_csv)
        py_bytes, cli_bytes = Path(py_csv).read_bytes(), Path(cli_csv).read_bytes()
        self.assertEqual(py_bytes.count(b"\n"), SPEC_TRIALS + 1)
        self.assertEqual(py_bytes, cli_bytes, "the Python export differs from `vigil export`")
        self.assertEqual(py_bytes, Path(local_csv).read_bytes(), "the service's rows differ from a local run")
        rows = list(csv.DictReader(io.StringIO(py_bytes.decode("utf-8"))))
        self.assertEqual([int(r["index"]) for r in rows], list(range(SPEC_TRIALS)))

        # The same table as a DataFrame: the CSV's columns, typed, holding
        # the CSV's values.
        df = c.trials(sid)
        self.assertEqual(list(df.columns), list(rows[0].keys()))
        self.assertEqual(len(df), SPEC_TRIALS)
        kinds = {col: str(t) for col, t in df.dtypes.items()}
        for col, want in {"n": "int64", "k": "int64", "repeat": "int64", "ttf": "int64", "index": "int64",
                          "seed": "uint64", "idleness": "float64", "max_idleness": "float64",
                          "comm_range": "float64", "pm": "bool", "found": "bool", "found_step": "Int64",
                          "steps": "int64", "inertia": "float64", "c1": "float64", "sebs_global": "bool", "map": "object",
                          "algorithm": "object", "node_idleness": "object", "roles": "object",
                          "role_switches": "int64", "give_up_after": "int64",
                          "robot_search_steps": "object"}.items():
            self.assertEqual(kinds[col], want, col)
        for i, r in enumerate(rows):
            t = df.iloc[i]
            self.assertEqual((t["map"], t["n"], t["k"], t["algorithm"], t["pm"], t["seed"], t["ttf"], t["found"]),
                             (r["map"], int(r["n"]), int(r["k"]), r["algorithm"], r["pm"] == "true", int(r["seed"]),
                              int(r["ttf"]), r["found"] == "true"))
            self.assertEqual(t["idleness"], float(r["idleness"]))
            self.assertEqual(t["comm_range"], 4.0)
            self.assertEqual(t["inertia"], float(r["inertia"]))
            self.assertEqual(t["found_step"] is pd.NA, r["found_step"] == "")
            self.assertEqual((t["roles"], t["role_switches"]), (r["roles"], int(r["role_switches"])))
        narrow = c.trials(sid, columns=["k", "idleness", "found"])
        self.assertEqual(list(narrow.columns), ["k", "idleness", "found"])
        self.assertTrue(narrow.equals(df[["k", "idleness", "found"]]))
        # Results' parameters are numbers: comm_range in metres.
        for section in ("success", "fisher", "mann_whitney_by_range"):
            self.assertTrue(results["report"][section], section)
            for row in results["report"][section]:
                self.assertIsInstance(row["comm_range"], (int, float), section)
                self.assertEqual(row["comm_range"], 4, section)

        # The typed columns agree with the CSV rows they came from.
        typed = list(c.trial_results(sid, timeout=WAIT_SECONDS))
        self.assertEqual([t["index"] for t in typed], list(range(SPEC_TRIALS)))
        for t, r in zip(typed, rows):
            self.assertEqual((t["map"], t["k"], t["algorithm"], str(t["seed"]), str(t["ttf"])),
                             (r["map"], int(r["k"]), r["algorithm"], r["seed"], r["ttf"]))
            self.assertEqual(t["found"], r["found"] == "true")

    def test_export_refuses_a_missing_header(self):
        self.start_server()
        c = self.client()
        with self.assertRaises(ValueError):
            c.export_csv(1, os.path.join(self.dir, "x.csv"), header="")


class ErrorsTest(VigildTestCase):
    def setUp(self):
        super().setUp()
        self.start_server()
        self.c = self.client()

    def test_invalid_spec_is_invalid_argument_naming_the_field(self):
        bad = json.loads(json.dumps(SPEC))
        bad["maps"][0]["map"] = "no-such-map-atlantis"
        with self.assertRaises(VigilError) as cm:
            self.c.submit(spec=bad)
        self.assertEqual(cm.exception.code, "INVALID_ARGUMENT")
        self.assertIn("/maps/0/map", cm.exception.message)
        self.assertIn("no-such-map-atlantis", cm.exception.message)
        self.assertEqual(self.c.list(), [], "a rejected spec queued something")

    def test_spec_text_is_sent_as_is(self):
        # A repeated key survives only as text; the server must see it.
        text = json.dumps(SPEC)[:-1] + ', "repeats": 2}'
        with self.assertRaises(VigilError) as cm:
            self.c.submit(spec=text)
        self.assertEqual(cm.exception.code, "INVALID_ARGUMENT")
        self.assertIn("repeats", cm.exception.message)

    def test_unknown_preset(self):
        with self.assertRaises(VigilError) as cm:
            self.c.submit(preset="no-such-preset")
        self.assertEqual(cm.exception.code, "INVALID_ARGUMENT")

    def test_spec_and_preset_are_exclusive(self):
        with self.assertRaises(ValueError):
            self.c.submit(spec=SPEC, preset="demo")
        with self.assertRaises(ValueError):
            self.c.submit()

    def test_nonexistent_sweep_is_not_found(self):
        for call in (lambda: self.c.get(987654), lambda: self.c.cancel(987654),
                     lambda: self.c.results(987654), lambda: list(self.c.watch(987654, timeout=WAIT_SECONDS))):
            with self.assertRaises(VigilError) as cm:
                call()
            self.assertEqual(cm.exception.code, "NOT_FOUND")

    def test_unreachable_server_is_unavailable(self):
        self.address = "127.0.0.1:1"
        c = self.client(timeout=5)
        with self.assertRaises(VigilError) as cm:
            c.get(1)
        self.assertEqual(cm.exception.code, "UNAVAILABLE")


class CancelAndMapsTest(VigildTestCase):
    def test_cancel_without_workers(self):
        self.start_server()
        c = self.client()
        sid = c.submit(spec=SPEC)["id"]
        cancelled = c.cancel(sid)
        self.assertEqual(cancelled["state"], "cancelled")
        self.assertEqual(cancelled["done_before_cancel"], 0)
        self.assertEqual(c.wait(sid, timeout=WAIT_SECONDS)["state"], "cancelled")

    def test_maps_lists_cumberland_and_its_sources(self):
        self.start_server()
        maps = {m["name"]: m for m in self.client().maps()}
        self.assertIn("cumberland", maps)
        cumberland = maps["cumberland"]
        self.assertEqual(cumberland["error"], "")
        self.assertGreater(cumberland["nodes"], 0)
        self.assertIn("open", [s["name"] for s in cumberland["sources"]])


class StandardServicesTest(VigildTestCase):
    def setUp(self):
        super().setUp()
        self.start_server()
        self.channel = self.client().channel

    def test_health_is_serving(self):
        check = self.channel.unary_unary("/grpc.health.v1.Health/Check",
                                         request_serializer=health_pb2.HealthCheckRequest.SerializeToString,
                                         response_deserializer=health_pb2.HealthCheckResponse.FromString)
        # The server as a whole ("" by the health protocol); vigild does not
        # register a status per service.
        resp = check(health_pb2.HealthCheckRequest(service=""), timeout=10)
        self.assertEqual(resp.status, health_pb2.HealthCheckResponse.SERVING)
        with self.assertRaises(grpc.RpcError) as cm:
            check(health_pb2.HealthCheckRequest(service="no.such.Service"), timeout=10)
        self.assertEqual(cm.exception.code(), grpc.StatusCode.NOT_FOUND)

    def test_reflection_lists_the_vigil_services(self):
        info = self.channel.stream_stream(
            "/grpc.reflection.v1alpha.ServerReflection/ServerReflectionInfo",
            request_serializer=reflection_pb2.ServerReflectionRequest.SerializeToString,
            response_deserializer=reflection_pb2.ServerReflectionResponse.FromString)
        responses = list(info(iter([reflection_pb2.ServerReflectionRequest(list_services="")]), timeout=10))
        self.assertEqual(len(responses), 1)
        names = {s.name for s in responses[0].list_services_response.service}
        for want in ("vigil.v1.SweepService", "vigil.v1.WorkerService", "vigil.v1.TrialService",
                     "vigil.v1.MapService"):
            self.assertIn(want, names)


class TokenTest(unittest.TestCase):
    """Where the client's token comes from, and that it goes out as
    `authorization: Bearer <token>` (an in-process server records it)."""

    def test_every_call_carries_the_bearer_token(self):
        from concurrent import futures
        pb2 = vigil_pb2
        seen = []

        def get_sweep(request, context):
            seen.append(dict(context.invocation_metadata()).get("authorization"))
            return pb2.GetSweepResponse(sweep=pb2.Sweep(id=request.id, state=pb2.SWEEP_STATE_DONE))

        handler = grpc.method_handlers_generic_handler("vigil.v1.SweepService", {
            "GetSweep": grpc.unary_unary_rpc_method_handler(
                get_sweep, request_deserializer=pb2.GetSweepRequest.FromString,
                response_serializer=pb2.GetSweepResponse.SerializeToString)})
        server = grpc.server(futures.ThreadPoolExecutor(max_workers=2), handlers=[handler])
        port = server.add_insecure_port("127.0.0.1:0")
        server.start()
        self.addCleanup(server.stop, None)
        with mock.patch.dict(os.environ, {}):
            os.environ.pop("VIGIL_TOKEN", None)
            os.environ.pop("VIGIL_TOKEN_FILE", None)
            with Client(f"127.0.0.1:{port}", token="s3cret") as c:
                self.assertEqual(c.get(7)["state"], "done")
                c.get(8)
            with Client(f"127.0.0.1:{port}") as c:
                c.get(9)
        self.assertEqual(seen, ["Bearer s3cret", "Bearer s3cret", None])

    def test_order_argument_then_env_then_file(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "token")
            Path(path).write_text("from-file\n")
            resolve = client_module._resolve_token
            with mock.patch.dict(os.environ, {"VIGIL_TOKEN": "from-env", "VIGIL_TOKEN_FILE": path}):
                self.assertEqual(resolve("from-arg"), "from-arg")
                self.assertEqual(resolve(None), "from-env")
            with mock.patch.dict(os.environ, {"VIGIL_TOKEN_FILE": path}):
                os.environ.pop("VIGIL_TOKEN", None)
                self.assertEqual(resolve(None), "from-file")
            with mock.patch.dict(os.environ, {"VIGIL_TOKEN_FILE": os.path.join(d, "missing")}):
                os.environ.pop("VIGIL_TOKEN", None)
                with self.assertRaises(VigilError) as cm:
                    resolve(None)
                self.assertEqual(cm.exception.code, "UNAUTHENTICATED")
            with mock.patch.dict(os.environ, {}):
                os.environ.pop("VIGIL_TOKEN", None)
                os.environ.pop("VIGIL_TOKEN_FILE", None)
                self.assertIsNone(resolve(None))


if __name__ == "__main__":
    unittest.main()
