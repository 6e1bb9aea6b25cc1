find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/**/NAME_test.cpp is one GoogleTest executable; tests read examples/ and tests/data/
# through PENUMBRA_SOURCE_DIR and run the built command line through PENUMBRA_CLI.
file(GLOB_RECURSE PENUMBRA_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(test_source ${PENUMBRA_TEST_SOURCES})
  get_filename_component(test_name ${test_source} NAME_WE)
  add_executable(${test_name} ${test_source})
  target_link_libraries(${test_name} PRIVATE penumbra_batch GTest::gtest_main OpenImageIO::OpenImageIO)
  target_compile_definitions(${test_name} PRIVATE
    PENUMBRA_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
    PENUMBRA_CLI="$<TARGET_FILE:penumbra>")
  add_dependencies(${test_name} penumbra)
  gtest_discover_tests(${test_name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endforeach()

# Every tests/**/NAME_test.py runs with Debian's python3 (numpy, matplotlib, OpenImageIO) and exits
# non-zero on failure; it finds the command line and the sources through the environment.
file(GLOB_RECURSE PENUMBRA_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.py)
foreach(test_script ${PENUMBRA_PY_TESTS})
  get_filename_component(test_name ${test_script} NAME_WE)
  add_test(NAME ${test_name} COMMAND /usr/bin/python3 ${test_script})
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 900 ENVIRONMENT
    "PENUMBRA_CLI=$<TARGET_FILE:penumbra>;PENUMBRA_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
endforeach()

# Tests whose subject is another program (Blender, POV-Ray) or the accuracy of the numbers run their bakes
# through code the rest of the suite runs too: scripts/sanitize.sh leaves them out (ctest -LE
# unsanitized) and sanitizes one bake with every output instead.
set_tests_properties(outputs_integration_test pov_precision_test cornell_faces_test cornell_direct_test m4_floor_test tessellation_test
                     weighted_links_test cube_output_test
                     PROPERTIES LABELS unsanitized)

# --- Reference path tracer (tests/reference/) -----------------------------------------------------
# Its tests, path_tracer_test and cornell_reference_test, are registered by the *_test.py glob above;
# the label runs them alone: ctest -L reference.
set_tests_properties(path_tracer_test cornell_reference_test PROPERTIES LABELS "reference;unsanitized")
# --- end of the reference path tracer ------------------------------------------------------------

# --- Installation (tests/install/) ---------------------------------------------------------------
# `cmake --install` of this build into a temporary prefix, then the installed penumbra's study.
add_test(NAME installed_study_test COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/install/installed_study.py)
set_tests_properties(installed_study_test PROPERTIES TIMEOUT 900 ENVIRONMENT
  "PENUMBRA_CMAKE=${CMAKE_COMMAND};PENUMBRA_BUILD_DIR=${PROJECT_BINARY_DIR};PENUMBRA_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# --- end of installation -------------------------------------------------------------------------

# --- Blender add-on (blender_addon/, tests/blender/) ---------------------------------------------
# addon_core_test (the bpy-free core) is registered by the *_test.py glob above. The zip is built
# once (a fixture); every tests/blender/NAME_blender.py then runs in Blender with the add-on
# installed from that zip into a scratch user folder of its own. A missing Blender, POV-Ray or
# xvfb-run fails the tests. All of them: ctest -L blender.
find_program(PENUMBRA_BLENDER blender)
find_program(PENUMBRA_POVRAY povray)
if(NOT PENUMBRA_BLENDER)
  set(PENUMBRA_BLENDER blender)
endif()
if(NOT PENUMBRA_POVRAY)
  set(PENUMBRA_POVRAY povray)
endif()
set(PENUMBRA_ADDON_ZIP ${PROJECT_BINARY_DIR}/blender/penumbra-blender-addon.zip)
add_test(NAME blender_addon_zip COMMAND sh ${PROJECT_SOURCE_DIR}/scripts/build_addon.sh ${PENUMBRA_ADDON_ZIP})
set_tests_properties(blender_addon_zip PROPERTIES FIXTURES_SETUP blender_addon LABELS "blender;unsanitized")
file(GLOB PENUMBRA_BLENDER_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/blender/*_blender.py)
foreach(test_script ${PENUMBRA_BLENDER_TESTS})
  get_filename_component(test_name ${test_script} NAME_WE)
  set(user_folder ${PROJECT_BINARY_DIR}/blender/${test_name})
  add_test(NAME ${test_name} COMMAND ${PENUMBRA_BLENDER} -b --factory-startup -noaudio --python ${test_script}
           -- --addon ${PENUMBRA_ADDON_ZIP} --penumbra $<TARGET_FILE:penumbra> --povray ${PENUMBRA_POVRAY})
  set_tests_properties(${test_name} PROPERTIES TIMEOUT 900 FIXTURES_REQUIRED blender_addon LABELS "blender;unsanitized"
    ENVIRONMENT "BLENDER_USER_SCRIPTS=${user_folder}/scripts;BLENDER_USER_CONFIG=${user_folder}/config")
endforeach()
# The modal bake needs a window: Blender runs on a virtual display (Debian's xvfb).
find_program(PENUMBRA_XVFB_RUN xvfb-run)
if(NOT PENUMBRA_XVFB_RUN)
  set(PENUMBRA_XVFB_RUN xvfb-run)
endif()
add_test(NAME modal_bake_window COMMAND ${PENUMBRA_XVFB_RUN} -a ${PENUMBRA_BLENDER} --factory-startup -noaudio
         --enable-event-simulate --python ${CMAKE_CURRENT_SOURCE_DIR}/blender/modal_bake_window.py
         -- --addon ${PENUMBRA_ADDON_ZIP} --penumbra $<TARGET_FILE:penumbra>)
set_tests_properties(modal_bake_window PROPERTIES TIMEOUT 900 FIXTURES_REQUIRED blender_addon LABELS "blender;unsanitized"
  ENVIRONMENT "BLENDER_USER_SCRIPTS=${PROJECT_BINARY_DIR}/blender/modal_bake_window/scripts;BLENDER_USER_CONFIG=${PROJECT_BINARY_DIR}/blender/modal_bake_window/config")
set_tests_properties(addon_core_test PROPERTIES LABELS "blender;unsanitized")
# --- end of the Blender add-on -------------------------------------------------------------------
