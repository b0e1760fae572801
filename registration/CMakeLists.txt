# registration: paired-point (SVD) with FRE/TRE, ICP onto triangle meshes, combined point+surface.
# Needs only core (and VTK to read meshes).
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_registration ${sources})
target_link_libraries(ostnav_registration
  PUBLIC ostnav_core
  PRIVATE ${VTK_LIBRARIES})
