#include "hmd_client/scene_config.h"

#include "calibration/spaam_eyes.h"

#include "core/config_reader.h"
#include "core/transform_name.h"

#include <cmath>
#include <string>

namespace ostnav::hmd {
namespace {

Eigen::Vector3d ReadVector3(const ConfigNode& node, std::string_view key) {
  const auto values = node.Required<std::vector<double>>(key);
  if (values.size() != 3)
    node.FailAt(key, "expected 3 numbers, found " + std::to_string(values.size()));
  return Eigen::Vector3d(values[0], values[1], values[2]);
}

Eigen::Vector3f ReadColour(const ConfigNode& node, std::string_view key,
                           const Eigen::Vector3f& default_colour) {
  if (!node.Has(key)) return default_colour;
  const auto values = node.Required<std::vector<double>>(key);
  if (values.size() != 3) {
    node.FailAt(key, "expected 3 numbers (red, green, blue from 0 to 1), found " +
                         std::to_string(values.size()));
  }
  for (double v : values) {
    if (!(v >= 0 && v <= 1)) node.FailAt(key, "colour components must be from 0 to 1");
  }
  return Eigen::Vector3d(values[0], values[1], values[2]).cast<float>();
}

// 16 numbers, row-major (PLUS's order), a rigid transform.
Rigid3 ReadRigid(const ConfigNode& node, std::string_view key) {
  const auto values = node.Required<std::vector<double>>(key);
  if (values.size() != 16) {
    node.FailAt(key, "expected 16 numbers (a 4x4 matrix, row by row), found " +
                         std::to_string(values.size()));
  }
  RowMajor16 row_major;
  std::copy(values.begin(), values.end(), row_major.begin());
  try {
    return FromRowMajor(row_major);
  } catch (const GeometryError& e) {
    node.FailAt(key, e.what());
  }
}

SpaamMatrix ReadSpaam(const ConfigNode& node, std::string_view key) {
  const auto values = node.Required<std::vector<double>>(key);
  if (values.size() != 12) {
    node.FailAt(key, "expected 12 numbers (a 3x4 SPAAM matrix, row by row), found " +
                         std::to_string(values.size()));
  }
  SpaamMatrix g;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 4; ++c) g(r, c) = values[static_cast<std::size_t>(4 * r + c)];
  }
  return g;
}

// "spaam": {"file": "hmd-eyes.json"}: both eyes from the wizard's file (calibration/spaam_eyes.h),
// for the display size this scene declares.
void ReadSpaamFile(const ConfigNode& spaam, EyesConfig& eyes) {
  const std::filesystem::path file = spaam.ResolvePath(spaam.Required<std::string>("file"));
  SpaamEyes loaded;
  try {
    loaded = LoadSpaamEyes(file);
  } catch (const ConfigError& e) {
    spaam.FailAt("file", e.what());
  } catch (const std::runtime_error& e) {
    spaam.FailAt("file", e.what());
  }
  if (!loaded.left || !loaded.right) {
    spaam.FailAt("file", file.string() + " holds only the " + (loaded.left ? "left" : "right") +
                             " eye; calibrate the other (ostnav-calibrate hmd --eye " +
                             (loaded.left ? "right" : "left") + ")");
  }
  if (loaded.width != eyes.width || loaded.height != eyes.height) {
    spaam.FailAt("file", file.string() + " is for a " + std::to_string(loaded.width) + "x" +
                             std::to_string(loaded.height) + " display, the scene's eyes are " +
                             std::to_string(eyes.width) + "x" + std::to_string(eyes.height));
  }
  eyes.spaam_left = loaded.left->matrix;
  eyes.spaam_right = loaded.right->matrix;
  eyes.point_in_front_in_hmd = loaded.point_in_front_in_hmd;
}

std::string TransformNameCheck(const std::string& name) {
  try {
    TransformName::Parse(name);
    return {};
  } catch (const TransformNameError& e) {
    return e.what();
  }
}

std::string FrameCheck(const std::string& frame) {
  return FrameNameProblem(frame);
}

EyesConfig ReadEyes(const ConfigNode& node) {
  EyesConfig eyes;
  eyes.width = node.Required<int>("width", InRange(16, 16384));
  eyes.height = node.Required<int>("height", InRange(16, 16384));
  eyes.near_mm = node.Optional<double>("near_mm", eyes.near_mm, Positive());
  eyes.far_mm = node.Optional<double>("far_mm", eyes.far_mm, Positive());
  if (eyes.far_mm <= eyes.near_mm) node.FailAt("far_mm", "must be larger than near_mm");
  if (node.Has("spaam")) {
    const ConfigNode spaam = node.Child("spaam");
    if (spaam.Has("file")) {
      ReadSpaamFile(spaam, eyes);  // what ostnav-calibrate hmd writes
    } else {
      eyes.spaam_left = ReadSpaam(spaam, "left");
      eyes.spaam_right = ReadSpaam(spaam, "right");
    }
    if (spaam.Has("point_in_front_in_hmd")) {
      eyes.point_in_front_in_hmd = ReadVector3(spaam, "point_in_front_in_hmd");
    }
    spaam.RejectUnknownKeys();
  } else {
    const ConfigNode k = node.Child("intrinsics");
    eyes.intrinsics.fx = k.Required<double>("fx", Positive());
    eyes.intrinsics.fy = k.Required<double>("fy", Positive());
    eyes.intrinsics.cx = k.Required<double>("cx");
    eyes.intrinsics.cy = k.Required<double>("cy");
    eyes.intrinsics.skew = k.Optional<double>("skew", 0.0);
    k.RejectUnknownKeys();
    eyes.ipd_mm = node.Optional<double>("ipd_mm", eyes.ipd_mm, InRange(0.0, 100.0));
    if (node.Has("hmd_to_cyclopean_eye")) {
      eyes.hmd_to_cyclopean_eye = ReadRigid(node, "hmd_to_cyclopean_eye");
    }
  }
  eyes.intrinsics.width = eyes.width;
  eyes.intrinsics.height = eyes.height;
  node.RejectUnknownKeys();
  return eyes;
}

ModelConfig ReadModel(const ConfigNode& node) {
  ModelConfig model;
  model.name = node.Required<std::string>("name", NotEmpty());
  if (node.Has("file") == node.Has("shape")) {
    node.Fail("a model needs exactly one of 'file' and 'shape'");
  }
  if (node.Has("file")) {
    model.file = node.ResolvePath(node.Required<std::string>("file", NotEmpty()));
  } else {
    const ConfigNode shape_node = node.Child("shape");
    ShapeConfig shape;
    shape.type = shape_node.Required<std::string>("type", OneOf({"sphere", "box"}));
    shape.center = ReadVector3(shape_node, "center");
    if (shape.type == "sphere") {
      shape.radius_mm = shape_node.Required<double>("radius_mm", Positive());
    } else {
      shape.size_mm = ReadVector3(shape_node, "size_mm");
      if (!(shape.size_mm.minCoeff() > 0)) shape_node.FailAt("size_mm", "sizes must be positive");
    }
    shape_node.RejectUnknownKeys();
    model.shape = shape;
  }
  model.colour = ReadColour(node, "colour", model.colour);
  model.opacity = static_cast<float>(node.Optional<double>("opacity", 1.0, InRange(0.0, 1.0)));
  model.visible = node.Optional<bool>("visible", true);
  node.RejectUnknownKeys();
  return model;
}

PlanConfig ReadPlan(const ConfigNode& node) {
  PlanConfig plan;
  plan.entry_in_image = ReadVector3(node, "entry");
  plan.target_in_image = ReadVector3(node, "target");
  if ((plan.target_in_image - plan.entry_in_image).norm() < 1e-6) {
    node.FailAt("target", "the target must differ from the entry");
  }
  plan.tube = node.Optional<std::string>("style", "tube", OneOf({"tube", "line"})) == "tube";
  plan.radius_mm = node.Optional<double>("radius_mm", plan.radius_mm, Positive());
  plan.marker_radius_mm =
      node.Optional<double>("marker_radius_mm", plan.marker_radius_mm, Positive());
  plan.colour = ReadColour(node, "colour", plan.colour);
  plan.target_colour = ReadColour(node, "target_colour", plan.target_colour);
  node.RejectUnknownKeys();
  return plan;
}

InstrumentConfig ReadInstrument(const ConfigNode& node) {
  InstrumentConfig instrument;
  instrument.name = node.Optional<std::string>("name", instrument.name, NotEmpty());
  instrument.tip_frame = node.Optional<std::string>("tip_frame", instrument.tip_frame,
                                                    ConfigCheck<std::string>(FrameCheck));
  instrument.length_mm = node.Optional<double>("length_mm", instrument.length_mm, Positive());
  instrument.radius_mm = node.Optional<double>("radius_mm", instrument.radius_mm, Positive());
  instrument.colour = ReadColour(node, "colour", instrument.colour);
  node.RejectUnknownKeys();
  return instrument;
}

SceneConfig ReadScene(const ConfigNode& root) {
  SceneConfig scene;
  if (root.Has("server")) {
    const ConfigNode server = root.Child("server");
    scene.server.host = server.Optional<std::string>("host", scene.server.host, NotEmpty());
    scene.server.port = server.Optional<int>("port", scene.server.port, InRange(1, 65535));
    server.RejectUnknownKeys();
  }
  if (root.Has("display")) {
    const ConfigNode display = root.Child("display");
    const std::string mode = display.Optional<std::string>(
        "mode", "side_by_side", OneOf({"side_by_side", "window_per_eye", "quad_buffer"}));
    scene.display.mode = mode == "window_per_eye" ? DisplayMode::kWindowPerEye
                         : mode == "quad_buffer"  ? DisplayMode::kQuadBuffer
                                                  : DisplayMode::kSideBySide;
    scene.display.right_monitor = display.Optional<int>("right_monitor", 1, AtLeast(0));
    scene.display.fullscreen = display.Optional<bool>("fullscreen", false);
    scene.display.monitor = display.Optional<int>("monitor", 0, AtLeast(0));
    scene.display.vsync = display.Optional<bool>("vsync", true);
    scene.display.window_width =
        display.Optional<int>("window_width", scene.display.window_width, InRange(16, 16384));
    scene.display.window_height =
        display.Optional<int>("window_height", scene.display.window_height, InRange(16, 16384));
    display.RejectUnknownKeys();
  }
  scene.eyes = ReadEyes(root.Child("eyes"));
  if (root.Has("frames")) {
    const ConfigNode frames = root.Child("frames");
    const ConfigCheck<std::string> frame_check(FrameCheck);
    scene.frames.hmd = frames.Optional<std::string>("hmd", scene.frames.hmd, frame_check);
    scene.frames.image = frames.Optional<std::string>("image", scene.frames.image, frame_check);
    scene.frames.patient =
        frames.Optional<std::string>("patient", scene.frames.patient, frame_check);
    scene.frames.tracker =
        frames.Optional<std::string>("tracker", scene.frames.tracker, frame_check);
    frames.RejectUnknownKeys();
  }
  const std::string placement =
      root.Optional<std::string>("placement", "frame_chain", OneOf({"frame_chain", "b2"}));
  scene.placement = placement == "b2" ? Placement::kB2 : Placement::kFrameChain;
  if (root.Has("vcs_to_hmd")) scene.vcs_to_hmd = ReadRigid(root, "vcs_to_hmd");

  const ConfigNode transforms = root.Child("transforms");
  const ConfigCheck<std::string> name_check(TransformNameCheck);
  for (const ConfigNode& node : transforms.Optional<std::vector<ConfigNode>>("live", {})) {
    LiveTransformConfig live;
    live.name = node.Required<std::string>("name", name_check);
    live.max_age_s = node.Optional<double>("max_age_s", live.max_age_s, Positive());
    node.RejectUnknownKeys();
    scene.live.push_back(live);
  }
  for (const ConfigNode& node : transforms.Optional<std::vector<ConfigNode>>("static", {})) {
    StaticTransformConfig fixed;
    fixed.name = node.Required<std::string>("name", name_check);
    fixed.transform = ReadRigid(node, "matrix");
    node.RejectUnknownKeys();
    scene.statics.push_back(fixed);
  }
  transforms.RejectUnknownKeys();

  for (const ConfigNode& node : root.Optional<std::vector<ConfigNode>>("models", {})) {
    scene.models.push_back(ReadModel(node));
  }
  if (root.Has("plan")) scene.plan = ReadPlan(root.Child("plan"));
  if (root.Has("instrument")) scene.instrument = ReadInstrument(root.Child("instrument"));
  if (root.Has("uncertainty")) {
    const ConfigNode node = root.Child("uncertainty");
    scene.uncertainty.show = node.Optional<bool>("show", true);
    scene.uncertainty.registration_tre_rms_mm =
        node.Optional<double>("registration_tre_rms_mm", 0.0, InRange(0.0, 100.0));
    node.RejectUnknownKeys();
  }
  if (root.Has("prediction")) {
    const ConfigNode node = root.Child("prediction");
    const std::string method = node.Optional<std::string>(
        "method", "constant_velocity", OneOf({"off", "constant_velocity", "kalman"}));
    scene.prediction.method = method == "off" ? PosePredictorOptions::Method::kOff
                              : method == "kalman"
                                  ? PosePredictorOptions::Method::kKalman
                                  : PosePredictorOptions::Method::kConstantVelocity;
    scene.prediction.display_latency_s = node.Optional<double>(
        "display_latency_s", scene.prediction.display_latency_s, InRange(0.0, 0.2));
    node.RejectUnknownKeys();
  }
  root.RejectUnknownKeys();
  return scene;
}

}  // namespace

const char* ToString(DisplayMode mode) {
  switch (mode) {
    case DisplayMode::kSideBySide:
      return "side_by_side";
    case DisplayMode::kWindowPerEye:
      return "window_per_eye";
    case DisplayMode::kQuadBuffer:
      return "quad_buffer";
  }
  return "?";
}

const char* ToString(PosePredictorOptions::Method method) {
  switch (method) {
    case PosePredictorOptions::Method::kOff:
      return "off";
    case PosePredictorOptions::Method::kConstantVelocity:
      return "constant_velocity";
    case PosePredictorOptions::Method::kKalman:
      return "kalman";
  }
  return "?";
}

SceneConfig LoadSceneConfig(const std::filesystem::path& file) {
  return ReadScene(LoadConfigFile(file));
}

SceneConfig ParseSceneConfig(std::string_view text, const std::filesystem::path& file) {
  return ReadScene(ParseConfigText(text, file));
}

EyePair EyesFromConfig(const EyesConfig& eyes) {
  EyePair pair;
  if (eyes.spaam_left && eyes.spaam_right) {
    pair.left = GlMatricesFromSpaam(*eyes.spaam_left, eyes.width, eyes.height,
                                    eyes.point_in_front_in_hmd, eyes.near_mm, eyes.far_mm);
    pair.right = GlMatricesFromSpaam(*eyes.spaam_right, eyes.width, eyes.height,
                                     eyes.point_in_front_in_hmd, eyes.near_mm, eyes.far_mm);
    return pair;
  }
  for (const EyeSide side : {EyeSide::kLeft, EyeSide::kRight}) {
    const EyeCamera eye =
        EyeFromIntrinsics(eyes.intrinsics, eyes.hmd_to_cyclopean_eye, side, eyes.ipd_mm);
    (side == EyeSide::kLeft ? pair.left : pair.right) =
        GlMatricesFromEye(eye, eyes.near_mm, eyes.far_mm);
  }
  return pair;
}

}  // namespace ostnav::hmd
