#include "replay.h"

#include <string.h>

/* Records read and estimates written per I/O call: small buffers (.bss), few traps. */
#define REPLAY_BATCH 4
/* Empty measurements for the measurement's own cost. */
#define REPLAY_OVERHEAD_PAIRS 65536u

/* static: the header's configuration would double the stack. The header is read once,
 * before the records: it shares its memory with their buffers. */
static union {
  replay_header header;
  struct {
    replay_record in[REPLAY_BATCH];
    spinroll_fw_estimate out[REPLAY_BATCH];
  } rows;
} buffers;

static uint32_t elapsed(const replay_io* io, uint32_t start, uint32_t end) {
  const uint32_t d = (start - end) & io->clock_mask; /* a down-counter */
  return d;
}

static void account(uint32_t d, uint32_t* calls, uint64_t* ticks, uint32_t* max) {
  ++*calls;
  *ticks += d;
  if (d > *max) *max = d;
}

int replay_run(const replay_io* io, spinroll_fw_t* fw, replay_timing* timing) {
  replay_header* h = &buffers.header;
  memset(timing, 0, sizeof *timing);
  if (io->read(io->context, h, (uint32_t)sizeof *h) != 0) return -1;
  if (h->magic != REPLAY_MAGIC || h->version != REPLAY_VERSION ||
      h->config_bytes != sizeof(spinroll_fw_config))
    return -2;
  if (spinroll_fw_init(fw, &h->config) != 0) return -3;
  if (io->clock) {
    /* The measurement's own cost, as the calls see it: a clock() pair with nothing in
     * between, many times (a call's ticks are resolved to one tick, their sums finer). */
    for (uint32_t i = 0; i < REPLAY_OVERHEAD_PAIRS; ++i) {
      const uint32_t a = io->clock();
      const uint32_t b = io->clock();
      timing->overhead_ticks += elapsed(io, a, b);
    }
    timing->overhead_pairs = REPLAY_OVERHEAD_PAIRS;
  }
  uint32_t left = h->records; /* the last use of the header: the records overwrite it */
  uint32_t out_n = 0;
  while (left > 0) {
    const uint32_t n = left < REPLAY_BATCH ? left : REPLAY_BATCH;
    if (io->read(io->context, buffers.rows.in, n * (uint32_t)sizeof(replay_record)) != 0) return -4;
    left -= n;
    for (uint32_t i = 0; i < n; ++i) {
      const replay_record* r = &buffers.rows.in[i];
      uint32_t a = 0, b = 0;
      if (r->mask & REPLAY_GYRO) {
        if (io->clock) a = io->clock();
        spinroll_fw_gyro(fw, r->t_us, r->gyro_rad_s);
        if (io->clock) {
          b = io->clock();
          account(elapsed(io, a, b), &timing->gyro_calls, &timing->gyro_ticks, &timing->gyro_max);
        }
      }
      if (r->mask & REPLAY_MAG) {
        if (io->clock) a = io->clock();
        (void)spinroll_fw_mag(fw, r->t_us, r->mag_y, r->mag_z);
        if (io->clock) {
          b = io->clock();
          account(elapsed(io, a, b), &timing->mag_calls, &timing->mag_ticks, &timing->mag_max);
        }
      }
      if (r->mask & REPLAY_LIGHT) {
        if (io->clock) a = io->clock();
        (void)spinroll_fw_light(fw, r->t_us, r->light_1, r->light_2);
        if (io->clock) {
          b = io->clock();
          account(elapsed(io, a, b), &timing->light_calls, &timing->light_ticks,
                  &timing->light_max);
        }
      }
      if (r->mask & REPLAY_ACC) {
        if (io->clock) a = io->clock();
        (void)spinroll_fw_accelerometer(fw, r->t_us, r->acc_y, r->acc_z);
        if (io->clock) {
          b = io->clock();
          account(elapsed(io, a, b), &timing->acc_calls, &timing->acc_ticks, &timing->acc_max);
        }
      }
      if (r->mask & REPLAY_GYRO) {
        spinroll_fw_get_estimate(fw, &buffers.rows.out[out_n++]);
        if (out_n == REPLAY_BATCH) {
          if (io->write(io->context, buffers.rows.out,
                        out_n * (uint32_t)sizeof(spinroll_fw_estimate)) != 0)
            return -5;
          out_n = 0;
        }
      }
    }
  }
  if (out_n > 0 &&
      io->write(io->context, buffers.rows.out, out_n * (uint32_t)sizeof(spinroll_fw_estimate)) != 0)
    return -5;
  return 0;
}
