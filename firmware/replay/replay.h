/* The replay of a sensor log through the firmware library, the same loop on the target
 * (over semihosting, replay_semihost.c) and on the host (spinroll_fw_host).
 *
 * Input stream (little-endian): a replay_header, then one replay_record per log row.
 * Output stream: one spinroll_fw_estimate per record with a gyro sample. */
#ifndef SPINROLL_FW_REPLAY_H
#define SPINROLL_FW_REPLAY_H

#include <stdint.h>

#include "spinroll_fw.h"

#ifdef __cplusplus
extern "C" {
#endif

#define REPLAY_MAGIC 0x57465253u /* "SRFW" */
#define REPLAY_VERSION 2u

typedef struct replay_header {
  uint32_t magic;
  uint32_t version;
  uint32_t config_bytes; /* sizeof(spinroll_fw_config) */
  uint32_t records;
  spinroll_fw_config config;
} replay_header;

enum { REPLAY_GYRO = 1, REPLAY_MAG = 2, REPLAY_LIGHT = 4, REPLAY_ACC = 8 };

typedef struct replay_record {
  uint32_t t_us;
  uint32_t mask; /* REPLAY_* */
  float gyro_rad_s;
  float mag_y, mag_z;
  float light_1, light_2;
  float acc_y, acc_z;
} replay_record;

/* Time spent in the calls, in the units of replay_io.clock (0 when it is null). */
typedef struct replay_timing {
  uint32_t gyro_calls, mag_calls, light_calls, acc_calls;
  uint64_t gyro_ticks, mag_ticks, light_ticks, acc_ticks;
  uint32_t gyro_max, mag_max, light_max, acc_max;
  /* The ticks of overhead_pairs empty measurements (two clock() calls in a row): the
   * measurement's own share of every call's ticks. */
  uint32_t overhead_pairs;
  uint64_t overhead_ticks;
} replay_timing;

typedef struct replay_io {
  void* context;
  /* Reads exactly `bytes` into `buf`; 0 on success. */
  int (*read)(void* context, void* buf, uint32_t bytes);
  /* Writes `bytes`; 0 on success. */
  int (*write)(void* context, const void* buf, uint32_t bytes);
  /* A free-running counter that counts down (a SysTick), or null. */
  uint32_t (*clock)(void);
  uint32_t clock_mask; /* its width, e.g. 0xFFFFFF */
} replay_io;

/* Runs the whole stream; 0 on success, a negative value on bad input or I/O. */
int replay_run(const replay_io* io, spinroll_fw_t* fw, replay_timing* timing);

#ifdef __cplusplus
}
#endif

#endif
