# The layers' include rule, run by ctest (layers.includes_point_down): every #include "layer/..." of a source
# file must name its own layer or one below it.
#   fluid -> (nothing of ours) ; coupling -> fluid ; distributed -> fluid ; app/scene -> coupling, fluid ;
#   app/output -> app/scene ; app/render -> app/output, app/scene (the plugin: nothing but tests includes it) ;
#   app/run -> app/output, app/scene, distributed ; app/analysis -> app/run, app/output, app/scene ;
#   app/exit_codes.h is a leaf any app file may name; app/main.cpp may name everything ;
#   python (the `import swirl` module) -> every layer above; nothing includes python/.
# Usage: cmake -DSOURCE_DIR=<repo> -P check_layers.cmake
set(below_fluid        "fluid")
set(below_coupling     "fluid;coupling")
set(below_distributed  "fluid;distributed")
set(below_app_scene    "fluid;coupling;app/scene")
set(below_app_output   "fluid;coupling;app/scene;app/output")
set(below_app_render   "fluid;coupling;app/scene;app/output;app/render")
set(below_app_run      "fluid;coupling;distributed;app/scene;app/output;app/run")
set(below_app_analysis "fluid;coupling;distributed;app/scene;app/output;app/run;app/analysis")
set(below_python       "fluid;coupling;distributed;app/scene;app/output;app/run;app/analysis;python")

set(violations "")
foreach(layer fluid coupling distributed app/scene app/output app/render app/run app/analysis python)
  string(REPLACE "/" "_" key "${layer}")
  set(allowed ${below_${key}})
  file(GLOB_RECURSE sources "${SOURCE_DIR}/${layer}/*.h" "${SOURCE_DIR}/${layer}/*.cpp")
  foreach(src ${sources})
    file(STRINGS "${src}" includes REGEX "^#include \"")
    foreach(line ${includes})
      string(REGEX REPLACE "^#include \"([^\"]+)\".*" "\\1" target "${line}")
      if(target STREQUAL "app/exit_codes.h" AND layer MATCHES "^app/")
        continue()
      endif()
      # The layer the include names: app/<sub> for app, else the top folder.
      if(target MATCHES "^app/([a-z_]+)/")
        set(to "app/${CMAKE_MATCH_1}")
      elseif(target MATCHES "^([a-z_]+)/")
        set(to "${CMAKE_MATCH_1}")
      else()
        continue()  # a library's header or a path relative to the file
      endif()
      if(NOT to MATCHES "^(fluid|coupling|distributed|python|app/.*)$")
        continue()  # e.g. "nlohmann/json.hpp"
      endif()
      list(FIND allowed "${to}" found)
      if(found EQUAL -1)
        file(RELATIVE_PATH rel "${SOURCE_DIR}" "${src}")
        list(APPEND violations "${rel} (${layer}) includes ${target} (${to})")
      endif()
    endforeach()
  endforeach()
endforeach()

if(violations)
  list(JOIN violations "\n  " text)
  message(FATAL_ERROR "includes that point up or across a layer:\n  ${text}")
endif()
message(STATUS "every include points down a layer")
