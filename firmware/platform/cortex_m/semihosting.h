/* ARM semihosting for the QEMU target (Arm "Semihosting for AArch32 and AArch64", v2).
 *
 * A semihosting call is `bkpt 0xab` on M-profile with the operation in r0 and a parameter in r1.
 * QEMU services it when started with -semihosting-config enable=on,target=native; without it,
 * the breakpoint is a HardFault. All output is line-oriented text for CTest logs.
 */
#ifndef CFN_PLATFORM_CORTEX_M_SEMIHOSTING_H
#define CFN_PLATFORM_CORTEX_M_SEMIHOSTING_H

#include <stddef.h>

#ifdef __cplusplus
extern "C" {
#endif

/* Writes a NUL-terminated string to the debug console (SYS_WRITE0). */
void cfn_semihosting_write0(const char* text);

/* Writes `length` bytes to the host's stdout (stream 1) or stderr (stream 2) through SYS_WRITE
 * on the ":tt" console. Returns the number of bytes written, or -1 for another stream. */
int cfn_semihosting_write(int stream, const char* bytes, size_t length);

/* Ends the emulation with `exit_code` as QEMU's exit status. Uses SYS_EXIT_EXTENDED when the
 * host reports it in ":semihosting-features"; otherwise SYS_EXIT, which can only say success
 * (status 0) or failure (status 1). */
__attribute__((noreturn)) void cfn_semihosting_exit(int exit_code);

/* Whether the host offers SYS_EXIT_EXTENDED (feature byte 0, bit 0). */
int cfn_semihosting_has_exit_extended(void);

#ifdef __cplusplus
}
#endif

#endif
