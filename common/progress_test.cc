#include "common/progress.h"

#include <gtest/gtest.h>

namespace colmap_ext {
namespace {

TEST(ProgressText, ElapsedAndTimeLeftAtTheRateSoFar) {
  EXPECT_EQ(ProgressText(3, 8, 30), "30s elapsed, about 50s left");
  EXPECT_EQ(ProgressText(10, 100, 600), "10.0 min elapsed, about 1.5 h left");
  EXPECT_EQ(ProgressText(1, 100, 600), "10.0 min elapsed, about 16.5 h left");
  EXPECT_EQ(ProgressText(50, 100, 30), "30s elapsed, about 30s left");
  // Work weighed in images: 120 of 300 in 60 s leaves 180 images, 90 s.
  EXPECT_EQ(ProgressText(120, 300, 60), "60s elapsed, about 1.5 min left");
}

TEST(ProgressText, NoTimeLeftBeforeTheFirstUnitOrAfterTheLast) {
  EXPECT_EQ(ProgressText(8, 8, 7200), "2.0 h elapsed");
  EXPECT_EQ(ProgressText(0, 8, 0), "0s elapsed");
  EXPECT_EQ(ProgressText(0, 8, 95), "1.6 min elapsed");
}

TEST(ProgressMeter, CountsUnitsAndTheTimeLeftOfThisRunsWork) {
  ProgressMeter progress(4, 400);  // 4 clusters of 100 images
  EXPECT_EQ(progress.Count(), "[0/4]");
  progress.Finish(100, /*reused=*/true);  // no work of this run
  EXPECT_EQ(progress.Count(), "[1/4]");
  EXPECT_EQ(progress.Text(0), "0s elapsed");
  progress.Finish(100);
  EXPECT_EQ(progress.Count(), "[2/4]");
  // 100 of the 300 images of this run in 60 s: 200 left, 120 s.
  EXPECT_EQ(progress.Text(60), "60s elapsed, about 2.0 min left");
  progress.Finish(100);
  progress.Finish(100);
  EXPECT_EQ(progress.Count(), "[4/4]");
  EXPECT_EQ(progress.Text(180), "3.0 min elapsed");
}

TEST(LineThrottle, OneLinePerIntervalAndAgainAfterARestart) {
  LineThrottle throttle(30);
  EXPECT_FALSE(throttle.Due(0));
  EXPECT_FALSE(throttle.Due(29.9));
  EXPECT_TRUE(throttle.Due(30.5));
  EXPECT_FALSE(throttle.Due(60));  // 29.5 s after the last line
  EXPECT_TRUE(throttle.Due(61));
  throttle.Restart();  // the next stage's clock
  EXPECT_FALSE(throttle.Due(10));
  EXPECT_TRUE(throttle.Due(31));
}

}  // namespace
}  // namespace colmap_ext
