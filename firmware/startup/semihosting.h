/* ARM semihosting (the debugger / QEMU side does the I/O): text output and the
 * exit code. Under QEMU (-semihosting-config enable=on) SYS_EXIT_EXTENDED makes
 * the code QEMU's own exit status. No stdio: numbers are formatted here. */
#ifndef DQ_SEMIHOSTING_H
#define DQ_SEMIHOSTING_H

#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

void sh_puts(const char* s);          /* no newline added */
void sh_put_u32(uint32_t v);          /* decimal */
void sh_put_i32(int32_t v);
void sh_put_hex(uint32_t v);          /* 0x%08x */
void sh_put_f32(float v);             /* %.6e-like, float arithmetic only */
__attribute__((noreturn)) void sh_exit(uint32_t code);

#ifdef __cplusplus
}
#endif

#endif
