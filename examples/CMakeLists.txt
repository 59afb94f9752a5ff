add_executable(tour tour.cpp)
target_link_libraries(tour PRIVATE cedar cedar_warnings)
target_compile_definitions(tour PRIVATE CEDAR_EXAMPLES_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
if(CEDAR_BUILD_TESTS)
  add_test(NAME examples.tour COMMAND tour)
  set_tests_properties(examples.tour PROPERTIES LABELS unit)
endif()
if(CEDAR_BUILD_TESTS)
  # examples/mesh_pictures.sh, headless (DISPLAY unset: under xvfb-run), into the build tree; each
  # picture must be a PNG. Skipped (77) only when f3d or xvfb-run is absent.
  add_test(NAME examples.mesh_pictures
           COMMAND sh -c [=[
             command -v f3d >/dev/null && command -v xvfb-run >/dev/null ||
               { echo "SKIP: f3d or xvfb-run is absent (Debian packages f3d, xvfb, xauth)"; exit 77; }
             unset DISPLAY
             rm -rf "$3" && "$1" "$2" "$3" || exit 1
             for f in "$3/mesh_bracket_cdr.png" "$3/mesh_bracket_bir.png"; do
               printf '\211PNG\r\n\032\n' | cmp -s -n 8 - "$f" || { echo "not a PNG: $f"; exit 1; }
             done]=]
           mesh_pictures ${CMAKE_CURRENT_SOURCE_DIR}/mesh_pictures.sh $<TARGET_FILE:cedar_cli>
           ${CMAKE_CURRENT_BINARY_DIR}/mesh_pictures)
  set_tests_properties(examples.mesh_pictures PROPERTIES LABELS "unit;release_only" SKIP_RETURN_CODE 77)
endif()

# ---- README "The library" (examples/readme_pipeline.cpp) and the consumer project -------------
add_executable(readme_pipeline readme_pipeline.cpp)
target_link_libraries(readme_pipeline PRIVATE cedar cedar_warnings)
if(CEDAR_BUILD_TESTS)
  add_test(NAME examples.readme_pipeline
           COMMAND sh -c [=["$1" "$2" "$3" && test -s "$3"]=] readme_pipeline
                   $<TARGET_FILE:readme_pipeline> ${CMAKE_CURRENT_SOURCE_DIR}/bracket.json
                   ${CMAKE_CURRENT_BINARY_DIR}/readme_pipeline.stl)
  # README.md's C++ snippet must be the lines between "README begin" and "README end" of
  # readme_pipeline.cpp (indentation aside), so that the README shows the program that runs.
  add_test(NAME examples.readme_snippet
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/readme_snippet_check.py
                   ${PROJECT_SOURCE_DIR}/README.md ${CMAKE_CURRENT_SOURCE_DIR}/readme_pipeline.cpp)
  set_tests_properties(examples.readme_pipeline examples.readme_snippet PROPERTIES LABELS unit)
  # find_package(cedar) from a temporary install prefix (examples/consumer/), release builds only
  # (a sanitised static library cannot be linked by the consumer's plain build).
  if(CMAKE_BUILD_TYPE STREQUAL "Release" AND NOT CEDAR_SANITIZE AND TARGET cedar_cli)
    add_test(NAME examples.consumer
             COMMAND ${CMAKE_COMMAND} -DBUILD_DIR=${PROJECT_BINARY_DIR}
                     -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
                     -DWORK_DIR=${CMAKE_CURRENT_BINARY_DIR}/consumer
                     -DGENERATOR=${CMAKE_GENERATOR}
                     -P ${CMAKE_CURRENT_SOURCE_DIR}/consumer/run_consumer_test.cmake)
    set_tests_properties(examples.consumer PROPERTIES LABELS consumer TIMEOUT 900)
  endif()
endif()
