#include "stockline/fit/linear_lsq.hpp"

#include <ceres/ceres.h>

#include <cmath>
#include <limits>
#include <memory>
#include <stdexcept>

#include "stockline/fit/stats.hpp"

namespace stockline::fit {

const std::vector<std::string>& loss_names() {
  static const std::vector<std::string> n = {"none", "huber", "cauchy"};
  return n;
}

namespace {

Eigen::VectorXd column_norms(const Eigen::MatrixXd& X) {
  Eigen::VectorXd d(X.cols());
  for (Eigen::Index j = 0; j < X.cols(); ++j) {
    const double n = X.col(j).norm();
    d(j) = (n > 0.0 && std::isfinite(n)) ? n : 1.0;
  }
  return d;
}

// One observation: r = sqrt(w) * (y - x . p'), with x the scaled design row.
class RowCost final : public ceres::CostFunction {
 public:
  RowCost(Eigen::VectorXd x, double y, double sqrt_w) : x_(std::move(x)), y_(y), sw_(sqrt_w) {
    set_num_residuals(1);
    mutable_parameter_block_sizes()->push_back(static_cast<std::int32_t>(x_.size()));
  }
  bool Evaluate(double const* const* p, double* residuals, double** jacobians) const override {
    double s = 0.0;
    for (Eigen::Index j = 0; j < x_.size(); ++j) s += x_(j) * p[0][j];
    residuals[0] = sw_ * (y_ - s);
    if (jacobians && jacobians[0])
      for (Eigen::Index j = 0; j < x_.size(); ++j) jacobians[0][j] = -sw_ * x_(j);
    return true;
  }

 private:
  Eigen::VectorXd x_;
  double y_, sw_;
};

ceres::LossFunction* make_loss(const LossSpec& l) {
  if (l.name == "none") return nullptr;
  if (!(l.scale > 0.0)) throw std::invalid_argument("robust loss scale must be > 0");
  if (l.name == "huber") return new ceres::HuberLoss(l.scale);
  if (l.name == "cauchy") return new ceres::CauchyLoss(l.scale);
  throw std::invalid_argument("unknown loss '" + l.name + "' (none, huber, cauchy)");
}

}  // namespace

Identifiability check_design(const Eigen::MatrixXd& X, double max_condition) {
  Identifiability id;
  id.rows = static_cast<std::size_t>(X.rows());
  id.cols = static_cast<std::size_t>(X.cols());
  if (X.rows() == 0 || X.cols() == 0) return id;
  const Eigen::VectorXd d = column_norms(X);
  const Eigen::MatrixXd Xs = X * d.cwiseInverse().asDiagonal();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(Xs, Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues();  // min(rows, cols), descending
  const double smax = s.size() ? s(0) : 0.0;
  const double tol = smax / max_condition;
  for (Eigen::Index i = 0; i < s.size(); ++i)
    if (s(i) > tol) ++id.rank;
  id.condition = (id.rank == id.cols && s.size() == X.cols()) ? smax / s(s.size() - 1)
                                                              : std::numeric_limits<double>::infinity();
  // Null directions: right singular vectors of the dropped singular values, plus the directions not
  // reached at all when rows < cols.
  const Eigen::MatrixXd& V = svd.matrixV();
  for (Eigen::Index k = static_cast<Eigen::Index>(id.rank); k < X.cols(); ++k) {
    Identifiability::NullDirection nd;
    const Eigen::VectorXd v = V.col(k).normalized();
    for (Eigen::Index j = 0; j < v.size(); ++j)
      if (std::fabs(v(j)) >= 0.05) {
        nd.columns.push_back(static_cast<std::size_t>(j));
        nd.weights.push_back(v(j));
      }
    id.null_directions.push_back(std::move(nd));
  }
  return id;
}

LsqResult solve_linear(const Eigen::MatrixXd& X, const Eigen::VectorXd& y, const Eigen::VectorXd& w,
                       const LossSpec& loss) {
  const Eigen::Index n = X.rows(), p = X.cols();
  if (y.size() != n || (w.size() != 0 && w.size() != n))
    throw std::invalid_argument("solve_linear: size mismatch");
  if (n <= p) throw std::invalid_argument("solve_linear: needs more rows than parameters");
  if (!check_design(X).ok()) throw std::invalid_argument("solve_linear: design is rank-deficient");
  for (Eigen::Index i = 0; i < n; ++i) {
    if (!std::isfinite(y(i)) || !X.row(i).allFinite())
      throw std::invalid_argument("solve_linear: non-finite input");
    if (w.size() && !(w(i) > 0.0 && std::isfinite(w(i))))
      throw std::invalid_argument("solve_linear: weight <= 0");
  }
  const Eigen::VectorXd d = column_norms(X);
  const Eigen::MatrixXd Xs = X * d.cwiseInverse().asDiagonal();

  std::vector<double> ps(static_cast<std::size_t>(p), 0.0);  // scaled parameters p' = D p
  ceres::Problem::Options popt;
  popt.loss_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(popt);
  for (Eigen::Index i = 0; i < n; ++i) {
    const double sw = w.size() ? std::sqrt(w(i)) : 1.0;
    problem.AddResidualBlock(new RowCost(Xs.row(i).transpose(), y(i), sw), make_loss(loss), ps.data());
  }
  ceres::Solver::Options sopt;
  sopt.linear_solver_type = ceres::DENSE_QR;
  // The model is linear: with negligible Levenberg-Marquardt damping the first step is the exact
  // Gauss-Newton (least-squares) solution; later iterations only confirm it (or, with a robust loss,
  // iterate the reweighting).
  sopt.initial_trust_region_radius = 1e14;
  sopt.max_trust_region_radius = 1e16;
  sopt.max_num_iterations = 200;
  sopt.function_tolerance = 1e-15;
  sopt.gradient_tolerance = 1e-16;
  sopt.parameter_tolerance = 1e-15;
  sopt.logging_type = ceres::SILENT;
  sopt.minimizer_progress_to_stdout = false;
  sopt.num_threads = 1;
  ceres::Solver::Summary summary;
  ceres::Solve(sopt, &problem, &summary);

  LsqResult r;
  r.iterations = static_cast<int>(summary.iterations.size());
  r.converged = summary.termination_type == ceres::CONVERGENCE;
  r.params = Eigen::Map<const Eigen::VectorXd>(ps.data(), p).cwiseQuotient(d);
  r.fitted = X * r.params;
  r.residuals = y - r.fitted;
  r.dof = static_cast<int>(n - p);
  r.ss_res = 0.0;
  for (Eigen::Index i = 0; i < n; ++i) r.ss_res += (w.size() ? w(i) : 1.0) * r.residuals(i) * r.residuals(i);
  r.sigma2 = r.ss_res / r.dof;
  std::vector<double> wv(w.data(), w.data() + w.size());
  r.r2 = r_squared(std::span<const double>(y.data(), static_cast<std::size_t>(n)),
                   std::span<const double>(r.fitted.data(), static_cast<std::size_t>(n)), wv);

  ceres::Covariance::Options copt;
  copt.algorithm_type = ceres::DENSE_SVD;
  copt.null_space_rank = 0;
  copt.min_reciprocal_condition_number = 1e-14;
  ceres::Covariance cov(copt);
  std::vector<std::pair<const double*, const double*>> blocks = {{ps.data(), ps.data()}};
  r.covariance = Eigen::MatrixXd::Constant(p, p, std::numeric_limits<double>::quiet_NaN());
  if (cov.Compute(blocks, &problem)) {
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(p, p);
    if (cov.GetCovarianceBlock(ps.data(), ps.data(), c.data())) {
      const Eigen::VectorXd dinv = d.cwiseInverse();
      r.covariance = r.sigma2 * (dinv.asDiagonal() * Eigen::MatrixXd(c) * dinv.asDiagonal());
      r.covariance_ok = true;
    }
  }
  r.stderr_ = r.covariance.diagonal().cwiseSqrt();
  return r;
}

}  // namespace stockline::fit
