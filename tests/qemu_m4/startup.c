/* SPDX-License-Identifier: MIT */
/* Reset and fault handlers, vector table and semihosting of the bare-metal harness. */
#include "semihosting.h"

#define SYS_WRITE0 0x04
#define SYS_EXIT 0x18
#define ADP_STOPPED_APPLICATION_EXIT 0x20026
#define ADP_STOPPED_RUN_TIME_ERROR 0x20023
#define CPACR (*(volatile unsigned long*)0xE000ED88)

extern unsigned long _sidata[], _sdata[], _edata[], _sbss[], _ebss[], _estack[];
int main(void);

static long semihost(long operation, const void* argument) {
  register long r0 __asm("r0") = operation;
  register const void* r1 __asm("r1") = argument;
  __asm volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

void nasrl_write(const char* text) {
  semihost(SYS_WRITE0, text);
}

void nasrl_exit(int ok) {
  semihost(SYS_EXIT, (const void*)(ok ? ADP_STOPPED_APPLICATION_EXIT : ADP_STOPPED_RUN_TIME_ERROR));
  for (;;) {
  }
}

void nasrl_reset(void);
void nasrl_reset(void) {
  /* The FPU is off at reset (a float instruction would fault): full access to CP10 and CP11,
   * before any code that may use its registers. */
  CPACR |= 0xFUL << 20;
  __asm volatile("dsb\n\tisb" ::: "memory");
  unsigned long* to = _sdata;
  for (const unsigned long* from = _sidata; to < _edata;) *to++ = *from++;
  for (to = _sbss; to < _ebss;) *to++ = 0;
  nasrl_exit(main() == 0);
}

static void nasrl_fault(void) {
  nasrl_write("fault\n");
  nasrl_exit(0);
}

typedef void (*nasrl_handler)(void);
struct nasrl_vector_table {
  void* initial_stack;
  nasrl_handler handlers[6]; /* reset, NMI, hard, memory management, bus and usage faults */
};

__attribute__((section(".isr_vector"), used)) const struct nasrl_vector_table nasrl_vectors = {
    _estack, {nasrl_reset, nasrl_fault, nasrl_fault, nasrl_fault, nasrl_fault, nasrl_fault}};
