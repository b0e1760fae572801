// The COMMAND dispatcher: the control secret (right, missing, wrong, none configured), the XML
// replies, recording through commands, registrations written as versions, reloading, and bad
// requests answered (never thrown).
#include "server/commands/command_handler.h"

#include "core/clock.h"
#include "core/logging.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "core/transform_repository.h"
#include "server/calibration_store.h"
#include "server/frame_bus.h"
#include "server/recording/recorder.h"
#include "tests/server/igtl_server_test_support.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace ostnav::server {
namespace {

namespace fs = std::filesystem;

const std::string kSecret = "s3cret-for-tests";

class CommandHandlerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_commands_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
    repository_.DeclareLive("ReferenceToTracker", 1.0);
    RecordingConfig recording;
    recording.folder = dir_ / "recordings";
    recorder_ = std::make_unique<Recorder>(
        bus_, recording, std::vector<TransformName>{TransformName::Parse("ReferenceToTracker")});
    store_ = std::make_unique<CalibrationStore>(repository_, std::vector<fs::path>{},
                                                dir_ / "calibrations");
  }
  void TearDown() override {
    handler_.reset();
    recorder_.reset();
    fs::remove_all(dir_);
  }

  void MakeHandler(std::optional<std::string> secret) {
    CommandHandlerOptions options;
    options.control_secret = std::move(secret);
    options.status = [] { return std::string("ndi: tracking, 1234 frames"); };
    options.captures_folder = dir_ / "captures";
    handler_ =
        std::make_unique<CommandHandler>(bus_, repository_, recorder_.get(), *store_, options);
  }

  CommandReply Send(const std::string& xml, std::optional<std::string> secret = kSecret) {
    return ParseCommandReply(handler_->HandleText(xml, secret, "127.0.0.1:50000"));
  }

  void PublishFrames(int count) {
    for (int i = 0; i < count; ++i) {
      const double t = NowSeconds();
      PublishedFrame frame;
      frame.sequence = ++sequence_;
      frame.time_s = t;
      frame.transforms.push_back(
          {"ReferenceToTracker",
           TimedPose{FromRotationVector(Eigen::Vector3d(0, 0, 0.01 * i), Eigen::Vector3d(1, 2, 3)),
                     PoseStatus::kOk,
                     t,
                     {}},
           ""});
      bus_.Publish(frame);
    }
  }

  fs::path dir_;
  TransformRepository repository_;
  FrameBus bus_;
  std::unique_ptr<Recorder> recorder_;
  std::unique_ptr<CalibrationStore> store_;
  std::unique_ptr<CommandHandler> handler_;
  std::uint64_t sequence_ = 0;
};

TEST_F(CommandHandlerTest, ControlCommandsNeedTheRightSecretAndRefusalsAreLogged) {
  MakeHandler(kSecret);
  std::mutex mutex;
  std::vector<std::string> warnings;
  ScopedLogObserver observer([&](LogLevel level, std::string_view message) {
    std::lock_guard lock(mutex);
    if (level == LogLevel::kWarning) warnings.emplace_back(message);
  });

  const CommandReply missing = Send(R"(<Command Name="StartRecording"/>)", std::nullopt);
  EXPECT_FALSE(missing.result);
  EXPECT_EQ(missing.name, "StartRecording");
  EXPECT_NE(missing.message.find("needs the control secret"), std::string::npos) << missing.message;

  const CommandReply wrong = Send(R"(<Command Name="StartRecording"/>)", "s3cret-for-tests!");
  EXPECT_FALSE(wrong.result);
  EXPECT_NE(wrong.message.find("secret is wrong"), std::string::npos) << wrong.message;
  EXPECT_FALSE(Send(R"(<Command Name="StartRecording"/>)", "").result);
  EXPECT_FALSE(recorder_->recording());

  {
    std::lock_guard lock(mutex);
    ASSERT_GE(warnings.size(), 3u);
    for (const std::string& line : warnings) {
      EXPECT_NE(line.find("127.0.0.1:50000"), std::string::npos) << line;  // who
      EXPECT_NE(line.find("StartRecording"), std::string::npos) << line;   // what
      EXPECT_EQ(line.find(kSecret), std::string::npos) << line;            // never the secret
    }
  }

  const CommandReply right = Send(R"(<Command Name="StartRecording"/>)");
  EXPECT_TRUE(right.result) << right.message;
  EXPECT_TRUE(recorder_->recording());

  // GetStatus is answered without the secret (it changes nothing).
  const CommandReply status = Send(R"(<Command Name="GetStatus"/>)", std::nullopt);
  EXPECT_TRUE(status.result);
  EXPECT_EQ(status.message, "ndi: tracking, 1234 frames");
  EXPECT_EQ(status.Field("Recording"), "true");
  EXPECT_EQ(status.Field("Capture"), "none");
}

TEST_F(CommandHandlerTest, WithNoSecretConfiguredEveryControlCommandIsRefused) {
  MakeHandler(std::nullopt);
  for (const char* xml :
       {R"(<Command Name="StartRecording"/>)", R"(<Command Name="StopCapture"/>)",
        R"(<Command Name="SetRegistration" Name2="x"/>)", R"(<Command Name="ReloadCalibration"/>)",
        R"(<Command Name="AcceptCalibration"/>)"}) {
    const CommandReply reply = Send(xml, kSecret);
    EXPECT_FALSE(reply.result) << xml;
    EXPECT_NE(reply.message.find("no control secret configured"), std::string::npos)
        << reply.message;
  }
  EXPECT_TRUE(Send(R"(<Command Name="GetStatus"/>)", std::nullopt).result);
}

TEST_F(CommandHandlerTest, TheSecretComesFromTheCommandMessagesMetadata) {
  MakeHandler(kSecret);
  igtl::Command command;
  command.id = 7;
  command.name = "CMD_7";
  command.text = R"(<Command Name="StartRecording" Transforms="ReferenceToTracker"/>)";
  igtl::Message message = igtl::MakeCommandMessage("Client", command);
  ClientInfo client;
  client.address = "127.0.0.1";
  client.port = 40000;

  CommandReply reply = ParseCommandReply(handler_->Handle(client, message, command));
  EXPECT_FALSE(reply.result);  // no metadata yet

  message.metadata.Set(kControlSecretKey, kSecret);
  reply = ParseCommandReply(handler_->AsCallback()(client, message, command));
  EXPECT_TRUE(reply.result) << reply.message;

  // Without a Name attribute, the COMMAND's name is the command.
  command.name = "StopRecording";
  command.text = "<Command/>";
  reply = ParseCommandReply(handler_->Handle(client, message, command));
  EXPECT_TRUE(reply.result) << reply.message;
  EXPECT_EQ(reply.name, "StopRecording");
}

TEST_F(CommandHandlerTest, RecordingThroughCommands) {
  MakeHandler(kSecret);
  EXPECT_FALSE(Send(R"(<Command Name="StopRecording"/>)").result);  // not recording
  const CommandReply start =
      Send(R"(<Command Name="StartRecording" Transforms="ReferenceToTracker" Prefix="Case12"/>)");
  ASSERT_TRUE(start.result) << start.message;
  const fs::path file = start.Field("File");
  EXPECT_EQ(file.parent_path(), dir_ / "recordings");
  EXPECT_EQ(file.filename().string().rfind("Case12_", 0), 0u);
  EXPECT_FALSE(Send(R"(<Command Name="StartRecording"/>)").result);  // already recording
  PublishFrames(25);
  const CommandReply stop = Send(R"(<Command Name="StopRecording"/>)");
  ASSERT_TRUE(stop.result) << stop.message;
  EXPECT_EQ(stop.Field("Frames"), "25");
  EXPECT_EQ(stop.Field("Dropped"), "0");
  EXPECT_EQ(ReadSequenceFile(file).frames.size(), 25u);
  EXPECT_FALSE(Send(R"(<Command Name="StartRecording" Transforms="not-a-name"/>)").result);
}

TEST_F(CommandHandlerTest, SetRegistrationWritesVersionsAndReloadReadsThemBack) {
  MakeHandler(kSecret);
  const Rigid3 ct_to_reference =
      FromRotationVector(Eigen::Vector3d(0.3, -0.1, 0.2), Eigen::Vector3d(10, -20, 30));
  const std::string matrix = FormatRowMajor(ct_to_reference.matrix());
  const CommandReply first =
      Send(R"(<Command Name="SetRegistration" TransformName="CTToReference" Matrix=")" + matrix +
           R"("/>)");
  ASSERT_TRUE(first.result) << first.message;
  EXPECT_EQ(first.Field("Version"), "1");
  const fs::path file = first.Field("File");
  EXPECT_EQ(file, dir_ / "calibrations" / "CTToReference.json");
  TransformResult set = repository_.Get("CT", "Reference", NowSeconds());
  ASSERT_TRUE(set.ok());
  EXPECT_LT((set.pose.transform.matrix() - ct_to_reference.matrix()).cwiseAbs().maxCoeff(), 1e-12);

  const Rigid3 second_value =
      FromRotationVector(Eigen::Vector3d(0.3, -0.1, 0.25), Eigen::Vector3d(11, -20, 30));
  const CommandReply second =
      Send(R"(<Command Name="SetRegistration" TransformName="CTToReference" Matrix=")" +
           FormatRowMajor(second_value.matrix()) + R"("/>)");
  ASSERT_TRUE(second.result) << second.message;
  EXPECT_EQ(second.Field("Version"), "2");
  EXPECT_EQ(second.Field("Previous"), file.string() + ".1");
  TransformRepository old_version;
  old_version.LoadStatic(file.string() + ".1");
  EXPECT_LT(
      (old_version.Get("CT", "Reference", 0).pose.transform.matrix() - ct_to_reference.matrix())
          .cwiseAbs()
          .maxCoeff(),
      1e-12);

  // Someone edits the file (another wizard, a restore): ReloadCalibration reads it back.
  TransformRepository edited;
  const Rigid3 third_value = FromRotationVector(Eigen::Vector3d(0, 0, 1), Eigen::Vector3d(1, 1, 1));
  edited.SetStatic("CTToReference", third_value);
  edited.SaveStatic(file, "test edit");
  const CommandReply reload = Send(R"(<Command Name="ReloadCalibration"/>)");
  ASSERT_TRUE(reload.result) << reload.message;
  EXPECT_EQ(reload.Field("Files"), file.string());
  set = repository_.Get("CT", "Reference", NowSeconds());
  EXPECT_LT((set.pose.transform.matrix() - third_value.matrix()).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_FALSE(Send(R"(<Command Name="ReloadCalibration" File="/nowhere.json"/>)").result);

  // Bad registrations are refused with the reason; nothing is written.
  const CommandReply scaled = Send(
      R"(<Command Name="SetRegistration" TransformName="CTToReference" Matrix="2 0 0 0 0 1 0 0 0 0 1 0 0 0 0 1"/>)");
  EXPECT_FALSE(scaled.result);
  EXPECT_NE(scaled.message.find("Matrix"), std::string::npos) << scaled.message;
  EXPECT_FALSE(
      Send(R"(<Command Name="SetRegistration" TransformName="CTToReference" Matrix="1 2 3"/>)")
          .result);
  EXPECT_FALSE(Send(R"(<Command Name="SetRegistration" TransformName="Nonsense" Matrix=")" +
                    matrix + R"("/>)")
                   .result);
  // A live transform cannot be overwritten by a registration.
  const CommandReply live =
      Send(R"(<Command Name="SetRegistration" TransformName="ReferenceToTracker" Matrix=")" +
           matrix + R"("/>)");
  EXPECT_FALSE(live.result);
  // .1 (from the second registration) and .2 (from the edit) are kept; the refusals add none.
  EXPECT_EQ(KeptVersions(file), 2);
}

TEST_F(CommandHandlerTest, BadRequestsGetAnAnswerNotACrash) {
  MakeHandler(kSecret);
  CommandReply reply = Send("this is not xml <");
  EXPECT_FALSE(reply.result);
  EXPECT_NE(reply.message.find("not XML"), std::string::npos) << reply.message;
  reply = Send("<Other Name=\"GetStatus\"/>");
  EXPECT_FALSE(reply.result);
  reply = Send(R"(<Command Name="FormatDisk"/>)");
  EXPECT_FALSE(reply.result);
  EXPECT_NE(reply.message.find("unknown command"), std::string::npos);
  EXPECT_THROW(ParseCommandReply("<Nope/>"), std::invalid_argument);
  EXPECT_THROW(reply.Field("NoSuchField"), std::out_of_range);
}

// Through a real loopback socket: the handler plugged into the OpenIGTLink server answers each
// COMMAND as RTS_COMMAND with the same ID, reading the secret from the message's metadata.
TEST_F(CommandHandlerTest, CommandsThroughARealOpenIgtlinkServer) {
  MakeHandler(kSecret);
  IgtlServerHandlers handlers;
  handlers.command = handler_->AsCallback();
  IgtlServer server(test::LoopbackOptions(), handlers);
  server.Start();
  igtl::Connection connection = igtl::Connection::Connect("127.0.0.1", server.port(), 2.0);

  auto exchange = [&](std::uint32_t id, const std::string& xml,
                      std::optional<std::string> secret) -> CommandReply {
    igtl::Command command;
    command.id = id;
    command.name = "CMD_";
    command.name += std::to_string(id);
    command.text = xml;
    igtl::Message message = igtl::MakeCommandMessage("Wizard", command);
    if (secret) message.metadata.Set(kControlSecretKey, *secret);
    connection.Send(message);
    const std::optional<igtl::Message> answer =
        test::ReceiveType(connection, igtl::kCommandReplyType, 10.0);
    if (!answer) throw std::runtime_error("no RTS_COMMAND within 10 s");
    const igtl::Command reply = igtl::ReadCommandReplyMessage(*answer);
    EXPECT_EQ(reply.id, id);
    return ParseCommandReply(reply.text);
  };

  const CommandReply refused = exchange(1, R"(<Command Name="StartRecording"/>)", std::nullopt);
  EXPECT_FALSE(refused.result);
  EXPECT_NE(refused.message.find("control secret"), std::string::npos) << refused.message;
  EXPECT_FALSE(exchange(2, R"(<Command Name="StartRecording"/>)", "guess").result);
  EXPECT_FALSE(recorder_->recording());
  const CommandReply started = exchange(3, R"(<Command Name="StartRecording"/>)", kSecret);
  EXPECT_TRUE(started.result) << started.message;
  EXPECT_TRUE(recorder_->recording());
  PublishFrames(5);
  const CommandReply stopped = exchange(4, R"(<Command Name="StopRecording"/>)", kSecret);
  EXPECT_TRUE(stopped.result) << stopped.message;
  EXPECT_EQ(stopped.Field("Frames"), "5");
  const CommandReply status = exchange(5, R"(<Command Name="GetStatus"/>)", std::nullopt);
  EXPECT_TRUE(status.result);
  EXPECT_EQ(status.message, "ndi: tracking, 1234 frames");
  server.Stop();
}

TEST(ConstantTimeEquals, ComparesWholeStrings) {
  EXPECT_TRUE(ConstantTimeEquals("", ""));
  EXPECT_TRUE(ConstantTimeEquals("abc", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "abd"));
  EXPECT_FALSE(ConstantTimeEquals("abc", "ab"));
  EXPECT_FALSE(ConstantTimeEquals("ab", "abc"));
  EXPECT_FALSE(ConstantTimeEquals("", "a"));
  EXPECT_FALSE(ConstantTimeEquals(std::string("a\0b", 3), std::string("a\0c", 3)));
}

}  // namespace
}  // namespace ostnav::server
