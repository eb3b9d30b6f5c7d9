// galvaplan's solver for Ipopt's KKT systems (private).
//
// Ipopt solves, at every iteration, the symmetric indefinite augmented system
//
//   K = [ W + Σ + δ_w I      Jᵀ    ]
//       [      J          −δ_c I   ]           (Wächter & Biegler 2006, eq. 13)
//
// and needs its inertia (the number of negative eigenvalues must equal the number of
// constraints; otherwise Ipopt raises δ_w). Debian's Ipopt has only MUMPS, whose fixed cost per
// call dominates our small, banded problems (the zigzag's K has 1,423 rows; with MUMPS alone its
// solve takes ~3× as long, docs/optimal_control.md). This solver has two paths:
//
// 1. The fast path: SuiteSparse's LDL (Davis, ACM TOMS 31(4), 2005, Alg. 849) — a sparse LDLᵀ
//    with 1×1 pivots — in SuiteSparse's approximate-minimum-degree order (AMD, Amestoy, Davis &
//    Duff 1996):
//
//      P (K + R) Pᵀ = L D Lᵀ,    R = diag(r_k),  r_k = +δ if K_kk > 0, −δ otherwise,
//
//    with a static regularization δ = kRegularization (then δ₂ = kSecondRegularization when a
//    pivot fails the test below), so that a zero diagonal (the constraint rows; the positions,
//    on which the dynamics do not depend) gives no exact zero pivot. By
//    Sylvester's law of inertia, D's signs are the inertia of K + R — that of K unless K has an
//    eigenvalue within δ of zero — provided each pivot is computed accurately. Without pivoting
//    that is not guaranteed: d_k = K_kk + r_k − Σ_i L_ki² d_i may cancel. A pivot is accepted
//    when it is large against the terms it came from (a relative pivot tolerance),
//
//      |d_k| > τ_k (|K_kk| + δ + Σ_i L_ki² |d_i|),    τ_k = γ_{m_k+1} = (m_k+1) u / (1 − (m_k+1)
//      u),
//
//    with u the unit roundoff and m_k the entries in row k of L: the worst-case backward error of
//    the pivot's own sum (Higham, Accuracy and Stability of Numerical Algorithms, 2nd ed., Thm.
//    10.3); below it the pivot's sign, and so the inertia, is rounding. The solution is of K + R,
//    not K: Ipopt's iterative refinement (on the unperturbed system) removes the O(δ) difference.
//
// 2. The fallback: MUMPS (threshold pivoting, 2×2 pivots, null-pivot detection) factorizes the
//    same matrix when the fast path rejects a pivot at δ₂ too, and when Ipopt asks for a more
//    accurate factorization: after its iterative refinement failed, Ipopt raises MA27's pivot
//    tolerance CNTL(1) and factorizes the same matrix again. Ipopt keeps the raised tolerance for
//    the rest of its run, so the request is the rise, not the level: CNTL(1) above that of the
//    previous factorization of the same analysis (MA27AD call). The next iterate's matrix, at the
//    raised level, goes to the fast path again; so does the first factorization of a new analysis
//    (a new problem, or Ipopt's restoration phase, which has its own solver). MUMPS analyses a
//    structure once per MA27 analysis and then only factorizes. A matrix MUMPS finds singular is
//    reported as MA27 does (IFLAG 3 and the rank); Ipopt then perturbs K itself.
//
// Both are exposed through the calling convention of HSL's MA27 (MA27ID/AD/BD/CD), which Ipopt
// 3.11's linear-solver loader accepts through LSL_setMA27: Ipopt then drives them exactly as it
// drives MA27 (`linear_solver ma27`). The fast path keeps all its state in the arrays Ipopt
// owns (IKEEP, IW, A), as MA27 does. The fallback's factors live in MUMPS; each thread keeps a
// few MUMPS instances, each tagged with the IW array and a generation number that IW records,
// so a solve can only use the factorization made into the same IW; MUMPS calls are serialized
// by a process-wide mutex (the fallback is rare; its results do not depend on the order).
//
// Layout. IKEEP: [perm (new → old) | inverse perm | nnz L, analysis id, unused]. IW: [header
// (kHeader) | Lp (n+1) | Li (nnz L) | perm (n) | … | parent, Lnz, flag, pattern (4n) | Ap (n+1) |
// Ai (nz+n)]. A: [Lx (nnz L) | D (n) | … | values of P K Pᵀ's upper triangle in CSC (nz+n) | y
// (n)], the values starting at max(nz, nnz L + n) so that they never overwrite the input entries
// A[0, nz) before reading them. Column k of the CSC starts with its regularization entry r_k.
#pragma once

namespace galvaplan::optimal_control::detail {

/// Static regularization δ added to every pivot with the sign of K's diagonal. Small against
/// the O(1) entries of the scaled NLP, large against the rounding of a pivot (≈ 1e-16 · |K|):
/// the relative error of a solve is then ≈ 1e-16/δ = 1e-7, which Ipopt's iterative refinement
/// reduces by that factor per step.
inline constexpr double kRegularization = 1e-9;
/// The second regularization δ₂, tried when a pivot at δ fails the test. A constraint row
/// eliminated before its variables gives the pivot −δ and, in the rows after it, terms of order
/// a²/δ that cancel: their rounding (u a²/δ) is what fails the test, and it falls with δ₂/δ.
/// 100 δ: two decades less rounding, still small against the scaled NLP's O(1) entries, and
/// Ipopt's refinement contracts by ≈ δ₂/|λ_min(K)| per step.
inline constexpr double kSecondRegularization = 1e-7;
/// The relative pivot tolerance τ_k = kPivotSafetyFactor · γ_{m_k+1}, γ_m = m u/(1 − m u) with
/// u the unit roundoff and m_k the entries of row k of L: the worst-case backward error of the
/// pivot's own sum (Higham 2002, Thm. 10.3), below which the pivot's sign is rounding. 1: the
/// bound is already a worst case (the typical error is ≈ √m u).
inline constexpr double kPivotSafetyFactor = 1.0;

/// Factorizations made by this thread, by path (read before and after a solve to count its).
struct KktCounts {
  long ldlt = 0;                        ///< accepted by the fast path at δ
  long ldlt_second_regularization = 0;  ///< accepted by the fast path at δ₂
  long mumps_after_pivot = 0;           ///< the fast path rejected a pivot; MUMPS factorized
  long mumps_after_request = 0;         ///< Ipopt asked for more accuracy; MUMPS factorized
  long mumps_failed = 0;                ///< MUMPS failed too (reported to Ipopt as a fatal error)
};
[[nodiscard]] KktCounts ThreadKktCounts();

extern "C" {
// MA27's calling convention (ipfint = int in Debian's Ipopt), 1-based indices IRN/ICN.
void galvaplan_ma27id(int* icntl, double* cntl);
void galvaplan_ma27ad(int* n, int* nz, const int* irn, const int* icn, int* iw, int* liw,
                      int* ikeep, int* iw1, int* nsteps, int* iflag, int* icntl, double* cntl,
                      int* info, double* ops);
void galvaplan_ma27bd(int* n, int* nz, const int* irn, const int* icn, double* a, int* la, int* iw,
                      int* liw, int* ikeep, int* nsteps, int* maxfrt, int* iw1, int* icntl,
                      double* cntl, int* info);
void galvaplan_ma27cd(int* n, double* a, int* la, int* iw, int* liw, double* w, int* maxfrt,
                      double* rhs, int* iw1, int* nsteps, int* icntl, double* cntl);
}

/// Hands the four functions above to Ipopt's loader (LSL_setMA27), so that `linear_solver ma27`
/// uses them. Process-wide; idempotent and thread-safe.
void InstallKktLdltAsMa27();

}  // namespace galvaplan::optimal_control::detail
