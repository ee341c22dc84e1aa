#!/usr/bin/env python3
"""Compares two stripe-to-scan profiles.csv files row by row (docs/stripe.md, "Speed": a speed
change must leave the results the same within a stated tolerance):

  compare_profiles.py A/profiles.csv B/profiles.csv

Prints the rows of each, the rows whose (utime, source, column) key is in one only, the largest
absolute difference of u_px, v_px, X_m, Y_m, Z_m, x_m, z_m, the largest relative difference of
resolution_m, and the rows whose quality or flags differ. Exit status 1 when the keys differ.
"""
import csv
import sys

NUM = ["u_px", "v_px", "X_m", "Y_m", "Z_m", "x_m", "z_m"]


def load(path):
    with open(path) as f:
        return {(r["utime"], r["source"], r["column"]): r for r in csv.DictReader(f)}


a, b = load(sys.argv[1]), load(sys.argv[2])
only = set(a) ^ set(b)
common = set(a) & set(b)
worst = {k: 0.0 for k in NUM}
worst_r = 0.0
other = 0
for k in common:
    ra, rb = a[k], b[k]
    for c in NUM:
        worst[c] = max(worst[c], abs(float(ra[c]) - float(rb[c])))
    x, y = float(ra["resolution_m"]), float(rb["resolution_m"])
    worst_r = max(worst_r, abs(x - y) / max(abs(x), 1e-300))
    if ra["quality"] != rb["quality"] or ra["flags"] != rb["flags"]:
        other += 1
print("rows %d / %d, in one only %d, quality or flags differ %d" % (len(a), len(b), len(only), other))
print("max |diff|: " + ", ".join("%s %.3g" % (c, worst[c]) for c in NUM) +
      ", resolution_m relative %.3g" % worst_r)
sys.exit(1 if only else 0)
