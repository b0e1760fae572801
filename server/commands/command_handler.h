#pragma once
// The server's OpenIGTLink COMMAND dispatcher: PlusServer-style XML commands in, XML replies out.
// Plug it into the OpenIGTLink server as IgtlServerHandlers::command:
//
//   CommandHandler commands(server.bus(), server.repository(), &recorder, store, options);
//   handlers.command = commands.Callback();
//
// Request text: <Command Name="StartCapture" Kind="pivot" Tool="Stylus" Reference="Reference"/>
// (the COMMAND's name is used when the XML has no Name). Reply text:
//   <Command Name="StartCapture"><Result>true</Result><Message>...</Message><Taken>12</Taken>...
// with one element per extra field (CommandReply below reads it back).
//
// Commands and their attributes (all but GetStatus are control commands):
//   GetStatus                                 device health (status()), recording, capture
//   StartRecording [Transforms="A B"] [Prefix] a new sequence file (the default set otherwise)
//   StopRecording                             File, Files, Frames, Dropped
//   StartCapture Kind=pivot|axis|points|landmarks|surface|hand-eye Tool [Reference] [Poses]
//                [Novelty=on|off] [SpacingMm] [CameraTool Camera] [LandmarkRule=plus|filtered]
//                                             Reference defaults to Reference when the frame graph
//                                             has it, else Tracker; Poses to 300/200/50/4/300
//                                             (landmarks: how many; surface: how many points).
//                                             Only poses that add information are taken
//                                             (calibration/pose_novelty.h): pivot 3 mm and 5 deg
//                                             from the last one taken, axis 5 deg, surface
//                                             SpacingMm (default 2) travelled; Novelty=off takes
//                                             every OK pose. landmarks: Tool is the marker frame
//                                             ("Stylus", its tip must be calibrated), a landmark
//                                             is the tip held still 1 s while the shaft pivots
//                                             (LandmarkRule: PLUS's rule by default, "filtered"
//                                             for calibration/landmark_detector.h's filtered one);
//                                             surface: Tool is the tip frame ("StylusTip");
//                                             hand-eye (Poses 30): Tool the body's marker frame
//                                             ("Reference") in Reference ("Tracker"), CameraTool
//                                             its tag frame ("ReferenceTags") seen by Camera
//                                             ("CamA"); pose pairs of one instant, both OK, the
//                                             markers moved 5 mm and turned 5 deg since the last
//                                             pair taken (capture/calibration_capture.h)
//   GetCaptureProgress                        Taken, Wanted, Skipped, Redundant (not novel),
//                                             RotationSpreadDeg, PositionRmsMm, Complete;
//                                             landmarks: Landmarks ("x y z;x y z", reference)
//   StopCapture                               the result and its quality, kept pending; a refused
//                                             capture (too little rotation, ...) replies false
//                                             with the reason and leaves nothing pending.
//                                             pivot: TipInToolMm, RmsMm, ResidualsMm (per pose),
//                                             ...; axis: AxisInTool, WobbleRmsDeg, ...;
//                                             landmarks: Landmarks, LandmarkRmsMm; surface:
//                                             Points ("x y z;..."); hand-eye: TransformName and
//                                             Matrix (<Camera>To<Reference>), SecondTransformName
//                                             and SecondMatrix (<CameraTool>To<Tool>),
//                                             RotationRmsDeg, TranslationRmsMm, per pair
//                                             RotationResidualsDeg, TranslationResidualsMm,
//                                             Outliers (1/0); registration inputs are not
//                                             pending (the client registers, then
//                                             SetRegistration)
//   StartCapture Kind=camera Camera Board [Views]
//                                             views of a calibration board in a camera device's
//                                             frames (Camera: its name, "CamA"; Board as
//                                             calibration/calibration_board.h: "chessboard:9x6:25";
//                                             Views 15, 10..200), taken when they show a new tilt
//                                             or a new image region
//                                             (capture/camera_calibration_capture.h). Its
//                                             GetCaptureProgress: Taken, Wanted, Frames, Skipped
//                                             (no board), Redundant, BoardSeen, LastReason,
//                                             Coverage ("a b c;d e f;g h i", views per image
//                                             region), TiltSpreadDeg, MaxTiltDeg, Complete. Its
//                                             StopCapture: Camera, Board, Width, Height, Fx, Fy,
//                                             Cx, Cy, Distortion, RmsPx, PerImagePx, ViewNames,
//                                             TiltSpreadDeg, IntrinsicsFile (where an accept
//                                             saves), ImagesFolder (the views as PNG), Quality,
//                                             Acceptable; pending until accepted
//   AcceptCalibration                         writes the pending result as a new version;
//                                             camera: the camera's intrinsics file (atomic, the
//                                             previous kept as FILE.N), in force from the
//                                             camera's next frame (InForce);
//                                             hand-eye: both transforms (Second* fields), the
//                                             second written but not loaded (SecondLoaded=false)
//                                             when loading it would close a cycle of frames
//   SetRegistration TransformName=FromToTo Matrix="16 row-major numbers"
//                                             sets and writes a registration (a new version)
//   ReloadCalibration [File]                  reads the calibration file(s) again
//
// Control commands need the server's control secret in the COMMAND's metadata key
// "ControlSecret" (compared in constant time). Without it, with a wrong one, or when the server
// has no secret configured (then every control command is refused), the reply is false with the
// reason and the refusal is logged with the client's address. GetStatus is answered without the
// secret: it reads, it changes nothing, and monitoring tools need it.
//
// Commands are handled one at a time (a mutex); each runs on the calling client's thread.

#include "core/transform_repository.h"
#include "igtl/command_message.h"
#include "igtl/message.h"
#include "server/calibration_store.h"
#include "server/capture/calibration_capture.h"
#include "server/capture/camera_calibration_capture.h"
#include "server/frame_bus.h"
#include "server/network/igtl_server.h"
#include "server/recording/recorder.h"

#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace ostnav::server {

inline constexpr std::string_view kControlSecretKey = "ControlSecret";

struct CommandHandlerOptions {
  std::optional<std::string> control_secret;  // ServerConfig::control_secret
  std::function<std::string()> status;        // device health for GetStatus
  std::filesystem::path captures_folder;      // capture sequence files go here (created)
  // The camera devices a camera capture may use (empty or unset: none).
  std::function<std::vector<CameraForCapture>()> cameras;
};

// A reply read back (for clients, wizards and tests).
struct CommandReply {
  std::string name;  // the Name attribute
  bool result = false;
  std::string message;
  std::map<std::string, std::string> fields;  // every other child element's text

  // The field's text, or std::out_of_range naming it.
  const std::string& Field(const std::string& key) const;
};
// Throws std::invalid_argument if `xml` is not a <Command> reply.
CommandReply ParseCommandReply(std::string_view xml);
// The reply text as PlusServer words it: <Command Name=".."><Result>true|false</Result>
// <Message>..</Message> and one element per field</Command>, escaped by tinyxml2.
std::string FormatCommandReply(std::string_view name, bool result, std::string_view message,
                               const std::vector<std::pair<std::string, std::string>>& fields = {});

class CommandHandler {
 public:
  using Callback =
      std::function<std::string(const ClientInfo&, const igtl::Message&, const igtl::Command&)>;

  // `recorder` may be null (then recording commands are refused, saying so). Everything passed
  // must outlive the handler.
  CommandHandler(FrameBus& bus, TransformRepository& repository, Recorder* recorder,
                 CalibrationStore& store, CommandHandlerOptions options);
  ~CommandHandler();  // ends a running capture
  CommandHandler(const CommandHandler&) = delete;
  CommandHandler& operator=(const CommandHandler&) = delete;

  // IgtlServerHandlers::command: the secret is read from the message's metadata.
  std::string Handle(const ClientInfo& client, const igtl::Message& message,
                     const igtl::Command& command);
  Callback AsCallback();

  // The same on the text alone: `secret` as carried (nullopt: none); `client` names the caller
  // in logs; `fallback_name` is used when the XML has no Name.
  std::string HandleText(std::string_view xml, const std::optional<std::string>& secret,
                         std::string_view client, std::string_view fallback_name = {});

  bool capture_running() const;
  bool has_pending_result() const;

 private:
  struct Request;
  struct Reply;
  Reply Dispatch(const Request& request);
  Reply GetStatus();
  Reply StartRecording(const Request& request);
  Reply StopRecording();
  Reply StartCapture(const Request& request);
  Reply GetCaptureProgress();
  Reply StopCapture();
  Reply AcceptCalibration(const Request& request);
  Reply SetRegistration(const Request& request);
  Reply ReloadCalibration(const Request& request);
  // The camera capture (Kind="camera"): its own capture and pending intrinsics.
  Reply StartCameraCapture(const Request& request);
  Reply CameraProgress();
  Reply StopCameraCapture();
  Reply AcceptIntrinsics(const Request& request);
  // Empty when the secret is right; otherwise why it is refused.
  std::string SecretProblem(const std::optional<std::string>& secret) const;

  FrameBus& bus_;
  TransformRepository& repository_;
  Recorder* recorder_;
  CalibrationStore& store_;
  CommandHandlerOptions options_;

  mutable std::mutex mutex_;  // one command at a time
  std::unique_ptr<CalibrationCapture> capture_;
  FrameBus::Subscription capture_subscription_;
  std::optional<CaptureResult> pending_;
  struct PendingIntrinsics {
    CameraCaptureResult result;
    std::string camera;
    std::filesystem::path file;  // the camera's intrinsics file
    std::filesystem::path images_folder;
  };
  std::unique_ptr<CameraCalibrationCapture> camera_capture_;
  std::optional<PendingIntrinsics> pending_intrinsics_;
};

// True if both are equal, in time that depends only on their lengths.
bool ConstantTimeEquals(std::string_view a, std::string_view b);

}  // namespace ostnav::server
