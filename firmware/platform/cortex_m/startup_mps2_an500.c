/* Reset and exception entry for the Cortex-M7 on QEMU mps2-an500 (memory map in
 * toolchain/mps2-an500.ld).
 *
 * Out of reset the core loads SP from word 0 and the reset handler from word 1 of the vector
 * table at 0x0. The reset handler prepares memory for C++ (copies .data, zeroes .bss, runs the
 * static constructors in .init_array, which the gtest_lite test registry relies on), calls
 * main() and hands main's return value to the host as QEMU's exit status via semihosting.
 * A fault or unexpected interrupt prints its name and exits with a distinct status so a broken
 * test image fails at once instead of hanging until the CTest timeout.
 */
#include <stdint.h>

#include "firmware/platform/cortex_m/semihosting.h"

/* Exit status of an image that took a fault (distinct from test failures, which exit 1). */
enum { kExitStatusFault = 3 };

extern uint32_t __data_start;
extern uint32_t __data_end;
extern uint32_t __data_load_start;
extern uint32_t __bss_start;
extern uint32_t __bss_end;
extern uint32_t __stack_top;
typedef void (*init_function)(void);
extern init_function __preinit_array_start[];
extern init_function __preinit_array_end[];
extern init_function __init_array_start[];
extern init_function __init_array_end[];

int main(void);

/* The C++ ABI's identity of this image for __cxa_atexit; normally from crtbegin.o, which we
 * do not link. */
void* __dso_handle = 0;

__attribute__((noreturn)) static void report_fault(const char* what) {
  cfn_semihosting_write0(what);
  cfn_semihosting_exit(kExitStatusFault);
}

void cfn_nmi_handler(void) { report_fault("cortex-m: NMI\n"); }
void cfn_hard_fault_handler(void) { report_fault("cortex-m: HardFault\n"); }
void cfn_mem_manage_handler(void) { report_fault("cortex-m: MemManage fault\n"); }
void cfn_bus_fault_handler(void) { report_fault("cortex-m: BusFault\n"); }
void cfn_usage_fault_handler(void) { report_fault("cortex-m: UsageFault\n"); }
void cfn_unexpected_interrupt(void) { report_fault("cortex-m: unexpected interrupt\n"); }

__attribute__((noreturn)) void cfn_reset_handler(void) {
  /* Word-wise loops: the linker script aligns all four bounds to 4 bytes. */
  const uint32_t* source = &__data_load_start;
  for (uint32_t* destination = &__data_start; destination < &__data_end; ++destination) {
    *destination = *source++;
  }
  for (uint32_t* word = &__bss_start; word < &__bss_end; ++word) {
    *word = 0u;
  }
  for (init_function* f = __preinit_array_start; f < __preinit_array_end; ++f) {
    (*f)();
  }
  for (init_function* f = __init_array_start; f < __init_array_end; ++f) {
    (*f)();
  }
  cfn_semihosting_exit(main());
}

/* 16 system entries + the 32 external interrupts QEMU's mps2-an500 wires to the NVIC. Word 0 is
 * a data address (the initial stack pointer), hence a struct rather than an array of handlers. */
enum { kSystemVectors = 16, kExternalInterrupts = 32 };
typedef void (*exception_handler)(void);
struct vector_table {
  void* initial_stack_pointer;
  exception_handler handlers[kSystemVectors - 1 + kExternalInterrupts];
};

#define CFN_IRQ4 cfn_unexpected_interrupt, cfn_unexpected_interrupt, cfn_unexpected_interrupt, \
                 cfn_unexpected_interrupt
#define CFN_IRQ16 CFN_IRQ4, CFN_IRQ4, CFN_IRQ4, CFN_IRQ4

__attribute__((section(".vectors"), used)) const struct vector_table cfn_vector_table = {
    &__stack_top,
    {
        cfn_reset_handler,         /* 1: Reset */
        cfn_nmi_handler,           /* 2: NMI */
        cfn_hard_fault_handler,    /* 3: HardFault */
        cfn_mem_manage_handler,    /* 4: MemManage */
        cfn_bus_fault_handler,     /* 5: BusFault */
        cfn_usage_fault_handler,   /* 6: UsageFault */
        0, 0, 0, 0,                /* 7-10: reserved */
        cfn_unexpected_interrupt,  /* 11: SVCall */
        cfn_unexpected_interrupt,  /* 12: DebugMonitor */
        0,                         /* 13: reserved */
        cfn_unexpected_interrupt,  /* 14: PendSV */
        cfn_unexpected_interrupt,  /* 15: SysTick */
        CFN_IRQ16, CFN_IRQ16,      /* 16-47: external interrupts 0-31 */
    },
};
