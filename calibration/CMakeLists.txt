# calibration: pivot, axis (spin), HMD compensation B2, and (later) camera, hand-eye, SPAAM.
# Needs core and registration; Ceres for refinement.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_calibration ${sources})
target_link_libraries(ostnav_calibration
  PUBLIC ostnav_core ostnav_registration
  PRIVATE Ceres::ceres)
# Camera, rig and hand-eye calibration: OpenCV (calibrateCamera, corner refinement, aruco, PnP,
# hand-eye closed forms) and the apriltag library (AprilTag grid boards, rig observations).
target_link_libraries(ostnav_calibration PRIVATE opencv_core opencv_imgproc opencv_imgcodecs
  opencv_calib3d opencv_aruco apriltag::apriltag nlohmann_json::nlohmann_json)
