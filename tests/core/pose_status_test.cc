// Pose status names and their combination along a chain of transforms.
#include "core/pose_status.h"

#include <gtest/gtest.h>

namespace ostnav {
namespace {

TEST(PoseStatus, NamesRoundTrip) {
  for (PoseStatus s : {PoseStatus::kOk, PoseStatus::kMissing, PoseStatus::kOutOfVolume,
                       PoseStatus::kPartiallyOutOfVolume, PoseStatus::kInvalid}) {
    EXPECT_EQ(PoseStatusFromString(ToString(s)), s) << ToString(s);
  }
}

TEST(PoseStatus, ReadsPlusNamesCaseInsensitively) {
  EXPECT_EQ(PoseStatusFromString("ok"), PoseStatus::kOk);
  EXPECT_EQ(PoseStatusFromString("OUT_OF_VIEW"), PoseStatus::kMissing);
  EXPECT_EQ(PoseStatusFromString("REQ_TIMEOUT"), PoseStatus::kMissing);
  EXPECT_EQ(PoseStatusFromString("PATH_NOT_FOUND"), PoseStatus::kInvalid);
  EXPECT_EQ(PoseStatusFromString("switch1_is_on"), PoseStatus::kInvalid);
  EXPECT_EQ(PoseStatusFromString("GOOD"), std::nullopt);
  EXPECT_EQ(PoseStatusFromString(""), std::nullopt);
}

TEST(PoseStatus, ChainIsOkOnlyWhenEveryPartIsOk) {
  EXPECT_EQ(CombineStatus(PoseStatus::kOk, PoseStatus::kOk), PoseStatus::kOk);
  EXPECT_EQ(CombineStatus(PoseStatus::kOk, PoseStatus::kMissing), PoseStatus::kMissing);
  EXPECT_EQ(CombineStatus(PoseStatus::kPartiallyOutOfVolume, PoseStatus::kOk),
            PoseStatus::kPartiallyOutOfVolume);
  EXPECT_EQ(CombineStatus(PoseStatus::kMissing, PoseStatus::kInvalid), PoseStatus::kInvalid);
  EXPECT_EQ(CombineStatus(PoseStatus::kOutOfVolume, PoseStatus::kPartiallyOutOfVolume),
            PoseStatus::kOutOfVolume);
}

}  // namespace
}  // namespace ostnav
