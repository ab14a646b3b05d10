#!/usr/bin/env python3
"""Which preconditioner would cut scheme 2's CG iterations (docs/lubrication.md, "Solver:
what a better preconditioner buys").  Reads systems dumped by a patched build
(dump.patch: every 50th step's blocks, right-hand side, start and the disc ids),
rebuilds K (3 unknowns a disc; the free walls' y-velocities held at their start
value, the ghosts of the one-rank periodic images mapped to their owners) and
counts preconditioned CG iterations to the solver's own stop (root mean square
velocity-error bound <= lub_tol gdot_0 d, docs/lubrication.md "Solver", Stop) for
  - block Jacobi (what the code does; the counts match its log within ~1),
  - block Jacobi + a coarse correction per cluster (connected components of the
    pairs whose translational coupling exceeds theta times the smallest diagonal):
    each cluster's rigid translation, its 2x2 Galerkin block inverted alone
    (additive, symmetric),
  - block Jacobi + the same per strong pair (clusters of two, overlapping).
    python3 precond_study.py 'DIR/J1e-2-*.bin'
"""
import glob
import sys

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components


def load(fn):
    with open(fn, 'rb') as f:
        n, nv, npairs, nloc = np.fromfile(f, np.int32, 4)
        diag = np.fromfile(f, np.float64, 9 * n).reshape(n, 3, 3)
        off = np.fromfile(f, np.float64, 9 * npairs).reshape(npairs, 3, 3)
        ps = np.fromfile(f, np.int32, n + 1)
        pj = np.fromfile(f, np.int32, npairs)
        pw = np.fromfile(f, np.int8, npairs)
        b = np.fromfile(f, np.float64, nv)
        x = np.fromfile(f, np.float64, nv)
        tol = np.fromfile(f, np.float64, 1)[0]
        gid = np.fromfile(f, np.int64, nloc)
        err = np.fromfile(f, np.float64, 2 * n + (nv - 3 * n))  # the stop's weights 1/D
        floor = np.fromfile(f, np.float64, 1)[0]                 # and D_min
    owner = {int(g): k for k, g in enumerate(gid[:n])}
    pj = np.array([owner.get(int(gid[j]), j) if j >= n else j for j in pj], dtype=np.int64)
    # the solver's vectors hold each component in a run of its own (n x's, n y's, n spins, walls);
    # here they go per disc (x, y, w)
    b = np.r_[b[:3 * n].reshape(3, n).T.ravel(), b[3 * n:]]
    x = np.r_[x[:3 * n].reshape(3, n).T.ravel(), x[3 * n:]]
    stop = (np.c_[err[:n], err[:n], err[n:2 * n]].ravel(), floor)
    # the code stores blocks by columns: b[3c + r]
    return n, np.transpose(diag, (0, 2, 1)), np.transpose(off, (0, 2, 1)), ps, pj, pw, b, x, tol, stop


def system(n, diag, off, ps, pj, pw, b, x):
    rows, cols, vals = [], [], []
    r3, c3 = np.repeat(np.arange(3), 3), np.tile(np.arange(3), 3)
    b = b[:3 * n].copy()
    for i in range(n):
        rows.append(3 * i + r3); cols.append(3 * i + c3); vals.append(diag[i].ravel())
        for e in range(ps[i], ps[i + 1]):
            if pw[e] >= 0:  # a wall pair: the wall's y-velocity at its start value
                b[3 * i:3 * i + 3] -= off[e][:, 1] * x[3 * n + pw[e]]
                continue
            rows.append(3 * i + r3); cols.append(3 * pj[e] + c3); vals.append(off[e].ravel())
    K = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))), shape=(3 * n, 3 * n))
    return K, b, x[:3 * n].copy()


def pcg(K, b, x, minv, tol, stop, maxit=1000):
    """Iterations to the code's stop: r.D^-1 r <= D_min tol^2 n (docs/lubrication.md, Stop)."""
    wgt, floor = stop
    tol2 = tol * tol * len(b) * floor
    r = b - K @ x
    if (r * r * wgt).sum() <= tol2:
        return 0
    z = minv(r); p = z.copy(); rz = r @ z
    for it in range(1, maxit + 1):
        q = K @ p; a = rz / (p @ q); x = x + a * p; r = r - a * q
        if (r * r * wgt).sum() <= tol2:
            return it
        z = minv(r); rzn = r @ z; p = z + (rzn / rz) * p; rz = rzn
    return maxit


def block_jacobi(n, diag):
    inv = np.linalg.inv(diag)
    return lambda r: np.einsum('nij,nj->ni', inv, r.reshape(n, 3)).ravel()


def with_translations(K, n, jacobi, groups):
    """jacobi + sum over groups of P_g (P_g^T K P_g)^-1 P_g^T, P_g the group's rigid translation."""
    if not groups:
        return jacobi
    Kd = K.tocsr()
    invs = []
    for g in groups:
        idx = np.ravel(np.c_[3 * g, 3 * g + 1])
        sub = Kd[idx][:, idx].toarray()
        P = np.tile(np.eye(2), (len(g), 1))
        invs.append(np.linalg.inv(P.T @ sub @ P))

    def apply(r):
        z = jacobi(r).reshape(n, 3)
        R = r.reshape(n, 3)
        for g, inv in zip(groups, invs):
            z[g, :2] += inv @ R[g, :2].sum(axis=0)
        return z.ravel()
    return apply


def strong_pairs(K, n, diag, theta):
    """Pairs whose translational coupling -(K_xx + K_yy) of the partner block (A + Bt: the
    normal and slip resistances) exceeds theta times the smallest diagonal."""
    c = K.tocoo()
    base = np.min(diag[:, 0, 0])
    tr = sp.csr_matrix((c.data * ((c.row % 3 == c.col % 3) & (c.row % 3 < 2)), (c.row // 3, c.col // 3)), shape=(n, n)).tocoo()
    m = (tr.row < tr.col) & (-tr.data > theta * base)
    return tr.row[m], tr.col[m]


def main():
    thetas = (0.3, 1.0)
    print("| system | block Jacobi | " + " | ".join(f"+ clusters, theta {t}" for t in thetas)
          + " | " + " | ".join(f"+ pairs, theta {t}" for t in thetas) + " | largest cluster |")
    print("| --- " * (2 + 2 * len(thetas) + 1) + "|")
    for fn in sorted(glob.glob(sys.argv[1])):
        n, diag, off, ps, pj, pw, b, x, tol, stop = load(fn)
        K, b, x = system(n, diag, off, ps, pj, pw, b, x)
        jac = block_jacobi(n, diag)
        row = [fn.split('/')[-1], str(pcg(K, b, x, jac, tol, stop))]
        big = 0
        for t in thetas:
            a, c = strong_pairs(K, n, diag, t)
            G = sp.csr_matrix((np.ones(len(a)), (a, c)), shape=(n, n))
            _, lab = connected_components(G, directed=False)
            groups = [g for g in (np.where(lab == k)[0] for k in range(lab.max() + 1)) if len(g) > 1]
            big = max([big] + [len(g) for g in groups])
            row.append(str(pcg(K, b, x, with_translations(K, n, jac, groups), tol, stop)))
        for t in thetas:
            a, c = strong_pairs(K, n, diag, t)
            row.append(str(pcg(K, b, x, with_translations(K, n, jac, [np.array([i, j]) for i, j in zip(a, c)]), tol,
                               stop)))
        row.append(str(big))
        print("| " + " | ".join(row) + " |", flush=True)


if __name__ == '__main__':
    main()
