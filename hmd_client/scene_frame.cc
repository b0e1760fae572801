#include "hmd_client/scene_frame.h"

#include "calibration/hmd_compensation.h"
#include "hmd_client/uncertainty_halo.h"

#include <cstdio>
#include <stdexcept>

namespace ostnav::hmd {
namespace {

Eigen::Vector4f Rgba(const Eigen::Vector3f& rgb, float alpha) {
  return Eigen::Vector4f(rgb.x(), rgb.y(), rgb.z(), alpha);
}

std::string Fixed(double value, int decimals) {
  char text[32];
  std::snprintf(text, sizeof(text), "%.*f", decimals, value);
  return text;
}

// The worse of two visibilities (hidden beats warning beats normal).
Visibility Worse(Visibility a, Visibility b) {
  return static_cast<int>(a) > static_cast<int>(b) ? a : b;
}

void NoteProblem(const std::string& what, Visibility visibility, const TransformResult& result,
                 std::vector<std::string>* banner) {
  if (visibility == Visibility::kNormal) return;
  banner->push_back(visibility == Visibility::kHidden ? "TRACKING LOST - " + what + " hidden"
                                                      : "REDUCED ACCURACY - " + what);
  banner->push_back(
      "  " + (result.reason.empty() ? std::string(ToString(result.pose.status)) : result.reason));
}

}  // namespace

Visibility VisibilityFor(PoseStatus status) {
  switch (status) {
    case PoseStatus::kOk:
      return Visibility::kNormal;
    case PoseStatus::kOutOfVolume:
    case PoseStatus::kPartiallyOutOfVolume:
      return Visibility::kWarning;
    case PoseStatus::kMissing:
    case PoseStatus::kInvalid:
      return Visibility::kHidden;
  }
  return Visibility::kHidden;
}

SceneFrameBuilder::SceneFrameBuilder(SceneConfig config, SceneMeshIds meshes)
    : config_(std::move(config)), meshes_(std::move(meshes)) {
  if (meshes_.models.size() != config_.models.size()) {
    throw std::invalid_argument("scene: " + std::to_string(meshes_.models.size()) +
                                " model meshes for " + std::to_string(config_.models.size()) +
                                " models");
  }
}

TransformResult SceneFrameBuilder::ImageToHmd(const TransformRepository& repository, double now_s) {
  const FramesConfig& f = config_.frames;
  if (config_.placement == Placement::kFrameChain) {
    return repository.Get(f.image, f.hmd, now_s);
  }
  // S1's B2: the model's display pose follows the head and the patient from the first frame
  // where the HMD, the patient and the registration were all known.
  const TransformResult hmd_to_tracker = repository.Get(f.hmd, f.tracker, now_s);
  const TransformResult patient_to_tracker = repository.Get(f.patient, f.tracker, now_s);
  if (!b2_anchor_) {
    const TransformResult image_to_patient = repository.Get(f.image, f.patient, now_s);
    if (!hmd_to_tracker.ok() || !patient_to_tracker.ok() || !image_to_patient.ok()) {
      TransformResult waiting;
      waiting.pose.status = PoseStatus::kMissing;
      for (const TransformResult* part :
           {&hmd_to_tracker, &patient_to_tracker, &image_to_patient}) {
        if (part->ok()) continue;
        if (!waiting.reason.empty()) waiting.reason += "; ";
        waiting.reason += part->reason;
      }
      return waiting;
    }
    const Rigid3& vcs_to_hmd = config_.vcs_to_hmd;
    b2_anchor_ = B2Anchor{vcs_to_hmd.inverse() * hmd_to_tracker.pose.transform.inverse() *
                              patient_to_tracker.pose.transform * image_to_patient.pose.transform,
                          hmd_to_tracker.pose.transform, patient_to_tracker.pose.transform};
  }
  TransformResult result;
  result.pose.status = CombineStatus(hmd_to_tracker.pose.status, patient_to_tracker.pose.status);
  result.pose.timestamp_s =
      std::min(hmd_to_tracker.pose.timestamp_s, patient_to_tracker.pose.timestamp_s);
  for (const TransformResult* part : {&hmd_to_tracker, &patient_to_tracker}) {
    if (part->reason.empty()) continue;
    if (!result.reason.empty()) result.reason += "; ";
    result.reason += part->reason;
  }
  if (VisibilityFor(result.pose.status) == Visibility::kHidden) return result;
  const Rigid3 model_to_vcs_after = calibration::ModelToVcsAfterMotion(
      b2_anchor_->model_to_vcs_before, config_.vcs_to_hmd, b2_anchor_->hmd_to_tracker_before,
      hmd_to_tracker.pose.transform, b2_anchor_->patient_to_tracker_before,
      patient_to_tracker.pose.transform);
  result.pose.transform = config_.vcs_to_hmd * model_to_vcs_after;
  return result;
}

SceneFrame SceneFrameBuilder::Build(const TransformRepository& repository, double now_s) {
  SceneFrame frame;
  const TransformResult image_to_hmd = ImageToHmd(repository, now_s);
  frame.scene = VisibilityFor(image_to_hmd.pose.status);
  NoteProblem("anatomy and plan", frame.scene, image_to_hmd, &frame.list.banner);
  const auto note_time = [&frame](double t) {
    frame.oldest_pose_time_s =
        frame.oldest_pose_time_s ? std::min(*frame.oldest_pose_time_s, t) : t;
  };
  if (frame.scene != Visibility::kHidden) {
    AddScene(image_to_hmd.pose.transform, frame.scene, &frame.list);
    note_time(image_to_hmd.pose.timestamp_s);
  }

  std::optional<TimedPose> tip_to_image_for_halo;
  if (config_.instrument) {
    const InstrumentConfig& instrument = *config_.instrument;
    const TransformResult tip_to_image =
        repository.Get(instrument.tip_frame, config_.frames.image, now_s);
    const Visibility own = VisibilityFor(tip_to_image.pose.status);
    NoteProblem(instrument.name, own, tip_to_image, &frame.list.banner);
    frame.instrument = Worse(own, frame.scene);
    if (frame.instrument != Visibility::kHidden) {
      AddInstrument(image_to_hmd.pose.transform * tip_to_image.pose.transform, frame.instrument,
                    &frame.list);
      note_time(tip_to_image.pose.timestamp_s);
    }
    // The numbers need only the instrument in the image frame, not the HMD.
    if (config_.plan && own != Visibility::kHidden) {
      frame.numbers = ComputeNavigationNumbers(
          tip_to_image.pose.transform, config_.plan->entry_in_image, config_.plan->target_in_image);
      const std::string flag = own == Visibility::kWarning ? " (reduced accuracy)" : "";
      frame.list.numbers.push_back("tip to target " + Fixed(frame.numbers->tip_to_target_mm, 1) +
                                   " mm" + flag);
      frame.list.numbers.push_back(
          "angle to plan " + Fixed(frame.numbers->angle_to_trajectory_deg, 1) + " deg, off line " +
          Fixed(frame.numbers->tip_to_trajectory_line_mm, 1) + " mm");
    } else if (config_.plan) {
      frame.list.numbers.push_back("tip to target -- (" + instrument.name + " not tracked)");
    }
    if (own != Visibility::kHidden) tip_to_image_for_halo = tip_to_image.pose;
  }
  AddHalos(frame, image_to_hmd.pose.transform, tip_to_image_for_halo, &frame.list);
  return frame;
}

void SceneFrameBuilder::AddHalos(SceneFrame& frame, const Rigid3& image_to_hmd,
                                 const std::optional<TimedPose>& tip_to_image,
                                 DrawList* list) const {
  if (!config_.uncertainty.show || !config_.plan) return;
  // The registration's predicted TRE, isotropic; the tracked poses add their covariance when the
  // server sends one (otherwise the bound is marked incomplete, never silently smaller).
  const double tre = config_.uncertainty.registration_tre_rms_mm;
  const Eigen::Matrix3d registration = TreCovariance(tre);
  const double target_mm = RadiusContaining(registration);
  std::optional<double> tip_mm;
  std::optional<Eigen::Matrix3d> tip_covariance_in_image;
  bool complete = tre > 0;
  if (tip_to_image) {
    UncertainPoint tip;  // the tip frame's origin, exactly known in its own frame
    const UncertainPoint in_image = PropagatePoint(tip, {LinkFrom(*tip_to_image)});
    complete = complete && in_image.complete;
    tip_covariance_in_image = in_image.covariance + registration;
    tip_mm = RadiusContaining(*tip_covariance_in_image);
  }
  frame.target_halo_mm = target_mm;
  frame.tip_halo_mm = tip_mm;
  std::string line = "95% bound: target " + Fixed(target_mm, 1) + " mm";
  if (tip_mm) line += ", tip " + Fixed(*tip_mm, 1) + " mm";
  if (!complete) line += tre > 0 ? " (tracking covariance unknown)" : " (uncertainty unknown)";
  list->numbers.push_back(line);
  if (frame.scene == Visibility::kHidden) return;
  // Each halo is drawn by the renderer as the circle its 95 % bound projects to in each eye.
  const Eigen::Matrix3d image_to_hmd_rotation = image_to_hmd.linear();
  const auto add_halo = [&](const Eigen::Vector3d& centre_in_image,
                            const Eigen::Matrix3d& covariance_in_image, double radius_mm) {
    if (!(radius_mm > 0)) return;
    HaloMark halo;
    halo.centre_in_hmd = image_to_hmd * centre_in_image;
    halo.covariance_in_hmd =
        image_to_hmd_rotation * covariance_in_image * image_to_hmd_rotation.transpose();
    halo.label = Fixed(radius_mm, 1) + " mm";
    halo.colour = kHaloColour;
    list->halos.push_back(halo);
  };
  add_halo(config_.plan->target_in_image, registration, target_mm);
  if (tip_to_image && tip_mm && frame.instrument != Visibility::kHidden) {
    add_halo(tip_to_image->transform.translation(), *tip_covariance_in_image, *tip_mm);
  }
}

void SceneFrameBuilder::AddScene(const Rigid3& image_to_hmd, Visibility visibility,
                                 DrawList* list) const {
  const bool warn = visibility == Visibility::kWarning;
  for (std::size_t i = 0; i < config_.models.size(); ++i) {
    const ModelConfig& model = config_.models[i];
    if (!model.visible) continue;
    DrawItem item;
    item.mesh = meshes_.models[i];
    item.object_to_hmd = image_to_hmd;
    item.colour = warn ? kWarningColour : Rgba(model.colour, model.opacity);
    item.style = warn ? DrawStyle::kWarning : DrawStyle::kShaded;
    list->items.push_back(item);
  }
  if (!config_.plan) return;
  const PlanConfig& plan = *config_.plan;
  DrawItem line;
  line.mesh = meshes_.plan;
  line.object_to_hmd = image_to_hmd;
  line.colour = warn ? kWarningColour : Rgba(plan.colour, 1);
  line.style = warn ? DrawStyle::kWarning : (plan.tube ? DrawStyle::kShaded : DrawStyle::kUnlit);
  list->items.push_back(line);
  for (const auto& [point, colour] : {std::pair{plan.entry_in_image, plan.colour},
                                      std::pair{plan.target_in_image, plan.target_colour}}) {
    DrawItem marker;
    marker.mesh = meshes_.plan_marker;
    marker.object_to_hmd = image_to_hmd * Eigen::Translation3d(point);
    marker.colour = warn ? kWarningColour : Rgba(colour, 1);
    marker.style = warn ? DrawStyle::kWarning : DrawStyle::kShaded;
    list->items.push_back(marker);
  }
}

void SceneFrameBuilder::AddInstrument(const Rigid3& tip_to_hmd, Visibility visibility,
                                      DrawList* list) const {
  const bool warn = visibility == Visibility::kWarning;
  for (const int mesh : {meshes_.instrument, meshes_.tip_marker}) {
    DrawItem item;
    item.mesh = mesh;
    item.object_to_hmd = tip_to_hmd;
    item.colour = warn ? kWarningColour : Rgba(config_.instrument->colour, 1);
    item.style = warn ? DrawStyle::kWarning : DrawStyle::kShaded;
    list->items.push_back(item);
  }
}

}  // namespace ostnav::hmd
