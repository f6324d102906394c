// vforce-eds: writes the EDS (CiA 306) of each of the host simulator's virtual CANopen devices,
// as they are at power-on on the reference rig's node ids (drives 1 and 2 share one file).
#include <cstdio>
#include <fstream>
#include <string>

#include "vforce/hal/can/virtual_can_bus.hpp"
#include "vforce/sim/canopen/eds.hpp"
#include "vforce/sim/canopen/virtual_drive.hpp"
#include "vforce/sim/canopen/virtual_sensors.hpp"

namespace {

bool write(const std::string& dir, const vforce::sim::canopen::CanopenDevice& device,
           const vforce::sim::canopen::EdsIdentity& identity) {
  const std::string path = dir + "/" + identity.file_name;
  std::ofstream out(path, std::ios::binary);
  out << vforce::sim::canopen::eds_text(device, identity);
  if (!out) {
    std::fprintf(stderr, "vforce-eds: cannot write %s\n", path.c_str());
    return false;
  }
  std::printf("wrote %s\n", path.c_str());
  return true;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2 || std::string(argv[1]) == "--help") {
    std::fputs("usage: vforce-eds OUTDIR\n"
               "  writes OUTDIR/vforce_drive.eds (node 1), vforce_ft_sensor.eds (node 3), vforce_camera.eds (node 4)\n",
               argc == 2 ? stdout : stderr);
    return argc == 2 ? 0 : 2;
  }
  using namespace vforce::sim::canopen;
  vforce::hal::VirtualCanBus<1, 1> bus;
  (void)bus.open(0, false);
  const std::string dir = argv[1];
  const VirtualDrive drive(bus.endpoint(0), 1, rig_drive_units(1 << 19));  // the rig's drive
  const VirtualForceSensor ft(bus.endpoint(0), 3);
  const VirtualCamera camera(bus.endpoint(0), 4);
  const bool ok =
      write(dir, drive, {"vforce_drive.eds", "vforce virtual CiA 402 drive", "Host simulator joint drive (cyclic synchronous torque)"}) &&
      write(dir, ft, {"vforce_ft_sensor.eds", "vforce virtual force/torque sensor", "Host simulator wrist force sensor"}) &&
      write(dir, camera, {"vforce_camera.eds", "vforce virtual camera", "Host simulator feature camera"});
  return ok ? 0 : 2;
}
