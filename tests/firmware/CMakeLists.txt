# The controller core (firmware/include): the law against hand computations, the fixed-cost math
# (floating point, and Q's functions), the desired image trajectory and force profile. Needs only
# firmware/ and hal/: every target.
vforce_add_target_test_suite(vforce_firmware_tests
  test_adaptive_controller.cpp
  test_fixed_cost_math.cpp
  test_fixed_point_controller.cpp
  test_force_profile.cpp
  test_image_trajectory_errors.cpp
  test_image_trajectory_profile.cpp
  test_image_trajectory_shape.cpp
  test_q_functions.cpp
  test_sample_limits.cpp
  test_task_config_file.cpp)

# The Linux board's program (firmware/boards/linux): vforce-fw's command line and its two files,
# on the host and on each Linux cross target (the cross-built vforce-fw under the target's QEMU
# user mode). The files come from the host's vforce-config: in a cross build, the host build's
# (VFORCE_HOST_BUILD_DIR, build/release by the presets). Its runs on a bus are the HIL tests.
if(TARGET vforce-fw)
  set(VFORCE_HOST_BUILD_DIR "" CACHE PATH "A host build of the project (its host tools), for the cross targets' tests")
  if(TARGET vforce-config)
    set(config_exe "$<TARGET_FILE:vforce-config>")
  elseif(VFORCE_HOST_BUILD_DIR)
    set(config_exe "${VFORCE_HOST_BUILD_DIR}/host_sim/vforce-config")
  endif()
  if(config_exe)
    list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " fw_runner)
    vforce_add_gtest_executable(vforce_fw_cli_tests sim vforce::firmware test_fw_cli.cpp)
    target_compile_definitions(vforce_fw_cli_tests PRIVATE
      VFORCE_FW_COMMAND="${fw_runner} $<TARGET_FILE:vforce-fw>"
      VFORCE_CONFIG_EXE="${config_exe}")
    add_dependencies(vforce_fw_cli_tests vforce-fw)
    if(TARGET vforce-config)
      add_dependencies(vforce_fw_cli_tests vforce-config)
    endif()
  else()
    message(STATUS "vforce-fw's command-line tests need a host build's vforce-config (VFORCE_HOST_BUILD_DIR)")
  endif()
endif()

# On a Linux cross target: the host's recorded paper-robust run replayed without the heap, with
# the host's torques bit for bit (the recording: the host build's vforce-record).
if(CMAKE_CROSSCOMPILING AND VFORCE_HOST_BUILD_DIR)
  set(recording ${CMAKE_BINARY_DIR}/recordings/paper_robust_recording.cpp)
  add_custom_command(OUTPUT ${recording}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/recordings
    COMMAND ${VFORCE_HOST_BUILD_DIR}/host_sim/vforce-record --scenario paper-robust --out ${recording}
    DEPENDS ${VFORCE_HOST_BUILD_DIR}/host_sim/vforce-record ${VFORCE_SCENARIO_DIR}/paper-robust.yaml
    COMMENT "Recording paper-robust with the host build's vforce-record"
    VERBATIM)
  add_library(vforce_target_recording STATIC ${recording})
  target_link_libraries(vforce_target_recording PUBLIC vforce::firmware)
  vforce_add_target_test_suite(vforce_target_replay_tests test_target_replay.cpp)
  target_link_libraries(vforce_target_replay_tests PRIVATE vforce_target_recording vforce_counting_heap)
endif()

# Q's arithmetic (firmware/include/vforce/fixed/) against GMP's exact rationals, and its 128-bit
# steps against __int128: the host only, where GMP and __int128 are.
if(NOT CMAKE_CROSSCOMPILING)
  find_path(VFORCE_GMPXX_INCLUDE_DIR gmpxx.h)
  find_library(VFORCE_GMPXX_LIBRARY gmpxx)
  find_library(VFORCE_GMP_LIBRARY gmp)
  if(NOT VFORCE_GMPXX_INCLUDE_DIR OR NOT VFORCE_GMPXX_LIBRARY OR NOT VFORCE_GMP_LIBRARY)
    message(FATAL_ERROR "GMP's C++ interface (gmpxx.h, libgmpxx, libgmp) not found: the tests of "
      "fixed::Q check it against GMP. Install it with 'bash toolchain/deps.sh test' (Debian package "
      "libgmp-dev), or configure with -DVFORCE_BUILD_TESTS=OFF.")
  endif()
  vforce_add_gtest_executable(vforce_q_tests unit vforce::firmware test_q.cpp)
  target_include_directories(vforce_q_tests SYSTEM PRIVATE ${VFORCE_GMPXX_INCLUDE_DIR})
  target_link_libraries(vforce_q_tests PRIVATE ${VFORCE_GMPXX_LIBRARY} ${VFORCE_GMP_LIBRARY})
endif()

if(NOT TARGET vforce::host_sim)
  return()
endif()

# The weight blob: the core's loader of the blob that the set-up's encoder writes.
vforce_add_gtest_executable(vforce_weight_blob_tests unit vforce::setup test_weight_blob.cpp)

# The controller's no-heap claim, in its own executable: it replaces the global allocator.
vforce_add_test_suite(vforce_alloc_tests unit test_no_allocation.cpp)
target_link_libraries(vforce_alloc_tests PRIVATE vforce_counting_heap)
target_compile_definitions(vforce_alloc_tests PRIVATE VFORCE_SCENARIO_DIR="${VFORCE_SCENARIO_DIR}")

# The build-time poison check must itself be able to fail.
add_test(NAME firmware_poison_check_rejects_forbidden_identifiers
  COMMAND ${CMAKE_COMMAND} -DROOT=${VFORCE_TESTS_DIR}/fixtures/poisoned_firmware
          -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/poison_check.cmake)
set_tests_properties(firmware_poison_check_rejects_forbidden_identifiers PROPERTIES
  PASS_REGULAR_EXPRESSION "heap_user.hpp:3: new" LABELS unit)
add_test(NAME firmware_poison_check_passes_firmware
  COMMAND ${CMAKE_COMMAND} "-DROOT=${VFORCE_POISON_ROOTS}" "-DEXCLUDE=${VFORCE_POISON_EXCLUDE}"
          -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/poison_check.cmake)
set_tests_properties(firmware_poison_check_passes_firmware PROPERTIES LABELS unit)
# The exclusion is the Linux board's folder only: without it, its start-up code is found.
add_test(NAME firmware_poison_check_covers_all_but_the_linux_board
  COMMAND ${CMAKE_COMMAND} "-DROOT=${VFORCE_POISON_ROOTS}"
          -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/poison_check.cmake)
set_tests_properties(firmware_poison_check_covers_all_but_the_linux_board PROPERTIES
  PASS_REGULAR_EXPRESSION "boards/linux/vforce_fw.cpp:[0-9]+: std::" LABELS unit)

# The layering check (every include points down) must itself be able to fail: a fixture tree with
# a HAL header that includes the simulator and a controller header that includes the set-up.
add_test(NAME layering_check_rejects_upward_includes
  COMMAND ${CMAKE_COMMAND} -DROOT=${VFORCE_TESTS_DIR}/fixtures/upward_includes
          -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/layering_check.cmake)
set_tests_properties(layering_check_rejects_upward_includes PROPERTIES
  PASS_REGULAR_EXPRESSION "uses_the_simulator.hpp \\(level 0, hal\\) includes vforce/sim/plant.hpp.*reads_a_scenario.hpp \\(level 1, firmware/include\\) includes vforce/setup/scenario.hpp"
  LABELS unit)
add_test(NAME layering_check_passes_the_tree
  COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR} -P ${PROJECT_SOURCE_DIR}/toolchain/cmake/layering_check.cmake)
set_tests_properties(layering_check_passes_the_tree PROPERTIES LABELS unit)

# Deployment (firmware/boards/linux/deploy/). systemd-analyze verify of the configured unit, with
# the build tree's vforce-fw for the installed one; and of a unit with a typo, which must be
# rejected (verify itself only warns). The install: with --prefix the expected layout, staged with
# DESTDIR every path the unit names. The installs share the build tree's install manifest: one at
# a time.
add_test(NAME deploy_unit_file_verify_rejects_a_typo
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.sh ${VFORCE_TESTS_DIR}/fixtures/typo_unit/vforce-fw.service)
set_tests_properties(deploy_unit_file_verify_rejects_a_typo PROPERTIES
  PASS_REGULAR_EXPRESSION "Unknown key 'Restrat' in section \\[Service\\].*typo_unit/vforce-fw.service: rejected"
  LABELS unit)
if(TARGET vforce-fw)
  get_target_property(vforce_fw_unit vforce-fw VFORCE_UNIT_FILE)
  get_target_property(vforce_fw_conf vforce-fw VFORCE_CONF_DESTINATION)
  add_test(NAME deploy_unit_file_verifies
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/verify_unit.sh ${vforce_fw_unit} $<TARGET_FILE:vforce-fw>)
  add_test(NAME deploy_install_staged
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_check.sh staged ${PROJECT_BINARY_DIR})
  set_tests_properties(deploy_unit_file_verifies deploy_install_staged PROPERTIES LABELS unit)
  set_tests_properties(deploy_install_staged PROPERTIES RESOURCE_LOCK vforce_install
    ENVIRONMENT CMAKE=${CMAKE_COMMAND})
  # --prefix moves the configuration only where it installs inside the prefix (not for /usr).
  if(NOT IS_ABSOLUTE ${vforce_fw_conf})
    add_test(NAME deploy_install_prefix
      COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install_check.sh prefix ${PROJECT_BINARY_DIR} ${vforce_fw_conf})
    set_tests_properties(deploy_install_prefix PROPERTIES LABELS unit RESOURCE_LOCK vforce_install
      ENVIRONMENT CMAKE=${CMAKE_COMMAND})
  endif()
endif()
