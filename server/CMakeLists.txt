# server: devices (NDI, cameras, replay), fusion, the live transform repository, streaming,
# recording and commands. Sits on core, igtl, ndi, calibration and registration; never on sim or
# hmd_client.
file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_server ${sources})
target_link_libraries(ostnav_server
  PUBLIC ostnav_core ostnav_igtl ostnav_ndi ostnav_calibration
  PRIVATE PkgConfig::LIBUSB Threads::Threads nlohmann_json::nlohmann_json)
# AprilTag cameras (devices/camera/): the apriltag library for detection, OpenCV for the lens
# model and PnP.
target_link_libraries(ostnav_server PRIVATE apriltag::apriltag opencv_core opencv_imgproc
  opencv_calib3d)
# Camera frame sources: V4L2 cameras and video files (videoio), image folders (imgcodecs).
target_link_libraries(ostnav_server PRIVATE opencv_videoio opencv_imgcodecs)
# PlusServer-style XML commands (commands/).
target_link_libraries(ostnav_server PRIVATE tinyxml2::tinyxml2)
