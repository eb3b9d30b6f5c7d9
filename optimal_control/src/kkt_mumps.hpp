// The KKT solver's fallback (private): MUMPS factorizations kept per thread, each tagged with
// the MA27 IW array it belongs to and a generation number (see kkt_ldlt.hpp).
#pragma once

namespace galvaplan::optimal_control::detail {

struct MumpsFactorization {
  enum class Status { kOk, kSingular, kFailed };
  Status status = Status::kFailed;
  int negative = 0;  ///< negative pivots (the inertia) when not kFailed
  int rank = 0;
};

/// A number this function has not returned before in this process (never 0).
[[nodiscard]] int NextMumpsGeneration();

/// Factorizes the symmetric n×n matrix whose upper triangle is given in compressed columns
/// (0-based rows ai[ap[k] .. ap[k+1]) of column k, values ax; duplicates are summed), skipping the
/// first entry of every column when `skip_first_of_each_column`. Replaces the factorization
/// kept for `tag`, if any, and records `generation` with it. MUMPS' analysis (ordering and
/// symbolic factorization, made from the first matrix it sees) is kept for `analysis` (a number
/// from NextMumpsGeneration for one MA27 analysis; 0: none) and reused by the next call with the
/// same tag, analysis and structure — never across analyses, so that what a solve computes does
/// not depend on what the thread solved before.
MumpsFactorization MumpsFactorize(const void* tag, int generation, int analysis, int n,
                                  const int* ap, const int* ai, const double* ax,
                                  bool skip_first_of_each_column);

/// Overwrites x (n values) with the solution of the factorization made for (tag, generation).
/// False, and x untouched, when this thread has no such factorization (it was replaced).
bool MumpsSolve(const void* tag, int generation, int n, double* x);

}  // namespace galvaplan::optimal_control::detail
