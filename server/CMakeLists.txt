# server: devices (NDI, cameras, replay), fusion, the live transform repository, streaming,
# recording and commands. Sits on core, igtl, ndi, calibration and registration; never on sim or
# hmd_client.
file(GLOB_RECURSE sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_server ${sources})
target_link_libraries(ostnav_server
  PUBLIC ostnav_core ostnav_ndi
  PRIVATE PkgConfig::LIBUSB Threads::Threads)
