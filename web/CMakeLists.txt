# The report's 3D viewer: web/viewer.js with three.js (GLTFLoader, OrbitControls) bundled by
# esbuild into one classic script, <build>/viewer/t2s-viewer.js, which `stylize` copies into its
# output folder (style/job/report_viewer.c; T2S_VIEWER_DIR overrides where it is looked for).
# tools/bootstrap.sh installs the pinned npm packages into build/node; without them the
# bundle is not built and reports say the 3D view is not available.
set(T2S_VIEWER_DIR ${CMAKE_BINARY_DIR}/viewer)
set(T2S_NODE_MODULES "" CACHE PATH "node_modules with three and esbuild (default: <build>/node, else <source>/build/node)")
if(NOT T2S_NODE_MODULES)
  foreach(cand ${CMAKE_BINARY_DIR}/node/node_modules ${CMAKE_SOURCE_DIR}/build/node/node_modules)
    if(EXISTS ${cand}/three/package.json AND EXISTS ${cand}/.bin/esbuild)
      set(T2S_NODE_MODULES ${cand})
      break()
    endif()
  endforeach()
endif()
find_program(T2S_NODE node)
if(T2S_NODE_MODULES AND T2S_NODE AND EXISTS ${T2S_NODE_MODULES}/three/package.json AND EXISTS ${T2S_NODE_MODULES}/.bin/esbuild)
  file(READ ${T2S_NODE_MODULES}/three/package.json three_pkg)
  string(JSON three_version GET "${three_pkg}" version)
  message(STATUS "3D viewer: three ${three_version} from ${T2S_NODE_MODULES}")
  add_custom_command(
    OUTPUT ${T2S_VIEWER_DIR}/t2s-viewer.js
    COMMAND ${CMAKE_COMMAND} -E env NODE_PATH=${T2S_NODE_MODULES}
            ${T2S_NODE_MODULES}/.bin/esbuild ${CMAKE_CURRENT_SOURCE_DIR}/viewer.js --bundle --format=iife --minify
            --target=es2020 --log-level=warning --outfile=${T2S_VIEWER_DIR}/t2s-viewer.js
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/viewer.js ${T2S_NODE_MODULES}/three/package.json
    COMMENT "Bundling the report's 3D viewer (three ${three_version}, esbuild)"
    VERBATIM)
  add_custom_target(t2s_viewer ALL DEPENDS ${T2S_VIEWER_DIR}/t2s-viewer.js)
else()
  message(STATUS "3D viewer: three.js / esbuild not found (tools/bootstrap.sh installs them): reports show stills only")
endif()
# Where the tool looks for the bundle when T2S_VIEWER_DIR is not set (a relocatable build,
# T2S_BUNDLE: share/text2scene/viewer beside its executable's folder, where tools/bundle.sh puts it).
if(NOT T2S_BUNDLE)
  set_property(SOURCE ${CMAKE_SOURCE_DIR}/src/style/job/report_viewer.c TARGET_DIRECTORY t2s_style APPEND PROPERTY
               COMPILE_DEFINITIONS T2S_VIEWER_BUILD_DIR="${T2S_VIEWER_DIR}")
endif()
