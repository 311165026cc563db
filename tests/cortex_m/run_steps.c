/* Runs tpv_sampled_step (the float build) on the recorded states of states.h and prints each
 * step's health, thrust, torque and xc_next as the hex bits of the floats, one line per state.
 * Built for QEMU's mps2-an386 (output by semihosting; instructions per step from SysTick under
 * -icount, where virtual time advances a fixed 2^shift ns per instruction, calibrated by a loop
 * of known length; the stack high-water mark from a painted stack) and for the host (stdout),
 * both with -ffp-contract=off, so the two outputs can be compared bit for bit. */
#include <stdint.h>
#include <string.h>
#include "tpv_sampled.h"
#include "tpv_params.h"
#include "states.h"

#ifdef __arm__
void semihost_write0(const char *s);
#define SYST_CSR (*(volatile uint32_t *)0xE000E010u)
#define SYST_RVR (*(volatile uint32_t *)0xE000E014u)
#define SYST_CVR (*(volatile uint32_t *)0xE000E018u)
#define PAINT 0xA5A5A5A5u
#define PAINT_BYTES 4096u
#define CALIB_LOOPS 100000u
static void out(const char *s) { semihost_write0(s); }
#else
#include <stdio.h>
static void out(const char *s) { fputs(s, stdout); }
#endif

static char *hex(char *p, uint32_t v) {
  int i;
  for (i = 7; i >= 0; --i) *p++ = "0123456789abcdef"[(v >> (4 * i)) & 0xFu];
  *p++ = ' ';
  return p;
}

static uint32_t bits(float f) { uint32_t u; memcpy(&u, &f, sizeof u); return u; }

int main(void) {
  static char line[256];
  float xc[TPV_NXC], thrust, torque[3];
  int k, i, h;
  uint32_t ticks = 0, max_ticks = 0, sum_ticks = 0;
#ifdef __arm__
  volatile uint32_t *sp, *w, *lowest;
  uint32_t calib = 0;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  for (w = sp - PAINT_BYTES / 4; w < sp - 16; ++w) *w = PAINT;     /* below this frame: unused */
  SYST_RVR = 0xFFFFFFu; SYST_CVR = 0; SYST_CSR = 5u;               /* processor clock, no interrupt */
  {                                     /* calibration: CALIB_LOOPS x (subs, bne) = 2 CALIB_LOOPS instructions */
    uint32_t n = CALIB_LOOPS, t0 = SYST_CVR;
    __asm__ volatile("1: subs %0, %0, #1\n\tbne 1b" : "+r"(n));
    calib = (t0 - SYST_CVR) & 0xFFFFFFu;
  }
#endif
  for (k = 0; k < N_STATES; ++k) {
    char *p = line;
    for (i = 0; i < TPV_NXC; ++i) xc[i] = states_xc[k][i];
#ifdef __arm__
    {
      uint32_t t0 = SYST_CVR, t1;
      h = tpv_sampled_step(states_x[k], xc, states_ref[k], tpv_par_default, STATES_TS, &thrust, torque, 0);
      t1 = SYST_CVR;
      ticks = (t0 - t1) & 0xFFFFFFu;                               /* SysTick counts down */
    }
#else
    h = tpv_sampled_step(states_x[k], xc, states_ref[k], tpv_par_default, STATES_TS, &thrust, torque, 0);
#endif
    if (ticks > max_ticks) max_ticks = ticks;
    sum_ticks += ticks;
    p = hex(p, (uint32_t)h);
    p = hex(p, bits(thrust));
    for (i = 0; i < 3; ++i) p = hex(p, bits(torque[i]));
    for (i = 0; i < TPV_NXC; ++i) p = hex(p, bits(xc[i]));
    p[-1] = '\n'; *p = 0;
    out(line);
  }
  {
    char *p = line;
    memcpy(p, "# ticks: max sum calibration; stack bytes: ", 43); p += 43;
    p = hex(p, max_ticks);
    p = hex(p, sum_ticks);
#ifdef __arm__
    p = hex(p, calib);
    for (lowest = sp - PAINT_BYTES / 4; lowest < sp && *lowest == PAINT; ++lowest) {}
    p = hex(p, (uint32_t)((uintptr_t)sp - (uintptr_t)lowest));
#else
    p = hex(p, 0);
    p = hex(p, 0);
#endif
    p[-1] = '\n'; *p = 0;
    out(line);
  }
  return 0;
}
