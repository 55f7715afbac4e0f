// The ranks' gradient averaging (training_group.h), two ranks as two threads on localhost: what each
// parameter's .grad holds after a backward pass between begin() and finish() is the mean over the ranks of
// what one process would hold (the earlier pass's gradient included), bucket by bucket.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <thread>

#include "encoder/train_world.h"
#include "encoder/local_port.h"
#include "encoder/training_group.h"

namespace ledvae {
namespace {


struct RankResult {
  torch::Tensor small_grad, large_grad;
  bool unused_undefined = false;
  std::vector<double> sums;
  std::string error;
};

// Rank r: small (3) with an earlier pass's gradient (r + 1) * 0.5 and this pass's (r + 1) * [1, 2, 3]; large
// (2.5 M values, 10 MB: more than one bucket) with this pass's 4 (r + 1); unused gets none.
void run_rank(int rank, int port, RankResult& out) {
  try {
    TrainWorld world;
    world.size = 2;
    world.rank = rank;
    world.master_port = static_cast<std::uint16_t>(port);
    world.timeout_minutes = 1;
    TrainingGroup group(world);
    torch::Tensor small = torch::zeros({3}).requires_grad_(true), large = torch::zeros({2500000}).requires_grad_(true),
                  unused = torch::zeros({2}).requires_grad_(true);
    group.attach({small, large, unused});
    const double f = rank + 1;
    (small * f * 0.5).sum().backward();  // the routing's first pass, outside begin/finish
    group.begin({small, large, unused});
    ((small * torch::tensor({1.0f, 2.0f, 3.0f}) * f).sum() + (large * 4.0 * f).sum()).backward();
    group.finish();
    out.small_grad = small.grad().clone();
    out.large_grad = large.grad().clone();
    out.unused_undefined = !unused.grad().defined();
    out.sums = {f, 10 * f};
    group.sum(out.sums);
  } catch (const std::exception& e) {
    out.error = e.what();
  }
}

TEST(TrainingGroup, AveragesEachGradientOverTheRanksIncludingAnEarlierPass) {
  if (!gloo_available()) GTEST_SKIP() << "built without c10d/Gloo";
  const int port = testing::free_local_port();
  RankResult r0, r1;
  std::thread one(run_rank, 1, port, std::ref(r1));
  run_rank(0, port, r0);
  one.join();
  ASSERT_EQ(r0.error, "");
  ASSERT_EQ(r1.error, "");
  // mean over f = 1, 2 of (0.5 f + f [1, 2, 3]) and of 4 f, exactly representable
  const torch::Tensor small_expected = torch::tensor({0.75f + 1.5f, 0.75f + 3.0f, 0.75f + 4.5f});
  for (const RankResult* r : {&r0, &r1}) {
    EXPECT_TRUE(torch::equal(r->small_grad, small_expected)) << r->small_grad;
    EXPECT_TRUE(torch::equal(r->large_grad, torch::full({2500000}, 6.0f)));
    EXPECT_TRUE(r->unused_undefined);  // as in one process: the optimiser skips it
    EXPECT_EQ(r->sums, (std::vector<double>{3, 30}));
  }
}

TEST(TrainingGroup, OneProcessIsLeftAlone) {
  TrainingGroup group{TrainWorld{}};
  torch::Tensor p = torch::zeros({2}).requires_grad_(true);
  group.attach({p});
  group.begin({p});
  (p * 3).sum().backward();
  group.finish();
  EXPECT_TRUE(torch::equal(p.grad(), torch::full({2}, 3.0f)));
  std::vector<double> v{1.5};
  group.sum(v);
  EXPECT_EQ(v[0], 1.5);
}

}  // namespace
}  // namespace ledvae
