// The procedural phantom and the fiducial search on it: every screw found within 0.2 mm of its
// ground truth, no false positives; too few and ambiguous markers reported.
#include "preop/fiducials.h"
#include "preop/phantom.h"

#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <fstream>
#include <iostream>
#include <limits>

namespace ostnav::preop {
namespace {

// One phantom for the whole file: generating it is the slow part.
const Phantom& TestPhantom() {
  static const Phantom phantom = MakePelvisPhantom();
  return phantom;
}

TEST(PhantomTest, IsDeterministicForASeedAndHasTheStatedMaterials) {
  const Phantom& phantom = TestPhantom();
  PhantomOptions small;
  small.size = {40, 32, 24};
  small.spacing_mm = {5, 5, 5};
  const Phantom a = MakePelvisPhantom(small);
  const Phantom b = MakePelvisPhantom(small);
  EXPECT_EQ(a.ct.hu, b.ct.hu);
  small.seed = 9;
  EXPECT_NE(MakePelvisPhantom(small).ct.hu, a.ct.hu);

  // The corner is air, the centre of a screw titanium (within noise).
  EXPECT_NEAR(phantom.ct.hu.front(), kPhantomAirHu, 5 * phantom.options.noise_hu);
  ASSERT_EQ(phantom.screws.size(), 7u);
  for (const PhantomScrew& screw : phantom.screws) {
    const Eigen::Vector3d index = phantom.ct.geometry.LpsToIndex(screw.centre_lps_mm);
    EXPECT_GT(phantom.ct.At(static_cast<int>(std::round(index.x())),
                            static_cast<int>(std::round(index.y())),
                            static_cast<int>(std::round(index.z()))),
              1500.f)
        << "screw " << screw.id;
  }
  const nlohmann::json truth = nlohmann::json::parse(PhantomTruthJson(phantom));
  EXPECT_EQ(truth["coordinates"], "LPS");
  ASSERT_EQ(truth["screws"].size(), 7u);
  // models/phantom_truth.json is what the generator makes.
  std::ifstream file(std::string(OSTNAV_SOURCE_DIR) + "/models/phantom_truth.json");
  ASSERT_TRUE(file) << "models/phantom_truth.json";
  const nlohmann::json committed = nlohmann::json::parse(file);
  ASSERT_EQ(committed["screws"].size(), 7u);
  for (std::size_t s = 0; s < 7; ++s) {
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(committed["screws"][s]["centre_lps_mm"][a].get<double>(),
                  truth["screws"][s]["centre_lps_mm"][a].get<double>(), 1e-9);
    }
  }
}

TEST(FiducialTest, FindsEveryScrewOfThePhantomWithin0_2mmAndNothingElse) {
  const Phantom& phantom = TestPhantom();
  const FiducialSearch search = FindFiducials(phantom.ct);
  EXPECT_EQ(search.problem, "");
  ASSERT_EQ(search.fiducials.size(), phantom.screws.size()) << "no false positives, none missed";
  double worst = 0;
  for (const PhantomScrew& screw : phantom.screws) {
    double nearest = std::numeric_limits<double>::infinity();
    for (const FiducialCandidate& found : search.fiducials) {
      nearest = std::min(nearest, (found.position_lps_mm - screw.centre_lps_mm).norm());
    }
    EXPECT_LT(nearest, 0.2) << "screw " << screw.id;
    worst = std::max(worst, nearest);
  }
  std::cout << "worst fiducial error " << worst << " mm\n";
  for (const FiducialCandidate& found : search.fiducials) {
    EXPECT_GT(found.volume_mm3, 2.0);
    EXPECT_LT(found.elongation, 6.0);
  }
}

TEST(FiducialTest, ReportsTooFewMarkers) {
  PhantomOptions options;
  options.size = {80, 64, 42};
  options.spacing_mm = {2.5, 2.5, 3.0};
  options.screw_count = 2;
  const Phantom phantom = MakePelvisPhantom(options);
  FiducialOptions search_options;
  search_options.threshold_hu = 1500;
  const FiducialSearch search = FindFiducials(phantom.ct, search_options);
  EXPECT_NE(search.problem.find("too few"), std::string::npos) << search.problem;
}

TEST(FiducialTest, ReportsTwoMarkersTooCloseAsAmbiguous) {
  CtVolume ct;
  ct.geometry.size = {40, 40, 40};
  ct.geometry.spacing_mm = {1, 1, 1};
  ct.hu.assign(ct.geometry.VoxelCount(), 0.f);
  // Four 3 x 3 x 3 beads, two of them 4 mm apart.
  const int centres[4][3] = {{8, 8, 8}, {30, 10, 10}, {10, 30, 20}, {14, 30, 20}};
  for (const auto& c : centres) {
    for (int k = -1; k <= 1; ++k) {
      for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) {
          ct.hu[ct.geometry.Offset(c[0] + i, c[1] + j, c[2] + k)] = 3000.f;
        }
      }
    }
  }
  const FiducialSearch search = FindFiducials(ct);
  EXPECT_EQ(search.fiducials.size(), 4u);
  EXPECT_NE(search.problem.find("ambiguous"), std::string::npos) << search.problem;
}

}  // namespace
}  // namespace ostnav::preop
