// BX replies: the guide's worked example (API p.57, shared/ref/ndi-combined-api.md §4) decoded
// to its stated values and re-encoded byte for byte; corrupt, truncated and lying replies
// rejected; encode -> decode round trips within float32 resolution.
#include "ndi/bx_reply.h"

#include "core/refused_input.h"
#include "ndi/crc16.h"

#include <gtest/gtest.h>

#include <random>
#include <sstream>

namespace ostnav::ndi {
namespace {

// The guide prints each field high byte first ("A5C4 0057 2313 02 | 01 01 3F3AF3CA ..."); on the
// wire every field is little-endian. Each token's length gives its size.
std::vector<std::uint8_t> FromPrintedFields(const std::string& fields) {
  std::vector<std::uint8_t> bytes;
  std::istringstream in(fields);
  std::string token;
  while (in >> token) {
    if (token == "|") continue;
    const std::size_t size = token.size() / 2;
    const std::uint64_t value = std::stoull(token, nullptr, 16);
    for (std::size_t i = 0; i < size; ++i) bytes.push_back((value >> (8 * i)) & 0xFF);
  }
  return bytes;
}

const std::vector<std::uint8_t> kExample = FromPrintedFields(
    "A5C4 0057 2313 02 | 01 01 3F3AF3CA BE5B7209 BF1C0771 3E635592 C39E831F 43332973 C5005113 "
    "3DA5BD9F 00000031 000002CC | 02 01 3EA1B5D0 3D137D21 BD787C67 3F72394A 4286B6CB 43606EF4 "
    "C50468C1 3ED4E741 00000031 000002CD | 0000 | 59C9");

TEST(BxReply, ExampleIsFramedAsTheGuideSays) {
  ASSERT_EQ(kExample.size(), 95u);
  EXPECT_EQ(kExample[0], 0xC4);
  EXPECT_EQ(kExample[1], 0xA5);
  EXPECT_EQ(kExample[2], 87);  // 1 + 2 x 42 + 2
  EXPECT_EQ(Crc16(std::span(kExample).first(4)), 0x2313);
  EXPECT_EQ(Crc16(std::span(kExample).subspan(6, 87)), 0x59C9);
}

TEST(BxReply, ExampleDecodesToStatedValues) {
  const Result<TrackingReply> reply = DecodeBxReply(kExample, reply_option::kTransforms);
  ASSERT_TRUE(reply) << reply.error().message;
  ASSERT_EQ(reply->handles.size(), 2u);
  const HandleRecord& t1 = reply->handles[0];
  const HandleRecord& t2 = reply->handles[1];
  // The guide's values are rounded to 4 decimals (quaternion, error) and 2 (mm).
  const NdiPose pose1 = {0.7303, -0.2143, -0.6095, 0.2220, -317.02, 179.16, -2053.07};
  const NdiPose pose2 = {0.3158, 0.0360, -0.0607, 0.9462, 67.36, 224.43, -2118.55};
  EXPECT_EQ(t1.handle, 1);
  EXPECT_EQ(t2.handle, 2);
  for (int k = 0; k < 4; ++k) {
    EXPECT_NEAR(t1.ndi_pose[k], pose1[k], 0.5e-4) << k;
    EXPECT_NEAR(t2.ndi_pose[k], pose2[k], 0.5e-4) << k;
  }
  for (int k = 4; k < 7; ++k) {
    EXPECT_NEAR(t1.ndi_pose[k], pose1[k], 0.005) << k;
    EXPECT_NEAR(t2.ndi_pose[k], pose2[k], 0.005) << k;
  }
  EXPECT_NEAR(t1.rms_error_mm, 0.0809, 0.5e-4);
  EXPECT_NEAR(t2.rms_error_mm, 0.4158, 0.5e-4);
  EXPECT_EQ(t1.status, HandleStatus::kValid);
  EXPECT_EQ(t1.port_status.bits, 0x31u);
  EXPECT_EQ(t2.port_status.bits, 0x31u);
  EXPECT_EQ(t1.frame_number, 716u);
  EXPECT_EQ(t2.frame_number, 717u);
  EXPECT_EQ(ToPoseStatus(t1), PoseStatus::kOk);
  EXPECT_EQ(reply->system_status.bits, 0);
  EXPECT_NEAR(t1.tool_to_tracker.translation().z(), -2053.07, 0.005);
}

TEST(BxReply, ExampleReEncodesByteForByte) {
  const Result<TrackingReply> reply = DecodeBxReply(kExample, reply_option::kTransforms);
  ASSERT_TRUE(reply);
  EXPECT_EQ(EncodeBxReply(reply.value(), reply_option::kTransforms), kExample);
}

TEST(BxReply, EveryFlippedBitIsABadCrc) {
  for (std::size_t byte = 0; byte < kExample.size(); ++byte) {
    std::vector<std::uint8_t> corrupt = kExample;
    corrupt[byte] ^= 0x10;
    const Result<TrackingReply> reply = DecodeBxReply(corrupt);
    ASSERT_FALSE(reply) << byte;
    // Bytes 0-1 are the start sequence; flipping them makes it something else.
    if (byte >= 2) {
      EXPECT_EQ(reply.error().kind, DecodeError::Kind::kBadCrc) << byte;
    }
  }
}

TEST(BxReply, TruncatedAndOverlongFramesAreRejected) {
  for (std::size_t length = 0; length < kExample.size(); ++length) {
    const Result<TrackingReply> cut =
        DecodeBxReply(std::span(kExample).first(length), reply_option::kTransforms);
    ASSERT_FALSE(cut) << length;
    EXPECT_EQ(cut.error().kind, DecodeError::Kind::kTruncated) << length;
  }
  std::vector<std::uint8_t> longer = kExample;
  longer.push_back(0);
  EXPECT_EQ(DecodeBxReply(longer).error().kind, DecodeError::Kind::kMalformed);
}

// A frame whose CRCs are right but whose body disagrees with its own counts.
std::vector<std::uint8_t> Framed(const std::vector<std::uint8_t>& body) {
  std::vector<std::uint8_t> frame = {0xC4, 0xA5, static_cast<std::uint8_t>(body.size() & 0xFF),
                                     static_cast<std::uint8_t>(body.size() >> 8)};
  const std::uint16_t header_crc = Crc16(frame);
  frame.push_back(header_crc & 0xFF);
  frame.push_back(header_crc >> 8);
  frame.insert(frame.end(), body.begin(), body.end());
  const std::uint16_t body_crc = Crc16(body);
  frame.push_back(body_crc & 0xFF);
  frame.push_back(body_crc >> 8);
  return frame;
}

TEST(BxReply, CountsThatLieAreMalformed) {
  // Two handles announced, one (disabled) present, then the system status.
  Result<TrackingReply> r = DecodeBxReply(Framed({2, 1, 4, 0, 0}));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DecodeError::Kind::kMalformed);
  // A valid handle whose 40 bytes are missing.
  r = DecodeBxReply(Framed({1, 1, 1, 0, 0}));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DecodeError::Kind::kMalformed);
  // Bytes left after the system status.
  r = DecodeBxReply(Framed({1, 1, 4, 0, 0, 0}));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DecodeError::Kind::kMalformed);
  // An unknown handle status.
  r = DecodeBxReply(Framed({1, 1, 3, 0, 0}));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("unknown status"), std::string::npos);
  // And the well-formed version of the same: one disabled handle.
  r = DecodeBxReply(Framed({1, 1, 4, 0, 0}));
  ASSERT_TRUE(r) << r.error().message;
  EXPECT_EQ(r->handles[0].status, HandleStatus::kDisabled);
}

TEST(BxReply, NonFiniteOrNonUnitPoseIsMalformed) {
  TrackingReply reply;
  reply.handles.push_back(ValidRecord(1, Rigid3::Identity(), 0.1, 0x31, 5));
  reply.handles[0].ndi_pose[0] = 0.5;  // |q| = 0.5
  Result<TrackingReply> r = DecodeBxReply(EncodeBxReply(reply));
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DecodeError::Kind::kMalformed);
  reply.handles[0].ndi_pose[0] = 1;
  reply.handles[0].ndi_pose[5] = std::numeric_limits<double>::quiet_NaN();
  r = DecodeBxReply(EncodeBxReply(reply));
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().message.find("not finite"), std::string::npos);
}

TEST(BxReply, AsciiErrorReplyIsADeviceError) {
  const std::string text = "ERROR0C4E42\r";
  const std::vector<std::uint8_t> bytes(text.begin(), text.end());
  const Result<TrackingReply> r = DecodeBxReply(bytes);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.error().kind, DecodeError::Kind::kDeviceError);
  EXPECT_EQ(r.error().device_code, 0x0C);
}

TEST(BxReply, MissingRecordsAndStraysRoundTrip) {
  TrackingReply reply;
  reply.handles.push_back(MissingRecord(0x0A, 0x71, 1234));
  reply.handles.push_back(DisabledRecord(0x0B));
  for (int i = 0; i < 9; ++i) {
    reply.strays.push_back({i % 4 == 0, Eigen::Vector3d(i, -2.5 * i, -1000 - i)});
  }
  const std::vector<std::uint8_t> bytes = EncodeBxReply(reply, 0x1801);
  // 1 + (2 + 8) + 2 + (1 + 2 + 9 x 12) + 2
  EXPECT_EQ(bytes.size(), 6u + 1 + 10 + 2 + 111 + 2 + 2);
  const Result<TrackingReply> decoded = DecodeBxReply(bytes, 0x1801);
  ASSERT_TRUE(decoded) << decoded.error().message;
  EXPECT_EQ(decoded->handles[0].status, HandleStatus::kMissing);
  EXPECT_EQ(decoded->handles[0].frame_number, 1234u);
  EXPECT_EQ(ToPoseStatus(decoded->handles[0]), PoseStatus::kOutOfVolume);
  EXPECT_EQ(decoded->handles[1].status, HandleStatus::kDisabled);
  ASSERT_EQ(decoded->strays.size(), 9u);
  for (int i = 0; i < 9; ++i) {
    EXPECT_EQ(decoded->strays[i].out_of_volume, i % 4 == 0) << i;
    EXPECT_EQ(*decoded->strays[i].position_mm, *reply.strays[i].position_mm) << i;
  }
  // Markers 1, 5 and 9 out of volume: bytes 0x11 0x01.
  EXPECT_EQ(bytes[6 + 1 + 10 + 2 + 1], 0x11);
  EXPECT_EQ(bytes[6 + 1 + 10 + 2 + 2], 0x01);
}

TEST(BxReply, RandomPosesRoundTripWithinFloatResolution) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> unit(-1, 1), mm(-3000, 3000), err(0, 2);
  TrackingReply reply;
  for (std::uint8_t handle = 1; handle <= 40; ++handle) {
    const Eigen::Quaterniond q =
        Eigen::Quaterniond(unit(rng), unit(rng), unit(rng), unit(rng)).normalized();
    Rigid3 pose = Rigid3::Identity();
    pose.linear() = q.toRotationMatrix();
    pose.translation() = Eigen::Vector3d(mm(rng), mm(rng), mm(rng));
    reply.handles.push_back(ValidRecord(handle, pose, err(rng), 0x31, 100u + handle));
  }
  const Result<TrackingReply> decoded = DecodeBxReply(EncodeBxReply(reply));
  ASSERT_TRUE(decoded) << decoded.error().message;
  for (std::size_t i = 0; i < reply.handles.size(); ++i) {
    const HandleRecord& a = reply.handles[i];
    const HandleRecord& b = decoded->handles[i];
    // float32: relative 6e-8, so <= 2e-4 mm at 3 m and <= 1e-7 per quaternion component.
    for (int k = 0; k < 4; ++k) EXPECT_NEAR(a.ndi_pose[k], b.ndi_pose[k], 1e-7);
    for (int k = 4; k < 7; ++k) EXPECT_NEAR(a.ndi_pose[k], b.ndi_pose[k], 2e-4);
    EXPECT_LT((a.tool_to_tracker.translation() - b.tool_to_tracker.translation()).norm(), 4e-4);
    EXPECT_LT(RotationAngleBetween(a.tool_to_tracker.linear(), b.tool_to_tracker.linear()), 1e-6);
    EXPECT_EQ(a.frame_number, b.frame_number);
  }
}

TEST(BxReply, EncoderRefusesWhatTheFormatCannotHold) {
  TrackingReply reply;
  for (int i = 0; i < 256; ++i) reply.handles.push_back(DisabledRecord(1));
  EXPECT_THROW(EncodeBxReply(reply), RefusedInput);
  TrackingReply stray;
  stray.strays.push_back({false, std::nullopt});
  EXPECT_THROW(EncodeBxReply(stray, 0x1001), RefusedInput);
}

}  // namespace
}  // namespace ostnav::ndi
