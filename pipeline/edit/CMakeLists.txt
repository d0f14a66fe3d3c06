# Edit scripts (DESIGN.md §4.5): reader, selectors, operations; batch job lists.
add_library(spt_edit STATIC src/script.cpp src/select.cpp src/apply.cpp src/batch.cpp)
target_include_directories(spt_edit PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_edit PUBLIC spt_document PRIVATE spt_format spt_render spt_tree spt_augment spt_common_headers)

# Stage: the `edit` tool over the library.
splinetree_tool(splinetree-edit src/main.cpp)
target_link_libraries(splinetree-edit PRIVATE spt_edit spt_format spt_render_image spt_common_headers)
