# Fails if a linked image contains the heap: malloc and friends, the sbrk that feeds them, or
# C++'s allocating operator new / delete (any overload; Itanium-mangled _Znw*, _Zna*, _Zdl*, _Zda*).
# The firmware allocates nothing; a symbol here means some library call pulled the allocator in
# (newlib's stdio, atexit, std::terminate's verbose handler, ...).
# Usage: cmake -DNM=<arm-none-eabi-nm> -DIMAGE=<image.elf> -P no_heap_check.cmake
if(NOT NM OR NOT IMAGE)
  message(FATAL_ERROR "usage: cmake -DNM=<nm> -DIMAGE=<elf> -P no_heap_check.cmake")
endif()
execute_process(COMMAND "${NM}" "${IMAGE}"
  OUTPUT_VARIABLE symbols RESULT_VARIABLE nm_result ERROR_VARIABLE nm_error)
if(NOT nm_result EQUAL 0)
  message(FATAL_ERROR "${NM} ${IMAGE} failed (${nm_result}): ${nm_error}")
endif()

set(heap_regex "^(_?(malloc|calloc|realloc|free|memalign|reallocf|valloc|pvalloc|aligned_alloc|posix_memalign|malloc_usable_size)(_r)?|_?_?sbrk(_r)?|__malloc_lock|__malloc_unlock|_Zn[wa][jm].*|_Zd[la]Pv.*)$")
string(REPLACE "\n" ";" lines "${symbols}")
set(found "")
foreach(line IN LISTS lines)
  # "<address> <type> <name>", or "         U <name>" / "w <name>" for undefined and weak ones.
  if(line MATCHES "^([0-9a-fA-F]+ +)?[A-Za-z] +([^ ]+)$")
    set(name "${CMAKE_MATCH_2}")
    if(name MATCHES "${heap_regex}")
      string(APPEND found "  ${line}\n")
    endif()
  endif()
endforeach()
if(found)
  message(FATAL_ERROR "${IMAGE} contains the heap:\n${found}")
endif()
message(STATUS "${IMAGE}: no heap symbols")
