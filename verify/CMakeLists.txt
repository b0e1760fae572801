# verify: accuracy verification (the accuracy block protocol of S1, ASTM F2554 measurements):
# error statistics per region and the report (CSV, HTML with plots). Sits on core; the programs
# that drive a verification (tools/verify_main.cc) bring the tracking and the simulation.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_verify ${sources})
target_link_libraries(ostnav_verify PUBLIC ostnav_core PRIVATE nlohmann_json::nlohmann_json)
