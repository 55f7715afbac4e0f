// The ranks of a data-parallel training run on LibTorch's c10d: a Gloo process group, rendezvous through a
// TCPStore that rank 0 serves at the master address. Gradients are averaged (sum / size) in buckets of
// consecutive parameters, each coalesced into one flat tensor whose all-reduce starts while the backward
// pass is still running, as soon as the bucket's last gradient has arrived. A failed collective (a rank
// stopped, or the timeout passed) throws PeerLostError. One process (size 1): every call is a no-op.
#pragma once
#include <torch/torch.h>

#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <unordered_map>
#include <vector>

#include "encoder/train_world.h"
#include "encoder/training_step.h"

namespace c10d {
class Store;
class ProcessGroup;
class Work;
}  // namespace c10d

namespace ledvae {

// Whether this build has c10d's Gloo backend (LibTorch built with it, its headers from libgloo-dev).
bool gloo_available();

class TrainingGroup : public GradientReducer {
 public:
  // Joins the world (blocks until every rank has); UsageError where a distributed world needs Gloo and this
  // build has none, PeerLostError when the others do not arrive within the timeout.
  explicit TrainingGroup(const TrainWorld& world);
  ~TrainingGroup() override;
  TrainingGroup(const TrainingGroup&) = delete;
  TrainingGroup& operator=(const TrainingGroup&) = delete;

  int rank() const { return world_.rank; }
  int size() const { return world_.size; }
  bool distributed() const { return world_.size > 1; }

  // Hooks every parameter's gradient once (all of them: a step's parameters are a subset).
  void attach(const std::vector<torch::Tensor>& parameters);
  // GradientReducer: the backward pass between these two leaves each of `parameters` its averaged gradient.
  void begin(const std::vector<torch::Tensor>& parameters) override;
  void finish() override;

  // Element-wise sums over the ranks (identical on every rank afterwards).
  void sum(std::vector<double>& values);
  void sum(torch::Tensor& values);
  // Rank 0's values of `tensors` (same shapes on every rank) copied into every rank's.
  void broadcast_from_first(const std::vector<torch::Tensor>& tensors);
  // Rank 0 publishes `text`; every other rank receives it (for checking that the ranks agree).
  std::string text_from_first(const std::string& key, const std::string& text);

  static constexpr int64_t kBucketBytes = 4 << 20;

 private:
  struct Bucket {
    std::vector<size_t> parameters;  // indices into attached_
    std::vector<int64_t> offsets;    // each parameter's first element in flat
    torch::Tensor flat;
    size_t pending = 0;
    bool launched = false;
    c10::intrusive_ptr<c10d::Work> work;
  };
  struct Plan {
    std::vector<Bucket> buckets;
    std::unordered_map<size_t, std::pair<size_t, size_t>> slot;  // parameter -> (bucket, position)
  };
  Plan& plan_for(const std::vector<torch::Tensor>& parameters);
  void arrived(size_t parameter, const torch::Tensor& gradient);
  void launch(Bucket& bucket);
  void wait(c10d::Work& work, const char* what);

  TrainWorld world_;
  c10::intrusive_ptr<c10d::Store> store_;
  c10::intrusive_ptr<c10d::ProcessGroup> group_;
  std::vector<torch::Tensor> attached_;
  std::unordered_map<const void*, size_t> index_;  // TensorImpl -> position in attached_
  std::map<std::vector<size_t>, Plan> plans_;
  Plan* active_ = nullptr;
  std::vector<bool> arrived_;
  std::mutex mutex_;
};

}  // namespace ledvae
