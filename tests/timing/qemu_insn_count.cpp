// A QEMU TCG plugin that counts guest instructions exactly: every instruction executed adds one
// (an inline add, no callback), and the counts between entries to two marker functions are the
// measurements. The bare-metal replay images call vforce_step_begin() before each control step
// and vforce_step_end() after it; their addresses come as plugin arguments. At exit it prints,
// for the steps after the first: the first, min and max counts, minus the markers' own overhead
// (measured by the image calling the two markers back to back before the run).
//
// Debian's QEMU 7.2 has plugin support but ships no qemu-plugin.h: the few declarations used are
// those of the QEMU 7.2 plugin API (QEMU_PLUGIN_VERSION 1), stated here.
//
// Arguments: begin=<hex address>,end=<hex address>,budget=<instructions>
#include <cinttypes>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>

extern "C" {
using qemu_plugin_id_t = std::uint64_t;
struct qemu_info_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
using qemu_plugin_vcpu_tb_trans_cb_t = void (*)(qemu_plugin_id_t, qemu_plugin_tb*);
using qemu_plugin_vcpu_udata_cb_t = void (*)(unsigned int, void*);
using qemu_plugin_udata_cb_t = void (*)(qemu_plugin_id_t, void*);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t, qemu_plugin_vcpu_tb_trans_cb_t);
std::size_t qemu_plugin_tb_n_insns(const qemu_plugin_tb*);
qemu_plugin_insn* qemu_plugin_tb_get_insn(const qemu_plugin_tb*, std::size_t);
std::uint64_t qemu_plugin_insn_vaddr(const qemu_plugin_insn*);
void qemu_plugin_register_vcpu_insn_exec_inline(qemu_plugin_insn*, qemu_plugin_op, void*, std::uint64_t);
void qemu_plugin_register_vcpu_insn_exec_cb(qemu_plugin_insn*, qemu_plugin_vcpu_udata_cb_t, qemu_plugin_cb_flags,
                                            void*);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t, qemu_plugin_udata_cb_t, void*);
void qemu_plugin_outs(const char*);

__attribute__((visibility("default"))) extern const int qemu_plugin_version;
__attribute__((visibility("default"))) int qemu_plugin_install(qemu_plugin_id_t, const qemu_info_t*, int, char**);
}

const int qemu_plugin_version = 1;

namespace {

// One vCPU (mps2-an500): plain globals suffice.
std::uint64_t g_executed = 0;
std::uint64_t g_begin_address = 0;
std::uint64_t g_end_address = 0;
std::uint64_t g_budget = 0;
std::uint64_t g_at_begin = 0;
std::uint64_t g_pairs = 0;  // completed begin → end pairs; the first is the markers' calibration
std::uint64_t g_overhead = 0;
std::uint64_t g_first = 0;
std::uint64_t g_min = UINT64_MAX;
std::uint64_t g_max = 0;
std::uint64_t g_steps = 0;

void on_begin(unsigned int, void*) { g_at_begin = g_executed; }

void on_end(unsigned int, void*) {
  const std::uint64_t between = g_executed - g_at_begin;
  ++g_pairs;
  if (g_pairs == 1) {  // begin(); end(); with nothing between: what the markers cost
    g_overhead = between;
    return;
  }
  const std::uint64_t step = between - g_overhead;
  ++g_steps;
  if (g_steps == 1) {
    g_first = step;
    return;
  }
  g_min = step < g_min ? step : g_min;
  g_max = step > g_max ? step : g_max;
}

void on_translate(qemu_plugin_id_t, qemu_plugin_tb* tb) {
  const std::size_t n = qemu_plugin_tb_n_insns(tb);
  for (std::size_t i = 0; i < n; ++i) {
    qemu_plugin_insn* insn = qemu_plugin_tb_get_insn(tb, i);
    const std::uint64_t address = qemu_plugin_insn_vaddr(insn);
    // The markers' callbacks are registered before the count, so they see the count up to,
    // not including, their own first instruction: begin and end alike.
    if (address == g_begin_address) qemu_plugin_register_vcpu_insn_exec_cb(insn, on_begin, QEMU_PLUGIN_CB_NO_REGS, nullptr);
    if (address == g_end_address) qemu_plugin_register_vcpu_insn_exec_cb(insn, on_end, QEMU_PLUGIN_CB_NO_REGS, nullptr);
    qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &g_executed, 1);
  }
}

void on_exit(qemu_plugin_id_t, void*) {
  char line[320];
  if (g_steps < 2) {
    std::snprintf(line, sizeof line, "exact_step_insns FAIL: %" PRIu64 " steps measured (markers at 0x%" PRIx64
                  ", 0x%" PRIx64 ")\n", g_steps, g_begin_address, g_end_address);
  } else {
    const bool constant = g_min == g_max;
    const bool within = g_max <= g_budget;
    std::snprintf(line, sizeof line,
                  "exact_step_insns steps %" PRIu64 " first %" PRIu64 " min %" PRIu64 " max %" PRIu64
                  " (marker overhead %" PRIu64 " subtracted) budget %" PRIu64 ": %s\n",
                  g_steps, g_first, g_min, g_max, g_overhead, g_budget,
                  constant && within ? "constant, within budget"
                                     : (constant ? "FAIL over budget" : "FAIL not constant"));
  }
  qemu_plugin_outs(line);
}

bool parse(const char* argument, const char* key, std::uint64_t& out) {
  const std::size_t length = std::strlen(key);
  if (std::strncmp(argument, key, length) != 0 || argument[length] != '=') return false;
  char* end = nullptr;
  out = std::strtoull(argument + length + 1, &end, 0);
  return end != nullptr && *end == '\0';
}

}  // namespace

int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t*, int argc, char** argv) {
  for (int i = 0; i < argc; ++i) {
    if (!parse(argv[i], "begin", g_begin_address) && !parse(argv[i], "end", g_end_address) &&
        !parse(argv[i], "budget", g_budget)) {
      std::fprintf(stderr, "qemu_insn_count: bad argument '%s' (begin=ADDR,end=ADDR,budget=N)\n", argv[i]);
      return 1;
    }
  }
  if (g_begin_address == 0 || g_end_address == 0 || g_budget == 0) {
    std::fprintf(stderr, "qemu_insn_count: begin, end and budget are required\n");
    return 1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, on_exit, nullptr);
  return 0;
}
