# Fails when a firmware source names a forbidden identifier outside a comment.
# Usage: cmake -DROOT="<dir>[;<dir>...]" [-DEXCLUDE="<dir>[;<dir>...]"] -P poison_check.cmake
# (EXCLUDE: folders under a root that are not checked.)
set(forbidden_regex "(^|[^A-Za-z0-9_])(new|malloc|calloc|realloc|free|throw|try|catch|typeid|dynamic_cast|std::vector|std::function|std::string|std::map|std::list|std::deque|std::shared_ptr|std::unique_ptr)([^A-Za-z0-9_]|$)")
set(failures "")
set(files "")
foreach(root IN LISTS ROOT)
  file(GLOB_RECURSE root_files "${root}/*.hpp" "${root}/*.h" "${root}/*.cpp")
  list(APPEND files ${root_files})
endforeach()
foreach(excluded IN LISTS EXCLUDE)
  list(FILTER files EXCLUDE REGEX "^${excluded}/")
endforeach()
foreach(file IN LISTS files)
  file(STRINGS "${file}" lines)
  set(line_number 0)
  foreach(line IN LISTS lines)
    math(EXPR line_number "${line_number} + 1")
    string(REGEX REPLACE "//.*$" "" code "${line}")            # line comments
    string(REGEX REPLACE "^[ \t]*\\*.*$" "" code "${code}")     # block comment bodies
    string(REGEX REPLACE "\"[^\"]*\"" "\"\"" code "${code}")    # string literals
    if(code MATCHES "${forbidden_regex}")
      string(APPEND failures "  ${file}:${line_number}: ${CMAKE_MATCH_2}\n")
    endif()
  endforeach()
endforeach()
if(failures)
  message(FATAL_ERROR "firmware/ must not use heap, exceptions or type erasure:\n${failures}")
endif()
