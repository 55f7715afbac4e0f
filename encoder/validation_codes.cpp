#include "encoder/validation_codes.h"

#include <cstdio>

#include "analysis/shape/code_agreement.h"
#include "analysis/shape/code_locality.h"
#include "encoder/torch_io.h"
#include "encoder/training_data.h"

namespace ledvae {

namespace {

constexpr size_t kBatch = 64;

// mu of raw meshes, in batches, with the network in eval mode and no graph.
Eigen::MatrixXd encode_raw(LedVaeNetwork& net, const ValidationSplit& split, const std::vector<Vertices>& meshes) {
  Eigen::MatrixXd mu(static_cast<Eigen::Index>(meshes.size()), 0);
  for (size_t first = 0; first < meshes.size(); first += kBatch) {
    const size_t count = std::min(meshes.size() - first, kBatch);
    std::vector<torch::Tensor> rows;
    for (size_t b = 0; b < count; ++b) rows.push_back(vertices_to_tensor(meshes[first + b]));
    const torch::Tensor x = (torch::stack(rows).to(split.device) - split.mean.to(split.device)) / split.std.to(split.device);
    const Eigen::MatrixXd m = tensor_to_matrix(net->encode(x).first);
    if (mu.cols() == 0) mu.resize(mu.rows(), m.cols());
    mu.middleRows(static_cast<Eigen::Index>(first), static_cast<Eigen::Index>(count)) = m;
  }
  return mu;
}

}  // namespace

void report_code_agreement(LedVaeNetwork& net, const LossTerms& terms, const ValidationSplit& split, TrainReport& report) {
  torch::NoGradGuard no_grad;
  net->eval();
  const std::vector<long long>& val = split.val_rows;
  if (val.size() < 2) return;
  Eigen::MatrixXd mu, zhat;
  for (size_t first = 0; first < val.size(); first += kBatch) {
    const size_t count = std::min(val.size() - first, kBatch);
    const torch::Tensor x = batch_tensor(split.cache, val, first, count, split.mean, split.std, split.device);
    const Eigen::MatrixXd m = tensor_to_matrix(net->encode(x).first), z = tensor_to_matrix(terms.eigenprojections(x));
    if (first == 0) {
      mu.resize(static_cast<Eigen::Index>(val.size()), m.cols());
      zhat.resize(mu.rows(), z.cols());
    }
    mu.middleRows(static_cast<Eigen::Index>(first), static_cast<Eigen::Index>(count)) = m;
    zhat.middleRows(static_cast<Eigen::Index>(first), static_cast<Eigen::Index>(count)) = z;
  }
  const std::vector<RegionAgreement> agreement = code_agreement(mu, zhat, split.model.region_names, terms.kappa());
  std::string poor;
  std::fprintf(stderr, "code agreement on the validation split, corr(mu, zhat) per region:");
  for (const RegionAgreement& a : agreement) {
    report.val_code_agreement.push_back({a.region, {a.correlation, a.mean_abs_difference}});
    std::fprintf(stderr, " %s %.3f", a.region.c_str(), a.correlation);
    if (a.correlation < TrainReport::kPoorAgreement) poor += (poor.empty() ? "" : ", ") + a.region;
  }
  std::fprintf(stderr, "\n");
  // A local encoder cannot borrow from other regions: its poor agreement is a code not yet learned.
  const bool local = net->shape().encoder != EncoderKind::Spiral;
  if (!poor.empty())
    std::fprintf(stderr,
                 "warning: the learned codes of %s follow their local eigenprojections poorly (corr < %.2f)%s. For "
                 "statistics use `encode --codes eigenprojection`, or train longer, with a larger --eta1, or --arch led-ae\n",
                 poor.c_str(), TrainReport::kPoorAgreement,
                 local ? " (its encoder is local, so they are not borrowed from other regions: they are not learned yet)"
                       : ": they may borrow from other regions");
}

void report_code_locality(LedVaeNetwork& net, int kappa, const ValidationSplit& split, TrainReport& report) {
  torch::NoGradGuard no_grad;
  net->eval();
  if (split.val_rows.size() < 2 || split.train_rows.size() < 2) return;
  std::vector<Vertices> reference;
  for (long long row : split.val_rows) reference.push_back(split.cache.subject(row));
  LocalityProbe probe;
  probe.modes = 1;
  probe.bumps = 2;
  probe.meshes = 20;
  const MeshEncoder encode = [&](const std::vector<Vertices>& meshes) { return encode_raw(net, split, meshes); };
  const CodeLocality measured = measure_code_locality(split.model, split.cache, split.train_rows, reference, {encode}, kappa, probe);
  const Eigen::MatrixXd& change = measured.change.front();
  CodeLocalityReport& r = report.val_mu_locality.emplace();
  r.off_diagonal_share = off_diagonal_share(change);
  for (Eigen::Index p = 0; p < change.rows(); ++p)
    for (Eigen::Index w = 0; w < change.cols(); ++w)
      if (p != w && change(p, w) > r.largest_leak) {
        r.largest_leak = change(p, w);
        r.leak_from = split.model.region_names[static_cast<size_t>(p)];
        r.leak_to = split.model.region_names[static_cast<size_t>(w)];
      }
  std::fprintf(stderr, "locality of mu on the validation split (study locality, short form): off-diagonal share %.1f %%",
               100 * r.off_diagonal_share);
  if (r.largest_leak > 0) std::fprintf(stderr, ", largest leak %.3f sd (%s -> %s)", r.largest_leak, r.leak_from.c_str(), r.leak_to.c_str());
  std::fprintf(stderr, "\n");
  if (r.off_diagonal_share > TrainReport::kLeakyLocality)
    std::fprintf(stderr,
                 "warning: mu is not local: a change confined to one region moves the codes of others (off-diagonal share "
                 "%.1f %%, above %.0f %%), so a group difference in one region can show in its neighbours. For statistics "
                 "use `encode --codes eigenprojection`, or train with --encoder local\n",
                 100 * r.off_diagonal_share, 100 * TrainReport::kLeakyLocality);
}

}  // namespace ledvae
