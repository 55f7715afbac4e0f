// Streaming mean and unbiased variance (Welford) of fixed-length vectors, in double precision.
#pragma once
#include <Eigen/Core>

namespace ledvae {

class RunningMoments {
 public:
  explicit RunningMoments(Eigen::Index size = 0) : mean_(Eigen::VectorXd::Zero(size)), m2_(Eigen::VectorXd::Zero(size)) {}
  template <typename Derived>
  void add(const Eigen::MatrixBase<Derived>& x) {
    ++count_;
    const Eigen::VectorXd delta = x - mean_;
    mean_ += delta / static_cast<double>(count_);
    m2_.array() += delta.array() * (x - mean_).array();
  }
  long long count() const { return count_; }
  const Eigen::VectorXd& mean() const { return mean_; }
  Eigen::VectorXd variance() const {  // unbiased (n - 1); zero for fewer than two samples
    return count_ > 1 ? Eigen::VectorXd(m2_ / static_cast<double>(count_ - 1)) : Eigen::VectorXd::Zero(mean_.size());
  }
  Eigen::VectorXd std_dev() const { return variance().cwiseSqrt(); }

 private:
  long long count_ = 0;
  Eigen::VectorXd mean_, m2_;
};

}  // namespace ledvae
