cmake_minimum_required(VERSION 3.18)
project(swirl VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(SWIRL_NATIVE "Optimise for this machine's CPU (-march=native)" ON)
option(SWIRL_DOUBLE "Store particle fields in double precision" OFF)
option(SWIRL_BUILD_TESTS "Build the tests and benchmarks" ON)
# Sanitizer builds (scripts/sanitize.sh): "address,undefined" or "thread", applied to every target.
set(SWIRL_SANITIZE "" CACHE STRING "sanitizers to build with, e.g. address,undefined or thread")
# The scene-parser fuzz target (scripts/fuzz.sh): needs clang; instruments every target for coverage.
option(SWIRL_FUZZ "Build the libFuzzer target tests/fuzz/scene_fuzz (clang only)" OFF)

add_compile_options(-Wall -Wextra -Wno-unused-parameter)
# Math functions never report through errno here; without it sqrt and friends vectorise.
add_compile_options(-fno-math-errno)
if(SWIRL_NATIVE)
  add_compile_options(-march=native)
endif()
if(SWIRL_SANITIZE)
  # UB is an error, not a log line: a test that triggers it fails.
  add_compile_options(-fsanitize=${SWIRL_SANITIZE} -fno-sanitize-recover=all -fno-omit-frame-pointer -g)
  add_link_options(-fsanitize=${SWIRL_SANITIZE})
  if(SWIRL_SANITIZE MATCHES "thread")
    # TSan cannot see TBB's hand-offs inside the uninstrumented libtbb: the fluid layer's loops run on
    # std::threads instead (fluid/parallel.h).
    add_compile_definitions(SWIRL_THREADS_BACKEND)
  endif()
endif()
if(SWIRL_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "SWIRL_FUZZ needs clang: configure with -DCMAKE_CXX_COMPILER=clang++ (scripts/fuzz.sh does)")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PkgConfig REQUIRED)

# ---- fluid: Eigen and TBB only --------------------------------------------------------------------
add_library(fluid
  fluid/particle_store.cpp
  fluid/neighborhood.cpp
  fluid/boundary.cpp
  fluid/dfsph.cpp
  fluid/simulation.cpp
  fluid/step_guard.cpp
  fluid/effects/gravity.cpp
  fluid/effects/xsph.cpp
  fluid/effects/micropolar.cpp
  fluid/effects/vorticity_confinement.cpp
  fluid/effects/viscosity.cpp
  fluid/effects/emitter.cpp
  fluid/effects/no_slip_walls.cpp
  fluid/wall_ghosts.cpp
)
target_include_directories(fluid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fluid PUBLIC Eigen3::Eigen TBB::tbb)
if(SWIRL_DOUBLE)
  target_compile_definitions(fluid PUBLIC SWIRL_DOUBLE)
endif()

# ---- coupling: fluid + Bullet + assimp --------------------------------------------------------------
pkg_check_modules(BULLET REQUIRED IMPORTED_TARGET bullet)
find_package(assimp REQUIRED)
add_library(coupling
  coupling/mesh.cpp
  coupling/surface_sampling.cpp
  coupling/rigid_bodies.cpp
  coupling/rigid_coupling.cpp
  coupling/rigid_state.cpp
)
target_link_libraries(coupling PUBLIC fluid PRIVATE PkgConfig::BULLET assimp::assimp)
# GCC 12 reports false -Warray-bounds on Eigen's fixed-size double vectors under -march=native (AVX-512
# loads of a Vec3d, and -Wmaybe-uninitialized inside its AVX-512 SVD kernels); the code indexes nothing by hand.
target_compile_options(coupling PRIVATE -Wno-array-bounds -Wno-maybe-uninitialized)

# ---- app: scenes, outputs, CLI ---------------------------------------------------------------------
add_library(swirl_app
  app/scene_schema.cpp
  app/scene.cpp
  app/scene_builder.cpp
  app/ply_writer.cpp
  app/file_util.cpp
  app/runner.cpp
  app/run_limits.cpp
  app/sampling.cpp
  app/body_writer.cpp
  app/energy_writer.cpp
  app/cavity_field.cpp
  app/vdb_export.cpp
  app/preview.cpp
  app/frame_outputs.cpp
  app/checkpoint.cpp
  app/study.cpp
)
target_link_libraries(swirl_app PUBLIC coupling nlohmann_json::nlohmann_json)
# Checkpoints record the version that wrote them (a resume with another version is refused).
target_compile_definitions(swirl_app PRIVATE SWIRL_VERSION="${PROJECT_VERSION}")
# OpenVDB (surfaces, grids, points for renderers) and libpng (previews): the app layer only. Debian's
# libopenvdb-dev ships no CMake config, so find the library and headers directly.
find_path(OPENVDB_INCLUDE_DIR openvdb/openvdb.h)
find_library(OPENVDB_LIBRARY openvdb)
find_library(IMATH_LIBRARY NAMES Imath Imath-3_1)  # OpenVDB's half type is Imath's
find_package(PNG REQUIRED)
if(NOT OPENVDB_INCLUDE_DIR OR NOT OPENVDB_LIBRARY OR NOT IMATH_LIBRARY)
  message(FATAL_ERROR "OpenVDB or Imath not found: install libopenvdb-dev and libimath-dev (scripts/setup.sh)")
endif()
target_include_directories(swirl_app SYSTEM PUBLIC ${OPENVDB_INCLUDE_DIR})
target_link_libraries(swirl_app PUBLIC ${OPENVDB_LIBRARY} ${IMATH_LIBRARY} TBB::tbb PRIVATE PNG::PNG)
add_executable(swirl app/main.cpp)
target_link_libraries(swirl PRIVATE swirl_app CLI11::CLI11)

if(SWIRL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
