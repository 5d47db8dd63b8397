"""Compiled element loop of the soft discs (numba): the same model as ``hyperelastic`` and
``elasticity``, one triangle at a time.

The vectorised numpy version spends most of its time in call overhead: about fifty array
operations on arrays of a few hundred to a few thousand triangles per evaluation.  This
loop does the same arithmetic per triangle — deformation gradient, plane-stress λ3 by
Newton on ∂U/∂λ3 = 0, the monomial derivatives, the Schur complement on λ3, P and Bᵀ P — in
one pass, and leaves what the tangent needs, from which ``element_stiffness`` builds Bᵀ 𝔸 B
when a Newton step asks for it.  ``MooneyRivlinPS.response`` stays the
reference: tests hold the two to 1e-10 relative.  ``cache=True`` keeps the machine code
beside the module, so only the first run on a machine pays the compile (a few seconds).
"""

from __future__ import annotations

import numpy as np
from numba import njit

__all__ = ["compilations", "element_loop"]


def compilations() -> int:
    """How many of the simulator's compiled kernels (this module's and ``ldl``'s) were compiled,
    not loaded from numba's cache, in this process so far: a run that raised it paid the one-time
    compilation (seconds) in its wall time."""
    from numba.core.registry import CPUDispatcher

    from . import ldl

    n = 0
    for mod in (globals(), vars(ldl)):
        for obj in mod.values():
            if isinstance(obj, CPUDispatcher):
                n += sum(obj.stats.cache_misses.values())
    return n


@njit(cache=True, error_model="numpy")
def _powers(c, P):
    """P[n + 6] = c**n for n = −6 … 6 (integer powers of a cube root, by products)."""
    P[6] = 1.0
    ic = 1.0 / c
    for n in range(1, 7):
        P[6 + n] = P[5 + n] * c
        P[6 - n] = P[7 - n] * ic


@njit(cache=True, error_model="numpy")
def element_loop(x, tri, dN, area, coef, expo, thirds, U0, D1, l3, l3_lin, l_tol, l_maxit, n_dof, w):
    """Energy, gradient (n_dof,) and the smallest det F of the plane-stress Mooney–Rivlin
    triangles, and in w what their stiffness needs (``element_stiffness``).

    x (n_points, 2); tri (m, 3); dN (m, 3, 2); area (m,); coef (k,), expo (k, 3): the
    monomials c a^p j^q l^r of U, U0 their value at F = I (3 (C10 + C01)); thirds (k, 3) int:
    (p, 3q, 3r) — a^p is an integer power, j^q and l^r integer powers (|3q|, |3r| ≤ 6) of the
    cube roots of j and λ3, so a monomial costs a few products instead of an exp, and the
    λ3 Newton runs on s = λ3^(1/3) with no transcendental call at all (sixteenth session:
    two cube roots per triangle instead of two logs, and a log and four exps per Newton
    iteration; with the stiffness in two stages, 14 % faster per call with gradient only and
    20 % with the stiffness on the 5-ring specimen, minimum of 300 calls).
    D1 (1/MPa); l3 (m,): λ3 of the last evaluation,
    overwritten with the new λ3; l3_lin (m, 5): that evaluation's (a, j, ∂λ3/∂a, ∂λ3/∂j, λ3^(1/3))
    (a ≤ 0: none yet), overwritten too.  The λ3 Newton starts from the last λ3 moved along
    its derivatives (implicit function theorem on ∂U/∂λ3 = 0) — error second order in the
    change of (a, j) — and stops on a residual below l_tol or a step below 1e-6 λ3 (Newton's
    error after a step is of the order of the step's square, 1e-12 λ3 here; seventeenth
    session: the step limit was 1e-10 λ3, which took a second iteration on nearly every
    triangle to confirm a root the first had already found to 1e-12 — 11 % of the loop's time
    with the gradient, 9 % with the stiffness): one iteration, or two, instead of three or
    four.  On an inverted element (det F ≤ 0) the loop
    stops and returns that det F as the smallest; the caller raises.

    w (m, 5), overwritten: each element's (W_a, W_j, W_aa, W_aj, W_jj) — U's derivatives in
    (a, j) with λ3 eliminated — from which ``element_stiffness`` builds the blocks at the same x
    without the λ3 Newton, the monomials or the gradient (eighteenth session: until then this
    loop built them too, at order 2; but a line search accepts most points from an evaluation
    without the stiffness, and the next Newton step asks for it there)."""
    m = tri.shape[0]
    nk = coef.shape[0]
    k2 = 2.0 / D1
    grad = np.zeros(n_dof)
    energy = 0.0
    jmin = np.inf
    F = np.empty(4)
    cof = np.empty(4)
    base = np.empty(nk)                        # c a^p j^q of each monomial, this element
    PJ = np.empty(13)
    PS = np.empty(13)
    s_floor = 0.1 ** (1.0 / 3.0)               # λ3 kept above a tenth of its last value, else halved
    s_half = 0.5 ** (1.0 / 3.0)
    for e in range(m):
        # F_ij = Σ_a x_ai ∂N_a/∂X_j, flattened row-major
        for q in range(4):
            F[q] = 0.0
        for a in range(3):
            p = tri[e, a]
            for i in range(2):
                for j in range(2):
                    F[2 * i + j] += x[p, i] * dN[e, a, j]
        aa = F[0] * F[0] + F[1] * F[1] + F[2] * F[2] + F[3] * F[3]
        jj = F[0] * F[3] - F[1] * F[2]
        if jj < jmin:
            jmin = jj
        if jj <= 0.0:
            return energy, grad, jmin
        _powers(np.cbrt(jj), PJ)
        for k in range(nk):
            b = coef[k] * PJ[6 + thirds[k, 1]]
            for _ in range(thirds[k, 0]):
                b *= aa
            base[k] = b
        # the start: the last λ3 moved along its linearisation, if the volume ratio j·λ3 it
        # gives is within 2× of 1 (U's bulk term keeps it near 1); else λ3 = 1/j (j λ3 = 1) —
        # a λ3 left by a nearly flat element of a rejected trial (≈ 1e18) is never a start
        l = l3[e]
        warm = l3_lin[e, 0] > 0.0
        if warm:
            dl = l3_lin[e, 2] * (aa - l3_lin[e, 0]) + l3_lin[e, 3] * (jj - l3_lin[e, 1])
            l = l + dl
        if not 0.5 < jj * l < 2.0:
            s = PJ[5]                          # l = 1/j, s = j^(-1/3)
        elif warm:
            # s moved along the same line (ds = dl / 3s²), not cbrt(l): a start needs no more,
            # and the cube root was a tenth of the loop's time with the gradient (eighteenth
            # session); the tangent lies above the concave cube root, so s stays > cbrt(l) > 0
            s = l3_lin[e, 4] + dl / (3.0 * l3_lin[e, 4] * l3_lin[e, 4])
        else:
            s = np.cbrt(l)
        # λ3: Newton on ∂U/∂l = 0 in s = l^(1/3) (dl = 3 s² ds: to first order the step Newton on l takes;
        # from a cold start one iteration more, on average)
        for _ in range(l_maxit):
            _powers(s, PS)
            l = s * s * s
            sr = srr = 0.0
            for k in range(nk):
                r = expo[k, 2]
                t = base[k] * PS[6 + thirds[k, 2]]
                sr += r * t
                srr += r * (r - 1.0) * t
            il = 1.0 / l
            g = k2 * (jj * l - 1.0) * jj + sr * il
            h = k2 * jj * jj + srr * il * il
            ds = g / (h * 3.0 * s * s)
            s_new = s - ds
            s = s_new if s_new > s_floor * s else s_half * s
            if abs(g) < l_tol or abs(ds) < (1e-6 / 3.0) * s:
                break
        _powers(s, PS)
        l = s * s * s
        l3[e] = l
        # U and its derivatives in (a, j, l), the monomials at the final λ3
        ia, ij, il = 1.0 / aa, 1.0 / jj, 1.0 / l
        U = -U0
        sp = sq = spp = spq = sqq = spr = sqr = srr = 0.0      # Σ_k (exponent products) m_k
        for k in range(nk):
            p_, q_, r_ = expo[k, 0], expo[k, 1], expo[k, 2]
            mk = base[k] * PS[6 + thirds[k, 2]]
            U += mk
            sp += p_ * mk
            sq += q_ * mk
            spp += p_ * (p_ - 1.0) * mk
            spq += p_ * q_ * mk
            sqq += q_ * (q_ - 1.0) * mk
            spr += p_ * r_ * mk
            sqr += q_ * r_ * mk
            srr += r_ * (r_ - 1.0) * mk
        sv = jj * l - 1.0
        U += sv * sv / D1
        ga = sp * ia
        gj = sq * ij + k2 * sv * l
        # ∂λ3/∂(a, j) = −(U_al, U_jl)/U_ll at the new λ3: the next evaluation's start
        Hal = spr * ia * il
        Hjl = sqr * ij * il + k2 * (2.0 * jj * l - 1.0)
        Hll = srr * il * il + k2 * jj * jj
        l3_lin[e, 0], l3_lin[e, 1] = aa, jj
        l3_lin[e, 2], l3_lin[e, 3] = -Hal / Hll, -Hjl / Hll
        l3_lin[e, 4] = s
        energy += area[e] * U
        cof[0], cof[1], cof[2], cof[3] = F[3], -F[2], -F[1], F[0]
        # P = 2 W_a F + W_j cof F;  ∂W_e/∂x_a = A_e P ∇N_a
        for a in range(3):
            p = tri[e, a]
            for i in range(2):
                gi = 0.0
                for j in range(2):
                    gi += (2.0 * ga * F[2 * i + j] + gj * cof[2 * i + j]) * dN[e, a, j]
                grad[2 * p + i] += area[e] * gi
        Haa = spp * ia * ia                      # (Hal, Hjl, Hll: above)
        Haj = spq * ia * ij
        Hjj = sqq * ij * ij + k2 * l * l
        w[e, 0], w[e, 1] = ga, gj
        w[e, 2] = Haa - Hal * Hal / Hll
        w[e, 3] = Haj - Hal * Hjl / Hll
        w[e, 4] = Hjj - Hjl * Hjl / Hll
    return energy, grad, jmin


@njit(cache=True, error_model="numpy")
def element_stiffness(x, tri, dN, area, w, slots, out):
    """The elements' stiffness blocks at x from the w ``element_loop`` left there: added into
    ``out[slots[36 e + i]]`` (the Hessian's CSC values, ``System``) if slots are given and no
    blocks returned ((0, 36)), else returned (m, 36).  With 𝔸 = ∂P/∂F = W_aa (2F)⊗(2F) +
    W_aj ((2F)⊗cof + cof⊗(2F)) + W_jj cof⊗cof + 2 W_a 𝕀 + W_j ∂cof/∂F, the block
    A_e Σ_jl ∂N_a/∂X_j 𝔸_(ij)(kl) ∂N_b/∂X_l is, with u_ai = Σ_j 2F_ij ∂N_a/∂X_j and
    v_ai = Σ_j cof_ij ∂N_a/∂X_j (the gradient's two halves),
    A_e [W_aa u u + W_aj (u v + v u) + W_jj v v + δ_ik 2W_a ∇N_a·∇N_b + ε_ik W_j ∇N_a×∇N_b]
    — its 21 distinct entries, each written to both triangles (eighteenth session: 0.39
    against 0.63 ms on the 5-ring specimen for 𝔸 and Bᵀ𝔸B by products, the same to 3e-16)."""
    m = tri.shape[0]
    fused = slots.shape[0] > 0
    K = np.zeros((0 if fused else m, 36))
    F = np.empty(4)
    u, v, p, q = np.empty(6), np.empty(6), np.empty(6), np.empty(6)
    for e in range(m):
        for c in range(4):
            F[c] = 0.0
        for a in range(3):
            pt = tri[e, a]
            for i in range(2):
                for j in range(2):
                    F[2 * i + j] += x[pt, i] * dN[e, a, j]
        ga, gj, Waa, Waj, Wjj = w[e, 0], w[e, 1], w[e, 2], w[e, 3], w[e, 4]
        A = area[e]
        for a in range(3):
            d0, d1 = dN[e, a, 0], dN[e, a, 1]
            u[2 * a] = 2.0 * (F[0] * d0 + F[1] * d1)
            u[2 * a + 1] = 2.0 * (F[2] * d0 + F[3] * d1)
            v[2 * a] = F[3] * d0 - F[2] * d1             # cof F's rows: (F11, −F10), (−F01, F00)
            v[2 * a + 1] = F[0] * d1 - F[1] * d0
        for r in range(6):
            p[r] = A * (Waa * u[r] + Waj * v[r])
            q[r] = A * (Waj * u[r] + Wjj * v[r])
        g2, gjA = 2.0 * ga * A, gj * A
        for a in range(3):
            for b in range(a, 3):
                G = g2 * (dN[e, a, 0] * dN[e, b, 0] + dN[e, a, 1] * dN[e, b, 1])
                C = gjA * (dN[e, a, 0] * dN[e, b, 1] - dN[e, a, 1] * dN[e, b, 0])
                for i in range(2):
                    r = 2 * a + i
                    for k in range(2):
                        if b == a and k < i:
                            continue                     # the diagonal block's lower half: its mirror
                        c = 2 * b + k
                        val = p[r] * u[c] + q[r] * v[c]
                        if i == k:
                            val += G
                        elif i == 0:
                            val += C
                        else:
                            val -= C
                        if fused:
                            out[slots[36 * e + 6 * r + c]] += val
                            if r != c:
                                out[slots[36 * e + 6 * c + r]] += val
                        else:
                            K[e, 6 * r + c] = val
                            K[e, 6 * c + r] = val
    return K


@njit(cache=True)
def _smooth_penalty(g, k, w):
    """contact_laws.smooth_penalty for one gap: e, e', e''."""
    u = -g if g < 0.0 else 0.0
    if u < w:
        return k * u**3 / (6.0 * w), -k * u * u / (2.0 * w), k * u / w
    return k * (0.5 * u * u - 0.5 * w * u + w * w / 6.0), -k * (u - 0.5 * w), k


@njit(cache=True)
def _triplets(n):
    """Empty Hessian triplet arrays (rows, cols, vals) of length n."""
    return np.empty(n, dtype=np.int64), np.empty(n, dtype=np.int64), np.empty(n)


@njit(cache=True)
def _gaps(P, x, q, shift, reach):
    """Gaps |P − x[q] − s| − reach of points P (m, 2) to circle centres, and how many are < 0."""
    m = P.shape[0]
    gaps = np.empty(m)
    n_act = 0
    for c in range(m):
        dx = P[c, 0] - x[q[c], 0] - shift[c, 0]
        dy = P[c, 1] - x[q[c], 1] - shift[c, 1]
        gaps[c] = np.sqrt(dx * dx + dy * dy) - reach[c]
        if gaps[c] < 0.0:
            n_act += 1
    return gaps, n_act


@njit(cache=True)
def _pair_block(dx, dy, g, k, width, K):
    """One pressing point–circle pair at separation (dx, dy), gap g: (energy, e', ux, uy), and
    K (2, 2) filled with its Hessian block e'' u⊗u + (e'/d)(I − u⊗u) on the point."""
    dist = max(np.sqrt(dx * dx + dy * dy), 1e-300)
    ux, uy = dx / dist, dy / dist
    e, de, d2e = _smooth_penalty(g, k, width)
    uu = ((ux * ux, ux * uy), (uy * ux, uy * uy))
    for i in range(2):
        for j in range(2):
            K[i, j] = d2e * uu[i][j] + (de / dist) * ((1.0 if i == j else 0.0) - uu[i][j])
    return e, de, ux, uy


@njit(cache=True)
def pair_loop(x, p, q, shift, reach, k, width, n_dof, order):
    """hard_contact.pair_terms, one pair at a time: energy, gradient (n_dof,), the Hessian
    triplets of the pressing pairs (rows, cols, vals; 16 per pair), ∂E/∂s (m, 2), gaps (m,)."""
    m = p.shape[0]
    grad = np.zeros(n_dof)
    dEds = np.zeros((m, 2))
    gaps, n_act = _gaps(x[p], x, q, shift, reach)
    rows, cols, vals = _triplets(16 * n_act if order >= 2 else 0)
    energy = 0.0
    t = 0
    dofs = np.empty(4, dtype=np.int64)
    Kpp = np.empty((2, 2))
    for c in range(m):
        g = gaps[c]
        if g >= 0.0:
            continue
        dx = x[p[c], 0] - x[q[c], 0] - shift[c, 0]
        dy = x[p[c], 1] - x[q[c], 1] - shift[c, 1]
        e, de, ux, uy = _pair_block(dx, dy, g, k[c], width, Kpp)
        energy += e
        fx, fy = de * ux, de * uy
        grad[2 * p[c]] += fx
        grad[2 * p[c] + 1] += fy
        grad[2 * q[c]] -= fx
        grad[2 * q[c] + 1] -= fy
        dEds[c, 0], dEds[c, 1] = -fx, -fy
        if order < 2:
            continue
        # Kpp on (p, p), (q, q); minus it on (p, q), (q, p)
        dofs[0], dofs[1], dofs[2], dofs[3] = 2 * p[c], 2 * p[c] + 1, 2 * q[c], 2 * q[c] + 1
        for a in range(4):
            for b in range(4):
                sgn = 1.0 if (a < 2) == (b < 2) else -1.0
                rows[t] = dofs[a]
                cols[t] = dofs[b]
                vals[t] = sgn * Kpp[a % 2, b % 2]
                t += 1
    return energy, grad, rows, cols, vals, dEds, gaps


@njit(cache=True)
def sample_pair_loop(x, a, b, Ma, Mb, q, shift, reach, k, width, n_dof, order):
    """``pair_loop`` for sample points that are linear in two nodes: P = Ma·x[a] + Mb·x[b]
    (Ma, Mb (m, 2, 2)) against circle centres x[q] seen through the image shifts, gap
    |P − x[q] − s| − reach.  By the chain rule ∂g/∂x[a] = Maᵀu, and the Hessian of a pair is
    Tᵀ K T on (a, b, q) with T = [Ma, Mb, −I] and K the point pair's 2×2 block (36 triplets
    per pressing pair).  Returns energy, gradient, triplets, ∂E/∂s (m, 2), gaps (m,)."""
    m = a.shape[0]
    grad = np.zeros(n_dof)
    dEds = np.zeros((m, 2))
    P = np.empty((m, 2))
    for c in range(m):
        for i in range(2):
            P[c, i] = (Ma[c, i, 0] * x[a[c], 0] + Ma[c, i, 1] * x[a[c], 1]
                       + Mb[c, i, 0] * x[b[c], 0] + Mb[c, i, 1] * x[b[c], 1])
    gaps, n_act = _gaps(P, x, q, shift, reach)
    rows, cols, vals = _triplets(36 * n_act if order >= 2 else 0)
    energy = 0.0
    t = 0
    dofs = np.empty(6, dtype=np.int64)
    T = np.zeros((2, 6))
    K = np.empty((2, 2))
    KT = np.empty((2, 6))
    for c in range(m):
        g = gaps[c]
        if g >= 0.0:
            continue
        dx = P[c, 0] - x[q[c], 0] - shift[c, 0]
        dy = P[c, 1] - x[q[c], 1] - shift[c, 1]
        e, de, ux, uy = _pair_block(dx, dy, g, k[c], width, K)
        energy += e
        fx, fy = de * ux, de * uy
        for j in range(2):
            grad[2 * a[c] + j] += Ma[c, 0, j] * fx + Ma[c, 1, j] * fy
            grad[2 * b[c] + j] += Mb[c, 0, j] * fx + Mb[c, 1, j] * fy
        grad[2 * q[c]] -= fx
        grad[2 * q[c] + 1] -= fy
        dEds[c, 0], dEds[c, 1] = -fx, -fy
        if order < 2:
            continue
        for i in range(2):
            for j in range(2):
                T[i, j] = Ma[c, i, j]
                T[i, 2 + j] = Mb[c, i, j]
                T[i, 4 + j] = -1.0 if i == j else 0.0
        for i in range(2):
            for j in range(6):
                KT[i, j] = K[i, 0] * T[0, j] + K[i, 1] * T[1, j]
        dofs[0], dofs[1], dofs[2], dofs[3] = 2 * a[c], 2 * a[c] + 1, 2 * b[c], 2 * b[c] + 1
        dofs[4], dofs[5] = 2 * q[c], 2 * q[c] + 1
        for r in range(6):
            for s in range(6):
                rows[t] = dofs[r]
                cols[t] = dofs[s]
                vals[t] = T[0, r] * KT[0, s] + T[1, r] * KT[1, s]
                t += 1
    return energy, grad, rows, cols, vals, dEds, gaps


@njit(cache=True)
def nearest_boundary_point(x, rows_p, shift, bn, rows_j):
    """soft_contact.NodeSegmentContact._active, one row at a time: for node p (seen through
    the image shift) against the boundary polygon bn[j]: inside (crossing number of the
    ray towards +x), the nearest segment (first minimum) and the parameter t on it, and
    the distance.  Returns inside (R,), q (R, 2), ia, ib (R,), t (R,), dist (R,)."""
    R = rows_p.shape[0]
    nb = bn.shape[1]
    inside = np.zeros(R, dtype=np.bool_)
    qq = np.empty((R, 2))
    ia = np.empty(R, dtype=np.int64)
    ib = np.empty(R, dtype=np.int64)
    tt = np.empty(R)
    dd = np.empty(R)
    for r in range(R):
        qx = x[rows_p[r], 0] - shift[r, 0]
        qy = x[rows_p[r], 1] - shift[r, 1]
        qq[r, 0], qq[r, 1] = qx, qy
        best = np.inf
        crossings = 0
        for s in range(nb):
            a = bn[rows_j[r], s]
            b = bn[rows_j[r], (s + 1) % nb]
            ax, ay, bx, by = x[a, 0], x[a, 1], x[b, 0], x[b, 1]
            ex, ey = bx - ax, by - ay
            l2 = ex * ex + ey * ey
            t = ((qx - ax) * ex + (qy - ay) * ey) / l2
            t = min(max(t, 0.0), 1.0)
            cx, cy = ax + t * ex - qx, ay + t * ey - qy
            dist = np.sqrt(cx * cx + cy * cy)
            if dist < best:
                best = dist
                ia[r], ib[r], tt[r] = a, b, t
            if (ay > qy) != (by > qy):
                xc = ax + (qy - ay) * ex / (by - ay)
                if qx < xc:
                    crossings += 1
        inside[r] = crossings % 2 == 1
        dd[r] = best
    return inside, qq, ia, ib, tt, dd


@njit(cache=True)
def csc_from_triplets(rows, cols, vals, n):
    """Sum duplicate (row, col, val) triplets into CSC arrays (data, indices, indptr) of an
    n × n matrix with sorted row indices and every diagonal entry present."""
    nt = rows.shape[0]
    count = np.zeros(n + 1, dtype=np.int64)
    for t in range(nt):
        count[cols[t] + 1] += 1
    for j in range(n):
        count[j + 1] += 1                      # the diagonal
    for j in range(n):
        count[j + 1] += count[j]
    start = count.copy()
    r_sorted = np.empty(nt + n, dtype=np.int64)
    v_sorted = np.empty(nt + n)
    for j in range(n):
        r_sorted[start[j]] = j
        v_sorted[start[j]] = 0.0
        start[j] += 1
    for t in range(nt):
        c = cols[t]
        r_sorted[start[c]] = rows[t]
        v_sorted[start[c]] = vals[t]
        start[c] += 1
    indptr = np.zeros(n + 1, dtype=np.int32)
    indices = np.empty(nt + n, dtype=np.int32)
    data = np.empty(nt + n)
    mark = np.full(n, -1, dtype=np.int64)     # position of row r in the current column
    nnz = 0
    for j in range(n):
        col_start = nnz
        for s in range(count[j], count[j + 1]):
            r = r_sorted[s]
            if mark[r] < col_start:
                mark[r] = nnz
                indices[nnz] = r
                data[nnz] = v_sorted[s]
                nnz += 1
            else:
                data[mark[r]] += v_sorted[s]
        # sort the column's rows (insertion sort: a column holds a few dozen entries)
        for a in range(col_start + 1, nnz):
            ri, di = indices[a], data[a]
            b = a - 1
            while b >= col_start and indices[b] > ri:
                indices[b + 1] = indices[b]
                data[b + 1] = data[b]
                b -= 1
            indices[b + 1] = ri
            data[b + 1] = di
        indptr[j + 1] = nnz
    return data[:nnz].copy(), indices[:nnz].copy(), indptr


@njit(cache=True)
def csc_slots(indptr, indices, rows, cols):
    """(t,) position in ``data`` of each triplet (rows[t], cols[t]) of a CSC pattern with
    sorted row indices that holds them all."""
    out = np.empty(rows.shape[0], dtype=np.int64)
    for t in range(rows.shape[0]):
        lo, hi = indptr[cols[t]], indptr[cols[t] + 1]
        while lo < hi:
            mid = (lo + hi) // 2
            if indices[mid] < rows[t]:
                lo = mid + 1
            else:
                hi = mid
        out[t] = lo
    return out


@njit(cache=True)
def csc_upper(indptr, indices, data, n):
    """The upper triangle (row ≤ column) of a CSC matrix with sorted rows."""
    up = np.zeros(n + 1, dtype=np.int32)
    ui = np.empty(indices.shape[0], dtype=np.int32)
    ud = np.empty(indices.shape[0])
    k = 0
    for j in range(n):
        for s in range(indptr[j], indptr[j + 1]):
            if indices[s] > j:
                break
            ui[k] = indices[s]
            ud[k] = data[s]
            k += 1
        up[j + 1] = k
    return ud[:k].copy(), ui[:k].copy(), up


@njit(cache=True)
def wall_loop(x, points, reach, k, width, W, top, n_dof, order):
    """walls.Walls.evaluate, one point at a time: energy, gradient (n_dof,), the diagonal
    Hessian entries (dofs, values) and Σ e'(g) over the plate (the top wall).  Gaps of point
    p (minus its reach r): p_x − r, W − p_x − r, p_y − r, top − p_y − r; inward normals +x,
    −x, +y, −y."""
    m = points.shape[0]
    grad = np.zeros(n_dof)
    hr = np.empty(4 * m if order >= 2 else 0, dtype=np.int64)
    hv = np.empty(4 * m if order >= 2 else 0)
    nh = 0
    energy = 0.0
    plate = 0.0
    for c in range(m):
        px, py = x[points[c], 0], x[points[c], 1]
        for w in range(4):
            if w == 0:
                g, axis, sgn = px - reach[c], 0, 1.0
            elif w == 1:
                g, axis, sgn = W - px - reach[c], 0, -1.0
            elif w == 2:
                g, axis, sgn = py - reach[c], 1, 1.0
            else:
                g, axis, sgn = top - py - reach[c], 1, -1.0
            if g >= 0.0:
                continue
            e, de, d2e = _smooth_penalty(g, k[c], width)
            energy += e
            dof = 2 * points[c] + axis
            grad[dof] += sgn * de
            if w == 3:
                plate += de
            if order >= 2:
                hr[nh] = dof
                hv[nh] = d2e
                nh += 1
    return energy, grad, hr[:nh].copy(), hv[:nh].copy(), plate


@njit(cache=True)
def csc_embed(sp_, si, ap, ai, ad, n):
    """The values of CSC matrix (ap, ai, ad) on the pattern (sp_, si) ⊇ its own (both with
    sorted rows): (data on the pattern, True), or (…, False) when an entry is missing."""
    out = np.zeros(si.shape[0])
    for j in range(n):
        s = sp_[j]
        s_end = sp_[j + 1]
        for a in range(ap[j], ap[j + 1]):
            while s < s_end and si[s] < ai[a]:
                s += 1
            if s == s_end or si[s] != ai[a]:
                return out, False
            out[s] = ad[a]
    return out, True


@njit(cache=True)
def _turn_slope(u, ent, wt, scale, a, b, d, eps):
    """∂D/∂δ of one turn at δ = d: Σ scale w clip((u + w d)/ε, −1, 1) over its contacts a … b."""
    f = 0.0
    for q in range(a, b):
        c, w = ent[q], wt[q]
        z = (u[c] + w * d) / eps
        f += scale[c] * w * (1.0 if z > 1.0 else (-1.0 if z < -1.0 else z))
    return f


@njit(cache=True)
def turn_sweeps(u, rot, v, scale, eps, n_points, sweeps, tol):
    """Exact block minimisation of the friction work D = Σ_k scale_k H_ε(u_k) over the turns:
    (n_points,) changes δ of the rotation points' x (arc length r·φ) by Gauss–Seidel sweeps, one
    turn at a time, each set to the exact minimiser of D with the others held.

    u (k,) slips at the current point; rot (k, 2), v (k, 2): each contact's rotation points and
    weights (v = 0: an empty slot); D along one turn δ is Σ scale H_ε(u + v δ): convex, its
    derivative Σ scale v clip((u + v δ)/ε, −1, 1) nondecreasing and piecewise linear with
    breakpoints (±ε − u)/v, so its root is found exactly between two breakpoints (a flat zero
    stretch: the point of it nearest δ = 0, the smallest move).  Sweeps stop when no turn moves
    more than ``tol``.  Only friction depends on the turns, so this lowers the total energy."""
    k = u.shape[0]
    u = u.copy()
    # a contact's weight on each of its turns (both slots on one turn — a disc against its
    # own periodic image — add up)
    vv = v.copy()
    for c in range(k):
        if rot[c, 0] == rot[c, 1] and vv[c, 0] != 0.0 and vv[c, 1] != 0.0:
            vv[c, 0] += vv[c, 1]
            vv[c, 1] = 0.0
    cnt = np.zeros(n_points + 1, dtype=np.int64)
    for c in range(k):
        for j in range(2):
            if vv[c, j] != 0.0:
                cnt[rot[c, j] + 1] += 1
    for p in range(n_points):
        cnt[p + 1] += cnt[p]
    nxt = cnt[:n_points].copy()
    ent = np.empty(cnt[n_points], dtype=np.int64)          # contact index per (point, slot)
    wt = np.empty(cnt[n_points])
    for c in range(k):
        for j in range(2):
            if vv[c, j] != 0.0:
                q = nxt[rot[c, j]]
                ent[q] = c
                wt[q] = vv[c, j]
                nxt[rot[c, j]] = q + 1
    delta = np.zeros(n_points)
    bp = np.empty(2 * max(1, int(np.max(cnt[1:] - cnt[:-1])) if n_points > 0 else 1))
    for _ in range(sweeps):
        moved = 0.0
        for p in range(n_points):
            a, b = cnt[p], cnt[p + 1]
            if a == b:
                continue
            m = 0
            for q in range(a, b):
                c, w = ent[q], wt[q]
                bp[m] = (eps - u[c]) / w
                bp[m + 1] = (-eps - u[c]) / w
                m += 2
            s = np.sort(bp[:m])
            # f'(δ) at each breakpoint; f' < 0 below all of them, > 0 above.  |f'| within ftol (a
            # rounding of the sum, relative to its largest possible value) counts as zero, so a
            # flat stretch between opposite slipping contacts of equal force is recognised
            ftol = 0.0
            for q in range(a, b):
                ftol += scale[ent[q]] * abs(wt[q])
            ftol *= 1e-12
            lo_d, lo_f = s[0], -1.0
            root = 0.0
            found = False
            for i in range(m):
                d = s[i]
                f = _turn_slope(u, ent, wt, scale, a, b, d, eps)
                if f >= -ftol:
                    if f <= ftol:
                        # f' = 0 from d on, over a flat stretch: take its point nearest δ = 0
                        hi = d
                        for i2 in range(i + 1, m):
                            if _turn_slope(u, ent, wt, scale, a, b, s[i2], eps) > ftol:
                                break
                            hi = s[i2]
                        root = min(max(0.0, d), hi)
                    elif i == 0:
                        root = d
                    else:
                        root = lo_d + (d - lo_d) * (-lo_f) / (f - lo_f)
                    found = True
                    break
                lo_d, lo_f = d, f
            if not found:
                continue
            if root != 0.0:
                for q in range(a, b):
                    u[ent[q]] += wt[q] * root
                delta[p] += root
                if abs(root) > moved:
                    moved = abs(root)
        if moved <= tol:
            break
    return delta


@njit(cache=True)
def csc_scatter(indptr, indices, fixed_slots, fixed_vals, rows, cols, vals, data):
    """Values on a CSC pattern with sorted rows, added into ``data`` (its values so far, e.g.
    zeros): ``fixed_vals`` at their known slots, the triplets (rows, cols, vals) at theirs (a
    binary search in each column; duplicates summed).  Returns (data, missing): the indices of
    the triplets the pattern lacks (data then lacks them too)."""
    for t in range(fixed_slots.shape[0]):
        data[fixed_slots[t]] += fixed_vals[t]
    missing = np.empty(rows.shape[0], dtype=np.int64)
    n_missing = 0
    for t in range(rows.shape[0]):
        r = rows[t]
        lo, hi = indptr[cols[t]], indptr[cols[t] + 1]
        end = hi
        while lo < hi:
            mid = (lo + hi) // 2
            if indices[mid] < r:
                lo = mid + 1
            else:
                hi = mid
        if lo == end or indices[lo] != r:
            missing[n_missing] = t
            n_missing += 1
        else:
            data[lo] += vals[t]
    return data, missing[:n_missing].copy()


@njit(cache=True)
def csc_union_map(ap, ai, bp, bi, n):
    """The union of two CSC patterns with sorted rows, (indptr, indices, where) with
    ``where[k]`` the new position of entry k of the first."""
    up = np.zeros(n + 1, dtype=np.int32)
    ui = np.empty(ai.shape[0] + bi.shape[0], dtype=np.int32)
    where = np.empty(ai.shape[0], dtype=np.int64)
    k = 0
    for j in range(n):
        a, a_end, b, b_end = ap[j], ap[j + 1], bp[j], bp[j + 1]
        while a < a_end or b < b_end:
            if b >= b_end or (a < a_end and ai[a] < bi[b]):
                ui[k] = ai[a]
                where[a] = k
                a += 1
            elif a >= a_end or bi[b] < ai[a]:
                ui[k] = bi[b]
                b += 1
            else:
                ui[k] = ai[a]
                where[a] = k
                a += 1
                b += 1
            k += 1
        up[j + 1] = k
    return up, ui[:k].copy(), where


@njit(cache=True)
def pinned_slots(indptr, indices, n, pinned):
    """Slots of a CSC pattern in a pinned dof's row or column: (off-diagonal ones, diagonal ones)."""
    off = np.empty(indices.shape[0], dtype=np.int64)
    diag = np.empty(n, dtype=np.int64)
    no = nd = 0
    for j in range(n):
        for s in range(indptr[j], indptr[j + 1]):
            r = indices[s]
            if pinned[j] or pinned[r]:
                if r == j:
                    diag[nd] = s
                    nd += 1
                else:
                    off[no] = s
                    no += 1
    return off[:no].copy(), diag[:nd].copy()


@njit(cache=True)
def friction_slip(x, x0, pts, w, rot, v, t, ds):
    """friction.Friction.slip, one contact at a time: u_k = t_k·(Σ_j w_kj Δx_{P_kj} − Δs_k)
    + Σ_j v_kj Δ(rφ)_{R_kj} with Δ = x − x0 and Δs_k = ds[k]."""
    k = pts.shape[0]
    u = np.empty(k)
    for c in range(k):
        ax = -ds[c, 0]
        ay = -ds[c, 1]
        for j in range(3):
            p = pts[c, j]
            ax += w[c, j] * (x[p, 0] - x0[p, 0])
            ay += w[c, j] * (x[p, 1] - x0[p, 1])
        uc = t[c, 0] * ax + t[c, 1] * ay
        for j in range(2):
            r = rot[c, j]
            uc += v[c, j] * (x[r, 0] - x0[r, 0])
        u[c] = uc
    return u


@njit(cache=True)
def friction_loop(x, x0, pts, w, rot, v, t, ds, scale, eps, order, n_dof):
    """friction.Friction.evaluate, one contact at a time: the work Σ scale_k H_ε(u_k) (Huber),
    its gradient (n_dof,), the Hessian triplets of the sticking contacts (|u| ≤ ε; up to 8 × 8
    dofs each: x, y of the three translating points, x of the two turns; the dofs a contact
    does not move — an empty slot's — give no entry) and the friction
    forces f_k = scale_k H_ε'(u_k)."""
    k = pts.shape[0]
    u = friction_slip(x, x0, pts, w, rot, v, t, ds)
    n_stick = 0
    if order >= 2:
        for c in range(k):
            if abs(u[c]) <= eps:
                n_stick += 1
    rows = np.empty(64 * n_stick, dtype=np.int64)
    cols = np.empty(64 * n_stick, dtype=np.int64)
    vals = np.empty(64 * n_stick)
    grad = np.zeros(n_dof)
    f = np.empty(k)
    dofs = np.empty(8, dtype=np.int64)
    du = np.empty(8)
    energy = 0.0
    m = 0
    for c in range(k):
        uc = u[c]
        a = abs(uc)
        stick = a <= eps
        if stick:
            H, dH = 0.5 * uc * uc / eps, uc / eps
        else:
            H, dH = a - 0.5 * eps, (1.0 if uc > 0.0 else -1.0)
        energy += scale[c] * H
        fc = scale[c] * dH
        f[c] = fc
        for j in range(3):
            dofs[2 * j] = 2 * pts[c, j]
            dofs[2 * j + 1] = 2 * pts[c, j] + 1
            du[2 * j] = w[c, j] * t[c, 0]
            du[2 * j + 1] = w[c, j] * t[c, 1]
        for j in range(2):
            dofs[6 + j] = 2 * rot[c, j]
            du[6 + j] = v[c, j]
        for q in range(8):
            grad[dofs[q]] += fc * du[q]
        if order >= 2 and stick:
            s2 = scale[c] / eps
            for q1 in range(8):
                if du[q1] == 0.0:           # an empty slot (or a component t does not have): no entry
                    continue
                for q2 in range(8):
                    if du[q2] == 0.0:
                        continue
                    rows[m] = dofs[q1]
                    cols[m] = dofs[q2]
                    vals[m] = s2 * du[q1] * du[q2]
                    m += 1
    return energy, grad, rows[:m], cols[:m], vals[:m], f


@njit(cache=True)
def segment_contact_loop(x, rows_p, shift, bn, rows_j, rows_k, depth, width, n_dof, order):
    """soft_contact.NodeSegmentContact.evaluate, one candidate row at a time (its numpy form,
    ``reference_evaluate``, is the reference): the nearest boundary point of the target
    (``nearest_boundary_point``), and for the rows in contact (inside, less than ``depth``
    from the boundary) the gap g — (q − a)·ν on a segment, −|q − v| at a vertex — its
    gradient over (p, a, b), its exact curvature (order 2) and the penalty's energy.

    Returns energy, gradient (n_dof,), the Hessian triplets (36 per contact, in the order of
    ``evaluation.block_triplets``: e'' ∇g⊗∇g + e' ∇²g), ∂E/∂s (m, 2) and the indices (m,) of
    the rows in contact."""
    inside, q, ia, ib, t, dist = nearest_boundary_point(x, rows_p, shift, bn, rows_j)
    R = rows_p.shape[0]
    m = 0
    for r in range(R):
        if inside[r] and dist[r] < depth:
            m += 1
    act = np.empty(m, dtype=np.int64)
    m = 0
    for r in range(R):
        if inside[r] and dist[r] < depth:
            act[m] = r
            m += 1
    grad = np.zeros(n_dof)
    nh = 36 * m if order >= 2 else 0
    hr = np.empty(nh, dtype=np.int64)
    hc = np.empty(nh, dtype=np.int64)
    hv = np.empty(nh)
    dEds = np.empty((m, 2))
    dg = np.empty(6)
    H = np.zeros((6, 6))
    dofs = np.empty(6, dtype=np.int64)
    energy = 0.0
    for c in range(m):
        r = act[c]
        qx, qy = q[r, 0], q[r, 1]
        a, b = ia[r], ib[r]
        ax, ay, bx, by = x[a, 0], x[a, 1], x[b, 0], x[b, 1]
        for i in range(6):
            dg[i] = 0.0
            for j in range(6):
                H[i, j] = 0.0
        if 0.0 < t[r] < 1.0:
            # on a segment: g = w·ν, w = q − a, e = b − a, ν = (e_y, −e_x)/l; γ = ∂g/∂e
            ex, ey = bx - ax, by - ay
            l = np.sqrt(ex * ex + ey * ey)
            nx, ny = ey / l, -ex / l
            wx, wy = qx - ax, qy - ay
            g = wx * nx + wy * ny
            gx = -wy / l - g / (l * l) * ex
            gy = wx / l - g / (l * l) * ey
            dg[0], dg[1] = nx, ny
            dg[2], dg[3] = -nx - gx, -ny - gy
            dg[4], dg[5] = gx, gy
            if order >= 2:
                hx, hy = ex / l, ey / l
                # Mwe = (J − ν⊗ê)/l, Mee = −(γ⊗ê + ê⊗γ)/l − g (I − ê⊗ê)/l²  (J = [[0, 1], [−1, 0]])
                mwe00, mwe01 = (0.0 - nx * hx) / l, (1.0 - nx * hy) / l
                mwe10, mwe11 = (-1.0 - ny * hx) / l, (0.0 - ny * hy) / l
                s = g / (l * l)
                mee00 = -(2.0 * gx * hx) / l - s * (1.0 - hx * hx)
                mee01 = -(gx * hy + hx * gy) / l - s * (0.0 - hx * hy)
                mee11 = -(2.0 * gy * hy) / l - s * (1.0 - hy * hy)
                # H over (p, a, b) = Tᵀ [[0, Mwe], [Mweᵀ, Mee]] T with w = p − a, e = b − a:
                # ∂/∂p = ∂/∂w, ∂/∂b = ∂/∂e, ∂/∂a = −∂/∂w − ∂/∂e
                Mwe = ((mwe00, mwe01), (mwe10, mwe11))
                Mee = ((mee00, mee01), (mee01, mee11))
                for i in range(2):
                    for j in range(2):
                        ww, we, ew, ee = 0.0, Mwe[i][j], Mwe[j][i], Mee[i][j]
                        # blocks (P, A, B) from (w, e): P = w, B = e, A = −w − e
                        H[i, j] = ww
                        H[i, 4 + j] = we
                        H[4 + i, j] = ew
                        H[4 + i, 4 + j] = ee
                        H[i, 2 + j] = -ww - we
                        H[2 + i, j] = -ww - ew
                        H[4 + i, 2 + j] = -ew - ee
                        H[2 + i, 4 + j] = -we - ee
                        H[2 + i, 2 + j] = ww + we + ew + ee
        else:
            # at a vertex v (a for t ≤ 0, b for t ≥ 1): g = −|q − v|
            col = 2 if t[r] <= 0.0 else 4
            vx, vy = (ax, ay) if col == 2 else (bx, by)
            dx, dy = qx - vx, qy - vy
            dl = max(np.sqrt(dx * dx + dy * dy), 1e-300)
            ux, uy = dx / dl, dy / dl
            g = -dl
            dg[0], dg[1] = -ux, -uy
            dg[col], dg[col + 1] = ux, uy
            if order >= 2:
                Hd = ((-(1.0 - ux * ux) / dl, ux * uy / dl), (uy * ux / dl, -(1.0 - uy * uy) / dl))
                for i in range(2):
                    for j in range(2):
                        H[i, j] = Hd[i][j]
                        H[col + i, col + j] = Hd[i][j]
                        H[i, col + j] = -Hd[i][j]
                        H[col + i, j] = -Hd[i][j]
        e, de, d2e = _smooth_penalty(g, rows_k[r], width)
        energy += e
        p = rows_p[r]
        dofs[0], dofs[1], dofs[2], dofs[3], dofs[4], dofs[5] = 2 * p, 2 * p + 1, 2 * a, 2 * a + 1, 2 * b, 2 * b + 1
        for i in range(6):
            grad[dofs[i]] += de * dg[i]
        dEds[c, 0], dEds[c, 1] = -de * dg[0], -de * dg[1]          # q = x_p − s
        if order >= 2:
            for i in range(6):
                for j in range(6):
                    k = 36 * c + 6 * i + j
                    hr[k] = dofs[i]
                    hc[k] = dofs[j]
                    hv[k] = d2e * dg[i] * dg[j] + de * H[i, j]
    return energy, grad, hr, hc, hv, dEds, act
