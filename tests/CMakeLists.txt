# One GoogleTest executable per layer: tests/<layer>/*_test.cc -> <layer>_tests.
# ctest runs every test case on its own (gtest_discover_tests), so `ctest -j2` spreads them.
include(GoogleTest)

# Test code is compiled at -O1 in Release: the code under test (the libraries) keeps -O3, while
# the test files, most of whose compile time goes to GoogleTest and Eigen templates, build about
# 20 % faster (CI time). The last -O on the command line wins, and target options come last.
function(ostnav_test_optimisation target)
  target_compile_options(${target} PRIVATE $<$<CONFIG:Release>:-O1>)
endfunction()

function(ostnav_layer_tests layer)
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${layer}/*_test.cc)
  if(NOT sources)
    return()
  endif()
  add_executable(${layer}_tests ${sources})
  target_link_libraries(${layer}_tests PRIVATE ${ARGN} GTest::gtest GTest::gtest_main
    GTest::gmock Threads::Threads)
  ostnav_test_optimisation(${layer}_tests)
  target_compile_definitions(${layer}_tests PRIVATE
    OSTNAV_SHARED_DIR="${OSTNAV_SHARED_DIR}"
    OSTNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    OSTNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
  gtest_discover_tests(${layer}_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300)
endfunction()

ostnav_layer_tests(core ostnav_core nlohmann_json::nlohmann_json)
if(TARGET ostnav_registration)
  # Synthetic surfaces with ground truth (tests/support/), for the tests and bench/ only: never
  # part of a shipped library.
  add_library(ostnav_test_support support/test_surfaces.cc)
  target_link_libraries(ostnav_test_support PUBLIC ostnav_registration PRIVATE ${VTK_LIBRARIES})
  ostnav_layer_tests(registration ostnav_registration ostnav_test_support)
endif()
if(TARGET ostnav_calibration)
  ostnav_layer_tests(calibration ostnav_calibration Ceres::ceres)
endif()
if(TARGET ostnav_ndi)
  ostnav_layer_tests(ndi ostnav_ndi)
endif()
if(TARGET ostnav_igtl)
  ostnav_layer_tests(igtl ostnav_igtl)
  # Debian's libopenigtlink 1.11 (protocol v2) is the independent oracle of the codec's tests;
  # it is linked here only, never into ostnav_igtl.
  if(TARGET igtl_tests)
    find_path(OPENIGTLINK_INCLUDE_DIR igtlMessageBase.h PATH_SUFFIXES openigtlink REQUIRED)
    find_library(OPENIGTLINK_LIBRARY OpenIGTLink PATHS /usr/lib REQUIRED)
    target_include_directories(igtl_tests SYSTEM PRIVATE ${OPENIGTLINK_INCLUDE_DIR})
    target_link_libraries(igtl_tests PRIVATE ${OPENIGTLINK_LIBRARY})
  endif()
endif()
if(TARGET ostnav_preop)
  ostnav_layer_tests(preop ostnav_preop nlohmann_json::nlohmann_json ${VTK_LIBRARIES})
  # The DICOM tests write their series with GDCM (test data only).
  if(TARGET preop_tests)
    set(GDCM_SKIP_USE_VTK ON)
    find_package(GDCM REQUIRED)
    target_include_directories(preop_tests SYSTEM PRIVATE ${GDCM_INCLUDE_DIRS})
    target_link_libraries(preop_tests PRIVATE gdcmMSFF gdcmDSED gdcmCommon)
    # The command-line tests run bin/ostnav-preop.
    if(TARGET ostnav-preop)
      add_dependencies(preop_tests ostnav-preop)
    endif()
  endif()
endif()
if(TARGET ostnav_verify)
  ostnav_layer_tests(verify ostnav_verify nlohmann_json::nlohmann_json)
endif()
if(TARGET ostnav_server)
  # Driver tests talk to the simulator over real ptys and sockets, so they link it (tests may;
  # the libraries never do).
  ostnav_layer_tests(server ostnav_server ostnav_sim)
  # The camera source tests write their videos and image folders with OpenCV (test data only).
  if(TARGET server_tests)
    target_link_libraries(server_tests PRIVATE opencv_core opencv_imgproc opencv_videoio
      opencv_imgcodecs)
  endif()
  # The tracking server tests start the simulator as a child process, as the demo does.
  if(TARGET ostnav-sim)
    add_dependencies(server_tests ostnav-sim)
  endif()
  # The capture tests check the server's pivot against the offline ostnav-calibrate program.
  if(TARGET ostnav-calibrate)
    add_dependencies(server_tests ostnav-calibrate)
  endif()
  # The OpenIGTLink server's tests use libopenigtlink as an independent client (test-only).
  if(TARGET server_tests)
    find_path(OPENIGTLINK_INCLUDE_DIR igtlMessageBase.h PATH_SUFFIXES openigtlink REQUIRED)
    find_library(OPENIGTLINK_LIBRARY OpenIGTLink PATHS /usr/lib REQUIRED)
    target_include_directories(server_tests SYSTEM PRIVATE ${OPENIGTLINK_INCLUDE_DIR})
    target_link_libraries(server_tests PRIVATE ${OPENIGTLINK_LIBRARY})
  endif()
endif()
if(TARGET ostnav_sim)
  ostnav_layer_tests(sim ostnav_sim)
  # The camera stream tests detect the streamed tags with the server's detector (tests may link
  # both; the libraries never do).
  if(TARGET sim_tests AND TARGET ostnav_server)
    target_link_libraries(sim_tests PRIVATE ostnav_server)
  endif()
  # The camera program test runs bin/ostnav-sim.
  if(TARGET sim_tests AND TARGET ostnav-sim)
    add_dependencies(sim_tests ostnav-sim)
  endif()
endif()
if(TARGET ostnav_hmd_client)
  # The prediction test moves the head with the simulator's motions (tests may link it).
  ostnav_layer_tests(hmd_client ostnav_hmd_client ostnav_sim)
  # The program test runs ostnav-hmd as a real process.
  if(TARGET hmd_client_tests AND TARGET ostnav-hmd)
    add_dependencies(hmd_client_tests ostnav-hmd)
  endif()
  # The live test runs ostnav-hmd against ostnav-server (which starts ostnav-sim).
  if(TARGET hmd_client_tests AND TARGET ostnav-server AND TARGET ostnav-sim)
    add_dependencies(hmd_client_tests ostnav-server ostnav-sim)
  endif()
endif()
# The command-line programs, run as real processes from bin/ on files the tests write.
if(TARGET ostnav-calibrate AND TARGET ostnav-sim-record AND TARGET ostnav_test_support)
  # ostnav-server as a child process and programs run to their end (tests/support/).
  add_library(ostnav_test_processes support/live_processes.cc support/scenario_json.cc)
  ostnav_test_optimisation(ostnav_test_processes)
  target_include_directories(ostnav_test_processes PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(ostnav_test_processes PUBLIC ostnav_core)
  target_compile_definitions(ostnav_test_processes PRIVATE
    OSTNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
  ostnav_layer_tests(tools ostnav_core ostnav_registration ostnav_test_support
    ostnav_test_processes nlohmann_json::nlohmann_json ostnav_cli)
  add_dependencies(tools_tests ostnav-calibrate ostnav-sim-record ostnav-seq)
  if(TARGET ostnav-verify)
    add_dependencies(tools_tests ostnav-verify)
  endif()
endif()
# The SPAAM wizard (ostnav-calibrate hmd) is driven in-process by its tests and run against a real
# ostnav-server with the simulator (the scenario's volume is checked with sim/).
if(TARGET tools_tests AND TARGET ostnav_hmd_wizard AND TARGET ostnav-server AND TARGET ostnav-sim)
  target_link_libraries(tools_tests PRIVATE ostnav_hmd_wizard ostnav_sim)
  add_dependencies(tools_tests ostnav-server ostnav-sim)
endif()

# The live wizards' tests (ostnav-calibrate live) run ostnav-server (which starts ostnav-sim) and
# read its stream.
if(TARGET tools_tests AND TARGET ostnav_igtl AND TARGET ostnav-server AND TARGET ostnav-sim)
  target_link_libraries(tools_tests PRIVATE ostnav_igtl)
  add_dependencies(tools_tests ostnav-server ostnav-sim)
endif()
# ostnav-verify --live's test plans the block's holes as the wizard does (verify/live_touches.h).
if(TARGET tools_tests AND TARGET ostnav_verify)
  target_link_libraries(tools_tests PRIVATE ostnav_verify)
endif()

# `make demo` as CI runs it (tools/demo.sh with a small DEMO_SECONDS, and Ctrl-C in the middle).
# Its own executable so its tests run alone: the demo uses the fixed ports of configs/demo.json.
if(TARGET ostnav-server AND TARGET ostnav-sim AND TARGET ostnav-verify)
  add_executable(demo_tests tools/demo/demo_test.cc)
  ostnav_test_optimisation(demo_tests)
  target_link_libraries(demo_tests PRIVATE nlohmann_json::nlohmann_json GTest::gtest
    GTest::gtest_main Threads::Threads)
  # The live session's results against the scenario's truth, and the HMD snapshot's pixels.
  target_link_libraries(demo_tests PRIVATE Eigen3::Eigen opencv_core opencv_imgcodecs)
  target_compile_definitions(demo_tests PRIVATE
    OSTNAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" OSTNAV_BINARY_DIR="${PROJECT_BINARY_DIR}")
  foreach(program ostnav-config ostnav-seq ostnav-sim-record ostnav-calibrate ostnav-ndi
          ostnav-listen ostnav-hmd ostnav-demo-status)
    if(TARGET ${program})
      add_dependencies(demo_tests ${program})
    endif()
  endforeach()
  add_dependencies(demo_tests ostnav-server ostnav-sim ostnav-verify)
  gtest_discover_tests(demo_tests DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 150 RUN_SERIAL TRUE)
endif()

# libFuzzer target for the ndi/ decoders, only in a clang build configured with OSTNAV_FUZZ=ON
# (`make fuzz` does this in build-fuzz/ and runs it for 60 s). ctest runs it for a bounded number
# of inputs there, labelled "fuzz".
option(OSTNAV_FUZZ "Build the libFuzzer targets (clang only)" OFF)
if(OSTNAV_FUZZ AND TARGET ostnav_ndi AND CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  add_executable(ndi_reply_fuzz fuzz/ndi_reply_fuzz.cc)
  target_compile_options(ndi_reply_fuzz PRIVATE -fsanitize=fuzzer,address,undefined
    -fno-sanitize-recover=undefined)
  target_link_options(ndi_reply_fuzz PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(ndi_reply_fuzz PRIVATE ostnav_ndi)
  # libFuzzer writes new inputs into the first corpus folder: a scratch one, never the seeds.
  file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/ndi_reply_corpus)
  add_test(NAME ndi_reply_fuzz
    COMMAND ndi_reply_fuzz -runs=200000 -dict=${CMAKE_CURRENT_SOURCE_DIR}/fuzz/ndi_reply.dict
      ${CMAKE_CURRENT_BINARY_DIR}/ndi_reply_corpus ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/seeds)
  set_tests_properties(ndi_reply_fuzz PROPERTIES LABELS fuzz TIMEOUT 600)
endif()
# The camera calibration tests calibrate from boards rendered by the simulated camera.
if(TARGET calibration_tests AND TARGET ostnav_sim)
  target_link_libraries(calibration_tests PRIVATE ostnav_sim opencv_core opencv_calib3d)
endif()
# The camera, rig and hand-eye command-line tests write rendered images (sim/camera).
if(TARGET tools_tests AND TARGET ostnav_sim)
  target_link_libraries(tools_tests PRIVATE ostnav_sim opencv_core opencv_imgcodecs)
endif()
# The ostnav-tags test runs the built program on images rendered by the simulated camera.
if(TARGET tools_tests AND TARGET ostnav-tags)
  add_dependencies(tools_tests ostnav-tags)
endif()
