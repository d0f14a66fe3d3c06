# Per-node skeleton library (the stage executable is built elsewhere on top of it).
add_library(spt_skeleton STATIC src/skeleton.cpp)
target_include_directories(spt_skeleton PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_skeleton PUBLIC spt_document)
