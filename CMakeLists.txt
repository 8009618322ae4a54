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
# Optional: `import swirl` (python/, docs/python.md). The module is a shared library that links the static
# libraries below, so with pybind11 present every target is compiled position-independent (-fPIC for the
# libraries; results are unchanged, the code generated for the CLI differs little). Without pybind11 the
# build and the tests are as before, less the python tests.
# Debian's interpreter by default, the one python3-numpy serves (a pyenv or conda python3 first on PATH may lack
# numpy or headers); -DPython3_EXECUTABLE=... picks another.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module QUIET)
if(Python3_FOUND)
  find_package(pybind11 CONFIG QUIET)  # uses the Python3 just found (pybind11's FindPython mode)
endif()
if(pybind11_FOUND)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()

# ---- fluid: Eigen and TBB only --------------------------------------------------------------------
add_library(fluid
  fluid/particle_store.cpp
  fluid/neighborhood.cpp
  fluid/boundary.cpp
  fluid/dfsph.cpp
  fluid/dfsph_bounded_cg.cpp
  fluid/simulation.cpp
  fluid/step_guard.cpp
  fluid/effects/gravity.cpp
  fluid/effects/xsph.cpp
  fluid/effects/micropolar.cpp
  fluid/effects/micropolar_body_spin.cpp
  fluid/effects/vorticity_confinement.cpp
  fluid/effects/viscosity.cpp
  fluid/effects/emitter.cpp
  fluid/effects/no_slip_walls.cpp
  fluid/effects/wall_loads.cpp
  fluid/effects/pressure_average.cpp
  fluid/wall_ghosts.cpp
)
target_include_directories(fluid PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(fluid PUBLIC Eigen3::Eigen TBB::tbb)
if(SWIRL_DOUBLE)
  target_compile_definitions(fluid PUBLIC SWIRL_DOUBLE)
endif()

# ---- distributed: fluid + MPI (optional) -------------------------------------------------------------
# Domain decomposition along the Morton curve, migration and halos (docs/scale-out.md, issue 19). Built when
# MPI is found (Debian: libopenmpi-dev, scripts/setup.sh); without it everything else builds and runs as before.
option(SWIRL_MPI "Build the distributed layer and its mpirun tests when MPI is found" ON)
if(SWIRL_MPI)
  find_package(MPI COMPONENTS CXX QUIET)
endif()
if(MPI_CXX_FOUND)
  add_library(swirl_distributed
    distributed/morton_partition.cpp
    distributed/communicator.cpp
    distributed/domain.cpp
    distributed/mpi_distribution.cpp
  )
  target_link_libraries(swirl_distributed PUBLIC fluid MPI::MPI_CXX)
  message(STATUS "MPI ${MPI_CXX_VERSION}: building the distributed layer (distributed/) and its tests (label mpi)")
else()
  message(STATUS "MPI not found or SWIRL_MPI=OFF: no distributed layer (install libopenmpi-dev openmpi-bin, scripts/setup.sh)")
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

# ---- app: scenes, outputs, runs, analysis, CLI -------------------------------------------------------
# One library per sub-folder, linked one way: scene <- output <- run <- analysis, and render, the plugin
# (below). An header that reaches the wrong way fails tests/layers/check_layers.cmake (ctest
# layers.includes_point_down).

# app/scene: how a scene is read (parameter registry, JSON reader, scene -> Simulation + rigid bodies).
add_library(swirl_scene
  app/scene/scene_schema.cpp
  app/scene/scene.cpp
  app/scene/scene_builder.cpp
  app/scene/speed_scale.cpp
)
target_link_libraries(swirl_scene PUBLIC coupling nlohmann_json::nlohmann_json)

# app/output: what gets written (atomic files, PLY, bodies.csv, energy.csv, probes, PNG encoding) and the front
# of the VDB and preview exporters, which loads the render plugin when a scene asks for them. libpng encodes the
# PNGs (previews, `swirl sample` pictures); dlopen is libc's (CMAKE_DL_LIBS).
find_package(PNG REQUIRED)
add_library(swirl_output
  app/output/file_util.cpp
  app/output/frame_memory.cpp
  app/output/particle_data.cpp
  app/output/particle_view.cpp
  app/output/image.cpp
  app/output/render_settings.cpp
  app/output/ply_writer.cpp
  app/output/body_writer.cpp
  app/output/energy_writer.cpp
  app/output/probes.cpp
  app/output/frame_outputs.cpp
)
target_link_libraries(swirl_output PUBLIC swirl_scene TBB::tbb PRIVATE PNG::PNG ${CMAKE_DL_LIBS})
target_compile_definitions(swirl_output PUBLIC SWIRL_PLUGIN_VERSION="${PROJECT_VERSION}")

# app/render: the VDB files (surfaces, grids, points, meshes) and the preview pictures, built twice: swirl_render_code,
# a static library the tests and benchmarks link directly, and swirl_render, the plugin libswirl_render.so that
# app/output/frame_outputs.cpp loads (app/output/frame_exporter.h says why: OpenVDB's library alone costs a
# process ~27 MB). OpenVDB (surfaces, grids, points for renderers): only here; the previews also use Bullet's
# triangle BVH (btBvhTriangleMeshShape) to ray-cast the bodies' meshes. Debian's libopenvdb-dev ships no CMake
# config, so find the library and headers directly. The code is position-independent so that the plugin can
# hold it (and, through it, the parts of the layers below that it calls).
find_path(OPENVDB_INCLUDE_DIR openvdb/openvdb.h)
find_library(OPENVDB_LIBRARY openvdb)
find_library(IMATH_LIBRARY NAMES Imath Imath-3_1)  # OpenVDB's half type is Imath's
if(NOT OPENVDB_INCLUDE_DIR OR NOT OPENVDB_LIBRARY OR NOT IMATH_LIBRARY)
  message(FATAL_ERROR "OpenVDB or Imath not found: install libopenvdb-dev and libimath-dev (scripts/setup.sh)")
endif()
add_library(swirl_render_code STATIC
  app/render/vdb_export.cpp
  app/render/level_set_pieces.cpp
  app/render/redistance.cpp
  app/render/field_surface.cpp
  app/render/zhu_bridson_surface.cpp
  app/render/yu_turk_surface.cpp
  app/render/preview.cpp
)
target_include_directories(swirl_render_code SYSTEM PUBLIC ${OPENVDB_INCLUDE_DIR})
target_link_libraries(swirl_render_code PUBLIC swirl_output ${OPENVDB_LIBRARY} ${IMATH_LIBRARY} TBB::tbb PRIVATE PkgConfig::BULLET)
add_library(swirl_render MODULE app/render/render_exporter.cpp)
target_link_libraries(swirl_render PRIVATE swirl_render_code)
# Only the two extern "C" entry points leave the plugin: our code inside it (its own copy of what it uses of the
# layers below) can neither interpose on the host's nor be interposed on.
set_target_properties(swirl_render PROPERTIES PREFIX "lib" CXX_VISIBILITY_PRESET hidden VISIBILITY_INLINES_HIDDEN ON
                      LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_options(swirl_render PRIVATE -Wl,--exclude-libs,ALL -Wl,--as-needed)
if(NOT SWIRL_SANITIZE AND NOT SWIRL_FUZZ)
  # A symbol the plugin lacks fails the build, not the first run that loads it (sanitizer runtimes are the host's).
  target_link_options(swirl_render PRIVATE -Wl,--no-undefined)
endif()
target_compile_definitions(swirl_output PRIVATE SWIRL_RENDER_PLUGIN_BUILD_PATH="$<TARGET_FILE:swirl_render>")
set(SWIRL_LAYER_LIBRARIES fluid coupling swirl_scene swirl_output)
foreach(lib ${SWIRL_LAYER_LIBRARIES} swirl_render_code)
  set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
endforeach()

# app/run: how a run loops (runner, run-time limits, checkpoints).
add_library(swirl_run
  app/run/runner.cpp
  app/run/run_loop.cpp
  app/run/run_limits.cpp
  app/run/checkpoint.cpp
)
target_link_libraries(swirl_run PUBLIC swirl_output)
if(TARGET swirl_distributed)
  # `mpirun -np N swirl run`: the run on several ranks (app/run/distributed_run.h).
  target_sources(swirl_run PRIVATE app/run/distributed_run.cpp)
  target_link_libraries(swirl_run PUBLIC swirl_distributed)
  target_compile_definitions(swirl_run PUBLIC SWIRL_WITH_MPI)
endif()
# Checkpoints record the version that wrote them (a resume with another version is refused).
target_compile_definitions(swirl_run PRIVATE SWIRL_VERSION="${PROJECT_VERSION}")

# app/analysis: the accuracy study, sampling at points, the cavity field against Ghia et al. (1982).
add_library(swirl_analysis
  app/analysis/sampling.cpp
  app/analysis/cavity_field.cpp
  app/analysis/cavity_sampling.cpp
  app/analysis/study.cpp
  app/analysis/study_run.cpp
  app/analysis/study_report.cpp
)
target_link_libraries(swirl_analysis PUBLIC swirl_run)  # the study runs scenes under the run guards

# Everything the CLI and the tests link.
add_library(swirl_app INTERFACE)
target_link_libraries(swirl_app INTERFACE swirl_run swirl_analysis)
add_executable(swirl app/main.cpp)
target_link_libraries(swirl PRIVATE swirl_app CLI11::CLI11)
add_dependencies(swirl swirl_render)  # loaded at run time by scenes with outputs.vdb or outputs.preview

# ---- python: `import swirl` (pybind11), built into build/python/ when pybind11 is found ----------------------
if(pybind11_FOUND)
  pybind11_add_module(swirl_python python/swirl_module.cpp python/simulation_bindings.cpp python/session.cpp)
  set_target_properties(swirl_python PROPERTIES OUTPUT_NAME swirl LIBRARY_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/python)
  target_link_libraries(swirl_python PRIVATE swirl_app)
  target_compile_options(swirl_python PRIVATE -Wno-array-bounds -Wno-maybe-uninitialized)  # GCC 12 + Eigen, see coupling
  # pybind11 links the module with -flto, whose serial link-time stage GCC warns about; the later -flto=auto runs
  # it on the build's cores instead.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    target_link_options(swirl_python PRIVATE -flto=auto)
  endif()
  message(STATUS "pybind11 ${pybind11_VERSION}: building the Python module swirl (build/python) and its tests (label python)")
else()
  message(STATUS "pybind11 not found: no Python module and no python tests (install pybind11-dev python3-numpy, "
                 "scripts/setup.sh)")
endif()

if(SWIRL_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
