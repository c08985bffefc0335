/*
 * A minimal QEMU TCG plugin that counts the guest instructions executed (user-mode emulation,
 * one vCPU / one guest thread), for scripts/count-instructions.sh:
 *
 *   gcc -shared -fPIC -O2 -o libinsncount.so scripts/qemu-insn-count.c
 *   qemu-aarch64 -plugin ./libinsncount.so -d plugin ./prog ARGS...
 *   -> "insns: N" on QEMU's log (stderr) at exit
 *
 * Debian's qemu-user ships neither plugins nor qemu-plugin.h, so the few declarations needed
 * are written out here, for plugin API version 1 (QEMU 5.2 to 8.x; Debian 12's qemu-user 7.2).
 * Later QEMUs (API >= 2) removed qemu_plugin_register_vcpu_tb_exec_inline: there, use the
 * contrib/plugins "insn" plugin instead.
 *
 * Counting: at translation, one inline "add the block's instruction count" op per translation
 * block, executed on every entry to the block (the method of QEMU's tests/plugin/bb.c inline
 * mode). A block left early (a fault inside it) is still counted whole; a user-mode benchmark
 * hardly faults. The add is not atomic: exact for a single-threaded guest.
 */
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>

/* ---- Declarations of the QEMU plugin API, version 1 (include/qemu/qemu-plugin.h). ---- */
#define PLUGIN_EXPORT __attribute__((visibility("default")))

typedef uint64_t qemu_plugin_id_t;

typedef struct qemu_info_t {
  const char *target_name;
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

struct qemu_plugin_tb; /* opaque */

enum qemu_plugin_op {
  QEMU_PLUGIN_INLINE_ADD_U64 = 0,
};

typedef void (*qemu_plugin_udata_cb_t)(qemu_plugin_id_t id, void *userdata);
typedef void (*qemu_plugin_vcpu_tb_trans_cb_t)(qemu_plugin_id_t id, struct qemu_plugin_tb *tb);

/* Provided by the QEMU executable (resolved when it dlopens this plugin). */
extern void qemu_plugin_register_vcpu_tb_trans_cb(qemu_plugin_id_t id, qemu_plugin_vcpu_tb_trans_cb_t cb);
extern void qemu_plugin_register_vcpu_tb_exec_inline(struct qemu_plugin_tb *tb, enum qemu_plugin_op op,
                                                     void *ptr, uint64_t imm);
extern size_t qemu_plugin_tb_n_insns(const struct qemu_plugin_tb *tb);
extern void qemu_plugin_register_atexit_cb(qemu_plugin_id_t id, qemu_plugin_udata_cb_t cb, void *userdata);
extern void qemu_plugin_outs(const char *string);

/* The API level this plugin is written against; QEMU refuses plugins outside [min, cur]. */
PLUGIN_EXPORT int qemu_plugin_version = 1;

/* ---- The plugin. ---- */
static uint64_t insn_count;

static void tb_trans(qemu_plugin_id_t id, struct qemu_plugin_tb *tb) {
  (void)id;
  qemu_plugin_register_vcpu_tb_exec_inline(tb, QEMU_PLUGIN_INLINE_ADD_U64, &insn_count,
                                           (uint64_t)qemu_plugin_tb_n_insns(tb));
}

static void at_exit(qemu_plugin_id_t id, void *userdata) {
  (void)id, (void)userdata;
  char line[64];
  snprintf(line, sizeof line, "insns: %" PRIu64 "\n", insn_count);
  qemu_plugin_outs(line);
}

PLUGIN_EXPORT int qemu_plugin_install(qemu_plugin_id_t id, const qemu_info_t *info, int argc, char **argv) {
  (void)argc, (void)argv;
  if (info->version.cur < 1 || info->version.min > 1) {
    fprintf(stderr, "qemu-insn-count: QEMU plugin API %d..%d, this plugin needs 1\n", info->version.min,
            info->version.cur);
    return -1;
  }
  qemu_plugin_register_vcpu_tb_trans_cb(id, tb_trans);
  qemu_plugin_register_atexit_cb(id, at_exit, NULL);
  return 0;
}
