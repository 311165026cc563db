/* Minimal Cortex-M4F start-up for QEMU's mps2-an386 (tests/test_cortex_m.py): vector table,
 * FPU enabled, .data copied, .bss zeroed, main() called, the exit code returned to QEMU by the
 * semihosting call SYS_EXIT_EXTENDED.  Output through semihosting SYS_WRITE0. */
#include <stdint.h>

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _estack;
int main(void);
void Reset_Handler(void);
static void Fault_Handler(void);

#define V(f) ((uintptr_t)(f))
__attribute__((section(".isr_vector"), used))
static const uintptr_t vectors[16] = {
  V(&_estack), V(Reset_Handler), V(Fault_Handler), V(Fault_Handler), V(Fault_Handler), V(Fault_Handler),
  V(Fault_Handler), 0, 0, 0, 0, V(Fault_Handler), V(Fault_Handler), 0, V(Fault_Handler), V(Fault_Handler),
};

static int semihost(int op, const void *arg) {
  register int r0 __asm__("r0") = op;
  register const void *r1 __asm__("r1") = arg;
  __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void semihost_write0(const char *s) { semihost(0x04, s); }

void semihost_exit(int code) {
  uint32_t block[2] = {0x20026u /* ADP_Stopped_ApplicationExit */, (uint32_t)code};
  semihost(0x20, block);                  /* SYS_EXIT_EXTENDED */
  for (;;) {}
}

static void Fault_Handler(void) {
  semihost_write0("FAULT\n");
  semihost_exit(99);
}

void Reset_Handler(void) {
  uint32_t *src = &_sidata, *dst = &_sdata;
  *(volatile uint32_t *)0xE000ED88u |= 0xFu << 20;      /* CPACR: CP10, CP11 full access (the FPU) */
  __asm__ volatile("dsb\n\tisb");
  while (dst < &_edata) *dst++ = *src++;
  for (dst = &_sbss; dst < &_ebss; ) *dst++ = 0;
  semihost_exit(main());
}
