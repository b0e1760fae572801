// TX replies: the guide's worked examples (API pp.156-157, shared/ref/ndi-combined-api.md §3)
// decoded to their stated values and re-encoded byte for byte; corrupt and truncated replies
// rejected; encode -> decode round trips within the format's resolution.
#include "ndi/tx_reply.h"

#include "core/refused_input.h"
#include "ndi/reply.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace ostnav::ndi {
namespace {

constexpr std::uint16_t kOption0001 = 0x0001;
constexpr std::uint16_t kOption0801 = 0x0801;
constexpr std::uint16_t kOption1001 = 0x1001;

const std::string kMissing = "0102MISSING0000007100002211\n0000D2A5\r";
const std::string kValid =
    "0102+08126+02988-02040+04568-031514+043184-117696+02981000000710000227A\n00003F84\r";
const std::string kDisabled = "0101DISABLED\n000001C5\r";
const std::string kStrays =
    "0101+08565-01538-04254+02481-006263+027579-099121+020540000003100000368\n"
    "030-005386+033057-098807-003108+036484-095986-000609+040221-0928270000D105\r";

TEST(TxReply, MissingExample) {
  const Result<TrackingReply> reply = DecodeTxReply(kMissing, kOption0001);
  ASSERT_TRUE(reply) << reply.error().message;
  ASSERT_EQ(reply->handles.size(), 1u);
  const HandleRecord& h = reply->handles[0];
  EXPECT_EQ(h.handle, 0x02);
  EXPECT_EQ(h.status, HandleStatus::kMissing);
  EXPECT_EQ(h.port_status.bits, 0x71u);
  EXPECT_TRUE(h.port_status.occupied());
  EXPECT_TRUE(h.port_status.initialized());
  EXPECT_TRUE(h.port_status.enabled());
  EXPECT_TRUE(h.port_status.out_of_volume());
  EXPECT_EQ(h.frame_number, 0x2211u);
  EXPECT_EQ(ToPoseStatus(h), PoseStatus::kOutOfVolume);
  EXPECT_EQ(reply->system_status.bits, 0);
  EXPECT_EQ(EncodeTxReply(reply.value(), kOption0001), kMissing);
}

TEST(TxReply, ValidExampleDecodesToStatedValues) {
  const Result<TrackingReply> reply = DecodeTxReply(kValid, kOption0801);
  ASSERT_TRUE(reply) << reply.error().message;
  ASSERT_EQ(reply->handles.size(), 1u);
  const HandleRecord& h = reply->handles[0];
  EXPECT_EQ(h.handle, 0x02);
  EXPECT_EQ(h.status, HandleStatus::kValid);
  // Exact: each field is a decimal integer over 1e4 or 1e2.
  EXPECT_EQ(h.ndi_pose, (NdiPose{0.8126, 0.2988, -0.2040, 0.4568, -315.14, 431.84, -1176.96}));
  EXPECT_EQ(h.rms_error_mm, 0.2981);
  EXPECT_EQ(h.port_status.bits, 0x71u);
  EXPECT_EQ(h.frame_number, 0x227Au);
  EXPECT_EQ(h.tool_to_tracker.translation(), Eigen::Vector3d(-315.14, 431.84, -1176.96));
  // The rotation is the (normalised) quaternion's: check one column against the closed form.
  const Eigen::Quaterniond q = Eigen::Quaterniond(0.8126, 0.2988, -0.2040, 0.4568).normalized();
  EXPECT_TRUE(h.tool_to_tracker.linear().isApprox(q.toRotationMatrix(), 1e-12));
  EXPECT_EQ(ToPoseStatus(h), PoseStatus::kOutOfVolume);
  EXPECT_EQ(EncodeTxReply(reply.value(), kOption0801), kValid);
}

TEST(TxReply, DisabledExampleHasNoData) {
  const Result<TrackingReply> reply = DecodeTxReply(kDisabled, kOption0001);
  ASSERT_TRUE(reply) << reply.error().message;
  ASSERT_EQ(reply->handles.size(), 1u);
  EXPECT_EQ(reply->handles[0].handle, 0x01);
  EXPECT_EQ(reply->handles[0].status, HandleStatus::kDisabled);
  EXPECT_EQ(ToPoseStatus(reply->handles[0]), PoseStatus::kInvalid);
  EXPECT_EQ(EncodeTxReply(reply.value(), kOption0001), kDisabled);
  // sawNDITracker's reading (port status and frame after DISABLED) does not parse.
  EXPECT_FALSE(DecodeTxReply(FormatAsciiReply("0101DISABLED0000003100000001\n0000"), 1));
}

TEST(TxReply, StrayMarkerExample) {
  const Result<TrackingReply> reply = DecodeTxReply(kStrays, kOption1001);
  ASSERT_TRUE(reply) << reply.error().message;
  ASSERT_EQ(reply->handles.size(), 1u);
  const HandleRecord& h = reply->handles[0];
  EXPECT_EQ(h.ndi_pose, (NdiPose{0.8565, -0.1538, -0.4254, 0.2481, -62.63, 275.79, -991.21}));
  EXPECT_EQ(h.rms_error_mm, 0.2054);
  EXPECT_EQ(h.port_status.bits, 0x31u);
  EXPECT_EQ(h.frame_number, 0x368u);
  EXPECT_EQ(ToPoseStatus(h), PoseStatus::kOk);
  ASSERT_EQ(reply->strays.size(), 3u);
  const Eigen::Vector3d expected[] = {
      {-53.86, 330.57, -988.07}, {-31.08, 364.84, -959.86}, {-6.09, 402.21, -928.27}};
  for (int i = 0; i < 3; ++i) {
    EXPECT_FALSE(reply->strays[i].out_of_volume);
    ASSERT_TRUE(reply->strays[i].position_mm);
    EXPECT_EQ(*reply->strays[i].position_mm, expected[i]) << i;
  }
  EXPECT_EQ(reply->system_status.bits, 0);
  EXPECT_EQ(EncodeTxReply(reply.value(), kOption1001), kStrays);
}

TEST(TxReply, OutOfVolumeStraysHavePositionsOnlyWith0800) {
  TrackingReply reply;
  reply.strays = {{false, Eigen::Vector3d(1, 2, 3)},
                  {true, Eigen::Vector3d(4, 5, 6)},
                  {false, Eigen::Vector3d(7, 8, 9)},
                  {false, Eigen::Vector3d(1, 1, 1)},
                  {true, Eigen::Vector3d(2, 2, 2)}};
  // Markers 2 and 5 are out of volume. Two flag digits; marker 1 is bit 0 of the right-most:
  // marker 2 -> right digit bit 1 ("2"), marker 5 -> left digit bit 0 ("1").
  const std::string without = EncodeTxReply(reply, 0x1001);
  EXPECT_EQ(without.substr(0, 6), "000512");
  const Result<TrackingReply> decoded = DecodeTxReply(without, 0x1001);
  ASSERT_TRUE(decoded) << decoded.error().message;
  ASSERT_EQ(decoded->strays.size(), 5u);
  EXPECT_TRUE(decoded->strays[1].out_of_volume);
  EXPECT_FALSE(decoded->strays[1].position_mm);
  EXPECT_TRUE(decoded->strays[4].out_of_volume);
  EXPECT_EQ(*decoded->strays[3].position_mm, Eigen::Vector3d(1, 1, 1));

  const Result<TrackingReply> with = DecodeTxReply(EncodeTxReply(reply, 0x1801), 0x1801);
  ASSERT_TRUE(with) << with.error().message;
  EXPECT_EQ(*with->strays[4].position_mm, Eigen::Vector3d(2, 2, 2));
}

TEST(TxReply, CorruptAndTruncatedRepliesAreErrorsNotPoses) {
  std::string corrupt = kValid;
  corrupt[10] = '3';  // one digit of Qx
  EXPECT_EQ(DecodeTxReply(corrupt, kOption0801).error().kind, DecodeError::Kind::kBadCrc);

  // Cut anywhere: never a pose.
  for (std::size_t length = 0; length < kValid.size(); ++length) {
    const Result<TrackingReply> cut = DecodeTxReply(kValid.substr(0, length), kOption0801);
    ASSERT_FALSE(cut) << length;
    EXPECT_EQ(cut.error().kind, DecodeError::Kind::kTruncated) << length;
  }
  // A well-framed reply (valid CRC) whose content is short or long.
  const Result<TrackingReply> short_record =
      DecodeTxReply(FormatAsciiReply("0102+08126+02988\n0000"), kOption0801);
  ASSERT_FALSE(short_record);
  EXPECT_EQ(short_record.error().kind, DecodeError::Kind::kMalformed);
  const Result<TrackingReply> count_lies =
      DecodeTxReply(FormatAsciiReply("0201DISABLED\n0000"), kOption0801);
  ASSERT_FALSE(count_lies);
  EXPECT_EQ(count_lies.error().kind, DecodeError::Kind::kMalformed);
  const Result<TrackingReply> trailing =
      DecodeTxReply(FormatAsciiReply("0101DISABLED\n00000"), kOption0801);
  ASSERT_FALSE(trailing);
  EXPECT_EQ(trailing.error().kind, DecodeError::Kind::kMalformed);
  EXPECT_NE(trailing.error().message.find("after the system status"), std::string::npos);
}

TEST(TxReply, NonUnitQuaternionIsMalformed) {
  const Result<TrackingReply> reply =
      DecodeTxReply(FormatAsciiReply("0102+09000+00000+00000+00000+000000+000000+000000+00000"
                                     "0000003100000001\n0000"),
                    kOption0801);
  ASSERT_FALSE(reply);
  EXPECT_EQ(reply.error().kind, DecodeError::Kind::kMalformed);
  EXPECT_NE(reply.error().message.find("norm"), std::string::npos) << reply.error().message;
}

TEST(TxReply, DeviceErrorAndUnsupportedOptions) {
  const Result<TrackingReply> error = DecodeTxReply("ERROR0C4E42\r", kOption0801);
  ASSERT_FALSE(error);
  EXPECT_EQ(error.error().kind, DecodeError::Kind::kDeviceError);
  EXPECT_EQ(error.error().device_code, 0x0C);
  EXPECT_EQ(DecodeTxReply(kValid, 0x0803).error().kind, DecodeError::Kind::kUnsupported);
  EXPECT_THROW(EncodeTxReply(TrackingReply{}, 0x0008), RefusedInput);
}

TEST(TxReply, EncoderRefusesValuesThatDoNotFit) {
  TrackingReply reply;
  reply.handles.push_back(
      ValidRecord(1, Rigid3(Eigen::Translation3d(0, 0, -10000.0)), 0.1, 0x31, 1));
  EXPECT_THROW(EncodeTxReply(reply), RefusedInput);
}

TEST(TxReply, RandomPosesRoundTripWithinResolution) {
  std::mt19937 rng(20261213);
  std::uniform_real_distribution<double> unit(-1, 1), mm(-2500, 2500), err(0, 2);
  TrackingReply reply;
  for (std::uint8_t handle = 1; handle <= 200; ++handle) {
    const Eigen::Quaterniond q =
        Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized();
    Rigid3 pose = Rigid3::Identity();
    pose.linear() = q.toRotationMatrix();
    pose.translation() = Eigen::Vector3d(mm(rng), mm(rng), mm(rng));
    if (handle % 10 == 0) {
      reply.handles.push_back(MissingRecord(handle, 0x71, handle * 3u));
    } else if (handle % 17 == 0) {
      reply.handles.push_back(DisabledRecord(handle));
    } else {
      reply.handles.push_back(ValidRecord(handle, pose, err(rng), 0x31, 0xFFFF0000u + handle));
    }
  }
  reply.system_status.bits = 0x0100;
  const Result<TrackingReply> decoded = DecodeTxReply(EncodeTxReply(reply));
  ASSERT_TRUE(decoded) << decoded.error().message;
  ASSERT_EQ(decoded->handles.size(), reply.handles.size());
  EXPECT_EQ(decoded->system_status, reply.system_status);
  for (std::size_t i = 0; i < reply.handles.size(); ++i) {
    const HandleRecord& a = reply.handles[i];
    const HandleRecord& b = decoded->handles[i];
    ASSERT_EQ(a.handle, b.handle);
    ASSERT_EQ(a.status, b.status);
    EXPECT_EQ(a.port_status, b.port_status);
    EXPECT_EQ(a.frame_number, b.frame_number);
    if (a.status != HandleStatus::kValid) continue;
    // Quaternion components to 0.5e-4, translation to 0.005 mm, error to 0.5e-4 mm.
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(a.ndi_pose[k], b.ndi_pose[k], 0.5e-4 + 1e-12);
    for (int k = 4; k < 7; ++k) EXPECT_NEAR(a.ndi_pose[k], b.ndi_pose[k], 0.005 + 1e-9);
    EXPECT_NEAR(a.rms_error_mm, b.rms_error_mm, 0.5e-4 + 1e-12);
    // Four components each off by <= 0.5e-4 rotate by at most ~2e-4 rad.
    EXPECT_LT(RotationAngleBetween(a.tool_to_tracker.linear(), b.tool_to_tracker.linear()), 2e-4);
  }
}

}  // namespace
}  // namespace ostnav::ndi
