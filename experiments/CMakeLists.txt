# SPEC §8: the accuracy study of the seed's chapter 10, run by `cedar experiment accuracy`.
# A static library of the CLI; the OpenVDB rows are compiled in when OpenVDB is found.
set(CEDAR_EXPERIMENT_SOURCES accuracy_metrics.cpp accuracy_study.cpp accuracy_report.cpp)
if(CEDAR_HAVE_OPENVDB)
  list(APPEND CEDAR_EXPERIMENT_SOURCES openvdb_ball.cpp)
else()
  list(APPEND CEDAR_EXPERIMENT_SOURCES openvdb_ball_absent.cpp)
endif()
add_library(cedar_experiments STATIC ${CEDAR_EXPERIMENT_SOURCES})
target_include_directories(cedar_experiments PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}
                           PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(cedar_experiments PUBLIC cedar PRIVATE nlohmann_json::nlohmann_json
                      cedar_warnings)
# With OpenVDB, openvdb_ball.cpp calls the OpenVDB plugin (src/io/vdb_plugin_abi.h), which holds
# the rows' OpenVDB code (openvdb_ball_plugin.cpp, built in src/CMakeLists.txt without cedar_fp):
# the CLI links no OpenVDB.
