# The render plugin (libswirl_render.so, app/output/frame_exporter.h) is loaded only by runs that ask for VDB files
# or previews, and a run that needs it and cannot load it stops before its first step with the paths it tried:
#   cmake -DSWIRL=<binary> -DPLUGIN=<libswirl_render.so> -DREADELF=<readelf> -DSCENES=<assets/scenes> -DWORK=<scratch dir>
#         -P render_plugin.cmake
# 1. swirl does not link OpenVDB (readelf -d lists no libopenvdb).
# 2. A scene without outputs.vdb / outputs.preview runs to the end with SWIRL_RENDER_PLUGIN naming a file that does
#    not exist: had the run tried to load the plugin, it would have failed.
# 3. A scene with outputs.vdb and the same setting exits 2 (bad input: nothing simulated), names the path and
#    leaves no output directory; so does a file that is not a shared library, and `swirl check` of that scene
#    fails the same way (exit 2).
# 4. SWIRL_RENDER_PLUGIN naming the plugin from somewhere else is the one `swirl check` reports loading.
foreach(v SWIRL PLUGIN READELF SCENES WORK)
  if(NOT DEFINED ${v})
    message(FATAL_ERROR "render_plugin.cmake: -D${v}=... is required")
  endif()
endforeach()
set(failures "")

# Runs swirl with SWIRL_RENDER_PLUGIN=<plugin> and the given arguments; its exit code and stderr land in rc and err.
function(swirl_with_plugin plugin)
  execute_process(COMMAND ${CMAKE_COMMAND} -E env "SWIRL_RENDER_PLUGIN=${plugin}" "${SWIRL}" ${ARGN}
                  RESULT_VARIABLE code OUTPUT_QUIET ERROR_VARIABLE stderr)
  set(rc "${code}" PARENT_SCOPE)
  set(err "${stderr}" PARENT_SCOPE)
endfunction()

execute_process(COMMAND "${READELF}" -d "${SWIRL}" OUTPUT_VARIABLE dynamic RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  list(APPEND failures "readelf -d ${SWIRL}: exit ${rc}")
elseif(dynamic MATCHES "libopenvdb")
  list(APPEND failures "swirl links libopenvdb directly (readelf -d): every run would map it")
endif()

file(REMOVE_RECURSE "${WORK}")
file(MAKE_DIRECTORY "${WORK}")
set(missing "${WORK}/no_such_dir/libswirl_render.so")
swirl_with_plugin("${missing}" run "${SCENES}/hydrostatic_2d.json" --end-time 0.01 --out "${WORK}/plain" --quiet)
if(NOT rc EQUAL 0)
  list(APPEND failures "a run without VDB or preview outputs needed the plugin: exit ${rc}: ${err}")
endif()

file(WRITE "${WORK}/not_a_library.so" "not an ELF file\n")
foreach(plugin "${missing}" "${WORK}/not_a_library.so")
  swirl_with_plugin("${plugin}" run "${SCENES}/dam_break_3d.json" --end-time 0 --set simulation.particle_radius=0.02
                    --out "${WORK}/vdb" --quiet)
  if(NOT rc EQUAL 2)
    list(APPEND failures "outputs.vdb with plugin ${plugin}: exit ${rc}, expected 2 (bad input)")
  endif()
  string(FIND "${err}" "render plugin" said_what)
  string(FIND "${err}" "${plugin}" said_where)
  if(said_what EQUAL -1 OR said_where EQUAL -1)
    list(APPEND failures "outputs.vdb with plugin ${plugin}: the message does not name both the plugin and the path: ${err}")
  endif()
  if(EXISTS "${WORK}/vdb")
    list(APPEND failures "outputs.vdb with plugin ${plugin}: the failed run created its output directory")
  endif()
  swirl_with_plugin("${plugin}" check "${SCENES}/dam_break_3d.json")
  string(FIND "${err}" "${plugin}" said_where)
  if(NOT rc EQUAL 2 OR said_where EQUAL -1)
    list(APPEND failures "swirl check with plugin ${plugin}: exit ${rc}, expected 2 naming the path: ${err}")
  endif()
endforeach()

file(MAKE_DIRECTORY "${WORK}/elsewhere")
file(COPY "${PLUGIN}" DESTINATION "${WORK}/elsewhere")
swirl_with_plugin("${WORK}/elsewhere/libswirl_render.so" check "${SCENES}/dam_break_3d.json")
string(FIND "${err}" "outputs by ${WORK}/elsewhere/libswirl_render.so" said_which)
if(NOT rc EQUAL 0 OR said_which EQUAL -1)
  list(APPEND failures "swirl check with the plugin copied elsewhere: exit ${rc}, expected 0 naming that copy: ${err}")
endif()

if(failures)
  list(JOIN failures "\n  " text)
  message(FATAL_ERROR "render plugin:\n  ${text}")
endif()
message(STATUS "the render plugin is loaded only when asked for, and a missing one is reported")
