# preop: CT volume -> segmentation -> surface models; fiducials; surgical plans; the procedural
# phantom CT and the accuracy block. Needs core, registration (meshes), VTK and GDCM (DICOM).
# GDCM comes with libopencv-dev's dependencies (libgdcm-dev); its VTK bridge is not used.
set(GDCM_SKIP_USE_VTK ON)
find_package(GDCM REQUIRED)
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_preop ${sources})
target_link_libraries(ostnav_preop
  PUBLIC ostnav_core ostnav_registration
  PRIVATE ${VTK_LIBRARIES} gdcmMSFF gdcmDSED gdcmCommon nlohmann_json::nlohmann_json ZLIB::ZLIB)
target_include_directories(ostnav_preop SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
