# Header-only pieces shared by the stages (B-spline basis, deterministic parallel loops), and
# the tool contract of cli.hpp (run_tool: CLI11's parser, compiled once for every tool).
add_library(spt_common_headers INTERFACE)
target_include_directories(spt_common_headers INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_common_headers INTERFACE Threads::Threads)
target_link_libraries(spt_common_headers INTERFACE spt_document CLI11::CLI11)
target_compile_definitions(spt_common_headers INTERFACE SPLINETREE_VERSION="${PROJECT_VERSION}")

add_library(spt_cli STATIC src/cli.cpp)
target_include_directories(spt_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_cli PUBLIC spt_document CLI11::CLI11)
target_compile_definitions(spt_cli PRIVATE SPLINETREE_VERSION="${PROJECT_VERSION}")
target_include_directories(spt_cli PRIVATE ${PROJECT_SOURCE_DIR}/format/include)  # kFormatMajor/Minor
target_link_libraries(spt_common_headers INTERFACE spt_cli)

# Image I/O (all formats OpenImageIO reads in, PNG/TIFF/PNM/EXR out) and the colour model.
# OpenImageIO itself lives in a module loaded on the first image read or write
# (src/image_backend.hpp says why), in lib/splinetree beside bin in the build tree and the install.
add_library(spt_image_oiio MODULE src/image_oiio.cpp)
target_include_directories(spt_image_oiio PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_image_oiio PRIVATE spt_document OpenImageIO::OpenImageIO)
set_target_properties(spt_image_oiio PROPERTIES PREFIX "lib" LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib/splinetree)
install(TARGETS spt_image_oiio LIBRARY DESTINATION lib/splinetree)  # where the tools look: bin/../lib/splinetree

add_library(spt_image STATIC src/image_io.cpp)
target_include_directories(spt_image PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(spt_image PUBLIC spt_document PRIVATE PkgConfig::XXHASH ${CMAKE_DL_LIBS})
add_dependencies(spt_image spt_image_oiio)
