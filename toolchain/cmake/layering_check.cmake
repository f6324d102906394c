# Fails when a file includes a header from a room above its own. The rooms, bottom up: the HAL;
# the controller core with its bare-metal boards; the Linux board's programs; the host
# simulator's two-link model; its scenario set-up; the host simulator. A room may include its own headers and those below.
# Usage: cmake -DROOT=<source tree> -P layering_check.cmake (prints, on success, the includes
# between the rooms: the drawing of the tree).
set(room_dirs                                  # folder under ROOT = level
  "hal=0"
  "firmware/include=1" "firmware/check=1" "firmware/boards/mps2_an500=1"
  "firmware/boards/linux=2"
  "host_sim/model=3"
  "host_sim/setup=4"
  "host_sim=5")
set(header_rooms                               # include prefix = level of the room that has it
  "vforce/hal/=0"
  "vforce/control/=1" "vforce/app/=1" "vforce/replay/=1" "vforce/fixed/=1"
  "vforce/model/=3"
  "vforce/setup/=4"
  "vforce/sim/=5")

get_filename_component(ROOT "${ROOT}" ABSOLUTE)  # also for -DROOT=.
set(failures "")
set(checked 0)
foreach(room IN LISTS room_dirs)
  string(REGEX REPLACE "=.*$" "" dir "${room}")
  string(REGEX REPLACE "^.*=" "" level "${room}")
  file(GLOB_RECURSE files "${ROOT}/${dir}/*.hpp" "${ROOT}/${dir}/*.h" "${ROOT}/${dir}/*.cpp")
  # A room inside this one (host_sim/model inside host_sim) checks its own files.
  foreach(inner IN LISTS room_dirs)
    string(REGEX REPLACE "=.*$" "" inner_dir "${inner}")
    string(FIND "${inner_dir}" "${dir}/" inside)
    if(inside EQUAL 0)
      set(kept "")
      foreach(file IN LISTS files)
        string(FIND "${file}" "${ROOT}/${inner_dir}/" at)
        if(NOT at EQUAL 0)
          list(APPEND kept "${file}")
        endif()
      endforeach()
      set(files "${kept}")
    endif()
  endforeach()
  foreach(file IN LISTS files)
    math(EXPR checked "${checked} + 1")
    file(STRINGS "${file}" includes REGEX "^[ \t]*#[ \t]*include[ \t]*[<\"]vforce/")
    foreach(line IN LISTS includes)
      string(REGEX REPLACE "^[ \t]*#[ \t]*include[ \t]*[<\"]([^\">]+)[\">].*$" "\\1" header "${line}")
      set(header_level "")
      foreach(entry IN LISTS header_rooms)
        string(REGEX REPLACE "=.*$" "" prefix "${entry}")
        string(FIND "${header}" "${prefix}" at)
        if(at EQUAL 0)
          string(REGEX REPLACE "^.*=" "" header_level "${entry}")
        endif()
      endforeach()
      file(RELATIVE_PATH shown "${ROOT}" "${file}")
      if(header_level STREQUAL "")
        string(APPEND failures "  ${shown}: ${header} is in no known room\n")
      elseif(header_level GREATER level)
        string(APPEND failures "  ${shown} (level ${level}, ${dir}) includes ${header} (level ${header_level})\n")
      else()
        if(NOT DEFINED edge_count_${level}_${header_level})
          set(edge_count_${level}_${header_level} 0)
        endif()
        math(EXPR edge_count_${level}_${header_level} "${edge_count_${level}_${header_level}} + 1")
      endif()
    endforeach()
  endforeach()
endforeach()
if(failures)
  message(FATAL_ERROR "includes must point down (hal < firmware core < Linux board < model < set-up < host_sim):\n${failures}")
endif()
message(STATUS "layering: ${checked} files, every include points down")
# The drawing: how many includes go from each room's level to each level at or below it.
set(level_names hal core linux-board model setup host_sim)
foreach(from RANGE 5)
  list(GET level_names ${from} from_name)
  set(row "")
  foreach(to RANGE ${from})
    if(DEFINED edge_count_${from}_${to})
      list(GET level_names ${to} to_name)
      string(APPEND row " ${to_name} ${edge_count_${from}_${to}},")
    endif()
  endforeach()
  string(REGEX REPLACE ",$" "" row "${row}")
  message(STATUS "  ${from_name} includes:${row}")
endforeach()
