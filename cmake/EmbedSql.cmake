# sg3d_embed_sql(TARGET <lib> HEADER <name> FILES <a.sql> ...)
#
# Turns named SQL blocks into C++ constants at build time, so that SQL lives
# in .sql files and the code refers to it by name. A block starts with a line
#   -- name: insert_camera
# and runs to the next such line; it becomes `sg3d::sql::kInsertCamera`.
# A file without any `-- name:` line becomes one constant named after the file
# (migrations and schema). The header is generated as <build>/generated/sql/<name>.h.
function(sg3d_embed_sql)
  cmake_parse_arguments(ARG "" "TARGET;HEADER" "FILES" ${ARGN})
  set(out ${CMAKE_BINARY_DIR}/generated/sql/${ARG_HEADER}.h)
  set(abs_files)
  foreach(f ${ARG_FILES})
    get_filename_component(a ${f} ABSOLUTE)
    list(APPEND abs_files ${a})
  endforeach()
  # Every constant lands in namespace sg3d::sql as an inline variable: two blocks of one name
  # in different libraries would silently become one (an ODR violation), so refuse them here.
  foreach(a ${abs_files})
    file(STRINGS ${a} name_lines REGEX "^-- name: ")
    foreach(line ${name_lines})
      string(REGEX REPLACE "^-- name: *([a-z0-9_]+).*" "\\1" name "${line}")
      get_property(seen GLOBAL PROPERTY SG3D_SQL_NAMES)
      if(name IN_LIST seen)
        message(FATAL_ERROR "${a}: SQL block name '${name}' is already used by another .sql file")
      endif()
      set_property(GLOBAL APPEND PROPERTY SG3D_SQL_NAMES ${name})
    endforeach()
  endforeach()
  string(REPLACE ";" "," joined "${abs_files}")
  add_custom_command(
    OUTPUT ${out}
    COMMAND ${CMAKE_COMMAND} -DOUT=${out} -DFILES=${joined}
            -P ${PROJECT_SOURCE_DIR}/cmake/EmbedSqlScript.cmake
    DEPENDS ${abs_files} ${PROJECT_SOURCE_DIR}/cmake/EmbedSqlScript.cmake
    COMMENT "Embedding SQL into ${ARG_HEADER}.h")
  target_sources(${ARG_TARGET} PRIVATE ${out})
  target_include_directories(${ARG_TARGET} PRIVATE ${CMAKE_BINARY_DIR}/generated)
endfunction()
