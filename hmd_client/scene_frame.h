#pragma once
// From the transforms at one instant to what one frame shows (a DrawList): the models and the
// plan placed by ImageToHMD, the instrument by StylusTipToImage, the numbers, and a banner for
// whatever is lost. Pure logic, no OpenGL: the tests check what is shown, hidden or flagged.
//
// What a pose's status does (only OK may look valid, core/pose_status.h):
//   OK                                    drawn normally
//   OUT_OF_VOLUME, PARTIALLY_OUT_OF_VOLUME drawn hatched in the warning colour, banner
//   MISSING (also stale), INVALID         hidden, banner says what is lost and why
// The scene placement (ImageToHMD) governs everything; the instrument also needs its own pose.

#include "core/transform_repository.h"
#include "hmd_client/draw_list.h"
#include "hmd_client/navigation_numbers.h"
#include "hmd_client/scene_config.h"

#include <optional>
#include <string>
#include <vector>

namespace ostnav::hmd {

// Mesh indices in the renderer (hmd_client/scene_meshes.h uploads them); -1 when absent.
struct SceneMeshIds {
  std::vector<int> models;  // one per SceneConfig::models entry
  int plan = -1;            // tube or line from entry to target
  int plan_marker = -1;     // sphere of the plan's marker radius at the origin (entry, target)
  int instrument = -1;      // the shaft in the tip frame, from the tip back along -Z
  int tip_marker = -1;      // small sphere at the tip
  int unit_sphere = -1;     // radius 1 at the origin (scaled for markers; halos are circles)
};

enum class Visibility { kNormal, kWarning, kHidden };
Visibility VisibilityFor(PoseStatus status);

struct SceneFrame {
  DrawList list;  // banner and numbers filled; hud left to the caller
  Visibility scene = Visibility::kHidden;
  Visibility instrument = Visibility::kHidden;
  std::optional<NavigationNumbers> numbers;  // when the instrument and the plan are placed
  // The oldest measurement time among the live poses used (process clock), for pose age.
  std::optional<double> oldest_pose_time_s;
  // Radius (mm) of the sphere holding the true point with 95 % probability
  // (hmd_client/uncertainty_halo.h), at the planned target and at the instrument tip.
  std::optional<double> target_halo_mm;
  std::optional<double> tip_halo_mm;
};

class SceneFrameBuilder {
 public:
  // Throws std::invalid_argument if `meshes` does not match `config` (one id per model).
  SceneFrameBuilder(SceneConfig config, SceneMeshIds meshes);

  // The frame at `now_s` (process clock) from `repository`.
  SceneFrame Build(const TransformRepository& repository, double now_s);

  // The placement ImageToHMD at `now_s` as the configured method computes it (frame chain, or
  // B2 from the first complete frame onwards). Not const: B2 anchors on its first success.
  TransformResult ImageToHmd(const TransformRepository& repository, double now_s);

 private:
  struct B2Anchor {
    Rigid3 model_to_vcs_before;        // B1
    Rigid3 hmd_to_tracker_before;      // A1
    Rigid3 patient_to_tracker_before;  // A3
  };
  void AddScene(const Rigid3& image_to_hmd, Visibility visibility, DrawList* list) const;
  void AddInstrument(const Rigid3& tip_to_hmd, Visibility visibility, DrawList* list) const;
  // The uncertainty halos (DrawList::halos, drawn as each eye's 95 % circle) and their numbers.
  void AddHalos(SceneFrame& frame, const Rigid3& image_to_hmd,
                const std::optional<TimedPose>& tip_to_image, DrawList* list) const;

  SceneConfig config_;
  SceneMeshIds meshes_;
  std::optional<B2Anchor> b2_anchor_;
};

// The colour of anything drawn in the warning style.
inline const Eigen::Vector4f kWarningColour{1.0f, 0.45f, 0.0f, 1.0f};
// Uncertainty halos: a thin ring, so it never hides what it surrounds.
inline const Eigen::Vector4f kHaloColour{0.55f, 0.55f, 1.0f, 1.0f};

}  // namespace ostnav::hmd
