# verify: accuracy verification (the accuracy block protocol of S1, ASTM F2554 measurements):
# error statistics per region and the report (CSV, HTML with plots), the S1 session's plan and
# its evaluation (calibrations, registration, errors). Sits on core, calibration, registration
# and preop (the block's design); the programs that drive a verification
# (tools/verify_main.cc) bring the tracking and the simulation.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_verify ${sources})
target_link_libraries(ostnav_verify
  PUBLIC ostnav_core ostnav_calibration ostnav_registration ostnav_preop
  PRIVATE nlohmann_json::nlohmann_json)
