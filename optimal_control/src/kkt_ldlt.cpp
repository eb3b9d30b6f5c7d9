// galvaplan's sparse LDLᵀ for Ipopt's KKT systems; the maths and the storage layout are at the
// top of kkt_ldlt.hpp.
#include "kkt_ldlt.hpp"

#include <Eigen/OrderingMethods>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <limits>
#include <mutex>
#include <vector>

#include "HSLLoader.h"

namespace galvaplan::optimal_control::detail {
namespace {

constexpr int kMagic = 0x47504c44;  // "GPLD": IW was laid out by galvaplan_ma27bd
constexpr int kHeader = 4;          // magic, n, nnz L, rank

// MA27's INFO entries Ipopt reads (0-based): flag, error/rank, real and integer space needed,
// space used, compressions, negative eigenvalues.
constexpr int kInfoFlag = 0, kInfoError = 1, kInfoRealNeeded = 4, kInfoIntNeeded = 5,
              kInfoRealUsed = 8, kInfoIntUsed = 9, kInfoRealCompressions = 11,
              kInfoIntCompressions = 12, kInfoNegative = 14, kInfoSize = 20;
// MA27's IFLAG values used here.
constexpr int kFlagOk = 0, kFlagIndexOutOfRange = 1, kFlagSingular = 3, kFlagIntSpace = -3,
              kFlagRealSpace = -4;

// The upper triangle of P K Pᵀ in compressed columns: column k holds the permuted rows i ≤ k,
// one entry per triplet (duplicates are summed by the factorization). `next` is n ints of work.
// With values, value t of the input goes to ax at the entry's position.
void UpperCsc(int n, int nz, const int* irn, const int* icn, const int* pinv, int* ap, int* ai,
              int* next, const double* values = nullptr, double* ax = nullptr) {
  std::fill(ap, ap + n + 1, 0);
  for (int t = 0; t < nz; ++t) {
    const int i = pinv[irn[t] - 1], j = pinv[icn[t] - 1];
    ++ap[std::max(i, j) + 1];
  }
  for (int k = 0; k < n; ++k)
    ap[k + 1] += ap[k];
  std::copy(ap, ap + n, next);
  for (int t = 0; t < nz; ++t) {
    const int i = pinv[irn[t] - 1], j = pinv[icn[t] - 1];
    const int p = next[std::max(i, j)]++;
    ai[p] = std::min(i, j);
    if (values) ax[p] = values[t];
  }
}

// LDL's symbolic step: elimination tree `parent` and the counts of L's columns; fills lp
// (n+1). flag and lnz are n ints of work. Returns nnz(L).
int Symbolic(int n, const int* ap, const int* ai, int* lp, int* parent, int* lnz, int* flag) {
  for (int k = 0; k < n; ++k) {
    parent[k] = -1;
    flag[k] = k;
    lnz[k] = 0;
    for (int p = ap[k]; p < ap[k + 1]; ++p) {
      for (int i = ai[p]; flag[i] != k; i = parent[i]) {
        if (parent[i] == -1) parent[i] = k;
        ++lnz[i];
        flag[i] = k;
      }
    }
  }
  lp[0] = 0;
  for (int k = 0; k < n; ++k)
    lp[k + 1] = lp[k] + lnz[k];
  return lp[n];
}

bool IndicesInRange(int n, int nz, const int* irn, const int* icn) {
  for (int t = 0; t < nz; ++t) {
    if (irn[t] < 1 || irn[t] > n || icn[t] < 1 || icn[t] > n) return false;
  }
  return true;
}

// Space the factorization needs, for the layout in kkt_ldlt.hpp.
long RealSpace(int n, int nz, int nnz_l) {
  return std::max<long>(nz, static_cast<long>(nnz_l) + n) + nz + n;
}
long IntSpace(int n, int nz, int nnz_l) {
  return kHeader + (n + 1) + static_cast<long>(nnz_l) + n + 4L * n + (n + 1) + nz;
}

int ClampToInt(long v) {
  return static_cast<int>(std::min<long>(v, std::numeric_limits<int>::max()));
}

}  // namespace

extern "C" {

void galvaplan_ma27id(int* icntl, double* cntl) {
  // Only the slots Ipopt touches mean anything to MA27's users; keep them defined.
  std::fill(icntl, icntl + 30, 0);
  std::fill(cntl, cntl + 5, 0.0);
  cntl[0] = 0.1;  // MA27's default pivot threshold (unused here: no threshold pivoting)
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
    // Approximate minimum degree on the pattern of K + Kᵀ. Eigen's AMD needs every diagonal
    // entry present: without them it returned the identity (12,090 entries in L for the
    // straight example's 289 rows instead of 1,200).
    std::vector<Eigen::Triplet<double, int>> entries;
    entries.reserve(2 * static_cast<std::size_t>(nz) + n);
    for (int k = 0; k < n; ++k)
      entries.emplace_back(k, k, 1.0);
    for (int t = 0; t < nz; ++t) {
      if (irn[t] == icn[t]) continue;
      entries.emplace_back(irn[t] - 1, icn[t] - 1, 1.0);
      entries.emplace_back(icn[t] - 1, irn[t] - 1, 1.0);
    }
    Eigen::SparseMatrix<double, Eigen::ColMajor, int> pattern(n, n);
    pattern.setFromTriplets(entries.begin(), entries.end());
    Eigen::PermutationMatrix<Eigen::Dynamic, Eigen::Dynamic, int> order;
    Eigen::AMDOrdering<int>()(pattern, order);
    // order.indices()[k] is the original index eliminated k-th.
    for (int k = 0; k < n; ++k)
      perm[k] = order.indices()[k];
    last.n = n;
    last.nz = nz;
    last.irn.assign(irn, irn + nz);
    last.icn.assign(icn, icn + nz);
    last.perm.assign(perm, perm + n);
  }
  for (int k = 0; k < n; ++k)
    pinv[perm[k]] = k;

  std::vector<int> ap(n + 1), ai(nz), lp(n + 1), work(3 * static_cast<std::size_t>(n));
  UpperCsc(n, nz, irn, icn, pinv, ap.data(), ai.data(), work.data());
  const int nnz_l = Symbolic(n, ap.data(), ai.data(), lp.data(), work.data(), work.data() + n,
                             work.data() + 2 * n);
  std::fill(ikeep + 2 * n, ikeep + 3 * n, 0);
  ikeep[2 * n] = nnz_l;  // for the factorization
  info[kInfoRealNeeded] = ClampToInt(RealSpace(n, nz, nnz_l));
  info[kInfoIntNeeded] = ClampToInt(IntSpace(n, nz, nnz_l));
  for (int k = 0; k < n; ++k) {
    const double c = lp[k + 1] - lp[k];
    *ops += c * c;
  }
}

void galvaplan_ma27bd(int* n_in, int* nz_in, const int* irn, const int* icn, double* a, int* la,
                      int* iw, int* liw, int* ikeep, int* /*nsteps*/, int* maxfrt, int* /*iw1*/,
                      int* /*icntl*/, double* /*cntl*/, int* info) {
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
  // IW: the head (header, Lp, Li, perm) and, from liw − nz − (n+1) − 4n on, the scratch;
  // int_needed ≤ liw keeps them apart.
  int* lp = iw + kHeader;
  int* li = lp + (n + 1);
  int* perm_copy = li + nnz_l;  // for the solve, which is not given IKEEP
  int* ap = iw + (*liw - nz - (n + 1));
  int* ai = ap + (n + 1);
  int* parent = ap - 4 * n;
  int* lnz = parent + n;
  int* flag = lnz + n;
  int* pattern = flag + n;
  std::copy(perm, perm + n, perm_copy);
  // A: Lx, D, then the values of P K Pᵀ (from max(nz, nnz L + n) on, beyond the input entries
  // A[0, nz), so none is overwritten before it is read), then y.
  double* lx = a;
  double* d = a + nnz_l;
  const long values_at = std::max<long>(nz, static_cast<long>(nnz_l) + n);
  double* ax = a + values_at;
  double* y = ax + nz;
  UpperCsc(n, nz, irn, icn, pinv, ap, ai, pattern, a, ax);
  if (Symbolic(n, ap, ai, lp, parent, lnz, flag) != nnz_l) {
    // The structure differs from the analysed one: the caller broke MA27's contract.
    info[kInfoFlag] = kFlagIndexOutOfRange;
    return;
  }
  std::fill(y, y + n, 0.0);

  int negative = 0, zero = 0;
  for (int k = 0; k < n; ++k) {
    y[k] = 0.0;
    int top = n;
    flag[k] = k;
    lnz[k] = 0;
    for (int p = ap[k]; p < ap[k + 1]; ++p) {
      int i = ai[p];
      y[i] += ax[p];
      int len = 0;
      for (; flag[i] != k; i = parent[i]) {
        pattern[len++] = i;
        flag[i] = k;
      }
      while (len > 0)
        pattern[--top] = pattern[--len];
    }
    // y[k] is K_kk (+ duplicates): the sign of the regularization.
    double pivot = y[k] + (y[k] > 0.0 ? kRegularization : -kRegularization);
    y[k] = 0.0;
    for (; top < n; ++top) {
      const int i = pattern[top];
      const double yi = y[i];
      y[i] = 0.0;
      const int p2 = lp[i] + lnz[i];
      for (int p = lp[i]; p < p2; ++p)
        y[li[p]] -= lx[p] * yi;
      const double l_ki = yi / d[i];
      pivot -= l_ki * yi;
      li[p2] = k;
      lx[p2] = l_ki;
      ++lnz[i];
    }
    if (!(std::abs(pivot) >= kTinyPivot)) {
      // A (numerically) zero pivot: drop the row and column, as MA27 does for a singular
      // matrix — an infinite pivot makes its multipliers and its solution component zero.
      ++zero;
      pivot = std::numeric_limits<double>::infinity();
    } else if (pivot < 0.0) {
      ++negative;
    }
    d[k] = pivot;
  }
  iw[0] = kMagic;
  iw[1] = n;
  iw[2] = nnz_l;
  iw[3] = n - zero;
  info[kInfoFlag] = zero > 0 ? kFlagSingular : kFlagOk;
  info[kInfoError] = n - zero;  // the rank, as MA27 reports it with IFLAG 3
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
  if (iw[0] != kMagic || iw[1] != n) {
    // Not a factorization of ours: make the failure visible instead of returning the input.
    std::fill(rhs, rhs + n, std::numeric_limits<double>::quiet_NaN());
    return;
  }
  const int nnz_l = iw[2];
  const int* lp = iw + kHeader;
  const int* li = lp + (n + 1);
  const int* perm = li + nnz_l;
  const double* lx = a;
  const double* d = a + nnz_l;
  double* x = w;
  for (int k = 0; k < n; ++k)
    x[k] = rhs[perm[k]];
  for (int j = 0; j < n; ++j) {  // L x = b
    const double xj = x[j];
    for (int p = lp[j]; p < lp[j + 1]; ++p)
      x[li[p]] -= lx[p] * xj;
  }
  for (int j = 0; j < n; ++j)
    x[j] /= d[j];                     // D x = x (1/∞ = 0 for dropped pivots)
  for (int j = n - 1; j >= 0; --j) {  // Lᵀ x = x
    double xj = x[j];
    for (int p = lp[j]; p < lp[j + 1]; ++p)
      xj -= lx[p] * x[li[p]];
    x[j] = xj;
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
