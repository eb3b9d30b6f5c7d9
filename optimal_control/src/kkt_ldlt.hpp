// galvaplan's own solver for Ipopt's KKT systems (private).
//
// Ipopt solves, at every iteration, the symmetric indefinite augmented system
//
//   K = [ W + Σ + δ_w I      Jᵀ    ]
//       [      J          −δ_c I   ]           (Wächter & Biegler 2006, eq. 13)
//
// and needs its inertia (the number of negative eigenvalues must equal the number of
// constraints; otherwise Ipopt raises δ_w). Debian's Ipopt has only MUMPS, whose fixed cost per
// call (1.3–2.9 ms for the zigzag's 1,423-row matrix with 8,038 factor entries, see
// docs/optimal_control.md) dominates our small, banded problems.
//
// This is a sparse LDLᵀ with 1×1 pivots in a fill-reducing order (approximate minimum degree,
// Eigen's AMD), the up-looking algorithm of Davis' LDL (ACM TOMS 31(4), 2005, Alg. 849):
//
//   P (K + R) Pᵀ = L D Lᵀ,    R = diag(r_k),  r_k = +δ if K_kk > 0, −δ otherwise,
//
// with a static regularization δ = kRegularization. K's zero diagonal on the constraint rows
// would otherwise give exact zero pivots whenever the order eliminates a constraint before its
// variables; with R every pivot exists for a quasi-definite matrix (Vanderbei 1995) and, by
// Sylvester's law of inertia, D's signs are the inertia of K + R — that of K unless K has an
// eigenvalue within δ of zero. The solution is of K + R, not K: Ipopt's iterative refinement
// (on the unperturbed system) removes the O(δ) difference, and a pivot smaller than
// kTinyPivot is reported as singular (Ipopt then perturbs K itself).
//
// It is exposed through the calling convention of HSL's MA27 (MA27ID/AD/BD/CD), which Ipopt 3.11's
// linear-solver loader accepts through LSL_setMA27: Ipopt then drives it exactly as it drives
// MA27 (`linear_solver ma27`). It is not HSL's MA27: no threshold pivoting, no 2×2 pivots. All
// state lives in the arrays Ipopt owns (IKEEP, IW, A), as with MA27, so concurrent solves in
// different threads share nothing.
//
// Layout. IKEEP: [perm (new → old) | inverse perm | nnz L, unused]. IW: [header (kHeader) | Lp
// (n+1) | Li (nnz L) | perm (n) | parent, Lnz, flag, pattern (4n) | Ap (n+1) | Ai (nz)]. A: [Lx
// (nnz L) | D (n) | … | values of P K Pᵀ's upper triangle in CSC (nz) | y (n)], the values starting
// at max(nz, nnz L + n) so that they never overwrite the input entries A[0, nz) before reading
// them.
#pragma once

namespace galvaplan::optimal_control::detail {

/// Static regularization δ added to every pivot with the sign of K's diagonal. Small against
/// the O(1) entries of the scaled NLP, large against the rounding of a pivot (≈ 1e-16 · |K|):
/// the relative error of a solve is then ≈ 1e-16/δ = 1e-7, which Ipopt's iterative refinement
/// reduces by that factor per step.
inline constexpr double kRegularization = 1e-9;
/// A pivot of magnitude below this is reported as singular (MA27's IFLAG 3).
inline constexpr double kTinyPivot = 1e-13;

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
