// The transform repository: paths, inversion, time, status, refusals, persistence, threads.
#include "core/transform_repository.h"

#include "core/atomic_file.h"
#include "core/logging.h"
#include "core/pose_covariance.h"

#include <gtest/gtest.h>

#include <unistd.h>
#include <atomic>
#include <cmath>
#include <filesystem>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

double MaxDifference(const Rigid3& a, const Rigid3& b) {
  return (a.matrix() - b.matrix()).cwiseAbs().maxCoeff();
}

TimedPose Sample(const Rigid3& transform, double timestamp_s, PoseStatus status = PoseStatus::kOk) {
  TimedPose pose;
  pose.transform = transform;
  pose.timestamp_s = timestamp_s;
  pose.status = status;
  return pose;
}

// The message of the TransformRepositoryError that `action` throws (fails the test if none).
template <typename Action>
std::string ErrorOf(Action action) {
  try {
    action();
  } catch (const TransformRepositoryError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no TransformRepositoryError";
  return {};
}

bool Contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

// The operating room of S1: a stylus and a patient reference seen by the tracker, a CT image
// registered to the reference, and an HMD tracked by the same tracker.
//   StylusTip -> Stylus -> Tracker <- Reference <- Image;   HMD -> Tracker
class TransformRepositoryPaths : public ::testing::Test {
 protected:
  void SetUp() override {
    repo.SetStatic("StylusTipToStylus", tip_to_stylus);
    repo.SetStatic("ImageToReference", image_to_reference);
    repo.DeclareLive("StylusToTracker", 0.1);
    repo.DeclareLive("ReferenceToTracker", 0.1);
    repo.DeclareLive("HMDToTracker", 0.1);
    repo.UpdateLive("StylusToTracker", Sample(stylus_to_tracker, 10.00));
    repo.UpdateLive("ReferenceToTracker", Sample(reference_to_tracker, 9.98));
    repo.UpdateLive("HMDToTracker", Sample(hmd_to_tracker, 10.01));
  }

  const Rigid3 tip_to_stylus =
      FromRotationVector(Eigen::Vector3d(0.01, -0.02, 0.3), Eigen::Vector3d(1.2, -0.5, 160.3));
  const Rigid3 image_to_reference =
      FromRotationVector(Eigen::Vector3d(1.2, 0.3, -0.4), Eigen::Vector3d(-80, 25, 310));
  const Rigid3 stylus_to_tracker =
      FromRotationVector(Eigen::Vector3d(0.4, -1.1, 0.7), Eigen::Vector3d(120, -45, -1450));
  const Rigid3 reference_to_tracker =
      FromRotationVector(Eigen::Vector3d(-0.2, 0.5, 2.1), Eigen::Vector3d(-60, 30, -1510));
  const Rigid3 hmd_to_tracker =
      FromRotationVector(Eigen::Vector3d(2.0, 0.1, -0.3), Eigen::Vector3d(400, 900, -600));
  TransformRepository repo;
};

TEST_F(TransformRepositoryPaths, StylusTipToReferenceIsTheS1Composition) {
  const TransformResult result = repo.Get("StylusTip", "Reference", 10.05);
  ASSERT_TRUE(result.ok()) << result.reason;
  const Rigid3 expected = reference_to_tracker.inverse() * stylus_to_tracker * tip_to_stylus;
  EXPECT_LT(MaxDifference(result.pose.transform, expected), 1e-9);
  EXPECT_EQ(result.PathText(), "StylusTip -> Stylus -> Tracker -> Reference");
  EXPECT_EQ(result.reason, "");
  // The oldest live part: ReferenceToTracker at 9.98 s.
  EXPECT_DOUBLE_EQ(result.pose.timestamp_s, 9.98);
  // The same through a TransformName.
  const TransformResult by_name = repo.Get(TransformName::Parse("StylusTipToReference"), 10.05);
  EXPECT_EQ(MaxDifference(by_name.pose.transform, result.pose.transform), 0.0);
}

TEST_F(TransformRepositoryPaths, AnyPairAlongTheGraphMatchesHandComposedMatrices) {
  const Rigid3 tip_to_image = image_to_reference.inverse() * reference_to_tracker.inverse() *
                              stylus_to_tracker * tip_to_stylus;
  EXPECT_LT(MaxDifference(repo.Get("StylusTip", "Image", 10.05).pose.transform, tip_to_image),
            1e-9);
  EXPECT_LT(
      MaxDifference(repo.Get("Image", "StylusTip", 10.05).pose.transform, tip_to_image.inverse()),
      1e-9);
  const Rigid3 image_to_hmd = hmd_to_tracker.inverse() * reference_to_tracker * image_to_reference;
  const TransformResult result = repo.Get("Image", "HMD", 10.05);
  EXPECT_LT(MaxDifference(result.pose.transform, image_to_hmd), 1e-9);
  EXPECT_EQ(result.PathText(), "Image -> Reference -> Tracker -> HMD");
  // Walking a single edge backwards is its inverse.
  EXPECT_LT(MaxDifference(repo.Get("Tracker", "Stylus", 10.05).pose.transform,
                          stylus_to_tracker.inverse()),
            1e-12);
  // A frame to itself is the identity.
  const TransformResult same = repo.Get("Tracker", "Tracker", 10.05);
  EXPECT_TRUE(same.ok());
  EXPECT_EQ(MaxDifference(same.pose.transform, Rigid3::Identity()), 0.0);
}

TEST_F(TransformRepositoryPaths, StaticOnlyPathHasTheQueryTime) {
  repo.SetStatic("NeedleTipToNeedle", tip_to_stylus);
  const TransformResult result = repo.Get("StylusTip", "Stylus", 42.0);
  EXPECT_TRUE(result.ok());
  EXPECT_EQ(result.pose.timestamp_s, 42.0);
}

TEST_F(TransformRepositoryPaths, FramesAndNamesAreListed) {
  EXPECT_EQ(repo.Frames(), (std::vector<std::string>{"HMD", "Image", "Reference", "Stylus",
                                                     "StylusTip", "Tracker"}));
  EXPECT_EQ(repo.Names(),
            (std::vector<std::string>{"HMDToTracker", "ImageToReference", "ReferenceToTracker",
                                      "StylusTipToStylus", "StylusToTracker"}));
  const std::string text = repo.Describe();
  EXPECT_TRUE(Contains(text, "StylusTipToStylus: static\n")) << text;
  EXPECT_TRUE(Contains(text,
                       "StylusToTracker: live, validity 0.100 s, 1/1024 samples, latest at "
                       "10.000 s OK\n"))
      << text;
}

TEST_F(TransformRepositoryPaths, NoPathIsInvalidWithAReason) {
  repo.SetStatic("PhantomToCamera", Rigid3::Identity());
  const TransformResult result = repo.Get("Phantom", "Tracker", 10.05);
  EXPECT_EQ(result.pose.status, PoseStatus::kInvalid);
  EXPECT_EQ(result.reason, "no path from Phantom to Tracker");
  const TransformResult unknown = repo.Get("Stylus", "Robot", 10.05);
  EXPECT_EQ(unknown.pose.status, PoseStatus::kInvalid);
  EXPECT_EQ(unknown.reason, "no path from Stylus to Robot: frame Robot is unknown");
}

TEST_F(TransformRepositoryPaths, StalenessBoundaries) {
  // StylusToTracker's sample is at 10.00 s, validity 0.1 s; ReferenceToTracker is at 9.98 s.
  const TransformResult inside = repo.Get("Stylus", "Tracker", 10.099);
  EXPECT_TRUE(inside.ok()) << inside.reason;
  const TransformResult outside = repo.Get("Stylus", "Tracker", 10.101);
  EXPECT_EQ(outside.pose.status, PoseStatus::kMissing);
  EXPECT_EQ(outside.reason, "StylusToTracker is stale: last update 0.101 s ago, validity 0.100 s");
  // The pose is still the last one (for display as "stale"), never reported OK.
  EXPECT_LT(MaxDifference(outside.pose.transform, stylus_to_tracker), 1e-15);

  // A path is judged by its oldest part: the reference goes stale first.
  const TransformResult path = repo.Get("StylusTip", "Reference", 10.085);
  EXPECT_EQ(path.pose.status, PoseStatus::kMissing);
  EXPECT_EQ(path.reason, "ReferenceToTracker is stale: last update 0.105 s ago, validity 0.100 s");
  EXPECT_TRUE(repo.Get("StylusTip", "Reference", 10.075).ok());
}

TEST_F(TransformRepositoryPaths, StatusPropagatesAlongThePath) {
  repo.UpdateLive("ReferenceToTracker", Sample(reference_to_tracker, 10.02, PoseStatus::kMissing));
  const TransformResult result = repo.Get("StylusTip", "Image", 10.05);
  EXPECT_EQ(result.pose.status, PoseStatus::kMissing);
  EXPECT_EQ(result.reason, "ReferenceToTracker is MISSING");
  // The HMD path does not pass the reference: still OK.
  EXPECT_TRUE(repo.Get("StylusTip", "HMD", 10.05).ok());

  repo.UpdateLive("StylusToTracker",
                  Sample(stylus_to_tracker, 10.03, PoseStatus::kPartiallyOutOfVolume));
  const TransformResult partial = repo.Get("StylusTip", "HMD", 10.05);
  EXPECT_EQ(partial.pose.status, PoseStatus::kPartiallyOutOfVolume);
  EXPECT_EQ(partial.reason, "StylusToTracker is PARTIALLY_OUT_OF_VOLUME");
  // Both reasons, the most severe status.
  const TransformResult both = repo.Get("StylusTip", "Reference", 10.05);
  EXPECT_EQ(both.pose.status, PoseStatus::kMissing);
  EXPECT_EQ(both.reason,
            "StylusToTracker is PARTIALLY_OUT_OF_VOLUME; ReferenceToTracker is MISSING");
}

TEST(TransformRepository, LiveTransformWithoutSampleIsMissing) {
  TransformRepository repo;
  repo.DeclareLive("StylusToTracker", 0.1);
  const TransformResult result = repo.Get("Stylus", "Tracker", 1.0);
  EXPECT_EQ(result.pose.status, PoseStatus::kMissing);
  EXPECT_EQ(result.reason, "StylusToTracker has no sample yet");
  EXPECT_EQ(repo.GetAt("Stylus", "Tracker", 1.0).reason, "StylusToTracker has no sample yet");
}

TEST(TransformRepository, CovariancePropagatesWhenEveryPartHasOne) {
  TransformRepository repo;
  const Rigid3 tip_to_stylus = FromRotationVector({0.0, 0.1, 0.2}, {1, 2, 160});
  const Rigid3 stylus_to_tracker = FromRotationVector({0.3, -0.4, 1.0}, {100, -20, -1400});
  const Rigid3 reference_to_tracker = FromRotationVector({-1.0, 0.2, 0.1}, {-50, 10, -1500});
  PoseCovariance tip_cov = PoseCovariance::Zero();
  tip_cov.diagonal() << 0, 0, 0, 0.04, 0.04, 0.09;
  PoseCovariance stylus_cov = PoseCovariance::Identity() * 1e-4;
  stylus_cov.bottomRightCorner<3, 3>() *= 400;
  PoseCovariance reference_cov = stylus_cov * 2;
  reference_cov(0, 4) = reference_cov(4, 0) = 1e-4;

  repo.SetStatic("StylusTipToStylus", tip_to_stylus, tip_cov);
  repo.DeclareLive("StylusToTracker", 1.0);
  repo.DeclareLive("ReferenceToTracker", 1.0);
  TimedPose stylus = Sample(stylus_to_tracker, 5.0);
  stylus.covariance = stylus_cov;
  repo.UpdateLive("StylusToTracker", stylus);
  TimedPose reference = Sample(reference_to_tracker, 5.0);
  reference.covariance = reference_cov;
  repo.UpdateLive("ReferenceToTracker", reference);

  // tip_to_reference = tracker_to_reference * stylus_to_tracker * tip_to_stylus.
  const PoseCovariance tip_to_tracker_cov =
      ComposeCovariance(stylus_to_tracker, stylus_cov, tip_cov);
  const PoseCovariance expected =
      ComposeCovariance(reference_to_tracker.inverse(),
                        InverseCovariance(reference_to_tracker, reference_cov), tip_to_tracker_cov);
  const TransformResult result = repo.Get("StylusTip", "Reference", 5.1);
  ASSERT_TRUE(result.pose.covariance.has_value());
  EXPECT_LT((*result.pose.covariance - expected).cwiseAbs().maxCoeff(), 1e-12 * expected.norm());

  // A part without covariance: no covariance for the whole.
  repo.UpdateLive("ReferenceToTracker", Sample(reference_to_tracker, 5.05));
  EXPECT_FALSE(repo.Get("StylusTip", "Reference", 5.1).pose.covariance.has_value());
  EXPECT_TRUE(repo.Get("StylusTip", "Tracker", 5.1).pose.covariance.has_value());
}

TEST(TransformRepository, RefusesADefinitionThatClosesACycle) {
  TransformRepository repo;
  repo.SetStatic("AToB", Rigid3::Identity());
  repo.DeclareLive("BToC", 0.1);
  const std::string message = ErrorOf([&] { repo.SetStatic("CToA", Rigid3::Identity()); });
  EXPECT_EQ(message,
            "defining CToA would close a cycle: the frames are already connected by C -> B -> A");
  EXPECT_TRUE(Contains(ErrorOf([&] { repo.DeclareLive("AToC", 0.1); }), "would close a cycle"));
  EXPECT_TRUE(Contains(ErrorOf([&] { repo.SetStatic("AToA", Rigid3::Identity()); }),
                       "maps a frame onto itself"));
  EXPECT_EQ(repo.Names(), (std::vector<std::string>{"AToB", "BToC"}));
}

TEST(TransformRepository, InverseNameIsTheSameEdge) {
  TransformRepository repo;
  const Rigid3 a_to_b = FromRotationVector({0.1, 0.2, 0.3}, {10, 20, 30});
  repo.SetStatic("AToB", a_to_b);
  // Setting BToA replaces the same edge with the inverse.
  const Rigid3 b_to_a = FromRotationVector({-0.5, 0.0, 0.2}, {-3, 4, 5});
  repo.SetStatic("BToA", b_to_a);
  EXPECT_EQ(repo.Names(), (std::vector<std::string>{"AToB"}));
  EXPECT_LT(MaxDifference(repo.Get("A", "B", 0).pose.transform, b_to_a.inverse()), 1e-12);
  EXPECT_LT(MaxDifference(repo.Get("B", "A", 0).pose.transform, b_to_a), 1e-12);

  // A live edge can be fed through its inverse name too.
  repo.DeclareLive("CToB", 1.0);
  const Rigid3 b_to_c = FromRotationVector({0.0, 0.7, 0.0}, {0, 0, 100});
  repo.UpdateLive("BToC", Sample(b_to_c, 1.0));
  EXPECT_LT(MaxDifference(repo.Get("C", "B", 1.0).pose.transform, b_to_c.inverse()), 1e-12);
}

TEST(TransformRepository, RefusesKindChangesAndUndeclaredUpdates) {
  TransformRepository repo;
  repo.SetStatic("StylusTipToStylus", Rigid3::Identity());
  repo.DeclareLive("StylusToTracker", 0.1);
  EXPECT_EQ(ErrorOf([&] { repo.SetStatic("TrackerToStylus", Rigid3::Identity()); }),
            "TrackerToStylus cannot be set static: StylusToTracker is a live transform");
  EXPECT_EQ(ErrorOf([&] { repo.DeclareLive("StylusToStylusTip", 0.1); }),
            "StylusToStylusTip cannot be declared live: StylusTipToStylus is already defined as "
            "static");
  EXPECT_EQ(ErrorOf([&] { repo.DeclareLive("StylusToTracker", 0.2); }),
            "StylusToTracker cannot be declared live: StylusToTracker is already defined as live");
  EXPECT_EQ(ErrorOf([&] { repo.UpdateLive("ReferenceToTracker", Sample(Rigid3::Identity(), 1)); }),
            "ReferenceToTracker is not a declared live transform");
  EXPECT_EQ(ErrorOf([&] { repo.UpdateLive("StylusTipToStylus", Sample(Rigid3::Identity(), 1)); }),
            "StylusTipToStylus is not a declared live transform (it is static)");
  EXPECT_TRUE(Contains(ErrorOf([&] { repo.DeclareLive("HMDToTracker", 0.0); }),
                       "validity window must be positive"));
  EXPECT_TRUE(
      Contains(ErrorOf([&] { repo.DeclareLive("HMDToTracker", 0.1, 1); }), "at least 2 samples"));
  EXPECT_TRUE(Contains(ErrorOf([&] { repo.SetStatic("StylusTracker", Rigid3::Identity()); }),
                       "no 'To' followed by an upper-case letter"));
}

TEST(TransformRepository, RefusesNonFiniteAndNonRigidTransforms) {
  TransformRepository repo;
  repo.DeclareLive("StylusToTracker", 0.1);
  Rigid3 not_finite = Rigid3::Identity();
  not_finite.translation().x() = NAN;
  EXPECT_EQ(ErrorOf([&] { repo.UpdateLive("StylusToTracker", Sample(not_finite, 1)); }),
            "StylusToTracker: matrix has a number that is not finite");
  Rigid3 scaled = Rigid3::Identity();
  scaled.linear() *= 1.01;
  EXPECT_TRUE(Contains(ErrorOf([&] { repo.SetStatic("TipToStylus", scaled); }),
                       "TipToStylus: rotation is not orthonormal"));
  Rigid3 reflection = Rigid3::Identity();
  reflection.linear()(2, 2) = -1;
  EXPECT_TRUE(Contains(ErrorOf([&] { repo.SetStatic("TipToStylus", reflection); }), "reflection"));
  TimedPose bad_covariance = Sample(Rigid3::Identity(), 1);
  bad_covariance.covariance = PoseCovariance::Identity();
  (*bad_covariance.covariance)(0, 5) = 1;
  EXPECT_TRUE(Contains(ErrorOf([&] { repo.UpdateLive("StylusToTracker", bad_covariance); }),
                       "covariance is not symmetric"));
  EXPECT_TRUE(Contains(
      ErrorOf([&] { repo.UpdateLive("StylusToTracker", Sample(Rigid3::Identity(), INFINITY)); }),
      "timestamp is not finite"));
  repo.UpdateLive("StylusToTracker", Sample(Rigid3::Identity(), 2.0));
  EXPECT_EQ(ErrorOf([&] { repo.UpdateLive("StylusToTracker", Sample(Rigid3::Identity(), 2.0)); }),
            "StylusToTracker: timestamp 2 s does not increase (latest 2 s)");
  // Nothing refused was stored.
  EXPECT_EQ(repo.Names(), (std::vector<std::string>{"StylusToTracker"}));
  EXPECT_TRUE(Contains(repo.Describe(), "1/1024 samples"));
}

// TransformRepositoryInterpolation between two samples of a rotation about one axis: slerp is then
// exact in closed form (the angle is interpolated linearly about the same axis).
class TransformRepositoryInterpolation : public ::testing::Test {
 protected:
  void SetUp() override { repo.DeclareLive("StylusToTracker", 0.1); }

  Rigid3 About(double angle_deg, const Eigen::Vector3d& translation) const {
    return FromRotationVector(axis * RadiansFromDegrees(angle_deg), translation);
  }

  const Eigen::Vector3d axis = Eigen::Vector3d(1, 2, 3).normalized();
  TransformRepository repo;
};

TEST_F(TransformRepositoryInterpolation, HalfwayBetweenTwoRotationsAboutAnAxis) {
  repo.UpdateLive("StylusToTracker", Sample(About(30, {0, 0, 0}), 1.0));
  repo.UpdateLive("StylusToTracker", Sample(About(38, {10, -4, 2}), 1.2));
  const TransformResult half = repo.GetAt("Stylus", "Tracker", 1.1);
  ASSERT_TRUE(half.ok()) << half.reason;
  EXPECT_LT(MaxDifference(half.pose.transform, About(34, {5, -2, 1})), 1e-12);
  EXPECT_DOUBLE_EQ(half.pose.timestamp_s, 1.1);
  const TransformResult quarter = repo.GetAt("Stylus", "Tracker", 1.05);
  EXPECT_LT(MaxDifference(quarter.pose.transform, About(32, {2.5, -1, 0.5})), 1e-12);
  // At a sample's own time: that sample.
  EXPECT_LT(
      MaxDifference(repo.GetAt("Stylus", "Tracker", 1.2).pose.transform, About(38, {10, -4, 2})),
      1e-15);
  EXPECT_LT(
      MaxDifference(repo.GetAt("Stylus", "Tracker", 1.0).pose.transform, About(30, {0, 0, 0})),
      1e-15);
  // Inverted when walked backwards.
  EXPECT_LT(MaxDifference(repo.GetAt("Tracker", "Stylus", 1.1).pose.transform,
                          About(34, {5, -2, 1}).inverse()),
            1e-12);
}

TEST_F(TransformRepositoryInterpolation, PicksTheBracketingSamplesFromALongHistory) {
  for (int i = 0; i <= 100; ++i) {
    repo.UpdateLive("StylusToTracker", Sample(About(0.1 * i, {1.0 * i, 0, 0}), 2.0 + 0.01 * i));
  }
  const TransformResult result = repo.GetAt("Stylus", "Tracker", 2.374);
  ASSERT_TRUE(result.ok()) << result.reason;
  EXPECT_LT(MaxDifference(result.pose.transform, About(3.74, {37.4, 0, 0})), 1e-9);
}

TEST_F(TransformRepositoryInterpolation, StatusAndCovarianceComeFromBothSamples) {
  TimedPose first = Sample(About(0, {0, 0, 0}), 1.0);
  first.covariance = PoseCovariance::Identity();
  TimedPose second = Sample(About(4, {0, 0, 0}), 1.4, PoseStatus::kPartiallyOutOfVolume);
  second.covariance = PoseCovariance::Identity() * 5;
  repo.UpdateLive("StylusToTracker", first);
  repo.UpdateLive("StylusToTracker", second);
  const TransformResult result = repo.GetAt("Stylus", "Tracker", 1.1);
  EXPECT_EQ(result.pose.status, PoseStatus::kPartiallyOutOfVolume);
  EXPECT_EQ(result.reason, "StylusToTracker is PARTIALLY_OUT_OF_VOLUME");
  ASSERT_TRUE(result.pose.covariance.has_value());
  // 0.75 * 1 + 0.25 * 5 = 2 on the diagonal.
  EXPECT_LT((*result.pose.covariance - PoseCovariance::Identity() * 2).cwiseAbs().maxCoeff(),
            1e-12);
}

TEST_F(TransformRepositoryInterpolation, RefusesToBridgeAGapWiderThanHalfASecond) {
  repo.UpdateLive("StylusToTracker", Sample(About(0, {0, 0, 0}), 1.0));
  repo.UpdateLive("StylusToTracker", Sample(About(1, {0, 0, 0}), 1.49));
  EXPECT_TRUE(repo.GetAt("Stylus", "Tracker", 1.2).ok());
  repo.UpdateLive("StylusToTracker", Sample(About(2, {0, 0, 0}), 2.09));
  const TransformResult result = repo.GetAt("Stylus", "Tracker", 1.8);
  EXPECT_EQ(result.pose.status, PoseStatus::kMissing);
  EXPECT_EQ(result.reason,
            "StylusToTracker cannot be interpolated at 1.800 s: the bracketing samples are 0.600 s "
            "apart, more than 0.500 s");
}

TEST_F(TransformRepositoryInterpolation, RefusesToExtrapolate) {
  repo.UpdateLive("StylusToTracker", Sample(About(0, {0, 0, 0}), 1.0));
  repo.UpdateLive("StylusToTracker", Sample(About(1, {0, 0, 0}), 1.1));
  const TransformResult before = repo.GetAt("Stylus", "Tracker", 0.99);
  EXPECT_EQ(before.pose.status, PoseStatus::kMissing);
  EXPECT_EQ(before.reason,
            "StylusToTracker has no sample at 0.990 s: its history covers 1.000 s to 1.100 s (no "
            "extrapolation)");
  EXPECT_EQ(repo.GetAt("Stylus", "Tracker", 1.11).pose.status, PoseStatus::kMissing);
}

TEST_F(TransformRepositoryInterpolation, HistoryIsBounded) {
  TransformRepository small;
  small.DeclareLive("StylusToTracker", 0.1, 4);
  for (int i = 0; i < 6; ++i) {
    small.UpdateLive("StylusToTracker", Sample(About(i, {0, 0, 0}), 0.1 * i));
  }
  EXPECT_TRUE(Contains(small.Describe(), "4/4 samples, latest at 0.500 s")) << small.Describe();
  EXPECT_TRUE(Contains(small.GetAt("Stylus", "Tracker", 0.15).reason, "covers 0.200 s to 0.500 s"));
  EXPECT_LT(
      MaxDifference(small.GetAt("Stylus", "Tracker", 0.25).pose.transform, About(2.5, {0, 0, 0})),
      1e-12);
  EXPECT_LT(MaxDifference(small.Get("Stylus", "Tracker", 0.5).pose.transform, About(5, {0, 0, 0})),
            1e-15);
}

TEST_F(TransformRepositoryInterpolation,
       WarnsWhenTheBracketingRotationsDifferByMoreThanTenDegrees) {
  std::vector<std::string> warnings;
  std::mutex warnings_mutex;
  ScopedLogObserver observer([&](LogLevel level, std::string_view message) {
    std::lock_guard lock(warnings_mutex);
    if (level == LogLevel::kWarning) warnings.emplace_back(message);
  });
  repo.UpdateLive("StylusToTracker", Sample(About(0, {0, 0, 0}), 1.0));
  repo.UpdateLive("StylusToTracker", Sample(About(9.9, {0, 0, 0}), 1.1));
  repo.UpdateLive("StylusToTracker", Sample(About(30, {0, 0, 0}), 1.2));
  EXPECT_TRUE(repo.GetAt("Stylus", "Tracker", 1.05).ok());
  EXPECT_TRUE(warnings.empty()) << warnings.front();
  const TransformResult result = repo.GetAt("Stylus", "Tracker", 1.15);
  EXPECT_TRUE(result.ok());  // a warning, not a refusal (as PLUS)
  EXPECT_LT(MaxDifference(result.pose.transform, About(19.95, {0, 0, 0})), 1e-12);
  ASSERT_EQ(warnings.size(), 1u);
  EXPECT_TRUE(Contains(warnings[0],
                       "StylusToTracker: interpolating at 1.150 s between samples "
                       "that differ by 20.1 degrees"))
      << warnings[0];
}

// Files in a fresh folder per test.
class TransformRepositoryFiles : public ::testing::Test {
 protected:
  void SetUp() override {
    folder = fs::path(::testing::TempDir()) /
             ("ostnav_repo_" + std::to_string(::getpid()) + "_" +
              ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(folder);
    fs::create_directories(folder);
  }
  void TearDown() override { fs::remove_all(folder); }

  fs::path Write(const std::string& name, const std::string& text) {
    const fs::path path = folder / name;
    WriteFileAtomically(path, text, false);
    return path;
  }

  fs::path folder;
};

TEST_F(TransformRepositoryFiles, SaveAndLoadRoundTrip) {
  TransformRepository repo;
  const Rigid3 tip_to_stylus = FromRotationVector({0.01, -0.02, 0.3}, {1.2, -0.5, 160.3});
  const Rigid3 image_to_reference = FromRotationVector({1.2, 0.3, -0.4}, {-80.125, 25, 310});
  PoseCovariance covariance = PoseCovariance::Identity() * 1e-4;
  covariance(3, 4) = covariance(4, 3) = 3.3e-5;
  repo.SetStatic("StylusTipToStylus", tip_to_stylus, covariance);
  repo.SetStatic("ImageToReference", image_to_reference);
  repo.DeclareLive("StylusToTracker", 0.1);  // live transforms are not saved
  const fs::path path = folder / "calibration.json";
  repo.SaveStatic(path, "pivot wizard, test");

  TransformRepository loaded;
  loaded.LoadStatic(path);
  EXPECT_EQ(loaded.Names(), (std::vector<std::string>{"ImageToReference", "StylusTipToStylus"}));
  const TransformResult tip = loaded.Get("StylusTip", "Stylus", 0);
  EXPECT_LT(MaxDifference(tip.pose.transform, tip_to_stylus), 1e-15);
  ASSERT_TRUE(tip.pose.covariance.has_value());
  EXPECT_EQ(*tip.pose.covariance, covariance);
  EXPECT_LT(MaxDifference(loaded.Get("Image", "Reference", 0).pose.transform, image_to_reference),
            1e-15);
  EXPECT_FALSE(loaded.Get("Image", "Reference", 0).pose.covariance.has_value());

  const std::string text = ReadFile(path);
  EXPECT_TRUE(Contains(text, "\"version\": 1")) << text;
  EXPECT_TRUE(Contains(text, "\"source\": \"pivot wizard, test\"")) << text;
  EXPECT_TRUE(Contains(text, "\"date\": \"20")) << text;

  // Saving again keeps the previous file.
  repo.SetStatic("StylusTipToStylus", Rigid3::Identity());
  repo.SaveStatic(path, "second");
  EXPECT_EQ(ReadFile(folder / "calibration.json.1"), text);
  TransformRepository reloaded;
  reloaded.LoadStatic(path);
  EXPECT_LT(
      MaxDifference(reloaded.Get("StylusTip", "Stylus", 0).pose.transform, Rigid3::Identity()),
      1e-15);
}

TEST_F(TransformRepositoryFiles, CorruptFilesAreRefusedNamingFileTransformAndReason) {
  TransformRepository repo;
  const fs::path not_json = Write("broken.json", "{\"version\": 1, \"transforms\": [");
  std::string message = ErrorOf([&] { repo.LoadStatic(not_json); });
  EXPECT_TRUE(Contains(message, not_json.string() + ": not valid JSON")) << message;

  const std::string identity = "[1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]";
  const fs::path short_matrix =
      Write("short.json", "{\"version\": 1, \"transforms\": [{\"name\": \"AToB\", \"matrix\": " +
                              identity + "}, {\"name\": \"TipToStylus\", \"matrix\": [1,0,0]}]}");
  message = ErrorOf([&] { repo.LoadStatic(short_matrix); });
  EXPECT_EQ(message, short_matrix.string() +
                         ": transform 1 (TipToStylus): matrix has 3 numbers, expected 16");

  const fs::path scaled =
      Write("scaled.json",
            "{\"version\": 1, \"transforms\": [{\"name\": \"TipToStylus\", \"matrix\": "
            "[1.1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]}");
  message = ErrorOf([&] { repo.LoadStatic(scaled); });
  EXPECT_TRUE(Contains(message, scaled.string() + ": transform 0 (TipToStylus): rotation is not "
                                                  "orthonormal"))
      << message;

  const fs::path bad_name = Write(
      "name.json",
      "{\"version\": 1, \"transforms\": [{\"name\": \"Tip\", \"matrix\": " + identity + "}]}");
  EXPECT_TRUE(Contains(ErrorOf([&] { repo.LoadStatic(bad_name); }),
                       "transform 0 (Tip): transform name 'Tip' has no 'To'"));

  const fs::path version = Write("version.json", "{\"version\": 2, \"transforms\": []}");
  EXPECT_EQ(ErrorOf([&] { repo.LoadStatic(version); }),
            version.string() + ": version 2 is not supported (expected 1)");

  const fs::path covariance =
      Write("covariance.json",
            "{\"version\": 1, \"transforms\": [{\"name\": \"AToB\", \"matrix\": " + identity +
                ", \"covariance\": [1, 2]}]}");
  EXPECT_EQ(ErrorOf([&] { repo.LoadStatic(covariance); }),
            covariance.string() + ": transform 0 (AToB): covariance has 2 numbers, expected 36");

  const fs::path cycle =
      Write("cycle.json", "{\"version\": 1, \"transforms\": [{\"name\": \"AToB\", \"matrix\": " +
                              identity + "}, {\"name\": \"BToC\", \"matrix\": " + identity +
                              "}, {\"name\": \"CToA\", \"matrix\": " + identity + "}]}");
  EXPECT_EQ(ErrorOf([&] { repo.LoadStatic(cycle); }),
            cycle.string() + ": CToA would close a cycle");

  const fs::path twice =
      Write("twice.json", "{\"version\": 1, \"transforms\": [{\"name\": \"AToB\", \"matrix\": " +
                              identity + "}, {\"name\": \"BToA\", \"matrix\": " + identity + "}]}");
  EXPECT_EQ(ErrorOf([&] { repo.LoadStatic(twice); }), twice.string() + ": BToA is defined twice");

  EXPECT_TRUE(Contains(ErrorOf([&] { repo.LoadStatic(folder / "absent.json"); }), "absent.json"));
  // All or nothing: none of the refused files left a transform behind.
  EXPECT_TRUE(repo.Names().empty());

  // A file that conflicts with a live transform here is refused whole.
  repo.DeclareLive("BToTracker", 0.1);
  const fs::path live =
      Write("live.json",
            "{\"version\": 1, \"transforms\": [{\"name\": \"AToB\", \"matrix\": " + identity +
                "}, {\"name\": \"TrackerToB\", \"matrix\": " + identity + "}]}");
  EXPECT_EQ(ErrorOf([&] { repo.LoadStatic(live); }),
            live.string() + ": TrackerToB: BToTracker is a live transform here");
  EXPECT_EQ(repo.Names(), (std::vector<std::string>{"BToTracker"}));
}

// Concurrency: one writer thread per live transform, four readers. Each writer's pose encodes its
// own timestamp (rotation angle and translation linear in time), so a torn or mixed read is seen
// as a pose that does not match its timestamp; interpolation of such poses is exact.
Rigid3 Encoded(double timestamp_s, double scale) {
  return FromRotationVector(Eigen::Vector3d(1, 1, 1).normalized() * 0.1 * scale * timestamp_s,
                            Eigen::Vector3d(100, -50, 25) * scale * timestamp_s);
}

TEST(TransformRepositoryThreads, ReadersSeeConsistentPosesWhileWritersUpdate) {
  constexpr int kUpdates = 4000;
  constexpr int kReads = 2000;
  TransformRepository repo;
  repo.SetStatic("StylusTipToStylus", FromRotationVector({0, 0, 0.2}, {0, 0, 150}));
  repo.DeclareLive("StylusToTracker", 1e6);
  repo.DeclareLive("ReferenceToTracker", 1e6);
  const std::vector<std::pair<std::string, double>> live = {{"StylusToTracker", 1.0},
                                                            {"ReferenceToTracker", -0.7}};
  std::atomic<int> inconsistent{0};
  std::atomic<int> checked{0};

  std::vector<std::thread> threads;
  for (const auto& [name, scale] : live) {
    threads.emplace_back([&repo, name, scale] {
      for (int k = 1; k <= kUpdates; ++k) {
        const double t = 1.0 + 1e-3 * k;
        repo.UpdateLive(name, Sample(Encoded(t, scale), t));
      }
    });
  }
  for (int reader = 0; reader < 4; ++reader) {
    threads.emplace_back([&] {
      for (int i = 0; i < kReads; ++i) {
        for (const auto& [name, scale] : live) {
          const TransformName parsed = TransformName::Parse(name);
          const TransformResult latest = repo.Get(parsed, 100.0);
          if (!latest.ok()) continue;  // no sample yet
          const double t = latest.pose.timestamp_s;
          if (MaxDifference(latest.pose.transform, Encoded(t, scale)) > 1e-9) ++inconsistent;
          ++checked;
          // Between two samples, interpolation reproduces the encoding exactly.
          const TransformResult between = repo.GetAt(parsed.from(), parsed.to(), t - 0.0004);
          if (between.ok()) {
            if (MaxDifference(between.pose.transform, Encoded(t - 0.0004, scale)) > 1e-9) {
              ++inconsistent;
            }
            ++checked;
          }
        }
        const TransformResult path = repo.Get("StylusTip", "Reference", 100.0);
        if (path.ok()) {
          const Eigen::Matrix3d r = path.pose.transform.linear();
          if ((r.transpose() * r - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff() > 1e-12) {
            ++inconsistent;
          }
          ++checked;
        }
      }
    });
  }
  for (std::thread& thread : threads) thread.join();
  EXPECT_EQ(inconsistent.load(), 0);
  EXPECT_GT(checked.load(), 0);
  // Every update arrived.
  EXPECT_TRUE(Contains(repo.Describe(),
                       "StylusToTracker: live, validity 1000000.000 s, 1024/1024 "
                       "samples, latest at 5.000 s OK"))
      << repo.Describe();
}

}  // namespace
}  // namespace ostnav
