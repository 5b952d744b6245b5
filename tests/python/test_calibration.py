# vigil_client.calibration against a real vigild and two vigil-workers,
# with `vigil report` computing the numbers: the distance's scales on a
# hand-made comparison, then a calibration of three evaluations on a tiny
# subset (Cumberland N = 6, two ranges, 600 steps, one repeat: 84 trials an
# evaluation), resumed to four, and validated on fresh seeds.
import contextlib
import io
import json
import math
import os
import subprocess

import optuna

from vigil_client import calibrate
from vigil_client import calibration as cal
from vigild_harness import ENV, VigildTestCase

optuna.logging.set_verbosity(optuna.logging.WARNING)

SUBSET = {
    "maps": [{"map": "cumberland", "n": [6], "sources": ["open"]}],
    "grid": {"k": "all", "algorithm": ["pso", "hcpso", "ecoli"], "comm_range": [2.5, 4], "pm": [True, False]},
    "fixed": {"steps": 600, "onset_min": 200, "onset_max": 300},
    "repeats": 1,
    "base_seed": 5,
}
TRIALS_PER_EVALUATION = 7 * 3 * 2 * 2  # k 0..6 x algorithms x ranges x PM


def claim(kind, paper, cases, **extra):
    """A comparison.json claim with trial-unit cases [(number, verdict)]."""
    return dict({"id": kind, "kind": kind, "paper_value": paper, "paper_below": False,
                 "vigil": {"trial": {"verdict": "differs", "value": "",
                                     "cases": [{"number": n, "verdict": v, "n1_times_n2": extra.get("pairs", 0)}
                                               for n, v in cases]}}}, **extra)


class DistanceTest(VigildTestCase):
    def test_each_kind_is_scaled_by_its_agree_tolerance(self):
        near = lambda a, b: self.assertAlmostEqual(a, b, places=9)
        near(cal.claim_term(claim("knee_rate", 0.52, [(0.62, "differs")])), 1.0)  # 10 points
        near(cal.claim_term(claim("success_rate", 0.77, [(0.67, "differs")])), 2.0)  # 5 points a tolerance
        near(cal.claim_term(claim("mw_r", 0.152, [(0.352, "differs")])), 2.0)
        near(cal.claim_term(claim("mw_p", 0.3, [(0.03, "differs")])), 1.0)  # a decade
        near(cal.claim_term(claim("fisher_or", 31.7, [(63.4, "differs")])), 1.0)  # a factor of 2
        near(cal.claim_term(claim("fisher_or", 31.7, [(None, "differs")])), cal.CAP)  # OR = inf
        near(cal.claim_term(claim("knee_rate", 0.0, [(1.0, "differs")])), cal.CAP)  # capped
        # A bound: below it is 0; above it, decades over the bound.
        below = claim("mw_p", 0.001, [(0.0004, "agrees"), (0.01, "differs")], paper_below=True)
        near(cal.claim_term(below), 0.5)  # the mean over ranges of 0 and 1
        # U as a share of the pairs, against the paper's share of 170,100.
        u = claim("mw_u", 72101, [(0.5 * 18900, "differs")], pairs=18900, paper_n1_times_n2=170100)
        near(cal.claim_term(u), abs(0.5 - 72101 / 170100) / 0.05)
        knee = {"id": "k", "kind": "knee", "vigil": {"trial": {"verdict": "differs", "value": "x", "cases": []}}}
        self.assertEqual(cal.claim_term(knee), cal.KNEE_MISS)
        knee["vigil"]["trial"]["verdict"] = "agrees"
        self.assertEqual(cal.claim_term(knee), 0.0)
        knee["vigil"]["trial"]["verdict"] = "n/a"
        self.assertIsNone(cal.claim_term(knee))
        self.assertIsNone(cal.claim_term(claim("mw_r", 0.1, [(None, "n/a")])))


    def test_the_paper_subset_is_the_presets_grid_without_the_groups_named(self):
        preset = json.loads(subprocess.run([ENV["VIGIL_CLI"], "sweep", "preset", "paper"], check=True,
                                           capture_output=True, text=True).stdout)
        sub = cal.paper_subset(ENV["VIGIL_CLI"], 2, None, [("office", 20)])
        self.assertEqual(sub["grid"], preset["grid"])
        self.assertEqual((sub["repeats"], sub["base_seed"]), (2, preset["base_seed"]))
        self.assertEqual([(m["map"], m["n"]) for m in sub["maps"]], [("cumberland", [6, 12]), ("office", [12])])
        with self.assertRaises(ValueError) as cm:
            cal.paper_subset(ENV["VIGIL_CLI"], 2, None, [("office", 21)])
        self.assertIn("no group ('office', 21)", str(cm.exception))


class CalibrateTest(VigildTestCase):
    def setUp(self):
        super().setUp()
        self.start_server()
        self.start_worker("w1")
        self.start_worker("w2")
        self.c = self.client()
        self.subset_file = os.path.join(self.dir, "subset.json")
        with open(self.subset_file, "w") as f:
            json.dump(SUBSET, f)
        self.out = os.path.join(self.dir, "calib")

    def calibrate(self, *args):
        stdout, stderr = io.StringIO(), io.StringIO()
        with contextlib.redirect_stdout(stdout), contextlib.redirect_stderr(stderr):
            code = calibrate.main(["--server", self.address, "--vigil", ENV["VIGIL_CLI"], "--out", self.out,
                                   "--subset", self.subset_file, "--bootstrap", "50", "--timeout", "120", *args])
        self.assertEqual(code, 0, stderr.getvalue() + self.logs())
        return stdout.getvalue()

    def evaluations(self):
        with open(os.path.join(self.out, "evaluations.jsonl")) as f:
            return [json.loads(line) for line in f]

    def test_calibrates_from_the_default_resumes_and_validates_on_fresh_seeds(self):
        table = self.calibrate("--trials", "3", "--validate-repeats", "0")
        self.assertIn("| default | search |", table)
        study = optuna.load_study(study_name="calibration",
                                  storage="sqlite:///" + os.path.join(self.out, "study.db"))
        trials = study.get_trials()
        self.assertEqual(len(trials), 3)
        self.assertEqual([t.state.name for t in trials], ["COMPLETE"] * 3)
        # The first trial is the default reading, its distance computed by
        # the report of its own sweep.
        self.assertEqual(cal.reading_of(trials[0]), cal.DEFAULT_READING)
        lines = self.evaluations()
        self.assertEqual([e["number"] for e in lines], [0, 1, 2])
        for t, e in zip(trials, lines):
            self.assertEqual(self.c.get(e["sweep"])["total"], TRIALS_PER_EVALUATION)
            s = e["summary"]["trial"]
            # Optuna is told the calibration distance, never the held-out one.
            self.assertEqual(t.value, s["calibration"]["distance"])
            self.assertTrue(math.isfinite(s["held_out"]["distance"]))
            self.assertEqual(s["calibration"]["total"], 26)
            self.assertEqual(s["held_out"]["total"], 7)
            with open(os.path.join(self.out, f"sweep-{e['sweep']}", "comparison.json")) as f:
                comparison = json.load(f)
            self.assertEqual(comparison["trials"], TRIALS_PER_EVALUATION)
            made = {k: v for k, v in e["summary"].items() if k != "report_seconds"}
            self.assertEqual(made, json.loads(json.dumps(cal.summarize(comparison))))
        # A reading other than the default runs other trials.
        idleness = [self.c.trials(e["sweep"])["idleness"].tolist() for e in lines[:2]]
        self.assertNotEqual(idleness[0], idleness[1])
        self.assertLessEqual(study.best_value, trials[0].value)
        with open(os.path.join(self.out, "calibration.json")) as f:
            result = json.load(f)
        self.assertEqual(result["search"]["default"]["number"], 0)
        self.assertLessEqual(result["search"]["best"]["summary"]["trial"]["calibration"]["distance"],
                             result["search"]["default"]["summary"]["trial"]["calibration"]["distance"])

        # Resumed: the same folder asks only the fourth trial; the three
        # evaluated are not submitted again.
        sweeps = len(self.c.list())
        self.calibrate("--trials", "4", "--validate-repeats", "2", "--validate-bootstrap", "50",
                       "--validate-seed", "99", "--validate-on", "subset")
        study = optuna.load_study(study_name="calibration",
                                  storage="sqlite:///" + os.path.join(self.out, "study.db"))
        self.assertEqual(len(study.get_trials()), 4)
        self.assertEqual([e["number"] for e in self.evaluations()], [0, 1, 2, 3])
        # One more evaluation, then default and best on fresh seeds (one
        # sweep when the best is the default).
        self.assertIn(len(self.c.list()) - sweeps, (2, 3))
        with open(os.path.join(self.out, "calibration.json")) as f:
            result = json.load(f)
        v = result["validation"]
        for name in ("default", "best"):
            sweep = self.c.get(v[name]["sweep"])
            self.assertEqual(sweep["total"], 2 * TRIALS_PER_EVALUATION)  # two repeats
            self.assertEqual(sweep["state"], "done")
        self.assertEqual(v["default"]["params"], cal.DEFAULT_READING)
        self.assertEqual(v["best"]["params"], cal.reading_of(study.best_trial))
        # Fresh seeds: the default's validation is not its search sweep's trials.
        self.assertNotEqual(v["default"]["summary"], result["search"]["default"]["summary"])
