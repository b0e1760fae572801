# Command-line programs. Thin: argument parsing and printing over the layer libraries.
# Each is built once its source exists and the libraries it needs are there.
function(ostnav_program name source)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${source})
    foreach(library IN LISTS ARGN)
      if(NOT TARGET ${library})
        return()
      endif()
    endforeach()
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE ${ARGN})
  endif()
endfunction()

# The command-line option parser every program here uses (tools/cli/options.h).
# Parsing is CLI11's (header-only, Debian libcli11-dev), kept private to options.cc.
find_package(CLI11 CONFIG REQUIRED)
add_library(ostnav_cli cli/options.cc)
target_include_directories(ostnav_cli PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(ostnav_cli PUBLIC ostnav_core PRIVATE CLI11::CLI11)

ostnav_program(ostnav-seq seq_main.cc ostnav_cli ostnav_core nlohmann_json::nlohmann_json)
ostnav_program(ostnav-config config_main.cc ostnav_cli ostnav_core)
ostnav_program(ostnav-calibrate calibrate_main.cc ostnav_cli ostnav_calibration ostnav_registration
  ostnav_core nlohmann_json::nlohmann_json)
# The SPAAM eye calibration wizard (ostnav-calibrate hmd): a library of its own so its tests can
# drive it in-process; it needs the HMD client's screen and the OpenIGTLink client.
if(TARGET ostnav-calibrate AND TARGET ostnav_hmd_client)
  add_library(ostnav_hmd_wizard wizards/hmd_wizard.cc)
  target_link_libraries(ostnav_hmd_wizard
    PUBLIC ostnav_cli ostnav_calibration ostnav_hmd_client ostnav_igtl ostnav_core)
  target_link_libraries(ostnav-calibrate PRIVATE ostnav_hmd_wizard)
  target_compile_definitions(ostnav-calibrate PRIVATE OSTNAV_HMD_WIZARD=1)
endif()
# The live wizards (ostnav-calibrate live pivot|axis|points|surface|hand-eye|camera): a library of
# their own, linked into ostnav-calibrate; they reach ostnav-server through its OpenIGTLink commands.
if(TARGET ostnav-calibrate AND TARGET ostnav_server AND TARGET ostnav_igtl)
  add_library(ostnav_live_wizards wizards/wizard_terminal.cc wizards/wizard_session.cc
    wizards/live_wizard.cc wizards/fiducial_registration.cc wizards/pivot_wizard.cc
    wizards/axis_wizard.cc wizards/points_wizard.cc wizards/surface_wizard.cc
    wizards/hand_eye_wizard.cc wizards/camera_wizard.cc)
  target_link_libraries(ostnav_live_wizards
    PUBLIC ostnav_cli ostnav_server ostnav_igtl ostnav_registration ostnav_calibration ostnav_core)
  target_link_libraries(ostnav-calibrate PRIVATE ostnav_live_wizards)
  target_compile_definitions(ostnav-calibrate PRIVATE OSTNAV_LIVE_WIZARDS=1)
endif()
ostnav_program(ostnav-sim-record sim_record_main.cc ostnav_cli ostnav_sim ostnav_core
  nlohmann_json::nlohmann_json)
ostnav_program(ostnav-sim sim_main.cc ostnav_cli ostnav_sim ostnav_ndi ostnav_core)
ostnav_program(ostnav-ndi ndi_main.cc ostnav_cli ostnav_server ostnav_core)
ostnav_program(ostnav-server server_main.cc ostnav_cli ostnav_server ostnav_core)
ostnav_program(ostnav-listen listen_main.cc ostnav_cli ostnav_igtl ostnav_core)
# The live status line of `make demo` (tools/demo.sh): tools, rates, latency.
ostnav_program(ostnav-demo-status demo_status_main.cc ostnav_cli ostnav_igtl ostnav_core)
ostnav_program(ostnav-hmd hmd_main.cc ostnav_cli ostnav_hmd_client ostnav_core)
ostnav_program(ostnav-preop preop_main.cc ostnav_cli ostnav_preop ostnav_registration ostnav_core
  nlohmann_json::nlohmann_json)
ostnav_program(ostnav-tags tags_main.cc ostnav_cli ostnav_server ostnav_core opencv_imgcodecs
  nlohmann_json::nlohmann_json)
ostnav_program(ostnav-verify verify_main.cc ostnav_cli ostnav_verify ostnav_sim ostnav_preop
  ostnav_core nlohmann_json::nlohmann_json)
# ostnav-verify --live: the live accuracy-block verification through ostnav-server, on the live
# wizards' session (tools/wizards/verify_wizard.h).
if(TARGET ostnav-verify AND TARGET ostnav_live_wizards)
  add_library(ostnav_verify_wizard wizards/verify_wizard.cc)
  target_link_libraries(ostnav_verify_wizard
    PUBLIC ostnav_live_wizards ostnav_verify ostnav_preop ostnav_core
    PRIVATE nlohmann_json::nlohmann_json)
  target_link_libraries(ostnav-verify PRIVATE ostnav_verify_wizard)
  target_compile_definitions(ostnav-verify PRIVATE OSTNAV_LIVE_VERIFY=1)
endif()
