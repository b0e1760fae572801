// Status words decoded bit by bit (shared/ref/ndi-combined-api.md §5) and their pose status.
#include "ndi/status_bits.h"

#include "ndi/tracking_reply.h"

#include <gtest/gtest.h>

namespace ostnav::ndi {
namespace {

TEST(TrackingPortStatus, TheGuidesValues) {
  const TrackingPortStatus normal{0x31};
  EXPECT_TRUE(normal.occupied());
  EXPECT_TRUE(normal.initialized());
  EXPECT_TRUE(normal.enabled());
  EXPECT_TRUE(normal.ready());
  EXPECT_FALSE(normal.out_of_volume());
  EXPECT_FALSE(normal.partially_out_of_volume());
  EXPECT_EQ(Describe(normal), "occupied|initialized|enabled");

  const TrackingPortStatus out{0x71};
  EXPECT_TRUE(out.out_of_volume());
  EXPECT_FALSE(out.partially_out_of_volume());
  const TrackingPortStatus partial{0xB1};
  EXPECT_TRUE(partial.partially_out_of_volume());
  EXPECT_FALSE(partial.out_of_volume());
  EXPECT_EQ(Describe(partial), "occupied|initialized|enabled|partially_out_of_volume");
}

TEST(TrackingPortStatus, EveryNamedBit) {
  EXPECT_TRUE(TrackingPortStatus{1u << 1}.switch_closed(1));
  EXPECT_TRUE(TrackingPortStatus{1u << 3}.switch_closed(3));
  EXPECT_FALSE(TrackingPortStatus{1u << 3}.switch_closed(2));
  EXPECT_FALSE(TrackingPortStatus{0xFFFFFFFF}.switch_closed(4));
  EXPECT_TRUE(TrackingPortStatus{1u << 8}.algorithm_limitation());
  EXPECT_TRUE(TrackingPortStatus{1u << 9}.ir_interference());
  EXPECT_TRUE(TrackingPortStatus{1u << 12}.processing_exception());
  EXPECT_TRUE(TrackingPortStatus{1u << 14}.fell_behind());
  EXPECT_TRUE(TrackingPortStatus{1u << 15}.data_buffer_limit());
  EXPECT_FALSE(TrackingPortStatus{0x11}.ready());  // not enabled
  EXPECT_EQ(Describe(TrackingPortStatus{1u << 20}), "reserved");
  EXPECT_EQ(Describe(TrackingPortStatus{0}), "none");
}

TEST(SystemStatus, EveryNamedBit) {
  EXPECT_TRUE(SystemStatus{0x0001}.communication_sync_error());
  EXPECT_TRUE(SystemStatus{0x0008}.processing_exception());
  EXPECT_TRUE(SystemStatus{0x0040}.port_handle_occupied());
  EXPECT_TRUE(SystemStatus{0x0080}.port_handle_unoccupied());
  EXPECT_TRUE(SystemStatus{0x0100}.diagnostic_pending());
  EXPECT_TRUE(SystemStatus{0x0200}.temperature_out_of_range());
  EXPECT_FALSE(SystemStatus{0x0006}.communication_sync_error());
  EXPECT_EQ(Describe(SystemStatus{0x0300}), "diagnostic_pending|temperature_out_of_range");
}

TEST(SetupPortStatus, PhsrExample) {
  // PHSR "0101031": handle 01, status 031 = occupied, initialized, enabled.
  const SetupPortStatus s{0x031};
  EXPECT_TRUE(s.occupied());
  EXPECT_TRUE(s.initialized());
  EXPECT_TRUE(s.enabled());
  EXPECT_FALSE(s.found_by_current_sensing());
  EXPECT_TRUE(SetupPortStatus{0x80}.found_by_current_sensing());
}

TEST(PoseStatusOfRecord, FollowsHandleAndPortStatus) {
  EXPECT_EQ(ToPoseStatus(ValidRecord(1, Rigid3::Identity(), 0.1, 0x31, 0)), PoseStatus::kOk);
  EXPECT_EQ(ToPoseStatus(ValidRecord(1, Rigid3::Identity(), 0.1, 0x71, 0)),
            PoseStatus::kOutOfVolume);
  EXPECT_EQ(ToPoseStatus(ValidRecord(1, Rigid3::Identity(), 0.1, 0xB1, 0)),
            PoseStatus::kPartiallyOutOfVolume);
  EXPECT_EQ(ToPoseStatus(ValidRecord(1, Rigid3::Identity(), 0.1, 0x11, 0)), PoseStatus::kInvalid);
  EXPECT_EQ(ToPoseStatus(MissingRecord(1, 0x31, 0)), PoseStatus::kMissing);
  EXPECT_EQ(ToPoseStatus(MissingRecord(1, 0x71, 0)), PoseStatus::kOutOfVolume);
  EXPECT_EQ(ToPoseStatus(DisabledRecord(1)), PoseStatus::kInvalid);
}

}  // namespace
}  // namespace ostnav::ndi
