// A QEMU TCG plugin that counts guest instructions exactly: every instruction executed adds one
// (an inline add, no callback), and the counts between entries to two marker functions are the
// measurements. The bare-metal replay images call vforce_step_begin() before each control step
// and vforce_step_end() after it; their addresses come as plugin arguments. At exit it prints,
// for the steps after the first: the first, min and max counts, minus the markers' own overhead
// (measured by the image calling the two markers back to back before the run). Its verdict: every
// count the same and the largest within the budget.
//
// With a library range (library_begin, library_end: where the linker put the toolchain's
// libraries' code) it also counts the instructions executed in that range, apart. On a core
// without an FPU the arithmetic is libgcc's soft-float routines (and sqrt newlib's), whose paths
// depend on their operands: the step's count varies with its inputs there, and what can be held
// constant is the count outside the libraries, the firmware's own. The verdict then: that count
// the same every step, and the largest total within the budget.
//
// Debian's QEMU 7.2 has plugin support but ships no qemu-plugin.h: the few declarations used are
// those of the QEMU 7.2 plugin API (QEMU_PLUGIN_VERSION 1), stated here.
//
// Arguments: begin=<hex address>,end=<hex address>,budget=<instructions>
//            [,library_begin=<hex address>,library_end=<hex address>]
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

// The first count and the smallest and largest of the later ones.
struct Counts {
  std::uint64_t first = 0;
  std::uint64_t min = UINT64_MAX;
  std::uint64_t max = 0;
  void add(std::uint64_t count, bool is_first) {
    if (is_first) {
      first = count;
      return;
    }
    min = count < min ? count : min;
    max = count > max ? count : max;
  }
};

// One vCPU (the MPS2 boards are single-core): plain globals suffice.
std::uint64_t g_executed = 0;
std::uint64_t g_executed_in_library = 0;
std::uint64_t g_begin_address = 0;
std::uint64_t g_end_address = 0;
std::uint64_t g_library_begin_address = 0;
std::uint64_t g_library_end_address = 0;  // 0: no library range
std::uint64_t g_budget = 0;
std::uint64_t g_at_begin = 0;
std::uint64_t g_in_library_at_begin = 0;
std::uint64_t g_pairs = 0;  // completed begin → end pairs; the first is the markers' calibration
std::uint64_t g_overhead = 0;
std::uint64_t g_steps = 0;
Counts g_total;
Counts g_own;  // outside the library range
Counts g_library;

void on_begin(unsigned int, void*) {
  g_at_begin = g_executed;
  g_in_library_at_begin = g_executed_in_library;
}

void on_end(unsigned int, void*) {
  const std::uint64_t between = g_executed - g_at_begin;
  const std::uint64_t in_library = g_executed_in_library - g_in_library_at_begin;
  ++g_pairs;
  if (g_pairs == 1) {  // begin(); end(); with nothing between: what the markers cost
    g_overhead = between;
    return;
  }
  // The markers are the image's own code: their cost comes off the own count.
  const std::uint64_t step = between - g_overhead;
  ++g_steps;
  g_total.add(step, g_steps == 1);
  g_own.add(step - in_library, g_steps == 1);
  g_library.add(in_library, g_steps == 1);
}

bool in_library(std::uint64_t address) {
  return address >= g_library_begin_address && address < g_library_end_address;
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
    if (in_library(address)) {
      qemu_plugin_register_vcpu_insn_exec_inline(insn, QEMU_PLUGIN_INLINE_ADD_U64, &g_executed_in_library, 1);
    }
  }
}

void on_exit(qemu_plugin_id_t, void*) {
  char line[320];
  if (g_steps < 2) {
    std::snprintf(line, sizeof line, "exact_step_insns FAIL: %" PRIu64 " steps measured (markers at 0x%" PRIx64
                  ", 0x%" PRIx64 ")\n", g_steps, g_begin_address, g_end_address);
    qemu_plugin_outs(line);
    return;
  }
  const bool split = g_library_end_address != 0;
  const Counts& held = split ? g_own : g_total;
  const bool constant = held.min == held.max;
  const bool within = g_total.max <= g_budget;
  const char* verdict = nullptr;
  if (!constant) {
    verdict = split ? "FAIL own count not constant" : "FAIL not constant";
  } else if (!within) {
    verdict = "FAIL over budget";
  } else {
    verdict = split ? "own count constant, within budget" : "constant, within budget";
  }
  if (split) {
    std::snprintf(line, sizeof line,
                  "exact_step_insns_library (0x%" PRIx64 "-0x%" PRIx64 ") first %" PRIu64 " min %" PRIu64
                  " max %" PRIu64 "; own first %" PRIu64 " min %" PRIu64 " max %" PRIu64 "\n",
                  g_library_begin_address, g_library_end_address, g_library.first, g_library.min, g_library.max,
                  g_own.first, g_own.min, g_own.max);
    qemu_plugin_outs(line);
  }
  std::snprintf(line, sizeof line,
                "exact_step_insns steps %" PRIu64 " first %" PRIu64 " min %" PRIu64 " max %" PRIu64
                " (marker overhead %" PRIu64 " subtracted) budget %" PRIu64 ": %s\n",
                g_steps, g_total.first, g_total.min, g_total.max, g_overhead, g_budget, verdict);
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
        !parse(argv[i], "budget", g_budget) && !parse(argv[i], "library_begin", g_library_begin_address) &&
        !parse(argv[i], "library_end", g_library_end_address)) {
      std::fprintf(stderr,
                   "qemu_insn_count: bad argument '%s' (begin=ADDR,end=ADDR,budget=N"
                   "[,library_begin=ADDR,library_end=ADDR])\n",
                   argv[i]);
      return 1;
    }
  }
  if (g_begin_address == 0 || g_end_address == 0 || g_budget == 0) {
    std::fprintf(stderr, "qemu_insn_count: begin, end and budget are required\n");
    return 1;
  }
  if (g_library_end_address < g_library_begin_address ||
      (g_library_end_address == 0) != (g_library_begin_address == 0) ||
      (g_library_end_address != 0 && (in_library(g_begin_address) || in_library(g_end_address)))) {
    std::fprintf(stderr, "qemu_insn_count: library_begin and library_end: both or neither, begin < end, "
                         "the markers outside\n");
    return 1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_translate);
  qemu_plugin_register_atexit_cb(id, on_exit, nullptr);
  return 0;
}
