// The offline ostnav-calibrate command line, run as a real program on files with known ground
// truth: recordings written by ostnav-sim-record (seeded, simulated Vicra noise), point files and
// a mesh written here. Checks the numbers, the JSON keys scripts rely on, and the exit codes:
// 0 success, 2 refused (or an untrusted result), 1 other errors.
#include "core/rigid_transform.h"
#include "registration/paired_point.h"
#include "registration/triangle_mesh.h"
#include "tests/support/test_surfaces.h"

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <sys/wait.h>
#include <unistd.h>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

namespace ostnav {
namespace {

namespace fs = std::filesystem;
using Json = nlohmann::json;

const std::string kBin = std::string(OSTNAV_BINARY_DIR) + "/bin/";
const std::string kPlusSweep =
    std::string(OSTNAV_SHARED_DIR) + "/data/plus/TestImages/ReferenceToRASCalibration.igs.mha";

struct Outcome {
  int exit_code = -1;
  std::string out;
  std::string err;
};

std::string ReadFile(const fs::path& path) {
  std::ifstream file(path);
  std::stringstream text;
  text << file.rdbuf();
  return text.str();
}

void WriteFile(const fs::path& path, const std::string& text) {
  std::ofstream file(path);
  file << text;
}

// A scratch directory per test, removed afterwards.
class CalibrateCli : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_cli_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string Path(const std::string& name) const { return (dir_ / name).string(); }

  // Runs bin/<program> <arguments> (already quoted where needed), capturing both streams.
  Outcome Run(const std::string& program, const std::string& arguments) const {
    const std::string out = Path("stdout.txt"), err = Path("stderr.txt");
    const std::string command =
        kBin + program + " " + arguments + " > '" + out + "' 2> '" + err + "' < /dev/null";
    const int status = std::system(command.c_str());
    Outcome o;
    o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
    o.out = ReadFile(out);
    o.err = ReadFile(err);
    return o;
  }
  Outcome Calibrate(const std::string& arguments) const {
    return Run("ostnav-calibrate", arguments);
  }

  // ostnav-sim-record <motion> into <name>.igs.mha with its truth in <name>.json.
  Json Record(const std::string& motion, const std::string& name, const std::string& extra) const {
    const Outcome o =
        Run("ostnav-sim-record", motion + " --out " + Path(name + ".igs.mha") + " --truth " +
                                     Path(name + ".json") + " " + extra);
    EXPECT_EQ(o.exit_code, 0) << o.err;
    return Json::parse(ReadFile(Path(name + ".json")));
  }

  fs::path dir_;
};

Eigen::Vector3d Vec(const Json& j) {
  return {j.at(0).get<double>(), j.at(1).get<double>(), j.at(2).get<double>()};
}

Eigen::Matrix4d Matrix(const Json& j) {
  EXPECT_EQ(j.size(), 16u);
  RowMajor16 values{};
  for (std::size_t i = 0; i < 16; ++i) values[i] = j.at(i).get<double>();
  return MatrixFromRowMajor(values);
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return DegreesFromRadians(std::atan2(a.cross(b).norm(), a.dot(b)));
}

const char* kTool = "--tool StylusToTracker --reference ReferenceToTracker";

// ----------------------------------------------------------------------------------------------
// pivot

// 1000 frames (50 s at 20 Hz), 0.25 mm RMS per marker, 2 % of the stylus frames MISSING. Without
// dropout, seeds 1-8 gave tip errors of 0.015-0.071 mm through this command line (0.027 mm here),
// so 0.1 mm holds with margin at this fixed seed.
TEST_F(CalibrateCli, PivotRecoversTheTipWithinATenthOfAMillimetre) {
  const Json truth =
      Record("pivot", "pivot", "--frames 1000 --noise-mm 0.25 --seed 1 --dropout 0.02");
  const Outcome o =
      Calibrate("pivot --recording " + Path("pivot.igs.mha") + " " + kTool + " --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json j = Json::parse(o.out);
  const double tip_error = (Vec(j["tip_offset_mm"]) - Vec(truth["tip_offset_mm"])).norm();
  const double pivot_error = (Vec(j["pivot_point_mm"]) - Vec(truth["pivot_point_mm"])).norm();
  RecordProperty("tip_error_mm", std::to_string(tip_error));
  EXPECT_LT(tip_error, 0.1);
  EXPECT_LT(pivot_error, 0.1);
  EXPECT_TRUE(j["confident"].get<bool>());
  EXPECT_EQ(j["quality"], "good");
  // The missing frames are skipped and counted; every usable pose has a residual.
  const int skipped = j["skipped"].get<int>();
  EXPECT_GT(skipped, 5);
  EXPECT_LT(skipped, 50);
  EXPECT_EQ(j["usable"].get<int>() + skipped, 1000);
  EXPECT_EQ(j["residuals_mm"].size(), static_cast<std::size_t>(j["usable"].get<int>()));
  EXPECT_GT(j["inliers"].get<int>(), 800);
  EXPECT_GT(j["rotation_spread_deg"].get<double>(), 25.0);
  EXPECT_GT(j["rms_mm"].get<double>(), 0.2);  // the noise shows; it is not hidden
  EXPECT_LT(j["rms_mm"].get<double>(), 1.0);
}

TEST_F(CalibrateCli, PivotTableNamesTheFramesAndTheQuality) {
  Record("pivot", "pivot", "--frames 300");
  const Outcome o = Calibrate("pivot --recording " + Path("pivot.igs.mha") + " " + kTool);
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_NE(o.out.find("tip offset (mm, Stylus frame)"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("pivot point (mm, Reference frame)"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("quality"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("good"), std::string::npos) << o.out;
}

TEST_F(CalibrateCli, PivotFrameRangeIsInclusiveAndZeroBased) {
  Record("pivot", "pivot", "--frames 400");
  const Outcome o = Calibrate("pivot --recording " + Path("pivot.igs.mha") + " " + kTool +
                              " --frames 100:299 --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json j = Json::parse(o.out);
  EXPECT_EQ(j["frames"], Json::array({100, 299}));
  EXPECT_EQ(j["usable"].get<int>() + j["skipped"].get<int>(), 200);
}

// A pivot through 1 mm marker noise: computed, but too few poses agree within the 1 mm inlier
// threshold. The numbers are printed for diagnosis; the exit code and the warning say "do not use".
TEST_F(CalibrateCli, PoorPivotIsPrintedWithAWarningAndExitsTwo) {
  Record("pivot", "noisy", "--frames 400 --noise-mm 1.0");
  const Outcome o =
      Calibrate("pivot --recording " + Path("noisy.igs.mha") + " " + kTool + " --json");
  EXPECT_EQ(o.exit_code, 2) << o.err;
  EXPECT_NE(o.err.find("POOR PIVOT, do not use this tip"), std::string::npos) << o.err;
  const Json j = Json::parse(o.out);
  EXPECT_FALSE(j["confident"].get<bool>());
  EXPECT_EQ(j["quality"], "poor");
  EXPECT_FALSE(j["quality_reason"].get<std::string>().empty());
}

TEST_F(CalibrateCli, SimulatedSweepIsRefused) {
  Record("sweep", "sweep", "--frames 400");
  const Outcome o = Calibrate("pivot --recording " + Path("sweep.igs.mha") + " " + kTool);
  EXPECT_EQ(o.exit_code, 2) << o.out << o.err;
  EXPECT_NE(o.err.find("refused"), std::string::npos) << o.err;
}

// A landmark sweep recorded with PLUS: no confident tip may come out, with or without the
// reference.
TEST_F(CalibrateCli, RealPlusSweepIsNotAConfidentPivot) {
  for (const std::string& tool : {std::string(kTool), std::string("--tool StylusToTracker")}) {
    const Outcome o = Calibrate("pivot --recording " + kPlusSweep + " " + tool + " --json");
    EXPECT_EQ(o.exit_code, 2) << tool << "\n" << o.out << o.err;
    EXPECT_TRUE(o.err.find("refused") != std::string::npos ||
                o.err.find("POOR PIVOT") != std::string::npos)
        << o.err;
    if (!o.out.empty()) {
      EXPECT_FALSE(Json::parse(o.out)["confident"].get<bool>());
    }
  }
}

// ----------------------------------------------------------------------------------------------
// axis

// Spin about the shaft (+-90 deg, 1000 frames, 0.25 mm marker noise), signed by the tip from a
// pivot recording; the shaft is off the tip-to-origin line by 3 degrees, so the axis really comes
// from the spin. Measured error: 0.004 degrees.
TEST_F(CalibrateCli, AxisRecoversTheShaftWithinTwoTenthsOfADegree) {
  Record("pivot", "pivot", "--frames 1000 --seed 3");
  const Json truth = Record("spin", "spin", "--frames 1000 --seed 4 --dropout 0.05");
  const Eigen::Vector3d true_axis = Vec(truth["axis"]);
  const Eigen::Vector3d true_tip = Vec(truth["tip_offset_mm"]);
  ASSERT_GT(AngleDeg(true_axis, -true_tip), 2.0);

  const Outcome o = Calibrate("axis --recording " + Path("spin.igs.mha") + " " + kTool +
                              " --pivot-recording " + Path("pivot.igs.mha") + " --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json j = Json::parse(o.out);
  const Eigen::Vector3d axis = Vec(j["axis"]);
  RecordProperty("axis_error_deg", std::to_string(AngleDeg(axis, true_axis)));
  EXPECT_LT(AngleDeg(axis, true_axis), 0.2);
  EXPECT_GT(j["skipped"].get<int>(), 0);

  // StylusTipToStylus: origin at the (pivot) tip, -Z along the shaft towards the markers.
  const Eigen::Matrix4d tip_to_stylus = Matrix(j["StylusTipToStylus"]);
  const Rigid3 checked = FromMatrix(tip_to_stylus, 1e-9);
  EXPECT_LT((checked.translation() - true_tip).norm(), 0.15);
  EXPECT_LT((-checked.linear().col(2) - axis).norm(), 1e-9);
}

TEST_F(CalibrateCli, AxisTakesTheTipFromTheCommandLine) {
  const Json truth = Record("spin", "spin", "--frames 600");
  const Outcome o =
      Calibrate("axis --recording " + Path("spin.igs.mha") + " " + kTool + " --tip 12.5,-4,-158");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  EXPECT_NE(o.out.find("StylusTipToStylus (16 row-major)"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("12.5 0"), std::string::npos) << o.out;  // the given tip, exactly

  const Outcome both = Calibrate("axis --recording " + Path("spin.igs.mha") + " " + kTool +
                                 " --tip 1,2,3 --pivot-recording " + Path("spin.igs.mha"));
  EXPECT_EQ(both.exit_code, 1);
  EXPECT_NE(both.err.find("exactly one of --tip"), std::string::npos) << both.err;
}

TEST_F(CalibrateCli, AxisRefusesAPivotRecordingAsSpin) {
  Record("pivot", "pivot", "--frames 400");
  const Outcome o =
      Calibrate("axis --recording " + Path("pivot.igs.mha") + " " + kTool + " --tip 12.5,-4,-158");
  EXPECT_EQ(o.exit_code, 2) << o.out << o.err;
  EXPECT_NE(o.err.find("refused"), std::string::npos) << o.err;
}

// ----------------------------------------------------------------------------------------------
// register-points

const Rigid3 kMovingToFixed =
    FromRotationVector(Eigen::Vector3d(0.3, -0.5, 0.8), Eigen::Vector3d(40, -25, 310));
const std::vector<Eigen::Vector3d> kFixed = {{0, 0, 0},    {80, 5, 10},   {10, 90, -5},
                                             {60, 70, 40}, {-30, 40, 60}, {25, -40, 75}};

std::string Csv(const std::vector<Eigen::Vector3d>& points, const std::vector<std::string>& names,
                const std::vector<int>& order) {
  std::ostringstream csv;
  csv.precision(17);
  csv << (names.empty() ? "x,y,z\n" : "name,x,y,z\n");
  for (int i : order) {
    if (!names.empty()) csv << names[i] << ",";
    csv << points[i].x() << "," << points[i].y() << "," << points[i].z() << "\n";
  }
  return csv.str();
}

std::vector<Eigen::Vector3d> Moving() {
  std::vector<Eigen::Vector3d> moving;
  for (const auto& p : kFixed) moving.push_back(kMovingToFixed.inverse(Eigen::Isometry) * p);
  return moving;
}

TEST_F(CalibrateCli, RegisterPointsPairsByNameAndRecoversTheTransform) {
  const std::vector<std::string> names = {"nasion", "left", "right", "top", "back", "chin"};
  WriteFile(Path("fixed.csv"), Csv(kFixed, names, {0, 1, 2, 3, 4, 5}));
  WriteFile(Path("moving.csv"), Csv(Moving(), names, {3, 5, 0, 2, 4, 1}));  // another order
  WriteFile(Path("targets.csv"), "tumour,30,30,30\nfar,200,0,0\n");
  const Outcome o =
      Calibrate("register-points --fixed " + Path("fixed.csv") + " --moving " + Path("moving.csv") +
                " --targets " + Path("targets.csv") + " --fle-mm 0.25 --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json j = Json::parse(o.out);
  EXPECT_LT((Matrix(j["MovingToFixed"]) - kMovingToFixed.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT(j["fre_mm"].get<double>(), 1e-9);
  EXPECT_EQ(j["residuals_mm"].size(), 6u);
  EXPECT_EQ(j["pairing"], "by name");
  EXPECT_EQ(j["fle_source"], "--fle-mm");
  ASSERT_EQ(j["tre_predicted_mm"].size(), 2u);
  // The prediction is Fitzpatrick's formula at each target, from the given FLE.
  EXPECT_NEAR(j["tre_predicted_mm"][0].get<double>(),
              registration::PredictTreRms(kFixed, 0.25, {30, 30, 30}), 1e-12);
  EXPECT_GT(j["tre_predicted_mm"][1].get<double>(), j["tre_predicted_mm"][0].get<double>());
}

TEST_F(CalibrateCli, RegisterPointsPairsUnnamedPointsByOrderAndEstimatesTheFle) {
  // Noisy moving points: FLE estimated from FRE (Fitzpatrick: FRE^2 = (1 - 2/N) FLE^2).
  std::mt19937 rng(5);
  std::normal_distribution<double> noise(0, 0.3);
  std::vector<Eigen::Vector3d> moving = Moving();
  for (auto& p : moving) p += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
  WriteFile(Path("fixed.csv"), Csv(kFixed, {}, {0, 1, 2, 3, 4, 5}));
  WriteFile(Path("moving.csv"), Csv(moving, {}, {0, 1, 2, 3, 4, 5}));
  WriteFile(Path("targets.csv"), "30,30,30\n");
  const Outcome o = Calibrate("register-points --fixed " + Path("fixed.csv") + " --moving " +
                              Path("moving.csv") + " --targets " + Path("targets.csv") + " --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json j = Json::parse(o.out);
  const registration::PairedPointResult expected =
      registration::RegisterPairedPoints(moving, kFixed);
  EXPECT_LT((Matrix(j["MovingToFixed"]) - expected.moving_to_fixed.matrix()).cwiseAbs().maxCoeff(),
            1e-9);
  EXPECT_NEAR(j["fre_mm"].get<double>(), expected.fre_mm, 1e-12);
  EXPECT_EQ(j["pairing"], "by order");
  EXPECT_EQ(j["fle_source"], "estimated from FRE");
  const double fle = j["fle_mm"].get<double>();
  EXPECT_NEAR(fle, expected.fre_mm / std::sqrt(1 - 2.0 / 6), 1e-9);
  EXPECT_NEAR(j["tre_predicted_mm"][0].get<double>(),
              registration::PredictTreRms(kFixed, fle, {30, 30, 30}), 1e-12);
  EXPECT_EQ(j["leave_one_out_mm"].size(), 6u);
}

TEST_F(CalibrateCli, RegisterPointsRefusesCollinearFiducials) {
  const std::vector<Eigen::Vector3d> line = {{0, 0, 0}, {10, 10, 10}, {20, 20, 20}, {35, 35, 35}};
  WriteFile(Path("fixed.csv"), Csv(line, {}, {0, 1, 2, 3}));
  WriteFile(Path("moving.csv"), Csv(line, {}, {0, 1, 2, 3}));
  const Outcome o =
      Calibrate("register-points --fixed " + Path("fixed.csv") + " --moving " + Path("moving.csv"));
  EXPECT_EQ(o.exit_code, 2) << o.out;
  EXPECT_NE(o.err.find("collinear"), std::string::npos) << o.err;
}

TEST_F(CalibrateCli, RegisterPointsRefusesNamesInOnlyOneFile) {
  WriteFile(Path("fixed.csv"), Csv(kFixed, {"a", "b", "c", "d", "e", "f"}, {0, 1, 2, 3, 4, 5}));
  WriteFile(Path("moving.csv"), Csv(Moving(), {}, {0, 1, 2, 3, 4, 5}));
  const Outcome o =
      Calibrate("register-points --fixed " + Path("fixed.csv") + " --moving " + Path("moving.csv"));
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.err.find("names its points"), std::string::npos) << o.err;
}

// ----------------------------------------------------------------------------------------------
// register-surface

// Noise-free points on the face of a 20k-triangle head, in a "patient" frame; the initial pose
// is 5 degrees / 5 mm off. ICP must land on the true PointsToSurface.
TEST_F(CalibrateCli, RegisterSurfaceRecoversAKnownTransform) {
  const registration::TriangleMesh head = registration::MakeHeadSurface(20000);
  registration::SaveTriangleMesh(head, Path("head.stl"));
  const registration::CollectedPoints face = registration::SampleFacePoints(head, 400, 0, 0, 9);
  const Rigid3 points_to_surface =
      FromRotationVector(Eigen::Vector3d(-0.4, 0.2, 0.9), Eigen::Vector3d(100, -50, 20));
  std::vector<Eigen::Vector3d> points;
  for (const auto& p : face.points)
    points.push_back(points_to_surface.inverse(Eigen::Isometry) * p);
  std::vector<int> order(points.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  WriteFile(Path("points.csv"), Csv(points, {}, order));
  std::mt19937 rng(2);
  const Rigid3 initial =
      registration::RandomMotion(RadiansFromDegrees(5), 5, Eigen::Vector3d(0, 60, 0), rng) *
      points_to_surface;
  WriteFile(Path("initial.txt"), FormatRowMajor(initial.matrix()) + "\n");

  const Outcome o = Calibrate("register-surface --points " + Path("points.csv") + " --surface " +
                              Path("head.stl") + " --initial " + Path("initial.txt") + " --json");
  ASSERT_EQ(o.exit_code, 0) << o.err;
  const Json j = Json::parse(o.out);
  EXPECT_TRUE(j["converged"].get<bool>());
  EXPECT_GT(j["iterations"].get<int>(), 0);
  // The STL stores float vertices (about 1e-5 mm of rounding at 100 mm).
  EXPECT_LT(j["rms_mm"].get<double>(), 0.01);
  const Rigid3 found = FromMatrix(Matrix(j["PointsToSurface"]), 1e-6);
  double worst = 0;
  for (const auto& p : points) worst = std::max(worst, (found * p - points_to_surface * p).norm());
  EXPECT_LT(worst, 0.01);
}

// ----------------------------------------------------------------------------------------------
// bad input

TEST_F(CalibrateCli, EmptyAndMissingFilesAreErrorsNamingTheFile) {
  WriteFile(Path("empty.igs.mha"), "");
  const Outcome empty = Calibrate("pivot --recording " + Path("empty.igs.mha") + " " + kTool);
  EXPECT_EQ(empty.exit_code, 1);
  EXPECT_NE(empty.err.find("empty.igs.mha"), std::string::npos) << empty.err;

  const Outcome missing = Calibrate("pivot --recording " + Path("none.igs.mha") + " " + kTool);
  EXPECT_EQ(missing.exit_code, 1);
  EXPECT_NE(missing.err.find("none.igs.mha"), std::string::npos) << missing.err;

  WriteFile(Path("empty.csv"), "");
  const Outcome empty_csv =
      Calibrate("register-points --fixed " + Path("empty.csv") + " --moving " + Path("empty.csv"));
  EXPECT_EQ(empty_csv.exit_code, 1);
  EXPECT_NE(empty_csv.err.find("empty.csv"), std::string::npos) << empty_csv.err;
}

TEST_F(CalibrateCli, NanInACsvIsAnErrorNamingFileAndLine) {
  WriteFile(Path("fixed.csv"), "1,2,3\n4,nan,6\n7,8,10\n");
  WriteFile(Path("moving.csv"), "1,2,3\n4,5,6\n7,8,10\n");
  const Outcome o =
      Calibrate("register-points --fixed " + Path("fixed.csv") + " --moving " + Path("moving.csv"));
  EXPECT_EQ(o.exit_code, 1);
  EXPECT_NE(o.err.find("fixed.csv:2"), std::string::npos) << o.err;
  EXPECT_NE(o.err.find("not a finite number"), std::string::npos) << o.err;
}

TEST_F(CalibrateCli, BadFrameRangesAreErrorsWithTheUsage) {
  Record("pivot", "pivot", "--frames 50");
  for (const std::string range : {"5:2", "0:50", "abc", "3", "-1:4", "1:"}) {
    const Outcome o = Calibrate("pivot --recording " + Path("pivot.igs.mha") + " " + kTool +
                                " --frames " + range);
    EXPECT_EQ(o.exit_code, 1) << range;
    EXPECT_NE(o.err.find("--frames " + range), std::string::npos) << o.err;
    EXPECT_NE(o.err.find("usage:"), std::string::npos) << o.err;
  }
}

TEST_F(CalibrateCli, UnknownTransformsAndOptionsAreErrors) {
  Record("pivot", "pivot", "--frames 50");
  const Outcome tool =
      Calibrate("pivot --recording " + Path("pivot.igs.mha") + " --tool ProbeToTracker");
  EXPECT_EQ(tool.exit_code, 1);
  EXPECT_NE(tool.err.find("no frame has a transform ProbeToTracker"), std::string::npos)
      << tool.err;
  EXPECT_NE(tool.err.find("StylusToTracker"), std::string::npos) << tool.err;  // what it has

  const Outcome option =
      Calibrate("pivot --recording " + Path("pivot.igs.mha") + " " + kTool + " --bogus");
  EXPECT_EQ(option.exit_code, 1);
  EXPECT_NE(option.err.find("usage:"), std::string::npos);

  EXPECT_EQ(Calibrate("frobnicate").exit_code, 1);
  EXPECT_EQ(Calibrate("").exit_code, 1);
  EXPECT_EQ(Calibrate("--help").exit_code, 0);
}

// The live wizards' command lines are refused before any connection, naming the option and the
// reason (exit 1 with the usage; a camera view count the calibration cannot use is refused input,
// exit 2); --help prints the usage and exits 0. No server runs here: port 1 is never reached.
TEST_F(CalibrateCli, LiveWizardCommandLinesAreRefusedByName) {
  WriteFile(Path("secret.txt"), "a secret\n");
  const std::string session = " --server 127.0.0.1:1 --secret-file " + Path("secret.txt");
  const struct {
    std::string arguments;
    std::string message;
  } refusals[] = {
      {"live", "ostnav-calibrate live: name a wizard: pivot, axis,"},
      {"live frobnicate" + session,
       "name a wizard: pivot, axis, points, surface, hand-eye or "
       "camera (not 'frobnicate')"},
      {"live pivot --secret-file " + Path("secret.txt"),
       "ostnav-calibrate live pivot: --server HOST:PORT is required"},
      {"live pivot" + session + " --bogus 3", "live pivot: unknown option '--bogus'"},
      {"live pivot" + session + " --fixed f.csv", "live pivot: unknown option '--fixed'"},
      {"live pivot" + session + " extra", "live pivot: unexpected argument 'extra'"},
      {"live pivot" + session + " --poses abc",
       "--poses: expected an integer from 1 to 100000, got 'abc'"},
      {"live pivot" + session + " --poses 5 --poses 6", "--poses is given twice"},
      {"live axis" + session + " --yes --no", "--yes and --no contradict each other"},
      {"live axis" + session + " --timeout-s -1", "--timeout-s must be > 0"},
      {"live points" + session, "live points: --fixed F.csv is required"},
      {"live points" + session + " --fixed f.csv --landmark-rule strict",
       "--landmark-rule must be plus or filtered, not 'strict'"},
      {"live surface" + session + " --fixed f.csv", "--surface S.stl is required"},
      {"live surface" + session + " --fixed f.csv --surface s.stl --spacing-mm 200",
       "--spacing-mm must be from 0 to 100"},
      {"live hand-eye" + session + " --camera Tags", "'Tags': transform name 'Tags'"},
      {"live hand-eye" + session + " --camera TagsToCamA --accept-rotation-deg 0",
       "--accept-rotation-deg must be > 0"},
      {"live pivot --server nowhere --secret-file " + Path("secret.txt"), "nowhere"},
  };
  for (const auto& refusal : refusals) {
    SCOPED_TRACE(refusal.arguments);
    const Outcome o = Calibrate(refusal.arguments);
    EXPECT_EQ(o.exit_code, 1) << o.err;
    EXPECT_NE(o.err.find(refusal.message), std::string::npos) << o.err;
    EXPECT_NE(o.err.find("usage:"), std::string::npos) << o.err;
  }
  // A secret file that cannot be read is an error naming it (not a wrong command line).
  const Outcome secret =
      Calibrate("live pivot --server 127.0.0.1:1 --secret-file " + Path("missing.txt"));
  EXPECT_EQ(secret.exit_code, 1) << secret.err;
  EXPECT_NE(secret.err.find("missing.txt: cannot be read"), std::string::npos) << secret.err;
  const Outcome views =
      Calibrate("live camera" + session + " --camera CamA --board chessboard:9x6:25 --views 3");
  EXPECT_EQ(views.exit_code, 2) << views.err;
  EXPECT_NE(views.err.find("--views: expected an integer from 10 to 200, got '3' (fewer views "
                           "cannot be trusted)"),
            std::string::npos)
      << views.err;
  const Outcome help = Calibrate("live pivot --help");
  EXPECT_EQ(help.exit_code, 0) << help.err;
  EXPECT_NE(help.out.find("ostnav-calibrate live pivot|axis|points|surface|hand-eye|camera"),
            std::string::npos)
      << help.out;
}

}  // namespace
}  // namespace ostnav
