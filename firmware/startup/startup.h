/* What the start-up code offers the images: the stack high-water mark and the
 * SysTick wrap count (SysTick_Handler). */
#ifndef DQ_STARTUP_H
#define DQ_STARTUP_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

#define DQ_STACK_PAINT 0xC0FFEE11u
extern volatile uint32_t dq_systick_wraps;
/* Bytes of stack ever used (from the painted pattern). */
uint32_t dq_stack_high_water(void);
uint32_t dq_stack_size(void);
/* Paints the free stack again; returns the bytes in use at the call. */
uint32_t dq_stack_repaint(void);

#ifdef __cplusplus
}
#endif

#endif
