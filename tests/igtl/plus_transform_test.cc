// The TRANSFORM PlusServer sends: cut DEVICE_NAME, full name and status in v3 metadata.
#include "igtl/plus_transform.h"

#include "igtl/transform_message.h"

#include <gtest/gtest.h>

namespace ostnav::igtl {
namespace {

const std::string kLongName = "StylusTipToReferenceCalibrated";  // 30 characters

TEST(PlusTransform, VersionTwoCarriesFullNameStatusAndValidity) {
  const Rigid3 pose = FromRotationVector(Eigen::Vector3d(0, 0, 0.5), {1, 2, 3});
  const Message message =
      MakePlusTransformMessage(kLongName, pose, PoseStatus::kOk, 1234, kHeaderVersion2);
  EXPECT_EQ(message.type, "TRANSFORM");
  EXPECT_EQ(message.device_name, "StylusTipToReference");  // the first 20 characters
  EXPECT_EQ(message.timestamp, 1234u);
  ASSERT_EQ(message.metadata.size(), 3u);
  EXPECT_EQ(message.metadata.Find("IGTL_DEVICE_NAME")->value, kLongName);
  EXPECT_EQ(message.metadata.Find("TransformStatus")->value, "OK");
  EXPECT_EQ(message.metadata.Find("TransformValid")->value, "true");
  for (const MetadataEntry& entry : message.metadata.entries()) {
    EXPECT_EQ(entry.encoding, kEncodingUsAscii);
  }

  const ReceivedTransform received = ReadPlusTransformMessage(Decode(Encode(message)));
  EXPECT_EQ(received.name, kLongName);
  EXPECT_EQ(received.status, PoseStatus::kOk);
  EXPECT_EQ(received.timestamp, 1234u);
  EXPECT_TRUE(received.from_to_to.isApprox(pose.matrix(), 1e-6));
}

TEST(PlusTransform, NotOkStatusIsNotValid) {
  for (const PoseStatus status : {PoseStatus::kMissing, PoseStatus::kOutOfVolume,
                                  PoseStatus::kPartiallyOutOfVolume, PoseStatus::kInvalid}) {
    const Message message = MakePlusTransformMessage("ProbeToReference", Rigid3::Identity(), status,
                                                     0, kHeaderVersion2);
    EXPECT_EQ(message.device_name, "ProbeToReference");
    EXPECT_EQ(message.metadata.Find("TransformStatus")->value, ToString(status));
    EXPECT_EQ(message.metadata.Find("TransformValid")->value, "false");
    EXPECT_EQ(ReadPlusTransformMessage(Decode(Encode(message))).status, status);
  }
}

TEST(PlusTransform, VersionOneIsThePlainTransform) {
  const Message message =
      MakePlusTransformMessage(kLongName, Rigid3::Identity(), PoseStatus::kOk, 5, kHeaderVersion1);
  EXPECT_EQ(message.header_version, kHeaderVersion1);
  EXPECT_TRUE(message.metadata.empty());
  EXPECT_EQ(Encode(message),
            Encode(MakeTransformMessage("StylusTipToReference", Eigen::Matrix4d::Identity(), 5)));
  const ReceivedTransform received = ReadPlusTransformMessage(Decode(Encode(message)));
  EXPECT_EQ(received.name, "StylusTipToReference");
  EXPECT_EQ(received.status, PoseStatus::kOk);
}

TEST(PlusTransform, ReadsPlusStatusNamesAndRefusesContradictions) {
  Message message = MakePlusTransformMessage("ToolToTracker", Rigid3::Identity(), PoseStatus::kOk,
                                             0, kHeaderVersion2);
  message.metadata.Set("TransformStatus", "OUT_OF_VIEW");  // PLUS's name for not seen
  message.metadata.Set("TransformValid", "false");
  EXPECT_EQ(ReadPlusTransformMessage(message).status, PoseStatus::kMissing);

  message.metadata.Set("TransformValid", "true");
  EXPECT_THROW(ReadPlusTransformMessage(message), ProtocolError);
  message.metadata.Set("TransformStatus", "SOMETIMES");
  EXPECT_THROW(ReadPlusTransformMessage(message), ProtocolError);

  Message only_valid = MakeTransformMessage("T", Eigen::Matrix4d::Identity(), 0, kHeaderVersion2);
  only_valid.metadata.Set("TransformValid", "false");
  EXPECT_EQ(ReadPlusTransformMessage(only_valid).status, PoseStatus::kInvalid);
  only_valid.metadata.Set("TransformValid", "yes");
  EXPECT_THROW(ReadPlusTransformMessage(only_valid), ProtocolError);
}

TEST(PlusTransform, EmptyNameIsRefused) {
  EXPECT_THROW(
      MakePlusTransformMessage("", Rigid3::Identity(), PoseStatus::kOk, 0, kHeaderVersion2),
      ProtocolError);
}

}  // namespace
}  // namespace ostnav::igtl
