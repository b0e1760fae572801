# ndi: NDI Combined API codec (CRC16, command framing, reply parsing and formatting, .rom tool
# definitions). Shared by the driver (server/devices/ndi) and the simulator (sim/), which never
# import each other. Needs only core.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_ndi ${sources})
target_link_libraries(ostnav_ndi PUBLIC ostnav_core)
# Our JSON tool geometry definitions (tool_geometry_json.cc).
target_link_libraries(ostnav_ndi PRIVATE nlohmann_json::nlohmann_json)
