// The device-set config: the demo and a full example load with the right values and defaults;
// each kind of mistake is refused with the file, the field path and the reason.
#include "core/device_set_config.h"

#include <gtest/gtest.h>

#include <atomic>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "core/config_reader.h"
#include "core/logging.h"

namespace ostnav {
namespace {

namespace fs = std::filesystem;

std::vector<std::string> Names(const std::vector<TransformName>& names) {
  std::vector<std::string> text;
  for (const TransformName& name : names) text.push_back(name.ToString());
  return text;
}

// Each test gets a fresh folder holding placeholder marker files (the config only checks that they
// exist) and writes its config there as setup.json.
class DeviceSetConfigTest : public ::testing::Test {
 protected:
  void SetUp() override {
    static std::atomic<int> counter{0};
    folder_ = fs::temp_directory_path() / ("ostnav_device_set_test_" + std::to_string(getpid()) +
                                           "_" + std::to_string(counter++));
    fs::create_directories(folder_ / "tools");
    Touch("tools/reference.rom");
    Touch("tools/stylus.rom");
    Touch("tools/hmd.json");
    Touch("stylus_tip.json");
    Touch("recording.igs.mha");
    file_ = folder_ / "setup.json";
  }
  void TearDown() override { fs::remove_all(folder_); }

  void Touch(const std::string& name) { std::ofstream(folder_ / name) << "x"; }

  DeviceSetConfig Load(const std::string& text) {
    std::ofstream(file_, std::ios::binary) << text;
    return LoadDeviceSetConfig(file_);
  }

  // The ConfigError that loading `text` throws; a test failure if it loads.
  ConfigError Refused(const std::string& text) {
    try {
      Load(text);
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.file(), file_.string());
      return e;
    }
    ADD_FAILURE() << "the config was accepted:\n" << text;
    return ConfigError("", "", "");
  }

  // A valid config with `devices` and `tools` (JSON text) in place.
  static std::string WithDevicesAndTools(const std::string& devices, const std::string& tools) {
    return R"({"devices": )" + devices + R"(, "tools": )" + tools + "}";
  }
  static std::string WithTools(const std::string& tools) {
    return WithDevicesAndTools(kPolaris, tools);
  }

  static constexpr const char* kPolaris =
      R"([{"name": "Polaris", "type": "ndi", "model": "vicra", "transport": "tcp",
           "tcp": {"host": "127.0.0.1"}}])";

  fs::path folder_;
  fs::path file_;
};

TEST_F(DeviceSetConfigTest, DemoConfigLoads) {
  const fs::path demo = fs::path(OSTNAV_SOURCE_DIR) / "configs" / "demo.json";
  const DeviceSetConfig config = LoadDeviceSetConfig(demo);
  EXPECT_EQ(config.file, fs::absolute(demo).lexically_normal());

  EXPECT_EQ(config.server.bind_address, "127.0.0.1");
  EXPECT_EQ(config.server.port, 18944);
  EXPECT_EQ(config.server.allow, (std::vector<std::string>{"127.0.0.1", "::1"}));
  EXPECT_EQ(config.server.header_version, IgtlHeaderVersion::kAuto);

  ASSERT_EQ(config.devices.size(), 1u);
  const DeviceConfig& polaris = config.devices[0];
  EXPECT_EQ(polaris.name, "Polaris");
  ASSERT_EQ(polaris.type, DeviceType::kNdi);
  ASSERT_TRUE(polaris.ndi);
  EXPECT_FALSE(polaris.replay);
  EXPECT_EQ(polaris.ndi->model, NdiModel::kVicra);
  EXPECT_EQ(polaris.ndi->transport, NdiTransport::kTcp);
  ASSERT_TRUE(polaris.ndi->tcp);
  EXPECT_FALSE(polaris.ndi->serial);
  EXPECT_EQ(polaris.ndi->tcp->host, "127.0.0.1");
  EXPECT_EQ(polaris.ndi->tcp->port, 8765);
  EXPECT_EQ(polaris.ndi->reply_format, NdiReplyFormat::kBx);
  ASSERT_TRUE(polaris.ndi->simulate);
  EXPECT_TRUE(polaris.ndi->simulate->scenario.empty());  // the built-in default scenario

  const fs::path roms =
      (fs::path(OSTNAV_SHARED_DIR) / "data/plus/NdiToolDefinitions").lexically_normal();
  ASSERT_EQ(config.tools.size(), 2u);
  EXPECT_EQ(config.tools[0].name, "Reference");
  EXPECT_EQ(config.tools[0].device, "Polaris");
  EXPECT_EQ(config.tools[0].rom, roms / "8700339.rom");
  EXPECT_EQ(config.tools[1].name, "Stylus");
  EXPECT_EQ(config.tools[1].rom, roms / "8700340.rom");
  EXPECT_FALSE(config.tools[1].geometry);
  EXPECT_TRUE(fs::is_regular_file(*config.tools[1].rom));

  ASSERT_EQ(config.calibrations.size(), 1u);  // the stylus tip, so StylusTipToReference works
  EXPECT_EQ(config.calibrations[0],
            (fs::path(OSTNAV_SOURCE_DIR) / "configs/calibrations/StylusTipToStylus.json")
                .lexically_normal());
  EXPECT_FALSE(config.hmd);
  EXPECT_EQ(
      Names(config.publish),
      (std::vector<std::string>{"StylusToTracker", "ReferenceToTracker", "StylusTipToReference"}));
  EXPECT_FALSE(config.recording);
  ASSERT_TRUE(config.log);
  EXPECT_EQ(config.log->level, LogLevel::kInfo);
  EXPECT_TRUE(config.warnings.empty());
  EXPECT_EQ(config.FindTool("Stylus"), &config.tools[1]);
  EXPECT_EQ(config.FindDevice("Polaris"), &config.devices[0]);
  EXPECT_EQ(config.FindTool("Probe"), nullptr);
}

TEST_F(DeviceSetConfigTest, FullExampleLoadsEveryField) {
  const DeviceSetConfig config = Load(R"({
    "server": {"bind_address": "192.168.10.2", "port": 18945,
               "allow": ["192.168.10.7", "127.0.0.1"], "control_secret": "s3cret",
               "header_version": "2"},
    "devices": [
      {"name": "Vicra", "type": "ndi", "model": "vicra", "transport": "serial",
       "serial": {"port": "/dev/ttyUSB0", "baud": 115200, "hardware_handshake": false,
                  "usb_ids": ["0403:6001", "28b3:0Aff"]},
       "reply_format": "TX", "volume": 2},
      {"name": "Vega", "type": "ndi", "model": "vega", "transport": "tcp",
       "tcp": {"host": "169.254.10.10", "port": 8766}},
      {"name": "Playback", "type": "replay", "file": "recording.igs.mha",
       "realtime": false, "loop": true}
    ],
    "tools": [
      {"name": "Reference", "device": "Vicra", "rom": "tools/reference.rom",
       "validity_s": 0.25, "port_handle": "0A"},
      {"name": "HMD", "device": "Vega", "geometry": "tools/hmd.json"}
    ],
    "calibrations": ["stylus_tip.json"],
    "publish": ["HMDToReference", "ReferenceToTracker"],
    "recording": {"folder": "recordings", "transforms": ["HMDToReference"], "start": true},
    "log": {"level": "debug", "file": "logs/server.log"}
  })");
  EXPECT_EQ(config.file, file_);
  EXPECT_EQ(config.server.bind_address, "192.168.10.2");
  EXPECT_EQ(config.server.port, 18945);
  EXPECT_EQ(config.server.allow, (std::vector<std::string>{"192.168.10.7", "127.0.0.1"}));
  EXPECT_EQ(config.server.control_secret, "s3cret");
  EXPECT_EQ(config.server.header_version, IgtlHeaderVersion::kV2);

  ASSERT_EQ(config.devices.size(), 3u);
  const NdiDeviceConfig& vicra = *config.devices[0].ndi;
  EXPECT_EQ(vicra.model, NdiModel::kVicra);
  EXPECT_EQ(vicra.transport, NdiTransport::kSerial);
  ASSERT_TRUE(vicra.serial);
  EXPECT_EQ(vicra.serial->port, "/dev/ttyUSB0");
  EXPECT_EQ(vicra.serial->baud, 115200);
  EXPECT_FALSE(vicra.serial->hardware_handshake);
  ASSERT_EQ(vicra.serial->usb_ids.size(), 2u);
  EXPECT_EQ(vicra.serial->usb_ids[0], (UsbId{0x0403, 0x6001}));
  EXPECT_EQ(vicra.serial->usb_ids[1], (UsbId{0x28b3, 0x0aff}));
  EXPECT_EQ(ToString(vicra.serial->usb_ids[1]), "28b3:0aff");
  EXPECT_EQ(vicra.reply_format, NdiReplyFormat::kTx);
  EXPECT_EQ(vicra.volume, 2);
  EXPECT_FALSE(vicra.simulate);

  const NdiDeviceConfig& vega = *config.devices[1].ndi;
  EXPECT_EQ(vega.model, NdiModel::kVega);
  EXPECT_EQ(vega.tcp->host, "169.254.10.10");
  EXPECT_EQ(vega.tcp->port, 8766);

  ASSERT_EQ(config.devices[2].type, DeviceType::kReplay);
  EXPECT_FALSE(config.devices[2].ndi);
  EXPECT_EQ(config.devices[2].replay->file, folder_ / "recording.igs.mha");
  EXPECT_FALSE(config.devices[2].replay->realtime);
  EXPECT_TRUE(config.devices[2].replay->loop);

  ASSERT_EQ(config.tools.size(), 2u);
  EXPECT_EQ(config.tools[0].rom, folder_ / "tools/reference.rom");
  EXPECT_EQ(config.tools[0].validity_s, 0.25);
  EXPECT_EQ(config.tools[0].port_handle, "0A");
  EXPECT_EQ(config.tools[1].geometry, folder_ / "tools/hmd.json");
  EXPECT_FALSE(config.tools[1].rom);

  EXPECT_EQ(config.calibrations, (std::vector<fs::path>{folder_ / "stylus_tip.json"}));
  EXPECT_EQ(Names(config.publish),
            (std::vector<std::string>{"HMDToReference", "ReferenceToTracker"}));
  ASSERT_TRUE(config.recording);
  EXPECT_EQ(config.recording->folder, folder_ / "recordings");
  EXPECT_EQ(Names(config.recording->transforms), (std::vector<std::string>{"HMDToReference"}));
  EXPECT_TRUE(config.recording->start);
  ASSERT_TRUE(config.log);
  EXPECT_EQ(config.log->level, LogLevel::kDebug);
  EXPECT_EQ(config.log->file, folder_ / "logs/server.log");
  EXPECT_TRUE(config.warnings.empty());
}

TEST_F(DeviceSetConfigTest, MinimalConfigGetsTheDefaults) {
  const DeviceSetConfig config = Load(
      R"({"devices": [{"name": "T", "type": "ndi", "model": "spectra", "transport": "serial"}],
          "recording": {"folder": "/tmp/recordings"}, "publish": ["TToTracker"], "log": {}})");
  EXPECT_EQ(config.server.bind_address, "127.0.0.1");
  EXPECT_EQ(config.server.port, 18944);
  EXPECT_EQ(config.server.allow, (std::vector<std::string>{"127.0.0.1", "::1"}));
  EXPECT_FALSE(config.server.control_secret);
  EXPECT_EQ(config.server.header_version, IgtlHeaderVersion::kAuto);

  const NdiDeviceConfig& ndi = *config.devices.at(0).ndi;
  EXPECT_EQ(ndi.model, NdiModel::kSpectra);
  ASSERT_TRUE(ndi.serial);  // the serial object may be left out entirely
  EXPECT_EQ(ndi.serial->port, "auto");
  EXPECT_EQ(ndi.serial->baud, 921600);
  EXPECT_TRUE(ndi.serial->hardware_handshake);
  EXPECT_EQ(ndi.serial->usb_ids, (std::vector<UsbId>{{0x0403, 0x6001}}));
  EXPECT_EQ(ndi.reply_format, NdiReplyFormat::kBx);
  EXPECT_FALSE(ndi.volume);
  EXPECT_FALSE(ndi.simulate);

  EXPECT_TRUE(config.tools.empty());
  EXPECT_TRUE(config.calibrations.empty());
  // Recording defaults to the published transforms, not started.
  EXPECT_EQ(config.recording->folder, fs::path("/tmp/recordings"));
  EXPECT_EQ(Names(config.recording->transforms), (std::vector<std::string>{"TToTracker"}));
  EXPECT_FALSE(config.recording->start);
  EXPECT_EQ(config.log->level, LogLevel::kInfo);
  EXPECT_FALSE(config.log->file);
}

TEST_F(DeviceSetConfigTest, MissingRequiredField) {
  const ConfigError error = Refused(
      R"({"devices": [{"name": "Polaris", "type": "ndi", "transport": "tcp",
                        "tcp": {"host": "127.0.0.1"}}]})");
  EXPECT_EQ(error.field_path(), "devices[0].model");
  EXPECT_EQ(error.reason(), "required field is missing");
  EXPECT_EQ(std::string(error.what()),
            file_.string() + ": devices[0].model: required field is missing");

  EXPECT_EQ(Refused(R"({"tools": []})").field_path(), "devices");
}

TEST_F(DeviceSetConfigTest, WrongType) {
  const ConfigError error = Refused(
      R"({"devices": [{"name": "Polaris", "type": "ndi", "model": "vicra", "transport": "tcp",
                        "tcp": {"host": "127.0.0.1", "port": "8765"}}]})");
  EXPECT_EQ(error.field_path(), "devices[0].tcp.port");
  EXPECT_EQ(error.reason(), "expected an integer, found the string \"8765\"");
}

TEST_F(DeviceSetConfigTest, PortOutOfRange) {
  const ConfigError error =
      Refused(R"({"server": {"port": 70000}, "devices": )" + std::string(kPolaris) + "}");
  EXPECT_EQ(error.field_path(), "server.port");
  EXPECT_EQ(error.reason(), "70000 is out of range: expected 1 to 65535");
  EXPECT_EQ(
      Refused(R"({"server": {"port": 0}, "devices": )" + std::string(kPolaris) + "}").reason(),
      "0 is out of range: expected 1 to 65535");
}

TEST_F(DeviceSetConfigTest, BaudNotOneOfTheDevicesRates) {
  const ConfigError error = Refused(
      R"({"devices": [{"name": "T", "type": "ndi", "model": "vicra", "transport": "serial",
                        "serial": {"baud": 12345}}]})");
  EXPECT_EQ(error.field_path(), "devices[0].serial.baud");
  EXPECT_EQ(error.reason(),
            "12345 is not allowed: expected 9600, 14400, 19200, 38400, 57600, 115200, 921600 or "
            "1228739");
}

TEST_F(DeviceSetConfigTest, UnknownKeySuggestsTheKnownOne) {
  const ConfigError error = Refused(
      R"({"devices": [{"name": "Polaris", "type": "ndi", "model": "vicra", "transport": "tcp",
                        "tcp": {"host": "127.0.0.1", "prot": 8765}}]})");
  EXPECT_EQ(error.field_path(), "devices[0].tcp.prot");
  EXPECT_EQ(error.reason(), "unknown key; did you mean 'port'?");

  const ConfigError top = Refused(WithTools("[]").insert(1, R"("publsh": [], )"));
  EXPECT_EQ(top.field_path(), "publsh");
  EXPECT_EQ(top.reason(), "unknown key; did you mean 'publish'?");

  // A key of the other device type is unknown too (it would be ignored).
  const ConfigError other = Refused(
      R"({"devices": [{"name": "Polaris", "type": "ndi", "model": "vicra", "transport": "tcp",
                        "tcp": {"host": "127.0.0.1"}, "loop": true}]})");
  EXPECT_EQ(other.field_path(), "devices[0].loop");
  EXPECT_EQ(other.reason(), "unknown key");
}

TEST_F(DeviceSetConfigTest, DuplicateToolNames) {
  const ConfigError error = Refused(WithTools(
      R"([{"name": "Stylus", "device": "Polaris", "rom": "tools/stylus.rom"},
          {"name": "Stylus", "device": "Polaris", "rom": "tools/reference.rom"}])"));
  EXPECT_EQ(error.field_path(), "tools[1].name");
  EXPECT_EQ(error.reason(), "the tool name \"Stylus\" is already used by tools[0]");
}

TEST_F(DeviceSetConfigTest, DuplicateDeviceNames) {
  const ConfigError error = Refused(
      R"({"devices": [{"name": "A", "type": "replay", "file": "recording.igs.mha"},
                      {"name": "A", "type": "replay", "file": "recording.igs.mha"}]})");
  EXPECT_EQ(error.field_path(), "devices[1].name");
  EXPECT_EQ(error.reason(), "the device name \"A\" is already used by devices[0]");
}

TEST_F(DeviceSetConfigTest, ToolNamingAnUnknownDevice) {
  const ConfigError error = Refused(
      WithTools(R"([{"name": "Stylus", "device": "Polaris2", "rom": "tools/stylus.rom"}])"));
  EXPECT_EQ(error.field_path(), "tools[0].device");
  EXPECT_EQ(error.reason(), "no device is named \"Polaris2\" (devices: \"Polaris\")");
}

TEST_F(DeviceSetConfigTest, ToolWithBothRomAndGeometry) {
  const ConfigError error = Refused(WithTools(
      R"([{"name": "HMD", "device": "Polaris", "rom": "tools/stylus.rom",
           "geometry": "tools/hmd.json"}])"));
  EXPECT_EQ(error.field_path(), "tools[0]");
  EXPECT_EQ(error.reason(),
            "has both \"rom\" and \"geometry\": give exactly one marker description");
}

TEST_F(DeviceSetConfigTest, ToolWithNeitherRomNorGeometry) {
  const ConfigError error = Refused(WithTools(R"([{"name": "HMD", "device": "Polaris"}])"));
  EXPECT_EQ(error.field_path(), "tools[0]");
  EXPECT_EQ(error.reason().rfind("needs a marker description", 0), 0u) << error.reason();
}

TEST_F(DeviceSetConfigTest, MissingRomFile) {
  const ConfigError error = Refused(
      WithTools(R"([{"name": "Stylus", "device": "Polaris", "rom": "tools/missing.rom"}])"));
  EXPECT_EQ(error.field_path(), "tools[0].rom");
  EXPECT_EQ(error.reason(),
            "the file " + (folder_ / "tools/missing.rom").string() + " does not exist");
}

TEST_F(DeviceSetConfigTest, ToolNameMustBeAFrameName) {
  for (const std::string name : {"stylus", "Stylus Tip", "Stylus_2", "", "ProbeToX"}) {
    const ConfigError error = Refused(WithTools(
        R"([{"name": ")" + name + R"(", "device": "Polaris", "rom": "tools/stylus.rom"}])"));
    EXPECT_EQ(error.field_path(), "tools[0].name") << name;
    EXPECT_NE(error.reason().find("is not a usable frame name"), std::string::npos) << name;
  }
  EXPECT_EQ(
      Refused(WithTools(R"([{"name": "Tracker", "device": "Polaris", "rom": "tools/stylus.rom"}])"))
          .field_path(),
      "tools[0].name");
}

TEST_F(DeviceSetConfigTest, SyntaxErrorGivesLineAndColumn) {
  const ConfigError error = Refused("{\n  \"devices\": [\n    {\"name\": \"A\",}\n  ]\n}\n");
  EXPECT_EQ(error.line(), 3u);
  EXPECT_EQ(error.column(), 18u);  // the '}' after the trailing comma
  EXPECT_EQ(error.field_path(), "");
  EXPECT_EQ(std::string(error.what()).rfind(file_.string() + ":3:18: syntax error", 0), 0u)
      << error.what();
}

TEST_F(DeviceSetConfigTest, EmptyFile) {
  const ConfigError error = Refused("");
  EXPECT_EQ(std::string(error.what()),
            file_.string() + ": the file is empty; expected a JSON object { ... }");
}

TEST_F(DeviceSetConfigTest, TopLevelArray) {
  const ConfigError error = Refused(R"([{"devices": []}])");
  EXPECT_EQ(error.field_path(), "");
  EXPECT_EQ(error.reason(), "the top level must be a JSON object { ... }, found an array");
}

TEST_F(DeviceSetConfigTest, BadTransformNameInPublish) {
  const auto publish = [&](const std::string& list) {
    return Refused(R"({"devices": )" + std::string(kPolaris) + R"(, "publish": )" + list + "}");
  };
  const ConfigError no_to = publish(R"(["StylusToTracker", "StylusTipReference"])");
  EXPECT_EQ(no_to.field_path(), "publish[1]");
  EXPECT_NE(no_to.reason().find("'StylusTipReference' has no 'To' followed by an upper-case"),
            std::string::npos)
      << no_to.reason();

  EXPECT_EQ(publish(R"(["stylusToTracker"])").field_path(), "publish[0]");
  EXPECT_NE(publish(R"(["AToBToC"])").reason().find("ambiguous"), std::string::npos);
  EXPECT_EQ(publish(R"(["TrackerToTracker"])").reason(),
            "\"TrackerToTracker\" maps the frame Tracker to itself");
  const ConfigError twice = publish(R"(["StylusToTracker", "HMDToTracker", "StylusToTracker"])");
  EXPECT_EQ(twice.field_path(), "publish[2]");
  EXPECT_EQ(twice.reason(), "\"StylusToTracker\" is listed twice (also at publish[0])");
  EXPECT_EQ(publish(R"([18944])").reason(), "expected a string, found the number 18944");
}

TEST_F(DeviceSetConfigTest, MissingCalibrationFile) {
  const ConfigError error = Refused(R"({"devices": )" + std::string(kPolaris) +
                                    R"(, "calibrations": ["stylus_tip.json", "pivot.json"]})");
  EXPECT_EQ(error.field_path(), "calibrations[1]");
  EXPECT_EQ(error.reason(), "the file " + (folder_ / "pivot.json").string() + " does not exist");
}

TEST_F(DeviceSetConfigTest, TheOtherTransportsSettingsAreRefused) {
  const ConfigError error = Refused(
      R"({"devices": [{"name": "T", "type": "ndi", "model": "vicra", "transport": "serial",
                        "tcp": {"host": "127.0.0.1"}}]})");
  EXPECT_EQ(error.field_path(), "devices[0].tcp");
  EXPECT_EQ(error.reason(), "given, but transport is \"serial\"");
}

// The camera section itself: tests/core/device_set_config_camera_test.cc.
TEST_F(DeviceSetConfigTest, ACameraDeviceNeedsItsCameraSection) {
  const ConfigError error = Refused(R"({"devices": [{"name": "C", "type": "camera"}]})");
  EXPECT_EQ(error.field_path(), "devices[0].camera");
  EXPECT_EQ(error.reason(), "required field is missing");
}

TEST_F(DeviceSetConfigTest, SerialSettingsAreChecked) {
  const auto serial = [&](const std::string& settings) {
    return Refused(
        R"({"devices": [{"name": "T", "type": "ndi", "model": "vicra", "transport": "serial",
                          "serial": )" +
        settings + "}]}");
  };
  const ConfigError usb = serial(R"({"usb_ids": ["0403:6001", "0403-6001"]})");
  EXPECT_EQ(usb.field_path(), "devices[0].serial.usb_ids[1]");
  EXPECT_EQ(usb.reason(),
            "\"0403-6001\" is not a USB id: expected \"vvvv:pppp\" in hex, like \"0403:6001\"");
  EXPECT_EQ(serial(R"({"usb_ids": ["0403:60g1"]})").field_path(), "devices[0].serial.usb_ids[0]");
  EXPECT_EQ(serial(R"({"usb_ids": []})").field_path(), "devices[0].serial.usb_ids");
  EXPECT_EQ(serial(R"({"port": "ttyUSB0"})").field_path(), "devices[0].serial.port");
  EXPECT_EQ(serial(R"({"hardware_handshake": "yes"})").reason(),
            "expected true or false, found the string \"yes\"");
}

TEST_F(DeviceSetConfigTest, SimulatorMustRunOnThisMachine) {
  const ConfigError error = Refused(
      R"({"devices": [{"name": "P", "type": "ndi", "model": "vicra", "transport": "tcp",
                        "tcp": {"host": "10.0.0.5"}, "simulate": "default"}]})");
  EXPECT_EQ(error.field_path(), "devices[0].tcp.host");
  const ConfigError scenario = Refused(
      R"({"devices": [{"name": "P", "type": "ndi", "model": "vicra", "transport": "tcp",
                        "tcp": {"host": "127.0.0.1"}, "simulate": "scenarios/none.json"}]})");
  EXPECT_EQ(scenario.field_path(), "devices[0].simulate");
  EXPECT_EQ(scenario.reason(),
            "the file " + (folder_ / "scenarios/none.json").string() + " does not exist");
}

TEST_F(DeviceSetConfigTest, ServerAddressesAreChecked) {
  const auto server = [&](const std::string& settings) {
    return Refused(R"({"server": )" + settings + R"(, "devices": )" + std::string(kPolaris) + "}");
  };
  const ConfigError bind = server(R"({"bind_address": "localhost:18944"})");
  EXPECT_EQ(bind.field_path(), "server.bind_address");
  EXPECT_EQ(bind.reason(),
            "\"localhost:18944\" is not an IP address: expected an IPv4 or IPv6 address like "
            "127.0.0.1");
  EXPECT_EQ(server(R"({"allow": ["127.0.0.1", "256.1.1.1"]})").field_path(), "server.allow[1]");
  EXPECT_EQ(server(R"({"allow": []})").field_path(), "server.allow");
  EXPECT_EQ(server(R"({"header_version": "3"})").reason(),
            "\"3\" is not allowed: expected \"auto\", \"1\" or \"2\"");
  EXPECT_EQ(server(R"({"control_secret": ""})").field_path(), "server.control_secret");
}

TEST_F(DeviceSetConfigTest, BindingEveryInterfaceIsAllowedWithAWarning) {
  std::vector<std::string> warnings;
  const ScopedLogObserver observer([&](LogLevel level, std::string_view message) {
    if (level == LogLevel::kWarning) warnings.emplace_back(message);
  });
  const DeviceSetConfig config =
      Load(R"({"server": {"bind_address": "0.0.0.0"}, "devices": )" + std::string(kPolaris) + "}");
  EXPECT_EQ(config.server.bind_address, "0.0.0.0");
  ASSERT_EQ(config.warnings.size(), 1u);
  EXPECT_EQ(config.warnings[0],
            "server.bind_address \"0.0.0.0\" listens on every network interface, but "
            "server.allow admits this machine only");
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_EQ(warnings[0], file_.string() + ": " + config.warnings[0]);

  // A remote tracker while only loopback clients are allowed is an ordinary setup: no warning.
  const DeviceSetConfig remote = Load(
      R"({"devices": [{"name": "Vega", "type": "ndi", "model": "vega", "transport": "tcp",
                        "tcp": {"host": "169.254.10.10"}}]})");
  EXPECT_TRUE(remote.warnings.empty());
}

TEST_F(DeviceSetConfigTest, ReplayFileMustExist) {
  const ConfigError error =
      Refused(R"({"devices": [{"name": "R", "type": "replay", "file": "none.igs.mha"}]})");
  EXPECT_EQ(error.field_path(), "devices[0].file");
  EXPECT_EQ(error.reason(), "the file " + (folder_ / "none.igs.mha").string() + " does not exist");
}

TEST_F(DeviceSetConfigTest, ToolOptionsAreChecked) {
  EXPECT_EQ(Refused(WithTools(R"([{"name": "S", "device": "Polaris", "rom": "tools/stylus.rom",
                                   "validity_s": 0}])"))
                .field_path(),
            "tools[0].validity_s");
  EXPECT_EQ(Refused(WithTools(R"([{"name": "S", "device": "Polaris", "rom": "tools/stylus.rom",
                                   "port_handle": "A"}])"))
                .reason(),
            "\"A\" is not a port handle: expected two hex digits, like \"0A\"");
  const ConfigError replay_handle = Refused(WithDevicesAndTools(
      R"([{"name": "R", "type": "replay", "file": "recording.igs.mha"}])",
      R"([{"name": "S", "device": "R", "rom": "tools/stylus.rom", "port_handle": "0A"}])"));
  EXPECT_EQ(replay_handle.field_path(), "tools[0].port_handle");
}

TEST_F(DeviceSetConfigTest, LogLevelIsChecked) {
  const ConfigError error =
      Refused(R"({"devices": )" + std::string(kPolaris) + R"(, "log": {"level": "verbose"}})");
  EXPECT_EQ(error.field_path(), "log.level");
  EXPECT_EQ(error.reason(),
            "\"verbose\" is not allowed: expected \"debug\", \"info\", \"warning\" or \"error\"");
}

// The B2 section: two tools of the set and the two static transforms it needs, each ending in
// the right tool's frame.
std::string WithHmd(const std::string& hmd, const std::string& publish = "[]") {
  return R"({"devices": [{"name": "Polaris", "type": "ndi", "model": "vicra", "transport": "tcp",
                           "tcp": {"host": "127.0.0.1"}}],
             "tools": [{"name": "Reference", "device": "Polaris", "rom": "tools/reference.rom"},
                       {"name": "HMD", "device": "Polaris", "geometry": "tools/hmd.json"}],
             "publish": )" +
         publish + R"(, "hmd": )" + hmd + "}";
}

constexpr const char* kHmd = R"({"hmd_tool": "HMD", "patient_tool": "Reference",
                                  "display_calibration": "VcsToHMD",
                                  "model_registration": "ModelToReference"})";

TEST_F(DeviceSetConfigTest, HmdSectionNamesTheToolsAndTransformsOfB2) {
  const DeviceSetConfig config = Load(WithHmd(kHmd, R"(["HMDToReference"])"));
  ASSERT_TRUE(config.hmd);
  EXPECT_EQ(config.hmd->hmd_tool, "HMD");
  EXPECT_EQ(config.hmd->patient_tool, "Reference");
  EXPECT_EQ(config.hmd->display_calibration.ToString(), "VcsToHMD");
  EXPECT_EQ(config.hmd->model_registration.ToString(), "ModelToReference");
  EXPECT_EQ(config.hmd->Published().ToString(), "ModelToVcs");
  EXPECT_FALSE(Load(WithTools("[]")).hmd);  // optional
}

TEST_F(DeviceSetConfigTest, HmdSectionMistakesAreRefused) {
  const ConfigError unknown_tool = Refused(WithHmd(R"({"hmd_tool": "Visor",
      "patient_tool": "Reference", "display_calibration": "VcsToVisor",
      "model_registration": "ModelToReference"})"));
  EXPECT_EQ(unknown_tool.field_path(), "hmd.hmd_tool");
  EXPECT_EQ(unknown_tool.reason(), "no tool is named \"Visor\" (tools: \"Reference\", \"HMD\")");

  const ConfigError wrong_frame = Refused(WithHmd(R"({"hmd_tool": "HMD",
      "patient_tool": "Reference", "display_calibration": "VcsToReference",
      "model_registration": "ModelToReference"})"));
  EXPECT_EQ(wrong_frame.field_path(), "hmd.display_calibration");
  EXPECT_EQ(wrong_frame.reason(),
            "\"VcsToReference\" must end in the HMD tool's frame: expected <Vcs>ToHMD");

  const ConfigError wrong_patient = Refused(WithHmd(R"({"hmd_tool": "HMD",
      "patient_tool": "Reference", "display_calibration": "VcsToHMD",
      "model_registration": "ModelToHMD"})"));
  EXPECT_EQ(wrong_patient.field_path(), "hmd.model_registration");

  const ConfigError same_tool = Refused(WithHmd(R"({"hmd_tool": "HMD", "patient_tool": "HMD",
      "display_calibration": "VcsToHMD", "model_registration": "ModelToHMD"})"));
  EXPECT_EQ(same_tool.field_path(), "hmd.patient_tool");

  const ConfigError published_twice = Refused(WithHmd(kHmd, R"(["ModelToVcs"])"));
  EXPECT_EQ(published_twice.field_path(), "hmd");
  EXPECT_EQ(published_twice.reason(),
            "publishes \"ModelToVcs\" itself (B2); remove it from \"publish\"");

  const ConfigError typo = Refused(WithHmd(R"({"hmd_tool": "HMD", "patient_tool": "Reference",
      "display_calibration": "VcsToHMD", "model_registration": "ModelToReference",
      "patient_tol": "Reference"})"));
  EXPECT_EQ(typo.field_path(), "hmd.patient_tol");

  const ConfigError missing = Refused(WithHmd(R"({"hmd_tool": "HMD", "patient_tool": "Reference",
      "display_calibration": "VcsToHMD"})"));
  EXPECT_EQ(missing.field_path(), "hmd.model_registration");
}

TEST_F(DeviceSetConfigTest, TwoDevicesFeedingOneToolAreRefusedWithTheWayToFuseThem) {
  const ConfigError error = Refused(WithDevicesAndTools(
      R"([{"name": "Polaris", "type": "ndi", "model": "vicra", "transport": "tcp",
           "tcp": {"host": "127.0.0.1"}},
          {"name": "Vega", "type": "ndi", "model": "vega", "transport": "tcp",
           "tcp": {"host": "127.0.0.2"}}])",
      R"([{"name": "Stylus", "device": "Polaris", "rom": "tools/stylus.rom"},
          {"name": "Stylus", "device": "Vega", "rom": "tools/stylus.rom"}])"));
  EXPECT_EQ(error.field_path(), "tools[1].device");
  EXPECT_EQ(error.reason(),
            "the tool \"Stylus\" is already fed by device \"Polaris\" (tools[0]): a tool "
            "belongs to one device; to track it with several, list their transforms as the "
            "sources of one output in \"fusion\"");
}

}  // namespace
}  // namespace ostnav
