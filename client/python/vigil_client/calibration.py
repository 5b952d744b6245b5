# Calibration: which reading of the model choices the paper leaves open
# (docs/MODEL.md) brings vigil's 34 numbers closest to the paper's.
#
# Design. A reading is a dict of trial parameters (inertia, pso_period,
# stand_still, ...). It is evaluated as one sweep on vigild: the paper
# preset's grid (every configuration, so the knees are computed over the
# same front) with fewer repeats, run by vigild's workers through
# vigil_client.optuna's ask-and-tell loop. The sweep's trial table goes to
# `vigil report` (the C++ report computes the 34 numbers; nothing here
# re-implements a statistic), whose comparison.json carries each number as
# a number beside the paper's. distance() turns that table into one
# continuous number, every claim scaled by the tolerance the report's own
# agree rule uses, so a term of 1 is "just at the edge of agreeing".
#
# Fitting noise is guarded against three ways: the search sees only the
# CALIBRATION claims (the HELD_OUT ones, HC-PSO's rank tests, are computed
# and recorded but never told to Optuna); the search runs on few repeats,
# and the winner and the default are then run again on fresh seeds with the
# paper's 15 repeats (validate()); and the default reading is the study's
# first trial, so "better than default" is measured on the same footing.
#
# The study lives in Optuna's storage (sqlite:///DIR/study.db): a stopped
# calibration resumes where it stopped (vigil_client.optuna.optimize), and
# each evaluated sweep's report stays in DIR/sweep-ID/ and is not made again.
from __future__ import annotations

import json
import math
import os
import subprocess
import time
from dataclasses import dataclass

from . import optuna as vo

# --- the open choices -----------------------------------------------------

# name: (kind, low or choices, high, default). Ranges bracket the default
# and the alternatives of docs/REPRODUCTION.md's sensitivity study.
SPACE = {
    "inertia": ("float", 0.3, 1.0, 0.7),
    "pso_period": ("int", 2, 10, 5),
    "ecoli_period": ("int", 2, 10, 5),
    "visit_radius": ("float", 0.25, 1.0, 0.5),
    "repulsion_radius": ("float", 1.0, 4.0, 2.0),
    "repulsion_cutoff": ("float", -45.0, -20.0, -30.0),
    "max_velocity": ("float", 1.0, 4.0, 2.0),
    "ecoli_step": ("float", 1.0, 4.0, 2.0),
    "stand_still": ("categorical", ("alone", "outweighs", "never"), None, "alone"),
    "ecoli_first_heading": ("categorical", ("estimate", "random"), None, "estimate"),
    "return_target": ("categorical", ("straight", "path"), None, "straight"),
}

DEFAULT_READING = {name: spec[3] for name, spec in SPACE.items()}


def suggest(trial, space=SPACE) -> dict:
    """A reading from an Optuna trial (floats rounded to 3 decimals, so the
    trial table and the preset hold the value Optuna was told about)."""
    reading = {}
    for name, (kind, low, high, _) in space.items():
        if kind == "float":
            reading[name] = round(trial.suggest_float(name, low, high), 3)
        elif kind == "int":
            reading[name] = trial.suggest_int(name, low, high)
        else:
            reading[name] = trial.suggest_categorical(name, list(low))
    return reading


# --- the distance ---------------------------------------------------------

# The held-out claims: HC-PSO Search Skew against 50/50 (TTF and idleness),
# the paper's rank tests. Never told to Optuna.
HELD_OUT = (
    "pm_true.hcpso.ttf_change", "pm_true.hcpso.ttf_u", "pm_true.hcpso.ttf_p", "pm_true.hcpso.ttf_r",
    "pm_true.hcpso.idleness_u", "pm_true.hcpso.idleness_p", "pm_true.hcpso.idleness_r",
)
# Not a model number: the bootstrap's resample count is the analysis's setting.
EXCLUDED = ("bootstrap",)

CAP = 3.0          # no one number counts more than three tolerances
KNEE_MISS = 2.0    # a knee elsewhere counts as a number two tolerances off
P_FLOOR = 1e-6     # p values below this are taken as this (log scale)

# Tolerances of the report's agree rules (report/paper_claims.cc).
RATE_TOL = 0.10     # knee and front rates: 10 points
SUCCESS_TOL = 0.05  # success rates: 5 points
CHANGE_TOL = 0.10   # median change: 10 points
R_TOL = 0.10        # rank-biserial r
U_TOL = 0.05        # U as a share of n1 n2
P_DECADE = 1.0      # p: one decade on a log10 scale
OR_FACTOR = 2.0     # odds ratio: a factor of 2


def _capped(x: float) -> float:
    return CAP if not math.isfinite(x) else min(CAP, abs(x))


def claim_term(claim: dict, unit: str = "trial") -> float | None:
    """How far vigil's value is from the paper's, in tolerances (0 = the
    same, 1 = at the edge of the report's agree rule, at most CAP), for one
    claim of comparison.json; the mean over ranges for a per-range claim.
    None when the data cannot answer (n/a)."""
    kind = claim["kind"]
    vigil = claim["vigil"][unit]
    if kind == "knee":
        if vigil["verdict"] == "n/a":
            return None
        return 0.0 if vigil["verdict"] == "agrees" else KNEE_MISS
    paper = claim["paper_value"]
    terms = []
    for case in vigil["cases"]:
        if case["verdict"] == "n/a":
            continue
        v = case["number"]
        if v is None:  # infinite (an odds ratio with no failures)
            terms.append(CAP)
            continue
        if kind in ("knee_rate", "front_rate"):
            t = (v - paper) / RATE_TOL
        elif kind == "success_rate":
            t = (v - paper) / SUCCESS_TOL
        elif kind == "median_change":
            t = (v - paper) / CHANGE_TOL
        elif kind == "mw_r":
            t = (v - paper) / R_TOL
        elif kind == "mw_u":
            # As a share of the pairs: vigil's n1 n2 is never the paper's.
            t = (v / case["n1_times_n2"] - paper / claim["paper_n1_times_n2"]) / U_TOL if case["n1_times_n2"] else CAP
        elif kind in ("mw_p", "fisher_p"):
            lv, lp = math.log10(max(v, P_FLOOR)), math.log10(max(paper, P_FLOOR))
            t = max(0.0, lv - lp) if claim["paper_below"] else (lv - lp) / P_DECADE
        elif kind == "bootstrap":  # the analysis's setting (EXCLUDED from both sets)
            t = 0.0 if v == paper else CAP
        elif kind == "fisher_or":
            t = math.log(v / paper) / math.log(OR_FACTOR) if v > 0 else CAP
        else:
            raise ValueError(f"claim {claim['id']}: unknown kind '{kind}'")
        terms.append(_capped(t))
    return sum(terms) / len(terms) if terms else None


@dataclass
class Score:
    """A report's distance to the paper over a set of claims, and how many
    of them agree by the report's rule."""

    distance: float   # mean term over the answered claims
    agree: int
    total: int        # claims in the set
    answered: int     # claims with a term (not n/a)

    def as_dict(self):
        return {"distance": self.distance, "agree": self.agree, "total": self.total, "answered": self.answered}


def claim_sets(comparison: dict) -> dict:
    """{"calibration": [ids], "held_out": [ids]} over comparison.json's claims."""
    ids = [c["id"] for c in comparison["claims"]]
    unknown = [i for i in HELD_OUT if i not in ids]
    if unknown:
        raise ValueError(f"comparison.json: no claim '{unknown[0]}' (HELD_OUT names it)")
    return {"calibration": [i for i in ids if i not in HELD_OUT and i not in EXCLUDED],
            "held_out": [i for i in ids if i in HELD_OUT]}


def score(comparison: dict, ids, unit: str = "trial") -> Score:
    by_id = {c["id"]: c for c in comparison["claims"]}
    terms, agree = [], 0
    for i in ids:
        c = by_id[i]
        t = claim_term(c, unit)
        if t is not None:
            terms.append(t)
        agree += c["vigil"][unit]["verdict"] == "agrees"
    distance = sum(terms) / len(terms) if terms else math.inf
    return Score(distance, agree, len(ids), len(terms))


def knees(comparison: dict, unit: str = "trial") -> dict:
    """{claim id: (vigil's knee, paper's knee, agrees)} for the 8 knee claims."""
    return {c["id"]: (c["vigil"][unit]["value"], c["paper"], c["vigil"][unit]["verdict"] == "agrees")
            for c in comparison["claims"] if c["kind"] == "knee"}


def summarize(comparison: dict) -> dict:
    """Everything docs/CALIBRATION.md's table needs of one report."""
    sets = claim_sets(comparison)
    out = {}
    for unit in comparison["units"]:
        all_ids = [c["id"] for c in comparison["claims"]]
        out[unit] = {
            "calibration": score(comparison, sets["calibration"], unit).as_dict(),
            "held_out": score(comparison, sets["held_out"], unit).as_dict(),
            "all_34_agree": score(comparison, all_ids, unit).agree,
            "knees_agree": sum(1 for _, _, ok in knees(comparison, unit).values() if ok),
            "knees": {k: v[0] for k, v in knees(comparison, unit).items()},
        }
    return out


# --- running readings -----------------------------------------------------


def paper_subset(vigil: str, repeats: int, base_seed: int | None = None, without=()) -> dict:
    """The paper preset (`vigil sweep preset paper`) as a subset with
    `repeats` repeats: every configuration of its grid but the (map, N)
    groups `without` names ([("office", 20)]). base_seed None keeps the
    preset's."""
    preset = json.loads(subprocess.run([vigil, "sweep", "preset", "paper"], check=True, capture_output=True,
                                       text=True).stdout)
    subset = {k: preset[k] for k in ("maps", "grid", "fixed") if k in preset}
    maps = []
    for m in subset["maps"]:
        n = [x for x in m["n"] if (m["map"], x) not in set(without)]
        if n:
            maps.append(dict(m, n=n))
    unknown = set(without) - {(m["map"], x) for m in subset["maps"] for x in m["n"]}
    if unknown:
        raise ValueError(f"without: the paper preset has no group {sorted(unknown)[0]}")
    subset["maps"] = maps
    subset["repeats"] = repeats
    subset["base_seed"] = preset["base_seed"] if base_seed is None else base_seed
    return subset


def run_report(vigil: str, evaluation: vo.Evaluation, out_dir: str, bootstrap: int, seed: int = 1,
               threads: int = 1) -> dict:
    """`vigil report` of an evaluation's trials into out_dir (kept: a
    report already there is read, not made again); its comparison.json."""
    path = os.path.join(out_dir, "comparison.json")
    if not os.path.exists(path):
        os.makedirs(out_dir, exist_ok=True)
        csv_path = os.path.join(out_dir, "trials.csv")
        with open(csv_path, "w", encoding="utf-8") as f:
            f.write(evaluation.csv())
        run = subprocess.run([vigil, "report", csv_path, "--out", out_dir, "--bootstrap", str(bootstrap),
                              "--seed", str(seed), "--threads", str(threads)], capture_output=True, text=True)
        if run.returncode != 0:
            raise RuntimeError(f"vigil report {csv_path} exited {run.returncode}: {run.stderr.strip()}")
        os.remove(csv_path)  # the trials stay on vigild; the report is what is kept
    with open(path, encoding="utf-8") as f:
        return json.load(f)


class Calibration:
    """A calibration study: readings from `space` evaluated on `subset` by
    vigild, told to Optuna as their distance over the calibration claims.
    Every evaluated reading's summary (both claim sets, every unit) goes to
    out_dir/evaluations.jsonl, keyed by its Optuna trial number."""

    def __init__(self, client, vigil: str, out_dir: str, subset: dict, bootstrap: int = 200,
                 space=SPACE, report_threads: int = 1):
        self.client, self.vigil, self.out_dir, self.subset = client, vigil, out_dir, subset
        self.bootstrap, self.space, self.report_threads = bootstrap, space, report_threads
        self.by_sweep = {}  # sweep id -> summary, for the callback
        os.makedirs(out_dir, exist_ok=True)

    def values(self, evaluation: vo.Evaluation) -> float:
        start = time.monotonic()
        comparison = run_report(self.vigil, evaluation, os.path.join(self.out_dir, f"sweep-{evaluation.sweep_id}"),
                                self.bootstrap, threads=self.report_threads)
        summary = summarize(comparison)
        summary["report_seconds"] = round(time.monotonic() - start, 2)
        self.by_sweep[evaluation.sweep_id] = summary
        return summary["trial"]["calibration"]["distance"]

    def record(self, study, frozen):
        sid = frozen.user_attrs.get(vo.ATTR_SWEEP)
        line = {"number": frozen.number, "state": frozen.state.name, "params": reading_of(frozen), "sweep": sid,
                "value": frozen.value, "summary": self.by_sweep.get(sid),
                "error": frozen.user_attrs.get(vo.ATTR_ERROR)}
        with open(os.path.join(self.out_dir, "evaluations.jsonl"), "a", encoding="utf-8") as f:
            f.write(json.dumps(line, sort_keys=True) + "\n")

    def study(self, storage: str, name: str = "calibration", seed: int = 1):
        """The Optuna study (TPE, minimising the distance), created or
        loaded from `storage`; a new one has the default reading enqueued
        as its first trial."""
        import optuna

        study = optuna.create_study(study_name=name, storage=storage, direction="minimize", load_if_exists=True,
                                    sampler=optuna.samplers.TPESampler(seed=seed, n_startup_trials=8))
        if not study.get_trials(deepcopy=False):
            study.enqueue_trial({k: DEFAULT_READING[k] for k in self.space})
        return study

    def run(self, study, n_trials: int, batch_size: int = 1, timeout: float | None = None):
        """Evaluates until the study holds n_trials trials (resumes a
        stopped one). batch_size 1: each reading is its own sweep of the
        whole subset, which keeps every worker busy; with two batches in
        flight the next sweep runs while this one's report is made."""
        return vo.optimize(study, self.client, lambda t: suggest(t, self.space), self.subset, n_trials,
                           batch_size=batch_size, values=self.values, name="calibration", timeout=timeout,
                           callbacks=[self.record])


def reading_of(frozen) -> dict:
    """The reading a trial was evaluated with, as submitted (floats rounded
    by suggest(); Optuna's own params keep the unrounded draw)."""
    return dict(frozen.user_attrs.get(vo.ATTR_PARAMS) or frozen.params)


def validate(client, vigil: str, readings: dict, subset: dict, out_dir: str, bootstrap: int = 10000,
             timeout: float | None = None) -> dict:
    """Runs each named reading on `subset` (fresh seeds, the paper's
    repeats), all sweeps queued at once, and summarises its report:
    {name: {"params", "sweep", "seconds", "summary"}}."""
    names = list(readings)
    start = time.monotonic()
    batch = vo.ConfigurationBatch(client, [readings[n] for n in names], subset, name="validate", separate=True)
    out = {}
    for i, evaluation in batch.as_completed(timeout):
        same = [n for n, slot in zip(names, batch.slot) if slot == i]  # two names may share one reading
        if evaluation.error:
            raise RuntimeError(f"validation of {same[0]}: {evaluation.error}")
        ran = time.monotonic() - start
        comparison = run_report(vigil, evaluation, os.path.join(out_dir, f"validate-{same[0]}"), bootstrap,
                                threads=2)
        for n in same:
            out[n] = {"params": readings[n], "sweep": evaluation.sweep_id, "seconds": round(ran, 1),
                      "summary": summarize(comparison)}
    return {n: out[n] for n in names}
