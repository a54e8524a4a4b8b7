#!/usr/bin/env python3
"""Write hinf-like SDPs: small, nearly infeasible H-infinity bounded-real LMIs.

    tools/hinf_like.py --out DIR [--count K] [--first S]

Trial t (t = S, ..., S + K - 1) is the bounded-real LMI of a lightly damped random
system, drawn with Python's random.Random(t):

    min gamma  s.t.  [[A'P + PA, PB, C'], [B'P, -gamma I, 0], [C, 0, -gamma I]] <= 0,  P >= 0

with n states (3 to 8), p inputs and q outputs (1 to 3 each), A = S - eps I + noise
(S skew-symmetric with standard normal entries, eps log-uniform in [1e-5, 1e-1],
30 % of the entries plus 0.05 N(0, 1)), B and C standard normal. The skew part puts
A's eigenvalues near the imaginary axis, so P is ill-conditioned at the optimum, as in
SDPLIB's hinf problems; the noise makes some trials unstable, and then the LMI is
infeasible, but only weakly (no finite certificate exists; docs/sdp-solver.md), so the set
mixes optima with problems on which no solver can prove anything. The files are SDPA sparse format, blocks: the LMI negated
(order n + p + q), then P (order n); variables: P's upper triangle row by row, then
gamma. docs/sdp-solver.md, "hinf-like problems", reports the solvers on them
(`sdplib_bench --sdplib DIR`).
"""
import argparse
import math
import os
import random


def trial(t):
    rng = random.Random(t)
    n = rng.randint(3, 8)
    p = rng.randint(1, 3)
    q = rng.randint(1, 3)
    eps = 10.0 ** rng.uniform(-5.0, -1.0)
    a = [[0.0] * n for _ in range(n)]
    for i in range(n):
        for j in range(i + 1, n):
            s = rng.gauss(0.0, 1.0)
            a[i][j] = s
            a[j][i] = -s
        a[i][i] = -eps
    for i in range(n):
        for j in range(n):
            if rng.random() < 0.3:
                a[i][j] += 0.05 * rng.gauss(0.0, 1.0)
    b = [[rng.gauss(0.0, 1.0) for _ in range(p)] for _ in range(n)]
    c = [[rng.gauss(0.0, 1.0) for _ in range(n)] for _ in range(q)]
    return n, p, q, a, b, c


def sdpa_text(n, p, q, a, b, c):
    pairs = [(i, j) for i in range(n) for j in range(i, n)]
    m = len(pairs) + 1
    order = n + p + q
    lines = [str(m), "2", f"{order} {n}", " ".join(["0"] * (m - 1) + ["1"])]

    def entry(k, block, i, j, value):
        if value != 0.0:
            lines.append(f"{k} {block} {i + 1} {j + 1} {value!r}")

    # F_0: block 1 holds [[0, 0, C'], [0, 0, 0], [C, 0, 0]] (upper triangle: C' at rows 0..n-1).
    for r in range(q):
        for s in range(n):
            entry(0, 1, s, n + p + r, c[r][s])
    for k, (i, j) in enumerate(pairs, start=1):
        # E = e_i e_j' + e_j e_i' (e_i e_i' on the diagonal); block 1 gets -(A'E + EA), -EB.
        e = [[0.0] * n for _ in range(n)]
        e[i][j] = 1.0
        e[j][i] = 1.0
        ae = [[sum(a[r][u] * e[r][v] for r in range(n)) + sum(e[u][r] * a[r][v] for r in range(n))
               for v in range(n)] for u in range(n)]
        eb = [[sum(e[u][r] * b[r][v] for r in range(n)) for v in range(p)] for u in range(n)]
        for u in range(n):
            for v in range(u, n):
                entry(k, 1, u, v, -ae[u][v])
            for v in range(p):
                entry(k, 1, u, n + v, -eb[u][v])
        entry(k, 2, i, j, 1.0)
    for r in range(n, order):
        entry(m, 1, r, r, 1.0)
    return "\n".join(lines) + "\n"


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="folder for the .dat-s files")
    parser.add_argument("--count", type=int, default=100, help="number of trials (default 100)")
    parser.add_argument("--first", type=int, default=0, help="first trial number (default 0)")
    args = parser.parse_args()
    if args.count < 1 or args.first < 0:
        parser.error("--count must be at least 1 and --first at least 0")
    os.makedirs(args.out, exist_ok=True)
    for t in range(args.first, args.first + args.count):
        path = os.path.join(args.out, f"hinflike{t:03d}.dat-s")
        with open(path + ".part", "w") as f:
            f.write(sdpa_text(*trial(t)))
        os.replace(path + ".part", path)
    print(f"hinf_like: wrote {args.count} problems to {args.out}")


if __name__ == "__main__":
    main()
