// Typed message contents: values round-trip, and each reader refuses what does not fit its
// layout with the message named in the error.
#include "igtl/command_message.h"
#include "igtl/position_message.h"
#include "igtl/query_messages.h"
#include "igtl/status_message.h"
#include "igtl/string_message.h"
#include "igtl/tracking_data_message.h"
#include "igtl/transform_message.h"

#include <gtest/gtest.h>

#include <random>

#include <cmath>
#include <limits>
#include <string>

namespace ostnav::igtl {
namespace {

template <class F>
std::string ErrorOf(F f) {
  try {
    f();
  } catch (const ProtocolError& e) {
    return e.what();
  }
  return "(no error)";
}

#define EXPECT_ERROR_CONTAINS(statement, text)                         \
  EXPECT_NE(ErrorOf([&] { statement; }).find(text), std::string::npos) \
      << ErrorOf([&] { statement; })

TEST(TransformMessage, ContentIsRotationColumnsThenTranslation) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() << 1, 2, 3, 4, 5, 6, 7, 8, 9;  // not a rotation: Slicer may send one
  m.topRightCorner<3, 1>() << 10, 11, 12;
  const Message message = MakeTransformMessage("Scaled", m);
  ASSERT_EQ(message.content.size(), kTransformContentSize);
  ByteReader r(message.content, "test");
  const float expected[12] = {1, 4, 7, 2, 5, 8, 3, 6, 9, 10, 11, 12};
  for (const float e : expected) EXPECT_EQ(r.F32("value"), e);
  EXPECT_EQ(ReadTransformMessage(Decode(Encode(message))), m);
  EXPECT_ERROR_CONTAINS(ReadRigidTransformMessage(message), "TRANSFORM 'Scaled' is not a rigid");
}

TEST(TransformMessage, RigidRoundTripWithinFloatRounding) {
  const Rigid3 pose = FromRotationVector(Eigen::Vector3d(0.3, -1.2, 0.4), {100.5, -20, 1500});
  const Rigid3 back =
      ReadRigidTransformMessage(Decode(Encode(MakeTransformMessage("T", pose.matrix()))));
  // float32 has a 2^-24 relative step: 1500 mm -> 9e-5 mm, rotation entries -> 6e-8.
  EXPECT_LT((back.translation() - pose.translation()).norm(), 2e-4);
  EXPECT_LT(RotationAngleBetween(back.linear(), pose.linear()), 1e-6);
}

TEST(TransformMessage, RefusesNonFiniteNumbersAndWrongSizes) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(1, 3) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_ERROR_CONTAINS(MakeTransformMessage("Bad", m), "not finite");
  Eigen::Matrix4d projective = Eigen::Matrix4d::Identity();
  projective(3, 0) = 0.1;
  EXPECT_ERROR_CONTAINS(MakeTransformMessage("Bad", projective), "last row");

  Message message = MakeTransformMessage("Short", Eigen::Matrix4d::Identity());
  message.content.pop_back();
  EXPECT_ERROR_CONTAINS(ReadTransformMessage(message),
                        "TRANSFORM 'Short': content of 47 bytes, expected 48");
  message = MakeTransformMessage("Inf", Eigen::Matrix4d::Identity());
  message.content[40] = 0x7F, message.content[41] = 0x80, message.content[42] = 0,
  message.content[43] = 0;  // TY = +inf
  EXPECT_ERROR_CONTAINS(ReadTransformMessage(message), "element (1, 3) is not finite");
  EXPECT_ERROR_CONTAINS(ReadTransformMessage(MakeMessage("POSITION", "x")),
                        "is not a TRANSFORM message");
}

TEST(PositionMessage, RoundTripsAndMatchesTheRigidTransform) {
  const Rigid3 pose = FromRotationVector(Eigen::Vector3d(-0.7, 0.1, 2.0), {1, 2, 3});
  const Position position = PositionFromRigid(pose);
  EXPECT_EQ(ReadPositionMessage(Decode(Encode(MakePositionMessage("P", position)))), position);
  const Rigid3 back = RigidFromPosition(position);
  EXPECT_LT(RotationAngleBetween(back.linear(), pose.linear()), 1e-6);
  EXPECT_LT((back.translation() - pose.translation()).norm(), 1e-6);
  // Scalar last on the wire: the identity is (0, 0, 0, 1).
  const Position identity = PositionFromRigid(Rigid3::Identity());
  EXPECT_EQ(identity.quaternion_xyzw, (std::array<float, 4>{0, 0, 0, 1}));
}

TEST(PositionMessage, RefusesShortFormsAndNonUnitQuaternions) {
  Message message = MakePositionMessage("P", {});
  message.content.resize(12);
  EXPECT_ERROR_CONTAINS(ReadPositionMessage(message), "12-byte POSITION");
  EXPECT_ERROR_CONTAINS(RigidFromPosition({{0, 0, 0}, {0, 0, 0, 2}}), "not a rigid transform");
}

TEST(TrackingData, ElementsRoundTripAndBadOnesAreRefused) {
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m(0, 3) = 4;
  const std::vector<TrackingDataElement> elements = {{"Stylus", TrackingElementType::k6D, m},
                                                     {"Needle", TrackingElementType::k5D, m}};
  const Message message = MakeTrackingDataMessage("TDATA_2Elem", elements);
  EXPECT_EQ(message.content.size(), 140u);
  EXPECT_EQ(ReadTrackingDataMessage(Decode(Encode(message))), elements);
  EXPECT_TRUE(ReadTrackingDataMessage(MakeTrackingDataMessage("TDATA_0Elem", {})).empty());

  Message bad = message;
  bad.content.pop_back();
  EXPECT_ERROR_CONTAINS(ReadTrackingDataMessage(bad), "not a whole number of 70-byte elements");
  bad = message;
  bad.content[70 + 20] = 9;  // type of the second element
  EXPECT_ERROR_CONTAINS(ReadTrackingDataMessage(bad), "element 'Needle': type 9 is not 1 to 4");
  EXPECT_ERROR_CONTAINS(
      MakeTrackingDataMessage("T", {{std::string(21, 'n'), TrackingElementType::k6D, m}}),
      "longer than 20 bytes");
}

TEST(TrackingData, ControlMessages) {
  const Message start = MakeStartTrackingDataMessage("Tracker", {25, "Reference"});
  EXPECT_EQ(start.content.size(), kStartTrackingDataContentSize);
  EXPECT_EQ(ReadStartTrackingDataMessage(Decode(Encode(start))),
            (StartTrackingData{25, "Reference"}));
  EXPECT_ERROR_CONTAINS(MakeStartTrackingDataMessage("T", {0, std::string(33, 'c')}),
                        "coordinate name");
  EXPECT_NO_THROW(ReadStopTrackingDataMessage(MakeStopTrackingDataMessage("Tracker")));
  EXPECT_EQ(ReadRtsTrackingDataMessage(MakeRtsTrackingDataMessage("Tracker", kRtsError)),
            kRtsError);
  Message stop = MakeStopTrackingDataMessage("Tracker");
  stop.content.push_back(0);
  EXPECT_ERROR_CONTAINS(ReadStopTrackingDataMessage(stop), "content of 1 bytes, expected 0");
}

TEST(StatusMessage, RoundTripAndNames) {
  const Status status{StatusCode::kHardwareFailure, 42, "Overheat", "Tracker at 60 C"};
  const Message message = MakeStatusMessage("Polaris", status);
  EXPECT_EQ(message.content.size(), kStatusFixedSize + status.text.size() + 1);
  EXPECT_EQ(message.content.back(), 0);
  EXPECT_EQ(ReadStatusMessage(Decode(Encode(message))), status);
  EXPECT_EQ(ToString(StatusCode::kOk), "OK");
  EXPECT_EQ(ToString(StatusCode::kShuttingDown), "SHUTTING_DOWN");
  EXPECT_EQ(ToString(static_cast<StatusCode>(77)), "UNKNOWN_CODE");
}

TEST(StatusMessage, TextWithoutTerminatorIsReadAndBadFieldsAreRefused) {
  Message message = MakeStatusMessage("Polaris", {StatusCode::kOk, 0, "", "ready"});
  message.content.pop_back();  // a sender that leaves the zero out
  EXPECT_EQ(ReadStatusMessage(message).text, "ready");
  message.content.resize(29);
  EXPECT_ERROR_CONTAINS(ReadStatusMessage(message), "ERROR_NAME needs 20 bytes at offset 10");
  EXPECT_ERROR_CONTAINS(MakeStatusMessage("P", {StatusCode::kOk, 0, std::string(21, 'e'), ""}),
                        "error name");
  EXPECT_ERROR_CONTAINS(MakeStatusMessage("P", {StatusCode::kOk, 0, "", std::string("a\0b", 3)}),
                        "zero byte");
}

TEST(StringMessage, LengthAndEncodingAreChecked) {
  const Text text{kEncodingUtf8, "\xE2\x86\x92 target"};
  EXPECT_EQ(ReadStringMessage(Decode(Encode(MakeStringMessage("Console", text)))), text);
  EXPECT_ERROR_CONTAINS(MakeStringMessage("C", {kEncodingUsAscii, std::string(65536, 'a')}),
                        "over 65535");
  EXPECT_ERROR_CONTAINS(MakeStringMessage("C", {kEncodingUsAscii, "\xE2\x86\x92"}), "not US-ASCII");
  Message message = MakeStringMessage("Console", {kEncodingUsAscii, "hello"});
  message.content.push_back('!');
  EXPECT_ERROR_CONTAINS(ReadStringMessage(message), "LENGTH 5 but 6 bytes of text follow");
}

TEST(CommandMessage, RoundTripLayoutAndReply) {
  const Command command{7, "GetCapability", kEncodingUsAscii, "<Command Name=\"GetCapability\" />"};
  const Message message = MakeCommandMessage("Client", command);
  EXPECT_EQ(message.header_version, kHeaderVersion2);
  ASSERT_EQ(message.content.size(), kCommandFixedSize + command.text.size());
  EXPECT_EQ(message.content[3], 7);
  EXPECT_EQ(message.content[4], 'G');
  EXPECT_EQ(message.content[4 + 13], 0);
  EXPECT_EQ(message.content[133], kEncodingUsAscii);
  EXPECT_EQ(message.content[137], command.text.size());
  EXPECT_EQ(ReadCommandMessage(Decode(Encode(message))), command);
  const Message reply = MakeCommandReplyMessage("Server", {7, "GetCapability", 3, "<ok/>"});
  EXPECT_EQ(reply.type, "RTS_COMMAND");
  EXPECT_EQ(ReadCommandReplyMessage(reply).text, "<ok/>");
  EXPECT_ERROR_CONTAINS(ReadCommandMessage(reply), "is not a COMMAND message");
}

TEST(CommandMessage, BadFieldsAreRefused) {
  EXPECT_ERROR_CONTAINS(MakeCommandMessage("C", {1, std::string(129, 'n'), 3, ""}),
                        "longer than 128");
  Message message = MakeCommandMessage("C", {1, "Start", 3, "<x/>"});
  message.content.pop_back();
  EXPECT_ERROR_CONTAINS(ReadCommandMessage(message), "LENGTH 4 but 3 bytes");
  message.content.resize(100);
  EXPECT_ERROR_CONTAINS(ReadCommandMessage(message), "COMMAND_NAME needs 128 bytes");
}

TEST(QueryMessages, EmptyBodiesOnly) {
  for (const std::string_view type : kEmptyQueryTypes) {
    const Message message = MakeQueryMessage(type, "x");
    EXPECT_TRUE(message.content.empty());
    EXPECT_NO_THROW(CheckQueryMessage(Decode(Encode(message))));
  }
  EXPECT_ERROR_CONTAINS(MakeQueryMessage("GET_BIND", "x"), "not a GET_ request");
  Message message = MakeQueryMessage("GET_STATUS", "x");
  message.content.push_back(1);
  EXPECT_ERROR_CONTAINS(CheckQueryMessage(message), "content of 1 bytes, expected 0");
}

TEST(TypedReaders, RandomContentIsReadOrRefusedWithAProtocolError) {
  // Every reader on random bytes of every small size: a value or a ProtocolError, nothing else
  // (no other exception, no read outside the content; run under -DOSTNAV_SANITIZE=address).
  std::mt19937 rng(21);
  int read = 0, refused = 0;
  const auto attempt = [&](auto reader) {
    try {
      reader();
      ++read;
    } catch (const ProtocolError&) {
      ++refused;
    }
  };
  for (int trial = 0; trial < 3000; ++trial) {
    Message message;
    message.device_name = "Fuzz";
    message.content.resize(static_cast<std::size_t>(trial % 180));
    for (auto& b : message.content) b = static_cast<std::uint8_t>(rng());
    // Half the time make the length fields plausible, to get past the first checks.
    if (trial % 2 == 0 && message.content.size() >= 4) {
      message.content[2] = 0;
      message.content[3] = static_cast<std::uint8_t>(message.content.size() - 4);
    }
    const auto as = [&](std::string_view type) {
      message.type = type;
      return message;
    };
    attempt([&] { ReadTransformMessage(as(kTransformType)); });
    attempt([&] { ReadPositionMessage(as(kPositionType)); });
    attempt([&] { ReadTrackingDataMessage(as(kTrackingDataType)); });
    attempt([&] { ReadStartTrackingDataMessage(as(kStartTrackingDataType)); });
    attempt([&] { ReadRtsTrackingDataMessage(as(kRtsTrackingDataType)); });
    attempt([&] { ReadStatusMessage(as(kStatusType)); });
    attempt([&] { ReadStringMessage(as(kStringType)); });
    attempt([&] { ReadCommandMessage(as(kCommandType)); });
  }
  EXPECT_GT(read, 0);
  EXPECT_GT(refused, 0);
}

}  // namespace
}  // namespace ostnav::igtl
