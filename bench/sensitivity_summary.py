#!/usr/bin/env python3
"""Summary of a sensitivity study (bench/sensitivity.sh): which findings of
`vigil report`'s table keep their verdict under each alternative model choice
and which flip, against the default model's run in the same folder.

A finding "flips" under an alternative when its verdict against the paper
(agrees / differs) changes, or, for a knee, when the knee itself changes.
Folders with special meaning: `default` (the default model, the reference),
`default_b` (the default model on other repeats: the resampling noise) and
`full` (the default model, full preset). A finding that already flips
between `default` and `default_b` is "noisy": an alternative that flips it
is marked `~` (not distinguishable from resampling), not as a flip.
Usage: sensitivity_summary.py STUDY_DIR  (prints markdown)
"""
import json
import os
import sys

UNITS = ["trial", "configuration_median"]
SPECIAL = ["default", "default_b", "full"]


def load(path):
    with open(path) as f:
        d = json.load(f)
    return {c["id"]: c for c in d["claims"] if c["kind"] != "bootstrap"}


def cell(claim, unit):
    v = claim["vigil"][unit]
    return v["verdict"], v["value"]


def flipped(claim, other, unit):
    v1, x1 = cell(claim, unit)
    v2, x2 = cell(other, unit)
    return v1 != v2 or (claim["kind"] == "knee" and x1 != x2)


def main():
    root = sys.argv[1]
    path = lambda d: os.path.join(root, d, "comparison.json")
    if not os.path.exists(path("default")):
        sys.exit("sensitivity_summary: %s is missing (run the 'default' alternative)" % path("default"))
    base = load(path("default"))
    refs = {d: load(path(d)) for d in SPECIAL[1:] if os.path.exists(path(d))}
    alts = sorted(d for d in os.listdir(root) if d not in SPECIAL and os.path.exists(path(d)))
    runs = {a: load(path(a)) for a in alts}
    out = ["Flip: **value (verdict)**; `~`: changes, but so does the default model on other repeats "
           "(`default_b`), so not attributable to the choice; `=`: same verdict (and knee).\n"]
    for unit in UNITS:
        out.append("### Unit: %s\n" % unit)
        cols = list(refs) + alts
        out.append("| finding | paper | default | " + " | ".join(cols) + " |")
        out.append("|---|---|---|" + "---|" * len(cols))
        robust, flips_by = [], {}
        for cid, claim in base.items():
            verdict, value = cell(claim, unit)
            noisy = "default_b" in refs and flipped(claim, refs["default_b"][cid], unit)
            row = ["`%s`%s" % (cid, " (noisy)" if noisy else ""), claim["paper"], "%s (%s)" % (value, verdict)]
            n = 0
            for c in cols:
                other = (refs.get(c) or runs[c]).get(cid)
                if other is None:
                    row.append("n/a")
                    continue
                v2, x2 = cell(other, unit)
                if not flipped(claim, other, unit):
                    row.append("=")
                elif c in refs:
                    row.append("%s (%s)" % (x2, v2))
                elif noisy:
                    row.append("~")
                else:
                    row.append("**%s (%s)**" % (x2, v2))
                    flips_by.setdefault(c, []).append(cid)
                    n += 1
            if n == 0 and not noisy:
                robust.append(cid)
            out.append("| " + " | ".join(row) + " |")
        out.append("")
        out.append("Robust (not noisy, no alternative flips it; %d of %d): %s\n" %
                   (len(robust), len(base), ", ".join("`%s`" % r for r in robust) or "none"))
        for a in alts:
            out.append("- `%s` flips: %s" % (a, ", ".join("`%s`" % f for f in flips_by.get(a, [])) or "nothing"))
        out.append("")
    print("\n".join(out))


if __name__ == "__main__":
    main()
