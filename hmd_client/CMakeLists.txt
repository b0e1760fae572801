# hmd_client: the stereo HMD client's library: eye projection, pose prediction and uncertainty
# halo (the math), and the window, renderer, scene and HUD. Reaches the server only over
# OpenIGTLink (igtl/). GLFW, OpenGL and VTK (shapes) stay inside the .cc files; OpenCV is public
# because a rendered frame is handed out as a cv::Mat (and its users read and write images).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_hmd_client ${sources})
target_link_libraries(ostnav_hmd_client
  PUBLIC ostnav_core ostnav_calibration ostnav_registration ostnav_igtl Eigen3::Eigen
    opencv_core opencv_imgproc opencv_imgcodecs
  PRIVATE glfw OpenGL::GL ${VTK_LIBRARIES})
target_include_directories(ostnav_hmd_client SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
