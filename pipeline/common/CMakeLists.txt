# Header-only pieces shared by the stages (B-spline basis, deterministic parallel loops).
add_library(spt_common_headers INTERFACE)
target_include_directories(spt_common_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_common_headers INTERFACE Threads::Threads)
