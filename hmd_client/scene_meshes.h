#pragma once
// Loads and uploads the meshes a scene needs: the model files (through VTK's readers, see
// registration/triangle_mesh.h) or shapes, the plan's tube or line with its markers, the
// instrument, and a unit sphere for halos.

#include "hmd_client/scene_config.h"
#include "hmd_client/scene_frame.h"
#include "hmd_client/stereo_renderer.h"

namespace ostnav::hmd {

// Throws registration::MeshFileError naming the file of a model that cannot be read.
SceneMeshIds UploadSceneMeshes(const SceneConfig& config, StereoRenderer& renderer);

}  // namespace ostnav::hmd
