/* Minimal Cortex-M start-up for the size images: vector table, reset handler (FPU on, .data copied,
 * .bss zeroed, static constructors run, main), and a default handler that parks the core.
 * Linked with -nostartfiles against cortex_m.ld; newlib supplies only the library functions the
 * image calls (nano specs), with nosys stubs for the system calls it would need. In C, as vendor
 * start-up files are: C++ may not call main. */
#include <stdint.h>

/* Symbols defined by cortex_m.ld. */
extern uint32_t __stack_top;
extern uint32_t __data_load_start, __data_start, __data_end;
extern uint32_t __bss_start, __bss_end;
extern void (*__init_array_start[])(void);
extern void (*__init_array_end[])(void);

int main(void);

__attribute__((noreturn)) void Default_Handler(void) {
  for (;;) {
  }
}

__attribute__((noreturn)) void Reset_Handler(void) {
  /* CPACR: full access to CP10/CP11 (the FPU) before any floating-point instruction runs. */
  volatile uint32_t* const cpacr = (volatile uint32_t*)0xE000ED88u;
  *cpacr |= 0xFu << 20;
  __asm__ volatile("dsb\n\tisb" ::: "memory");

  const uint32_t* src = &__data_load_start;
  for (uint32_t* dst = &__data_start; dst < &__data_end;) *dst++ = *src++;
  for (uint32_t* dst = &__bss_start; dst < &__bss_end;) *dst++ = 0u;
  for (void (**ctor)(void) = __init_array_start; ctor < __init_array_end; ++ctor) (*ctor)();

  main();
  Default_Handler();
}

/* Initial stack pointer, then the 15 system exceptions of ARMv7-M (device interrupts omitted: the
 * image uses none). The stack pointer entry is an address, stored as one. */
typedef void (*Vector)(void);
typedef union {
  Vector handler;
  const void* address;
} VectorEntry;
__attribute__((section(".isr_vector"), used)) const VectorEntry vector_table[16] = {
    {.address = &__stack_top},
    {Reset_Handler},
    {Default_Handler}, /* NMI */
    {Default_Handler}, /* HardFault */
    {Default_Handler}, /* MemManage */
    {Default_Handler}, /* BusFault */
    {Default_Handler}, /* UsageFault */
    {0},
    {0},
    {0},
    {0},
    {Default_Handler}, /* SVCall */
    {Default_Handler}, /* DebugMonitor */
    {0},
    {Default_Handler}, /* PendSV */
    {Default_Handler}, /* SysTick */
};
