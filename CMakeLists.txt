# bhlsim: a physical simulator back end for the loader of a backhoe-loader.
cmake_minimum_required(VERSION 3.20)
project(bhlsim VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()

option(BHL_WERROR "treat warnings as errors (CI)" OFF)
option(BHL_SANITIZE "build with AddressSanitizer + UndefinedBehaviorSanitizer" OFF)
option(BHL_FUZZ "build libFuzzer targets (clang only)" OFF)
option(BHL_ASSERTS "the assert tier for programmer misuse also in release builds (src/common/bhl_assert.h)" OFF)

# determinism: no FMA contraction, no fast-math, on every target
add_compile_options(-Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes
                    -Wno-unused-parameter -Wno-format-truncation -ffp-contract=off -fno-fast-math)
add_compile_definitions(_GNU_SOURCE)
if(BHL_WERROR)
  add_compile_options(-Werror)
endif()
if(BHL_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=all)
  add_link_options(-fsanitize=address,undefined)
endif()
# the assert tier (misuse of the library: src/common/bhl_assert.h) is on without NDEBUG, and in
# sanitizer builds, where the test suite runs with it
if(BHL_SANITIZE OR BHL_ASSERTS)
  add_compile_definitions(BHL_ASSERTS)
endif()

# dependencies: Debian 12 packages (tools/packages.txt); each one is used by one file of ours
find_package(PkgConfig REQUIRED)
pkg_check_modules(CJSON REQUIRED IMPORTED_TARGET libcjson)
pkg_check_modules(ODE REQUIRED IMPORTED_TARGET ode)
pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
pkg_check_modules(ASSIMP REQUIRED IMPORTED_TARGET assimp)
pkg_check_modules(PNG REQUIRED IMPORTED_TARGET libpng)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
pkg_check_modules(NETTLE REQUIRED IMPORTED_TARGET nettle)
pkg_check_modules(FREETYPE REQUIRED IMPORTED_TARGET freetype2)
pkg_check_modules(EVDEV REQUIRED IMPORTED_TARGET libevdev)
find_path(SUNDIALS_INCLUDE_DIR cvodes/cvodes.h REQUIRED)
foreach(lib cvodes nvecserial sunmatrixdense sunlinsoldense)
  find_library(SUNDIALS_${lib} sundials_${lib} REQUIRED)
  list(APPEND SUNDIALS_LIBRARIES ${SUNDIALS_${lib}})
endforeach()
add_library(SUNDIALS::cvodes INTERFACE IMPORTED)
set_target_properties(SUNDIALS::cvodes PROPERTIES INTERFACE_INCLUDE_DIRECTORIES
                      ${SUNDIALS_INCLUDE_DIR} INTERFACE_LINK_LIBRARIES "${SUNDIALS_LIBRARIES}")
find_package(Threads REQUIRED)

# the library: one static library per layer (tools/layers.txt, cmake/layers.cmake), each
# linked PRIVATE to the layers it uses and to the Debian libraries it wraps, nothing else
include(cmake/layers.cmake)
bhl_layers_read()
add_subdirectory(src/common)
add_subdirectory(src/hydraulics)
add_subdirectory(src/physics)
add_subdirectory(src/sim)
add_subdirectory(src/render)
add_subdirectory(src/session)
add_subdirectory(src/net)
add_subdirectory(src/app)

# bhl: the whole library, for the tests and the tools (which may also use private headers)
add_library(bhl INTERFACE)
target_include_directories(bhl INTERFACE ${PROJECT_SOURCE_DIR}/include ${PROJECT_SOURCE_DIR}/src)
foreach(l ${BHL_LAYERS})
  if(TARGET bhl_${l})
    target_link_libraries(bhl INTERFACE bhl_${l})
    list(APPEND BHL_LAYER_TARGETS bhl_${l})
  endif()
endforeach()
add_subdirectory(tools)

enable_testing()
add_subdirectory(tests)
