cmake_minimum_required(VERSION 3.22)
project(vdtm VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VDTM_BUILD_TESTS "Build the test suite" ON)
option(VDTM_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(VDTM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(VDTM_FUZZ "Build libFuzzer targets (needs clang)" OFF)

add_compile_options(-Wall -Wextra)
if(VDTM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Eigen switches to its own aligned allocator under ASan (__SANITIZE_ADDRESS__), which then
  # frees Ceres' (uninstrumented) Eigen buffers wrongly; glibc's and ASan's malloc both align 16.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
endif()

if(VDTM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "VDTM_FUZZ needs clang (configure with CXX=clang++ CC=clang)")
  endif()
  # Libraries get coverage instrumentation; tests/fuzz adds the libFuzzer driver at link time.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(glm CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)
find_package(nlohmann_json CONFIG REQUIRED)
find_package(TBB CONFIG REQUIRED)
find_package(OpenImageIO CONFIG REQUIRED)
find_package(Imath CONFIG REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc calib3d)
find_package(Ceres REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Threads REQUIRED)
find_package(meshoptimizer CONFIG REQUIRED)
find_package(fmt CONFIG REQUIRED)
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
add_library(xxhash::xxhash UNKNOWN IMPORTED)
set_target_properties(xxhash::xxhash PROPERTIES IMPORTED_LOCATION ${XXHASH_LIBRARY}
                      INTERFACE_INCLUDE_DIRECTORIES ${XXHASH_INCLUDE_DIR})

include(cmake/vdtm_module.cmake)

# Modules, in dependency order (core -> geometry -> scene -> importers -> ... -> cli).
# Each folder is one static library vdtm_<name>; *_test.cc files beside the code become tests.
vdtm_module(core      DIR src/core      DEPS glm::glm TBB::tbb Threads::Threads fmt::fmt)
vdtm_module(geometry  DIR src/geometry  DEPS vdtm_core)
vdtm_module(scene     DIR src/scene     DEPS vdtm_geometry)
vdtm_module(colmap    DIR importers/colmap DEPS vdtm_scene)
vdtm_module(meshio    DIR importers/mesh   DEPS vdtm_geometry)
vdtm_module(importers DIR importers     DEPS vdtm_colmap vdtm_meshio OpenImageIO::OpenImageIO Imath::Imath)
vdtm_module(render    DIR src/render    DEPS vdtm_scene opencv_core opencv_imgproc opencv_calib3d xxhash::xxhash Imath::Imath)
# A project's photos read as render sources, and the diagnostic layers written: render below
# takes images and writes nothing.
vdtm_module(render_io DIR src/render_io DEPS vdtm_render vdtm_importers)
vdtm_module(synth     DIR src/synth     DEPS vdtm_importers)
vdtm_module(eval      DIR src/eval      DEPS vdtm_render_io vdtm_synth nlohmann_json::nlohmann_json)
vdtm_module(proxy     DIR src/proxy     DEPS vdtm_importers Eigen3::Eigen)
vdtm_module(simplify  DIR src/simplify  DEPS vdtm_render vdtm_meshio meshoptimizer::meshoptimizer nlohmann_json::nlohmann_json)
vdtm_module(refine    DIR src/refine    DEPS vdtm_render_io Ceres::ceres nlohmann_json::nlohmann_json)
vdtm_module(relief    DIR src/relief    DEPS vdtm_simplify vdtm_render_io)
vdtm_module(path      DIR src/path      DEPS vdtm_scene nlohmann_json::nlohmann_json)
vdtm_module(video     DIR src/video     DEPS vdtm_render_io vdtm_path nlohmann_json::nlohmann_json)
vdtm_module(web       DIR src/web       DEPS vdtm_render_io nlohmann_json::nlohmann_json)
# `vdtm info`'s report: statistics over the project and what the stages would make of it.
vdtm_module(inspect   DIR src/inspect   DEPS vdtm_simplify vdtm_path vdtm_importers nlohmann_json::nlohmann_json)
# The viewer's HTML/JS/GLSL, embedded into vdtm_web (web/web_assets.h).
file(GLOB web_site_files CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/web/site/*)
string(REPLACE ";" "|" web_site_list "${web_site_files}")
add_custom_command(
  OUTPUT ${CMAKE_BINARY_DIR}/generated/web_assets.cc
  COMMAND ${CMAKE_COMMAND} -DOUTPUT=${CMAKE_BINARY_DIR}/generated/web_assets.cc
          "-DINPUTS=${web_site_list}" -P ${CMAKE_SOURCE_DIR}/cmake/embed_files.cmake
  DEPENDS ${web_site_files} ${CMAKE_SOURCE_DIR}/cmake/embed_files.cmake
  COMMENT "Embedding the web viewer" VERBATIM)
target_sources(vdtm_web PRIVATE ${CMAKE_BINARY_DIR}/generated/web_assets.cc)
vdtm_module(cli       DIR src/cli       DEPS vdtm_web vdtm_inspect vdtm_synth vdtm_eval vdtm_simplify vdtm_relief vdtm_proxy vdtm_refine vdtm_path vdtm_video CLI11::CLI11 nlohmann_json::nlohmann_json)

# The program proper, vdtm-core; `vdtm`, the command users run, starts it with malloc's huge
# pages set (src/launcher/main.cc) and links nothing else, so that it starts at once.
add_executable(vdtm_core_program src/main.cc)
target_link_libraries(vdtm_core_program PRIVATE vdtm_cli)
set_target_properties(vdtm_core_program PROPERTIES OUTPUT_NAME vdtm-core)
add_executable(vdtm src/launcher/main.cc)
target_include_directories(vdtm PRIVATE ${CMAKE_SOURCE_DIR}/src)
add_dependencies(vdtm vdtm_core_program)

enable_testing()
if(VDTM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  include(GoogleTest)
  vdtm_module_tests()
  # The ceres::Jet instantiation of the camera models (geometry itself does not link Ceres).
  target_link_libraries(camera_models_jet_test PRIVATE Ceres::ceres)
  # ceres/manifold_test_utils.h checks manifolds with gmock matchers.
  target_link_libraries(cost_functions_test PRIVATE GTest::gmock)
  add_subdirectory(tests)
endif()

if(VDTM_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()

if(VDTM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
