# sim: the virtual operating room (simulated NDI tracker over a pty or TCP, scenarios, motions,
# noise, later simulated cameras). Sits on core, ndi and registration; never on server.
file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_sim ${sources})
target_link_libraries(ostnav_sim PUBLIC ostnav_core ostnav_registration ostnav_ndi
  PRIVATE Threads::Threads)
# Simulated cameras: the apriltag library's own tag bitmaps, OpenCV's lens model.
target_link_libraries(ostnav_sim PRIVATE apriltag::apriltag opencv_core opencv_imgproc
  opencv_calib3d)
# Simulated cameras stream their images as OpenIGTLink IMAGE messages.
target_link_libraries(ostnav_sim PUBLIC ostnav_igtl)
# The scenario finds the real NDI .rom files in the shared folder beside the checkout.
target_compile_definitions(ostnav_sim PRIVATE OSTNAV_SIM_SHARED_DIR="${OSTNAV_SHARED_DIR}")
# Rendered calibration boards (sim/camera/board_renderer.h) use the boards' geometry.
target_link_libraries(ostnav_sim PUBLIC ostnav_calibration)
