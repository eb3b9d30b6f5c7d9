#include "ipopt_problem.hpp"

namespace galvaplan::optimal_control::detail {

using Ipopt::Index;
using Ipopt::Number;

bool IpoptProblem::get_nlp_info(Index& n, Index& m, Index& nnz_jac, Index& nnz_hess,
                                IndexStyleEnum& style) {
  n = t_.num_variables();
  m = t_.num_constraints();
  nnz_jac = static_cast<Index>(t_.JacobianStructure().size());
  nnz_hess = static_cast<Index>(t_.HessianStructure().size());
  style = C_STYLE;
  return true;
}

bool IpoptProblem::get_bounds_info(Index n, Number* x_l, Number* x_u, Index m, Number* g_l,
                                   Number* g_u) {
  Eigen::VectorXd lo, hi;
  t_.VariableBounds(lo, hi);
  for (Index i = 0; i < n; ++i) {
    x_l[i] = lo[i];
    x_u[i] = hi[i];
  }
  for (Index j = 0; j < m; ++j) {
    g_l[j] = t_.ConstraintLower()[j];
    g_u[j] = t_.ConstraintUpper()[j];
  }
  return true;
}

bool IpoptProblem::get_starting_point(Index n, bool init_x, Number* x, bool, Number*, Number*,
                                      Index, bool, Number*) {
  if (!init_x) return false;
  for (Index i = 0; i < n; ++i)
    x[i] = start_[i];
  return true;
}

bool IpoptProblem::eval_f(Index, const Number* x, bool, Number& obj) {
  obj = t_.Objective(View(x));
  return std::isfinite(obj);
}

bool IpoptProblem::eval_grad_f(Index n, const Number* x, bool, Number* grad) {
  t_.ObjectiveGradient(View(x), work_);
  for (Index i = 0; i < n; ++i)
    grad[i] = work_[i];
  return work_.allFinite();
}

bool IpoptProblem::eval_g(Index, const Number* x, bool, Index m, Number* g) {
  t_.Constraints(View(x), work_);
  for (Index j = 0; j < m; ++j)
    g[j] = work_[j];
  return work_.allFinite();
}

bool IpoptProblem::eval_jac_g(Index, const Number* x, bool, Index, Index nele, Index* rows,
                              Index* cols, Number* values) {
  if (values == nullptr) {
    const auto& s = t_.JacobianStructure();
    for (Index k = 0; k < nele; ++k) {
      rows[k] = s[static_cast<std::size_t>(k)].first;
      cols[k] = s[static_cast<std::size_t>(k)].second;
    }
    return true;
  }
  t_.JacobianValues(View(x), work_);
  for (Index k = 0; k < nele; ++k)
    values[k] = work_[k];
  return work_.allFinite();
}

bool IpoptProblem::eval_h(Index, const Number* x, bool, Number obj_factor, Index m,
                          const Number* lambda, bool, Index nele, Index* rows, Index* cols,
                          Number* values) {
  if (values == nullptr) {
    const auto& s = t_.HessianStructure();
    for (Index k = 0; k < nele; ++k) {
      rows[k] = s[static_cast<std::size_t>(k)].first;
      cols[k] = s[static_cast<std::size_t>(k)].second;
    }
    return true;
  }
  const Eigen::Map<const Eigen::VectorXd> l(lambda, m);
  t_.HessianValues(View(x), obj_factor, l, work_);
  for (Index k = 0; k < nele; ++k)
    values[k] = work_[k];
  return work_.allFinite();
}

bool IpoptProblem::intermediate_callback(Ipopt::AlgorithmMode, Index, Number, Number, Number,
                                         Number, Number, Number, Number, Number, Index,
                                         const Ipopt::IpoptData*,
                                         Ipopt::IpoptCalculatedQuantities*) {
  return !keep_going || keep_going();
}

void IpoptProblem::finalize_solution(Ipopt::SolverReturn status, Index n, const Number* x,
                                     const Number*, const Number*, Index, const Number*,
                                     const Number*, Number obj_value, const Ipopt::IpoptData*,
                                     Ipopt::IpoptCalculatedQuantities*) {
  status_ = status;
  solution_ = Eigen::Map<const Eigen::VectorXd>(x, n);
  objective_ = obj_value;
}

}  // namespace galvaplan::optimal_control::detail
