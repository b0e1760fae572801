#include "sim/camera/sim_camera.h"

namespace ostnav::sim {

SimCamera MakeHdWebcam() {
  SimCamera camera;
  camera.width = 1920;
  camera.height = 1080;
  camera.fx = camera.fy = 1400;
  camera.cx = 959.5;
  camera.cy = 539.5;
  camera.distortion = {-0.02, 0.01, 0, 0, 0};
  return camera;
}

}  // namespace ostnav::sim
