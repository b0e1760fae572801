// The live wizards (`ostnav-calibrate live ...`) driven by script, no human: a real ostnav-server
// process on the virtual operating room (the simulated Vega it starts itself, with a scenario
// written here: pivoting, spinning, divots touched hands-free with the shaft rocking, the tip
// swept over a face), the wizard as a real program answering with --yes / --no. Each result is
// checked against the simulator's truth; a rejected result (--no, or over the acceptance limit)
// must leave the previous calibration file byte-identical and in force (checked on the server's
// stream).
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "core/tcp.h"
#include "core/transform_repository.h"
#include "igtl/transform_client.h"
#include "registration/closest_point.h"
#include "registration/triangle_mesh.h"
#include "tests/support/live_processes.h"
#include "tests/support/scenario_json.h"
#include "tests/support/test_surfaces.h"

#include <gtest/gtest.h>

#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

namespace ostnav {
namespace {

namespace fs = std::filesystem;

const std::string kRoms = std::string(OSTNAV_SHARED_DIR) + "/data/plus/NdiToolDefinitions/";
const char* kSecret = "wizard test secret";
// The simulated stylus's tip in its marker frame (as configs/calibrations/StylusTipToStylus.json).
const Eigen::Vector3d kTipInStylus(12.5, -4.0, -158.0);
// The reference frame, static 1.5 m in front of the Vega, where its volume is widest before the
// knee (1.53 m), so the rocking stylus keeps every marker inside.
const Rigid3 kReferenceToTracker = FromRotationVector(Eigen::Vector3d(0, -1.5707963267948966, 0),
                                                      Eigen::Vector3d(-40, -60, -1500));

using test::ReadFile;
using test::WriteFile;

using test::Json3;
using test::JsonPose;

// StylusToTracker with the tip at `tip_in_tracker` and the stylus turned by `rotation`.
Rigid3 StylusWithTipAt(const Eigen::Vector3d& tip_in_tracker, const Eigen::Matrix3d& rotation) {
  Rigid3 pose = Rigid3::Identity();
  pose.linear() = rotation;
  pose.translation() = tip_in_tracker - rotation * kTipInStylus;
  return pose;
}

// The stylus orientation of the hands-free scenarios: the shaft towards the tracker, tilted.
Eigen::Matrix3d StylusOrientation() {
  return Eigen::AngleAxisd(0.2, Eigen::Vector3d(1, 1, 0).normalized()).matrix();
}

// A technician's hand on the stylus, sampled at 100 Hz into a recorded motion.
class HandPath {
 public:
  // Touches the divot at `tip` (tracker frame): the tip still for dwell_s while the shaft rocks
  // 12 degrees either way about the tracker's x axis, twice, ending as it started.
  void Touch(const Eigen::Vector3d& tip, double dwell_s) {
    for (double t = 0; t < dwell_s; t += kStep) {
      const double rock = 12.0 * M_PI / 180 * std::sin(4 * M_PI * t / dwell_s);
      Add(tip, Eigen::AngleAxisd(rock, Eigen::Vector3d::UnitX()).matrix() * StylusOrientation());
    }
  }
  // The tip from where it is through `points` (tracker frame) at speed_mm_s, the stylus held at
  // one angle.
  void Slide(const std::vector<Eigen::Vector3d>& points, double speed_mm_s) {
    Eigen::Vector3d from = tips_.empty() ? points.front() : tips_.back();
    for (const Eigen::Vector3d& to : points) {
      const double length = (to - from).norm();
      const int steps = std::max(1, static_cast<int>(std::ceil(length / (speed_mm_s * kStep))));
      for (int s = 1; s <= steps; ++s) {
        const double f = static_cast<double>(s) / steps;
        Add((1 - f) * from + f * to, StylusOrientation());
      }
      from = to;
    }
  }
  void Write(const fs::path& path) const {
    Sequence sequence;
    for (std::size_t i = 0; i < poses_.size(); ++i) {
      SequenceFrame frame;
      frame.timestamp_s = static_cast<double>(i) * kStep;
      frame.frame_number = static_cast<std::int64_t>(i);
      frame.transforms.push_back({"StylusToTracker", poses_[i].matrix(), PoseStatus::kOk});
      sequence.frames.push_back(std::move(frame));
    }
    WriteSequenceFile(path, sequence);
  }

 private:
  static constexpr double kStep = 0.01;
  void Add(const Eigen::Vector3d& tip, const Eigen::Matrix3d& rotation) {
    tips_.push_back(tip);
    poses_.push_back(StylusWithTipAt(tip, rotation));
  }
  std::vector<Eigen::Vector3d> tips_;
  std::vector<Rigid3> poses_;
};

using Outcome = test::ProgramOutcome;

// A scratch folder with a device set for the simulated Vega, a calibration file and a secret;
// ostnav-server runs on it as a child process (it starts the simulator itself).
class LiveWizard : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir_ = fs::temp_directory_path() /
           ("ostnav_wizard_" + std::string(info->name()) + "_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "calibrations");
    WriteFile(dir_ / "secret.txt", std::string(kSecret) + "\n");
  }
  void TearDown() override {
    StopServer();
    fs::remove_all(dir_);
  }

  fs::path Path(const std::string& name) const { return dir_ / name; }

  // The calibration file the config lists, with the tip at `tip_in_stylus`.
  void WriteTipCalibration(const Eigen::Vector3d& tip_in_stylus) {
    TransformRepository repository;
    Rigid3 tip_to_stylus = Rigid3::Identity();
    tip_to_stylus.translation() = tip_in_stylus;
    repository.SetStatic("StylusTipToStylus", tip_to_stylus);
    repository.SaveStatic(TipFile(), "the wizard test's previous calibration");
  }
  fs::path TipFile() const { return dir_ / "calibrations" / "StylusTipToStylus.json"; }

  // Starts ostnav-server on a scenario whose stylus moves by `stylus_motion` (a motion object).
  void StartServer(const std::string& stylus_motion) {
    test::WriteStylusRoom(dir_, kRoms, kReferenceToTracker, stylus_motion, 11, kSecret);
    // --port 0: a free port (never the fixed ones other tests use).
    ASSERT_TRUE(server_.Start(Path("config.json"), dir_, 20)) << server_.Log();
    port_ = server_.port();
  }

  void StopServer() { server_.Stop(); }

  // ostnav-calibrate live <kind> against the server, bounded by `timeout` (coreutils).
  Outcome Wizard(const std::string& kind, const std::string& arguments) const {
    return test::RunProgram("ostnav-calibrate live " + kind +
                                " --server 127.0.0.1:" + std::to_string(port_) + " --secret-file " +
                                Path("secret.txt").string() + " --timeout-s 100 " + arguments,
                            Path("wizard"), 150);
  }

  // The tip the server applies now, from its stream: StylusTipToReference composed back into the
  // stylus frame with the same frame's StylusToTracker and ReferenceToTracker.
  Eigen::Vector3d TipInForce() const {
    igtl::TransformClient client({.host = "127.0.0.1", .port = port_});
    EXPECT_TRUE(client.WaitConnected(5.0));
    for (int attempt = 0; attempt < 200; ++attempt) {
      const auto tip = client.Latest("StylusTipToReference");
      const auto stylus = client.Latest("StylusToTracker");
      const auto reference = client.Latest("ReferenceToTracker");
      if (tip && stylus && reference && tip->transform.status == PoseStatus::kOk &&
          stylus->transform.status == PoseStatus::kOk &&
          tip->transform.timestamp == stylus->transform.timestamp &&
          stylus->transform.timestamp == reference->transform.timestamp) {
        const Rigid3 tip_to_stylus = FromMatrix(stylus->transform.from_to_to).inverse() *
                                     FromMatrix(reference->transform.from_to_to) *
                                     FromMatrix(tip->transform.from_to_to);
        return tip_to_stylus.translation();
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    ADD_FAILURE() << "no consistent frame of the three transforms within 2 s";
    return Eigen::Vector3d::Constant(NAN);
  }

  fs::path dir_;
  test::ServerProcess server_;
  int port_ = 0;
};

Rigid3 ReadCalibration(const fs::path& file, const std::string& name) {
  TransformRepository repository;
  repository.LoadStatic(file);
  const std::vector<std::string> frames = {name.substr(0, name.find("To")),
                                           name.substr(name.find("To") + 2)};
  const TransformResult result = repository.Get(frames[0], frames[1], 0.0);
  EXPECT_TRUE(result.ok()) << result.reason;
  return result.pose.transform;
}

double AngleDeg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return std::atan2(a.cross(b).norm(), a.dot(b)) * 180 / M_PI;
}

// A pivot about a divot 1.55 m in front of the Vega: the tip truth is the scenario's tip_mm.
std::string PivotMotion() {
  const Rigid3 central = StylusWithTipAt(Eigen::Vector3d(0, 0, -1550), Eigen::Matrix3d::Identity());
  return R"({"type": "pivot", "pose": )" + JsonPose(central) + R"(, "tip_mm": )" +
         Json3(kTipInStylus) + R"(, "cone_half_angle_deg": 25, "period_s": 2, "spin_deg": 30})";
}

// ------------------------------------------------------------------------------------------------

// Accepted: a new version near the truth, the previous one kept beside it as it was. At 0.12 mm
// RMS marker noise and 60 novel poses the tip comes within a few tenths of a millimetre.
TEST_F(LiveWizard, PivotAcceptedSavesANewVersionNearTheTruth) {
  const Eigen::Vector3d previous_tip(10.0, -3.0, -150.0);
  WriteTipCalibration(previous_tip);
  const std::string previous_text = ReadFile(TipFile());
  StartServer(PivotMotion());

  const Outcome o = Wizard("pivot", "--poses 60 --accept-rms-mm 1.0 --yes");
  ASSERT_EQ(o.exit_code, 0) << o.out << o.err;
  EXPECT_NE(o.out.find("step 1: put the tip of Stylus in a divot"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("Stylus OK  Reference OK"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("] 60 of 60"), std::string::npos) << o.out;  // the progress bar
  EXPECT_NE(o.out.find("per-pose residuals"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("saved StylusTipToStylus version 2"), std::string::npos) << o.out;

  const Eigen::Vector3d tip = ReadCalibration(TipFile(), "StylusTipToStylus").translation();
  EXPECT_LT((tip - kTipInStylus).norm(), 0.5) << tip.transpose();
  std::cout << "[ measured ] pivot tip error " << (tip - kTipInStylus).norm() << " mm\n";
  EXPECT_EQ(ReadFile(TipFile().string() + ".1"), previous_text);  // the previous version kept
  EXPECT_LT((TipInForce() - tip).norm(), 0.01);                   // and the new one in force
}

// Rejected with --no, then over the acceptance limit with --yes: nothing is written either
// time, and the server keeps applying the previous tip.
TEST_F(LiveWizard, RejectedPivotLeavesThePreviousCalibrationInForce) {
  const Eigen::Vector3d previous_tip(10.0, -3.0, -150.0);
  WriteTipCalibration(previous_tip);
  const std::string previous_text = ReadFile(TipFile());
  StartServer(PivotMotion());

  // Both runs start on the scenario's clock as the demo's wizards do (scenario time = a pose's
  // measurement time less scenario zero): the first waits for the stream to reach 2 s after now,
  // the second is told its phase began 1000 s ago and says so.
  const double now_unix_s =
      std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  const Outcome rejected =
      Wizard("pivot", "--poses 40 --no --scenario-zero-unix-s " + std::to_string(now_unix_s) +
                          " --start-at-scenario-s 2");
  EXPECT_EQ(rejected.exit_code, 3) << rejected.out << rejected.err;
  EXPECT_NE(rejected.out.find("waiting for scenario time 2.00 s"), std::string::npos)
      << rejected.out;
  EXPECT_NE(rejected.out.find(": starting"), std::string::npos) << rejected.out;
  EXPECT_NE(rejected.out.find("rejected: nothing is saved"), std::string::npos) << rejected.out;
  EXPECT_EQ(ReadFile(TipFile()), previous_text);
  EXPECT_FALSE(fs::exists(TipFile().string() + ".1"));

  const Outcome over =
      Wizard("pivot", "--poses 40 --accept-rms-mm 0.001 --yes --scenario-zero-unix-s " +
                          std::to_string(now_unix_s - 1000) + " --start-at-scenario-s 1");
  EXPECT_EQ(over.exit_code, 2) << over.out << over.err;
  EXPECT_NE(over.out.find("s past this step's start at 1.00 s"), std::string::npos) << over.out;
  EXPECT_NE(over.out.find("NOT ACCEPTABLE: RMS"), std::string::npos) << over.out;
  EXPECT_EQ(ReadFile(TipFile()), previous_text);
  EXPECT_FALSE(fs::exists(TipFile().string() + ".1"));
  EXPECT_LT((TipInForce() - previous_tip).norm(), 0.01);
}

// The axis: the shaft of this stylus is tilted 3 degrees from the line through the tip and the
// marker origin, which the pivot alone assumes; the wizard finds the tilt.
TEST_F(LiveWizard, AxisFindsTheShaftAndSavesItWithTheTip) {
  WriteTipCalibration(kTipInStylus);
  const Eigen::Vector3d along_tip = -kTipInStylus.normalized();
  const Eigen::Vector3d shaft =
      Eigen::AngleAxisd(3.0 * M_PI / 180, along_tip.cross(Eigen::Vector3d::UnitX()).normalized()) *
      along_tip;
  const Rigid3 central = StylusWithTipAt(Eigen::Vector3d(0, 0, -1550), Eigen::Matrix3d::Identity());
  StartServer(R"({"type": "spin", "pose": )" + JsonPose(central) + R"(, "tip_mm": )" +
              Json3(kTipInStylus) + R"(, "shaft": )" + Json3(shaft) +
              R"(, "spin_deg": 150, "period_s": 3})");

  const Outcome o = Wizard("axis", "--poses 30 --yes");
  ASSERT_EQ(o.exit_code, 0) << o.out << o.err;
  EXPECT_NE(o.out.find("wobble"), std::string::npos) << o.out;
  const Rigid3 tip_to_stylus = ReadCalibration(TipFile(), "StylusTipToStylus");
  EXPECT_LT((tip_to_stylus.translation() - kTipInStylus).norm(), 1e-6);  // the tip kept
  const Eigen::Vector3d found = -tip_to_stylus.linear().col(2);          // -Z is the shaft
  EXPECT_LT(AngleDeg(found, shaft), 0.5) << found.transpose();
  std::cout << "[ measured ] axis error " << AngleDeg(found, shaft) << " deg\n";
  EXPECT_GT(AngleDeg(found, along_tip), 2.0);
}

// ------------------------------------------------------------------------------------------------
// Registration: the image frame is where the fixed fiducials and the mesh live; its truth is
// ReferenceToImage = inverse(ImageToTracker) * ReferenceToTracker.

Rigid3 ImageToTracker() {
  // The image's anterior (+y) towards the tracker (+z), 1.6 m away.
  return FromRotationVector(Eigen::Vector3d(M_PI / 2, 0, 0.2), Eigen::Vector3d(10, -20, -1630));
}
Rigid3 TrueReferenceToImage() {
  return ImageToTracker().inverse() * kReferenceToTracker;
}

void WritePointsCsv(const fs::path& path, const std::vector<Eigen::Vector3d>& points) {
  std::ostringstream text;
  text.precision(10);
  for (const Eigen::Vector3d& p : points) text << p.x() << "," << p.y() << "," << p.z() << "\n";
  WriteFile(path, text.str());
}

// The largest distance between where a registration and the truth map `points` (reference).
double MaxErrorMm(const Rigid3& reference_to_image, const std::vector<Eigen::Vector3d>& points) {
  double worst = 0;
  for (const Eigen::Vector3d& p : points) {
    worst = std::max(worst, (reference_to_image * p - TrueReferenceToImage() * p).norm());
  }
  return worst;
}

// Five fiducials (an irregular layout), touched in a different order than the unnamed fixed
// file lists them: the point matcher pairs them, unambiguously.
TEST_F(LiveWizard, PointsTouchedHandsFreeAreMatchedAndRegistered) {
  WriteTipCalibration(kTipInStylus);
  const std::vector<Eigen::Vector3d> fiducials_in_tracker = {
      {0, 0, -1550}, {60, 10, -1540}, {20, 70, -1565}, {-55, 40, -1530}, {-20, -60, -1555}};
  std::vector<Eigen::Vector3d> fixed;
  for (const Eigen::Vector3d& f : fiducials_in_tracker) {
    fixed.push_back(ImageToTracker().inverse() * f);
  }
  std::swap(fixed[0], fixed[3]);  // the file's order is not the touching order
  std::swap(fixed[1], fixed[4]);
  WritePointsCsv(Path("fixed.csv"), fixed);

  HandPath hand;
  for (int cycle = 0; cycle < 5; ++cycle) {  // the technician goes round again and again
    for (const Eigen::Vector3d& fiducial : fiducials_in_tracker) {
      hand.Slide({fiducial}, 150.0);
      hand.Touch(fiducial, 1.4);
    }
  }
  hand.Write(Path("touches.igs.mha"));
  StartServer(R"({"type": "recorded", "file": ")" + Path("touches.igs.mha").string() +
              R"(", "transform": "StylusToTracker"})");

  const Outcome o = Wizard("points", "--fixed " + Path("fixed.csv").string() + " --yes");
  ASSERT_EQ(o.exit_code, 0) << o.out << o.err;
  EXPECT_NE(o.out.find("fiducial 5 of 5 taken"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("unambiguous"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("leave-one-out"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("predicted TRE"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("saved ReferenceToImage version 1"), std::string::npos) << o.out;

  std::vector<Eigen::Vector3d> in_reference;
  for (const Eigen::Vector3d& f : fiducials_in_tracker) {
    in_reference.push_back(kReferenceToTracker.inverse() * f);
  }
  const Rigid3 found =
      ReadCalibration(Path("calibrations/ReferenceToImage.json"), "ReferenceToImage");
  // Landmarks average about a second of 60 Hz poses (0.12 mm marker noise): within 0.5 mm.
  EXPECT_LT(MaxErrorMm(found, in_reference), 0.5);
  std::cout << "[ measured ] points: largest error at a fiducial "
            << MaxErrorMm(found, in_reference) << " mm\n";
}

// Surface: four fiducials on a face, then the tip swept over it; ICP from the paired-point result
// with the fiducials kept. The registration maps the face within half a millimetre of the truth.
TEST_F(LiveWizard, SurfaceRefinesTheFiducialRegistrationOnAFace) {
  WriteTipCalibration(kTipInStylus);
  const registration::TriangleMesh head = registration::MakeHeadSurface(20000);
  registration::SaveTriangleMesh(head, Path("head.stl"));
  const registration::ClosestPointTree surface(head);
  // A point of the face at image (x, z), found from in front (the face looks towards +y).
  auto on_face = [&](double x, double z) {
    Eigen::Vector3d p(x, 200, z);
    for (int i = 0; i < 6; ++i) p.y() = surface.Closest(p).point.y();
    return surface.Closest(p).point;
  };
  const std::vector<Eigen::Vector3d> fiducials_in_image = {on_face(-45, 40), on_face(40, 45),
                                                           on_face(-30, -50), on_face(35, -35)};
  WritePointsCsv(Path("fixed.csv"), fiducials_in_image);

  std::vector<Eigen::Vector3d> sweep;  // a raster over the face, 12 mm between lines
  for (int line = 0; line < 9; ++line) {
    const double z = -45 + 12.0 * line;
    for (int step = 0; step <= 40; ++step) {
      const double x = (line % 2 == 0 ? -50 : 50) + (line % 2 == 0 ? 2.5 : -2.5) * step;
      sweep.push_back(ImageToTracker() * on_face(x, z));
    }
  }
  // From a face point to another over the skin (every 2 mm on the face), in the tracker frame.
  auto over_face = [&](const Eigen::Vector3d& from_image, const Eigen::Vector3d& to_image) {
    std::vector<Eigen::Vector3d> path;
    const int steps = static_cast<int>(std::ceil((to_image - from_image).norm() / 2.0));
    for (int s = 1; s <= steps; ++s) {
      const Eigen::Vector3d p = from_image + (to_image - from_image) * s / steps;
      path.push_back(ImageToTracker() * on_face(p.x(), p.z()));
    }
    return path;
  };
  HandPath hand;
  Eigen::Vector3d at = ImageToTracker().inverse() * sweep.back();
  for (int cycle = 0; cycle < 4; ++cycle) {
    for (const Eigen::Vector3d& f : fiducials_in_image) {
      hand.Slide(over_face(at, f), 150.0);
      hand.Touch(ImageToTracker() * f, 1.4);
      at = f;
    }
    hand.Slide(over_face(at, ImageToTracker().inverse() * sweep.front()), 150.0);
    hand.Slide(sweep, 80.0);
    at = ImageToTracker().inverse() * sweep.back();
  }
  hand.Write(Path("face.igs.mha"));
  StartServer(R"({"type": "recorded", "file": ")" + Path("face.igs.mha").string() +
              R"(", "transform": "StylusToTracker"})");

  const Outcome o = Wizard("surface", "--fixed " + Path("fixed.csv").string() + " --surface " +
                                          Path("head.stl").string() +
                                          " --surface-points 150 --spacing-mm 3 --yes");
  ASSERT_EQ(o.exit_code, 0) << o.out << o.err;
  EXPECT_NE(o.out.find("ICP: converged"), std::string::npos) << o.out;
  EXPECT_NE(o.out.find("saved ReferenceToImage version 1"), std::string::npos) << o.out;
  const Rigid3 found =
      ReadCalibration(Path("calibrations/ReferenceToImage.json"), "ReferenceToImage");
  std::vector<Eigen::Vector3d> face_in_reference;
  for (const Eigen::Vector3d& p : sweep)
    face_in_reference.push_back(kReferenceToTracker.inverse() * p);
  EXPECT_LT(MaxErrorMm(found, face_in_reference), 0.5);
  std::cout << "[ measured ] surface: largest error on the face "
            << MaxErrorMm(found, face_in_reference) << " mm\n";
}

}  // namespace
}  // namespace ostnav
