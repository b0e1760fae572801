# Google Benchmark programs: bench/<name>_bench.cc -> build/bin/<name>_bench. `make bench` runs
# them all and writes JSON results to build/bench-results/.
function(ostnav_bench name)
  add_executable(${name}_bench ${name}_bench.cc)
  target_link_libraries(${name}_bench PRIVATE ${ARGN} benchmark::benchmark Threads::Threads)
  target_compile_definitions(${name}_bench PRIVATE OSTNAV_SHARED_DIR="${OSTNAV_SHARED_DIR}")
endfunction()

# Each benchmark is registered here with the libraries it needs; one not written yet is skipped.
foreach(entry
    "transform_repository|ostnav_core"
    "sequence_file|ostnav_core"
    "pivot|ostnav_calibration"
    "paired_point|ostnav_registration"
    "icp|ostnav_registration"
    "ndi_parse|ostnav_ndi"
    "igtl_codec|ostnav_igtl"
    "preop|ostnav_preop"
    "igtl_server|ostnav_server"
    "hmd_render|ostnav_hmd_client"
    "camera|ostnav_server"
    "fusion|ostnav_server"
    "sim_camera|ostnav_sim")
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 0 name)
  list(GET parts 1 library)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${name}_bench.cc AND TARGET ${library})
    ostnav_bench(${name} ${library})
  endif()
endforeach()
# The ICP benchmark runs on the synthetic head of tests/support/.
if(TARGET icp_bench)
  target_link_libraries(icp_bench PRIVATE ostnav_test_support)
endif()
# The camera benchmark renders its frames with the simulated camera.
if(TARGET camera_bench)
  target_link_libraries(camera_bench PRIVATE ostnav_sim)
endif()
