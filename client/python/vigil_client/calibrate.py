# `python3 -m vigil_client.calibrate`: the calibration of docs/CALIBRATION.md
# against a running vigild and its workers. Searches the open model choices
# (vigil_client.calibration.SPACE) with Optuna's TPE on the paper grid at
# --repeats repeats, then (unless --validate-repeats 0) runs the default and
# the best reading again on fresh seeds with the paper's 15 repeats. Writes
# into --out: study.db (Optuna's storage; run the same command again to
# resume), evaluations.jsonl (one line per evaluated reading), sweep-ID/
# and validate-NAME/ (each `vigil report`), calibration.json (the summary)
# and paper-calibrated.json (the paper preset with the best reading fixed).
# Prints the table docs/CALIBRATION.md shows. Exit 0 when done, 1 when a
# call or sweep failed, 2 on bad arguments.
import argparse
import json
import logging
import os
import sys
import time

from . import calibration as cal
from .client import Client, VigilError


def _parser():
    p = argparse.ArgumentParser(prog="python3 -m vigil_client.calibrate",
                                description="Calibrate vigil's open model choices against the paper's 34 numbers.")
    p.add_argument("--server", default=os.environ.get("VIGIL_SERVER", "127.0.0.1:50051"))
    p.add_argument("--vigil", default=os.environ.get("VIGIL_CLI", "vigil"), help="the vigil CLI (for `vigil report`)")
    p.add_argument("--out", required=True, help="folder for the study and its reports (made if missing)")
    p.add_argument("--trials", type=int, default=24, help="evaluations in the study, the default reading first")
    p.add_argument("--repeats", type=int, default=None,
                   help="repeats per evaluation (default: 2 on the paper grid, the --subset's own)")
    p.add_argument("--base-seed", type=int, default=None, help="the search's base seed (default: the preset's)")
    p.add_argument("--bootstrap", type=int, default=200, help="resamples of each search report")
    p.add_argument("--validate-repeats", type=int, default=15, help="0: no validation run")
    p.add_argument("--validate-seed", type=int, default=20261224, help="base seed of the validation (fresh seeds)")
    p.add_argument("--validate-bootstrap", type=int, default=10000)
    p.add_argument("--sampler-seed", type=int, default=1)
    p.add_argument("--only", help="comma-separated choices to search (default: all of SPACE)")
    p.add_argument("--subset", help="a JSON file: the subset to search on instead of the paper grid "
                                    "(maps, grid, fixed; --repeats and --base-seed override its own)")
    p.add_argument("--without", action="append", default=[], metavar="MAP:N",
                   help="leave the (map, N) group out of the search's paper grid (repeatable; e.g. office:20)")
    p.add_argument("--validate-on", choices=("paper", "subset"), default="paper",
                   help="validate on the whole paper grid (default) or on the search's subset")
    p.add_argument("--timeout", type=float, default=None, help="seconds to wait for one sweep's results")
    return p


def table(result: dict) -> str:
    """The markdown table of default vs best."""
    rows = ["| reading | where | distance (calibration, 26) | agree (calibration) | distance (held out, 7) | "
            "agree (held out) | of 34 agree | knees agree (of 8) |", "|---|---|---|---|---|---|---|---|"]
    for where in ("search", "validation"):
        for name in ("default", "best"):
            s = (result.get(where) or {}).get(name)
            if not s:
                continue
            t = s["summary"]["trial"]
            c, h = t["calibration"], t["held_out"]
            rows.append(f"| {name} | {where} | {c['distance']:.3f} | {c['agree']} of {c['total']} | "
                        f"{h['distance']:.3f} | {h['agree']} of {h['total']} | {t['all_34_agree']} | "
                        f"{t['knees_agree']} |")
    return "\n".join(rows)


def main(argv=None) -> int:
    args = _parser().parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    import optuna

    optuna.logging.set_verbosity(optuna.logging.WARNING)
    space = cal.SPACE
    if args.only:
        names = args.only.split(",")
        bad = [n for n in names if n not in cal.SPACE]
        if bad:
            print(f"--only: '{bad[0]}' is not an open choice ({', '.join(cal.SPACE)})", file=sys.stderr)
            return 2
        space = {n: cal.SPACE[n] for n in names}
    os.makedirs(args.out, exist_ok=True)
    try:
        if args.subset:
            with open(args.subset, encoding="utf-8") as f:
                subset = json.load(f)
            search_subset = dict(subset)
            if args.repeats is not None:
                search_subset["repeats"] = args.repeats
            search_subset.setdefault("repeats", 1)
            if args.base_seed is not None:
                search_subset["base_seed"] = args.base_seed
            search_subset.setdefault("base_seed", 1)
        else:
            without = []
            for w in args.without:
                name, _, n = w.partition(":")
                if not n.isdigit():
                    print(f"--without: '{w}' is not MAP:N", file=sys.stderr)
                    return 2
                without.append((name, int(n)))
            search_subset = cal.paper_subset(args.vigil, args.repeats or 2, args.base_seed, without)
        with Client(args.server) as client:
            calib = cal.Calibration(client, args.vigil, args.out, search_subset, bootstrap=args.bootstrap, space=space)
            study = calib.study("sqlite:///" + os.path.abspath(os.path.join(args.out, "study.db")),
                                seed=args.sampler_seed)
            start = time.monotonic()
            calib.run(study, args.trials, timeout=args.timeout)
            search_seconds = time.monotonic() - start
            done = [t for t in study.get_trials() if t.state.name == "COMPLETE"]
            if not done:
                print("no evaluation completed (see evaluations.jsonl)", file=sys.stderr)
                return 1
            lines = {}
            path = os.path.join(args.out, "evaluations.jsonl")
            with open(path, encoding="utf-8") as f:
                for line in f:
                    e = json.loads(line)
                    if e["summary"]:
                        lines[e["number"]] = e
            default_trial = study.get_trials()[0]
            best = study.best_trial
            result = {
                "subset": {"repeats": search_subset["repeats"], "base_seed": search_subset["base_seed"],
                           "trials_per_evaluation": None},
                "space": {k: list(v) for k, v in space.items()},
                "evaluations": len(done),
                "search_seconds_this_run": round(search_seconds, 1),
                "search": {},
            }
            for name, t in (("default", default_trial), ("best", best)):
                if t.number in lines:
                    result["search"][name] = {"number": t.number, "params": cal.reading_of(t),
                                              "sweep": lines[t.number]["sweep"],
                                              "summary": lines[t.number]["summary"]}
            sweep = client.get(best.user_attrs[cal.vo.ATTR_SWEEP])
            result["subset"]["trials_per_evaluation"] = sweep["total"]
            if args.validate_repeats > 0:
                on = search_subset if args.validate_on == "subset" else cal.paper_subset(args.vigil, 1)
                full = dict(on, repeats=args.validate_repeats, base_seed=args.validate_seed)
                start = time.monotonic()
                readings = {"default": {k: cal.DEFAULT_READING[k] for k in space}, "best": cal.reading_of(best)}
                result["validation"] = cal.validate(client, args.vigil, readings, full, args.out,
                                                    bootstrap=args.validate_bootstrap, timeout=args.timeout)
                result["validation_seconds"] = round(time.monotonic() - start, 1)
            preset = json.loads(cal.subprocess.run([args.vigil, "sweep", "preset", "paper"], check=True,
                                                   capture_output=True, text=True).stdout)
            preset["name"] = "paper-calibrated"
            preset["fixed"] = dict(preset.get("fixed", {}), **cal.reading_of(best))
            with open(os.path.join(args.out, "paper-calibrated.json"), "w", encoding="utf-8") as f:
                json.dump(preset, f, indent=2)
                f.write("\n")
    except (VigilError, RuntimeError, OSError, ValueError) as e:
        print(f"calibrate: {e}", file=sys.stderr)
        return 1
    with open(os.path.join(args.out, "calibration.json"), "w", encoding="utf-8") as f:
        json.dump(result, f, indent=2, sort_keys=True)
        f.write("\n")
    print(table(result))
    print(f"best reading (trial {best.number}): {json.dumps(cal.reading_of(best), sort_keys=True)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
