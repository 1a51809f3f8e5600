/* The replay program for QEMU's mps2-an386 board (Cortex-M4F): reads the replay stream
 * fw-in.bin over semihosting, runs it through the firmware library and writes the
 * estimates to fw-out.bin and one line of measurements to the console:
 *   calls and SysTick ticks of the gyro, magnetometer and light calls (their mean and
 *   largest), ticks of a calibration loop of known instruction count, and the stack used.
 * Under `qemu-system-arm -icount shift=0` one instruction is one nanosecond of virtual
 * time, so ticks times the calibration's instructions per tick are instructions.
 * No C library start-up, no stdio, no heap: its own vector table, reset handler and
 * semihosting calls (bkpt 0xab). */
#include <stdint.h>
#include <string.h>

#include "replay.h"
#include "spinroll_fw.h"

/* ---- semihosting ---------------------------------------------------------------- */
enum { SYS_OPEN = 0x01, SYS_CLOSE = 0x02, SYS_WRITE = 0x05, SYS_READ = 0x06, SYS_EXIT = 0x18 };

static int32_t semihost(int32_t op, const void* arg) {
  register int32_t r0 __asm__("r0") = op;
  register const void* r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

static int32_t sh_open(const char* name, int32_t mode) {
  const uint32_t a[3] = {(uint32_t)(uintptr_t)name, (uint32_t)mode, (uint32_t)strlen(name)};
  return semihost(SYS_OPEN, a);
}
static void sh_close(int32_t h) {
  const uint32_t a[1] = {(uint32_t)h};
  (void)semihost(SYS_CLOSE, a);
}
static int sh_read(void* context, void* buf, uint32_t bytes) {
  const uint32_t a[3] = {(uint32_t) * (int32_t*)context, (uint32_t)(uintptr_t)buf, bytes};
  return semihost(SYS_READ, a) == 0 ? 0 : -1; /* the bytes not read */
}
static int sh_write_handle(int32_t h, const void* buf, uint32_t bytes) {
  const uint32_t a[3] = {(uint32_t)h, (uint32_t)(uintptr_t)buf, bytes};
  return semihost(SYS_WRITE, a) == 0 ? 0 : -1;
}
static int32_t out_handle = -1;
static int sh_write(void* context, const void* buf, uint32_t bytes) {
  (void)context;
  return sh_write_handle(out_handle, buf, bytes);
}
static void __attribute__((noreturn)) sh_exit(int ok) {
  /* ADP_Stopped_ApplicationExit: QEMU exits with 0; RunTimeErrorUnknown: with 1. */
  (void)semihost(SYS_EXIT, (const void*)(uintptr_t)(ok ? 0x20026u : 0x20023u));
  for (;;) {
  }
}

/* ---- SysTick: a 24-bit down-counter at the processor clock --------------------- */
#define SYST_CSR (*(volatile uint32_t*)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t*)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t*)0xE000E018u)
static uint32_t systick(void) {
  return SYST_CVR;
}

/* A loop of a known instruction count (4 per iteration: the loop is written in assembly
 * so the compiler cannot change it) timed with SysTick. */
static uint32_t calibration_ticks(uint32_t iterations) {
  const uint32_t a = systick();
  __asm__ volatile(
      "1: nop\n"
      "   nop\n"
      "   subs %0, %0, #1\n"
      "   bne 1b\n"
      : "+r"(iterations)
      :
      : "cc");
  const uint32_t b = systick();
  return (a - b) & 0xFFFFFFu;
}

/* ---- console line without printf ------------------------------------------------- */
static char line[352];
static uint32_t line_n = 0;
static void put_str(const char* s) {
  while (*s && line_n < sizeof line - 1) line[line_n++] = *s++;
}
static void put_u64(uint64_t v) {
  char d[21];
  int n = 0;
  do {
    d[n++] = (char)('0' + (int)(v % 10u));
    v /= 10u;
  } while (v != 0u && n < 20);
  while (n > 0 && line_n < sizeof line - 1) line[line_n++] = d[--n];
}
static void put_kv(const char* key, uint64_t v) {
  put_str(key);
  put_str("=");
  put_u64(v);
  put_str(" ");
}

/* ---- errno ---------------------------------------------------------------------- */
/* The math library reports domain errors through errno, which newlib keeps in a 1 KB
 * reentrancy structure; one int serves this single-threaded program. */
static int errno_value;
int* __errno(void);
int* __errno(void) {
  return &errno_value;
}

/* ---- start-up ------------------------------------------------------------------- */
extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _sstack, _estack;
int main(void);

#define STACK_PAINT 0xC5C5C5C5u

void Reset_Handler(void) {
  /* The FPU (CP10, CP11) before any floating-point instruction. */
  *(volatile uint32_t*)0xE000ED88u |= 0xFu << 20;
  __asm__ volatile("dsb\n isb" ::: "memory");
  uint32_t* src = &_sidata;
  for (uint32_t* dst = &_sdata; dst < &_edata;) *dst++ = *src++;
  for (uint32_t* dst = &_sbss; dst < &_ebss;) *dst++ = 0u;
  /* Paint the stack below the current frame, for its high-water mark. */
  uint32_t* sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  for (uint32_t* p = &_sstack; p < sp - 16; ++p) *p = STACK_PAINT;
  sh_exit(main() == 0);
}

static void __attribute__((noreturn)) Fault_Handler(void) {
  sh_exit(0);
}

__attribute__((section(".isr_vector"), used)) static void (*const vectors[16])(void) = {
    (void (*)(void))(&_estack),
    Reset_Handler,
    Fault_Handler,
    Fault_Handler,
    Fault_Handler,
    Fault_Handler,
    Fault_Handler,
    0,
    0,
    0,
    0,
    Fault_Handler,
    Fault_Handler,
    0,
    Fault_Handler,
    Fault_Handler};

static uint32_t stack_used(void) {
  const uint32_t* p = &_sstack;
  while (p < &_estack && *p == STACK_PAINT) ++p;
  return (uint32_t)((uintptr_t)&_estack - (uintptr_t)p);
}

static spinroll_fw_t fw;

int main(void) {
  SYST_RVR = 0xFFFFFFu;
  SYST_CVR = 0u;
  SYST_CSR = 5u;                         /* enabled, processor clock, no interrupt */
  int32_t in = sh_open("fw-in.bin", 1);  /* "rb" */
  out_handle = sh_open("fw-out.bin", 5); /* "wb" */
  int32_t console = sh_open(":tt", 4);   /* "w" */
  if (in < 0 || out_handle < 0 || console < 0) return 1;
  replay_io io = {&in, sh_read, sh_write, systick, 0xFFFFFFu};
  replay_timing t;
  const int r = replay_run(&io, &fw, &t);
  sh_close(in);
  sh_close(out_handle);
  put_kv("status", (uint64_t)(r < 0 ? -r : r));
  put_kv("gyro_calls", t.gyro_calls);
  put_kv("gyro_ticks", t.gyro_ticks);
  put_kv("gyro_max", t.gyro_max);
  put_kv("mag_calls", t.mag_calls);
  put_kv("mag_ticks", t.mag_ticks);
  put_kv("mag_max", t.mag_max);
  put_kv("light_calls", t.light_calls);
  put_kv("light_ticks", t.light_ticks);
  put_kv("light_max", t.light_max);
  put_kv("acc_calls", t.acc_calls);
  put_kv("acc_ticks", t.acc_ticks);
  put_kv("acc_max", t.acc_max);
  put_kv("overhead_pairs", t.overhead_pairs);
  put_kv("overhead_ticks", t.overhead_ticks);
  put_kv("calib_insns", 4u * 1000000u);
  put_kv("calib_ticks", calibration_ticks(1000000u));
  put_kv("stack_bytes", stack_used());
  put_str("\n");
  (void)sh_write_handle(console, line, line_n);
  return r == 0 ? 0 : 1;
}
