#!/usr/bin/env python3
"""Times cvxopt.solvers.conelp on CBF files (the grasp problems written by
graspeval_bench with GRASPEVAL_BENCH_CBF_DIR set, and the DIMACS instances),
for comparison with graspeval's SOCP solver on identical data.

Usage: bench_socp_cvxopt.py FILE.cbf [FILE.cbf ...] [--repeat N] [--mean]
(run it with an interpreter that has cvxopt, e.g. Debian's /usr/bin/python3
with python3-cvxopt).
Prints one line per file: name, status, objective, iterations, median seconds;
with --mean, one line instead: the mean over the files of the median times and
of the iterations (for the problem families, e.g. /tmp/cbf/soft4_family*.cbf).
Supports the CBF subset used there: VAR cones F, L+, L-, Q; CON cones L=, L+, L-, Q.
"""
import statistics
import sys
import time

import numpy as np
from cvxopt import matrix, solvers, spmatrix


def read_cbf(path):
    lines = [l.strip() for l in open(path) if l.strip() and not l.startswith('#')]
    it = iter(lines)
    sense, var, con, c, c0, acoord, bcoord = 'MIN', [], [], {}, 0.0, [], []
    n = m = 0
    for key in it:
        if key == 'VER':
            next(it)
        elif key == 'OBJSENSE':
            sense = next(it)
        elif key in ('VAR', 'CON'):
            cnt, k = map(int, next(it).split())
            cones = [(t, int(s)) for t, s in (next(it).split() for _ in range(k))]
            if key == 'VAR':
                n, var = cnt, cones
            else:
                m, con = cnt, cones
        elif key == 'OBJACOORD':
            for _ in range(int(next(it))):
                j, v = next(it).split()
                c[int(j)] = c.get(int(j), 0.0) + float(v)
        elif key == 'OBJBCOORD':
            c0 += float(next(it))
        elif key == 'ACOORD':
            for _ in range(int(next(it))):
                i, j, v = next(it).split()
                acoord.append((int(i), int(j), float(v)))
        elif key == 'BCOORD':
            for _ in range(int(next(it))):
                i, v = next(it).split()
                bcoord.append((int(i), float(v)))
        else:
            raise ValueError(f'{path}: unsupported keyword {key}')
    cvec = np.zeros(n)
    for j, v in c.items():
        cvec[j] = v
    if sense == 'MAX':
        cvec, c0 = -cvec, -c0
    rows = [[] for _ in range(m)]
    for i, j, v in acoord:
        rows[i].append((j, v))
    bvec = np.zeros(m)
    for i, v in bcoord:
        bvec[i] += v
    # Rows of h - G x in K: (coefficients, constant); A x = b rows.
    lin, soc, eq = [], [], []
    def var_rows(kind, start, size):
        return [([(start + k, 1.0)], 0.0) for k in range(size)]
    def con_rows(start, size):
        return [(rows[start + k], bvec[start + k]) for k in range(size)]
    for side, cones in (('var', var), ('con', con)):
        start = 0
        for kind, size in cones:
            rs = var_rows(kind, start, size) if side == 'var' else con_rows(start, size)
            if kind == 'L+':
                lin += rs
            elif kind == 'L-':
                lin += [([(j, -v) for j, v in r], -b) for r, b in rs]
            elif kind == 'Q':
                soc.append(rs)
            elif kind == 'L=':
                eq += rs
            elif kind != 'F':
                raise ValueError(f'{path}: unsupported cone {kind}')
            start += size
    g_rows = lin + [r for q in soc for r in q]
    gi, gj, gv, h = [], [], [], []
    for i, (r, b) in enumerate(g_rows):
        for j, v in r:
            gi.append(i); gj.append(j); gv.append(-v)
        h.append(b)
    ai, aj, av, b = [], [], [], []
    for i, (r, bb) in enumerate(eq):
        for j, v in r:
            ai.append(i); aj.append(j); av.append(v)
        b.append(-bb)
    G = spmatrix(gv, gi, gj, (len(g_rows), n))
    A = spmatrix(av, ai, aj, (len(eq), n))
    dims = {'l': len(lin), 'q': [len(q) for q in soc], 's': []}
    return matrix(cvec), G, matrix(np.array(h, dtype=float)), dims, A, matrix(np.array(b, dtype=float)), c0


def main(argv):
    repeat = 20
    files = []
    mean = False
    k = 0
    while k < len(argv):
        if argv[k] == '--repeat':
            repeat = int(argv[k + 1]); k += 2
        elif argv[k] == '--mean':
            mean = True; k += 1
        else:
            files.append(argv[k]); k += 1
    solvers.options.update({'show_progress': False, 'abstol': 1e-8, 'reltol': 1e-8, 'feastol': 1e-8,
                            'maxiters': 100})
    summary = []
    for f in files:
        c, G, h, dims, A, b, c0 = read_cbf(f)
        times, sol = [], None
        for _ in range(repeat):
            t0 = time.perf_counter()
            sol = solvers.conelp(c, G, h, dims, A, b)
            times.append(time.perf_counter() - t0)
        obj = sol['primal objective'] + c0 if sol['primal objective'] is not None else float('nan')
        summary.append((statistics.median(times), sol['iterations'], sol['status'] == 'optimal'))
        if not mean:
            print(f"{f.split('/')[-1]}\t{sol['status']}\tobjective {obj:.10g}\titerations {sol['iterations']}"
                  f"\tmedian {statistics.median(times) * 1e6:.1f} us")
    if mean and summary:
        print(f"{len(summary)} files\tmean of medians {statistics.mean(t for t, _, _ in summary) * 1e6:.1f} us"
              f"\tmean iterations {statistics.mean(i for _, i, _ in summary):.2f}"
              f"\tnot optimal {sum(1 for _, _, ok in summary if not ok)}")


if __name__ == '__main__':
    main(sys.argv[1:])
