add_library(cedar
  interval.cpp
  shape.cpp
  scene.cpp
  tape.cpp
)
add_library(cedar::cedar ALIAS cedar)
target_include_directories(cedar PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/include>
  $<BUILD_INTERFACE:${PROJECT_BINARY_DIR}/generated>)
target_link_libraries(cedar PUBLIC nlohmann_json::nlohmann_json PRIVATE cedar_warnings cedar_fp)
