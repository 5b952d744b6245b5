#!/usr/bin/env python3
"""vigild's REST API for tests/slurm/run_test.sh, where a shell loop of curl
calls would be too slow to catch a worker midway.

  rest_probe.py midway BASE TOKEN_FILE SWEEP WORKER_NAME JOB SECONDS
      Waits until the worker named WORKER_NAME has a done trial and holds at
      least two leases (each checked live with GetTrial, since the trial
      table may be a second old), then runs `scancel JOB` at once and prints
      `DONE TOTAL INDEX...`: the sweep's counts just after, and the trials
      the worker held. Exit 1 if that does not happen
      within SECONDS.
  rest_probe.py finished-by BASE TOKEN_FILE SWEEP WORKER_NAME INDEX...
      For each trial INDEX: its state and whether WORKER_NAME or another
      worker holds or finished it. Prints `NOT_DONE BY_OTHERS`.
"""
import json
import subprocess
import sys
import time
import urllib.parse
import urllib.request


class Rest:
    def __init__(self, base, token_file):
        self.base = base.rstrip("/")
        with open(token_file) as f:
            self.token = f.read().strip()

    def get(self, path):
        req = urllib.request.Request(self.base + path, headers={"Authorization": "Bearer " + self.token})
        with urllib.request.urlopen(req, timeout=10) as resp:
            return json.load(resp)

    def worker(self, name):
        for w in self.get("/api/v1/workers")["workers"]:
            if w["name"] == name:
                return w
        return None

    def trial(self, sweep, index):
        return self.get(f"/api/v1/sweeps/{sweep}/trials/{index}")["trial"]

    def rows(self, sweep, filter_expr):
        q = urllib.parse.quote(filter_expr)
        return self.get(f"/api/v1/sweeps/{sweep}/trials?page_size=1000&filter={q}")["trials"]


def midway(rest, sweep, name, job, seconds):
    deadline = time.time() + seconds
    while time.time() < deadline:
        w = rest.worker(name)
        if w is not None and w["done"] >= 1 and w["leased"] >= 2:
            wid = str(w["id"])
            held = []
            for row in rest.rows(sweep, f"worker={name};state=leased"):
                t = rest.trial(sweep, row["index"])
                if t["state"] == "leased" and t["worker"] == wid:
                    held.append(row["index"])
            if len(held) >= 2:
                subprocess.run(["scancel", job], check=True)
                sweep_now = rest.get(f"/api/v1/sweeps/{sweep}")["sweep"]
                print(sweep_now["done"], sweep_now["total"], " ".join(str(i) for i in held))
                return 0
        time.sleep(0.02)
    print(f"worker {name} never had a trial done and two leased within {seconds} s", file=sys.stderr)
    return 1


def finished_by(rest, sweep, name, indices):
    w = rest.worker(name)
    if w is None:
        print(f"no worker named {name}", file=sys.stderr)
        return 1
    not_done = by_others = 0
    for i in indices:
        t = rest.trial(sweep, i)
        if t["state"] != "done":
            not_done += 1
        elif t["worker"] != str(w["id"]):
            by_others += 1
    print(not_done, by_others)
    return 0


def main(argv):
    if len(argv) == 8 and argv[1] == "midway":
        return midway(Rest(argv[2], argv[3]), argv[4], argv[5], argv[6], float(argv[7]))
    if len(argv) >= 6 and argv[1] == "finished-by":
        return finished_by(Rest(argv[2], argv[3]), argv[4], argv[5], argv[6:])
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv))
