/* ARM semihosting calls; see semihosting.h. */
#include "firmware/platform/cortex_m/semihosting.h"

#include <stdint.h>

/* Operation numbers and exit reasons from the semihosting specification. */
enum {
  kSysOpen = 0x01,
  kSysClose = 0x02,
  kSysWrite0 = 0x04,
  kSysWrite = 0x05,
  kSysRead = 0x06,
  kSysFlen = 0x0C,
  kSysExit = 0x18,
  kSysExitExtended = 0x20,
};
static const uint32_t kAdpStoppedApplicationExit = 0x20026u;
static const uint32_t kAdpStoppedRunTimeErrorUnknown = 0x20023u;

/* SYS_OPEN modes: "r" is 0, "w" is 4, "a" is 8. On ":tt", "w" is stdout and "a" stderr. */
enum { kModeRead = 0, kModeWrite = 4, kModeAppend = 8 };

static uintptr_t semihosting_call(uintptr_t operation, const void* parameter) {
  register uintptr_t r0 __asm__("r0") = operation;
  register const void* r1 __asm__("r1") = parameter;
  __asm__ volatile("bkpt 0xab" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

static size_t string_length(const char* text) {
  size_t n = 0;
  while (text[n] != '\0') {
    ++n;
  }
  return n;
}

static intptr_t open_file(const char* name, uintptr_t mode) {
  const uintptr_t block[3] = {(uintptr_t)name, mode, string_length(name)};
  return (intptr_t)semihosting_call(kSysOpen, block);
}

void cfn_semihosting_write0(const char* text) { semihosting_call(kSysWrite0, text); }

int cfn_semihosting_write(int stream, const char* bytes, size_t length) {
  /* Handles are opened on first use; -1 is the "failed" value SYS_OPEN returns. */
  static intptr_t handles[2] = {-2, -2};
  if (stream != 1 && stream != 2) {
    return -1;
  }
  intptr_t* handle = &handles[stream - 1];
  if (*handle == -2) {
    *handle = open_file(":tt", stream == 1 ? kModeWrite : kModeAppend);
  }
  if (*handle < 0) {
    return -1;
  }
  const uintptr_t block[3] = {(uintptr_t)*handle, (uintptr_t)bytes, length};
  const uintptr_t not_written = semihosting_call(kSysWrite, block);
  return (int)(length - not_written);
}

int cfn_semihosting_has_exit_extended(void) {
  /* ":semihosting-features" holds the magic "SHFB" then feature bytes; absent on old hosts. */
  const intptr_t handle = open_file(":semihosting-features", kModeRead);
  if (handle < 0) {
    return 0;
  }
  int supported = 0;
  const uintptr_t flen_block[1] = {(uintptr_t)handle};
  if ((intptr_t)semihosting_call(kSysFlen, flen_block) >= 5) {
    unsigned char bytes[5] = {0, 0, 0, 0, 0};
    const uintptr_t read_block[3] = {(uintptr_t)handle, (uintptr_t)bytes, sizeof bytes};
    const uintptr_t not_read = semihosting_call(kSysRead, read_block);
    supported = not_read == 0 && bytes[0] == 'S' && bytes[1] == 'H' && bytes[2] == 'F' &&
                bytes[3] == 'B' && (bytes[4] & 1u) != 0;
  }
  const uintptr_t close_block[1] = {(uintptr_t)handle};
  semihosting_call(kSysClose, close_block);
  return supported;
}

void cfn_semihosting_exit(int exit_code) {
  if (cfn_semihosting_has_exit_extended()) {
    const uintptr_t block[2] = {kAdpStoppedApplicationExit, (uintptr_t)(intptr_t)exit_code};
    semihosting_call(kSysExitExtended, block);
  } else {
    /* On AArch32, SYS_EXIT takes the reason itself in r1, not a block. */
    semihosting_call(kSysExit, (const void*)(uintptr_t)(exit_code == 0
                                                            ? kAdpStoppedApplicationExit
                                                            : kAdpStoppedRunTimeErrorUnknown));
  }
  for (;;) {
    /* Only reached without a semihosting host: stop here rather than run off the end. */
    __asm__ volatile("bkpt 0x00");
  }
}
