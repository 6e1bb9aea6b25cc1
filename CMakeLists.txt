cmake_minimum_required(VERSION 3.20)
project(penumbra VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(PENUMBRA_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(PENUMBRA_FUZZ "Build the libFuzzer target (needs clang)" OFF)

add_compile_options(-Wall -Wextra -Wpedantic)
if(PENUMBRA_FUZZ)
  # Coverage for libFuzzer in every library; only the fuzzer target links the fuzzer's main.
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(PENUMBRA_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(embree 3.13 REQUIRED)
find_package(OpenEXR REQUIRED)
find_package(OpenImageIO REQUIRED)
find_package(tinyobjloader REQUIRED)
find_package(glm REQUIRED)
find_package(TBB REQUIRED)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json REQUIRED)
find_package(fmt REQUIRED)

# solver/: scene -> effect plan -> hierarchy and links -> solution. Knows nothing of outputs.
file(GLOB_RECURSE PENUMBRA_SOLVER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/solver/*.cpp)
add_library(penumbra_solver ${PENUMBRA_SOLVER_SOURCES})
target_include_directories(penumbra_solver PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(penumbra_solver PUBLIC glm::glm fmt::fmt PRIVATE embree TBB::tbb tinyobjloader::tinyobjloader)

# exporters/: read a Solution, write files renderers import.
file(GLOB_RECURSE PENUMBRA_EXPORTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/exporters/*.cpp)
add_library(penumbra_exporters ${PENUMBRA_EXPORTER_SOURCES})
target_link_libraries(penumbra_exporters PUBLIC penumbra_solver nlohmann_json::nlohmann_json
                      PRIVATE OpenEXR::OpenEXR TBB::tbb)

# study/: accuracy against time: reference solutions, error on a grid, the Cycles peer.
file(GLOB PENUMBRA_STUDY_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/study/*.cpp)
add_library(penumbra_study ${PENUMBRA_STUDY_SOURCES})
target_link_libraries(penumbra_study PUBLIC penumbra_exporters)

# batch/: many scenes from a manifest, each baked by a child process, resumable and sharded.
file(GLOB PENUMBRA_BATCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/batch/*.cpp)
add_library(penumbra_batch ${PENUMBRA_BATCH_SOURCES})
target_link_libraries(penumbra_batch PUBLIC penumbra_study nlohmann_json::nlohmann_json)

# plugin/: the penumbra command line and its progress protocol.
file(GLOB PENUMBRA_CLI_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/plugin/*.cpp)
add_executable(penumbra ${PENUMBRA_CLI_SOURCES})
target_link_libraries(penumbra PRIVATE penumbra_batch CLI11::CLI11 TBB::tbb)
# The installed penumbra finds its data (share/penumbra/study, blender_addon, batch) relative to
# itself; the build tree's, in the sources.
include(GNUInstallDirs)
set(PENUMBRA_DATA_INSTALL_DIR ${CMAKE_INSTALL_DATADIR}/penumbra)
file(RELATIVE_PATH PENUMBRA_DATA_FROM_BIN ${CMAKE_INSTALL_FULL_BINDIR} ${CMAKE_INSTALL_PREFIX}/${PENUMBRA_DATA_INSTALL_DIR})
target_compile_definitions(penumbra PRIVATE PENUMBRA_VERSION="${PROJECT_VERSION}"
                           PENUMBRA_DATA_FROM_BIN="${PENUMBRA_DATA_FROM_BIN}"
                           PENUMBRA_BUILD_DIR="$<TARGET_FILE_DIR:penumbra>"
                           PENUMBRA_SOURCE_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# `cmake --install BUILD --prefix P`: P/bin/penumbra, P/share/penumbra/study/*.py, the batch's
# Blender script in P/share/penumbra/batch and, where the sources have it, the Blender add-on in
# P/share/penumbra/blender_addon.
install(TARGETS penumbra RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
file(GLOB PENUMBRA_STUDY_SCRIPTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/study/*.py)
install(FILES ${PENUMBRA_STUDY_SCRIPTS} DESTINATION ${PENUMBRA_DATA_INSTALL_DIR}/study)
install(FILES batch/blender_bake.py DESTINATION ${PENUMBRA_DATA_INSTALL_DIR}/batch)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/blender_addon)
  install(DIRECTORY blender_addon/ DESTINATION ${CMAKE_INSTALL_DATADIR}/penumbra/blender_addon
          PATTERN "__pycache__" EXCLUDE)
endif()

if(PENUMBRA_FUZZ)
  add_executable(scene_fuzzer tests/fuzz/scene_fuzzer.cpp)
  target_link_options(scene_fuzzer PRIVATE -fsanitize=fuzzer)
  target_link_libraries(scene_fuzzer PRIVATE penumbra_solver)
endif()

if(PROJECT_IS_TOP_LEVEL AND NOT PENUMBRA_FUZZ)
  include(CTest)
  if(BUILD_TESTING)
    add_subdirectory(tests)
  endif()
endif()
