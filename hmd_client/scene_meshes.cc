#include "hmd_client/scene_meshes.h"

#include "core/logging.h"
#include "hmd_client/shapes.h"

namespace ostnav::hmd {
namespace {

registration::TriangleMesh ModelMesh(const ModelConfig& model) {
  if (model.file) return registration::LoadTriangleMesh(*model.file);
  const ShapeConfig& shape = *model.shape;
  if (shape.type == "sphere") return SphereMesh(shape.center, shape.radius_mm, 48);
  return BoxMesh(shape.center, shape.size_mm);
}

}  // namespace

SceneMeshIds UploadSceneMeshes(const SceneConfig& config, StereoRenderer& renderer) {
  SceneMeshIds ids;
  for (const ModelConfig& model : config.models) {
    const registration::TriangleMesh mesh = ModelMesh(model);
    OSTNAV_LOG_INFO("scene: model " << model.name << ": " << mesh.triangles.size() << " triangles");
    ids.models.push_back(renderer.AddMesh(GpuMesh::Triangles(mesh)));
  }
  if (config.plan) {
    const PlanConfig& plan = *config.plan;
    ids.plan =
        plan.tube ? renderer.AddMesh(GpuMesh::Triangles(
                        TubeMesh(plan.entry_in_image, plan.target_in_image, plan.radius_mm)))
                  : renderer.AddMesh(GpuMesh::Lines({{plan.entry_in_image, plan.target_in_image}}));
    ids.plan_marker = renderer.AddMesh(
        GpuMesh::Triangles(SphereMesh(Eigen::Vector3d::Zero(), plan.marker_radius_mm)));
  }
  if (config.instrument) {
    const InstrumentConfig& instrument = *config.instrument;
    // The shaft runs from the tip back towards the markers, along -Z of the tip frame.
    ids.instrument = renderer.AddMesh(GpuMesh::Triangles(
        TubeMesh(Eigen::Vector3d::Zero(), Eigen::Vector3d(0, 0, -instrument.length_mm),
                 instrument.radius_mm)));
    ids.tip_marker = renderer.AddMesh(
        GpuMesh::Triangles(SphereMesh(Eigen::Vector3d::Zero(), 1.5 * instrument.radius_mm)));
  }
  ids.unit_sphere =
      renderer.AddMesh(GpuMesh::Triangles(SphereMesh(Eigen::Vector3d::Zero(), 1.0, 32)));
  return ids;
}

}  // namespace ostnav::hmd
