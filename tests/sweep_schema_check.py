#!/usr/bin/env python3
"""The sweep-spec JSON Schema (docs/sweep-spec.schema.json) and vigil's own
validator must agree: every spec here is accepted by both or refused by
both (vigil also refuses what a schema cannot express, listed separately).
Run by CTest with the path of the vigil binary."""
import json, os, subprocess, sys, tempfile

import jsonschema

vigil, schema_path, maps = sys.argv[1], sys.argv[2], sys.argv[3]
schema = json.load(open(schema_path))
jsonschema.Draft202012Validator.check_schema(schema)
validator = jsonschema.Draft202012Validator(schema)


def vigil_accepts(spec):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(spec, f)
    try:
        r = subprocess.run([vigil, "sweep", "expand", f.name, "--map-path", maps],
                           capture_output=True, text=True)
    finally:
        os.unlink(f.name)
    if r.returncode not in (0, 3):
        raise SystemExit(f"vigil exited {r.returncode}: {r.stderr}")
    return r.returncode == 0


def preset(name):
    return json.loads(subprocess.run([vigil, "sweep", "preset", name], capture_output=True,
                                     text=True, check=True).stdout)


base = preset("demo")
good = [preset("paper"), base,
        dict(base, grid=dict(base["grid"], k={"from": 0, "to": 6, "step": 2})),
        dict(base, grid=dict(base["grid"], comm_range={"from": 1.5, "to": 3.5, "step": 0.5})),
        dict(base, fixed={"steps": 1000, "c2": 2.0}),
        dict(base, maps=[{"map": "cumberland", "n": [6, 12]}]),
        dict(base, variants=[{"roles": "static"},
                             {"roles": "give-up", "give_up_after": [100, 300], "k": [2, 6]},
                             {"roles": "recruit", "recruit_rssi": {"from": -60, "to": -45, "step": 15}, "k": 1}])]
bad = [dict(base, bogus=1),
       {k: v for k, v in base.items() if k != "base_seed"},
       dict(base, repeats=0),
       dict(base, base_seed=-1),
       dict(base, maps=[]),
       dict(base, maps=[{"map": "cumberland"}]),
       dict(base, maps=[{"map": "../etc", "n": [6]}]),
       dict(base, maps=[{"map": "cumberland", "n": [0]}]),
       dict(base, grid=dict(base["grid"], n=[6])),
       dict(base, grid=dict(base["grid"], seed=[1])),
       dict(base, grid={"algorithm": ["pso"]}),
       dict(base, grid=dict(base["grid"], algorithm=[])),
       dict(base, grid=dict(base["grid"], comm_range={"from": 1, "to": 2, "step": 0})),
       dict(base, fixed={"k": 3}),
       dict(base, description="d" * 10001),
       dict(base, variants=[]),
       dict(base, variants=["give-up"]),
       dict(base, variants=[{"n": [6]}]),
       dict(base, variants=[{"give_up_after": []}]),
       dict(base, variants=[{"roles": "give-up", "k": "some"}])]
# Refused by vigil only: rules about values that a schema cannot know.
vigil_only = [dict(base, grid=dict(base["grid"], k=[7])),
              dict(base, fixed={"steps": 500}),  # the onset window (400..600) would not fit
              dict(base, grid=dict(base["grid"], onset_max=[500, 2500])),  # 2500 is past steps (2000)
              dict(base, grid=dict(base["grid"], algorithm=["aco"])),
              dict(base, grid=dict(base["grid"], comm_range=[-1])),
              dict(base, maps=[{"map": "cumberland", "n": [6], "sources": ["basement"]}]),
              dict(base, variants=[{"pm": True}]),  # also an axis of the grid
              dict(base, variants=[{"roles": "give-up", "k": [7]}]),
              dict(base, variants=[{"roles": "static"}, {"roles": ["static", "give-up"]}])]  # they share the static trials

failures = 0
for spec in good:
    errors = list(validator.iter_errors(spec))
    if errors or not vigil_accepts(spec):
        failures += 1
        print("should be accepted:", json.dumps(spec)[:200], [e.message for e in errors])
for spec in bad:
    if validator.is_valid(spec) or vigil_accepts(spec):
        failures += 1
        print("should be refused by both:", json.dumps(spec)[:200])
for spec in vigil_only:
    if not validator.is_valid(spec) or vigil_accepts(spec):
        failures += 1
        print("should pass the schema and be refused by vigil:", json.dumps(spec)[:200])
total = len(good) + len(bad) + len(vigil_only)
print(f"{total - failures} passed, {failures} failed")
sys.exit(1 if failures else 0)
