splinetree_tool(splinetree main.cpp)
target_compile_definitions(splinetree PRIVATE SPLINETREE_VERSION="${PROJECT_VERSION}")
target_include_directories(splinetree PRIVATE ${PROJECT_SOURCE_DIR}/format/include)  # kFormatMajor/Minor
