/* A QEMU TCG plugin that counts executed guest instructions between marks.
 *
 * The firmware calls sf_icount_mark(label) at the end of each region it wants measured; that
 * function prints the label (semihosting) and then calls sf_icount_resume(). The plugin
 * snapshots the instruction counter when sf_icount_mark is entered ("enter") and when
 * sf_icount_resume is entered ("leave"), and writes one line per mark to `out`: the
 * instructions executed since the previous leave, i.e. the region's own work, without the
 * marking and printing. The i-th count belongs to the i-th label the image printed.
 *
 *   qemu-system-arm ... -plugin icount_plugin.so,mark=0xADDR,resume=0xADDR,out=FILE
 *
 * Counting is exact: every translated block adds its instruction count when it starts, and a
 * mark inside a block corrects for the instructions of that block not yet executed. (QEMU
 * has no cycle model: these are instructions, not Cortex-M7 cycles.)
 *
 * Debian ships no qemu-plugin.h, so the part of plugin API version 1 (QEMU 7.x) used here is
 * declared below by hand. */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* --- QEMU plugin API v1, the subset this plugin calls --- */
typedef uint64_t qemu_plugin_id_t;
typedef struct {
  const char* target_name;
  struct {
    int min;
    int cur;
  } version;
  bool system_emulation;
  union {
    struct {
      int smp_vcpus;
      int max_vcpus;
    } system;
  };
} qemu_info_t;
struct qemu_plugin_tb;
struct qemu_plugin_insn;
enum qemu_plugin_cb_flags { QEMU_PLUGIN_CB_NO_REGS, QEMU_PLUGIN_CB_R_REGS, QEMU_PLUGIN_CB_RW_REGS };
enum qemu_plugin_op { QEMU_PLUGIN_INLINE_ADD_U64 };
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb* tb);
typedef void (*qemu_plugin_vcpu_udata_cb_t)(unsigned int vcpu_index, void* userdata);
typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void* userdata);
void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb* tb);
struct qemu_plugin_insn* qemu_plugin_tb_get_insn(const struct qemu_plugin_tb* tb, size_t idx);
uint64_t qemu_plugin_insn_vaddr(const struct qemu_plugin_insn* insn);
void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb* tb, enum qemu_plugin_op op, void* ptr,
                                              uint64_t imm);
void qemu_plugin_register_vcpu_insn_exec_cb(struct qemu_plugin_insn* insn, qemu_plugin_vcpu_udata_cb_t cb,
                                            enum qemu_plugin_cb_flags flags, void* userdata);
void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void* userdata);
#define QEMU_PLUGIN_EXPORT __attribute__((visibility("default")))
/* --- end of the API declarations --- */

QEMU_PLUGIN_EXPORT int qemu_plugin_version = 1;

static uint64_t g_count;      /* instructions of every block entered so far */
static uint64_t g_last_leave; /* count at the last sf_icount_resume */
static uint64_t g_mark_addr, g_resume_addr;
static FILE* g_out;

/* userdata: instructions of the block at and after the marked instruction (not yet run). */
static void on_mark(unsigned int vcpu, void* userdata) {
  (void)vcpu;
  const uint64_t now = g_count - (uint64_t)(uintptr_t)userdata;
  fprintf(g_out, "%" PRIu64 "\n", now - g_last_leave);
}

static void on_resume(unsigned int vcpu, void* userdata) {
  (void)vcpu;
  g_last_leave = g_count - (uint64_t)(uintptr_t)userdata;
}

static void on_tb(qemu_plugin_id_t id, struct qemu_plugin_tb* tb) {
  (void)id;
  const size_t n = qemu_plugin_tb_n_insns(tb);
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &g_count, n);
  for (size_t i = 0; i < n; ++i) {
    struct qemu_plugin_insn* insn = qemu_plugin_tb_get_insn(tb, i);
    const uint64_t pc = qemu_plugin_insn_vaddr(insn);
    if (pc == g_mark_addr)
      qemu_plugin_register_vcpu_insn_exec_cb(insn, on_mark, QEMU_PLUGIN_CB_NO_REGS, (void*)(uintptr_t)(n - i));
    else if (pc == g_resume_addr)
      qemu_plugin_register_vcpu_insn_exec_cb(insn, on_resume, QEMU_PLUGIN_CB_NO_REGS, (void*)(uintptr_t)(n - i));
  }
}

static void on_exit_cb(qemu_plugin_id_t id, void* userdata) {
  (void)id;
  (void)userdata;
  fprintf(g_out, "total %" PRIu64 "\n", g_count);
  fclose(g_out);
}

QEMU_PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t* info, int argc, char** argv) {
  (void)info;
  const char* out = NULL;
  for (int i = 0; i < argc; ++i) {
    /* Thumb function symbols carry bit 0; instruction addresses do not. */
    if (strncmp(argv[i], "mark=", 5) == 0) g_mark_addr = strtoull(argv[i] + 5, NULL, 0) & ~1ull;
    else if (strncmp(argv[i], "resume=", 7) == 0) g_resume_addr = strtoull(argv[i] + 7, NULL, 0) & ~1ull;
    else if (strncmp(argv[i], "out=", 4) == 0) out = argv[i] + 4;
    else {
      fprintf(stderr, "icount_plugin: unknown argument '%s' (mark=, resume=, out=)\n", argv[i]);
      return -1;
    }
  }
  if (!g_mark_addr || !g_resume_addr || !out) {
    fprintf(stderr, "icount_plugin: need mark=ADDR, resume=ADDR and out=FILE\n");
    return -1;
  }
  g_out = fopen(out, "w");
  if (!g_out) {
    fprintf(stderr, "icount_plugin: cannot write '%s'\n", out);
    return -1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, on_tb);
  qemu_plugin_register_atexit_cb(id, on_exit_cb, NULL);
  return 0;
}
