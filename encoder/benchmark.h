// Timings of the network on a prepared model directory (torch-free header): one training iteration of an
// architecture with the reference preset's settings, exactly as the trainer runs it (training_step.h:
// forward, every loss with its routing, backward, the optimiser steps; SD-VAE's swap included; a GAN's
// generator and critic steps), and encode throughput excluding file parsing (not for GANs: they have no
// encoder). Random initial weights: the cost does not depend on the values.
#pragma once
#include <filesystem>
#include <string>
#include <vector>

#include "encoder/train_world.h"

namespace ledvae {

struct NetworkTimings {
  std::vector<double> iteration_seconds;  // one per measured iteration (after warm-up)
  double encode_meshes_per_second = 0;
  std::string arch;
  int batch = 0, threads = 0, vertices = 0;
  int training_meshes_per_iteration = 0;  // the batch; SD-VAE: floor(sqrt(batch)) drawn, batch once swapped
  // Data-parallel (world.size > 1): each rank's iteration on batch / size meshes, its gradients averaged
  // over the ranks (training_group.h); and the blocking all-reduce of one gradient's bytes alone.
  int world_size = 1;
  long long parameters = 0;               // the network's trainable values (4 bytes each in a gradient)
  std::vector<double> allreduce_seconds;  // world.size > 1: one per repetition
  // The floor: the iteration's matrix products (every Linear and spiral convolution forward, and the gradients
  // each backward pass of the routing computes: training_step.h) at this machine's measured sgemm rate at the
  // same threads. The gathers, pooling, losses and Adam are not counted. Not for the GANs (0).
  double iteration_gflop = 0, sgemm_gflops = 0;
  std::string blas;                       // runtime.h blas_library()
  long long peak_rss_kib = 0;             // the process's high-water mark over the iterations (reset before them)
  bool peak_rss_reset = false;            // false: the process's whole-life peak (Linux refused the reset)
};

// arch: a trainable architecture's name (encoder/trainer.h); UsageError for pca, pca-bundle.
NetworkTimings benchmark_network(const std::filesystem::path& model_dir, const std::string& arch, int batch, int iterations,
                                 int threads, int encode_meshes, const TrainWorld& world = TrainWorld());

}  // namespace ledvae
