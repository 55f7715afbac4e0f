#include "encoder/training_group.h"

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

#include "analysis/core/errors.h"

#ifdef LEDVAE_HAVE_GLOO
#include <torch/csrc/distributed/c10d/ProcessGroupGloo.hpp>
#include <torch/csrc/distributed/c10d/TCPStore.hpp>
#endif

namespace ledvae {

namespace {

std::string where(const TrainWorld& w) {
  return "rank " + std::to_string(w.rank) + " of " + std::to_string(w.size) + " (master " + w.master_host + ":" +
         std::to_string(w.master_port) + ")";
}

std::string minutes(double m) {
  char text[32];
  std::snprintf(text, sizeof text, "%g minute%s", m, m == 1 ? "" : "s");
  return text;
}

std::chrono::milliseconds timeout_of(const TrainWorld& w) {
  return std::chrono::milliseconds(static_cast<long long>(w.timeout_minutes * 60000.0));
}

}  // namespace

bool gloo_available() {
#ifdef LEDVAE_HAVE_GLOO
  return true;
#else
  return false;
#endif
}

TrainingGroup::TrainingGroup(const TrainWorld& world) : world_(world) {
  if (!world.distributed()) return;
  if (world.rank < 0 || world.rank >= world.size)
    throw UsageError("--rank " + std::to_string(world.rank) + ": expected 0 to " + std::to_string(world.size - 1) + " (--world-size " +
                     std::to_string(world.size) + ")");
  if (!(world.timeout_minutes > 0)) throw UsageError("--timeout-minutes must be positive");
#ifdef LEDVAE_HAVE_GLOO
  try {
    c10d::TCPStoreOptions options;
    options.port = world.master_port;
    options.isServer = world.rank == 0;
    options.numWorkers = static_cast<size_t>(world.size);
    options.waitWorkers = true;
    options.timeout = timeout_of(world);
    store_ = c10::make_intrusive<c10d::TCPStore>(world.master_host, options);
    auto gloo = c10d::ProcessGroupGloo::Options::create(timeout_of(world));
    const std::string& host = world.master_host;
    if (const char* interface = std::getenv("GLOO_SOCKET_IFNAME"))
      gloo->devices.push_back(c10d::ProcessGroupGloo::createDeviceForInterface(interface));
    else if (host == "127.0.0.1" || host == "localhost" || host == "::1")
      gloo->devices.push_back(c10d::ProcessGroupGloo::createDeviceForHostname("127.0.0.1"));
    else
      gloo->devices.push_back(c10d::ProcessGroupGloo::createDefaultDevice());
    gloo->threads = 1;
    group_ = c10::make_intrusive<c10d::ProcessGroupGloo>(store_, world.rank, world.size, gloo);
  } catch (const std::exception& e) {
    std::string what = e.what();
    what = what.substr(0, what.find('\n'));
    throw PeerLostError(where(world) + ": the rendezvous failed (" + what + "). Every rank must be started with the same --world-size " +
                        "and --master, within " + minutes(world.timeout_minutes) + " of each other (--timeout-minutes), " +
                        "and reach the master's port" + (world.rank == 0 ? " (free on this machine)" : ""));
  }
#else
  throw UsageError("--world-size " + std::to_string(world.size) + ": this ledvae was built without c10d's Gloo backend (LibTorch without "
                   "distributed support, or libgloo-dev absent when it was configured); install libgloo-dev and build again");
#endif
}

TrainingGroup::~TrainingGroup() = default;

void TrainingGroup::attach(const std::vector<torch::Tensor>& parameters) {
  if (!distributed()) return;
  for (const torch::Tensor& p : parameters) {
    const size_t i = attached_.size();
    attached_.push_back(p);
    index_[p.unsafeGetTensorImpl()] = i;
    torch::Tensor hooked = p;
    hooked.register_hook([this, i](const torch::Tensor& gradient) { arrived(i, gradient); });
  }
  arrived_.assign(attached_.size(), false);
}

TrainingGroup::Plan& TrainingGroup::plan_for(const std::vector<torch::Tensor>& parameters) {
  std::vector<size_t> key;
  for (const torch::Tensor& p : parameters) {
    const auto it = index_.find(p.unsafeGetTensorImpl());
    if (it == index_.end()) throw std::logic_error("TrainingGroup: a parameter that was not attached");
    key.push_back(it->second);
  }
  auto [it, fresh] = plans_.try_emplace(key);
  Plan& plan = it->second;
  if (!fresh) return plan;
  // The backward pass produces the last layers' gradients first: buckets in reverse parameter order.
  int64_t bytes = kBucketBytes;
  for (auto k = key.rbegin(); k != key.rend(); ++k) {
    const torch::Tensor& p = attached_[*k];
    if (bytes >= kBucketBytes || plan.buckets.back().flat.scalar_type() != p.scalar_type()) {
      plan.buckets.emplace_back();
      plan.buckets.back().flat = torch::empty({0}, p.options());
      bytes = 0;
    }
    Bucket& b = plan.buckets.back();
    plan.slot[*k] = {plan.buckets.size() - 1, b.parameters.size()};
    b.offsets.push_back(b.parameters.empty() ? 0 : b.offsets.back() + attached_[b.parameters.back()].numel());
    b.parameters.push_back(*k);
    b.flat = torch::empty({b.offsets.back() + p.numel()}, p.options());
    bytes += p.numel() * static_cast<int64_t>(p.element_size());
  }
  return plan;
}

void TrainingGroup::begin(const std::vector<torch::Tensor>& parameters) {
  if (!distributed()) return;
  std::lock_guard<std::mutex> lock(mutex_);
  active_ = &plan_for(parameters);
  for (Bucket& b : active_->buckets) {
    b.pending = b.parameters.size();
    b.launched = false;
    b.work.reset();
  }
  arrived_.assign(attached_.size(), false);
}

void TrainingGroup::arrived(size_t parameter, const torch::Tensor& gradient) {
  std::lock_guard<std::mutex> lock(mutex_);
  if (!active_ || arrived_[parameter]) return;
  const auto slot = active_->slot.find(parameter);
  if (slot == active_->slot.end()) return;  // not stepped by this optimiser (a GAN's other network)
  arrived_[parameter] = true;
  Bucket& b = active_->buckets[slot->second.first];
  const torch::Tensor& p = attached_[parameter];
  torch::NoGradGuard no_grad;
  torch::Tensor into = b.flat.narrow(0, b.offsets[slot->second.second], p.numel());
  // The gradient after this pass is what .grad already holds (the LE routing's first pass) plus this one.
  if (p.grad().defined()) into.copy_((p.grad() + gradient).reshape(-1));
  else into.copy_(gradient.reshape(-1));
  if (--b.pending == 0) launch(b);
}

void TrainingGroup::launch(Bucket& b) {
#ifdef LEDVAE_HAVE_GLOO
  std::vector<at::Tensor> tensors{b.flat};
  b.work = group_->allreduce(tensors);
  b.launched = true;
#else
  (void)b;
#endif
}

void TrainingGroup::wait(c10d::Work& work, const char* what) {
#ifdef LEDVAE_HAVE_GLOO
  try {
    work.wait();
  } catch (const std::exception& e) {
    std::string text = e.what();
    throw PeerLostError(where(world_) + ": " + what + " failed (" + text.substr(0, text.find('\n')) +
                        "): another rank stopped or did not answer within " + minutes(world_.timeout_minutes));
  }
#else
  (void)work;
  (void)what;
#endif
}

void TrainingGroup::finish() {
  if (!distributed() || !active_) return;
  Plan& plan = *active_;
  {
    std::lock_guard<std::mutex> lock(mutex_);
    torch::NoGradGuard no_grad;
    for (Bucket& b : plan.buckets) {
      if (b.launched) continue;
      for (size_t j = 0; j < b.parameters.size(); ++j) {
        const size_t k = b.parameters[j];
        if (arrived_[k]) continue;
        const torch::Tensor& p = attached_[k];
        torch::Tensor into = b.flat.narrow(0, b.offsets[j], p.numel());
        if (p.grad().defined()) into.copy_(p.grad().reshape(-1));
        else into.zero_();
      }
      launch(b);
    }
    active_ = nullptr;
  }
  torch::NoGradGuard no_grad;
  for (Bucket& b : plan.buckets) {
    wait(*b.work, "averaging the gradients");
    b.flat.div_(static_cast<double>(world_.size));
    for (size_t j = 0; j < b.parameters.size(); ++j) {
      const size_t k = b.parameters[j];
      torch::Tensor p = attached_[k];
      const torch::Tensor averaged = b.flat.narrow(0, b.offsets[j], p.numel()).view_as(p);
      if (p.grad().defined()) p.mutable_grad().copy_(averaged);
      else if (arrived_[k]) p.mutable_grad() = averaged.clone();
      // else: no rank's pass reached it (every rank runs the same graph), and the optimiser skips it as one process does
    }
  }
}

void TrainingGroup::sum(std::vector<double>& values) {
  if (!distributed() || values.empty()) return;
  torch::Tensor t = torch::tensor(values, torch::kFloat64);
  sum(t);
  const auto a = t.accessor<double, 1>();
  for (size_t i = 0; i < values.size(); ++i) values[i] = a[static_cast<int64_t>(i)];
}

void TrainingGroup::sum(torch::Tensor& values) {
  if (!distributed()) return;
#ifdef LEDVAE_HAVE_GLOO
  std::vector<at::Tensor> tensors{values};
  wait(*group_->allreduce(tensors), "summing over the ranks");
#else
  (void)values;
#endif
}

void TrainingGroup::broadcast_from_first(const std::vector<torch::Tensor>& tensors) {
  if (!distributed() || tensors.empty()) return;
#ifdef LEDVAE_HAVE_GLOO
  torch::NoGradGuard no_grad;
  std::vector<torch::Tensor> flat;
  for (const torch::Tensor& t : tensors) {
    if (t.scalar_type() != tensors[0].scalar_type()) throw std::logic_error("TrainingGroup: broadcast of mixed types");
    flat.push_back(t.detach().reshape(-1));
  }
  std::vector<at::Tensor> all{torch::cat(flat)};
  c10d::BroadcastOptions options;
  options.rootRank = 0;
  wait(*group_->broadcast(all, options), "receiving rank 0's weights");
  int64_t offset = 0;
  for (const torch::Tensor& t : tensors) {
    torch::Tensor into = t;
    into.copy_(all[0].narrow(0, offset, t.numel()).view_as(t));
    offset += t.numel();
  }
#endif
}

std::string TrainingGroup::text_from_first(const std::string& key, const std::string& text) {
  if (!distributed()) return text;
#ifdef LEDVAE_HAVE_GLOO
  try {
    if (world_.rank == 0) {
      store_->set("ledvae/" + key, std::vector<uint8_t>(text.begin(), text.end()));
      return text;
    }
    const std::vector<uint8_t> bytes = store_->get("ledvae/" + key);
    return std::string(bytes.begin(), bytes.end());
  } catch (const std::exception& e) {
    std::string what = e.what();
    throw PeerLostError(where(world_) + ": reading rank 0's " + key + " failed (" + what.substr(0, what.find('\n')) + ")");
  }
#else
  return text;
#endif
}

}  // namespace ledvae
