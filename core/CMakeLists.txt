# core: geometry, frame names, time, pose status, transform repository, configs, sequence files,
# logging. The bottom layer: it depends on no other ostnav library.
add_library(ostnav_core
  rigid_transform.cc
  split.cc
  pose_status.cc
  clock.cc
  logging.cc
  atomic_file.cc
  config_reader.cc
  device_set_config.cc
  sequence_file.cc
  sequence_recovery.cc
  transform_name.cc
  pose_covariance.cc
  transform_repository.cc
  byte_stream.cc
  tcp.cc
  usb_id.cc
  tag_layout.cc
)
target_include_directories(ostnav_core PUBLIC ${OSTNAV_ROOT})
target_link_libraries(ostnav_core
  PUBLIC Eigen3::Eigen
  PRIVATE spdlog::spdlog ZLIB::ZLIB nlohmann_json::nlohmann_json Threads::Threads)
