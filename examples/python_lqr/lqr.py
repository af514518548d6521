#!/usr/bin/env python3
"""LQR at the upright position, as a dpbench external controller on dpbench_client (python/).

Python 3 standard library only. dpbench starts this program once per worker thread; `dpbench_client.serve`
speaks the protocol (docs/controller-protocol.md, version 1 or 2 as the controller file says) and asks
`Designs.controller` for one controller object per run: it designs the LQR on the reset's nominal model,
and the object's `get_control_output(x, t)` applies it to the measured state.

The design and the control law are those of dpbench's built-in `type = "lqr"` controller
(src/control/lqr.rs, riccati.rs, model/linearize.rs), operation for operation: the linear algebra
below evaluates every sum, product, pivot choice and stopping test in the order nalgebra does, so
K and S come out with the same bits and the torques equal the built-in ones.

Usage: python3 lqr.py [weights.json]     (default: weights.json in the working directory)
"""

import json
import math
import sys

PI = math.pi
TAU = math.tau

# The model keys the design reads (the reset's `model` has these and tl1, tl2).
MODEL_KEYS = ("m1", "m2", "l1", "l2", "r1", "r2", "I1", "I2", "b1", "b2", "cf1", "cf2", "Ir", "gr", "g")
ACTUATED = {"acrobot": 1, "pendubot": 0}  # index of the actuated joint
# The upright goal [pi, 0, 0, 0] as the built-in stores it: [q1* mod 2pi, wrap_pm_pi(q2*), 0, 0].
GOAL = (PI % TAU, (0.0 + PI) % TAU - PI, 0.0, 0.0)


def log(msg):
    sys.stderr.write("python_lqr: %s\n" % msg)
    sys.stderr.flush()


class DesignError(Exception):
    pass


# --- Weights ------------------------------------------------------------------------------------


def load_weights(path):
    """{robot: (Q diagonal, R, cost_to_go_cut, failure_value)} from the JSON file."""
    with open(path, encoding="utf-8") as f:
        raw = json.load(f)
    weights = {}
    for robot in ACTUATED:
        if robot not in raw:
            continue
        w = raw[robot]
        q = [float(v) for v in w["Q"]]
        r = float(w["R"])
        cut = float(w["cost_to_go_cut"])
        fail = float(w["failure_value"])
        if len(q) != 4 or not all(v >= 0.0 and math.isfinite(v) for v in q):
            raise ValueError("%s: %s.Q must be 4 finite numbers >= 0" % (path, robot))
        if not (r > 0.0 and math.isfinite(r)):
            raise ValueError("%s: %s.R must be a finite number > 0" % (path, robot))
        if math.isnan(cut) or not math.isfinite(fail):
            raise ValueError("%s: %s: cost_to_go_cut must be a number, failure_value finite" % (path, robot))
        weights[robot] = (q, r, cut, fail)
    if not weights:
        raise ValueError("%s: no weights for acrobot or pendubot" % path)
    return weights


# --- Linear algebra on lists of rows, in nalgebra's operation order -----------------------------
#
# nalgebra's products of small fixed-size matrices accumulate c_ij = a_i0 b_0j + a_i1 b_1j + ...
# left to right, its Frobenius norm sums column by column, and its LU is right-looking with the
# first largest pivot and multipliers a_ri * (1 / a_ii). Following that exactly is what makes the
# result bit-identical to dpbench's; mathematically any order would do.


def matmul(a, b):
    bt = list(zip(*b))
    out = []
    for row in a:
        out_row = []
        for col in bt:
            acc = row[0] * col[0]
            for m in range(1, len(row)):
                acc += row[m] * col[m]
            out_row.append(acc)
        out.append(out_row)
    return out


def transpose(a):
    return [list(c) for c in zip(*a)]


def add(a, b):
    return [[x + y for x, y in zip(ra, rb)] for ra, rb in zip(a, b)]


def sub(a, b):
    return [[x - y for x, y in zip(ra, rb)] for ra, rb in zip(a, b)]


def neg(a):
    return [[-x for x in r] for r in a]


def identity(n):
    return [[1.0 if i == j else 0.0 for j in range(n)] for i in range(n)]


def symmetrize(s):
    return [[(s[i][j] + s[j][i]) * 0.5 for j in range(4)] for i in range(4)]


def norm(a):
    """Frobenius norm, summed as nalgebra does for 4x4 and 8x8 matrices."""
    n = len(a)
    total = 0.0
    for j in range(n):
        c = [a[i][j] * a[i][j] for i in range(n)]
        if n == 4:
            total += (c[0] + c[2]) + (c[1] + c[3])
        else:  # 8: eight accumulators, paired (0,4), (1,5), (2,6), (3,7)
            d = c[0] + c[4]
            d += c[1] + c[5]
            d += c[2] + c[6]
            d += c[3] + c[7]
            total += d
    return math.sqrt(total)


def lu_factor(m):
    """LU with partial pivoting, on a copy: (LU, row swaps). Zero pivots are skipped."""
    a = [row[:] for row in m]
    n = len(a)
    swaps = []
    for i in range(n):
        piv, best = i, abs(a[i][i])
        for r in range(i + 1, n):
            if abs(a[r][i]) > best:
                piv, best = r, abs(a[r][i])
        diag = a[piv][i]
        if diag == 0.0:
            continue
        if piv != i:
            swaps.append((i, piv))
            a[i], a[piv] = a[piv], a[i]
        inv_diag = 1.0 / diag
        pivot = a[i]
        for r in range(i + 1, n):
            row = a[r]
            l = row[i] * inv_diag
            row[i] = l
            for k in range(i + 1, n):
                row[k] -= pivot[k] * l
    return a, swaps


def lu_solve(lu, swaps, b):
    """Solve for one right-hand side (a list); None if U is singular."""
    x = list(b)
    n = len(x)
    for i, p in swaps:
        x[i], x[p] = x[p], x[i]
    for i in range(n - 1):  # unit lower triangle, column-oriented
        c = x[i]
        for r in range(i + 1, n):
            x[r] -= c * lu[r][i]
    for i in range(n - 1, -1, -1):  # upper triangle, column-oriented
        if lu[i][i] == 0.0:
            return None
        c = x[i] / lu[i][i]
        x[i] = c
        for r in range(i):
            x[r] -= c * lu[r][i]
    return x


def lu_solve_matrix(lu, swaps, b):
    cols = [lu_solve(lu, swaps, col) for col in zip(*b)]
    return None if any(c is None for c in cols) else transpose(cols)


def finite(m):
    return all(math.isfinite(v) for row in m for v in row)


# --- Plant linearisation (src/model/plant.rs, linearize.rs) --------------------------------------


def solve2(m, r):
    """M^-1 r for a 2x2 matrix by the explicit inverse."""
    det = m[0][0] * m[1][1] - m[0][1] * m[1][0]
    return ((m[1][1] * r[0] - m[0][1] * r[1]) / det, (m[0][0] * r[1] - m[1][0] * r[0]) / det)


def linearize(p, act, x):
    """A (4x4) and the actuated column b (4) of x' = f(x, u) at (x, u = 0).

    f = [q'; M^-1 (G + B u - C q' - F)], M with motor inertia Ir and gear ratio gr,
    friction F_i = b_i q'_i + cf_i atan(100 q'_i) (so dF_i/dq'_i = b_i + 100 cf_i at rest).
    """
    m1, m2, l1, l2, r1, r2, I1, I2, b1, b2, cf1, cf2, Ir, gr, g = (p[k] for k in MODEL_KEYS)
    h = m2 * l1 * r2
    m1gr1, m2g, m2gr2 = m1 * g * r1, m2 * g, m2 * g * r2
    q1, q2, qd1, qd2 = x
    s1, s2, c1, c2 = math.sin(q1), math.sin(q2), math.cos(q1), math.cos(q2)
    s12, c12 = math.sin(q1 + q2), math.cos(q1 + q2)

    # Mass matrix M(q2).
    hc2 = h * c2
    m11 = I1 + I2 + m2 * (l1 * l1) + 2.0 * hc2 + gr * gr * Ir + Ir
    m12 = I2 + hc2 - gr * Ir
    M = ((m11, m12), (m12, I2 + gr * gr * Ir))

    # Forward dynamics q'' at (x, u = 0): gravity, Coriolis, friction (skipped when all zero).
    hs2 = h * s2
    grav = (-m1gr1 * s1 - m2g * (l1 * s1 + r2 * s12), -m2gr2 * s12)
    cqd = ((-2.0 * hs2 * qd2) * qd1 + (-hs2 * qd2) * qd2, (hs2 * qd1) * qd1)
    force = [(grav[0] + 0.0) - cqd[0], (grav[1] + 0.0) - cqd[1]]  # + B u with u = 0
    if b1 != 0.0 or b2 != 0.0 or cf1 != 0.0 or cf2 != 0.0:
        force[0] -= b1 * qd1 + cf1 * math.atan(100.0 * qd1)
        force[1] -= b2 * qd2 + cf2 * math.atan(100.0 * qd2)
    qdd = solve2(M, force)

    # dq''/dx_i = M^-1 (dG/dx_i - d(C q')/dx_i - dF/dx_i - (dM/dx_i) q''); only dM/dq2 is non-zero.
    g12 = -m2gr2 * c12
    dg_dq1 = (-m1gr1 * c1 - m2g * l1 * c1 + g12, g12)
    dm = -h * s2  # dM/dq2 = dm * [[2, 1], [1, 0]]
    dm_qdd = ((2.0 * dm) * qdd[0] + (1.0 * dm) * qdd[1], (1.0 * dm) * qdd[0] + (0.0 * dm) * qdd[1])
    dcqd_dq2 = (-h * c2 * (2.0 * qd1 * qd2 + qd2 * qd2), h * c2 * qd1 * qd1)
    dcqd_dqd1 = (-2.0 * h * s2 * qd2, 2.0 * h * s2 * qd1)
    dcqd_dqd2 = (-2.0 * h * s2 * (qd1 + qd2), 0.0)
    df1 = b1 + 100.0 * cf1 / (1.0 + (100.0 * qd1) * (100.0 * qd1))
    df2 = b2 + 100.0 * cf2 / (1.0 + (100.0 * qd2) * (100.0 * qd2))
    cols = [
        solve2(M, dg_dq1),
        solve2(M, (g12 - dcqd_dq2[0] - dm_qdd[0], g12 - dcqd_dq2[1] - dm_qdd[1])),
        solve2(M, (-dcqd_dqd1[0] - df1, -dcqd_dqd1[1] - 0.0)),
        solve2(M, (-dcqd_dqd2[0] - 0.0, -dcqd_dqd2[1] - df2)),
    ]
    a = [[0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0], [c[0] for c in cols], [c[1] for c in cols]]
    bu = solve2(M, (1.0, 0.0) if act == 0 else (0.0, 1.0))
    return a, [0.0, 0.0, bu[0], bu[1]]


# --- Riccati equation (src/control/riccati.rs) ---------------------------------------------------


def care_residual(a, g, q, s):
    """||A'S + SA - SGS + Q|| / (||A'S|| + ||SA|| + ||SGS|| + ||Q||)."""
    ats, sa, sgs = matmul(transpose(a), s), matmul(s, a), matmul(matmul(s, g), s)
    res = add(sub(add(ats, sa), sgs), q)
    return norm(res) / (norm(ats) + norm(sa) + norm(sgs) + norm(q))


def sign_solution(a, g, q):
    """S from the matrix sign W of the Hamiltonian H = [[A, -G], [-Q, -A']].

    Newton iteration Z <- (Z/c + c Z^-1)/2 with determinant scaling c = |det Z|^(1/8). The stable
    invariant subspace of H is the null space of W + I and is spanned by [I; S], so S solves
    [W12; W22 + I] S = -[W11 + I; W21] (least squares by the normal equations).
    """
    at = transpose(a)
    z = [a[i] + [-v for v in g[i]] for i in range(4)]
    z += [[-v for v in q[i]] + [-v for v in at[i]] for i in range(4)]
    no_solution = DesignError("the Hamiltonian has eigenvalues on the imaginary axis")
    for _ in range(100):
        lu, swaps = lu_factor(z)
        det = 1.0
        for i in range(8):
            det *= lu[i][i]
        det *= -1.0 if len(swaps) % 2 else 1.0
        z_inv = lu_solve_matrix(lu, swaps, identity(8))
        if z_inv is None:
            raise no_solution
        c = abs(det) ** (1.0 / 8.0)
        if not (math.isfinite(c) and c > 0.0):
            raise no_solution
        nxt = [[(z[i][j] / c + z_inv[i][j] * c) * 0.5 for j in range(8)] for i in range(8)]
        change = norm(sub(nxt, z)) / norm(nxt)
        z = nxt
        if not math.isfinite(change):
            raise no_solution
        if change < 1e-13:
            break
    else:
        raise no_solution
    eye = identity(4)
    lhs = [row[4:] for row in z[:4]] + add([row[4:] for row in z[4:]], eye)
    rhs = neg(add([row[:4] for row in z[:4]], eye)) + neg([row[:4] for row in z[4:]])
    lhs_t = transpose(lhs)
    lu, swaps = lu_factor(matmul(lhs_t, lhs))
    s = lu_solve_matrix(lu, swaps, matmul(lhs_t, rhs))
    if s is None or not finite(s):
        raise DesignError("the stable subspace of the Hamiltonian is not of the form [I; S]")
    return symmetrize(s)


def solve_lyapunov(a, c):
    """X with A'X + XA = C, as the 16x16 Kronecker system (I (x) A' + A' (x) I) vec X = vec C."""
    at = transpose(a)
    big = [[0.0] * 16 for _ in range(16)]
    for j in range(4):  # vec is column-major: X_ij is unknown i + 4 j
        for i in range(4):
            row = big[i + 4 * j]
            for k in range(4):
                row[k + 4 * j] += at[i][k]
                row[i + 4 * k] += a[k][j]
    lu, swaps = lu_factor(big)
    x = lu_solve(lu, swaps, [c[i][j] for j in range(4) for i in range(4)])
    if x is None:
        return None
    x = [[x[i + 4 * j] for j in range(4)] for i in range(4)]
    return x if finite(x) else None


def hurwitz(m):
    """True if every eigenvalue of the 4x4 matrix m has a negative real part (Routh-Hurwitz on the
    characteristic polynomial l^4 + c1 l^3 + c2 l^2 + c3 l + c4, found by Faddeev-LeVerrier)."""
    coeffs, mk = [], m
    for k in range(1, 5):
        ck = -sum(mk[i][i] for i in range(4)) / k
        coeffs.append(ck)
        mk = matmul(m, [[mk[i][j] + (ck if i == j else 0.0) for j in range(4)] for i in range(4)])
    c1, c2, c3, c4 = coeffs
    return min(coeffs) > 0.0 and c1 * c2 > c3 and c1 * c2 * c3 > c3 * c3 + c1 * c1 * c4


def design_lqr(a, b, qdiag, r):
    """Stabilising S of A'S + SA - S B R^-1 B' S + Q = 0 and K = R^-1 B' S (single input)."""
    q = [[qdiag[i] if i == j else 0.0 for j in range(4)] for i in range(4)]
    r_inv = r / (r * r)  # the diagonal of nalgebra's inverse of R = r I2
    g = [[b[i] * r_inv * b[j] for j in range(4)] for i in range(4)]  # G = B R^-1 B'

    def gain(s):  # K = R^-1 B' S
        return [(r_inv * b[2]) * s[2][j] + (r_inv * b[3]) * s[3][j] for j in range(4)]

    s = sign_solution(a, g, q)
    # Newton-Kleinman refinement: with K_k = R^-1 B' S_k, S_k+1 solves the Lyapunov equation
    # (A - B K_k)' S + S (A - B K_k) = -(Q + K_k' R K_k). Keep the best residual.
    best_res, best = care_residual(a, g, q, s), s
    for _ in range(20):
        k = gain(s)
        acl = [[a[i][j] - b[i] * k[j] for j in range(4)] for i in range(4)]
        rhs = [[-(q[i][j] + (k[i] * r) * k[j]) for j in range(4)] for i in range(4)]
        nxt = solve_lyapunov(acl, rhs)
        if nxt is None:
            break
        nxt = symmetrize(nxt)
        res = care_residual(a, g, q, nxt)
        if not math.isfinite(res):
            break
        improved = res < best_res
        if improved:
            best_res, best = res, nxt
        s = nxt
        if res < 1e-15 or not improved:
            break
    s, k = best, gain(best)
    if not best_res <= 1e-8:
        raise DesignError("relative residual %.3e after refinement (is (A, B) stabilisable?)" % best_res)
    if not hurwitz([[a[i][j] - b[i] * k[j] for j in range(4)] for i in range(4)]):
        raise DesignError("A - BK is not Hurwitz (is (A, B) stabilisable?)")
    return s, k, best_res


# --- The controller ------------------------------------------------------------------------------


# A step message exactly as dpbench writes it, matched whole; anything else goes through json.loads.
def clip(u, limit):
    return limit if u > limit else -limit if u < -limit else u


def is_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool)


class Designs:
    """LQR designs per (robot, model), cached: a sweep resets the same model many times."""

    def __init__(self, weights):
        self.weights = weights
        self.cache = {}  # (robot, model values) -> (S, K)

    def design(self, robot, model):
        key = (robot, tuple(model[k] for k in MODEL_KEYS))
        if key not in self.cache:
            if len(self.cache) >= 64:
                self.cache.clear()
            qdiag, r, _, _ = self.weights[robot]
            a, b = linearize(model, ACTUATED[robot], GOAL)
            s, k, res = design_lqr(a, b, qdiag, r)
            log("%s design: K = %r, relative residual %.2e" % (robot, k, res))
            self.cache[key] = (s, k)
        return self.cache[key]

    def controller(self, robot, model, torque_limit):
        """A run's controller, designed on the reset's nominal model (the factory of `serve`)."""
        if robot not in self.weights:
            raise ValueError("no weights for robot %r" % (robot,))
        if not isinstance(model, dict) or any(not is_number(model.get(k)) for k in MODEL_KEYS):
            raise ValueError("reset: `model` must hold the numbers %s" % ", ".join(MODEL_KEYS))
        limits = torque_limit
        if not (isinstance(limits, list) and len(limits) == 2 and all(is_number(v) and v >= 0 for v in limits)):
            raise ValueError("reset: `torque_limit` must be two numbers >= 0")
        try:
            s, k = self.design(robot, {key: float(model[key]) for key in MODEL_KEYS})
        except (DesignError, ArithmeticError) as e:
            raise ValueError("LQR design failed: %s" % e) from None
        return Lqr(make_law(s, k, self.weights[robot], [float(v) for v in limits], ACTUATED[robot]))


class Lqr:
    """One run's controller, with the reference's interface."""

    def __init__(self, law):
        self.law = law

    def get_control_output(self, x, t):
        return self.law(float(x[0]), float(x[1]), float(x[2]), float(x[3]))


def make_law(s, k, weights, limits, act):
    """The built-in control law (src/control/lqr.rs) as a closure over plain floats:
    e = [wrap(q1 - q1*), wrap(q2 - q2*), dq1, dq2], u = -K e; e'Se > cut -> failure_value;
    clip to +-limit. Sums run in nalgebra's order, so the torques have the built-in's bits."""
    _, _, cut, fail = weights
    g0, g1 = GOAL[0], GOAL[1]
    k0, k1, k2, k3 = k
    (s00, s01, s02, s03), (s10, s11, s12, s13), (s20, s21, s22, s23), (s30, s31, s32, s33) = s
    lim = limits[act]
    fail_u = (clip(fail, limits[0]), clip(fail, limits[1]))

    def law(q1, q2, dq1, dq2):
        e0 = (q1 - g0 + PI) % TAU - PI  # wrap_pm_pi; Python's % is the floored modulo
        e1 = (q2 - g1 + PI) % TAU - PI
        e2, e3 = dq1, dq2  # minus the goal's zero velocities, which changes no bit
        # cost-to-go e'(S e), the 4-vector dot product paired as nalgebra pairs it
        p0 = s00 * e0 + s01 * e1 + s02 * e2 + s03 * e3
        p1 = s10 * e0 + s11 * e1 + s12 * e2 + s13 * e3
        p2 = s20 * e0 + s21 * e1 + s22 * e2 + s23 * e3
        p3 = s30 * e0 + s31 * e1 + s32 * e2 + s33 * e3
        if (e0 * p0 + e2 * p2) + (e1 * p1 + e3 * p3) > cut:
            return fail_u
        u = -(k0 * e0 + k1 * e1 + k2 * e2 + k3 * e3)
        if u > lim:
            u = lim
        elif u < -lim:
            u = -lim
        return (u, 0.0) if act == 0 else (0.0, u)

    return law


def main(argv):
    path = argv[1] if len(argv) > 1 else "weights.json"
    try:
        weights = load_weights(path)
    except (OSError, ValueError, KeyError, TypeError) as e:
        log("cannot read the weights: %s" % e)
        return 2
    try:
        from dpbench_client import serve
    except ImportError:
        log("dpbench_client not found: set PYTHONPATH to dpbench's python/ folder or pip install ./python")
        return 2
    return serve(Designs(weights).controller)


if __name__ == "__main__":
    sys.exit(main(sys.argv))
