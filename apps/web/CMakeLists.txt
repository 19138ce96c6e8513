# swingspin::web: the browser view of the rig. A read-only HTTP server
# (cpp-httplib, Debian's libcpp-httplib-dev) that serves the page under
# page/ and streams samples to it as Server-Sent Events. The page and the
# front-end libraries it uses (three.js, uPlot; npm, page/package-lock.json)
# are built into the library as byte arrays, so the program works offline
# and needs no install location.
#
# The libraries come from page/node_modules: run `npm ci --prefix
# apps/web/page` first (tools/setup does). Without them, building this
# library stops with a message that says so.
find_package(Threads REQUIRED)
# GLOBAL: the tests (tests/web) use its client too.
pkg_check_modules(CPP_HTTPLIB REQUIRED IMPORTED_TARGET GLOBAL cpp-httplib)

set(SWINGSPIN_WEB_PAGE_DIR ${CMAKE_CURRENT_SOURCE_DIR}/page)
set(SWINGSPIN_WEB_NODE_MODULES ${SWINGSPIN_WEB_PAGE_DIR}/node_modules)

# What the page is made of: URL path and file (the content type follows
# from the extension, cmake/embed_assets.cmake). The page's own
# files, then the vendored ES-module builds from node_modules (three.js's
# module build imports ./three.core.js: both are served side by side).
set(SWINGSPIN_WEB_ASSETS
  "/index.html|${SWINGSPIN_WEB_PAGE_DIR}/index.html"
  "/style.css|${SWINGSPIN_WEB_PAGE_DIR}/style.css"
  "/app.js|${SWINGSPIN_WEB_PAGE_DIR}/app.js"
  "/stream.js|${SWINGSPIN_WEB_PAGE_DIR}/stream.js"
  "/scene.js|${SWINGSPIN_WEB_PAGE_DIR}/scene.js"
  "/plots.js|${SWINGSPIN_WEB_PAGE_DIR}/plots.js"
  "/axes.js|${SWINGSPIN_WEB_PAGE_DIR}/axes.js"
  "/history.js|${SWINGSPIN_WEB_PAGE_DIR}/history.js"
  "/panel.js|${SWINGSPIN_WEB_PAGE_DIR}/panel.js"
  "/mirror.js|${SWINGSPIN_WEB_PAGE_DIR}/mirror.js"
  "/class.html|${SWINGSPIN_WEB_PAGE_DIR}/class.html"
  "/class.js|${SWINGSPIN_WEB_PAGE_DIR}/class.js"
  "/favicon.svg|${SWINGSPIN_WEB_PAGE_DIR}/favicon.svg"
  "/vendor/three/three.module.js|${SWINGSPIN_WEB_NODE_MODULES}/three/build/three.module.js"
  "/vendor/three/three.core.js|${SWINGSPIN_WEB_NODE_MODULES}/three/build/three.core.js"
  "/vendor/three/addons/controls/OrbitControls.js|${SWINGSPIN_WEB_NODE_MODULES}/three/examples/jsm/controls/OrbitControls.js"
  "/vendor/uplot/uPlot.esm.js|${SWINGSPIN_WEB_NODE_MODULES}/uplot/dist/uPlot.esm.js"
  "/vendor/uplot/uPlot.min.css|${SWINGSPIN_WEB_NODE_MODULES}/uplot/dist/uPlot.min.css"
  "/vendor/three/LICENSE|${SWINGSPIN_WEB_NODE_MODULES}/three/LICENSE"
  "/vendor/uplot/LICENSE|${SWINGSPIN_WEB_NODE_MODULES}/uplot/LICENSE")

# Rebuild when an asset changes. Files not there yet (no `npm ci`) are left
# out of the dependencies so that the generator itself runs and says what
# is missing, instead of the build tool's "no rule to make ...".
set(asset_files)
set(missing_assets)
foreach(entry IN LISTS SWINGSPIN_WEB_ASSETS)
  string(REPLACE "|" ";" parts "${entry}")
  list(GET parts 1 file)
  if(EXISTS ${file})
    list(APPEND asset_files ${file})
  else()
    list(APPEND missing_assets ${file})
  endif()
endforeach()
if(missing_assets)
  message(WARNING
    "swingspin_web: the page's libraries are not installed (missing: ${missing_assets}). "
    "Building swingspin_web will fail until you run: npm ci --prefix ${SWINGSPIN_WEB_PAGE_DIR}")
endif()
# A new lock file (or a re-run of npm ci) re-runs configure, which re-lists
# the files above.
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
  ${SWINGSPIN_WEB_PAGE_DIR}/package-lock.json)
if(EXISTS ${SWINGSPIN_WEB_NODE_MODULES}/.package-lock.json)
  set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
    ${SWINGSPIN_WEB_NODE_MODULES}/.package-lock.json)
endif()

set(generated_assets ${CMAKE_CURRENT_BINARY_DIR}/generated/web_assets.cpp)
add_custom_command(
  OUTPUT ${generated_assets}
  COMMAND ${CMAKE_COMMAND}
          "-DASSETS=${SWINGSPIN_WEB_ASSETS}"
          -DOUTPUT=${generated_assets}
          -DPAGE_DIR=${SWINGSPIN_WEB_PAGE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_assets.cmake
  DEPENDS ${asset_files}
          ${CMAKE_CURRENT_SOURCE_DIR}/cmake/embed_assets.cmake
          ${SWINGSPIN_WEB_PAGE_DIR}/package-lock.json
  COMMENT "Embedding the browser view's page and libraries"
  VERBATIM)

add_library(swingspin_web STATIC
  src/assets.cpp
  src/event_stream.cpp
  src/http_connections.cpp
  src/listen_address.cpp
  src/publisher.cpp
  src/web_view.cpp
  ${generated_assets})
add_library(swingspin::web ALIAS swingspin_web)
target_include_directories(swingspin_web PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(swingspin_web
  PUBLIC swingspin::core swingspin::json nlohmann_json::nlohmann_json
  PRIVATE PkgConfig::CPP_HTTPLIB Threads::Threads)
swingspin_target_defaults(swingspin_web)
