add_library(spt_inspect STATIC src/inspect.cpp)
target_include_directories(spt_inspect PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_inspect PUBLIC spt_format spt_document)

splinetree_tool(splinetree-inspect main.cpp)
target_link_libraries(splinetree-inspect PRIVATE spt_inspect spt_common_headers)
