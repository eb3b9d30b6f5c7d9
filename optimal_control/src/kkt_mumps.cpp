// The KKT solver's MUMPS fallback; the design is at the top of kkt_ldlt.hpp.
#include "kkt_mumps.hpp"

#include <dmumps_c.h>

#include <array>
#include <atomic>
#include <mutex>
#include <vector>

namespace galvaplan::optimal_control::detail {
namespace {

constexpr int kUseCommWorld = -987654;  // MUMPS' "the default communicator" (sequential here)
constexpr int kSlots = 4;               // factorizations a thread keeps (Ipopt's main and
                                        // restoration phases each hold one)
constexpr int kWorkspaceRetries = 3;    // MUMPS' workspace estimate raised this often (×4 each)
// MUMPS' INFOG(1) values for "workspace too small".
constexpr int kErrorWorkspace1 = -8, kErrorWorkspace2 = -9, kErrorSingular = -10;

// MUMPS keeps Fortran module state; instances in different threads are not documented to be
// independent, so every call holds this.
std::mutex& MumpsMutex() {
  static std::mutex m;
  return m;
}

struct Slot {
  const void* tag = nullptr;
  int generation = 0;
  long last_used = 0;
  bool initialized = false;
  bool analysed = false;  // id holds an analysis of the structure (irn, jcn) …
  int analysis = 0;       // … made for this MA27 analysis
  DMUMPS_STRUC_C id{};
  std::vector<int> irn, jcn;
  std::vector<double> a;

  void Initialize() {
    id = DMUMPS_STRUC_C{};
    id.job = -1;
    id.par = 1;
    id.sym = 2;  // general symmetric (indefinite)
    id.comm_fortran = kUseCommWorld;
    dmumps_c(&id);
    id.icntl[0] = -1;  // ICNTL(1..4): no output
    id.icntl[1] = -1;
    id.icntl[2] = -1;
    id.icntl[3] = 0;
    id.icntl[9] = 0;    // ICNTL(10): no iterative refinement (Ipopt refines)
    id.icntl[12] = 1;   // ICNTL(13): the root node factorized sequentially, its inertia exact
    id.icntl[13] = 50;  // ICNTL(14): workspace margin [%]
    id.icntl[23] = 1;   // ICNTL(24): detect null pivots (a singular K is reported, not solved)
    initialized = true;
  }

  ~Slot() {
    if (!initialized) return;
    const std::lock_guard<std::mutex> lock(MumpsMutex());
    id.job = -2;
    dmumps_c(&id);
  }
};

struct Pool {
  std::array<Slot, kSlots> slots;
  long clock = 0;

  // The slot for `tag`: its own, an unused one, or the least recently used.
  Slot& For(const void* tag) {
    Slot* best = &slots[0];
    for (Slot& s : slots) {
      if (s.tag == tag) return s;
      if (s.last_used < best->last_used) best = &s;
    }
    return *best;
  }
  Slot* Find(const void* tag, int generation) {
    for (Slot& s : slots) {
      if (s.tag == tag && s.generation == generation && s.initialized) return &s;
    }
    return nullptr;
  }
};

Pool& ThreadPool() {
  thread_local Pool pool;
  return pool;
}

}  // namespace

int NextMumpsGeneration() {
  static std::atomic<int> next{0};
  int g = ++next;
  if (g == 0) g = ++next;  // after wrapping: 0 means "none"
  return g;
}

MumpsFactorization MumpsFactorize(const void* tag, int generation, int analysis, int n,
                                  const int* ap, const int* ai, const double* ax,
                                  bool skip_first_of_each_column) {
  Pool& pool = ThreadPool();
  Slot& slot = pool.For(tag);
  slot.tag = tag;
  slot.generation = 0;  // until this factorization succeeds
  slot.last_used = ++pool.clock;
  // The structure of K is the same at every iteration of an Ipopt run: MUMPS' analysis (its
  // ordering and symbolic factorization, most of its cost here) is made once per MA27
  // analysis, then only the numeric factorization, as Ipopt's own MUMPS interface does.
  thread_local std::vector<int> irn, jcn;
  irn.clear();
  jcn.clear();
  slot.a.clear();
  for (int k = 0; k < n; ++k) {
    for (int p = ap[k] + (skip_first_of_each_column ? 1 : 0); p < ap[k + 1]; ++p) {
      irn.push_back(ai[p] + 1);
      jcn.push_back(k + 1);
      slot.a.push_back(ax[p]);
    }
  }
  const bool same_structure = slot.analysed && analysis != 0 && slot.analysis == analysis &&
                              slot.id.n == n && irn == slot.irn && jcn == slot.jcn;
  if (!same_structure) {
    slot.analysed = false;
    slot.analysis = analysis;
    slot.irn.swap(irn);
    slot.jcn.swap(jcn);
  }
  MumpsFactorization result;
  const std::lock_guard<std::mutex> lock(MumpsMutex());
  if (!slot.initialized) slot.Initialize();
  slot.id.n = n;
  slot.id.nnz = static_cast<MUMPS_INT8>(slot.a.size());
  slot.id.nz = static_cast<MUMPS_INT>(slot.a.size());
  slot.id.irn = slot.irn.data();
  slot.id.jcn = slot.jcn.data();
  slot.id.a = slot.a.data();
  if (!same_structure) slot.id.icntl[13] = 50;
  for (int attempt = 0;; ++attempt) {
    slot.id.job = slot.analysed ? 2 : 4;  // factorization, after the analysis when it is new
    dmumps_c(&slot.id);
    const int error = slot.id.infog[0];
    slot.analysed = error >= 0 || error == kErrorWorkspace1 || error == kErrorWorkspace2 ||
                    error == kErrorSingular;
    if ((error == kErrorWorkspace1 || error == kErrorWorkspace2) && attempt < kWorkspaceRetries) {
      slot.id.icntl[13] *= 4;
      continue;
    }
    if (error == kErrorSingular) {
      result.status = MumpsFactorization::Status::kSingular;
      result.rank = n - 1;  // at least one pivot is null; MUMPS does not say how many here
      return result;
    }
    if (error < 0) return result;  // kFailed
    break;
  }
  const int null_pivots = slot.id.infog[27];  // INFOG(28)
  result.negative = slot.id.infog[11];        // INFOG(12)
  result.rank = n - null_pivots;
  result.status =
      null_pivots > 0 ? MumpsFactorization::Status::kSingular : MumpsFactorization::Status::kOk;
  slot.generation = generation;
  return result;
}

bool MumpsSolve(const void* tag, int generation, int n, double* x) {
  Slot* slot = ThreadPool().Find(tag, generation);
  if (slot == nullptr || slot->id.n != n) return false;
  const std::lock_guard<std::mutex> lock(MumpsMutex());
  slot->id.rhs = x;
  slot->id.nrhs = 1;
  slot->id.lrhs = n;
  slot->id.job = 3;
  dmumps_c(&slot->id);
  return slot->id.infog[0] >= 0;
}

}  // namespace galvaplan::optimal_control::detail
