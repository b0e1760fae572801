# igtl: OpenIGTLink codec (header v1/v2, v3 extended header and metadata, CRC64, message bodies)
# and its client and server sockets, shared by the server, the HMD client and the tools. Needs
# only core.
file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(ostnav_igtl ${sources})
target_link_libraries(ostnav_igtl PUBLIC ostnav_core Threads::Threads)
