// Byte compatibility with Debian's libopenigtlink 1.11 (protocol v2), an independent
// implementation: what we encode it unpacks, CRC checked, to the same values; what it packs we
// decode to the same values and re-encode to the identical bytes.
#include "igtl/header.h"
#include "igtl/message.h"
#include "igtl/position_message.h"
#include "igtl/query_messages.h"
#include "igtl/status_message.h"
#include "igtl/string_message.h"
#include "igtl/tracking_data_message.h"
#include "igtl/transform_message.h"

#include <gtest/gtest.h>
#include <igtlMessageHeader.h>
#include <igtlPositionMessage.h>
#include <igtlStatusMessage.h>
#include <igtlStringMessage.h>
#include <igtlTrackingDataMessage.h>
#include <igtlTransformMessage.h>
#include <igtl_header.h>
#include <igtl_util.h>

#include <Eigen/Geometry>

#include <cstring>
#include <random>
#include <vector>

namespace ostnav::igtl {
namespace {

using Bytes = std::vector<std::uint8_t>;

constexpr std::uint32_t kSeconds = 1765590000;  // 2025-12-13
constexpr std::uint32_t kFraction = 0x9ABCDEF1;
constexpr std::uint64_t kTimestamp = (std::uint64_t{kSeconds} << 32) | kFraction;

// The library's packed bytes.
Bytes Packed(::igtl::MessageBase* message) {
  message->Pack();
  const auto* p = static_cast<const std::uint8_t*>(message->GetPackPointer());
  return Bytes(p, p + message->GetPackSize());
}

// "identical" or where two byte strings first differ, for readable failures.
std::string Compare(const Bytes& a, const Bytes& b) {
  if (a == b) return "identical";
  std::size_t i = 0;
  while (i < a.size() && i < b.size() && a[i] == b[i]) ++i;
  std::size_t j = std::max(i, kHeaderSize);
  while (j < a.size() && j < b.size() && a[j] == b[j]) ++j;
  return "sizes " + std::to_string(a.size()) + " and " + std::to_string(b.size()) +
         ", first difference at byte " + std::to_string(i) + ", in the body at byte " +
         std::to_string(j);
}

// libopenigtlink 1.11 leaves each TDATA element's reserved byte uninitialised (we send 0, as the
// protocol says): zero them in its packed bytes and fix its CRC, so the rest can be compared.
Bytes WithReservedBytesZeroed(Bytes tdata) {
  for (std::size_t at = IGTL_HEADER_SIZE + 21; at < tdata.size(); at += 70) tdata[at] = 0;
  const std::uint64_t crc =
      crc64(tdata.data() + IGTL_HEADER_SIZE, tdata.size() - IGTL_HEADER_SIZE, 0);
  for (int i = 0; i < 8; ++i)
    tdata[50 + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(crc >> (56 - 8 * i));
  return tdata;
}

// Unpacks our bytes into a library message of type T, with its CRC check. Fails the test if the
// library refuses the header or the body.
template <class T>
typename T::Pointer LibraryUnpack(const Bytes& bytes) {
  auto header = ::igtl::MessageHeader::New();
  header->InitPack();
  EXPECT_GE(bytes.size(), std::size_t{IGTL_HEADER_SIZE});
  std::memcpy(header->GetPackPointer(), bytes.data(), IGTL_HEADER_SIZE);
  EXPECT_TRUE(header->Unpack() & ::igtl::MessageHeader::UNPACK_HEADER);
  auto message = T::New();
  message->SetMessageHeader(header);
  message->AllocatePack();
  EXPECT_EQ(static_cast<std::size_t>(message->GetPackBodySize()), bytes.size() - IGTL_HEADER_SIZE);
  std::memcpy(message->GetPackBodyPointer(), bytes.data() + IGTL_HEADER_SIZE,
              bytes.size() - IGTL_HEADER_SIZE);
  const int unpacked = message->Unpack(1);
  // The library reports UNPACK_BODY only for a non-empty body.
  if (bytes.size() > IGTL_HEADER_SIZE) {
    EXPECT_TRUE(unpacked & ::igtl::MessageHeader::UNPACK_BODY)
        << "libopenigtlink refused the body (CRC or size)";
  }
  return message;
}

void ExpectLibraryHeader(::igtl::MessageBase* message, const char* type, const char* name) {
  EXPECT_STREQ(message->GetDeviceType(), type);
  EXPECT_STREQ(message->GetDeviceName(), name);
  unsigned int seconds = 0, fraction = 0;
  message->GetTimeStamp(&seconds, &fraction);
  EXPECT_EQ(seconds, kSeconds);
  EXPECT_EQ(fraction, kFraction);
}

Eigen::Matrix4d RandomRigid(std::mt19937& rng) {
  std::normal_distribution<double> normal(0, 1);
  std::uniform_real_distribution<double> mm(-500, 500);
  const Eigen::Quaterniond q =
      Eigen::Quaterniond(normal(rng), normal(rng), normal(rng), normal(rng)).normalized();
  Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
  m.topLeftCorner<3, 3>() = q.toRotationMatrix();
  m.topRightCorner<3, 1>() = Eigen::Vector3d(mm(rng), mm(rng), mm(rng));
  return m;
}

// Rounded as the wire rounds it, so exact comparisons make sense.
Eigen::Matrix4d ToFloat(const Eigen::Matrix4d& m) {
  return m.cast<float>().cast<double>();
}

TEST(Oracle, HeaderTimestampIsSecondsAndFractionAsTheLibraryPacksThem) {
  auto library = ::igtl::GetStatusMessage::New();
  library->SetDeviceName("Tracker");
  library->SetTimeStamp(kSeconds, kFraction);
  const Bytes bytes = Packed(library);
  ASSERT_EQ(bytes.size(), kHeaderSize);
  const Header header = DecodeHeader(bytes);
  EXPECT_EQ(header.version, kHeaderVersion1);
  EXPECT_EQ(header.type, "GET_STATUS");
  EXPECT_EQ(header.device_name, "Tracker");
  EXPECT_EQ(header.timestamp, kTimestamp);
  EXPECT_EQ(header.body_size, 0u);
  EXPECT_EQ(header.crc, 0u);  // CRC64 of an empty body
}

TEST(Oracle, TransformBothWaysOnRandomPoses) {
  std::mt19937 rng(1);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Matrix4d pose = RandomRigid(rng);
    // Ours -> library.
    const Bytes ours = Encode(MakeTransformMessage("StylusToTracker", pose, kTimestamp));
    auto unpacked = LibraryUnpack<::igtl::TransformMessage>(ours);
    ExpectLibraryHeader(unpacked, "TRANSFORM", "StylusToTracker");
    ::igtl::Matrix4x4 m;
    unpacked->GetMatrix(m);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        ASSERT_EQ(m[r][c], static_cast<float>(pose(r, c))) << "element " << r << "," << c;
      }
    }
    // Library -> ours, and back to identical bytes.
    auto library = ::igtl::TransformMessage::New();
    library->SetDeviceName("StylusToTracker");
    library->SetTimeStamp(kSeconds, kFraction);
    library->SetMatrix(m);
    const Bytes packed = Packed(library);
    const Message decoded = Decode(packed);
    EXPECT_EQ(decoded.timestamp, kTimestamp);
    EXPECT_EQ(ReadTransformMessage(decoded), ToFloat(pose));
    EXPECT_EQ(Encode(decoded), packed);
    EXPECT_EQ(Compare(ours, packed), "identical");
  }
}

TEST(Oracle, TransformWithTwentyCharacterNameHasNoTerminator) {
  const std::string name = "StylusTipToReferenc";  // 19
  for (const std::string& device : {name, name + "e"}) {
    const Bytes ours = Encode(MakeTransformMessage(device, Eigen::Matrix4d::Identity(), 0));
    auto unpacked = LibraryUnpack<::igtl::TransformMessage>(ours);
    EXPECT_EQ(std::string(unpacked->GetDeviceName()), device);
    auto library = ::igtl::TransformMessage::New();
    library->SetDeviceName(device.c_str());
    ::igtl::Matrix4x4 identity;
    ::igtl::IdentityMatrix(identity);
    library->SetMatrix(identity);
    EXPECT_EQ(Encode(Decode(Packed(library))), Packed(library));
    EXPECT_EQ(Decode(Packed(library)).device_name, device);
  }
}

TEST(Oracle, PositionBothWays) {
  std::mt19937 rng(2);
  for (int trial = 0; trial < 50; ++trial) {
    const Position position = PositionFromRigid(Rigid3(RandomRigid(rng)));
    const Bytes ours = Encode(MakePositionMessage("Probe", position, kTimestamp));
    auto unpacked = LibraryUnpack<::igtl::PositionMessage>(ours);
    ExpectLibraryHeader(unpacked, "POSITION", "Probe");
    float p[3], q[4];
    unpacked->GetPosition(p);
    unpacked->GetQuaternion(q);
    for (int i = 0; i < 3; ++i) ASSERT_EQ(p[i], position.position_mm[i]);
    for (int i = 0; i < 4; ++i) ASSERT_EQ(q[i], position.quaternion_xyzw[i]);

    auto library = ::igtl::PositionMessage::New();
    library->SetDeviceName("Probe");
    library->SetTimeStamp(kSeconds, kFraction);
    library->SetPackType(::igtl::PositionMessage::ALL);
    library->SetPosition(p);
    library->SetQuaternion(q);
    const Bytes packed = Packed(library);
    EXPECT_EQ(ReadPositionMessage(Decode(packed)), position);
    EXPECT_EQ(Compare(Encode(Decode(packed)), packed), "identical");
  }
}

TEST(Oracle, StatusBothWays) {
  const Status status{StatusCode::kNotReady, -1234567890123LL, "TrackerWarmingUp",
                      "Polaris is warming up (3 min left)"};
  const Bytes ours = Encode(MakeStatusMessage("Polaris", status, kTimestamp));
  auto unpacked = LibraryUnpack<::igtl::StatusMessage>(ours);
  ExpectLibraryHeader(unpacked, "STATUS", "Polaris");
  EXPECT_EQ(unpacked->GetCode(), ::igtl::StatusMessage::STATUS_NOT_READY);
  EXPECT_EQ(unpacked->GetSubCode(), -1234567890123LL);
  EXPECT_STREQ(unpacked->GetErrorName(), "TrackerWarmingUp");
  EXPECT_STREQ(unpacked->GetStatusString(), "Polaris is warming up (3 min left)");

  auto library = ::igtl::StatusMessage::New();
  library->SetDeviceName("Polaris");
  library->SetTimeStamp(kSeconds, kFraction);
  library->SetCode(::igtl::StatusMessage::STATUS_NOT_READY);
  library->SetSubCode(-1234567890123LL);
  library->SetErrorName("TrackerWarmingUp");
  library->SetStatusString("Polaris is warming up (3 min left)");
  const Bytes packed = Packed(library);
  EXPECT_EQ(ReadStatusMessage(Decode(packed)), status);
  EXPECT_EQ(Compare(Encode(Decode(packed)), packed), "identical");
  EXPECT_EQ(Compare(ours, packed), "identical");
}

TEST(Oracle, StatusCodesMatchTheLibrarysNumbers) {
  EXPECT_EQ(static_cast<int>(StatusCode::kInvalid), ::igtl::StatusMessage::STATUS_INVALID);
  EXPECT_EQ(static_cast<int>(StatusCode::kOk), ::igtl::StatusMessage::STATUS_OK);
  EXPECT_EQ(static_cast<int>(StatusCode::kChecksumError),
            ::igtl::StatusMessage::STATUS_CHECKSUM_ERROR);
  EXPECT_EQ(static_cast<int>(StatusCode::kHardwareFailure),
            ::igtl::StatusMessage::STATUS_HARDWARE_FAILURE);
  EXPECT_EQ(static_cast<int>(StatusCode::kShuttingDown), ::igtl::StatusMessage::STATUS_SHUT_DOWN);
}

TEST(Oracle, StringBothWays) {
  for (const std::string& text :
       {std::string(), std::string("Hello, Slicer"), std::string(65535, 'x')}) {
    const Bytes ours = Encode(MakeStringMessage("Console", {kEncodingUsAscii, text}, kTimestamp));
    auto unpacked = LibraryUnpack<::igtl::StringMessage>(ours);
    ExpectLibraryHeader(unpacked, "STRING", "Console");
    EXPECT_EQ(unpacked->GetEncoding(), kEncodingUsAscii);
    EXPECT_EQ(std::string(unpacked->GetString()), text);

    auto library = ::igtl::StringMessage::New();
    library->SetDeviceName("Console");
    library->SetTimeStamp(kSeconds, kFraction);
    library->SetString(text.c_str());
    const Bytes packed = Packed(library);
    EXPECT_EQ(ReadStringMessage(Decode(packed)), (Text{kEncodingUsAscii, text}));
    EXPECT_EQ(Compare(Encode(Decode(packed)), packed), "identical");
  }
}

TEST(Oracle, TrackingDataBothWays) {
  std::mt19937 rng(3);
  std::vector<TrackingDataElement> elements;
  for (const char* name : {"Stylus", "Reference", "HMDToTrackerSeenByA"}) {
    elements.push_back({name, TrackingElementType::k6D, ToFloat(RandomRigid(rng))});
  }
  elements[1].type = TrackingElementType::kTracker;
  const Bytes ours = Encode(MakeTrackingDataMessage("TDATA_3Elem", elements, kTimestamp));
  auto unpacked = LibraryUnpack<::igtl::TrackingDataMessage>(ours);
  ExpectLibraryHeader(unpacked, "TDATA", "TDATA_3Elem");
  ASSERT_EQ(unpacked->GetNumberOfTrackingDataElements(), 3);

  auto library = ::igtl::TrackingDataMessage::New();
  library->SetDeviceName("TDATA_3Elem");
  library->SetTimeStamp(kSeconds, kFraction);
  for (int i = 0; i < 3; ++i) {
    ::igtl::TrackingDataElement::Pointer element;
    unpacked->GetTrackingDataElement(i, element);
    EXPECT_STREQ(element->GetName(), elements[static_cast<std::size_t>(i)].name.c_str());
    EXPECT_EQ(element->GetType(), static_cast<int>(elements[static_cast<std::size_t>(i)].type));
    ::igtl::Matrix4x4 m;
    element->GetMatrix(m);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) {
        EXPECT_EQ(m[r][c], elements[static_cast<std::size_t>(i)].tool_to_reference(r, c));
      }
    }
    auto copy = ::igtl::TrackingDataElement::New();
    copy->SetName(element->GetName());
    copy->SetType(element->GetType());
    copy->SetMatrix(m);
    library->AddTrackingDataElement(copy);
  }
  const Bytes packed = WithReservedBytesZeroed(Packed(library));
  EXPECT_EQ(ReadTrackingDataMessage(Decode(Packed(library))), elements);
  EXPECT_EQ(ReadTrackingDataMessage(Decode(packed)), elements);
  EXPECT_EQ(Compare(Encode(Decode(packed)), packed), "identical");
  EXPECT_EQ(Compare(ours, packed), "identical");
}

TEST(Oracle, TrackingDataTwentyByteNamePacksAsTheLibraryPacksIt) {
  // A name that fills char[20] has no terminator. The library packs it so, byte for byte like
  // us, but its own unpacking returns an empty name for it (a 1.11 quirk): we read it back.
  const std::string name = "HMDToTrackerSeenByA_";
  ASSERT_EQ(name.size(), 20u);
  auto library = ::igtl::TrackingDataMessage::New();
  library->SetDeviceName("TDATA_1Elem");
  library->SetTimeStamp(kSeconds, kFraction);  // 1.11 leaves it uninitialised otherwise
  auto element = ::igtl::TrackingDataElement::New();
  element->SetName(name.c_str());
  element->SetType(::igtl::TrackingDataElement::TYPE_6D);
  library->AddTrackingDataElement(element);
  const Bytes packed = WithReservedBytesZeroed(Packed(library));
  const std::vector<TrackingDataElement> ours = {{name, TrackingElementType::k6D}};
  EXPECT_EQ(Compare(Encode(MakeTrackingDataMessage("TDATA_1Elem", ours, kTimestamp)), packed),
            "identical");
  EXPECT_EQ(ReadTrackingDataMessage(Decode(packed)), ours);
}

TEST(Oracle, TrackingDataControlMessagesBothWays) {
  const StartTrackingData start{50, "Reference"};
  auto unpacked_start = LibraryUnpack<::igtl::StartTrackingDataMessage>(
      Encode(MakeStartTrackingDataMessage("Tracker", start, kTimestamp)));
  ExpectLibraryHeader(unpacked_start, "STT_TDATA", "Tracker");
  EXPECT_EQ(unpacked_start->GetResolution(), 50);
  EXPECT_STREQ(unpacked_start->GetCoordinateName(), "Reference");
  auto library_start = ::igtl::StartTrackingDataMessage::New();
  library_start->SetDeviceName("Tracker");
  library_start->SetResolution(50);
  library_start->SetCoordinateName("Reference");
  const Bytes packed_start = Packed(library_start);
  EXPECT_EQ(ReadStartTrackingDataMessage(Decode(packed_start)), start);
  EXPECT_EQ(Compare(Encode(Decode(packed_start)), packed_start), "identical");

  auto unpacked_rts = LibraryUnpack<::igtl::RTSTrackingDataMessage>(
      Encode(MakeRtsTrackingDataMessage("Tracker", kRtsError, kTimestamp)));
  EXPECT_EQ(unpacked_rts->GetStatus(), kRtsError);
  auto library_rts = ::igtl::RTSTrackingDataMessage::New();
  library_rts->SetDeviceName("Tracker");
  library_rts->SetStatus(kRtsSuccess);
  const Bytes packed_rts = Packed(library_rts);
  EXPECT_EQ(ReadRtsTrackingDataMessage(Decode(packed_rts)), kRtsSuccess);
  EXPECT_EQ(Compare(Encode(Decode(packed_rts)), packed_rts), "identical");

  auto library_stop = ::igtl::StopTrackingDataMessage::New();
  library_stop->SetDeviceName("Tracker");
  library_stop->SetTimeStamp(kSeconds, kFraction);
  const Bytes packed_stop = Packed(library_stop);
  EXPECT_NO_THROW(ReadStopTrackingDataMessage(Decode(packed_stop)));
  EXPECT_EQ(Encode(MakeStopTrackingDataMessage("Tracker", kTimestamp)), packed_stop);
}

TEST(Oracle, GetRequestsAreIdenticalToTheLibrarys) {
  auto get_status = ::igtl::GetStatusMessage::New();
  get_status->SetDeviceName("Polaris");
  get_status->SetTimeStamp(kSeconds, kFraction);
  EXPECT_EQ(Encode(MakeQueryMessage(kGetStatusType, "Polaris", kTimestamp)), Packed(get_status));
  LibraryUnpack<::igtl::GetStatusMessage>(Encode(MakeQueryMessage(kGetStatusType, "Polaris")));

  auto get_transform = ::igtl::GetTransformMessage::New();
  get_transform->SetDeviceName("StylusToTracker");
  get_transform->SetTimeStamp(kSeconds, kFraction);
  EXPECT_EQ(Encode(MakeQueryMessage(kGetTransformType, "StylusToTracker", kTimestamp)),
            Packed(get_transform));
}

TEST(Oracle, LibraryRefusesOurMessageWithACorruptedBody) {
  // The oracle checks CRCs for real: one flipped bit in our body and it refuses the message.
  Bytes bytes = Encode(MakeTransformMessage("StylusToTracker", Eigen::Matrix4d::Identity(), 0));
  bytes[kHeaderSize + 5] ^= 0x10;
  auto header = ::igtl::MessageHeader::New();
  header->InitPack();
  std::memcpy(header->GetPackPointer(), bytes.data(), IGTL_HEADER_SIZE);
  header->Unpack();
  auto message = ::igtl::TransformMessage::New();
  message->SetMessageHeader(header);
  message->AllocatePack();
  std::memcpy(message->GetPackBodyPointer(), bytes.data() + IGTL_HEADER_SIZE, 48);
  EXPECT_FALSE(message->Unpack(1) & ::igtl::MessageHeader::UNPACK_BODY);
  EXPECT_THROW(Decode(bytes), CrcMismatch);
}

TEST(Oracle, VersionOneOnlyReaderSkipsAVersionTwoMessageByItsBodySize) {
  // A v3 TRANSFORM with metadata, then a v1 STATUS. libopenigtlink 1.11's MessageHeader refuses
  // header version 2 outright, so the v1-only reader here is the library's raw header struct
  // and byte-order conversion: BODY_SIZE lets it step over the first message, and the library
  // then reads the second.
  Message v3 = MakeTransformMessage("StylusTipToReference", Eigen::Matrix4d::Identity(), kTimestamp,
                                    kHeaderVersion2);
  v3.metadata.Set("TransformStatus", "OK");
  v3.metadata.Set("TransformValid", "true");
  v3.message_id = 42;
  Bytes stream = Encode(v3);
  const std::size_t first_size = stream.size();
  AppendEncoded(MakeStatusMessage("Polaris", {StatusCode::kOk, 0, "", "ready"}, kTimestamp),
                stream);

  igtl_header raw;
  std::memcpy(&raw, stream.data(), IGTL_HEADER_SIZE);
  igtl_header_convert_byte_order(&raw);
  // Copies: the packed struct's fields are not aligned for references.
  const std::uint16_t version = raw.version;
  const std::size_t body_size = static_cast<std::size_t>(raw.body_size);
  const std::uint64_t crc = raw.crc;
  EXPECT_EQ(version, 2);
  EXPECT_EQ(std::string(raw.name, 9), "TRANSFORM");
  EXPECT_EQ(IGTL_HEADER_SIZE + body_size, first_size);
  // The header's CRC covers the whole v3 body (extended header, content and metadata).
  EXPECT_EQ(crc, crc64(stream.data() + IGTL_HEADER_SIZE, body_size, 0));

  const Bytes second(stream.begin() + static_cast<std::ptrdiff_t>(first_size), stream.end());
  auto status = LibraryUnpack<::igtl::StatusMessage>(second);
  EXPECT_STREQ(status->GetStatusString(), "ready");
}

}  // namespace
}  // namespace ostnav::igtl
