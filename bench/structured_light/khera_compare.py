#!/usr/bin/env python3
"""Compares stripe-to-scan's profiles of the Khera images under two detector configs
(docs/stripe.md, "Simulator": whether a change of config/stripe_to_scan.ini makes the real
images worse). No ground truth exists for them, so it reports proxies, per config:

  points          columns with a point (profiles.csv rows)
  outliers        points whose v_px is more than 3 px from the median of the 14 neighbouring
                  columns' (7 each side) in the same image: isolated wrong picks
  reel            points above row 40 (the red hose reel of img0086 / img0002 and stray picks)
  jitter          RMS of the second difference v[k-1] - 2 v[k] + v[k+1] along the columns, over
                  the triples where it is below 2 px (the sub-pixel noise of a smooth stripe)

and, between the two, the points whose v_px moved by more than 2 px.

  khera_compare.py RESULTS_A RESULTS_B   (the --results folders of two stripe-to-scan runs)
"""
import collections
import csv
import math
import statistics
import sys


def load(folder):
    d = collections.defaultdict(dict)
    with open(folder + "/profiles.csv") as f:
        for r in csv.DictReader(f):
            d[r["source"]][int(r["column"])] = float(r["v_px"])
    return d


def measures(d):
    points = sum(len(c) for c in d.values())
    outliers = reel = 0
    second = []
    for cols in d.values():
        for k, v in cols.items():
            nb = [cols[j] for j in range(k - 7, k + 8) if j in cols and j != k]
            if len(nb) >= 6 and abs(v - statistics.median(nb)) > 3:
                outliers += 1
            reel += v < 40
            if k - 1 in cols and k + 1 in cols:
                dd = cols[k - 1] - 2 * v + cols[k + 1]
                if abs(dd) < 2:
                    second.append(dd)
    jitter = math.sqrt(sum(x * x for x in second) / len(second))
    return points, outliers, reel, jitter


a, b = load(sys.argv[1]), load(sys.argv[2])
print("| config | points | outliers (> 3 px from the neighbours' median) | above row 40 | jitter (px) |")
print("|---|---|---|---|---|")
for name, d in ((sys.argv[1], a), (sys.argv[2], b)):
    p, o, r, j = measures(d)
    print("| %s | %d | %d | %d | %.3f |" % (name, p, o, r, j))
moved = sum(1 for s in a for k in a[s] if k in b.get(s, {}) and abs(b[s][k] - a[s][k]) > 2)
print("\npoints moved by more than 2 px between them: %d" % moved)
