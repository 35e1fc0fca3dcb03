#!/usr/bin/env python3
"""The dt-halving check of the Fig. 7 trials (issue 11; `make trials-dt`, part of `make long`).

Reads pairs of `dsa-sim trials --json` outputs, the same scenario, drive, seed and n flown
once at the default steps and once with every step halved, and asks whether the outcome
counts differ beyond chance. Per outcome (success, tip_over, sinking, escape) a two-sided
Fisher exact test on the 2x2 table (this outcome / any other, default / halved dt); the
p-value is the sum of the hypergeometric probabilities of the tables no more likely than
the observed one (Agresti 2002, sec. 3.5.3). It also counts the trials whose outcome
differs between the two runs: they are the same releases and noise seeds, so this is the
paired (per-trial) measure of the change.

    python3 scripts/trials_dt_check.py DEFAULT.json HALVED.json [DEFAULT2.json HALVED2.json ...]

Exit 0 when no outcome differs at the 1 % level (Bonferroni over the four outcomes and all
pairs), 1 otherwise, 2 on bad input. Standard library only (no scipy).
"""

import json
import sys
from math import comb

OUTCOMES = ("success", "tip_over", "sinking", "escape")


def fisher_two_sided(a, b, c, d):
    """Two-sided Fisher exact p-value of the 2x2 table [[a, b], [c, d]]."""
    row1, col1, n = a + b, a + c, a + b + c + d
    lo, hi = max(0, col1 - (n - row1)), min(row1, col1)
    denom = comb(n, col1)

    def prob(x):
        return comb(row1, x) * comb(n - row1, col1 - x) / denom

    p_obs = prob(a)
    # A relative tolerance so tables as likely as the observed one (ties) are counted.
    return min(1.0, sum(p for p in map(prob, range(lo, hi + 1)) if p <= p_obs * (1 + 1e-9)))


def counts(run):
    c = {k: 0 for k in OUTCOMES}
    for t in run["trials"]:
        c[t["outcome"]] = c.get(t["outcome"], 0) + 1
    return c


def load(path):
    try:
        with open(path, encoding="utf-8") as f:
            r = json.load(f)
        if not isinstance(r.get("trials"), list) or r.get("n") != len(r["trials"]):
            raise ValueError("no 'trials' list of length 'n'")
        return r
    except (OSError, ValueError, KeyError) as e:
        print(f"trials_dt_check: {path}: {e}", file=sys.stderr)
        sys.exit(2)


def main(argv):
    if len(argv) < 2 or len(argv) % 2:
        print(__doc__.strip().splitlines()[-3], file=sys.stderr)
        print("trials_dt_check: give DEFAULT HALVED pairs of trials JSON files", file=sys.stderr)
        return 2
    pairs = [(load(argv[i]), load(argv[i + 1])) for i in range(0, len(argv), 2)]
    alpha = 0.01 / (len(OUTCOMES) * len(pairs))
    worst = 1.0
    for base, half in pairs:
        if (base["scenario"], base["mode"], base["seed"], base["n"]) != (
            half["scenario"],
            half["mode"],
            half["seed"],
            half["n"],
        ):
            print("trials_dt_check: a pair is not the same scenario/drive/seed/n", file=sys.stderr)
            return 2
        n = base["n"]
        cb, ch = counts(base), counts(half)
        changed = sum(x["outcome"] != y["outcome"] for x, y in zip(base["trials"], half["trials"]))
        cells = []
        for k in OUTCOMES:
            p = fisher_two_sided(cb[k], n - cb[k], ch[k], n - ch[k])
            worst = min(worst, p)
            cells.append(f"{k} {cb[k]}→{ch[k]} (p {p:.2f})")
        print(
            f"{base['scenario']} {base['mode']}, n = {n}: " + ", ".join(cells)
            + f"; {changed}/{n} trials change outcome"
        )
    verdict = "unchanged" if worst >= alpha else "CHANGED"
    print(f"dt halving: smallest p {worst:.3f} against {alpha:.4f} (1 %, Bonferroni): {verdict}")
    return 0 if worst >= alpha else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
