if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "CEDAR_BUILD_FUZZ needs clang (libFuzzer): use the 'fuzz' preset")
endif()

# cedar_fuzz(<name> <source>): one libFuzzer target per reader.
function(cedar_fuzz name source)
  add_executable(${name} ${source})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  target_link_libraries(${name} PRIVATE cedar cedar_warnings)
endfunction()

# The library is instrumented too: the fuzz preset sets -fsanitize=fuzzer-no-link,address,undefined
# for every target.
cedar_fuzz(scene_fuzz scene_fuzz.cpp)
cedar_fuzz(native_fuzz native_fuzz.cpp)
# Mesh readers (include/cedar/io/mesh_io.hpp); seeds in corpus/{stl,ply,obj}, dicts ply.dict, obj.dict.
cedar_fuzz(stl_fuzz stl_fuzz.cpp)
cedar_fuzz(ply_fuzz ply_fuzz.cpp)
cedar_fuzz(obj_fuzz obj_fuzz.cpp)
cedar_fuzz(nrrd_fuzz nrrd_fuzz.cpp)
# 3MF (issue 13) when cedar has lib3mf; seeds in corpus/threemf.
if(TARGET cedar AND LIB3MF_LIBRARY)
  cedar_fuzz(threemf_fuzz threemf_fuzz.cpp)
endif()
cedar_fuzz(metaimage_fuzz metaimage_fuzz.cpp)
