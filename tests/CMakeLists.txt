find_package(GTest REQUIRED)
find_package(benchmark QUIET)

add_executable(swirl_tests
  unit/kernel_test.cpp
  unit/neighborhood_test.cpp
  unit/density_test.cpp
  unit/hydrostatic_test.cpp
  unit/dam_break_test.cpp
  unit/scene_test.cpp
  unit/determinism_test.cpp
  unit/particle_store_test.cpp
  unit/micropolar_test.cpp
  unit/micropolar_pairs_test.cpp
  unit/micropolar_energy_test.cpp
  unit/micropolar_body_spin_test.cpp
  unit/cavity_test.cpp
  unit/mesh_test.cpp
  unit/cavity_field_test.cpp
  unit/no_slip_walls_test.cpp
  unit/emitter_test.cpp
  unit/shipped_scenes_test.cpp
  unit/rigid_coupling_test.cpp
  unit/vdb_export_test.cpp
  unit/sph_surface_test.cpp
  unit/redistance_test.cpp
  unit/level_set_pieces_test.cpp
  unit/cell_index_test.cpp
  unit/mask_dilation_test.cpp
  unit/leaf_flood_fill_test.cpp
  unit/bad_input_test.cpp
  unit/run_guard_test.cpp
  unit/fuzz_regression_test.cpp
  unit/checkpoint_test.cpp
  unit/interrupt_test.cpp
  unit/study_test.cpp
  unit/time_step_test.cpp
  unit/output_content_test.cpp
  unit/sample_cli_test.cpp
  unit/solver_properties_test.cpp
  unit/bounded_cg_test.cpp
  unit/probes_test.cpp
  unit/run_estimate_test.cpp
)
# The VDB and preview tests call app/render directly; the runs they start load the plugin, like the CLI's.
target_link_libraries(swirl_tests PRIVATE swirl_app swirl_render_code GTest::gtest_main)
target_include_directories(swirl_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/fuzz)
target_compile_options(swirl_tests PRIVATE -Wno-array-bounds -Wno-maybe-uninitialized)  # GCC 12 + Eigen, see coupling
target_compile_definitions(swirl_tests PRIVATE SWIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SWIRL_BINARY="$<TARGET_FILE:swirl>")
add_dependencies(swirl_tests swirl swirl_render)
include(GoogleTest)
gtest_discover_tests(swirl_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

# Stress suite (tests/stress): the short runs (label stress_short) are in the default run; the full runs
# (label stress_long) are left out by scripts/test.sh's -LE "validation|stress_long". ctest -L stress runs both.
# One label each: gtest_discover_tests splits a list given to PROPERTIES. No other label may contain
# "validation" or "stress_long" (ctest -L and -LE take regular expressions: the default run leaves out every
# label they match).
add_executable(swirl_stress_tests stress/stress_test.cpp)
target_link_libraries(swirl_stress_tests PRIVATE swirl_app GTest::gtest_main)
add_dependencies(swirl_stress_tests swirl_render)
target_include_directories(swirl_stress_tests PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/unit)
target_compile_options(swirl_stress_tests PRIVATE -Wno-array-bounds -Wno-maybe-uninitialized)
target_compile_definitions(swirl_stress_tests PRIVATE SWIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
gtest_discover_tests(swirl_stress_tests TEST_FILTER "Cases/StressShort.*" DISCOVERY_TIMEOUT 60 PROPERTIES LABELS stress_short)
gtest_discover_tests(swirl_stress_tests TEST_FILTER "Cases/StressFull.*" DISCOVERY_TIMEOUT 60 PROPERTIES LABELS stress_long)

# The CLI as a user runs it: bad scenes must fail with a clear message and a non-zero exit.
add_test(NAME cli.check_dam_break_2d COMMAND swirl check ${PROJECT_SOURCE_DIR}/assets/scenes/dam_break_2d.json)
add_test(NAME cli.params COMMAND swirl params)
add_test(NAME cli.run_hydrostatic_2d COMMAND swirl run ${PROJECT_SOURCE_DIR}/assets/scenes/hydrostatic_2d.json
         --end-time 0.05 --out ${CMAKE_CURRENT_BINARY_DIR}/cli_out --quiet --summary ${CMAKE_CURRENT_BINARY_DIR}/cli_out/summary.json)
add_test(NAME cli.unknown_key_fails COMMAND swirl check ${PROJECT_SOURCE_DIR}/tests/data/bad_unknown_key.json)
set_tests_properties(cli.unknown_key_fails PROPERTIES WILL_FAIL TRUE)
set_tests_properties(cli.check_dam_break_2d cli.params cli.run_hydrostatic_2d cli.unknown_key_fails PROPERTIES LABELS cli)

# Lattice points removed at the start are counted by reason (issue 20: points outside the tank were
# reported as inside walls): 25 beyond the tank's right face, 4 in the obstacle.
# The paper-scale scenes (assets/scenes/paper_scale, docs/scenes.md#paper-scale) are written from the shipped ones by
# scripts/make_paper_scale.py: they must be what the script writes today, or a shipped scene changed without them.
add_test(NAME cli.paper_scale_scenes_are_current COMMAND sh -c
         "python3 '${PROJECT_SOURCE_DIR}/scripts/make_paper_scale.py' '${CMAKE_CURRENT_BINARY_DIR}/paper_scale' >/dev/null && diff -r '${CMAKE_CURRENT_BINARY_DIR}/paper_scale' '${PROJECT_SOURCE_DIR}/assets/scenes/paper_scale'")
set_tests_properties(cli.paper_scale_scenes_are_current PROPERTIES LABELS cli)

add_test(NAME cli.check_counts_removed_points_by_reason COMMAND swirl check ${PROJECT_SOURCE_DIR}/tests/data/block_beyond_tank_2d.json)
set_tests_properties(cli.check_counts_removed_points_by_reason PROPERTIES LABELS cli
  PASS_REGULAR_EXPRESSION "ok: 46 fluid particles, [0-9]+ boundary particles \\(25 removed outside the tanks, 4 removed inside walls or obstacles\\)")

# Rigid bodies from the CLI: a short run must write bodies.csv and the per-frame body files.
add_test(NAME cli.run_floating_bodies_2d COMMAND swirl run ${PROJECT_SOURCE_DIR}/assets/scenes/floating_bodies_2d.json
         --end-time 0.08 --set simulation.particle_radius=0.01 --out ${CMAKE_CURRENT_BINARY_DIR}/bodies_out --quiet)
add_test(NAME cli.bodies_csv_written COMMAND ${CMAKE_COMMAND} -E cat ${CMAKE_CURRENT_BINARY_DIR}/bodies_out/bodies.csv
         ${CMAKE_CURRENT_BINARY_DIR}/bodies_out/bodies.0003.json ${CMAKE_CURRENT_BINARY_DIR}/bodies_out/paddle.0003.obj)
set_tests_properties(cli.run_floating_bodies_2d PROPERTIES FIXTURES_SETUP body_frames LABELS cli)
set_tests_properties(cli.bodies_csv_written PROPERTIES FIXTURES_REQUIRED body_frames LABELS cli)

# A short cavity run, then `swirl sample` on its last frame against Ghia et al. (1982), failing (exit 6) above
# its limits. At t = 0.5 s the vortex is still spinning up, so these are regression pins, not accuracy figures
# (those are validation.cavity's and LidDrivenCavity.Re100CentrelinesFollowGhia's): measured u L2 0.117 / max
# 0.242, v L2 0.091 / max 0.191 (the same with 1, 2 and 3 threads), limits about 10 % above.
add_test(NAME cli.run_cavity COMMAND swirl run ${PROJECT_SOURCE_DIR}/assets/scenes/cavity_2d.json --end-time 0.5
         --set simulation.particle_radius=0.01 --out ${CMAKE_CURRENT_BINARY_DIR}/cavity_out --quiet)
add_test(NAME cli.sample_cavity COMMAND swirl sample ${PROJECT_SOURCE_DIR}/assets/scenes/cavity_2d.json
         ${CMAKE_CURRENT_BINARY_DIR}/cavity_out/particles.0002.ply --reynolds 100 --set simulation.particle_radius=0.01
         --reference ${PROJECT_SOURCE_DIR}/assets/reference --out ${CMAKE_CURRENT_BINARY_DIR}/cavity_out
         --max-u-l2 0.13 --max-u-error 0.27 --max-v-l2 0.10 --max-v-error 0.21)
set_tests_properties(cli.run_cavity PROPERTIES FIXTURES_SETUP cavity_frames LABELS cli)
set_tests_properties(cli.sample_cavity PROPERTIES FIXTURES_REQUIRED cavity_frames LABELS cli)

# The default demo's outputs (VDB surface, previews, contact sheet) at a coarse resolution, first frame only:
# the run must exit 0 and leave each file, whole, with its format's signature (tests/cli/expect_outputs.cmake;
# what the files hold is checked by tests/unit/output_content_test.cpp).
set(dam3d_out ${CMAKE_CURRENT_BINARY_DIR}/dam_break_3d_out)
add_test(NAME cli.run_dam_break_3d_outputs COMMAND ${CMAKE_COMMAND} -DSWIRL=$<TARGET_FILE:swirl>
         "-DARGS=run|${PROJECT_SOURCE_DIR}/assets/scenes/dam_break_3d.json|--end-time|0|--set|simulation.particle_radius=0.02|--out|${dam3d_out}|--quiet|--summary|${dam3d_out}/summary.json"
         -DDIR=${dam3d_out} "-DFILES=particles.0001.ply|fluid.0001.vdb|preview.0001.png|preview_sheet.png"
         "-DSUMMARY_MATCH=\"frames_written\": 1,|\"nan_detected\": false"
         -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/expect_outputs.cmake)
set_tests_properties(cli.run_dam_break_3d_outputs PROPERTIES LABELS cli)

# VDB files and previews come from the render plugin, loaded only by runs that ask for them (tests/cli/render_plugin.cmake).
if(NOT CMAKE_READELF)
  set(CMAKE_READELF readelf)
endif()
add_test(NAME cli.render_plugin_loaded_only_when_asked COMMAND ${CMAKE_COMMAND} -DSWIRL=$<TARGET_FILE:swirl>
         -DPLUGIN=$<TARGET_FILE:swirl_render>
         -DREADELF=${CMAKE_READELF} -DSCENES=${PROJECT_SOURCE_DIR}/assets/scenes -DWORK=${CMAKE_CURRENT_BINARY_DIR}/render_plugin_out
         -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/render_plugin.cmake)
set_tests_properties(cli.render_plugin_loaded_only_when_asked PROPERTIES LABELS cli)

add_executable(bench_scene bench/bench_scene.cpp)
target_link_libraries(bench_scene PRIVATE swirl_app)
add_dependencies(bench_scene swirl_render)
target_compile_definitions(bench_scene PRIVATE SWIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_vdb_export bench/bench_vdb_export.cpp)
target_link_libraries(bench_vdb_export PRIVATE swirl_app swirl_render_code)

# libFuzzer target for the scene front end (scripts/fuzz.sh builds it with clang and runs it for a bounded time).
if(SWIRL_FUZZ)
  add_executable(scene_fuzz fuzz/scene_fuzz.cpp)
  target_link_libraries(scene_fuzz PRIVATE swirl_app)
  target_compile_options(scene_fuzz PRIVATE -fsanitize=fuzzer)
  target_link_options(scene_fuzz PRIVATE -fsanitize=fuzzer)
  target_compile_definitions(scene_fuzz PRIVATE SWIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# Per-stage micro-benchmarks (Google Benchmark, when installed). Not tests: nothing here is in ctest.
if(benchmark_FOUND)
  add_executable(bench_stages bench/bench_stages.cpp)
  target_link_libraries(bench_stages PRIVATE swirl_app swirl_render_code benchmark::benchmark)
  target_compile_options(bench_stages PRIVATE -Wno-array-bounds -Wno-maybe-uninitialized)
  target_compile_definitions(bench_stages PRIVATE SWIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# `cmake --build build --target bench`: the whole suite (scripts/bench.sh), minutes on the 2-core machine.
add_custom_target(bench
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/bench.sh ${PROJECT_BINARY_DIR}
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} USES_TERMINAL VERBATIM)
add_dependencies(bench bench_scene bench_vdb_export swirl)
if(benchmark_FOUND)
  add_dependencies(bench bench_stages)
endif()

# The long lid-driven cavity validation (docs/cavity.md): about an hour on 2 cores; left out of the default run.
add_test(NAME validation.cavity COMMAND ${PROJECT_SOURCE_DIR}/scripts/validate_cavity.sh ${CMAKE_CURRENT_BINARY_DIR}/validate_cavity)
set_tests_properties(validation.cavity PROPERTIES LABELS validation TIMEOUT 14400 ENVIRONMENT "SWIRL=$<TARGET_FILE:swirl>")

# The layers' include rule (tests/layers/check_layers.cmake): no include points up a layer or across app/'s
# sub-folders.
add_test(NAME layers.includes_point_down COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
         -P ${CMAKE_CURRENT_SOURCE_DIR}/layers/check_layers.cmake)
set_tests_properties(layers.includes_point_down PROPERTIES LABELS unit)

# The long-run labels select what docs/testing.md says and the default run leaves both out (tests/cli/check_labels.cmake).
add_test(NAME labels.long_runs_are_apart_from_the_default_run COMMAND ${CMAKE_COMMAND} -DCTEST=${CMAKE_CTEST_COMMAND}
         -DBUILD=${PROJECT_BINARY_DIR} -P ${CMAKE_CURRENT_SOURCE_DIR}/cli/check_labels.cmake)
set_tests_properties(labels.long_runs_are_apart_from_the_default_run PROPERTIES LABELS unit)

# Mutation testing (scripts/mutation_test.sh, docs/testing.md): not a test, not in CI; tens of minutes.
add_custom_target(mutation_test
  COMMAND ${PROJECT_SOURCE_DIR}/scripts/mutation_test.sh --subset
  WORKING_DIRECTORY ${PROJECT_SOURCE_DIR} USES_TERMINAL VERBATIM)

# The Python module (python/, docs/python.md): unittest suites against build/python, registered only when
# pybind11 was found (the top-level CMakeLists.txt says which at configure time). Label python: the default
# run (-LE "validation|stress_long") includes it. They run the CLI too (the same checksums, the same messages).
if(TARGET swirl_python)
  # The module builds without numpy (pybind11 loads its API at run time), but its fields and tests need it.
  execute_process(COMMAND ${Python3_EXECUTABLE} -c "import numpy" RESULT_VARIABLE numpy_missing OUTPUT_QUIET ERROR_QUIET)
  if(numpy_missing)
    message(STATUS "numpy not importable by ${Python3_EXECUTABLE}: the python tests are not registered (install python3-numpy)")
  endif()
endif()
if(TARGET swirl_python AND NOT numpy_missing)
  foreach(suite views stepping errors bodies probes)
    add_test(NAME python.${suite} COMMAND ${Python3_EXECUTABLE} -m unittest -v test_${suite}
             WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/python)
    set_tests_properties(python.${suite} PROPERTIES LABELS python TIMEOUT 600 ENVIRONMENT
      "PYTHONPATH=$<TARGET_FILE_DIR:swirl_python>;PYTHONDONTWRITEBYTECODE=1;SWIRL_SOURCE_DIR=${PROJECT_SOURCE_DIR};SWIRL_BINARY=$<TARGET_FILE:swirl>")
  endforeach()
  # The examples run, coarse and short, so that they keep working with the module (about a second each; the
  # exit code is the check: an exception in a script fails it).
  set(examples_out ${CMAKE_CURRENT_BINARY_DIR}/python_examples)
  file(MAKE_DIRECTORY ${examples_out})
  add_test(NAME python.example_dam_break_surge COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/dam_break_surge.py
           --radius 0.004 --plot ${examples_out}/dam_break_surge.png)
  add_test(NAME python.example_wave_maker COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/wave_maker.py
           --radius 0.02 --end-time 0.2 --frames-out ${examples_out}/wave_maker)
  set_tests_properties(python.example_dam_break_surge python.example_wave_maker PROPERTIES LABELS python
    WORKING_DIRECTORY ${examples_out} ENVIRONMENT "PYTHONPATH=$<TARGET_FILE_DIR:swirl_python>;PYTHONDONTWRITEBYTECODE=1")
endif()

# Blender reads what we write (scripts/render_blender.py --check, docs/gallery.md): a coarse dam-break frame with
# every volume grid (surface, vel, omega-free, density) loads, and Volume to Mesh gives a closed surface (every
# edge has two faces). Optional: registered only with -DSWIRL_BLENDER_TESTS=ON and a blender on the PATH
# (scripts/setup.sh --with-blender), label blender, so the default run (-LE "validation|stress_long") is the
# same with or without Blender installed. Run: ctest -L blender.
option(SWIRL_BLENDER_TESTS "register the blender-labelled tests when blender is found" OFF)
if(SWIRL_BLENDER_TESTS)
  find_program(BLENDER_EXECUTABLE blender)
  if(BLENDER_EXECUTABLE)
    set(blender_out ${CMAKE_CURRENT_BINARY_DIR}/blender_out)
    foreach(method spheres zhu_bridson yu_turk)
      add_test(NAME blender.write_frame_${method} COMMAND swirl run ${PROJECT_SOURCE_DIR}/assets/scenes/dam_break_3d.json
               --end-time 0 --set simulation.particle_radius=0.02 --set outputs.vdb.surface_method=${method}
               --set outputs.vdb.velocity=true --set outputs.vdb.density=true --out ${blender_out}/${method} --quiet)
      add_test(NAME blender.reads_every_grid_and_meshes_a_closed_surface_${method}
               COMMAND ${BLENDER_EXECUTABLE} -b --factory-startup --python ${PROJECT_SOURCE_DIR}/scripts/render_blender.py
               -- --check ${blender_out}/${method}/fluid.0001.vdb --grids surface vel density)
      set_tests_properties(blender.write_frame_${method} PROPERTIES FIXTURES_SETUP blender_frame_${method} LABELS blender)
      set_tests_properties(blender.reads_every_grid_and_meshes_a_closed_surface_${method} PROPERTIES
        FIXTURES_REQUIRED blender_frame_${method} LABELS blender TIMEOUT 300
        PASS_REGULAR_EXPRESSION "check: closed")
    endforeach()
  else()
    message(STATUS "SWIRL_BLENDER_TESTS=ON but no blender found: the blender tests are not registered")
  endif()
endif()

# Buchner (2002) dam break (docs/validation.md, "Wall pressure"): the far-wall pressure probe against the experiment,
# smoothed over 20 ms (scripts/compare_buchner.py --check); about 10 s on 2 cores, so in the default run.
set(buchner_out ${CMAKE_CURRENT_BINARY_DIR}/buchner_dam_break)
add_test(NAME probes.buchner_dam_break_run COMMAND swirl run ${PROJECT_SOURCE_DIR}/assets/scenes/buchner_dam_break_2d.json
         --set outputs.probes.plot=false --out ${buchner_out} --quiet)
add_test(NAME probes.buchner_far_wall_pressure_follows_the_experiment
         COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/compare_buchner.py ${buchner_out}/probes_pressure.csv --check)
set_tests_properties(probes.buchner_dam_break_run PROPERTIES FIXTURES_SETUP buchner_run LABELS cli)
set_tests_properties(probes.buchner_far_wall_pressure_follows_the_experiment PROPERTIES FIXTURES_REQUIRED buchner_run LABELS cli
  PASS_REGULAR_EXPRESSION "within the tolerances")

# SPHERIC benchmark 2 (Kleefsman et al. 2005; docs/validation.md, "SPHERIC benchmark 2"): the 3D dam break hitting a
# box, 82k particles for 6 s (about 10 minutes on 2 cores), its pressure sensors and gauges against the experiment
# (scripts/compare_spheric2.py --check). Label validation: `ctest -L validation`.
set(spheric2_out ${CMAKE_CURRENT_BINARY_DIR}/validate_spheric2)
add_test(NAME validation.spheric2_run COMMAND swirl run ${PROJECT_SOURCE_DIR}/assets/scenes/spheric2_dam_break_3d.json
         --out ${spheric2_out} --quiet --summary ${spheric2_out}/summary.json)
add_test(NAME validation.spheric2_sensors_follow_the_experiment
         COMMAND python3 ${PROJECT_SOURCE_DIR}/scripts/compare_spheric2.py ${spheric2_out} --check)
set_tests_properties(validation.spheric2_run PROPERTIES FIXTURES_SETUP spheric2_run LABELS validation TIMEOUT 7200)
set_tests_properties(validation.spheric2_sensors_follow_the_experiment PROPERTIES FIXTURES_REQUIRED spheric2_run
  LABELS validation PASS_REGULAR_EXPRESSION "within the tolerances")

# The distributed layer (distributed/, docs/scale-out.md), when MPI is found: the partition's unit tests, and the
# domain test under mpirun on 1, 2 and 4 ranks (--oversubscribe: this machine has 2 cores). OpenMPI refuses to
# start as root unless told; CI containers run as root.
if(TARGET swirl_distributed)
  add_executable(swirl_distributed_tests unit/morton_partition_test.cpp)
  target_link_libraries(swirl_distributed_tests PRIVATE swirl_distributed GTest::gtest_main)
  gtest_discover_tests(swirl_distributed_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)

  # What the Morton cuts imply on a real scene (halo sizes, bytes per step), in one process: docs/scale-out.md.
  add_executable(bench_halo bench/bench_halo.cpp)
  target_link_libraries(bench_halo PRIVATE swirl_app swirl_distributed)
  target_compile_definitions(bench_halo PRIVATE SWIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(bench_halo PRIVATE -Wno-array-bounds -Wno-maybe-uninitialized)

  # A scene stepped on MPI ranks: ms per step, MPI time and halo bytes per rank (docs/scale-out.md).
  add_executable(bench_distributed bench/bench_distributed.cpp)
  target_link_libraries(bench_distributed PRIVATE swirl_app swirl_distributed)
  target_compile_definitions(bench_distributed PRIVATE SWIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_options(bench_distributed PRIVATE -Wno-array-bounds -Wno-maybe-uninitialized)

  # One mpirun test: NAME on RANKS ranks (--oversubscribe: this machine has 2 cores) running PROGRAM [ARG].
  function(swirl_mpi_test name ranks timeout program)
    add_test(NAME ${name} COMMAND ${MPIEXEC_EXECUTABLE} ${MPIEXEC_NUMPROC_FLAG} ${ranks} --oversubscribe
             $<TARGET_FILE:${program}> ${ARGN})
    set_tests_properties(${name} PROPERTIES LABELS mpi PROCESSORS ${ranks} TIMEOUT ${timeout}
      ENVIRONMENT "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  endfunction()
  add_executable(mpi_domain_test mpi/domain_test.cpp)
  target_link_libraries(mpi_domain_test PRIVATE swirl_distributed)
  foreach(program mpi_dam_break_test mpi_bodies_test mpi_migration_test)
    string(REGEX REPLACE "^mpi_" "" source ${program})
    add_executable(${program} mpi/${source}.cpp)
    target_link_libraries(${program} PRIVATE swirl_app swirl_distributed)
    target_compile_options(${program} PRIVATE -Wno-array-bounds -Wno-maybe-uninitialized)
  endforeach()
  target_compile_definitions(mpi_dam_break_test PRIVATE SWIRL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  foreach(ranks 2 4)
    swirl_mpi_test(mpi.water_drop_migration_on_${ranks}_ranks ${ranks} 600 mpi_migration_test
                   ${PROJECT_SOURCE_DIR}/tests/stress/water_drop_5m_2d.json)
    foreach(scene falling_box_3d propeller_3d)
      swirl_mpi_test(mpi.${scene}_on_${ranks}_ranks ${ranks} 600 mpi_bodies_test ${PROJECT_SOURCE_DIR}/tests/data/mpi/${scene}.json)
    endforeach()
  endforeach()
  foreach(ranks 1 2 4)
    swirl_mpi_test(mpi.domain_on_${ranks}_ranks ${ranks} 300 mpi_domain_test)
    foreach(scene dam_break_3d dam_break_3d_micropolar dam_break_3d_no_slip dam_break_3d_vorticity inflow_outflow_3d)
      swirl_mpi_test(mpi.${scene}_on_${ranks}_ranks ${ranks} 600 mpi_dam_break_test ${PROJECT_SOURCE_DIR}/tests/data/mpi/${scene}.json)
    endforeach()
  endforeach()
endif()

# Started as several MPI ranks: with MPI built, `swirl run` runs distributed (app/run/distributed_run.h); every
# other command, and a run whose scene names an output not distributed yet, refuses with one message and exit
# code 7 (kExitSeveralRanks) before writing anything. Without MPI built, every command refuses. One rank under
# mpirun runs as without it.
find_program(SWIRL_MPIRUN NAMES mpirun mpiexec)
if(SWIRL_MPIRUN)
  set(mpi_env "OMPI_ALLOW_RUN_AS_ROOT=1;OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1")
  set(out ${CMAKE_CURRENT_BINARY_DIR})
  add_test(NAME cli.other_commands_on_several_mpi_ranks_are_refused COMMAND sh -c
           "'${SWIRL_MPIRUN}' -np 2 --oversubscribe '$<TARGET_FILE:swirl>' check '${PROJECT_SOURCE_DIR}/assets/scenes/hydrostatic_2d.json' >/dev/null 2>'${out}/ranks_err.txt'; rc=$?; cat '${out}/ranks_err.txt'; [ $rc -eq 7 ] && [ $(grep -c 'started as 2 MPI ranks' '${out}/ranks_err.txt') -eq 1 ]")
  add_test(NAME cli.one_mpi_rank_runs COMMAND ${SWIRL_MPIRUN} -np 1 $<TARGET_FILE:swirl> run ${PROJECT_SOURCE_DIR}/assets/scenes/hydrostatic_2d.json
           --end-time 0.01 --out ${out}/one_rank_out --quiet)
  set_tests_properties(cli.other_commands_on_several_mpi_ranks_are_refused PROPERTIES LABELS cli PROCESSORS 2 ENVIRONMENT "${mpi_env}")
  set_tests_properties(cli.one_mpi_rank_runs PROPERTIES LABELS cli ENVIRONMENT "${mpi_env}")
  if(TARGET swirl_distributed)
    # The demo dam break (gravity + XSPH) at r = 1.5 cm to 0.1 s on 2 ranks writes the frames one process writes: the
    # same particles, every column's sorted values within 1e-4 of its largest (tests/cli/same_particles.py; measured
    # 5e-6, the pressure's round-off; the frame before is 7e-2 off).
    set(scene ${PROJECT_SOURCE_DIR}/tests/data/mpi/dam_break_3d.json)
    add_test(NAME cli.mpi_run_on_2_ranks_writes_the_frames_of_one COMMAND sh -c
             "rm -rf '${out}/mpi_run'; '${SWIRL_MPIRUN}' -np 2 --oversubscribe '$<TARGET_FILE:swirl>' run '${scene}' --end-time 0.1 --set outputs.particles.format=ply --out '${out}/mpi_run/two' --summary '${out}/mpi_run/two/summary.json' --quiet && '$<TARGET_FILE:swirl>' run '${scene}' --end-time 0.1 --set outputs.particles.format=ply --out '${out}/mpi_run/one' --quiet && grep -Eq 'ranks.: 2,' '${out}/mpi_run/two/summary.json' && /usr/bin/python3 '${CMAKE_CURRENT_SOURCE_DIR}/cli/same_particles.py' '${out}/mpi_run/two/particles.0004.ply' '${out}/mpi_run/one/particles.0004.ply' 1e-4")
    # A body across the ranks' cut (tests/data/mpi/falling_box_3d.json, to 2/15 s) on 2 ranks writes the bodies.csv one
    # process writes: the same rows, every column within 1 % of its quantity's largest value (tests/cli/same_table.py;
    # measured 1.9e-5).
    set(bodies_scene ${PROJECT_SOURCE_DIR}/tests/data/mpi/falling_box_3d.json)
    add_test(NAME cli.mpi_run_on_2_ranks_writes_the_bodies_of_one COMMAND sh -c
             "rm -rf '${out}/mpi_bodies'; '${SWIRL_MPIRUN}' -np 2 --oversubscribe '$<TARGET_FILE:swirl>' run '${bodies_scene}' --set 'outputs.bodies={}' --out '${out}/mpi_bodies/two' --quiet && '$<TARGET_FILE:swirl>' run '${bodies_scene}' --set 'outputs.bodies={}' --out '${out}/mpi_bodies/one' --quiet && /usr/bin/python3 '${CMAKE_CURRENT_SOURCE_DIR}/cli/same_table.py' '${out}/mpi_bodies/two/bodies.csv' '${out}/mpi_bodies/one/bodies.csv' 1e-2")
    # The demo dam break's outputs on 2 ranks (rank 0 gathers the particles and builds the VDB surface and the preview
    # from them): every frame's fluid.NNNN.vdb and preview.NNNN.png and the contact sheet are written, and energy.csv
    # equals one process's within 1e-5 of each column's largest value (measured 1.4e-8; the enstrophy reads the halo's
    # x and v, which a missing refresh leaves a step old: then 2.5e-4 off).
    add_test(NAME cli.mpi_run_on_2_ranks_writes_vdb_preview_and_energy COMMAND sh -c
             "rm -rf '${out}/mpi_outputs'; for n in 2 1; do '${SWIRL_MPIRUN}' -np $n --oversubscribe '$<TARGET_FILE:swirl>' run '${PROJECT_SOURCE_DIR}/assets/scenes/dam_break_3d.json' --set simulation.particle_radius=0.015 --set 'outputs.energy={}' --end-time 0.1 --out '${out}/mpi_outputs/'$n --quiet || exit 1; done; for f in fluid.0004.vdb preview.0004.png preview_sheet.png; do [ -s '${out}/mpi_outputs/2/'$f ] || { echo missing $f; exit 1; }; done; /usr/bin/python3 '${CMAKE_CURRENT_SOURCE_DIR}/cli/same_table.py' '${out}/mpi_outputs/2/energy.csv' '${out}/mpi_outputs/1/energy.csv' 1e-5")
    # Checkpoints on 2 ranks (each rank its own, OUT/rank<R>of2/): the dam break to 0.1 s (21 steps) with a checkpoint
    # every 10 steps; with the newest (step 20) removed, `mpirun -np 2 swirl resume` continues from step 10 and
    # rewrites the last frame and energy.csv bit for bit; on 4 ranks it refuses (exit 2) and names the rank count.
    add_test(NAME cli.mpi_resume_on_2_ranks_continues_bit_identically COMMAND sh -c
             "d='${out}/mpi_resume'; rm -rf \"$d\"; '${SWIRL_MPIRUN}' -np 2 --oversubscribe '$<TARGET_FILE:swirl>' run '${scene}' --end-time 0.1 --set outputs.particles.format=ply --set 'outputs.energy={}' --checkpoint-every 10 --out \"$d/run\" --quiet || exit 1; cp \"$d/run/particles.0004.ply\" \"$d/run/energy.csv\" \"$d/\"; rm \"$d\"/run/rank*of2/checkpoint.000000020.swck \"$d/run/particles.0004.ply\" || exit 1; '${SWIRL_MPIRUN}' -np 2 --oversubscribe '$<TARGET_FILE:swirl>' resume \"$d/run\" --quiet || exit 1; cmp \"$d/particles.0004.ply\" \"$d/run/particles.0004.ply\" && cmp \"$d/energy.csv\" \"$d/run/energy.csv\" || exit 1; '${SWIRL_MPIRUN}' -np 4 --oversubscribe '$<TARGET_FILE:swirl>' resume \"$d/run\" --quiet 2>\"$d/err.txt\"; rc=$?; cat \"$d/err.txt\"; [ $rc -eq 2 ] && grep -q 'resume on as many ranks as wrote them' \"$d/err.txt\"")
    # Ctrl-C on mpirun (which sends SIGTERM to every rank) during a 2-rank run: every rank stops after the same step
    # and writes its checkpoint, rank 0 says how to continue, and `mpirun -np 2 swirl resume` finishes the run.
    add_test(NAME cli.mpi_run_stops_on_sigint_with_a_checkpoint_per_rank COMMAND sh -c
             "d='${out}/mpi_sigint'; rm -rf \"$d\"; mkdir -p \"$d\"; '${SWIRL_MPIRUN}' -np 2 --oversubscribe '$<TARGET_FILE:swirl>' run '${scene}' --end-time 3 --set outputs.particles.format=ply --out \"$d/run\" --quiet 2>\"$d/err.txt\" & p=$!; i=0; while [ ! -e \"$d/run/particles.0005.ply\" ] && [ $i -lt 1200 ]; do sleep 0.1; i=$((i+1)); done; kill -INT $p; wait $p; cat \"$d/err.txt\"; ls \"$d\"/run/rank0of2/checkpoint.*.swck \"$d\"/run/rank1of2/checkpoint.*.swck && grep -q 'every rank wrote its checkpoint' \"$d/err.txt\" && [ ! -e \"$d/run/particles.0091.ply\" ] && '${SWIRL_MPIRUN}' -np 2 --oversubscribe '$<TARGET_FILE:swirl>' resume \"$d/run\" --quiet && [ -e \"$d/run/particles.0091.ply\" ]")
    # Probes on 2 ranks (every rank samples its own particles, the sums are over the ranks, rank 0 writes): the dam
    # break to 0.2 s with a pressure point in the column, a wall sensor and a force box on its wall and a wave gauge
    # through it writes one process's probes_*.csv, every column within 1e-3 of its quantity's largest value
    # (measured 2.9e-5 with AVX-512, 1.4e-5 with AVX2: the probes read the pressure solve's κ, which stops at 0.01 %
    # density error, so runs whose sums are grouped differently differ at that scale). Not to 0.3 s: after the
    # splash at ~0.27 s the two runs' round-off has grown until one lands a step differently (77 steps against 76
    # in an AVX2 build), and a sample whose window holds a short step reads its solve's tolerance over Δt
    # (fluid/effects/pressure_average.h): 23 % apart at 0.3 s.
    set(probes "outputs.probes={\"plot\": false, \"pressure\": {\"points\": [{\"name\": \"p\", \"position\": [-0.6, 0.05, 0]}, {\"name\": \"wall\", \"position\": [-0.8, 0.1, 0], \"normal\": [1, 0, 0], \"size\": 0.1}]}, \"gauges\": {\"lines\": [{\"name\": \"g\", \"position\": [-0.6, 0, 0], \"height\": 0.8}]}, \"forces\": {\"regions\": [{\"name\": \"left\", \"min\": [-0.9, 0, -0.3], \"max\": [-0.75, 1, 0.3]}]}}")
    add_test(NAME cli.mpi_run_on_2_ranks_writes_the_probes_of_one COMMAND sh -c
             "d='${out}/mpi_probes'; rm -rf \"$d\"; for n in 2 1; do '${SWIRL_MPIRUN}' -np $n --oversubscribe '$<TARGET_FILE:swirl>' run '${scene}' --end-time 0.2 --set '${probes}' --out \"$d/$n\" --quiet || exit 1; done; for f in pressure gauges forces; do /usr/bin/python3 '${CMAKE_CURRENT_SOURCE_DIR}/cli/same_table.py' \"$d/2/probes_$f.csv\" \"$d/1/probes_$f.csv\" 1e-3 || exit 1; done")
    # A run guard on several ranks: the guard scene that leaks (tests/data/guards) stops both ranks at the step one
    # process stops (step 6), with exit 5 and one message naming the rank that holds the particle; frames kept.
    add_test(NAME cli.mpi_run_guard_stops_every_rank_at_one_process_step COMMAND sh -c
             "rm -rf '${out}/mpi_guard'; '${SWIRL_MPIRUN}' -np 2 --oversubscribe '$<TARGET_FILE:swirl>' run '${PROJECT_SOURCE_DIR}/tests/data/guards/blow_up_min_step.json' --out '${out}/mpi_guard' --quiet 2>'${out}/mpi_guard_err.txt'; rc=$?; cat '${out}/mpi_guard_err.txt'; [ $rc -eq 5 ] && [ $(grep -c 'error: rank [0-9]: fluid left the closed domain at step 6,' '${out}/mpi_guard_err.txt') -eq 1 ] && [ -e '${out}/mpi_guard/particles.0002.ply' ]")
    set_tests_properties(cli.mpi_run_guard_stops_every_rank_at_one_process_step cli.mpi_run_on_2_ranks_writes_the_frames_of_one
                         cli.mpi_run_on_2_ranks_writes_the_bodies_of_one cli.mpi_run_on_2_ranks_writes_vdb_preview_and_energy
                         cli.mpi_resume_on_2_ranks_continues_bit_identically cli.mpi_run_stops_on_sigint_with_a_checkpoint_per_rank
                         cli.mpi_run_on_2_ranks_writes_the_probes_of_one
                         PROPERTIES LABELS cli PROCESSORS 2 TIMEOUT 300 ENVIRONMENT "${mpi_env}")
  endif()
endif()
