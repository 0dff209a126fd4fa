#!/usr/bin/env python3
"""Compares an irace run (summarised by summarise.R) with a `pfsm design` run, iteration by
iteration, and the distributions of the machines each sampled.

    scripts/irace/compare.py IRACE_DIR PFSM_DESIGN_DIR
    scripts/irace/compare.py --children IRACE_CHILDREN.txt PFSM_CHILDREN.txt

Both folders hold iterations.jsonl and candidates.csv. Prints, per iteration: candidates raced,
new candidates, evaluations, elites kept and the best elite's mean score (the first elite, as both
rank them); then, over the candidates sampled from a model (iteration 2 on) and over the uniform
first iteration, the share of machines by number of states, of states by behaviour, of
transitions by condition, and the mean number of transitions per state. With --children, the
same distributions over two files of machines (one per line: children of one parent sampled by
scripts/irace/children.R and by the design bench's --children), then the mean and sd of every
numeric parameter (destinations by machine size) in both, with the z of their difference.
"""
import csv
import json
import sys
from collections import Counter

BEHAVIOURS = ["exploration", "stop", "phototaxis", "anti-phototaxis", "attraction", "repulsion"]
CONDITIONS = ["black", "grey", "white", "neighbours", "inv-neighbours", "fixed-p"]


def iterations(folder, kind):
    rows = []
    for line in open(f"{folder}/iterations.jsonl"):
        d = json.loads(line)
        if kind == "pfsm":
            elites = d["elites"]
            best = elites[0]["mean_score"] if elites else float("nan")
            rows.append((d["iteration"], d["candidates"], d["new_candidates"], d["evaluations"],
                         len(elites), best))
        else:
            means = d["mean_scores"]
            rows.append((d["iteration"], d["candidates"], d["new_candidates"], d["evaluations"],
                         len(d["elites"]), means[0] if means else float("nan")))
    return rows


def tokens(machine):
    t = machine.split()
    return {t[i].lstrip("-"): t[i + 1] for i in range(0, len(t) - 1, 2)}


def features(folder):
    out = {"uniform": [], "model": []}
    with open(f"{folder}/candidates.csv", newline="") as f:
        for row in csv.DictReader(f):
            it = int(row["iteration"]) if row["iteration"] not in ("", "NA") else 1
            out["uniform" if it == 1 else "model"].append(tokens(row["machine"]))
    return out


def shares(machines):
    states, behaviours, conditions, transitions = Counter(), Counter(), Counter(), []
    for m in machines:
        n = int(m["nstates"])
        states[n] += 1
        for s in range(n):
            behaviours[BEHAVIOURS[int(m[f"s{s}"])]] += 1
            k = int(m.get(f"n{s}", 0))
            if n > 1:
                transitions.append(k)
            for j in range(k):
                conditions[CONDITIONS[int(m[f"c{s}x{j}"])]] += 1
    def norm(c):
        total = sum(c.values()) or 1
        return {k: c[k] / total for k in c}
    return norm(states), norm(behaviours), norm(conditions), \
        (sum(transitions) / len(transitions) if transitions else float("nan")), len(machines)


def numeric(machines):
    """Values of every numeric parameter, by irace parameter (a destination also by machine size,
    as its domain depends on it): NumStates, NumConnections, RWM, ATT, REP, N, P (β), B (ξ),
    W (η), BI and WI (inverted ξ and η)."""
    out = {}
    def add(name, value):
        out.setdefault(name, []).append(float(value))
    for m in machines:
        n = int(m["nstates"])
        add("NumStates", n)
        for s in range(n):
            b = m[f"s{s}"]
            for level, switch in (("0", "rwm"), ("4", "att"), ("5", "rep")):
                if b == level:
                    add(f"{switch.upper()}{s}", m[f"{switch}{s}"])
            if n < 2:
                continue
            add(f"NumConnections{s}", m[f"n{s}"])
            for j in range(int(m[f"n{s}"])):
                t, c = f"{s}x{j}", m[f"c{s}x{j}"]
                add(f"N{t} ({n} states)", m[f"n{t}"])
                if c in ("0", "1", "2", "5"):
                    add(f"P{t}", m[f"p{t}"])
                else:
                    kind = "" if c == "3" else "I"
                    add(f"B{kind}{t}", m[f"p{t}"])
                    add(f"W{kind}{t}", m[f"w{t}"])
    return out


def print_numeric(a, b, names=("irace", "pfsm"), least=30):
    """Mean and sd of each numeric parameter both sampled at least `least` times, with the z of the
    difference of means; |z| > 3 is flagged (among ~200 parameters, about one by chance)."""
    na, nb = numeric(a), numeric(b)
    print(f"  {'parameter':22} {names[0]:>6} {'mean':>8} {'sd':>7} {names[1]:>6} {'mean':>8} {'sd':>7} {'z':>6}")
    flagged = 0
    for key in sorted(k for k in na if k in nb and min(len(na[k]), len(nb[k])) >= least):
        x, y = na[key], nb[key]
        mx, my = sum(x) / len(x), sum(y) / len(y)
        sx = (sum((v - mx) ** 2 for v in x) / len(x)) ** 0.5
        sy = (sum((v - my) ** 2 for v in y) / len(y)) ** 0.5
        se = (sx * sx / len(x) + sy * sy / len(y)) ** 0.5
        z = (mx - my) / se if se > 0 else 0.0
        flag = " <" if abs(z) > 3 else ""
        flagged += bool(flag)
        print(f"  {key:22} {len(x):>6} {mx:>8.3f} {sx:>7.3f} {len(y):>6} {my:>8.3f} {sy:>7.3f} {z:>6.2f}{flag}")
    print(f"  {flagged} parameters with |z| > 3")


def print_shares(sa, sb, names=("irace", "pfsm")):
    for title, idx, keys in (("states", 0, range(1, 7)), ("behaviour", 1, BEHAVIOURS),
                             ("condition", 2, CONDITIONS)):
        print(f"  {title:10}" + "".join(f"{str(k):>16}" for k in keys))
        for name, sh in zip(names, (sa, sb)):
            print(f"  {name:10}" + "".join(f"{sh[idx].get(k, 0):>16.3f}" for k in keys))
    print(f"  transitions per state: {names[0]} {sa[3]:.3f}, {names[1]} {sb[3]:.3f}")


def main():
    if len(sys.argv) == 4 and sys.argv[1] == "--children":
        a, b = ([tokens(l) for l in open(f) if l.strip()] for f in sys.argv[2:])
        sa, sb = shares(a), shares(b)
        print(f"children: irace {sa[4]}, pfsm {sb[4]}")
        print_shares(sa, sb)
        print_numeric(a, b)
        return
    if len(sys.argv) != 3:
        sys.exit(__doc__)
    irace_dir, pfsm_dir = sys.argv[1:]
    a, b = iterations(irace_dir, "irace"), iterations(pfsm_dir, "pfsm")
    print("| iteration | irace: raced, new, runs, elites, best's mean | pfsm: raced, new, runs, elites, best's mean |")
    print("|---|---|---|")
    for i in range(max(len(a), len(b))):
        fa = "%d, %d, %d, %d, %.2f" % a[i][1:] if i < len(a) else "–"
        fb = "%d, %d, %d, %d, %.2f" % b[i][1:] if i < len(b) else "–"
        print(f"| {i + 1} | {fa} | {fb} |")
    print("| total runs | %d | %d |" % (sum(r[3] for r in a), sum(r[3] for r in b)))
    fa, fb = features(irace_dir), features(pfsm_dir)
    for phase in ("uniform", "model"):
        sa, sb = shares(fa[phase]), shares(fb[phase])
        print(f"\n{phase} candidates: irace {sa[4]}, pfsm {sb[4]}")
        print_shares(sa, sb)


if __name__ == "__main__":
    main()
