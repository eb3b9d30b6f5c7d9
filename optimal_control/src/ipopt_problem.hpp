// Ipopt's view of a Transcription (private). The only file that sees Ipopt's types.
#pragma once

#include <IpTNLP.hpp>

#include <Eigen/Core>
#include <functional>

#include "transcription.hpp"

namespace galvaplan::optimal_control::detail {

class IpoptProblem : public Ipopt::TNLP {
 public:
  /// `start`'s node times (with a planned sway) are set from its leg durations.
  IpoptProblem(const Transcription& transcription, Eigen::VectorXd start)
      : t_(transcription), start_(std::move(start)) {
    t_.FillNodeTimes(start_);
    t_.FillAppliedField(start_);
  }

  /// A new starting point for the next solve of the same transcription (node times as above).
  void SetStart(Eigen::VectorXd start) {
    start_ = std::move(start);
    t_.FillNodeTimes(start_);
    t_.FillAppliedField(start_);
  }
  /// Asked at every iteration; returning false stops Ipopt (USER_REQUESTED_STOP). Empty: never.
  std::function<bool()> keep_going;

  bool get_nlp_info(Ipopt::Index& n, Ipopt::Index& m, Ipopt::Index& nnz_jac, Ipopt::Index& nnz_hess,
                    IndexStyleEnum& style) override;
  bool get_bounds_info(Ipopt::Index n, Ipopt::Number* x_l, Ipopt::Number* x_u, Ipopt::Index m,
                       Ipopt::Number* g_l, Ipopt::Number* g_u) override;
  bool get_starting_point(Ipopt::Index n, bool init_x, Ipopt::Number* x, bool init_z,
                          Ipopt::Number* z_L, Ipopt::Number* z_U, Ipopt::Index m, bool init_lambda,
                          Ipopt::Number* lambda) override;
  bool eval_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number& obj) override;
  bool eval_grad_f(Ipopt::Index n, const Ipopt::Number* x, bool new_x,
                   Ipopt::Number* grad) override;
  bool eval_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
              Ipopt::Number* g) override;
  bool eval_jac_g(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Index m,
                  Ipopt::Index nele_jac, Ipopt::Index* rows, Ipopt::Index* cols,
                  Ipopt::Number* values) override;
  bool eval_h(Ipopt::Index n, const Ipopt::Number* x, bool new_x, Ipopt::Number obj_factor,
              Ipopt::Index m, const Ipopt::Number* lambda, bool new_lambda, Ipopt::Index nele_hess,
              Ipopt::Index* rows, Ipopt::Index* cols, Ipopt::Number* values) override;
  bool intermediate_callback(Ipopt::AlgorithmMode mode, Ipopt::Index iter, Ipopt::Number obj_value,
                             Ipopt::Number inf_pr, Ipopt::Number inf_du, Ipopt::Number mu,
                             Ipopt::Number d_norm, Ipopt::Number regularization_size,
                             Ipopt::Number alpha_du, Ipopt::Number alpha_pr, Ipopt::Index ls_trials,
                             const Ipopt::IpoptData* ip_data,
                             Ipopt::IpoptCalculatedQuantities* ip_cq) override;
  void finalize_solution(Ipopt::SolverReturn status, Ipopt::Index n, const Ipopt::Number* x,
                         const Ipopt::Number* z_L, const Ipopt::Number* z_U, Ipopt::Index m,
                         const Ipopt::Number* g, const Ipopt::Number* lambda,
                         Ipopt::Number obj_value, const Ipopt::IpoptData* ip_data,
                         Ipopt::IpoptCalculatedQuantities* ip_cq) override;

  const Eigen::VectorXd& solution() const { return solution_; }
  double objective() const { return objective_; }
  Ipopt::SolverReturn status() const { return status_; }

 private:
  Eigen::Map<const Eigen::VectorXd> View(const Ipopt::Number* x) const {
    return Eigen::Map<const Eigen::VectorXd>(x, t_.num_variables());
  }
  const Transcription& t_;
  Eigen::VectorXd start_, solution_, work_;
  double objective_ = 0.0;
  Ipopt::SolverReturn status_ = Ipopt::INTERNAL_ERROR;
};

}  // namespace galvaplan::optimal_control::detail
