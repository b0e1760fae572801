# Google Benchmark programs: bench/<name>_bench.cc -> build/bin/<name>_bench. `make bench` runs
# them all and writes JSON results to build/bench-results/.
function(ostnav_bench name)
  add_executable(${name}_bench ${name}_bench.cc)
  target_link_libraries(${name}_bench PRIVATE ${ARGN} benchmark::benchmark Threads::Threads)
  target_compile_definitions(${name}_bench PRIVATE OSTNAV_SHARED_DIR="${OSTNAV_SHARED_DIR}")
endfunction()
