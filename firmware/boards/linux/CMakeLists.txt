# A Linux board beside the drives (SocketCAN). vforce-busload: the worst-case bus load of the
# reference rig (and any rate / bit rate). vforce-fw: the controller as a Linux application (the
# CANopen master, the task, the supervisor), configured by the task file and the weight blob that
# vforce-config writes on the host. Its start-up may allocate; from the first SYNC on, the loop
# does not. Built for the host and the Linux cross targets alike.
add_executable(vforce-busload vforce_busload.cpp)
target_link_libraries(vforce-busload PRIVATE vforce::hal vforce_warnings)

if(TARGET vforce::hal_linux)
  add_executable(vforce-fw vforce_fw.cpp)
  target_link_libraries(vforce-fw PRIVATE vforce::firmware vforce::hal_linux vforce_warnings)
endif()

# Installing on a board (firmware/README.md, "Deploying on a Linux board"): the programs into bin;
# with vforce-fw its systemd unit and the configuration directory <sysconfdir>/vforce (the unit's
# environment file; task.bin and weights.bin are copied there by hand).
include(GNUInstallDirs)
if(TARGET vforce-fw)
  # The unit names the configured prefix's paths. Its configuration is in
  # CMAKE_INSTALL_FULL_SYSCONFDIR/vforce: /etc/vforce for the prefix /usr, <prefix>/etc/vforce
  # for most others. Inside the prefix it installs relative to it, so that `cmake --install
  # --prefix DIR` moves it with the rest; outside, to its absolute path, which DESTDIR= stages,
  # and --prefix is refused before anything is installed (it would write to this machine's /etc).
  set(conf_dir ${CMAKE_INSTALL_FULL_SYSCONFDIR}/vforce)
  if(CMAKE_INSTALL_FULL_SYSCONFDIR STREQUAL "${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_SYSCONFDIR}")
    set(conf_destination ${CMAKE_INSTALL_SYSCONFDIR}/vforce)
  else()
    set(conf_destination ${conf_dir})
    set(refuse_prefix [[
if("$ENV{DESTDIR}" STREQUAL "" AND NOT CMAKE_INSTALL_PREFIX STREQUAL "@CMAKE_INSTALL_PREFIX@")
  message(FATAL_ERROR "vforce-fw: configured for the prefix @CMAKE_INSTALL_PREFIX@, whose "
    "configuration goes to @conf_dir@: stage with DESTDIR=DIR instead of --prefix")
endif()]])
    string(CONFIGURE "${refuse_prefix}" refuse_prefix @ONLY)
    install(CODE "${refuse_prefix}")
  endif()
  configure_file(deploy/vforce-fw.service.in vforce-fw.service @ONLY)
  install(TARGETS vforce-fw RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
  # lib/systemd/system, not CMAKE_INSTALL_LIBDIR (Debian's /usr/lib/<multiarch>): systemd reads
  # units from <prefix>/lib/systemd/system for /usr and /usr/local.
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/vforce-fw.service DESTINATION lib/systemd/system)
  install(FILES deploy/vforce-fw.env DESTINATION ${conf_destination})
  install(DIRECTORY DESTINATION ${conf_destination})
  # For the tests (tests/firmware/): the configured unit and where its configuration installs.
  set_target_properties(vforce-fw PROPERTIES
    VFORCE_UNIT_FILE ${CMAKE_CURRENT_BINARY_DIR}/vforce-fw.service
    VFORCE_CONF_DESTINATION ${conf_destination})
endif()
install(TARGETS vforce-busload RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
