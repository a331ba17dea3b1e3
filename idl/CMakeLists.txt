# IDL types: C++ generated at build time by fastddsgen (no -typeobject, so other vendors can
# read them), plus JSON converters and the runtime type table from idl/tools/gen_json.py.
find_program(FASTDDSGEN fastddsgen REQUIRED)

set(LAMINA_IDL_NAMES common volume imaging registration planning robot tracker safety)
set(gen_dir ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(MAKE_DIRECTORY ${gen_dir})  # fastddsgen -d needs an existing directory

set(idl_files)
set(gen_sources)
set(gen_headers)
foreach(name IN LISTS LAMINA_IDL_NAMES)
  set(idl ${CMAKE_CURRENT_SOURCE_DIR}/lamina/${name}.idl)
  list(APPEND idl_files ${idl})
  set(outs ${gen_dir}/${name}.cxx ${gen_dir}/${name}PubSubTypes.cxx
           ${gen_dir}/${name}.h ${gen_dir}/${name}PubSubTypes.h)
  add_custom_command(
    OUTPUT ${outs}
    COMMAND ${FASTDDSGEN} -replace -I ${CMAKE_CURRENT_SOURCE_DIR}/lamina -d ${gen_dir} ${idl}
    DEPENDS ${idl} ${CMAKE_CURRENT_SOURCE_DIR}/lamina/common.idl
    COMMENT "fastddsgen ${name}.idl"
    VERBATIM)
  list(APPEND gen_sources ${gen_dir}/${name}.cxx ${gen_dir}/${name}PubSubTypes.cxx)
  list(APPEND gen_headers ${gen_dir}/${name}.h ${gen_dir}/${name}PubSubTypes.h)
endforeach()

set(json_outs ${gen_dir}/lamina_types_json.hpp ${gen_dir}/lamina_types_json.cpp
              ${gen_dir}/lamina_type_table.cpp)
add_custom_command(
  OUTPUT ${json_outs}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/tools/gen_json.py ${gen_dir} ${idl_files}
  DEPENDS ${idl_files} ${CMAKE_CURRENT_SOURCE_DIR}/tools/gen_json.py
  COMMENT "JSON converters and type table from IDL"
  VERBATIM)

add_library(lamina_idl STATIC ${gen_sources} ${gen_headers}
            ${gen_dir}/lamina_types_json.cpp ${gen_dir}/lamina_type_table.cpp)
add_library(lamina::idl ALIAS lamina_idl)
target_include_directories(lamina_idl SYSTEM PUBLIC ${gen_dir})
target_include_directories(lamina_idl PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_idl PUBLIC fastrtps fastcdr nlohmann_json::nlohmann_json)
set_target_properties(lamina_idl PROPERTIES POSITION_INDEPENDENT_CODE ON)
