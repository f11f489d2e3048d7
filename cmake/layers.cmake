# cmake/layers.cmake: the layers of tools/layers.txt as targets.
#
# bhl_layers_read() reads the table.  For each layer it stages an include directory,
# BUILD/layers/LAYER/, that holds links to exactly what the layer may include: the public
# headers of itself and of the layers it uses (bhl/NAME.h) and their source directories
# (common/, sim/, ...: their private headers).  A layer is compiled with that directory only,
# so an #include of a layer it does not use fails to build ("No such file or directory").
#
# bhl_layer(LAYER SOURCES...) makes the static library bhl_LAYER, compiled with its staged
# include directory and linked PRIVATE to bhl_X for every layer X it uses.

set(BHL_LAYER_TABLE ${PROJECT_SOURCE_DIR}/tools/layers.txt)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${BHL_LAYER_TABLE})

function(bhl_layers_read)
  file(STRINGS ${BHL_LAYER_TABLE} lines REGEX "^layer ")
  set(names "")
  foreach(line ${lines})
    string(REGEX MATCHALL "[^ \t]+" f "${line}")
    list(LENGTH f n)
    if(NOT n EQUAL 5)
      message(FATAL_ERROR "tools/layers.txt: \"${line}\": want layer NAME DIR USES HEADERS")
    endif()
    list(GET f 1 name)
    list(GET f 2 dir)
    list(GET f 3 uses)
    list(GET f 4 headers)
    foreach(v uses headers)
      if(${v} STREQUAL "-")
        set(${v} "")
      else()
        string(REPLACE "," ";" ${v} "${${v}}")
      endif()
    endforeach()
    # a layer uses only layers above it in the table: the table itself has no cycle
    foreach(u ${uses})
      if(NOT u IN_LIST names)
        message(FATAL_ERROR "tools/layers.txt: ${name} uses ${u}, which is not a layer below it")
      endif()
    endforeach()
    list(APPEND names ${name})
    set(BHL_LAYER_DIR_${name} ${dir} PARENT_SCOPE)
    set(BHL_LAYER_USES_${name} ${uses} PARENT_SCOPE)
    set(BHL_LAYER_HEADERS_${name} ${headers} PARENT_SCOPE)
    set(dir_${name} ${dir})
    set(headers_${name} ${headers})
    # the staged include directory: own and used layers' headers and directories
    set(stage ${PROJECT_BINARY_DIR}/layers/${name})
    file(REMOVE_RECURSE ${stage})
    file(MAKE_DIRECTORY ${stage}/bhl)
    foreach(l ${name} ${uses})
      foreach(h ${headers_${l}})
        if(NOT EXISTS ${PROJECT_SOURCE_DIR}/include/bhl/${h})
          message(FATAL_ERROR "tools/layers.txt: ${l}: no include/bhl/${h}")
        endif()
        file(CREATE_LINK ${PROJECT_SOURCE_DIR}/include/bhl/${h} ${stage}/bhl/${h} SYMBOLIC)
      endforeach()
      get_filename_component(leaf ${dir_${l}} NAME)
      file(CREATE_LINK ${PROJECT_SOURCE_DIR}/${dir_${l}} ${stage}/${leaf} SYMBOLIC)
    endforeach()
    set(BHL_LAYER_STAGE_${name} ${stage} PARENT_SCOPE)
  endforeach()
  # every public header belongs to exactly one layer
  file(GLOB all RELATIVE ${PROJECT_SOURCE_DIR}/include/bhl ${PROJECT_SOURCE_DIR}/include/bhl/*.h)
  foreach(h ${all})
    set(owner "")
    foreach(l ${names})
      if(h IN_LIST headers_${l})
        list(APPEND owner ${l})
      endif()
    endforeach()
    list(LENGTH owner k)
    if(NOT k EQUAL 1)
      message(FATAL_ERROR "tools/layers.txt: include/bhl/${h} belongs to ${k} layers (want 1)")
    endif()
  endforeach()
  set(BHL_LAYERS ${names} PARENT_SCOPE)
endfunction()

# the library of one layer
function(bhl_layer name)
  add_library(bhl_${name} STATIC ${ARGN})
  bhl_layer_includes(bhl_${name} ${name})
  foreach(u ${BHL_LAYER_USES_${name}})
    target_link_libraries(bhl_${name} PRIVATE bhl_${u})
  endforeach()
  target_link_libraries(bhl_${name} PRIVATE m)
endfunction()

# a target compiled as part of a layer (its library, the GL module, the program)
function(bhl_layer_includes target name)
  target_include_directories(${target} PRIVATE ${BHL_LAYER_STAGE_${name}})
endfunction()
