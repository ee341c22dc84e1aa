#!/usr/bin/env python3
"""Scores beacon-slam's results (beacons.csv, path.tum) against a Plaza folder's survey (*_TL.txt)
and GPS/INS path (*_GT.txt): beacon RMS / max and path ATE (each truth pose against the path
pose nearest in time), in the truth frame and after a rigid SE(2) fit (least squares).

  bench/beacons/score_plaza.py RESULTS_DIR PLAZA_FOLDER
"""
import bisect, glob, math, sys


def rows(path):
    with open(path) as f:
        return [l.split() for l in f if l.strip() and not l.startswith('#')]


def score(est, truth):
    n = len(est)
    pc = [sum(p[k] for p in est) / n for k in (0, 1)]
    qc = [sum(q[k] for q in truth) / n for k in (0, 1)]
    s = c = 0.0
    for p, q in zip(est, truth):
        px, py, qx, qy = p[0] - pc[0], p[1] - pc[1], q[0] - qc[0], q[1] - qc[1]
        s += px * qy - py * qx
        c += px * qx + py * qy
    a = math.atan2(s, c)
    raw, fit = [], []
    for p, q in zip(est, truth):
        raw.append(math.hypot(p[0] - q[0], p[1] - q[1]))
        px, py = p[0] - pc[0], p[1] - pc[1]
        fx = qc[0] + math.cos(a) * px - math.sin(a) * py
        fy = qc[1] + math.sin(a) * px + math.cos(a) * py
        fit.append(math.hypot(fx - q[0], fy - q[1]))
    rms = lambda v: math.sqrt(sum(x * x for x in v) / len(v))
    return rms(raw), max(raw), rms(fit), max(fit)


def main():
    res, folder = sys.argv[1], sys.argv[2]
    tl = {int(r[0]): (float(r[1]), float(r[2])) for r in rows(glob.glob(folder + '/*_TL.txt')[0])}
    with open(res + '/beacons.csv') as f:
        next(f)
        est = {int(l.split(',')[0]): tuple(map(float, l.split(',')[1:3])) for l in f}
    missing = sorted(set(tl) - set(est))
    ids = sorted(set(tl) & set(est))
    b = score([est[i] for i in ids], [tl[i] for i in ids])
    path = rows(res + '/path.tum')
    t = [float(r[0]) for r in path]
    gt = rows(glob.glob(folder + '/*_GT.txt')[0])
    pe, pt = [], []
    for g in gt:
        tg = float(g[0])
        i = min(max(bisect.bisect_left(t, tg), 0), len(t) - 1)
        if i > 0 and abs(t[i - 1] - tg) < abs(t[i] - tg):
            i -= 1
        pe.append((float(path[i][1]), float(path[i][2])))
        pt.append((float(g[1]), float(g[2])))
    p = score(pe, pt)
    cover = (min(t[-1], float(gt[-1][0])) - max(t[0], float(gt[0][0]))) / (
        float(gt[-1][0]) - float(gt[0][0]))
    print('beacons %d (missing %s): RMS %.2f max %.2f m truth frame, RMS %.2f max %.2f m after SE(2); '
          'path ATE %.2f m truth frame, %.2f m after SE(2); path covers %.1f%% of the truth time'
          % (len(ids), missing or 'none', b[0], b[1], b[2], b[3], p[0], p[2], 100 * cover))


main()
