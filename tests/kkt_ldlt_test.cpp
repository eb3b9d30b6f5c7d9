// galvaplan's sparse LDLᵀ behind MA27's calling convention: solutions and inertia against dense
// Eigen computations on random saddle-point (KKT) matrices, duplicates and either triangle, a
// singular matrix, too little workspace, bad indices; and the collocation solver with it and
// with MUMPS on the same example.
#include "kkt_ldlt.hpp"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <random>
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

  Factorization(const Triplets& k, double la_factor = 1.0, double liw_factor = 1.0) {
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
    std::copy(k.values.begin(), k.values.end(), a.begin());
    galvaplan_ma27bd(&n, &nz, k.irn.data(), k.icn.data(), a.data(), &la, iw.data(), &liw,
                     ikeep.data(), &nsteps, &maxfrt, iw1.data(), icntl, cntl, info);
    iflag = info[kFlag];
    negative = info[kNegative];
    rank = info[kRank];
  }

  [[nodiscard]] Eigen::VectorXd Solve(const Eigen::VectorXd& b) {
    int n = static_cast<int>(b.size()), la = static_cast<int>(a.size()),
        liw = static_cast<int>(iw.size()), icntl[30];
    double cntl[5];
    std::vector<double> w(maxfrt);
    std::vector<int> iw1(nsteps);
    Eigen::VectorXd x = b;
    galvaplan_ma27cd(&n, a.data(), &la, iw.data(), &liw, w.data(), &maxfrt, x.data(), iw1.data(),
                     &nsteps, icntl, cntl);
    return x;
  }
};

// A random KKT matrix [H Jᵀ; J 0] in the pattern of a discretized trajectory: H banded and
// indefinite (eigenvalues of either sign), J with an identity-like block per constraint, so J has
// full row rank; one dense row and column (a free duration) couple everything.
Triplets RandomKkt(int variables, int constraints, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Triplets k;
  k.n = variables + constraints;
  for (int i = 0; i < variables; ++i) {
    k.Add(i, i, 2.0 * u(rng));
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
// matrices (cond ≲ 1e4 once near-singular draws are skipped) 1e-4 relative, and one step of
// iterative refinement, as Ipopt does, takes the residual to rounding (≈ 1e-16 · cond · growth).
constexpr double kRawSolveRelTol = 1e-4;
constexpr double kRefinedResidualRelTol = 1e-11;
// Eigenvalues closer to zero than this make the inertia of K + R ambiguous; such draws are
// skipped (≫ kRegularization).
constexpr double kClearOfZero = 1e-6;

TEST(KktLdlt, SolvesRandomKktMatricesAndCountsTheirNegativeEigenvalues) {
  int checked = 0;
  for (unsigned seed = 1; seed <= 40; ++seed) {
    const Triplets k = RandomKkt(30 + static_cast<int>(seed % 7) * 5, 12 + seed % 5, seed);
    const Eigen::MatrixXd dense = k.Dense();
    double smallest = 0.0;
    const int negative = NegativeEigenvalues(dense, &smallest);
    const double cond = dense.jacobiSvd().singularValues()(0) / smallest;
    if (smallest < kClearOfZero || cond > 1e4) continue;
    ++checked;
    Factorization f(k);
    ASSERT_EQ(f.iflag, 0) << "seed " << seed;
    EXPECT_EQ(f.negative, negative) << "seed " << seed;
    const Eigen::VectorXd b = Eigen::VectorXd::LinSpaced(k.n, -1.0, 2.0);
    const Eigen::VectorXd reference = dense.fullPivLu().solve(b);
    Eigen::VectorXd x = f.Solve(b);
    EXPECT_LT((x - reference).norm(), kRawSolveRelTol * reference.norm()) << "seed " << seed;
    x += f.Solve(b - dense * x);
    EXPECT_LT((dense * x - b).norm(), kRefinedResidualRelTol * b.norm()) << "seed " << seed;
  }
  EXPECT_GE(checked, 20) << "too few well-conditioned draws to mean anything";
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

TEST(KktLdlt, ReportsAPivotThatCancelsAsSingular) {
  // [1, b; b, 1] with b = 1 + δ: the second pivot is (1 + δ) − b²/(1 + δ) = 0 up to rounding
  // (≈ 1e-16 ≪ kTinyPivot), so the regularized matrix is singular: IFLAG 3, rank 1.
  Triplets k;
  k.n = 2;
  const double b = 1.0 + kRegularization;
  k.Add(0, 0, 1.0);
  k.Add(1, 0, b);
  k.Add(1, 1, 1.0);
  Factorization f(k);
  EXPECT_EQ(f.iflag, 3);
  EXPECT_EQ(f.rank, 1);
  EXPECT_TRUE(f.Solve(Eigen::Vector2d(1.0, 2.0)).allFinite());  // the dropped pivot gives 0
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
}

}  // namespace
}  // namespace galvaplan::optimal_control::detail
