#include "server/commands/command_handler.h"

#include "core/clock.h"
#include "core/logging.h"
#include "core/refused_input.h"
#include "core/rigid_transform.h"
#include "core/sequence_file.h"
#include "core/transform_name.h"
#include "server/devices/camera/camera_intrinsics.h"

#include <tinyxml2.h>

#include <algorithm>
#include <charconv>
#include <cstdlib>
#include <sstream>
#include <stdexcept>
#include <system_error>
#include <utility>
#include <vector>

namespace ostnav::server {
namespace {

std::string Text(const Eigen::Vector3d& v) {
  std::string text = FormatShortest(v.x());
  text += " ";
  text += FormatShortest(v.y());
  text += " ";
  text += FormatShortest(v.z());
  return text;
}

// Joins text pieces with +=, not operator+ (GCC 12 -O3 warns falsely on "x" + std::string).
template <typename... Parts>
std::string Cat(const Parts&... parts) {
  std::string text;
  ((text += parts), ...);
  return text;
}

std::string Bool(bool value) {
  return value ? "true" : "false";
}

int DefaultPoses(CaptureKind kind) {
  switch (kind) {
    case CaptureKind::kPivot:
      return 300;
    case CaptureKind::kAxis:
      return 200;
    case CaptureKind::kPoints:
      return 50;
    case CaptureKind::kLandmarks:
      return 4;
    case CaptureKind::kSurface:
      return 300;
    case CaptureKind::kHandEye:
      return 30;
  }
  return 300;
}

// Which poses add information, per kind (calibration/pose_novelty.h). A pivot moves and turns;
// a spin about the shaft turns but its marker origin may hardly move; a surface sweep adds a
// point per `spacing_mm` travelled whatever the stylus's angle; a held landmark or point is
// meant to repeat one pose, so nothing is filtered there.
std::optional<calibration::PoseNoveltyOptions> DefaultNovelty(CaptureKind kind, double spacing_mm) {
  switch (kind) {
    case CaptureKind::kPivot:
      return calibration::PoseNoveltyOptions{};
    case CaptureKind::kAxis:
      return calibration::PoseNoveltyOptions{0.0, 5.0};
    case CaptureKind::kSurface:
      return calibration::PoseNoveltyOptions{spacing_mm, 0.0};
    case CaptureKind::kHandEye:
      return calibration::PoseNoveltyOptions{5.0, 5.0};
    case CaptureKind::kPoints:
    case CaptureKind::kLandmarks:
      return std::nullopt;
  }
  return std::nullopt;
}

// "x y z;x y z;..." for lists of points in replies.
std::string PointList(const std::vector<Eigen::Vector3d>& points) {
  std::string text;
  for (const Eigen::Vector3d& point : points) {
    if (!text.empty()) text += ";";
    text += Text(point);
  }
  return text;
}

std::vector<Eigen::Vector3d> LandmarkPositions(const std::vector<calibration::Landmark>& found) {
  std::vector<Eigen::Vector3d> positions;
  for (const calibration::Landmark& landmark : found) positions.push_back(landmark.position);
  return positions;
}

std::string NumberList(const std::vector<double>& values) {
  std::string text;
  for (double value : values) {
    if (!text.empty()) text += " ";
    text += FormatShortest(value);
  }
  return text;
}

// "Pivot" for file names.
std::string Capitalized(std::string text) {
  if (!text.empty()) text[0] = static_cast<char>(std::toupper(static_cast<unsigned char>(text[0])));
  return text;
}

// Names separated by spaces or commas.
std::vector<std::string> SplitNames(const std::string& text) {
  std::string spaced = text;
  std::replace(spaced.begin(), spaced.end(), ',', ' ');
  std::istringstream stream(spaced);
  std::vector<std::string> names;
  for (std::string name; stream >> name;) names.push_back(name);
  return names;
}

std::string Joined(const std::vector<std::filesystem::path>& paths) {
  std::string text;
  for (const auto& path : paths) {
    if (!text.empty()) text += " ";
    text += path.string();
  }
  return text;
}

}  // namespace

bool ConstantTimeEquals(std::string_view a, std::string_view b) {
  // Every byte of the longer string is looked at whatever the contents, so the time says
  // nothing about where the first difference is.
  const std::size_t length = std::max(a.size(), b.size());
  volatile unsigned char difference = a.size() == b.size() ? 0 : 1;
  for (std::size_t i = 0; i < length; ++i) {
    const unsigned char x = i < a.size() ? static_cast<unsigned char>(a[i]) : 0;
    const unsigned char y = i < b.size() ? static_cast<unsigned char>(b[i]) : 0;
    difference = difference | static_cast<unsigned char>(x ^ y);
  }
  return difference == 0;
}

const std::string& CommandReply::Field(const std::string& key) const {
  const auto found = fields.find(key);
  if (found == fields.end()) {
    std::string message = "the reply to ";
    message += name;
    message += " has no field ";
    message += key;
    throw std::out_of_range(message);
  }
  return found->second;
}

std::string FormatCommandReply(std::string_view name, bool result, std::string_view message,
                               const std::vector<std::pair<std::string, std::string>>& fields) {
  tinyxml2::XMLDocument out;
  tinyxml2::XMLElement* command = out.NewElement("Command");
  command->SetAttribute("Name", std::string(name).c_str());
  out.InsertFirstChild(command);
  auto add = [&](const char* key, const std::string& text) {
    tinyxml2::XMLElement* element = out.NewElement(key);
    element->SetText(text.c_str());
    command->InsertEndChild(element);
  };
  add("Result", Bool(result));
  add("Message", std::string(message));
  for (const auto& [key, value] : fields) add(key.c_str(), value);
  tinyxml2::XMLPrinter printer(nullptr, /*compact=*/true);
  out.Print(&printer);
  return printer.CStr();
}

CommandReply ParseCommandReply(std::string_view xml) {
  tinyxml2::XMLDocument document;
  if (document.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
    std::string message = "command reply is not XML: ";
    message += document.ErrorStr();
    throw std::invalid_argument(message);
  }
  const tinyxml2::XMLElement* root = document.RootElement();
  if (!root || std::string_view(root->Name()) != "Command") {
    throw std::invalid_argument("command reply: the root element is not <Command>");
  }
  CommandReply reply;
  if (const char* name = root->Attribute("Name")) reply.name = name;
  for (const tinyxml2::XMLElement* child = root->FirstChildElement(); child;
       child = child->NextSiblingElement()) {
    const std::string key = child->Name();
    const std::string text = child->GetText() ? child->GetText() : "";
    if (key == "Result") {
      reply.result = text == "true";
    } else if (key == "Message") {
      reply.message = text;
    } else {
      reply.fields[key] = text;
    }
  }
  return reply;
}

struct CommandHandler::Request {
  std::string name;
  std::map<std::string, std::string> attributes;
  std::string client;

  std::optional<std::string> Get(const std::string& key) const {
    const auto found = attributes.find(key);
    if (found == attributes.end()) return std::nullopt;
    return found->second;
  }
};

struct CommandHandler::Reply {
  bool result = false;
  std::string message;
  std::vector<std::pair<std::string, std::string>> fields;

  static Reply Ok(std::string message) { return Reply{true, std::move(message), {}}; }
  static Reply Refused(std::string message) { return Reply{false, std::move(message), {}}; }
  Reply& Add(std::string key, std::string value) {
    fields.emplace_back(std::move(key), std::move(value));
    return *this;
  }
};

CommandHandler::CommandHandler(FrameBus& bus, TransformRepository& repository, Recorder* recorder,
                               CalibrationStore& store, CommandHandlerOptions options)
    : bus_(bus),
      repository_(repository),
      recorder_(recorder),
      store_(store),
      options_(std::move(options)) {
  if (!options_.control_secret) {
    OSTNAV_LOG_WARNING(
        "commands: no control secret is configured (server.control_secret), so "
        "every control command will be refused; GetStatus is still answered");
  }
}

CommandHandler::~CommandHandler() {
  capture_subscription_.Reset();
  camera_capture_.reset();  // stops observing the camera
}

CommandHandler::Callback CommandHandler::AsCallback() {
  return [this](const ClientInfo& client, const igtl::Message& message,
                const igtl::Command& command) { return Handle(client, message, command); };
}

std::string CommandHandler::Handle(const ClientInfo& client, const igtl::Message& message,
                                   const igtl::Command& command) {
  std::optional<std::string> secret;
  if (const igtl::MetadataEntry* entry = message.metadata.Find(kControlSecretKey)) {
    secret = entry->value;
  }
  std::string who = client.address;
  who += ":";
  who += std::to_string(client.port);
  return HandleText(command.text, secret, who, command.name);
}

bool CommandHandler::capture_running() const {
  std::lock_guard lock(mutex_);
  return capture_ != nullptr || camera_capture_ != nullptr;
}

bool CommandHandler::has_pending_result() const {
  std::lock_guard lock(mutex_);
  return pending_.has_value() || pending_intrinsics_.has_value();
}

std::string CommandHandler::SecretProblem(const std::optional<std::string>& secret) const {
  if (!options_.control_secret) {
    return "refused: this server has no control secret configured (server.control_secret), so "
           "it accepts no control commands";
  }
  if (!secret) {
    std::string text = "refused: a control command needs the control secret in the metadata key ";
    text += kControlSecretKey;
    return text;
  }
  if (!ConstantTimeEquals(*secret, *options_.control_secret)) {
    return "refused: the control secret is wrong";
  }
  return {};
}

std::string CommandHandler::HandleText(std::string_view xml,
                                       const std::optional<std::string>& secret,
                                       std::string_view client, std::string_view fallback_name) {
  Request request;
  request.client = std::string(client);
  request.name = std::string(fallback_name);
  Reply reply;
  tinyxml2::XMLDocument document;
  const tinyxml2::XMLElement* root = nullptr;
  if (document.Parse(xml.data(), xml.size()) != tinyxml2::XML_SUCCESS) {
    reply = Reply::Refused(Cat("the command is not XML: ", document.ErrorStr()));
  } else if (root = document.RootElement(); !root || std::string_view(root->Name()) != "Command") {
    reply = Reply::Refused("the command's root element must be <Command Name=\"...\" .../>");
  } else {
    for (const tinyxml2::XMLAttribute* a = root->FirstAttribute(); a; a = a->Next()) {
      request.attributes[a->Name()] = a->Value();
    }
    if (auto name = request.Get("Name")) request.name = *name;
    if (request.name != "GetStatus") {
      if (const std::string problem = SecretProblem(secret); !problem.empty()) {
        OSTNAV_LOG_WARNING("command " << request.name << " from " << request.client << " "
                                      << problem);
        reply = Reply::Refused(problem);
      } else {
        std::lock_guard lock(mutex_);
        reply = Dispatch(request);
      }
    } else {
      std::lock_guard lock(mutex_);
      reply = Dispatch(request);
    }
  }
  if (!reply.result) {
    OSTNAV_LOG_INFO("command " << request.name << " from " << request.client
                               << ": false: " << reply.message);
  }

  return FormatCommandReply(request.name, reply.result, reply.message, reply.fields);
}

CommandHandler::Reply CommandHandler::Dispatch(const Request& request) {
  try {
    if (request.name == "GetStatus") return GetStatus();
    if (request.name == "StartRecording") return StartRecording(request);
    if (request.name == "StopRecording") return StopRecording();
    if (request.name == "StartCapture") return StartCapture(request);
    if (request.name == "GetCaptureProgress") return GetCaptureProgress();
    if (request.name == "StopCapture") return StopCapture();
    if (request.name == "AcceptCalibration") return AcceptCalibration(request);
    if (request.name == "SetRegistration") return SetRegistration(request);
    if (request.name == "ReloadCalibration") return ReloadCalibration(request);
  } catch (const std::exception& error) {
    // Every refusal and failure becomes a false reply; the server keeps serving.
    return Reply::Refused(error.what());
  }
  std::string message = "unknown command '";
  message += request.name;
  message +=
      "' (known: GetStatus, StartRecording, StopRecording, StartCapture, "
      "GetCaptureProgress, StopCapture, AcceptCalibration, SetRegistration, "
      "ReloadCalibration)";
  return Reply::Refused(message);
}

CommandHandler::Reply CommandHandler::GetStatus() {
  Reply reply = Reply::Ok(options_.status ? options_.status() : std::string("no status source"));
  const bool recording = recorder_ && recorder_->recording();
  reply.Add("Recording", Bool(recording));
  if (recording) reply.Add("RecordingFile", recorder_->Status().file.string());
  reply.Add("Capture", capture_          ? ToString(capture_->spec().kind)
                       : camera_capture_ ? "camera"
                                         : "none");
  reply.Add("PendingResult", Bool(pending_.has_value() || pending_intrinsics_.has_value()));
  return reply;
}

CommandHandler::Reply CommandHandler::StartRecording(const Request& request) {
  if (!recorder_) return Reply::Refused("this server has no recorder (no recording folder)");
  const std::vector<std::string> names = SplitNames(request.Get("Transforms").value_or(""));
  const std::filesystem::path path =
      recorder_->Start(names, request.Get("Prefix").value_or("Recording"));
  Reply reply = Reply::Ok(Cat("recording to ", path.string()));
  reply.Add("File", path.string());
  return reply;
}

CommandHandler::Reply CommandHandler::StopRecording() {
  if (!recorder_ || !recorder_->recording()) return Reply::Refused("not recording");
  const RecordingStatus status = recorder_->Stop();
  std::ostringstream message;
  message << "recorded " << status.frames_written << " frames, " << status.frames_dropped
          << " dropped";
  Reply reply = Reply::Ok(message.str());
  reply.Add("File", status.file.string());
  reply.Add("Files", Joined(status.files));
  reply.Add("Frames", std::to_string(status.frames_written));
  reply.Add("Dropped", std::to_string(status.frames_dropped));
  return reply;
}

CommandHandler::Reply CommandHandler::StartCapture(const Request& request) {
  if (capture_) {
    std::string message = "a ";
    message += ToString(capture_->spec().kind);
    message += " capture of ";
    message += capture_->spec().tool;
    message += " is running: stop it first";
    return Reply::Refused(message);
  }
  if (camera_capture_) {
    return Reply::Refused(
        Cat("a camera capture of ", camera_capture_->spec().camera, " is running: stop it first"));
  }
  if (request.Get("Kind") == "camera") return StartCameraCapture(request);
  const std::optional<CaptureKind> kind = CaptureKindFromString(request.Get("Kind").value_or(""));
  if (!kind) {
    return Reply::Refused(
        "StartCapture needs Kind=\"pivot\", \"axis\", \"points\", \"landmarks\", "
        "\"surface\", \"hand-eye\" or \"camera\"");
  }
  CaptureSpec spec;
  spec.kind = *kind;
  spec.tool = request.Get("Tool").value_or("");
  if (spec.tool.empty()) return Reply::Refused("StartCapture needs Tool (a frame: \"Stylus\")");
  const std::vector<std::string> frames = repository_.Frames();
  auto known = [&](const std::string& frame) {
    return std::find(frames.begin(), frames.end(), frame) != frames.end();
  };
  if (!known(spec.tool)) {
    std::string message = "unknown tool frame '";
    message += spec.tool;
    message += "'";
    return Reply::Refused(message);
  }
  spec.reference = request.Get("Reference").value_or(known("Reference") ? "Reference" : "Tracker");
  const double now = NowSeconds();
  const TransformResult path = repository_.Get(spec.tool, spec.reference, now);
  if (path.pose.status == PoseStatus::kInvalid && path.reason.rfind("no path", 0) == 0) {
    return Reply::Refused(
        Cat("cannot capture ", spec.tool, " in ", spec.reference, ": ", path.reason));
  }
  if (spec.kind == CaptureKind::kHandEye) {
    spec.camera_tool = request.Get("CameraTool").value_or("");
    spec.camera_frame = request.Get("Camera").value_or("");
    if (spec.camera_tool.empty() || spec.camera_frame.empty()) {
      return Reply::Refused(
          "a hand-eye capture needs CameraTool (the tags' frame: \"ReferenceTags\") and Camera "
          "(the camera frame: \"CamA\")");
    }
    for (const std::string* frame : {&spec.camera_tool, &spec.camera_frame}) {
      if (!known(*frame)) return Reply::Refused(Cat("unknown frame '", *frame, "'"));
    }
    const TransformResult seen = repository_.Get(spec.camera_tool, spec.camera_frame, now);
    if (seen.pose.status == PoseStatus::kInvalid && seen.reason.rfind("no path", 0) == 0) {
      return Reply::Refused(
          Cat("cannot capture ", spec.camera_tool, " in ", spec.camera_frame, ": ", seen.reason));
    }
  }
  spec.wanted_poses = DefaultPoses(spec.kind);
  if (const auto poses = request.Get("Poses")) {
    int value = 0;
    const auto [end, error] = std::from_chars(poses->data(), poses->data() + poses->size(), value);
    if (error != std::errc() || end != poses->data() + poses->size() || value < 1 ||
        value > 100000) {
      return Reply::Refused(
          Cat("Poses must be a whole number from 1 to 100000, not '", *poses, "'"));
    }
    spec.wanted_poses = value;
  }
  if (spec.kind == CaptureKind::kAxis || spec.kind == CaptureKind::kLandmarks) {
    const std::string tip_frame = spec.tool + "Tip";
    const TransformResult tip = repository_.Get(tip_frame, spec.tool, now);
    if (!tip.ok()) {
      return Reply::Refused(Cat("a", spec.kind == CaptureKind::kAxis ? "n " : " ",
                                ToString(spec.kind), " capture needs the tip of ", spec.tool, " (",
                                tip_frame, "To", spec.tool, "): ", tip.reason,
                                "; accept a pivot calibration first"));
    }
    spec.tip_in_tool_mm = tip.pose.transform.translation();
  }
  if (const auto rule_text = request.Get("LandmarkRule")) {
    const std::optional<calibration::LandmarkRule> rule =
        calibration::LandmarkRuleFromString(*rule_text);
    if (spec.kind != CaptureKind::kLandmarks || !rule) {
      return Reply::Refused(Cat("LandmarkRule (a landmarks capture only) must be \"plus\" or ",
                                "\"filtered\", not '", *rule_text, "'"));
    }
    if (*rule == calibration::LandmarkRule::kFiltered) {
      spec.landmark_options = calibration::FilteredLandmarkOptions();
    }
  }
  double spacing_mm = 2.0;
  if (const auto spacing = request.Get("SpacingMm")) {
    char* end = nullptr;
    spacing_mm = std::strtod(spacing->c_str(), &end);
    if (spacing->empty() || *end != '\0' || !(spacing_mm >= 0 && spacing_mm <= 100)) {
      return Reply::Refused(Cat("SpacingMm must be a number from 0 to 100, not '", *spacing, "'"));
    }
  }
  spec.novelty = DefaultNovelty(spec.kind, spacing_mm);
  if (const auto novelty = request.Get("Novelty")) {
    if (*novelty == "off") {
      spec.novelty.reset();
    } else if (*novelty != "on") {
      return Reply::Refused(Cat("Novelty must be \"on\" or \"off\", not '", *novelty, "'"));
    }
  }

  std::filesystem::create_directories(options_.captures_folder);
  std::string stem = spec.kind == CaptureKind::kHandEye ? std::string("HandEye")
                                                        : Capitalized(ToString(spec.kind));
  stem += "Capture_";
  stem += spec.tool;
  stem += "_";
  stem += UtcFileStamp();
  spec.sequence_file = options_.captures_folder / Cat(stem, ".igs.mha");
  for (int n = 2; std::filesystem::exists(spec.sequence_file); ++n) {
    spec.sequence_file = options_.captures_folder / (Cat(stem, "_", std::to_string(n), ".igs.mha"));
  }

  std::string message = "capturing ";
  message += std::to_string(spec.wanted_poses);
  message += " poses of ";
  message += spec.CapturedName();
  message += " for the ";
  message += ToString(spec.kind);
  message += " calibration";
  if (pending_ || pending_intrinsics_) {
    message += "; the previous result, not accepted, is discarded";
    pending_.reset();
    pending_intrinsics_.reset();
  }
  capture_ = std::make_unique<CalibrationCapture>(spec, &repository_);
  CalibrationCapture* capture = capture_.get();
  capture_subscription_ =
      bus_.Subscribe([capture](const PublishedFrame& frame) { capture->OnFrame(frame); });
  OSTNAV_LOG_INFO(message);
  Reply reply = Reply::Ok(message);
  reply.Add("Kind", ToString(spec.kind));
  reply.Add("Tool", spec.tool);
  reply.Add("Reference", spec.reference);
  reply.Add("Wanted", std::to_string(spec.wanted_poses));
  reply.Add("SequenceFile", spec.sequence_file.string());
  return reply;
}

CommandHandler::Reply CommandHandler::GetCaptureProgress() {
  if (camera_capture_) return CameraProgress();
  if (!capture_) return Reply::Refused("no capture is running");
  const CaptureProgress progress = capture_->Progress();
  std::ostringstream message;
  message << progress.taken << " of " << progress.spec.wanted_poses << " poses";
  Reply reply = Reply::Ok(message.str());
  reply.Add("Kind", ToString(progress.spec.kind));
  reply.Add("Taken", std::to_string(progress.taken));
  reply.Add("Wanted", std::to_string(progress.spec.wanted_poses));
  reply.Add("Skipped", std::to_string(progress.skipped));
  reply.Add("Redundant", std::to_string(progress.redundant));
  reply.Add("RotationSpreadDeg", FormatShortest(progress.rotation_spread_deg));
  reply.Add("PositionRmsMm", FormatShortest(progress.position_rms_mm));
  reply.Add("Complete", Bool(progress.complete()));
  if (progress.spec.kind == CaptureKind::kLandmarks) {
    reply.Add("Landmarks", PointList(LandmarkPositions(progress.landmarks)));
  }
  return reply;
}

CommandHandler::Reply CommandHandler::StopCapture() {
  if (camera_capture_) return StopCameraCapture();
  if (!capture_) return Reply::Refused("no capture is running");
  capture_subscription_.Reset();
  const std::unique_ptr<CalibrationCapture> capture = std::move(capture_);
  const CaptureSpec& spec = capture->spec();
  CaptureResult result;
  try {
    result = capture->Finish();
  } catch (const RefusedInput& refused) {
    Reply reply = Reply::Refused(Cat("calibration refused: ", refused.what()));
    reply.Add("SequenceFile", spec.sequence_file.string());
    return reply;
  }

  Reply reply = Reply::Ok("");
  reply.Add("Kind", ToString(spec.kind));
  reply.Add("Taken", std::to_string(result.taken));
  reply.Add("Skipped", std::to_string(result.skipped));
  reply.Add("Redundant", std::to_string(result.redundant));
  reply.Add("SequenceFile", spec.sequence_file.string());
  std::ostringstream message;
  if (result.pivot) {
    const calibration::PivotResult& pivot = *result.pivot;
    reply.Add("TipInToolMm", Text(pivot.tip_in_tool_mm));
    reply.Add("PivotInReferenceMm", Text(pivot.pivot_in_reference_mm));
    reply.Add("RmsMm", FormatShortest(pivot.rms_mm));
    reply.Add("Inliers", std::to_string(pivot.inlier_count));
    reply.Add("Usable", std::to_string(pivot.usable_count));
    reply.Add("RotationSpreadDeg", FormatShortest(pivot.rotation_spread_deg));
    reply.Add("ResidualsMm", NumberList(pivot.residual_mm));
    message << "pivot: tip " << Text(pivot.tip_in_tool_mm) << " mm, RMS " << pivot.rms_mm << " mm, "
            << pivot.inlier_count << " of " << pivot.usable_count << " poses inliers";
  }
  if (result.axis) {
    reply.Add("AxisInTool", Text(result.axis_towards_markers));
    reply.Add("WobbleRmsDeg", FormatShortest(result.axis->wobble_rms_deg));
    reply.Add("SpinRangeDeg", FormatShortest(result.axis->spin_range_deg));
    message << "axis: " << Text(result.axis_towards_markers) << ", wobble "
            << result.axis->wobble_rms_deg << " deg RMS";
  }
  if (spec.kind == CaptureKind::kLandmarks) {
    std::vector<double> spread_mm;
    for (const calibration::Landmark& landmark : result.landmarks) {
      spread_mm.push_back(landmark.tip_rms_mm);
    }
    reply.Add("Landmarks", PointList(LandmarkPositions(result.landmarks)));
    reply.Add("LandmarkRmsMm", NumberList(spread_mm));
    message << result.landmarks.size() << " landmarks in " << spec.reference;
  }
  if (spec.kind == CaptureKind::kSurface) {
    reply.Add("Points", PointList(result.surface_points_mm));
    message << result.surface_points_mm.size() << " surface points in " << spec.reference;
  }
  if (result.hand_eye) {
    const calibration::HandEyeResult& hand_eye = *result.hand_eye;
    int outliers = 0;
    std::vector<double> flags;
    for (bool outlier : hand_eye.outlier) {
      flags.push_back(outlier ? 1.0 : 0.0);
      outliers += outlier ? 1 : 0;
    }
    reply.Add("Usable", std::to_string(hand_eye.outlier.size()));
    reply.Add("Inliers",
              std::to_string(hand_eye.outlier.size() - static_cast<std::size_t>(outliers)));
    reply.Add("RotationRmsDeg", FormatShortest(hand_eye.rotation_rms_deg));
    reply.Add("TranslationRmsMm", FormatShortest(hand_eye.translation_rms_mm));
    reply.Add("RotationResidualsDeg", NumberList(hand_eye.rotation_residual_deg));
    reply.Add("TranslationResidualsMm", NumberList(hand_eye.translation_residual_mm));
    reply.Add("Outliers", NumberList(flags));
    reply.Add("RotationRangeDeg", FormatShortest(hand_eye.rotation_range_deg));
    reply.Add("AxisSpreadDeg", FormatShortest(hand_eye.axis_spread_deg));
    reply.Add("Refined", Bool(hand_eye.refined));
    if (result.hand_eye_time_offset) {
      reply.Add("TrackerTimeOffsetMs",
                FormatShortest(1000 * result.hand_eye_time_offset->offset_s));
    }
    if (!result.aligned_sequence_file.empty()) {
      reply.Add("AlignedSequenceFile", result.aligned_sequence_file.string());
    }
    message << "hand-eye: " << *result.transform_name << " and " << *result.second_transform_name
            << ", residuals " << hand_eye.rotation_rms_deg << " deg, "
            << hand_eye.translation_rms_mm << " mm RMS, " << outliers << " of "
            << hand_eye.outlier.size() << " pairs outliers";
  }
  if (spec.kind == CaptureKind::kPoints) {
    reply.Add("PointInReferenceMm", Text(result.point_in_reference_mm));
    reply.Add("PointRmsMm", FormatShortest(result.point_rms_mm));
    message << "point " << Text(result.point_in_reference_mm) << " mm in " << spec.reference
            << ", spread " << result.point_rms_mm << " mm RMS";
  }
  reply.Add("Quality", result.quality);
  reply.Add("QualityReason", result.quality_reason);
  reply.Add("Acceptable", Bool(result.acceptable));
  if (result.transform_name) {
    reply.Add("TransformName", *result.transform_name);
    reply.Add("Matrix", FormatRowMajor(result.transform.matrix()));
  }
  if (result.second_transform_name) {
    reply.Add("SecondTransformName", *result.second_transform_name);
    reply.Add("SecondMatrix", FormatRowMajor(result.second_transform.matrix()));
  }
  if (!result.acceptable && result.transform_name) {
    message << "; POOR, cannot be accepted: " << result.quality_reason;
  }
  reply.message = message.str();
  OSTNAV_LOG_INFO("capture stopped: " << reply.message);
  if (result.transform_name) pending_ = std::move(result);
  return reply;
}

CommandHandler::Reply CommandHandler::AcceptCalibration(const Request& request) {
  if (pending_intrinsics_) return AcceptIntrinsics(request);
  if (!pending_) return Reply::Refused("no calibration result is waiting to be accepted");
  if (!pending_->acceptable) {
    return Reply::Refused(
        Cat("the pending result is poor and cannot be accepted: ", pending_->quality_reason));
  }
  std::string source = ToString(pending_->spec.kind);
  source += " capture of ";
  source += pending_->spec.CapturedName();
  source += ", ";
  source += std::to_string(pending_->taken);
  source += " poses, ";
  source += pending_->spec.sequence_file.filename().string();
  source += ", accepted by ";
  source += request.client;
  const AcceptedCalibration accepted =
      store_.Accept(*pending_->transform_name, pending_->transform, source);
  // Hand-eye: the second transform (TagsToMarkers). Loaded like the first unless that would
  // close a cycle in the frame graph (the tags are then already placed through the camera):
  // then it is written as a new version of its file only, for a config that carries the tags on
  // the markers' frame.
  std::optional<AcceptedCalibration> second;
  bool second_loaded = false;
  std::string not_loaded;
  if (pending_->second_transform_name) {
    const std::string& name = *pending_->second_transform_name;
    const TransformName parsed = TransformName::Parse(name);
    const TransformResult path = repository_.Get(parsed.from(), parsed.to(), NowSeconds());
    const bool connected =
        !(path.pose.status == PoseStatus::kInvalid && path.reason.rfind("no path", 0) == 0);
    const std::filesystem::path known = store_.FileHolding(name);
    if (!connected || !known.empty()) {
      try {
        second = store_.Accept(name, pending_->second_transform, source);
        second_loaded = true;
      } catch (const CalibrationStoreError& error) {
        if (!connected) throw;
        not_loaded = error.what();
      }
    } else {
      not_loaded = Cat(parsed.from(), " and ", parsed.to(), " are already connected through ",
                       accepted.name);
    }
    if (!second) {
      AcceptedCalibration written;
      written.name = name;
      written.file = known.empty() ? accepted.file.parent_path() / Cat(name, ".json") : known;
      TransformRepository scratch;
      if (std::filesystem::exists(written.file)) scratch.LoadStatic(written.file);
      scratch.SetStatic(name, pending_->second_transform);
      scratch.SaveStatic(written.file, source);
      int kept = 0;
      while (std::filesystem::exists(Cat(written.file.string(), ".", std::to_string(kept + 1)))) {
        ++kept;
      }
      written.version = kept + 1;
      if (kept > 0) written.previous = Cat(written.file.string(), ".", std::to_string(kept));
      second = written;
    }
  }
  pending_.reset();
  Reply reply = Reply::Ok(Cat("accepted ", accepted.name, " as version ",
                              std::to_string(accepted.version), " in ", accepted.file.string()));
  reply.Add("TransformName", accepted.name);
  reply.Add("File", accepted.file.string());
  reply.Add("Version", std::to_string(accepted.version));
  reply.Add("Previous", accepted.previous.string());
  if (second) {
    reply.message += Cat("; ", second->name, " as version ", std::to_string(second->version),
                         " in ", second->file.string());
    if (!second_loaded) reply.message += Cat(" (written, not loaded: ", not_loaded, ")");
    reply.Add("SecondTransformName", second->name);
    reply.Add("SecondFile", second->file.string());
    reply.Add("SecondVersion", std::to_string(second->version));
    reply.Add("SecondPrevious", second->previous.string());
    reply.Add("SecondLoaded", Bool(second_loaded));
  }
  return reply;
}

CommandHandler::Reply CommandHandler::SetRegistration(const Request& request) {
  const std::optional<std::string> name = request.Get("TransformName");
  const std::optional<std::string> matrix = request.Get("Matrix");
  if (!name || !matrix) {
    return Reply::Refused(
        "SetRegistration needs TransformName (FromToTo) and Matrix (16 row-major numbers)");
  }
  Rigid3 value;
  try {
    value = FromMatrix(ParseRowMajor(*matrix));
  } catch (const GeometryError& error) {
    return Reply::Refused(Cat("SetRegistration ", *name, ": Matrix: ", error.what()));
  }
  std::string source = "SetRegistration from ";
  source += request.client;
  const AcceptedCalibration accepted = store_.Accept(*name, value, source);
  Reply reply = Reply::Ok(Cat("set ", accepted.name, " as version ",
                              std::to_string(accepted.version), " in ", accepted.file.string()));
  reply.Add("TransformName", accepted.name);
  reply.Add("File", accepted.file.string());
  reply.Add("Version", std::to_string(accepted.version));
  reply.Add("Previous", accepted.previous.string());
  return reply;
}

CommandHandler::Reply CommandHandler::ReloadCalibration(const Request& request) {
  const std::vector<std::filesystem::path> read =
      store_.Reload(request.Get("File").value_or(std::string()));
  Reply reply = Reply::Ok(Cat("reloaded ", std::to_string(read.size()), " calibration file(s)"));
  reply.Add("Files", Joined(read));
  return reply;
}

// The camera capture (Kind="camera"): board views from a camera device's frames, then its
// intrinsics (capture/camera_calibration_capture.h), saved into the camera's intrinsics file.

CommandHandler::Reply CommandHandler::StartCameraCapture(const Request& request) {
  const std::vector<CameraForCapture> cameras =
      options_.cameras ? options_.cameras() : std::vector<CameraForCapture>{};
  std::string known;
  for (const CameraForCapture& camera : cameras) {
    if (!known.empty()) known += ", ";
    known += camera.name;
  }
  const std::string name = request.Get("Camera").value_or("");
  const std::string board_text = request.Get("Board").value_or("");
  if (name.empty() || board_text.empty()) {
    return Reply::Refused(
        "a camera capture needs Camera (a camera device's name: \"CamA\") and Board "
        "(\"chessboard:COLSxROWS:SQUARE_MM\", \"charuco:...\" or \"aprilgrid:...\")");
  }
  const auto found = std::find_if(cameras.begin(), cameras.end(),
                                  [&](const CameraForCapture& c) { return c.name == name; });
  if (found == cameras.end() || found->device == nullptr) {
    return Reply::Refused(Cat("no camera device named '", name, "' (cameras of this server: ",
                              known.empty() ? std::string("none") : known, ")"));
  }
  CameraCaptureSpec spec;
  spec.camera = name;
  try {
    spec.board = calibration::ParseBoardSpec(board_text);
  } catch (const std::invalid_argument& error) {
    return Reply::Refused(Cat("Board '", board_text, "': ", error.what()));
  }
  if (const auto views = request.Get("Views")) {
    int value = 0;
    const auto [end, error] = std::from_chars(views->data(), views->data() + views->size(), value);
    if (error != std::errc() || end != views->data() + views->size() || value < 10 || value > 200) {
      return Reply::Refused(
          Cat("Views must be a whole number from 10 to 200 (fewer cannot be trusted), not '",
              *views, "'"));
    }
    spec.wanted_views = value;
  }
  spec.guess = found->device->intrinsics();
  std::string stem = "CameraCapture_";
  stem += name;
  stem += "_";
  stem += UtcFileStamp();
  spec.images_folder = options_.captures_folder / stem;
  for (int n = 2; std::filesystem::exists(spec.images_folder); ++n) {
    spec.images_folder = options_.captures_folder / Cat(stem, "_", std::to_string(n));
  }

  std::string message = Cat("capturing ", std::to_string(spec.wanted_views), " views of the board ",
                            calibration::ToString(spec.board), " in camera ", name);
  if (pending_ || pending_intrinsics_) {
    message += "; the previous result, not accepted, is discarded";
    pending_.reset();
    pending_intrinsics_.reset();
  }
  camera_capture_ = std::make_unique<CameraCalibrationCapture>(spec, found->device);
  OSTNAV_LOG_INFO(message);
  Reply reply = Reply::Ok(message);
  reply.Add("Kind", "camera");
  reply.Add("Camera", name);
  reply.Add("Board", calibration::ToString(spec.board));
  reply.Add("Wanted", std::to_string(spec.wanted_views));
  reply.Add("ImagesFolder", spec.images_folder.string());
  reply.Add("IntrinsicsFile", found->intrinsics_file.string());
  return reply;
}

CommandHandler::Reply CommandHandler::CameraProgress() {
  const CameraCaptureProgress progress = camera_capture_->Progress();
  Reply reply = Reply::Ok(
      Cat(std::to_string(progress.taken), " of ", std::to_string(progress.wanted), " views"));
  std::string coverage;
  for (std::size_t i = 0; i < progress.coverage.size(); ++i) {
    if (i > 0) coverage += i % 3 == 0 ? ";" : " ";
    coverage += std::to_string(progress.coverage[i]);
  }
  reply.Add("Kind", "camera");
  reply.Add("Camera", camera_capture_->spec().camera);
  reply.Add("Taken", std::to_string(progress.taken));
  reply.Add("Wanted", std::to_string(progress.wanted));
  reply.Add("Frames", std::to_string(progress.frames));
  reply.Add("Skipped", std::to_string(progress.not_found));
  reply.Add("Redundant", std::to_string(progress.redundant));
  reply.Add("BoardSeen", Bool(progress.board_seen));
  reply.Add("LastReason", progress.last_reason);
  reply.Add("Coverage", coverage);
  reply.Add("TiltSpreadDeg", FormatShortest(progress.tilt_spread_deg));
  reply.Add("MaxTiltDeg", FormatShortest(progress.max_tilt_deg));
  reply.Add("Complete", Bool(progress.complete()));
  return reply;
}

CommandHandler::Reply CommandHandler::StopCameraCapture() {
  const std::unique_ptr<CameraCalibrationCapture> capture = std::move(camera_capture_);
  const CameraCaptureSpec& spec = capture->spec();
  CameraCaptureResult result;
  try {
    result = capture->Finish();
  } catch (const RefusedInput& refused) {
    Reply reply = Reply::Refused(Cat("calibration refused: ", refused.what()));
    reply.Add("ImagesFolder", spec.images_folder.string());
    return reply;
  }
  std::filesystem::path file;
  if (options_.cameras) {
    for (const CameraForCapture& camera : options_.cameras()) {
      if (camera.name == spec.camera) file = camera.intrinsics_file;
    }
  }
  const calibration::CameraCalibrationResult& calibration = result.calibration;
  std::string view_names;
  for (const std::string& view : calibration.view_names) {
    if (!view_names.empty()) view_names += " ";
    view_names += view;
  }
  Reply reply = Reply::Ok("");
  reply.Add("Kind", "camera");
  reply.Add("Camera", spec.camera);
  reply.Add("Board", calibration::ToString(spec.board));
  reply.Add("Taken", std::to_string(result.progress.taken));
  reply.Add("Frames", std::to_string(result.progress.frames));
  reply.Add("Skipped", std::to_string(result.progress.not_found));
  reply.Add("Redundant", std::to_string(result.progress.redundant));
  reply.Add("Width", std::to_string(result.width));
  reply.Add("Height", std::to_string(result.height));
  reply.Add("Fx", FormatShortest(calibration.camera.fx));
  reply.Add("Fy", FormatShortest(calibration.camera.fy));
  reply.Add("Cx", FormatShortest(calibration.camera.cx));
  reply.Add("Cy", FormatShortest(calibration.camera.cy));
  reply.Add("Distortion", NumberList(calibration.camera.distortion));
  reply.Add("RmsPx", FormatShortest(calibration.rms_px));
  reply.Add("PerImagePx", NumberList(calibration.per_image_px));
  reply.Add("ViewNames", view_names);
  reply.Add("TiltSpreadDeg", FormatShortest(calibration.tilt_spread_deg));
  reply.Add("MaxTiltDeg", FormatShortest(calibration.max_tilt_deg));
  reply.Add("IntrinsicsFile", file.string());
  reply.Add("ImagesFolder", spec.images_folder.string());
  reply.Add("Quality", result.quality);
  reply.Add("QualityReason", result.quality_reason);
  reply.Add("Acceptable", Bool(result.acceptable && !file.empty()));
  std::ostringstream message;
  message << "camera " << spec.camera << ": fx " << calibration.camera.fx << ", fy "
          << calibration.camera.fy << ", cx " << calibration.camera.cx << ", cy "
          << calibration.camera.cy << " px, RMS " << calibration.rms_px << " px over "
          << calibration.view_names.size() << " views";
  if (!result.acceptable) message << "; POOR, cannot be accepted: " << result.quality_reason;
  reply.message = message.str();
  OSTNAV_LOG_INFO("capture stopped: " << reply.message);
  pending_intrinsics_ = PendingIntrinsics{std::move(result), spec.camera, file, spec.images_folder};
  return reply;
}

CommandHandler::Reply CommandHandler::AcceptIntrinsics(const Request& request) {
  const PendingIntrinsics pending = *pending_intrinsics_;
  if (!pending.result.acceptable) {
    return Reply::Refused(
        Cat("the pending result is poor and cannot be accepted: ", pending.result.quality_reason));
  }
  if (pending.file.empty()) {
    return Reply::Refused(
        Cat("camera ", pending.camera, " has no intrinsics file to save into any more"));
  }
  const std::optional<std::filesystem::path> kept =
      calibration::SaveIntrinsics(pending.file, pending.result.calibration);
  pending_intrinsics_.reset();
  const int version = KeptVersions(pending.file) + 1;
  // In force at once: the camera reads the file just written, as it would at a start.
  bool in_force = false;
  if (options_.cameras) {
    for (const CameraForCapture& camera : options_.cameras()) {
      if (camera.name != pending.camera || camera.device == nullptr) continue;
      try {
        camera.device->UseIntrinsics(LoadCameraIntrinsics(pending.file));
        in_force = true;
      } catch (const std::exception& error) {  // saved, but not readable as the camera reads it
        OSTNAV_LOG_ERROR("camera " << pending.camera
                                   << ": the saved intrinsics are not in force: " << error.what());
      }
    }
  }
  OSTNAV_LOG_INFO("accepted the intrinsics of camera "
                  << pending.camera << " from " << pending.images_folder.string() << " ("
                  << request.client << ") as version " << version << " in "
                  << pending.file.string());
  Reply reply =
      Reply::Ok(Cat("accepted the intrinsics of ", pending.camera, " as version ",
                    std::to_string(version), " in ", pending.file.string(),
                    kept ? Cat(" (the previous kept as ", kept->string(), ")") : std::string(),
                    in_force ? "; in force from the camera's next frame"
                             : "; the camera reads them at the server's next start"));
  reply.Add("Camera", pending.camera);
  reply.Add("File", pending.file.string());
  reply.Add("Version", std::to_string(version));
  reply.Add("Previous", kept ? kept->string() : std::string());
  reply.Add("InForce", Bool(in_force));
  return reply;
}

}  // namespace ostnav::server
