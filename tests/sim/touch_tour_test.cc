// The touch tour (sim/touch_tour.h): the tip in each stop for its dwell, the shaft along the
// stop's direction, rocking about the tip, smooth moves, looping; and its scenario JSON.
#include "sim/touch_tour.h"

#include "core/config_reader.h"
#include "sim/scenario.h"

#include <gtest/gtest.h>

#include <filesystem>

namespace ostnav::sim {
namespace {

const Eigen::Vector3d kTip(12.5, -4.0, -158.0);

std::vector<TourStop> Stops() {
  return {{Eigen::Vector3d(0, 0, -1500), Eigen::Vector3d(0, 0, 1), 1.0, 12.0},
          {Eigen::Vector3d(40, 10, -1520), Eigen::Vector3d(0.2, 0, 1), 0.5, 0.0}};
}

Eigen::Vector3d TipAt(const Motion& motion, double t) {
  return motion.ToolToTracker(t) * kTip;
}
Eigen::Vector3d ShaftAt(const Motion& motion, double t) {
  return motion.ToolToTracker(t).linear() * -kTip.normalized();
}

TEST(TouchTour, HoldsTheTipInEachStopWithTheShaftAlongIt) {
  TourTiming timing;
  timing.start_s = 2.0;
  timing.move_s = 0.3;
  const auto tour = MakeTouchTour(Stops(), kTip, timing);
  // Waiting well above the first stop (more than a hole's 20 mm far gate).
  EXPECT_GT((TipAt(*tour, 1.0) - Stops()[0].tip_in_tracker).norm(), 30.0);
  // Stop 0 from 2.3 s to 3.3 s: the tip fixed while the shaft rocks up to 12 degrees.
  double max_rock_deg = 0;
  for (double t = 2.3; t < 3.3; t += 0.01) {
    EXPECT_NEAR((TipAt(*tour, t) - Stops()[0].tip_in_tracker).norm(), 0, 1e-9) << t;
    const double rock = std::acos(std::min(1.0, ShaftAt(*tour, t).dot(Eigen::Vector3d::UnitZ())));
    max_rock_deg = std::max(max_rock_deg, rock * 180 / M_PI);
  }
  EXPECT_NEAR(max_rock_deg, 12.0, 0.2);
  // Stop 1 from 3.6 s to 4.1 s: still, the shaft exactly along the stop's direction.
  for (double t = 3.6; t < 4.1; t += 0.01) {
    EXPECT_NEAR((TipAt(*tour, t) - Stops()[1].tip_in_tracker).norm(), 0, 1e-9) << t;
    EXPECT_NEAR((ShaftAt(*tour, t) - Stops()[1].shaft_in_tracker.normalized()).norm(), 0, 1e-9);
  }
  // Without loop it stays in the last stop.
  EXPECT_NEAR((TipAt(*tour, 100) - Stops()[1].tip_in_tracker).norm(), 0, 1e-9);
  // No jumps: 1 ms apart, the tip never moves more than a millimetre.
  for (double t = 0; t < 5; t += 0.001) {
    ASSERT_LT((TipAt(*tour, t + 0.001) - TipAt(*tour, t)).norm(), 1.0) << t;
  }
}

TEST(TouchTour, LoopsOverTheStops) {
  TourTiming timing;
  timing.start_s = 1.0;
  timing.move_s = 0.3;
  timing.loop = true;
  const auto tour = MakeTouchTour(Stops(), kTip, timing);
  const double cycle = 0.3 + 1.0 + 0.3 + 0.5;
  for (double t = 1.5; t < 1.5 + cycle; t += 0.05) {
    EXPECT_NEAR((TipAt(*tour, t + cycle) - TipAt(*tour, t)).norm(), 0, 1e-9) << t;
  }
  for (double t = 1.0 + cycle - 0.01; t < 1.0 + cycle + 0.4; t += 0.001) {  // the wrap is smooth
    ASSERT_LT((TipAt(*tour, t + 0.001) - TipAt(*tour, t)).norm(), 1.0) << t;
  }
  EXPECT_THROW(MakeTouchTour({}, kTip, timing), std::invalid_argument);
  EXPECT_THROW(MakeTouchTour(Stops(), Eigen::Vector3d::Zero(), timing), std::invalid_argument);
}

TEST(TouchTour, IsAScenarioMotion) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "ostnav_tour_test";
  std::filesystem::create_directories(dir);
  const Scenario s = ParseScenario(R"({"tracker": {"model": "vega"}, "tools": [
      {"name": "Stylus", "rom": "8700340.rom", "motion": {"type": "touch_tour",
       "tip_mm": [12.5, -4.0, -158.0], "move_s": 0.3, "start_s": 1, "loop": true,
       "stops": [{"point_mm": [0, 0, -1500], "shaft": [0, 0, 1], "dwell_s": 1, "rock_deg": 12},
                 {"point_mm": [40, 10, -1520], "shaft": [0.2, 0, 1], "dwell_s": 0.5}]}}]})",
                                   dir / "scenario.json");
  EXPECT_NEAR((s.ToolToTracker(0, 2.8) * kTip - Stops()[1].tip_in_tracker).norm(), 0, 1e-9);
  EXPECT_THROW(ParseScenario(R"({"tracker": {"model": "vega"}, "tools": [
      {"name": "Stylus", "rom": "8700340.rom", "motion": {"type": "touch_tour",
       "tip_mm": [12.5, -4.0, -158.0], "move_s": 0.3,
       "stops": [{"point_mm": [0, 0, -1500], "shaft": [0, 0, 0], "dwell_s": 1}]}}]})",
                             dir / "scenario.json"),
               ConfigError);
}

}  // namespace
}  // namespace ostnav::sim
