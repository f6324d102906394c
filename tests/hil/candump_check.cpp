// vforce-candump-check: an independent check of a CANopen session recorded with `candump -L`.
//
// The log is decoded by Wireshark's tshark, not by our code: its candump reader (wiretap) reads the
// text log, classic and CAN FD lines alike, and its CANopen dissector decodes every frame
// (decode-as `can.subdissector,canopen`, which covers the CAN and the CAN FD dissector). This
// program only runs tshark, reads the CANopen fields it prints (-T fields) and checks the session
// against the rig (rig_layout.hpp):
//   decode     tshark read the whole log (exit 0) and decoded every frame as CANopen
//   sdo-6060   an expedited SDO download of 0x6060:00 = 10 (cyclic synchronous torque) to every
//              drive, confirmed by the drive's initiate-download response
//   nmt-start  an NMT start (command 0x01), to all nodes or to every device
//   sync       the number of SYNCs (= control cycles, with --cycles) and the SYNC counter sequence
//              1, 2, …, overflow, 1, …
//   pdo        in every cycle once operational (from a SYNC to the next): exactly one TPDO1 of each
//              drive and of the F/T sensor, exactly one RPDO1 to each drive, and the camera's TPDO1
//              at least once in every --camera-every consecutive cycles
//   heartbeat  heartbeats of every device and the master, at the producer period (mean interval)
//              without a gap longer than the consumer timeout over the operational span; every
//              device reports operational (0x05) after the start and stays so until the last SYNC
//   emcy       no EMCY frame at all
// and prints the counts it found. Exit status: 0 when every check passes, 1 when one fails, 2 when
// the checker could not run (usage, log missing, tshark missing or not runnable).
//
// Here the steps in order; the command line is read in candump_options.cpp, tshark run in
// candump_tshark.cpp, and the checks made in candump_checks.cpp (their parts: candump_check.hpp).
#include <cstdio>
#include <fstream>
#include <map>
#include <vector>

#include "candump_check.hpp"

using namespace vforce::candump_check;

int main(int argc, char** argv) {
  const Options options = parse_options(argc, argv);
  if (!std::ifstream(options.log).good()) {
    std::fprintf(stderr, "vforce-candump-check: cannot read the log '%s'\n", options.log.c_str());
    return kExitCannotRun;
  }
  const Decoded decoded = run_tshark(options);
  std::printf("vforce-candump-check: %s\n  decoded by: %s\n", options.log.c_str(),
              decoded.command.c_str());
  if (decoded.exit_status == 127 && decoded.frames.empty()) {
    std::fprintf(stderr,
                 "vforce-candump-check: error: '%s' not found or not runnable (exit 127): install "
                 "the Debian package "
                 "tshark (bash toolchain/deps.sh test)\n",
                 options.tshark.c_str());
    for (const auto& message : decoded.messages) std::fprintf(stderr, "  %s\n", message.c_str());
    return kExitCannotRun;
  }

  Session session{options, decoded.frames, {}, {}, {}, {}};
  session.devices = options.drives;
  session.devices.push_back(options.sensor);
  session.devices.push_back(options.camera);

  std::map<std::uint32_t, HeartbeatStats> heartbeats;
  std::vector<Check> checks;
  checks.push_back(check_decode(decoded, options.log));
  checks.push_back(check_mode_of_operation(session));
  checks.push_back(check_nmt_start(session));
  checks.push_back(check_sync(session));
  checks.push_back(check_pdos(session));
  checks.push_back(check_heartbeats(session, &heartbeats));
  checks.push_back(check_emcy(session));

  int passed = 0;
  int failed = 0;
  for (const auto& check : checks) {
    std::printf("%s %s\n", check.passed ? "PASS" : "FAIL", check.name.c_str());
    for (const auto& line : check.lines) std::printf("       %s\n", line.c_str());
    ++(check.passed ? passed : failed);
  }
  print_counts(session, heartbeats);
  std::printf("candump-check: %d passed, %d failed\n", passed, failed);
  return failed == 0 ? kExitPass : kExitFail;
}
