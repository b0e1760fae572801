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

ostnav_program(ostnav-seq seq_main.cc ostnav_core nlohmann_json::nlohmann_json)
ostnav_program(ostnav-config config_main.cc ostnav_core)
ostnav_program(ostnav-calibrate calibrate_main.cc ostnav_calibration ostnav_registration ostnav_core
  nlohmann_json::nlohmann_json)
ostnav_program(ostnav-sim-record sim_record_main.cc ostnav_sim ostnav_core nlohmann_json::nlohmann_json)
ostnav_program(ostnav-sim sim_main.cc ostnav_sim ostnav_ndi ostnav_core)
ostnav_program(ostnav-ndi ndi_main.cc ostnav_server ostnav_core)
ostnav_program(ostnav-server server_main.cc ostnav_server ostnav_core)
ostnav_program(ostnav-listen listen_main.cc ostnav_igtl ostnav_core)
ostnav_program(ostnav-hmd hmd_main.cc ostnav_hmd_client ostnav_core)
ostnav_program(ostnav-preop preop_main.cc ostnav_preop ostnav_registration ostnav_core
  nlohmann_json::nlohmann_json)
ostnav_program(ostnav-tags tags_main.cc ostnav_server ostnav_core opencv_imgcodecs
  nlohmann_json::nlohmann_json)
ostnav_program(ostnav-verify verify_main.cc ostnav_verify ostnav_sim ostnav_preop ostnav_core
  nlohmann_json::nlohmann_json)
