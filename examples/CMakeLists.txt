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
  set_tests_properties(examples.mesh_pictures PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
endif()
