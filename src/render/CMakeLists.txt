# src/render: sources of the bhl library
target_sources(bhl PRIVATE mesh_import.c)
# scene (GL-free), GL back end (OSMesa), HUD (FreeType), PNG (libpng), video (ffmpeg)
target_sources(bhl PRIVATE scene.c gl_module.c hud.c image_png.c video.c render.c)

# the GL back end is a module loaded on first use (gl.h, gl_module.c): only what renders maps
# OSMesa and Mesa's LLVM.  Built beside bhlsim; every symbol hidden but bhl_gl_module_api.
add_library(bhl_gl MODULE gl_osmesa.c scene.c)
target_compile_definitions(bhl_gl PRIVATE BHL_GL_MODULE)
target_include_directories(bhl_gl PRIVATE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(bhl_gl PRIVATE PkgConfig::OSMESA m)
set_target_properties(bhl_gl PROPERTIES PREFIX "" OUTPUT_NAME bhlsim-gl
                      LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}
                      C_VISIBILITY_PRESET hidden)
target_link_options(bhl_gl PRIVATE -Wl,-Bsymbolic -Wl,--no-undefined)
target_compile_definitions(bhl PRIVATE BHL_GL_MODULE_BUILD_PATH="${CMAKE_BINARY_DIR}/bhlsim-gl.so")
add_dependencies(bhl bhl_gl)
