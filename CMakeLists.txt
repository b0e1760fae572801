cmake_minimum_required(VERSION 3.25)
project(ostnav VERSION 0.1.0 LANGUAGES C CXX)

# ostnav: surgical navigation for optical see-through HMDs. One library per layer (see
# docs/architecture.md); programs go to build/bin/. Nothing below imports from above.

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/bin)

add_compile_options(-Wall -Wextra)
option(OSTNAV_WERROR "Treat warnings as errors" ON)
if(OSTNAV_WERROR)
  add_compile_options(-Werror)
endif()
option(OSTNAV_SANITIZE "Sanitizer to build with (thread, address, undefined), empty for none" "")
if(OSTNAV_SANITIZE)
  add_compile_options(-fsanitize=${OSTNAV_SANITIZE} -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${OSTNAV_SANITIZE})
endif()

# The real Debian packages (make deps installs them). Each layer links only what it uses.
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(spdlog REQUIRED)
find_package(ZLIB REQUIRED)
find_package(Threads REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio calib3d features2d aruco)
find_package(apriltag REQUIRED)
find_package(VTK 9 REQUIRED COMPONENTS CommonCore CommonDataModel FiltersCore FiltersGeneral
  FiltersModeling FiltersSources IOGeometry IOPLY IOXML IOLegacy IOImage ImagingCore
  ImagingGeneral ImagingMorphological ImagingStatistics)
find_package(glfw3 3.3 REQUIRED)
find_package(OpenGL REQUIRED)
find_package(Ceres REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBUSB REQUIRED IMPORTED_TARGET libusb-1.0)
find_package(tinyxml2 REQUIRED)
find_package(GTest REQUIRED)
find_package(benchmark REQUIRED)

# Sources include each other from the project root: #include "core/rigid_transform.h".
set(OSTNAV_ROOT ${PROJECT_SOURCE_DIR})
set(OSTNAV_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "shared/ (reference data)")

# Layers, bottom first. A layer folder without sources yet (work in progress) is skipped.
set(OSTNAV_LAYERS core registration calibration ndi igtl preop verify server sim hmd_client)
foreach(layer IN LISTS OSTNAV_LAYERS)
  file(GLOB_RECURSE layer_sources CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/${layer}/*.cc)
  if(layer_sources)
    add_subdirectory(${layer})
  endif()
endforeach()
add_subdirectory(tools)

enable_testing()
add_subdirectory(tests)
add_subdirectory(bench)
