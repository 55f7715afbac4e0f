// The learning-rate schedule and early stopping (encoder/training_records.cpp).
#include <gtest/gtest.h>

#include "encoder/trainer.h"

namespace ledvae {
namespace {

TEST(TrainSchedule, WarmupThenStepDecay) {
  TrainOptions o;  // lr 1e-3, warm-up 1 epoch, halving every 10
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(o, 1, 0, 10), 1e-4);
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(o, 1, 4, 10), 5e-4);
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(o, 1, 9, 10), 1e-3);
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(o, 10, 3, 10), 1e-3);
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(o, 11, 0, 10), 5e-4);
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(o, 21, 5, 10), 2.5e-4);
  o.warmup_epochs = 2;
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(o, 2, 4, 10), 1e-3 * 15 / 20);
  o.warmup_epochs = 0;
  o.lr_decay_every = 0;
  EXPECT_DOUBLE_EQ(scheduled_learning_rate(o, 30, 0, 10), 1e-3);
}

TEST(TrainSchedule, EarlyStoppingAfterPatienceEpochsWithoutImprovement) {
  EarlyStopping e(2);
  EXPECT_TRUE(e.update(1, 10.0));
  EXPECT_TRUE(e.update(2, 9.0));
  EXPECT_FALSE(e.update(3, 8.995));  // less than 1e-3 of 9 better: not an improvement
  EXPECT_FALSE(e.should_stop(3));
  EXPECT_FALSE(e.update(4, 9.5));
  EXPECT_TRUE(e.should_stop(4));
  EXPECT_EQ(e.best_epoch(), 2);
  EXPECT_EQ(e.best_loss(), 9.0);
  EarlyStopping never(0);
  never.update(1, 1.0);
  never.update(9, 2.0);
  EXPECT_FALSE(never.should_stop(9));
}

}  // namespace
}  // namespace ledvae
