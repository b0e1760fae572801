// The device set's "fusion" section (core/device_set_config.h): a fused output and its sources
// load with their defaults; each kind of mistake is refused with the field path and the reason.
#include "core/config_reader.h"
#include "core/device_set_config.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <string>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

const fs::path kFile = fs::path(OSTNAV_SOURCE_DIR) / "configs" / "fusion-test.json";

// Two NDI devices on TCP (the config does not look at device kinds for fusion) and `fusion`.
std::string Text(const std::string& fusion, const std::string& ndi_extra = "") {
  std::string json = R"({"devices": [
      {"name": "Polaris", "type": "ndi", "model": "vicra", "transport": "tcp",
       "tcp": {"host": "127.0.0.1"})";
  json += ndi_extra;
  json += R"(},
      {"name": "Vega", "type": "ndi", "model": "vega", "transport": "tcp",
       "tcp": {"host": "127.0.0.1", "port": 8766}}])";
  if (!fusion.empty()) json += R"(, "fusion": )" + fusion;
  json += "}";
  return json;
}

ConfigError Refused(const std::string& text) {
  try {
    ParseDeviceSetConfig(text, kFile);
  } catch (const ConfigError& e) {
    return e;
  }
  ADD_FAILURE() << "accepted: " << text;
  return ConfigError("", "", "");
}

TEST(FusionConfig, ReadsOutputsSourcesAndDefaults) {
  const DeviceSetConfig config = ParseDeviceSetConfig(Text(R"([{"output": "ReferenceToTracker",
                "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"},
                            {"device": "Vega", "transform": "ReferenceTagsToCamA"}]},
               {"output": "StylusToTracker", "handover_s": 0,
                "sources": [{"device": "Vega", "transform": "StylusToTracker"}]}])",
                                                           R"(, "marker_noise_rms_mm": 0.3)"),
                                                      kFile);
  ASSERT_EQ(config.fusion.size(), 2u);
  EXPECT_EQ(config.fusion[0].output.ToString(), "ReferenceToTracker");
  ASSERT_EQ(config.fusion[0].sources.size(), 2u);
  EXPECT_EQ(config.fusion[0].sources[1].device, "Vega");
  EXPECT_EQ(config.fusion[0].sources[1].transform.ToString(), "ReferenceTagsToCamA");
  EXPECT_EQ(config.fusion[0].handover_s, 1.0);
  EXPECT_EQ(config.fusion[1].handover_s, 0.0);
  EXPECT_EQ(config.devices[0].ndi->marker_noise_rms_mm, 0.3);
  EXPECT_FALSE(config.devices[1].ndi->marker_noise_rms_mm.has_value());
  EXPECT_TRUE(ParseDeviceSetConfig(Text(""), kFile).fusion.empty());
}

TEST(FusionConfig, RefusesMistakesWithTheFieldAndTheReason) {
  struct Case {
    std::string fusion;
    std::string field;
    std::string reason;
  };
  const Case cases[] = {
      {R"([{"output": "ReferenceToTracker", "sources": []}])", "fusion[0].sources",
       "at least one source"},
      {R"([{"output": "ReferenceToTracker",
            "sources": [{"device": "CamB", "transform": "ReferenceToTracker"}]}])",
       "fusion[0].sources[0].device", "no device is named \"CamB\""},
      {R"([{"output": "Reference",
            "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"}]}])",
       "fusion[0].output", "VcsToHMD"},
      {R"([{"output": "ReferenceToTracker",
            "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"},
                        {"device": "Polaris", "transform": "ReferenceToTracker"}]}])",
       "fusion[0].sources[1]", "already listed at fusion[0].sources[0]"},
      {R"([{"output": "ReferenceToTracker",
            "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"}]},
           {"output": "TrackerToReference",
            "sources": [{"device": "Vega", "transform": "ReferenceToTracker"}]}])",
       "fusion[1].output", "already fused at fusion[0]"},
      {R"([{"output": "ReferenceToTracker",
            "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"}]},
           {"output": "StylusToTracker",
            "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"}]}])",
       "fusion[1]", "already feeds the output at fusion[0]"},
      {R"([{"output": "ReferenceToTracker", "handover_s": -1,
            "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"}]}])",
       "fusion[0].handover_s", "out of range"},
      {R"([{"output": "ReferenceToTracker", "handover": 1,
            "sources": [{"device": "Polaris", "transform": "ReferenceToTracker"}]}])",
       "fusion[0].handover", "unknown key"},
  };
  for (const Case& c : cases) {
    const ConfigError error = Refused(Text(c.fusion));
    EXPECT_EQ(error.field_path(), c.field) << error.what();
    EXPECT_NE(error.reason().find(c.reason), std::string::npos) << error.what();
  }
  const ConfigError noise = Refused(Text("", R"(, "marker_noise_rms_mm": 0)"));
  EXPECT_EQ(noise.field_path(), "devices[0].marker_noise_rms_mm") << noise.what();
}

}  // namespace
}  // namespace ostnav
