# One GoogleTest executable per layer: tests/<layer>/*_test.cc -> <layer>_tests.
# ctest runs every test case on its own (gtest_discover_tests), so `ctest -j2` spreads them.
include(GoogleTest)

function(ostnav_layer_tests layer)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cc)
  if(NOT sources)
    return()
  endif()
  add_executable(${layer}_tests ${sources})
  target_link_libraries(${layer}_tests PRIVATE ${ARGN} GTest::gtest GTest::gtest_main
    GTest::gmock Threads::Threads)
  target_compile_definitions(${layer}_tests PRIVATE
    OSTNAV_SHARED_DIR="${OSTNAV_SHARED_DIR}"
    OSTNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    OSTNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${layer}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

ostnav_layer_tests(core ostnav_core nlohmann_json::nlohmann_json)
if(TARGET ostnav_registration)
  ostnav_layer_tests(registration ostnav_registration)
endif()
if(TARGET ostnav_calibration)
  ostnav_layer_tests(calibration ostnav_calibration Ceres::ceres)
endif()
if(TARGET ostnav_ndi)
  ostnav_layer_tests(ndi ostnav_ndi)
endif()
if(TARGET ostnav_igtl)
  ostnav_layer_tests(igtl ostnav_igtl)
endif()
if(TARGET ostnav_server)
  # Driver tests talk to the simulator over real ptys and sockets, so they link it (tests may;
  # the libraries never do).
  ostnav_layer_tests(server ostnav_server ostnav_sim)
endif()
if(TARGET ostnav_sim)
  ostnav_layer_tests(sim ostnav_sim)
endif()
