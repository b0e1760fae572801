#pragma once
// The camera calibration capture (StartCapture Kind="camera"): views of a calibration board taken
// from a camera device's own frames in the running server (a V4L2 camera can be opened by one
// process only, so the server captures, not the wizard), until enough views that add information
// are taken; then the camera's intrinsics and distortion (calibration/camera_calibration.h, the
// same solver as `ostnav-calibrate camera --images`).
//
//   CameraCalibrationCapture capture(spec, &camera_device);   // observes the device's frames
//   capture.Progress();                      // 7 of 15 views, coverage, tilt spread
//   CameraCaptureResult result = capture.Finish();   // throws RefusedInput with the reason
//
// The camera thread only hands each frame over (OnImage keeps a copy of the latest); a worker
// thread of the capture looks for the board in it (calibration/calibration_board.h), so the
// tracking of the camera's tag bodies never waits for a board search. Frames that arrive while
// the worker is busy are not looked at (they are counted as frames, not as views).
//
// Which views are taken (the rule of OpenCV's and Kalibr's calibration helpers: a view must show
// the board at a new tilt or in a new part of the image): a view with the board found is taken
// when, against every view taken so far, its board normal turned at least min_tilt_change_deg or
// its centre (the mean of its board pixels) moved at least min_shift_fraction of the image width.
// Otherwise it is redundant (counted, not kept). The normal comes from the board's pose through
// the camera's current intrinsics (spec.guess): a rough guess is enough to tell tilts apart.
//
// Coverage, for the technician: the taken views' board centres counted in a 3x3 grid over the
// image, and the tilt spread (the largest angle between two views' normals; the calibration
// refuses less than CameraCalibrationOptions::min_tilt_spread_deg).
//
// Every view taken is written as a PNG into spec.images_folder (view_01.png, ...), so
// `ostnav-calibrate camera --images FOLDER --board BOARD` computes the same result offline; it is
// kept when the calibration is refused (for diagnosis). The worker writes it without holding the
// lock the camera thread takes, so OnImage never waits for a PNG.

#include "calibration/calibration_board.h"
#include "calibration/camera_calibration.h"
#include "server/devices/camera/camera_device.h"
#include "server/devices/camera/camera_intrinsics.h"

#include <Eigen/Core>

#include <array>
#include <condition_variable>
#include <filesystem>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

namespace ostnav::server {

// A camera the command handler may capture from: the device and the intrinsics file it reads
// (where an accepted calibration is saved).
struct CameraForCapture {
  std::string name;  // the device's name in the device set ("CamA")
  CameraDevice* device = nullptr;
  std::filesystem::path intrinsics_file;
};

struct CameraCaptureSpec {
  std::string camera;  // the device's name, for messages
  calibration::BoardSpec board;
  int wanted_views = 15;
  double min_tilt_change_deg = 10;
  double min_shift_fraction = 0.15;  // of the image width
  // The camera's current intrinsics, for the tilt of each view; fx <= 0: a guess from the image
  // size (focal length the image width, centre in the middle).
  CameraIntrinsics guess;
  std::filesystem::path images_folder;  // the views taken, as PNG; empty: not written
};

struct CameraCaptureProgress {
  int frames = 0;                 // frames looked at
  int taken = 0;                  // views taken
  int redundant = 0;              // views with the board found but not new enough
  int not_found = 0;              // frames looked at without the board
  bool board_seen = false;        // in the latest frame looked at
  std::string last_reason;        // why the board was not found in the latest frame, if not
  std::array<int, 9> coverage{};  // taken views per image region, row by row (top-left first)
  double tilt_spread_deg = 0;     // largest angle between two taken views' board normals
  double max_tilt_deg = 0;        // largest angle of a taken view's normal from the optical axis
  int wanted = 0;
  bool complete() const { return taken >= wanted; }
};

struct CameraCaptureResult {
  CameraCaptureProgress progress;
  calibration::CameraCalibrationResult calibration;
  int width = 0, height = 0;
  // Whether it may be accepted (the RMS reprojection error not beyond kMaxAcceptableRmsPx);
  // when not, why.
  bool acceptable = false;
  std::string quality = "good";  // "good" or "poor"
  std::string quality_reason;
};

// Beyond this RMS reprojection error a calibration is poor whatever the wizard's limit: the
// board was not flat, not the board given, or the views are blurred.
inline constexpr double kMaxAcceptableRmsPx = 2.0;

class CameraCalibrationCapture {
 public:
  // Observes `device`'s frames when it is given (tests feed OnImage themselves). Throws
  // std::invalid_argument for wanted_views < 1 or a board without points.
  CameraCalibrationCapture(CameraCaptureSpec spec, CameraDevice* device);
  ~CameraCalibrationCapture();  // stops observing and the worker
  CameraCalibrationCapture(const CameraCalibrationCapture&) = delete;
  CameraCalibrationCapture& operator=(const CameraCalibrationCapture&) = delete;

  // A frame from the camera (any thread): kept as the latest, for the worker.
  void OnImage(const CameraImage& image);
  // Waits (at most timeout_s) until the worker has looked at every frame handed over so far;
  // true if it has. For tests that feed frames one by one.
  bool WaitIdle(double timeout_s) const;

  CameraCaptureProgress Progress() const;
  const CameraCaptureSpec& spec() const { return spec_; }
  // Stops observing and the worker, then calibrates on the views taken. Throws RefusedInput with
  // the reason: no frame came, the board was never found (with the detector's reason), too few
  // views, too little tilt.
  CameraCaptureResult Finish();

 private:
  struct TakenView {
    Eigen::Vector3d normal_in_camera;  // the board's z axis in the camera frame
    Eigen::Vector2d centre_px;
  };
  void Work();
  void Look(const CameraImage& image);  // the worker's step on one frame
  // With the board found in `image`: takes the view if it is new (the caller holds mutex_;
  // `view` is moved into views_ when taken). True if taken.
  bool TakeView(const CameraImage& image, const std::optional<Eigen::Vector3d>& normal,
                const Eigen::Vector2d& centre, calibration::CameraCalibrationView& view);
  // The view's PNG, written without the lock (a failure is logged: the view is still taken).
  void WriteView(const CameraImage& image, const std::filesystem::path& png) const;
  void StopObserving();

  CameraCaptureSpec spec_;
  CameraDevice* device_;
  std::vector<Eigen::Vector3d> board_points_;

  mutable std::mutex mutex_;
  mutable std::condition_variable wake_;
  std::optional<CameraImage> latest_;  // handed over, not looked at yet
  bool busy_ = false;                  // the worker is looking at a frame
  bool stop_ = false;
  CameraCaptureProgress progress_;
  std::vector<TakenView> taken_;
  std::vector<calibration::CameraCalibrationView> views_;
  int width_ = 0, height_ = 0;  // of the first frame looked at
  std::thread worker_;
};

}  // namespace ostnav::server
