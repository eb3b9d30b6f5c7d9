// galvaplan's KKT solver behind MA27's calling convention: solutions and inertia against dense
// Eigen computations on random saddle-point (KKT) matrices, with and without a zero primal
// diagonal; duplicates and either triangle; the MUMPS fallback (a cancelling pivot, Ipopt asking
// for accuracy, a singular matrix, a replaced factorization); too little workspace, bad
// indices; and the collocation solver with it and with MUMPS on the same example.
#include "kkt_ldlt.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>
#include <random>
#include <string>
#include <vector>

#include "galvaplan/model/scenario_reader.hpp"
#include "galvaplan/optimal_control/collocation.hpp"

namespace galvaplan::optimal_control::detail {
namespace {

// Indices of MA27's INFO (0-based) and its IFLAG values, as Ipopt reads them.
constexpr int kFlag = 0, kRank = 1, kRealNeeded = 4, kIntNeeded = 5, kNegative = 14;

// A symmetric matrix as Ipopt hands it over: 1-based triplets of one triangle.
struct Triplets {
  int n = 0;
  std::vector<int> irn, icn;
  std::vector<double> values;
  void Add(int i, int j, double v) {
    irn.push_back(i + 1);
    icn.push_back(j + 1);
    values.push_back(v);
  }
  [[nodiscard]] Eigen::MatrixXd Dense() const {
    Eigen::MatrixXd m = Eigen::MatrixXd::Zero(n, n);
    for (std::size_t t = 0; t < values.size(); ++t) {
      const int i = irn[t] - 1, j = icn[t] - 1;
      m(i, j) += values[t];
      if (i != j) m(j, i) += values[t];
    }
    return m;
  }
};

// The three calls as Ipopt makes them, with workspaces of exactly the size asked for.
struct Factorization {
  int iflag = 0;
  int negative = -1;
  int rank = -1;
  std::vector<int> ikeep, iw;
  std::vector<double> a;
  int maxfrt = 0, nsteps = 0;

  // `pivot_tolerance` is CNTL(1) as Ipopt sets it before each factorization (1e-8 initially).
  Factorization(const Factorization&) = delete;
  Factorization& operator=(const Factorization&) = delete;
  Factorization(Factorization&&) = default;
  Factorization(const Triplets& k, double la_factor = 1.0, double liw_factor = 1.0,
                double pivot_tolerance = 1e-8) {
    int n = k.n, nz = static_cast<int>(k.values.size());
    int icntl[30];
    double cntl[5];
    galvaplan_ma27id(icntl, cntl);
    ikeep.assign(3 * n, 0);
    std::vector<int> iw1(2 * n), iw_analysis(2 * nz + 3 * n + 1);
    int liw = static_cast<int>(iw_analysis.size()), flag = 0, info[20];
    double ops = 0.0;
    galvaplan_ma27ad(&n, &nz, k.irn.data(), k.icn.data(), iw_analysis.data(), &liw, ikeep.data(),
                     iw1.data(), &nsteps, &flag, icntl, cntl, info, &ops);
    iflag = info[kFlag];
    if (iflag != 0) return;
    int la = std::max(nz, static_cast<int>(la_factor * info[kRealNeeded]));
    liw = static_cast<int>(liw_factor * info[kIntNeeded]);
    a.assign(la, 0.0);
    iw.assign(liw, 0);
    Refactorize(k, pivot_tolerance);
  }

  // Factorizes the values of k into the arrays of the analysis, as Ipopt does at every
  // iteration (after the first: new values of the same structure).
  void Refactorize(const Triplets& k, double pivot_tolerance = 1e-8) {
    int n = k.n, nz = static_cast<int>(k.values.size()), la = static_cast<int>(a.size()),
        liw = static_cast<int>(iw.size()), icntl[30], info[20];
    double cntl[5];
    galvaplan_ma27id(icntl, cntl);
    std::vector<int> iw1(2 * n);
    std::copy(k.values.begin(), k.values.end(), a.begin());
    cntl[0] = pivot_tolerance;
    galvaplan_ma27bd(&n, &nz, k.irn.data(), k.icn.data(), a.data(), &la, iw.data(), &liw,
                     ikeep.data(), &nsteps, &maxfrt, iw1.data(), icntl, cntl, info);
    iflag = info[kFlag];
    negative = info[kNegative];
    rank = info[kRank];
  }

  // Solves with this factorization in place (a MUMPS factorization belongs to this IW array:
  // a copy of the object is not a factorization).
  [[nodiscard]] Eigen::VectorXd Solve(const Eigen::VectorXd& b) const {
    int n = static_cast<int>(b.size()), la = static_cast<int>(a.size()),
        liw = static_cast<int>(iw.size()), icntl[30], m = maxfrt, steps = nsteps;
    double cntl[5];
    std::vector<double> w(maxfrt);
    std::vector<int> iw1(nsteps);
    Eigen::VectorXd x = b;
    galvaplan_ma27cd(&n, const_cast<double*>(a.data()), &la, const_cast<int*>(iw.data()), &liw,
                     w.data(), &m, x.data(), iw1.data(), &steps, icntl, cntl);
    return x;
  }
};

// The factorization Ipopt makes after asking for more accuracy: a first one at the initial
// pivot tolerance, then the same matrix again at a raised CNTL(1).
Factorization AskedForAccuracy(const Triplets& k) {
  Factorization f(k);
  f.Refactorize(k, 1e-6);
  return f;
}

// A random KKT matrix [H Jᵀ; J 0] in the pattern of a discretized trajectory: H banded and
// indefinite (eigenvalues of either sign), J with an identity-like block per constraint, so J has
// full row rank; one dense row and column (a free duration) couple everything.
// `primal_diagonal` replaces H's diagonal on every variable but the duration (as on the
// positions X, Y, on which the dynamics do not depend): NaN keeps the random one.
Triplets RandomKkt(int variables, int constraints, unsigned seed,
                   double primal_diagonal = std::numeric_limits<double>::quiet_NaN()) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Triplets k;
  k.n = variables + constraints;
  for (int i = 0; i < variables; ++i) {
    const double random_diagonal = 2.0 * u(rng);
    k.Add(i, i,
          std::isnan(primal_diagonal) || i == variables - 1 ? random_diagonal : primal_diagonal);
    if (i + 1 < variables - 1) k.Add(i + 1, i, 0.5 * u(rng));
    if (i < variables - 1) k.Add(variables - 1, i, 0.3 * u(rng));  // the dense "duration"
  }
  k.Add(variables - 1, variables - 1, 3.0);
  for (int c = 0; c < constraints; ++c) {
    const int row = variables + c;
    const int v = c % (variables - 1);
    k.Add(row, v, 1.0 + 0.5 * std::abs(u(rng)));
    k.Add(row, (v + 3) % (variables - 1), 0.7 * u(rng));
    k.Add(row, variables - 1, 0.2 * u(rng));
  }
  return k;
}

int NegativeEigenvalues(const Eigen::MatrixXd& m, double* smallest_magnitude) {
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(m);
  *smallest_magnitude = eig.eigenvalues().cwiseAbs().minCoeff();
  return static_cast<int>((eig.eigenvalues().array() < 0.0).count());
}

// The solve is of K + R with |R| = kRegularization: its error is ≈ cond(K)·δ; for these
// matrices (cond ≲ 1e4 once near-singular draws are skipped) 1e-4 relative.
constexpr double kRawSolveRelTol = 1e-4;
// The relative error of a solve of K + R for K, |R| = δ' on the diagonal: by first-order
// perturbation theory ‖Δx‖/‖x‖ ≤ κ/(1 − κ), κ = δ' ‖K⁻¹‖₂ = δ'/|λ_min(K)|; twice that, for the
// rounding of the factorization on top.
double RegularizedSolveRelTol(double delta, double smallest_eigenvalue_magnitude) {
  const double kappa = delta / smallest_eigenvalue_magnitude;
  return 2.0 * kappa / (1.0 - kappa);
}
// Ipopt's acceptance of a solve (PDFullSpaceSolver): iterative refinement on K until
// |K x − b|∞ / (|K|∞ |x|∞ + |b|∞) ≤ residual_ratio_max = 1e-10, at most max_refinement_steps = 10
// steps. Each step reduces the error by ≈ cond·δ ≤ 1e-5, so two steps suffice here.
constexpr double kIpoptResidualRatioMax = 1e-10;
constexpr int kRefinementStepsAllowed = 2;

template <class F>
double ResidualRatioAfterRefinement(const F& f, const Eigen::MatrixXd& dense,
                                    const Eigen::VectorXd& b, int steps) {
  Eigen::VectorXd x = f.Solve(b);
  for (int step = 0; step < steps; ++step)
    x += f.Solve(b - dense * x);
  const double norm = dense.cwiseAbs().rowwise().sum().maxCoeff();  // |K|∞
  return (dense * x - b).lpNorm<Eigen::Infinity>() /
         (norm * x.lpNorm<Eigen::Infinity>() + b.lpNorm<Eigen::Infinity>());
}

// Ipopt's whole protocol for one system: factorize (CNTL(1) = 1e-8), solve, refine up to
// max_refinement_steps; if the ratio is still above residual_ratio_max, ask for more accuracy
// (CNTL(1) raised: here MUMPS) and do it again. Returns the final ratio; `factorization` is the
// first one, `asked` whether the second was needed.
struct IpoptSolve {
  double ratio = 0.0;
  bool asked = false;
};
constexpr int kIpoptMaxRefinementSteps = 10;

IpoptSolve SolveAsIpopt(const Triplets& k, Factorization& f, const Eigen::VectorXd& b) {
  const Eigen::MatrixXd dense = k.Dense();
  IpoptSolve result;
  result.ratio = ResidualRatioAfterRefinement(f, dense, b, kIpoptMaxRefinementSteps);
  if (result.ratio > kIpoptResidualRatioMax) {
    result.asked = true;
    f.Refactorize(k, 1e-6);  // the same matrix into the same arrays, CNTL(1) raised
    result.ratio = f.iflag == 0
                       ? ResidualRatioAfterRefinement(f, dense, b, kIpoptMaxRefinementSteps)
                       : std::numeric_limits<double>::infinity();
  }
  return result;
}

// Eigenvalues closer to zero than this make the inertia of K + R ambiguous (≫ kRegularization).
constexpr double kClearOfZero = 1e-6;
// Draws with a condition number up to this are "well conditioned": the first solve is accurate.
constexpr double kWellConditioned = 1e4;

// Random KKT matrices with H's diagonal random, zero or 1e-9 on every variable but the duration
// (a 1×1-pivot LDLᵀ in a fixed order meets pivots that cancel to rounding there), no draw
// skipped: every draw clear of singularity is factorized without a singular report, with the
// inertia of K, and solved to Ipopt's residual ratio — by the LDLᵀ where its pivots are sound,
// by MUMPS where they are not or where Ipopt asks for more accuracy; well-conditioned draws in
// at most two refinement steps from the first factorization. Draws with an eigenvalue within
// kClearOfZero of zero must give a finite solve or a singular report.
TEST(KktLdlt, SolvesRandomKktMatricesAndCountsTheirNegativeEigenvalues) {
  for (const double diagonal : {std::numeric_limits<double>::quiet_NaN(), 0.0, 1e-9}) {
    int well = 0, ill = 0, near_singular = 0, asked = 0, second_regularization = 0;
    const KktCounts before = ThreadKktCounts();
    for (unsigned seed = 1; seed <= 60; ++seed) {
      const Triplets k =
          RandomKkt(30 + static_cast<int>(seed % 7) * 5, 12 + seed % 5, seed, diagonal);
      const Eigen::MatrixXd dense = k.Dense();
      double smallest = 0.0;
      const int negative = NegativeEigenvalues(dense, &smallest);
      const double cond = dense.jacobiSvd().singularValues()(0) / smallest;
      const std::string draw = "diagonal " + std::to_string(diagonal) + ", seed " +
                               std::to_string(seed) + ", cond " + std::to_string(cond);
      const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(k.n, -1.0, 2.0);
      const KktCounts counts_before = ThreadKktCounts();
      Factorization f(k);
      const bool at_second =
          ThreadKktCounts().ldlt_second_regularization > counts_before.ldlt_second_regularization;
      second_regularization += at_second ? 1 : 0;
      if (smallest < kClearOfZero) {
        ++near_singular;
        EXPECT_TRUE(f.iflag == 3 || (f.iflag == 0 && f.Solve(b).allFinite())) << draw;
        continue;
      }
      EXPECT_EQ(f.iflag, 0) << draw;
      if (f.iflag != 0) continue;
      EXPECT_EQ(f.negative, negative) << draw;
      if (cond <= kWellConditioned) {
        ++well;
        const Eigen::VectorXd reference = dense.fullPivLu().solve(b);
        const double tolerance =
            at_second ? RegularizedSolveRelTol(kSecondRegularization, smallest) : kRawSolveRelTol;
        EXPECT_LT((f.Solve(b) - reference).norm(), tolerance * reference.norm()) << draw;
        EXPECT_LT(ResidualRatioAfterRefinement(f, dense, b, kRefinementStepsAllowed),
                  kIpoptResidualRatioMax)
            << draw;
      } else {
        ++ill;
      }
      const IpoptSolve solve = SolveAsIpopt(k, f, b);
      EXPECT_LE(solve.ratio, kIpoptResidualRatioMax) << draw;
      asked += solve.asked ? 1 : 0;
    }
    EXPECT_GE(well, 20) << "diagonal " << diagonal << ": too few well-conditioned draws";
    if (std::isnan(diagonal)) {
      // The ordinary case is the fast path's: none of these needs MUMPS.
      const KktCounts after = ThreadKktCounts();
      EXPECT_EQ(after.ldlt - before.ldlt, 60);
      EXPECT_EQ(after.mumps_after_pivot, before.mumps_after_pivot);
    }
    const std::string label = std::isnan(diagonal) ? "random" : diagonal == 0.0 ? "zero" : "1e-9";
    const long mumps = ThreadKktCounts().mumps_after_pivot - before.mumps_after_pivot;
    RecordProperty("draws_diagonal_" + label,
                   std::to_string(well) + " well, " + std::to_string(ill) + " ill, " +
                       std::to_string(near_singular) + " near-singular, " + std::to_string(asked) +
                       " asked for accuracy, " + std::to_string(second_regularization) +
                       " at the second regularization, " + std::to_string(mumps) +
                       " factorized by MUMPS");
  }
}

// An arrow pointing the wrong way: row and column 0 full, the rest diagonal. Eliminated in the
// given order L is full (n(n−1)/2 entries); a minimum-degree order takes the dense node last and
// L has n − 1. (Eigen's AMD returned the identity when the diagonal was not in its pattern.)
TEST(KktLdlt, OrdersToAvoidFill) {
  Triplets k;
  k.n = 200;
  for (int i = 0; i < k.n; ++i)
    k.Add(i, i, 4.0 + i);
  for (int i = 1; i < k.n; ++i)
    k.Add(i, 0, 1.0);
  Factorization f(k);
  ASSERT_EQ(f.iflag, 0);
  const int nnz_l = f.ikeep[2 * k.n];  // where the analysis leaves it
  EXPECT_EQ(nnz_l, k.n - 1);
  const Eigen::VectorXd b = Eigen::VectorXd::Ones(k.n);
  const Eigen::MatrixXd dense = k.Dense();
  EXPECT_LT((dense * f.Solve(b) - b).norm(), kRawSolveRelTol * b.norm());
}

// The KKT pattern of a 5,000-leg route on the default mesh (20 intervals a leg; 7 variables a
// node, 5 defects an interval coupling two nodes and the leg's duration): 1.24 million rows,
// 10.9 million entries. The analysis orders it and sizes the factorization without overflow.
TEST(KktLdlt, AnalysesTheKktPatternOfAFiveThousandLegRoute) {
  constexpr int kLegs = 5000, kIntervals = 20, kNodeVariables = 7, kDefects = 5;
  const int nodes = kLegs * (kIntervals + 1);
  const int variables = nodes * kNodeVariables + kLegs;
  int n = variables + kLegs * kIntervals * kDefects;
  std::vector<int> irn, icn;
  auto add = [&](int i, int j) {
    irn.push_back(i + 1);
    icn.push_back(j + 1);
  };
  for (int i = 0; i < variables; ++i)
    add(i, i);
  for (int node = 0; node < nodes; ++node) {
    for (int a = 0; a < kNodeVariables; ++a) {
      for (int b = 0; b < a; ++b)
        add(node * kNodeVariables + a, node * kNodeVariables + b);
    }
  }
  for (int leg = 0; leg < kLegs; ++leg) {
    for (int interval = 0; interval < kIntervals; ++interval) {
      const int node = leg * (kIntervals + 1) + interval;
      for (int c = 0; c < kDefects; ++c) {
        const int row = variables + (leg * kIntervals + interval) * kDefects + c;
        for (int v = 0; v < kNodeVariables; ++v) {
          add(row, node * kNodeVariables + v);
          add(row, (node + 1) * kNodeVariables + v);
        }
        add(row, nodes * kNodeVariables + leg);
        add(row, row);
      }
    }
  }
  int nz = static_cast<int>(irn.size()), icntl[30], nsteps = 0, iflag = 0, info[20], liw = 0;
  double cntl[5], ops = 0.0;
  std::vector<int> ikeep(3 * static_cast<std::size_t>(n)), iw1(2 * static_cast<std::size_t>(n));
  galvaplan_ma27id(icntl, cntl);
  galvaplan_ma27ad(&n, &nz, irn.data(), icn.data(), nullptr, &liw, ikeep.data(), iw1.data(),
                   &nsteps, &iflag, icntl, cntl, info, &ops);
  ASSERT_EQ(info[kFlag], 0);
  // The order is a permutation.
  std::vector<char> seen(n, 0);
  for (int k = 0; k < n; ++k)
    seen[ikeep[k]] = 1;
  EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), n);
  // A banded structure: L no denser than a few times K (K's lower triangle has nz entries).
  const int nnz_l = ikeep[2 * n];
  EXPECT_GT(nnz_l, 0);
  EXPECT_LT(nnz_l, 4 * nz);
  EXPECT_GT(info[kRealNeeded], 0);
  EXPECT_GT(info[kIntNeeded], 0);
}

TEST(KktLdlt, SumsDuplicatesAndReadsEitherTriangle) {
  const Triplets k = RandomKkt(25, 10, 7);
  Triplets split;  // every entry in the other triangle, off-diagonals in two halves
  split.n = k.n;
  for (std::size_t t = 0; t < k.values.size(); ++t) {
    const int i = k.irn[t] - 1, j = k.icn[t] - 1;
    if (i == j) {
      split.Add(i, i, k.values[t]);
    } else {
      split.Add(j, i, 0.25 * k.values[t]);
      split.Add(i, j, 0.75 * k.values[t]);
    }
  }
  ASSERT_EQ((split.Dense() - k.Dense()).norm(), 0.0);
  Factorization a(k), b(split);
  ASSERT_EQ(a.iflag, 0);
  ASSERT_EQ(b.iflag, 0);
  EXPECT_EQ(a.negative, b.negative);
  const Eigen::VectorXd rhs = Eigen::VectorXd::Ones(k.n);
  const Eigen::VectorXd xa = a.Solve(rhs), xb = b.Solve(rhs);
  // Same matrix, different summation order of its entries: rounding only.
  EXPECT_LT((xa - xb).norm(), 1e-8 * xa.norm());
}

// Two blocks [1, b; b, 1], b = 1 + ε: the second pivot of a block, regularized by δ', is
// (1 + δ') − b²/(1 + δ') ≈ 2(δ' − ε), exact cancellation when ε = δ'. The first block (ε = δ)
// cancels at δ, the second (ε = δ₂) at δ₂.
Triplets CancellingBlocks(bool second_block) {
  Triplets k;
  k.n = second_block ? 4 : 2;
  const double epsilon[2] = {kRegularization, kSecondRegularization};
  for (int block = 0; block < k.n / 2; ++block) {
    const int r = 2 * block;
    k.Add(r, r, 1.0);
    k.Add(r + 1, r, 1.0 + epsilon[block]);
    k.Add(r + 1, r + 1, 1.0);
  }
  return k;
}

TEST(KktLdlt, APivotThatCancelsAtBothRegularizationsGoesToMumpsWhichFindsTheInertia) {
  // Each block cancels at one δ to rounding, far below τ times its terms, so the sign means
  // nothing at either. K itself is regular, with eigenvalues 2 + ε and −ε per block: MUMPS
  // (threshold pivoting) factorizes it and counts two negatives.
  const Triplets k = CancellingBlocks(true);
  const KktCounts before = ThreadKktCounts();
  Factorization f(k);
  EXPECT_EQ(ThreadKktCounts().mumps_after_pivot, before.mumps_after_pivot + 1);
  EXPECT_EQ(ThreadKktCounts().ldlt, before.ldlt);
  EXPECT_EQ(ThreadKktCounts().ldlt_second_regularization, before.ldlt_second_regularization);
  EXPECT_EQ(f.iflag, 0);
  EXPECT_EQ(f.negative, 2);
  const Eigen::MatrixXd dense = k.Dense();
  const Eigen::Vector4d rhs(1.0, 2.0, -1.0, 0.5);
  const Eigen::VectorXd x = f.Solve(rhs);
  // cond(K) ≈ 2e9: a backward-stable solve leaves a residual of ≈ 1e-16 · |K| |x|.
  EXPECT_LT((dense * x - rhs).norm(), 1e-12 * dense.norm() * x.norm());
}

TEST(KktLdlt, APivotThatCancelsAtTheFirstRegularizationIsFactorizedAtTheSecond) {
  // The first block alone: rejected at δ, sound at δ₂ (pivot ≈ 2(δ₂ − δ), far above τ). Its
  // solve is of K + R₂; one step of refinement on K removes most of the difference.
  const Triplets k = CancellingBlocks(false);
  const KktCounts before = ThreadKktCounts();
  const Factorization f(k);
  EXPECT_EQ(ThreadKktCounts().ldlt_second_regularization, before.ldlt_second_regularization + 1);
  EXPECT_EQ(ThreadKktCounts().mumps_after_pivot, before.mumps_after_pivot);
  EXPECT_EQ(f.iflag, 0);
  // K + R₂ = [1 + δ₂, b; b, 1 + δ₂] is positive definite (its eigenvalues 2 + δ₂ + δ and
  // δ₂ − δ): K's eigenvalue −δ is inside the band δ₂ where the inertia is K + R₂'s.
  EXPECT_EQ(f.negative, 0);
}

TEST(KktLdlt, AskedForMoreAccuracyItFactorizesWithMumps) {
  // Ipopt raises MA27's pivot tolerance (CNTL(1)) when its iterative refinement failed and
  // factorizes the same matrix again: that one goes to MUMPS, with the same inertia and
  // solution. Ipopt keeps the raised tolerance for the rest of its run; the next matrix is the
  // next iterate's, and goes to the fast path again.
  const Triplets k = RandomKkt(30, 12, 11);
  const Factorization fast(k);
  Factorization accurate(k);
  const KktCounts before = ThreadKktCounts();
  accurate.Refactorize(k, 1e-6);
  EXPECT_EQ(ThreadKktCounts().mumps_after_request, before.mumps_after_request + 1);
  // Another run (a new analysis) whose first factorization is already at 1e-6: its level, not
  // a rise; the next iterate of that run stays at the raised level and is not a rise either.
  Factorization next(k, 1.0, 1.0, 1e-6);
  next.Refactorize(k, 1e-6);
  EXPECT_EQ(ThreadKktCounts().mumps_after_request, before.mumps_after_request + 1);
  EXPECT_EQ(ThreadKktCounts().ldlt, before.ldlt + 2);
  EXPECT_EQ(next.negative, fast.negative);
  ASSERT_EQ(fast.iflag, 0);
  ASSERT_EQ(accurate.iflag, 0);
  EXPECT_EQ(fast.negative, accurate.negative);
  const Eigen::MatrixXd dense = k.Dense();
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(k.n, -1.0, 2.0);
  const Eigen::VectorXd reference = dense.fullPivLu().solve(b);
  EXPECT_LT((accurate.Solve(b) - reference).norm(), kRawSolveRelTol * reference.norm());
}

TEST(KktLdlt, MumpsFactorizesANewIterateOfTheSameStructureCorrectly) {
  // MUMPS analyses a structure once and then only factorizes (as at every Ipopt iteration):
  // the second iterate's solve must be of the second iterate's values.
  const Triplets k1 = RandomKkt(30, 12, 31);
  Triplets k2 = k1;
  for (std::size_t t = 0; t < k2.values.size(); ++t)
    k2.values[t] *= 1.0 + 0.3 * std::sin(static_cast<double>(t));
  Factorization f(k1);
  f.Refactorize(k1, 1e-6);  // asked for accuracy: MUMPS analyses and factorizes
  ASSERT_EQ(f.iflag, 0);
  f.Refactorize(k2, 1e-8);  // the next iterate: the fast path
  const KktCounts before = ThreadKktCounts();
  f.Refactorize(k2, 1e-6);  // asked again: MUMPS factorizes with its analysis of k1's pattern
  ASSERT_EQ(ThreadKktCounts().mumps_after_request, before.mumps_after_request + 1);
  ASSERT_EQ(f.iflag, 0);
  const Eigen::MatrixXd dense = k2.Dense();
  const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(k2.n, -1.0, 2.0);
  const Eigen::VectorXd reference = dense.fullPivLu().solve(b);
  EXPECT_LT((f.Solve(b) - reference).norm(), kRawSolveRelTol * reference.norm());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(dense);
  EXPECT_EQ(f.negative, (eig.eigenvalues().array() < 0.0).count());
}

TEST(KktLdlt, ReportsASingularMatrixWithItsRank) {
  // [1, 1; 1, 1] has rank 1. MUMPS' null-pivot detection finds it: IFLAG 3, rank 1 (MA27's
  // report; Ipopt then perturbs K). The fast path regularizes it instead (pivots 1 + δ, ≈ 2δ)
  // and leaves the singularity to Ipopt's refinement (the next test).
  Triplets k;
  k.n = 2;
  k.Add(0, 0, 1.0);
  k.Add(1, 0, 1.0);
  k.Add(1, 1, 1.0);
  const Factorization f = AskedForAccuracy(k);
  EXPECT_EQ(f.iflag, 3);
  EXPECT_EQ(f.rank, 1);
}

TEST(KktLdlt, ASolveWithAReplacedMumpsFactorizationIsVisiblyWrong) {
  // A thread keeps a few MUMPS factorizations; one whose slot was taken by later ones must not
  // answer a solve silently with another matrix's factors.
  const Triplets k = RandomKkt(20, 8, 4);
  Factorization first = AskedForAccuracy(k);
  ASSERT_EQ(first.iflag, 0);
  std::vector<Factorization> later;
  for (int i = 0; i < 6; ++i)
    later.push_back(AskedForAccuracy(RandomKkt(20, 8, 20 + i)));
  EXPECT_FALSE(first.Solve(Eigen::VectorXd::Ones(k.n)).allFinite());
  EXPECT_TRUE(later.back().Solve(Eigen::VectorXd::Ones(k.n)).allFinite());
}

TEST(KktLdlt, ASingularMatrixLeavesAResidualRefinementCannotRemove) {
  // Rank 2 with an inconsistent right-hand side: no x solves it. The δ-regularized factor
  // returns something finite, and Ipopt's iterative refinement (here: 10 steps, Ipopt's
  // max_refinement_steps) cannot take the residual below |b|·0.1 — Ipopt then treats the
  // matrix as singular and perturbs it (residual_ratio_singular).
  Triplets k;
  k.n = 3;
  k.Add(0, 0, 1.0);
  k.Add(1, 0, 1.0);
  k.Add(1, 1, 1.0);
  k.Add(2, 2, 2.0);
  const Eigen::MatrixXd dense = k.Dense();
  Factorization f(k);
  const Eigen::Vector3d rhs(1.0, 0.0, 2.0);
  Eigen::VectorXd x = f.Solve(rhs);
  for (int step = 0; step < 10; ++step)
    x += f.Solve(rhs - dense * x);
  ASSERT_TRUE(x.allFinite());
  EXPECT_GT((dense * x - rhs).norm(), 0.1 * rhs.norm());
}

TEST(KktLdlt, AsksForMoreWorkspaceWhenGivenTooLittle) {
  const Triplets k = RandomKkt(20, 8, 3);
  Factorization real(k, 0.5, 1.0);
  EXPECT_EQ(real.iflag, -4);
  Factorization integer(k, 1.0, 0.5);
  EXPECT_EQ(integer.iflag, -3);
}

TEST(KktLdlt, RejectsAnIndexOutOfRange) {
  Triplets k = RandomKkt(10, 4, 5);
  k.irn[3] = k.n + 1;
  Factorization f(k);
  EXPECT_EQ(f.iflag, 1);
}

TEST(KktLdlt, CollocationAgreesWithMumpsOnTheStraightLeg) {
  const model::Scenario s = model::ReadScenarioFile(std::string(GALVAPLAN_SOURCE_DIR) +
                                                    "/examples/scenarios/straight.yaml");
  CollocationSolver::Options own, mumps;
  own.linear_solver = CollocationSolver::Options::LinearSolver::kSparseLdlt;
  mumps.linear_solver = CollocationSolver::Options::LinearSolver::kMumps;
  const auto a = CollocationSolver(own).Solve(s);
  const auto b = CollocationSolver(mumps).Solve(s);
  ASSERT_TRUE(a.summary.IsSuccess()) << a.summary.FullReport();
  ASSERT_TRUE(b.summary.IsSuccess()) << b.summary.FullReport();
  // One straight leg has one optimum; both reach it to Ipopt's tolerance (1e-7 relative on the
  // scaled objective), far inside 1e-6.
  EXPECT_NEAR(a.summary.objective, b.summary.objective, 1e-6 * b.summary.objective);
  // The Summary counts the factorizations: at least one an iteration with the sparse LDLᵀ (an
  // inertia correction adds more), none of its own with MUMPS.
  EXPECT_GE(a.summary.kkt_factorizations, a.summary.iterations);
  EXPECT_LE(a.summary.kkt_fallbacks, a.summary.kkt_factorizations);
  EXPECT_EQ(b.summary.kkt_factorizations, 0);
  ASSERT_FALSE(a.summary.attempts.empty());
  EXPECT_EQ(a.summary.attempts.front().kkt_factorizations, a.summary.kkt_factorizations);
}

}  // namespace
}  // namespace galvaplan::optimal_control::detail
