// galvaplan's solver for Ipopt's KKT systems: SuiteSparse's LDL and AMD behind MA27's calling
// convention, MUMPS as the fallback; the maths and the storage layout are at the top of
// kkt_ldlt.hpp.
#include "kkt_ldlt.hpp"

#include <amd.h>
extern "C" {  // ldl.h declares C functions without saying so
#include <ldl.h>
}

#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

#include "HSLLoader.h"
#include "kkt_mumps.hpp"

namespace galvaplan::optimal_control::detail {
namespace {

constexpr int kMagicLdlt = 0x47504c44;   // "GPLD": IW holds galvaplan_ma27bd's LDLᵀ
constexpr int kMagicMumps = 0x47504d55;  // "GPMU": the factorization is MUMPS', tagged in IW
constexpr int kHeader = 5;               // magic, n, nnz L, rank, MUMPS generation

// MA27's INFO entries Ipopt reads (0-based): flag, error/rank, real and integer space needed,
// space used, compressions, negative eigenvalues.
constexpr int kInfoFlag = 0, kInfoError = 1, kInfoRealNeeded = 4, kInfoIntNeeded = 5,
              kInfoRealUsed = 8, kInfoIntUsed = 9, kInfoRealCompressions = 11,
              kInfoIntCompressions = 12, kInfoNegative = 14, kInfoSize = 20;
// MA27's IFLAG values used here.
constexpr int kFlagOk = 0, kFlagIndexOutOfRange = 1, kFlagSingular = 3, kFlagIntSpace = -3,
              kFlagRealSpace = -4, kFlagFatal = -5;

thread_local KktCounts counts;
// CNTL(1) at this thread's previous factorization (Ipopt starts every run at its initial value).
struct LastFactorization {
  int analysis = 0;  // the MA27 analysis (IKEEP's id) of this thread's previous factorization
  double pivot_tolerance = 0.0;
};
thread_local LastFactorization last;

// The upper triangle of P K Pᵀ in compressed columns, each column k starting with one entry
// (k, k) for the regularization (value 0 here): column k then holds the permuted rows i ≤ k,
// one entry per triplet (duplicates are summed by the factorization). `next` is n ints of work.
// With values, value t of the input goes to ax at the entry's position.
void UpperCsc(int n, int nz, const int* irn, const int* icn, const int* pinv, int* ap, int* ai,
              int* next, const double* values = nullptr, double* ax = nullptr) {
  std::fill(ap, ap + n + 1, 0);
  for (int k = 0; k < n; ++k)
    ap[k + 1] = 1;
  for (int t = 0; t < nz; ++t) {
    const int i = pinv[irn[t] - 1], j = pinv[icn[t] - 1];
    ++ap[std::max(i, j) + 1];
  }
  for (int k = 0; k < n; ++k)
    ap[k + 1] += ap[k];
  for (int k = 0; k < n; ++k) {
    ai[ap[k]] = k;
    if (ax) ax[ap[k]] = 0.0;
    next[k] = ap[k] + 1;
  }
  for (int t = 0; t < nz; ++t) {
    const int i = pinv[irn[t] - 1], j = pinv[icn[t] - 1];
    const int p = next[std::max(i, j)]++;
    ai[p] = std::min(i, j);
    if (values) ax[p] = values[t];
  }
}

bool IndicesInRange(int n, int nz, const int* irn, const int* icn) {
  for (int t = 0; t < nz; ++t) {
    if (irn[t] < 1 || irn[t] > n || icn[t] < 1 || icn[t] > n) return false;
  }
  return true;
}

// Space the factorization needs, for the layout in kkt_ldlt.hpp.
long RealSpace(int n, int nz, int nnz_l) {
  return std::max<long>(nz, static_cast<long>(nnz_l) + n) + nz + 3L * n;  // … ax, y, |K_kk|
}
long IntSpace(int n, int nz, int nnz_l) {
  return kHeader + (n + 1) + static_cast<long>(nnz_l) + n + 4L * n + (n + 1) + nz + n;
}

int ClampToInt(long v) {
  return static_cast<int>(std::min<long>(v, std::numeric_limits<int>::max()));
}

// The approximate-minimum-degree order of K's pattern (AMD orders A + Aᵀ, so one triangle
// suffices; duplicates are allowed). perm[k] is the original index eliminated k-th.
bool AmdOrder(int n, int nz, const int* irn, const int* icn, int* perm) {
  std::vector<int> ap(n + 1, 0), ai(nz), next(n);
  for (int t = 0; t < nz; ++t)
    ++ap[icn[t]];  // column icn[t] − 1
  for (int k = 0; k < n; ++k)
    ap[k + 1] += ap[k];
  std::copy(ap.begin(), ap.end() - 1, next.begin());
  for (int t = 0; t < nz; ++t)
    ai[next[icn[t] - 1]++] = irn[t] - 1;
  const int status = amd_order(n, ap.data(), ai.data(), perm, nullptr, nullptr);
  return status == AMD_OK || status == AMD_OK_BUT_JUMBLED;
}

// Whether every pivot of the LDLᵀ in (lp, li, lx, d) is clear of the rounding of its own sum.
// d_k = K_kk + r_k − Σ_i L_ki² d_i over the m_k entries of row k of L; a computed pivot is exact
// for a matrix within γ_{m_k+1} (|K_kk| + δ + Σ_i L_ki² |d_i|) of K + R (Higham, Accuracy and
// Stability of Numerical Algorithms, 2nd ed., Thm. 10.3 and §10.4.1), γ_m = m u/(1 − m u), and
// its sign is known when |d_k| exceeds that. `diagonal` holds |K_kk|, `delta` is δ; `scale` is n
// doubles and `count` n ints of work.
bool PivotsSound(int n, const int* lp, const int* li, const double* lx, const double* d,
                 const double* diagonal, double delta, double* scale, int* count) {
  for (int k = 0; k < n; ++k) {
    scale[k] = diagonal[k] + delta;
    count[k] = 0;
  }
  for (int i = 0; i < n; ++i) {
    const double di = std::abs(d[i]);
    for (int p = lp[i]; p < lp[i + 1]; ++p) {
      scale[li[p]] += lx[p] * lx[p] * di;
      ++count[li[p]];
    }
  }
  constexpr double u = std::numeric_limits<double>::epsilon() / 2;  // unit roundoff
  for (int k = 0; k < n; ++k) {
    const double m = count[k] + 1.0;
    const double gamma = kPivotSafetyFactor * m * u / (1.0 - m * u);
    if (!(std::abs(d[k]) > gamma * scale[k])) return false;
  }
  return true;
}

}  // namespace

KktCounts ThreadKktCounts() {
  return counts;
}

extern "C" {

void galvaplan_ma27id(int* icntl, double* cntl) {
  // Only the slots Ipopt touches mean anything to MA27's users; keep them defined.
  std::fill(icntl, icntl + 30, 0);
  std::fill(cntl, cntl + 5, 0.0);
  cntl[0] = 0.1;  // MA27's default pivot threshold (Ipopt sets its own before each factorization)
}

void galvaplan_ma27ad(int* n_in, int* nz_in, const int* irn, const int* icn, int* /*iw*/,
                      int* /*liw*/, int* ikeep, int* /*iw1*/, int* nsteps, int* /*iflag*/,
                      int* /*icntl*/, double* /*cntl*/, int* info, double* ops) {
  const int n = *n_in, nz = *nz_in;
  std::fill(info, info + kInfoSize, 0);
  *nsteps = 1;
  *ops = 0.0;
  if (n < 1 || nz < 0 || !IndicesInRange(n, nz, irn, icn)) {
    info[kInfoFlag] = kFlagIndexOutOfRange;
    return;
  }
  // The order of the last pattern analysed in this thread: a re-plan solves the same KKT
  // structure again and again (ReplanningProblem), and needs its ordering only once.
  thread_local struct {
    int n = -1, nz = -1;
    std::vector<int> irn, icn, perm;
  } last;
  int* perm = ikeep;
  int* pinv = ikeep + n;
  const bool same = last.n == n && last.nz == nz && std::equal(irn, irn + nz, last.irn.begin()) &&
                    std::equal(icn, icn + nz, last.icn.begin());
  if (same) {
    std::copy(last.perm.begin(), last.perm.end(), perm);
  } else {
    if (!AmdOrder(n, nz, irn, icn, perm)) {
      info[kInfoFlag] = kFlagFatal;
      return;
    }
    last.n = n;
    last.nz = nz;
    last.irn.assign(irn, irn + nz);
    last.icn.assign(icn, icn + nz);
    last.perm.assign(perm, perm + n);
  }
  for (int k = 0; k < n; ++k)
    pinv[perm[k]] = k;

  std::vector<int> ap(n + 1), ai(static_cast<std::size_t>(nz) + n), lp(n + 1),
      work(3 * static_cast<std::size_t>(n));
  UpperCsc(n, nz, irn, icn, pinv, ap.data(), ai.data(), work.data());
  ldl_symbolic(n, ap.data(), ai.data(), lp.data(), work.data(), work.data() + n,
               work.data() + 2 * n, nullptr, nullptr);
  const int nnz_l = lp[n];
  std::fill(ikeep + 2 * n, ikeep + 3 * n, 0);
  ikeep[2 * n] = nnz_l;                                  // for the factorization
  if (n >= 2) ikeep[2 * n + 1] = NextMumpsGeneration();  // this analysis' id
  info[kInfoRealNeeded] = ClampToInt(RealSpace(n, nz, nnz_l));
  info[kInfoIntNeeded] = ClampToInt(IntSpace(n, nz, nnz_l));
  for (int k = 0; k < n; ++k) {
    const double c = lp[k + 1] - lp[k];
    *ops += c * c;
  }
}

void galvaplan_ma27bd(int* n_in, int* nz_in, const int* irn, const int* icn, double* a, int* la,
                      int* iw, int* liw, int* ikeep, int* /*nsteps*/, int* maxfrt, int* /*iw1*/,
                      int* /*icntl*/, double* cntl, int* info) {
  const int n = *n_in, nz = *nz_in;
  std::fill(info, info + kInfoSize, 0);
  *maxfrt = n;  // the solve's work vector W: n doubles
  if (n < 1 || nz < 0 || !IndicesInRange(n, nz, irn, icn)) {
    info[kInfoFlag] = kFlagIndexOutOfRange;
    return;
  }
  const int* perm = ikeep;
  const int* pinv = ikeep + n;
  const int nnz_l = ikeep[2 * n];  // found by the analysis
  const long int_needed = IntSpace(n, nz, nnz_l);
  const long real_needed = RealSpace(n, nz, nnz_l);
  if (nnz_l < 0 || *liw < int_needed) {
    info[kInfoFlag] = kFlagIntSpace;
    info[kInfoError] = ClampToInt(int_needed);
    return;
  }
  if (*la < real_needed) {
    info[kInfoFlag] = kFlagRealSpace;
    info[kInfoError] = ClampToInt(real_needed);
    return;
  }
  // IW: the head (header, Lp, Li, perm) and, from liw − (nz+n) − (n+1) − 4n on, the scratch;
  // int_needed ≤ liw keeps them apart.
  int* lp = iw + kHeader;
  int* li = lp + (n + 1);
  int* perm_copy = li + nnz_l;  // for the solve, which is not given IKEEP
  int* ap = iw + (*liw - (nz + n) - (n + 1));
  int* ai = ap + (n + 1);
  int* parent = ap - 4 * n;
  int* lnz = parent + n;
  int* flag = lnz + n;
  int* pattern = flag + n;
  std::copy(perm, perm + n, perm_copy);
  // A: Lx, D, then the values of P K Pᵀ (from max(nz, nnz L + n) on, beyond the input entries
  // A[0, nz), so none is overwritten before it is read), then y and |K_kk|.
  double* lx = a;
  double* d = a + nnz_l;
  const long values_at = std::max<long>(nz, static_cast<long>(nnz_l) + n);
  double* ax = a + values_at;
  double* y = ax + nz + n;
  UpperCsc(n, nz, irn, icn, pinv, ap, ai, pattern, a, ax);
  ldl_symbolic(n, ap, ai, lp, parent, lnz, flag, nullptr, nullptr);
  if (lp[n] != nnz_l) {
    // The structure differs from the analysed one: the caller broke MA27's contract.
    info[kInfoFlag] = kFlagIndexOutOfRange;
    return;
  }
  // K_kk (duplicates summed) gives the sign of the regularization; its magnitude, kept in y
  // until the factorization needs y, scales the pivot test.
  double* diagonal = d;  // D is written only by the factorization
  std::fill(diagonal, diagonal + n, 0.0);
  for (int k = 0; k < n; ++k) {
    for (int p = ap[k] + 1; p < ap[k + 1]; ++p) {
      if (ai[p] == k) diagonal[k] += ax[p];
    }
    ax[ap[k]] = diagonal[k] > 0.0 ? kRegularization : -kRegularization;
    y[k] = std::abs(diagonal[k]);
  }
  double* magnitude = y + n;
  std::copy(y, y + n, magnitude);
  // cntl[0] is MA27's pivot tolerance, which Ipopt raises when its refinement failed and then
  // keeps for the rest of its run: the factorization right after a rise within one analysis
  // (this thread's previous factorization was of the same IKEEP) is the one asked for.
  const int analysis = n >= 2 ? ikeep[2 * n + 1] : 0;
  const bool more_accuracy_asked =
      analysis != 0 && analysis == last.analysis && cntl[0] > last.pivot_tolerance;
  last = {analysis, cntl[0]};
  // The fast path, with δ and, when a pivot fails the test, once more with the larger δ₂ (the
  // terms that cancel in a pivot after a zero-diagonal row scale like 1/δ).
  bool sound = false;
  for (const double delta : {kRegularization, kSecondRegularization}) {
    if (more_accuracy_asked) break;
    for (int k = 0; k < n; ++k)
      ax[ap[k]] = ax[ap[k]] > 0.0 ? delta : -delta;
    const int done =
        ldl_numeric(n, ap, ai, ax, lp, parent, lnz, li, lx, d, y, pattern, flag, nullptr, nullptr);
    sound = done == n && PivotsSound(n, lp, li, lx, d, magnitude, delta, y, pattern);
    if (sound) {
      ++(delta == kRegularization ? counts.ldlt : counts.ldlt_second_regularization);
      break;
    }
  }
  iw[0] = kMagicLdlt;
  iw[1] = n;
  iw[2] = nnz_l;
  iw[3] = n;
  iw[4] = 0;
  int negative = 0;
  if (sound) {
    for (int k = 0; k < n; ++k)
      negative += d[k] < 0.0 ? 1 : 0;
  } else {
    ++(more_accuracy_asked ? counts.mumps_after_request : counts.mumps_after_pivot);
    const int generation = NextMumpsGeneration();
    const MumpsFactorization m = MumpsFactorize(iw, generation, analysis, n, ap, ai, ax, true);
    if (m.status == MumpsFactorization::Status::kFailed) {
      ++counts.mumps_failed;
      iw[0] = 0;
      info[kInfoFlag] = kFlagFatal;
      return;
    }
    iw[0] = kMagicMumps;
    iw[3] = m.rank;
    iw[4] = generation;
    negative = m.negative;
    if (m.status == MumpsFactorization::Status::kSingular) {
      info[kInfoFlag] = kFlagSingular;
      info[kInfoError] = m.rank;  // the rank, as MA27 reports it with IFLAG 3
      info[kInfoNegative] = negative;
      return;
    }
  }
  info[kInfoFlag] = kFlagOk;
  info[kInfoError] = n;
  info[kInfoRealUsed] = ClampToInt(static_cast<long>(nnz_l) + n);
  info[kInfoIntUsed] = ClampToInt(kHeader + (n + 1) + static_cast<long>(nnz_l) + n);
  info[kInfoRealCompressions] = 0;
  info[kInfoIntCompressions] = 0;
  info[kInfoNegative] = negative;
}

void galvaplan_ma27cd(int* n_in, double* a, int* /*la*/, int* iw, int* /*liw*/, double* w,
                      int* /*maxfrt*/, double* rhs, int* /*iw1*/, int* /*nsteps*/, int* /*icntl*/,
                      double* /*cntl*/) {
  const int n = *n_in;
  const bool ldlt = iw[0] == kMagicLdlt, mumps = iw[0] == kMagicMumps;
  if ((!ldlt && !mumps) || iw[1] != n) {
    // Not a factorization of ours: make the failure visible instead of returning the input.
    std::fill(rhs, rhs + n, std::numeric_limits<double>::quiet_NaN());
    return;
  }
  const int nnz_l = iw[2];
  int* lp = iw + kHeader;
  int* li = lp + (n + 1);
  const int* perm = li + nnz_l;
  double* x = w;
  for (int k = 0; k < n; ++k)
    x[k] = rhs[perm[k]];
  if (ldlt) {
    double* lx = a;
    double* d = a + nnz_l;
    ldl_lsolve(n, x, lp, li, lx);
    ldl_dsolve(n, x, d);
    ldl_ltsolve(n, x, lp, li, lx);
  } else if (!MumpsSolve(iw, iw[4], n, x)) {
    std::fill(rhs, rhs + n, std::numeric_limits<double>::quiet_NaN());
    return;
  }
  for (int k = 0; k < n; ++k)
    rhs[perm[k]] = x[k];
}

}  // extern "C"

void InstallKktLdltAsMa27() {
  static std::once_flag once;
  std::call_once(once, [] {
    LSL_setMA27(&galvaplan_ma27ad, &galvaplan_ma27bd, &galvaplan_ma27cd, &galvaplan_ma27id);
  });
}

}  // namespace galvaplan::optimal_control::detail
