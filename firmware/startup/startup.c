/* Cortex-M4F start-up for the STM32F405: vector table, FPU enable before any
 * other code runs (hard-float code may touch FP registers anywhere, and QEMU's
 * netduinoplus2 faults on an FPU access while CPACR has it off), .data copy,
 * .bss zero, the stack painted for the high-water mark, C++ constructors, main.
 * A fault prints its PC through semihosting and exits with code 3. */
#include <stdint.h>

#include "semihosting.h"
#include "startup.h"

extern uint32_t _sidata, _sdata, _edata, _sbss, _ebss, _sstack, _estack;
extern void (*__preinit_array_start[])(void), (*__preinit_array_end[])(void);
extern void (*__init_array_start[])(void), (*__init_array_end[])(void);
int main(void);

volatile uint32_t dq_systick_wraps;

void dq_start_c(void) __attribute__((noreturn, used));
void dq_start_c(void) {
  for (uint32_t *s = &_sidata, *d = &_sdata; d < &_edata;) *d++ = *s++;
  for (uint32_t* d = &_sbss; d < &_ebss;) *d++ = 0;
  /* paint the stack below the current frame */
  uint32_t* sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  for (uint32_t* d = &_sstack; d < sp - 16;) *d++ = DQ_STACK_PAINT;
  for (void (**f)(void) = __preinit_array_start; f < __preinit_array_end; ++f) (*f)();
  for (void (**f)(void) = __init_array_start; f < __init_array_end; ++f) (*f)();
  sh_exit((uint32_t)main());
}

__attribute__((naked, noreturn)) void Reset_Handler(void) {
  __asm__ volatile(
      "ldr r0, =0xE000ED88\n" /* SCB->CPACR */
      "ldr r1, [r0]\n"
      "orr r1, r1, #(0xF << 20)\n" /* CP10, CP11 full access */
      "str r1, [r0]\n"
      "dsb\n"
      "isb\n"
      "ldr r0, =_estack\n"
      "mov sp, r0\n"
      "b dq_start_c\n");
}

static void fault(const char* what) {
  uint32_t* frame;
  __asm__ volatile("tst lr, #4\n ite eq\n mrseq %0, msp\n mrsne %0, psp" : "=r"(frame));
  sh_puts(what);
  sh_puts(" pc=");
  sh_put_hex(frame[6]);
  sh_puts(" cfsr=");
  sh_put_hex(*(volatile uint32_t*)0xE000ED28u);
  sh_puts("\n");
  sh_exit(3);
}
void HardFault_Handler(void) { fault("HARDFAULT"); }
void MemManage_Handler(void) { fault("MEMMANAGE"); }
void BusFault_Handler(void) { fault("BUSFAULT"); }
void UsageFault_Handler(void) { fault("USAGEFAULT"); }
void Default_Handler(void) { fault("UNEXPECTED IRQ"); }
void SysTick_Handler(void) { ++dq_systick_wraps; }

__attribute__((section(".isr_vector"), used)) void (*const dq_vectors[16])(void) = {
    (void (*)(void))(&_estack), Reset_Handler, Default_Handler, HardFault_Handler, MemManage_Handler,
    BusFault_Handler, UsageFault_Handler, 0, 0, 0, 0, Default_Handler, Default_Handler, 0, Default_Handler,
    SysTick_Handler};

uint32_t dq_stack_high_water(void) {
  const uint32_t* p = &_sstack;
  while (p < &_estack && *p == DQ_STACK_PAINT) ++p;
  return (uint32_t)((uintptr_t)&_estack - (uintptr_t)p);
}

uint32_t dq_stack_repaint(void) {
  uint32_t* sp;
  __asm__ volatile("mov %0, sp" : "=r"(sp));
  for (uint32_t* d = &_sstack; d < sp - 16;) *d++ = DQ_STACK_PAINT;
  return (uint32_t)((uintptr_t)&_estack - (uintptr_t)sp);
}

uint32_t dq_stack_size(void) { return (uint32_t)((uintptr_t)&_estack - (uintptr_t)&_sstack); }
