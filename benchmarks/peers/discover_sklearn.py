#!/usr/bin/env python3
"""Peer: the ridge recursive elimination of paper App. C "Feature elimination"
(wingbeat/discover.h) written the straightforward way with scikit-learn's
Ridge: per elimination step, N_ave random halves; per half, the training rows
standardized (StandardScaler statistics of the training rows), Ridge fitted
for every lambda of the grid and scored on the validation rows; the
importance I_j = sum_l |beta_lj| / ||beta_l||_1 (signed beta_lj when the
export says so); the N_elim lowest candidates
removed. Rules shared with wingbeat so that the survivors can be compared:
  * the conventional columns are always in the regression, never removed;
  * lambda minimizes the validation MSE of (1/N)||Z b - y_c||^2 + lambda
    ||b||^2 (Ridge's alpha = lambda * N_train, intercept by centring);
  * above eig_all_limit columns only the first half of a step selects
    lambda, the other halves reuse it (wingbeat's documented departure);
  * row groups, the block -> group assignment and the random halves are
    reproduced from the exported seeds (splitmix64, as in discover.c);
  * N_elim = floor(0.02 N) above 1000 candidates, else max(1, floor(0.01 N)),
    never below keep; ties by lower column first.
The problem comes from `bench_discover --export` (random wing states, planted
candidates + noise), which also prints our time for the same loop and
writes our survivors.

Figures: discover_loop_ROWSxCANDxKEEP (seconds, same name as ours: the
report gives the ratio), discover_loop_cpu_ROWSxCANDxKEEP (process CPU
time, all threads: steadier than wall time on a loaded machine, and the
measure of work when OPENBLAS_NUM_THREADS=1),
agreement.discover_survivor_overlap (fraction of our survivors among the
peer's), and the eliminated-set difference in the
log with the importance margins of the differing candidates (ties).

Protocol of benchmarks/run peers: prints "figure,value,unit,repeats,spread"
lines; "skipped: REASON" and exit 77 when it cannot run.

Usage: discover_sklearn.py --bin BUILD/benchmarks --source REPO --work DIR
                           [--repeats R] [--quick] [--size ROWS CAND KEEP]
"""
import argparse
import os
import struct
import subprocess
import sys
import time

try:
    import numpy as np
    from sklearn.linear_model import Ridge
except ImportError as exc:
    print("skipped: python3 module %s is not installed (Debian packages python3-numpy, "
          "python3-sklearn)" % getattr(exc, "name", "sklearn"))
    sys.exit(77)

MASK = (1 << 64) - 1


class SplitMix:
    def __init__(self, seed):
        self.s = seed & MASK

    def next(self):
        self.s = (self.s + 0x9E3779B97F4A7C15) & MASK
        z = self.s
        z = ((z ^ (z >> 30)) * 0xBF58476D1CE4E5B9) & MASK
        z = ((z ^ (z >> 27)) * 0x94D049BB133111EB) & MASK
        return z ^ (z >> 31)


def shuffle(rng, n):
    perm = list(range(n))
    for i in range(n, 1, -1):
        j = rng.next() % i
        perm[i - 1], perm[j] = perm[j], perm[i - 1]
    return perm


def read_problem(path):
    with open(path, "rb") as f:
        if f.read(8) != b"WBDISC02":
            raise ValueError("%s: not a bench_discover export" % path)
        rows, cols, nc, groups, n_ave, n_lambda, eig_all, keep, magnitude = struct.unpack(
            "<9q", f.read(72))
        lmin, lmax = struct.unpack("<2d", f.read(16))
        data_seed, run_seed = struct.unpack("<2Q", f.read(16))
        block = np.frombuffer(f.read(4 * rows), dtype="<i4")
        X = np.frombuffer(f.read(8 * rows * cols), dtype="<f8").reshape(rows, cols)
        y = np.frombuffer(f.read(8 * rows), dtype="<f8")
    return dict(rows=rows, cols=cols, nc=nc, G=groups, n_ave=n_ave, n_lambda=n_lambda,
                eig_all=eig_all, keep=keep, magnitude=bool(magnitude), lmin=lmin, lmax=lmax, data_seed=data_seed,
                run_seed=run_seed, block=block, X=X, y=y)


def elim_count(n):
    k = int(0.02 * n) if n > 1000 else int(0.01 * n)
    return max(k, 1)


def groups_of_rows(p):
    labels = sorted(set(int(b) for b in p["block"]))
    perm = shuffle(SplitMix(p["data_seed"]), len(labels))
    G = p["G"]
    if len(labels) < G:
        return np.arange(p["rows"]) % G
    pos = {b: i for i, b in enumerate(labels)}
    return np.array([perm[pos[int(b)]] % G for b in p["block"]])


def draw_half(rng, G):
    perm = shuffle(rng, G)
    train = [False] * G
    for g in range(G):
        train[perm[g]] = g < G // 2
    return train


def fit_half(X, y, tr, va, cols, lambdas, fixed):
    """Standardized ridge on the training rows; lambda from the grid by the
    validation MSE unless fixed. Returns (beta, lambda)."""
    Xt = X[np.ix_(tr, cols)]
    yt = y[tr]
    mu = Xt.mean(axis=0)
    sd = Xt.std(axis=0)
    const = sd <= 1e-12 * np.maximum(1.0, np.abs(mu))
    sd[const] = 1.0
    Zt = (Xt - mu) / sd
    Zt[:, const] = 0.0
    Zv = (X[np.ix_(va, cols)] - mu) / sd
    Zv[:, const] = 0.0
    ym = yt.mean()
    yv = y[va]
    best, best_beta, best_lam = None, None, None
    for lam in ([fixed] if fixed is not None else lambdas):
        model = Ridge(alpha=lam * len(yt), fit_intercept=False, solver="cholesky")
        model.fit(Zt, yt - ym)
        if fixed is not None:
            return model.coef_, lam
        err = np.mean((Zv @ model.coef_ + ym - yv) ** 2)
        if best is None or err < best:
            best, best_beta, best_lam = err, model.coef_.copy(), lam
    return best_beta, best_lam


def eliminate(p, log):
    X, y, nc = p["X"], p["y"], p["nc"]
    ncand = p["cols"] - nc
    keep = min(p["keep"], ncand)
    G = p["G"]
    lambdas = (np.exp(np.linspace(np.log(p["lmin"]), np.log(p["lmax"]), p["n_lambda"]))
               if p["n_lambda"] > 1 else np.array([p["lmin"]]))
    grp = groups_of_rows(p)
    rng = SplitMix(p["run_seed"] ^ 0x6A09E667F3BCC908)
    cols = list(range(p["cols"]))
    remaining = ncand
    eliminated = {}
    while True:
        na = len(cols)
        imp = np.zeros(na)
        lam0 = None
        for l in range(p["n_ave"]):
            train = draw_half(rng, G)
            tr = np.array([train[g] for g in grp])
            fixed = None if (l == 0 or na <= p["eig_all"]) else lam0
            beta, lam = fit_half(X, y, tr, ~tr, cols, lambdas, fixed)
            if l == 0:
                lam0 = lam
            n1 = np.abs(beta).sum()
            if n1 > 0:
                imp += (np.abs(beta) if p["magnitude"] else beta) / n1
        items = sorted(((imp[j], cols[j]) for j in range(nc, na)))
        if remaining <= keep:
            ranked = list(reversed(items))
            return ranked, eliminated
        ne = min(elim_count(remaining), remaining - keep)
        gone = set()
        for v, c in items[:ne]:
            eliminated[c] = (remaining, v, items[ne][0] if ne < len(items) else v)
            gone.add(c)
        cols = [c for c in cols if c not in gone]
        remaining -= ne
        log("peer step: %d candidates left, lambda %.1e" % (remaining, lam0))


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--bin", required=True)
    ap.add_argument("--source", default=".")
    ap.add_argument("--work", required=True)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--size", nargs=3, type=int, metavar=("ROWS", "CAND", "KEEP"))
    a = ap.parse_args()
    # 20,000 rows x 1,000 candidates (the reduced problem) down to
    # 900: eleven elimination steps, minutes for the straightforward loop.
    rows, cand, keep = a.size if a.size else ((4000, 300, 280) if a.quick else (20000, 1000, 900))
    bench = os.path.join(a.bin, "bench_discover")
    if not os.access(bench, os.X_OK):
        print("skipped: %s not built" % bench)
        sys.exit(77)
    os.makedirs(a.work, exist_ok=True)
    path = os.path.join(a.work, "discover_%dx%d.bin" % (rows, cand))
    out = subprocess.run([bench, "--export", path, str(rows), str(cand), str(keep)],
                         check=True, capture_output=True, text=True).stdout
    fig = "discover_loop_%dx%d_to_%d" % (rows, cand, keep)
    cpu_fig = "discover_loop_cpu_%dx%d_to_%d" % (rows, cand, keep)
    ours_time = ours_cpu = None
    for line in out.splitlines():
        if line.startswith(fig + ","):
            ours_time = float(line.split(",")[1])
        if line.startswith(cpu_fig + ","):
            ours_cpu = float(line.split(",")[1])
    ours = []
    with open(path + ".survivors") as f:
        next(f)
        for line in f:
            r, c, v = line.strip().split(",")
            ours.append(int(c))
    p = read_problem(path)
    t0, c0 = time.perf_counter(), time.process_time()
    ranked, eliminated = eliminate(p, lambda s: print(s, file=sys.stderr))
    t1, c1 = time.perf_counter(), time.process_time()
    os.remove(path)
    peer = [c for _, c in ranked]
    common = set(ours) & set(peer)
    overlap = len(common) / max(1, len(ours))
    print("%s,%.6g,s,1,0.000" % (fig, t1 - t0))
    print("%s,%.6g,s,1,0.000" % (cpu_fig, c1 - c0))
    print("agreement.discover_survivor_overlap,%.6g,fraction,1,0.000" % overlap)
    # ours, measured by bench_discover --export in this run: FIGURE@ours, so
    # that the report gives the ratio
    if ours_time:
        print("%s@ours,%.6g,s,1,0.000" % (fig, ours_time))
    if ours_cpu:
        print("%s@ours,%.6g,s,1,0.000" % (cpu_fig, ours_cpu))
    if ours_time:
        print("# ours %.3f s, peer %.3f s, ratio %.1f" % (ours_time, t1 - t0, (t1 - t0) / ours_time))
    if ours_cpu:
        print("# CPU time (all threads): ours %.3f s, peer %.3f s, ratio %.1f"
              % (ours_cpu, c1 - c0, (c1 - c0) / ours_cpu))
    rank_ours = {c: i for i, c in enumerate(ours)}
    for c in sorted(set(ours) - set(peer)):
        at, v, thr = eliminated[c]
        print("# ours kept column %d (our rank %d), peer removed it at %d candidates: "
              "importance %.6g vs the step's threshold %.6g" % (c, rank_ours[c] + 1, at, v, thr))
    for c in sorted(set(peer) - set(ours)):
        print("# peer kept column %d, ours removed it" % c)


if __name__ == "__main__":
    main()
