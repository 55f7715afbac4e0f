// The encoder suites' shared fixture: one small prepared and trained LED-VAE of the phantom, built once
// per process (its suites run as one ctest entry, LEDVAE_SHARED_FIXTURE_SUITES), and copies of it.
#pragma once
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

#include "encoder/trainer.h"
#include "phantom_model.h"
#include "test_support.h"

namespace ledvae::testing {

namespace fs = std::filesystem;

// One small prepared and trained model for the whole suite: phantom (1,352 vertices), 40 subjects,
// two hierarchy levels, kappa 3.
class TinyModel : public ::testing::Test {
 protected:
  // Built once per process in SetUp (not SetUpTestSuite, whose failures ctest reports as skips).
  void SetUp() override {
    if (!dir_) build();
    ASSERT_TRUE(ready_) << "the suite's model could not be built (see the first failure)";
  }
  static void build() {
    dir_ = new ScratchDir();
    prepare_phantom_model(dir_->path(), phantom_population(40, 2));
    TrainOptions t;
    t.arch = Arch::LedVae;  // the tests of the encoder, sigma and the code agreement need one
    t.epochs = 2;
    t.batch_size = 4;
    t.checkpoint_every = 1;
    train_model(model(), t);
    ready_ = true;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  // A copy of the trained model under `name`, without its checkpoint.
  static fs::path fresh_copy(const std::string& name) {
    const fs::path p = dir_->path() / name;
    fs::remove_all(p);
    fs::copy(model(), p, fs::copy_options::recursive);
    fs::remove_all(p / "checkpoint");
    return p;
  }
  static fs::path model() { return dir_->path() / "model"; }
  static fs::path mesh(int i) {
    char name[64];
    std::snprintf(name, sizeof name, "pop/meshes/subject_%05d.ply", i);
    return dir_->path() / name;
  }
  static ScratchDir* dir_;
  static bool ready_;
};

}  // namespace ledvae::testing
