// The simulated NDI tracker's command engine: every command form, modes and errors, the bring-up
// sequence PLUS sends with the real .rom files, TX/BX replies decoded by the ndi/ codec and
// compared with the ground truth, volume, dropouts and fault injection.
#include "sim/ndi_device.h"

#include "core/config_reader.h"
#include "ndi/bx_reply.h"
#include "ndi/command.h"
#include "ndi/port_handle_replies.h"
#include "ndi/reply.h"
#include "ndi/rom_file.h"
#include "ndi/tx_reply.h"
#include "ndi/version_replies.h"
#include "sim/ground_truth.h"
#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

namespace ostnav::sim {
namespace {

using ndi::CommandForm;
using ndi::FormatCommand;

const std::string kOkay = "OKAYA896\r";

// A handle as two hex digits, as commands carry it.
std::string Hh(std::uint8_t handle) {
  static const char* kDigits = "0123456789ABCDEF";
  return {kDigits[handle >> 4], kDigits[handle & 15]};
}

std::filesystem::path RomPath(const std::string& part) {
  return NdiToolDefinitionsDir() / (part + ".rom");
}

std::span<const std::uint8_t> Bytes(const std::string& reply) {
  return {reinterpret_cast<const std::uint8_t*>(reply.data()), reply.size()};
}

// A client talking to the device as PLUS does (ref §2.2), at scenario time `t`.
struct Client {
  NdiDevice& device;
  double t = 0;
  std::string Send(std::string_view name, std::string_view params = {},
                   CommandForm form = CommandForm::kWithCrc) {
    return device.Handle(FormatCommand(name, params, form), t);
  }
  // PHRQ, then PVWR of the zero-padded 1024-byte image (as ndicapi). Returns the handle.
  std::uint8_t LoadTool(const std::vector<std::uint8_t>& rom) {
    const auto handle = ndi::DecodePhrqReply(Send("PHRQ", "*********1****"));
    EXPECT_TRUE(handle.ok());
    std::vector<std::uint8_t> image = rom;
    image.resize(ndi::kPvwrMaxImageSize, 0);
    for (const std::string& line : ndi::PvwrCommands(*handle, image)) {
      EXPECT_EQ(device.Handle(line, t), kOkay);
    }
    return *handle;
  }
};

std::vector<std::uint8_t> RomBytes(const std::string& part) {
  return ndi::LoadRomFile(RomPath(part)).bytes;
}

// The full bring-up of PLUS over serial (ref §2.2) with the two real .rom files.
std::vector<std::uint8_t> BringUp(Client& c) {
  EXPECT_EQ(c.Send("INIT"), kOkay);
  EXPECT_TRUE(ndi::DecodeAsciiReply(c.Send("GETINFO", "Features.Firmware.Version")).error().kind ==
              ndi::DecodeError::Kind::kDeviceError);
  EXPECT_TRUE(ndi::DecodeVerReply(c.Send("VER", "0")).ok());
  EXPECT_EQ(c.Send("COMM", "50000"), kOkay);
  EXPECT_EQ(*ndi::DecodePhsrReply(c.Send("PHSR", "01")), std::vector<ndi::PhsrEntry>{});
  std::vector<std::uint8_t> handles;
  handles.push_back(c.LoadTool(RomBytes("8700339")));
  handles.push_back(c.LoadTool(RomBytes("8700340")));
  const auto to_init = ndi::DecodePhsrReply(c.Send("PHSR", "02"));
  EXPECT_EQ(to_init->size(), 2u);
  for (const ndi::PhsrEntry& e : *to_init) {
    EXPECT_EQ(c.Send("PINIT", Hh(e.handle)), kOkay);
  }
  EXPECT_EQ(ndi::DecodePhsrReply(c.Send("PHSR", "02"))->size(), 0u);
  const auto to_enable = ndi::DecodePhsrReply(c.Send("PHSR", "03"));
  EXPECT_EQ(to_enable->size(), 2u);
  for (const ndi::PhsrEntry& e : *to_enable) {
    const std::string hh = Hh(e.handle);
    EXPECT_TRUE(ndi::DecodePhinfReply(c.Send("PHINF", hh + "0001"), 1).ok());
    EXPECT_EQ(c.Send("PENA", hh + (e.handle == handles[0] ? "S" : "D")), kOkay);
  }
  const auto enabled = ndi::DecodePhsrReply(c.Send("PHSR", "04"));
  EXPECT_EQ(enabled->size(), 2u);
  for (const ndi::PhsrEntry& e : *enabled) EXPECT_TRUE(e.status.enabled());
  EXPECT_EQ(c.Send("TSTART"), kOkay);
  return handles;
}

TEST(NdiDevice, AcceptsEveryCommandForm) {
  NdiDevice device(DefaultScenario());
  EXPECT_EQ(device.Handle("INIT:E3A5\r", 0), kOkay);  // ndicapi's probe, byte for byte
  EXPECT_EQ(device.Handle("INIT \r", 0), kOkay);      // space form (NDI's sample, SAW)
  EXPECT_EQ(device.Handle("INIT\r", 0), kOkay);       // bare (PLUS over the network)
  EXPECT_EQ(device.Handle("init \r", 0), kOkay);      // case-insensitive
  EXPECT_EQ(device.Handle("VER:065EE", 0).substr(0, 14), "Polaris Vicra ");
  EXPECT_EQ(device.Handle("VER 5\r", 0), ndi::FormatAsciiReply("012"));
  EXPECT_EQ(device.Handle("APIREV \r", 0), "G.001.004A0C0\r");
  EXPECT_EQ(device.Handle("BEEP 2\r", 0), "1D4C1\r");
  EXPECT_EQ(device.Handle("TSTART 80\r", 0), kOkay);
  EXPECT_EQ(device.mode(), NdiMode::kTracking);
  EXPECT_EQ(device.Handle("TSTOP \r", 0), kOkay);
  EXPECT_EQ(device.Handle("RESET\r", 0), "RESETBE6F\r");
  const auto ver = ndi::DecodeVerReply(device.Handle(FormatCommand("VER", "4"), 0));
  ASSERT_TRUE(ver.ok());
  EXPECT_EQ(ver->freeze_tag, " Polaris Vicra Rev 007.004");
}

TEST(NdiDevice, AnswersErrorsAndKeepsServing) {
  NdiDevice device(DefaultScenario());
  EXPECT_EQ(device.Handle("INIT:0000\r", 0),
            ndi::FormatErrorReply(ndi::DeviceError::kBadCommandCrc));
  EXPECT_EQ(device.Handle("INIT:E3A5\r", 0), kOkay);
  EXPECT_EQ(device.Handle(FormatCommand("FROB", "1"), 0),
            ndi::FormatErrorReply(ndi::DeviceError::kInvalidCommand));
  EXPECT_EQ(device.Handle(std::string("\x01\xff#!", 4), 0),
            ndi::FormatErrorReply(ndi::DeviceError::kInvalidCommand));
  // Wrong mode, both ways (ERROR0C = 4E42).
  EXPECT_EQ(device.Handle(FormatCommand("TX", "0801"), 0), "ERROR0C4E42\r");
  EXPECT_EQ(device.Handle(FormatCommand("BX", "0801"), 0), "ERROR0C4E42\r");
  EXPECT_EQ(device.Handle(FormatCommand("TSTOP"), 0), "ERROR0C4E42\r");
  EXPECT_EQ(device.Handle(FormatCommand("TSTART"), 0), kOkay);
  EXPECT_EQ(device.Handle(FormatCommand("PHRQ", "*********1****"), 0), "ERROR0C4E42\r");
  EXPECT_EQ(device.Handle(FormatCommand("PHSR", "00"), 0), "ERROR0C4E42\r");
  EXPECT_EQ(device.Handle(FormatCommand("TSTART"), 0), "ERROR0C4E42\r");
  EXPECT_EQ(device.Handle(FormatCommand("INIT"), 0), kOkay);  // INIT works in every mode
  EXPECT_EQ(device.mode(), NdiMode::kSetup);
  // Invalid parameters.
  const auto error_code = [&](const std::string& line) {
    const auto reply = ndi::DecodeAsciiReply(device.Handle(line, 0));
    return reply.ok() ? -1 : reply.error().device_code;
  };
  EXPECT_EQ(error_code(FormatCommand("COMM", "90000")), 0x06);
  EXPECT_EQ(error_code(FormatCommand("PINIT", "07")), 0x08);  // never allocated
  EXPECT_EQ(error_code(FormatCommand("PHSR", "07")), 0x23);
  EXPECT_EQ(error_code(FormatCommand("BEEP", "0")), 0x23);
  EXPECT_EQ(error_code(FormatCommand("PHRQ", "*1")), 0x07);
  const auto handle =
      ndi::DecodePhrqReply(device.Handle(FormatCommand("PHRQ", "*********1****"), 0));
  ASSERT_TRUE(handle.ok());
  EXPECT_EQ(error_code(FormatCommand("PINIT", "01")), 0x0D);  // no definition written yet
  EXPECT_EQ(error_code(FormatCommand("PENA", "01D")), 0x0E);  // not initialised
  EXPECT_EQ(error_code(FormatCommand("PVWR", "01000012")), 0x23);
  EXPECT_EQ(device.Handle("INIT:E3A5\r", 0), kOkay);
  EXPECT_GE(device.errors(), 14);
}

// The device error code of a reply, or -1 when it is not ERRORxx.
int DeviceErrorCode(const std::string& reply) {
  const auto decoded = ndi::DecodeAsciiReply(reply);
  if (decoded.ok() || decoded.error().kind != ndi::DecodeError::Kind::kDeviceError) return -1;
  return decoded.error().device_code;
}

TEST(NdiDevice, SelectsTheMeasurementVolumeBySetOrVsel) {
  NdiDevice device(DefaultScenario());
  Client c{device};
  EXPECT_EQ(c.Send("INIT"), kOkay);
  EXPECT_EQ(device.selected_volume(), 1);
  EXPECT_EQ(ndi::DecodeAsciiReply(c.Send("GET", "Param.Tracking.Selected Volume"))->text,
            "Param.Tracking.Selected Volume=1");
  // The one volume of the model, in decimal and in 0x hex (API p.125).
  EXPECT_EQ(c.Send("SET", "Param.Tracking.Selected Volume=1"), kOkay);
  EXPECT_EQ(c.Send("SET", "Param.Tracking.Selected Volume=0x1"), kOkay);
  EXPECT_EQ(device.volumes_selected(), 2);
  // Out of range: ERROR36 from SET, ERROR24 from the deprecated VSEL; nothing changes.
  EXPECT_EQ(DeviceErrorCode(c.Send("SET", "Param.Tracking.Selected Volume=2")), 0x36);
  EXPECT_EQ(DeviceErrorCode(c.Send("SET", "Param.Tracking.Selected Volume=0")), 0x36);
  EXPECT_EQ(DeviceErrorCode(c.Send("VSEL", "2")), 0x24);
  EXPECT_EQ(DeviceErrorCode(c.Send("VSEL", "")), 0x24);
  EXPECT_EQ(c.Send("VSEL", "1"), kOkay);
  EXPECT_EQ(device.volumes_selected(), 3);
  EXPECT_EQ(device.selected_volume(), 1);
  // Other parameters do not exist here; GETINFO describes none (ERROR34).
  EXPECT_EQ(DeviceErrorCode(c.Send("SET", "Param.Tracking.Illuminator Rate=2")), 0x34);
  EXPECT_EQ(DeviceErrorCode(c.Send("GET", "Param.Tracking.Sensitivity")), 0x34);
  EXPECT_EQ(DeviceErrorCode(c.Send("GETINFO", "Param.Tracking.Available Volumes")), 0x34);
}

TEST(NdiDevice, RejectsACorruptToolDefinitionWithError40) {
  NdiDevice device(DefaultScenario());
  Client c{device};
  std::vector<std::uint8_t> rom = RomBytes("8700340");
  rom[100] ^= 0x01;  // a marker coordinate changed: the checksum no longer matches
  const std::uint8_t handle = c.LoadTool(rom);
  EXPECT_EQ(c.Send("PINIT", Hh(handle)),
            ndi::FormatErrorReply(ndi::DeviceError::kToolDefinitionError));
  // A short upload (only the first 64 bytes) is no definition either.
  const auto second = ndi::DecodePhrqReply(c.Send("PHRQ", "*********1****"));
  const std::vector<std::uint8_t> whole = RomBytes("8700340");
  const std::vector<std::uint8_t> head(whole.begin(), whole.begin() + 64);
  ASSERT_EQ(device.Handle(ndi::PvwrCommands(*second, head)[0], 0), kOkay);
  EXPECT_EQ(ndi::DecodeAsciiReply(c.Send("PINIT", Hh(*second))).error().device_code, 0x40);
}

TEST(NdiDevice, BringUpThenBxAndTxPosesAreWithinTheNoiseOfTheTruth) {
  NdiDevice device(DefaultScenario());
  Client c{device, 0.5};
  const std::vector<std::uint8_t> handles = BringUp(c);
  EXPECT_EQ(device.comm().baud, 115200);
  // Identity after PINIT: PHINF 0025 (tool info, part number, location), as PLUS reads it.
  c.device.Handle(FormatCommand("TSTOP"), c.t);
  const auto phinf = ndi::DecodePhinfReply(c.Send("PHINF", Hh(handles[1]) + "0025"), 0x25);
  ASSERT_TRUE(phinf.ok()) << phinf.error().message;
  EXPECT_EQ(ndi::TrimTrailing(*phinf->part_number), "8700340");
  EXPECT_EQ(phinf->tool_info->main_type, 0x02);
  EXPECT_EQ(c.Send("TSTART", "80"), kOkay);  // frame counter zeroed at t = 0.5

  const Scenario& scenario = device.scenario();
  double worst_mm = 0, worst_deg = 0;
  std::uint32_t previous_frame = 0;
  for (int i = 0; i < 40; ++i) {
    c.t = 0.5 + 0.05 * i;  // Vicra: one measurement per 50 ms
    const bool binary = i % 2 == 0;
    const std::string reply = c.Send(binary ? "BX" : "TX", "0801");
    const auto decoded = binary ? ndi::DecodeBxReply(Bytes(reply)) : ndi::DecodeTxReply(reply);
    ASSERT_TRUE(decoded.ok()) << decoded.error().message;
    ASSERT_EQ(decoded->handles.size(), 2u);
    const std::int64_t k = device.MeasurementIndexAt(c.t);
    for (std::size_t tool = 0; tool < 2; ++tool) {
      const ndi::HandleRecord* record = decoded->Find(handles[tool]);
      ASSERT_NE(record, nullptr);
      ASSERT_EQ(record->status, ndi::HandleStatus::kValid);
      EXPECT_EQ(record->port_status.bits, 0x31u);
      EXPECT_EQ(ToPoseStatus(*record), PoseStatus::kOk);
      const Rigid3 truth = scenario.ToolToTracker(tool, device.MeasurementTime(k));
      worst_mm =
          std::max(worst_mm, (record->tool_to_tracker.translation() - truth.translation()).norm());
      worst_deg = std::max(
          worst_deg, RotationAngleBetween(record->tool_to_tracker.linear(), truth.linear()) * 180 /
                         3.14159265358979);
      EXPECT_GT(record->rms_error_mm, 0.0);
      EXPECT_LT(record->rms_error_mm, 0.6);
      EXPECT_EQ(record->frame_number,
                static_cast<std::uint32_t>(3 * i));  // 60 Hz counter, 20 Hz data
    }
    if (i > 0) {
      EXPECT_GT(decoded->handles[0].frame_number, previous_frame);
    }
    previous_frame = decoded->handles[0].frame_number;
  }
  // Marker noise 0.25 mm RMS (3D) on 4 markers 50-150 mm apart: pose errors are a few tenths.
  EXPECT_LT(worst_mm, 1.0);
  EXPECT_LT(worst_deg, 1.0);
  EXPECT_GT(worst_mm, 0.005);  // and there is noise at all
  // Polling twice within one measurement gives the same measurement.
  EXPECT_EQ(device.Handle(FormatCommand("BX", "0801"), 1.001),
            device.Handle(FormatCommand("BX", "0801"), 1.02));
}

TEST(NdiDevice, OnlyLoadedToolsAreReportedAndADisabledHandleSaysSo) {
  NdiDevice device(DefaultScenario());
  Client c{device};
  const std::uint8_t stylus = c.LoadTool(RomBytes("8700340"));
  const std::string hh = Hh(stylus);
  EXPECT_EQ(c.Send("PINIT", hh), kOkay);
  EXPECT_EQ(c.Send("TSTART"), kOkay);
  auto reply = ndi::DecodeTxReply(c.Send("TX", "0801"));
  ASSERT_TRUE(reply.ok());
  ASSERT_EQ(reply->handles.size(), 1u);
  EXPECT_EQ(reply->handles[0].status, ndi::HandleStatus::kDisabled);  // initialised, not enabled
  EXPECT_EQ(c.Send("TSTOP"), kOkay);
  EXPECT_EQ(c.Send("PENA", hh + "D"), kOkay);
  EXPECT_EQ(c.Send("TSTART"), kOkay);
  reply = ndi::DecodeTxReply(c.Send("TX", "0801"));
  ASSERT_EQ(reply->handles.size(), 1u);
  EXPECT_EQ(reply->handles[0].status, ndi::HandleStatus::kValid);
  // Its pose is the stylus's (tool 1 of the default scene), not the reference's.
  const Rigid3 truth = device.scenario().ToolToTracker(1, 0);
  EXPECT_LT((reply->handles[0].tool_to_tracker.translation() - truth.translation()).norm(), 1.0);
  EXPECT_EQ(c.Send("TSTOP"), kOkay);
  EXPECT_EQ(c.Send("PDIS", hh), kOkay);
  EXPECT_EQ(c.Send("TSTART"), kOkay);
  const auto bx = ndi::DecodeBxReply(Bytes(c.Send("BX", "0801")));
  ASSERT_TRUE(bx.ok());
  EXPECT_EQ(bx->handles[0].status, ndi::HandleStatus::kDisabled);
  // PHF frees it; INIT frees everything.
  EXPECT_EQ(c.Send("TSTOP"), kOkay);
  EXPECT_EQ(c.Send("PHF", hh), kOkay);
  EXPECT_EQ(ndi::DecodePhsrReply(c.Send("PHSR", "00"))->size(), 0u);
}

Scenario OneStylus(std::unique_ptr<Motion> motion) {
  Scenario scenario = DefaultScenario();
  scenario.tools.resize(2);
  scenario.tools[1].motion = std::move(motion);
  return scenario;
}

TEST(NdiDevice, AToolLeavingTheVolumeIsFlaggedOrWithheld) {
  // The stylus moves from 0.95 m (inside the Vicra's volume) to 0.35 m (in front of its front
  // face at 0.557 m) and back, once each way per 4 s.
  const Rigid3 inside =
      FromRotationVector(Eigen::Vector3d(0, -1.5, 0), Eigen::Vector3d(0, 80, -950));
  Rigid3 outside = inside;
  outside.translation().z() = -350;
  NdiDevice device(OneStylus(MakeSweep(inside, outside, 4.0)));
  Client c{device};
  BringUp(c);
  const std::uint8_t stylus = 2;
  c.t = 0;
  auto in = ndi::DecodeBxReply(Bytes(c.Send("BX", "0801")));
  EXPECT_EQ(in->Find(stylus)->port_status.bits, 0x31u);
  c.t = 2.0;  // at the far end of the sweep
  auto out = ndi::DecodeBxReply(Bytes(c.Send("BX", "0801")));
  ASSERT_TRUE(out.ok());
  EXPECT_EQ(out->Find(stylus)->status, ndi::HandleStatus::kValid);  // 0800: reported, flagged
  EXPECT_EQ(out->Find(stylus)->port_status.bits, 0x71u);
  EXPECT_EQ(ToPoseStatus(*out->Find(stylus)), PoseStatus::kOutOfVolume);
  auto withheld = ndi::DecodeTxReply(c.Send("TX", "0001"));  // without 0800: MISSING
  ASSERT_TRUE(withheld.ok());
  EXPECT_EQ(withheld->Find(stylus)->status, ndi::HandleStatus::kMissing);
  EXPECT_EQ(withheld->Find(stylus)->port_status.bits, 0x71u);
  EXPECT_EQ(withheld->Find(1)->status, ndi::HandleStatus::kValid);  // the reference stays
  // The ground truth says the same.
  EXPECT_EQ(TruthFrame(device, device.MeasurementIndexAt(2.0)).transforms[1].status,
            PoseStatus::kOutOfVolume);
}

TEST(NdiDevice, ADroppedOutToolIsMissingThenBack) {
  Scenario scenario = DefaultScenario();
  scenario.tools[1].dropouts.push_back({1.0, 2.0});
  NdiDevice device(std::move(scenario));
  Client c{device};
  BringUp(c);
  for (const auto& [t, expected] :
       std::vector<std::pair<double, ndi::HandleStatus>>{{0.9, ndi::HandleStatus::kValid},
                                                         {1.5, ndi::HandleStatus::kMissing},
                                                         {2.1, ndi::HandleStatus::kValid}}) {
    c.t = t;
    const auto reply = ndi::DecodeTxReply(c.Send("TX", "0801"));
    ASSERT_TRUE(reply.ok());
    EXPECT_EQ(reply->Find(2)->status, expected) << t;
    EXPECT_EQ(reply->Find(1)->status, ndi::HandleStatus::kValid) << t;
    if (expected == ndi::HandleStatus::kMissing) {
      EXPECT_EQ(ToPoseStatus(*reply->Find(2)), PoseStatus::kMissing);
    }
  }
}

TEST(NdiDevice, InjectedBadCrcsAndTruncationsAreRejectedByTheCodec) {
  Scenario scenario = DefaultScenario();
  scenario.faults.bad_crc_fraction = 0.2;
  scenario.faults.truncated_fraction = 0.1;
  scenario.seed = 11;
  NdiDevice device(std::move(scenario));
  Client c{device};
  BringUp(c);
  int bad_crc = 0, truncated = 0, good = 0;
  constexpr int kPolls = 400;
  for (int i = 0; i < kPolls; ++i) {
    c.t = 0.05 * i;
    const bool binary = i % 2 == 0;
    const std::string reply = c.Send(binary ? "BX" : "TX", "0801");
    const auto decoded = binary ? ndi::DecodeBxReply(Bytes(reply)) : ndi::DecodeTxReply(reply);
    if (decoded.ok()) {
      ++good;
      EXPECT_EQ(decoded->handles.size(), 2u);
    } else if (decoded.error().kind == ndi::DecodeError::Kind::kBadCrc) {
      ++bad_crc;
    } else {
      EXPECT_EQ(decoded.error().kind, ndi::DecodeError::Kind::kTruncated)
          << decoded.error().message;
      ++truncated;
    }
  }
  EXPECT_EQ(bad_crc + truncated, device.corrupted_replies());
  // Binomial: 400 draws, p = 0.2 (sd 8) and 0.1 (sd 6); bounds at about 4 sd.
  EXPECT_NEAR(bad_crc, 80, 32);
  EXPECT_NEAR(truncated, 40, 24);
  EXPECT_EQ(good + bad_crc + truncated, kPolls);
  // Setup replies are never corrupted, so bring-up works.
  EXPECT_EQ(c.Send("TSTOP"), kOkay);
}

TEST(Scenario, ReadsAFileAndNamesTheFieldOfAMistake) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ostnav_scenario_test";
  std::filesystem::create_directories(dir);
  const std::string text = R"({
    "tracker": {"model": "vega", "frame_rate_hz": 120, "noise_rms_mm": 0.12},
    "seed": 3,
    "tools": [
      {"name": "Reference", "rom": "8700339.rom",
       "motion": {"type": "static", "pose": {"translation_mm": [0, 0, -1500]}}},
      {"name": "Stylus", "rom": "8700340.rom",
       "motion": {"type": "pivot", "pose": {"translation_mm": [50, 0, -1400],
                  "rotation_vector_deg": [0, -90, 0]}, "tip_mm": [0, 0, -160],
                  "cone_half_angle_deg": 20, "period_s": 4},
       "dropouts": [[1, 2]]}
    ],
    "faults": {"bad_crc_fraction": 0.05, "stall": {"at_s": 3, "seconds": 1},
               "close": {"at_s": 6, "seconds": 0.5}}
  })";
  const Scenario scenario = ParseScenario(text, dir / "scenario.json");
  EXPECT_EQ(scenario.tracker.name, "vega");
  EXPECT_DOUBLE_EQ(scenario.tracker.frame_rate_hz, 120);
  EXPECT_DOUBLE_EQ(scenario.tracker.marker_noise_rms_mm, 0.12);
  ASSERT_EQ(scenario.tools.size(), 2u);
  EXPECT_EQ(scenario.tools[1].geometry.part_number, "8700340");
  EXPECT_TRUE(scenario.tools[1].HiddenAt(1.5));
  EXPECT_FALSE(scenario.tools[1].HiddenAt(2.0));
  EXPECT_NEAR(scenario.ToolToTracker(0, 5).translation().z(), -1500, 1e-9);
  ASSERT_TRUE(scenario.faults.close.has_value());
  EXPECT_DOUBLE_EQ(scenario.faults.close->end_s, 6.5);

  const auto error_of = [&](std::string bad) {
    try {
      ParseScenario(bad, dir / "bad.json");
    } catch (const ConfigError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  std::string misspelt = text;
  misspelt.replace(misspelt.find("\"seed\""), 6, "\"sede\"");
  EXPECT_NE(error_of(misspelt).find("sede"), std::string::npos);
  std::string no_rom = text;
  no_rom.replace(no_rom.find("8700339.rom"), 11, "nonexist.rom");
  EXPECT_NE(error_of(no_rom).find("tools[0].rom"), std::string::npos) << error_of(no_rom);
  std::string bad_motion = text;
  bad_motion.replace(bad_motion.find("\"pivot\""), 7, "\"wobble\"");
  EXPECT_NE(error_of(bad_motion).find("tools[1].motion.type"), std::string::npos);
}

}  // namespace
}  // namespace ostnav::sim
