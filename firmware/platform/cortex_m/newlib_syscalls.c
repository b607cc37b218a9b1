/* The few newlib system calls a test image can reach (printf, malloc, abort, exit), mapped onto
 * semihosting. Linked into target test images only: the firmware image (fc_image) and the core
 * must not need any of them, which the link check enforces. */
#include <errno.h>
#include <stddef.h>
#include <stdint.h>
#include <sys/stat.h>

#include "firmware/platform/cortex_m/semihosting.h"

extern char __heap_start;
extern char __heap_end;

void* _sbrk(ptrdiff_t increment) {
  /* The heap grows from the end of .bss up to the reserved stack (toolchain/mps2-an500.ld). */
  static char* brk = &__heap_start;
  if (increment > &__heap_end - brk || increment < &__heap_start - brk) {
    errno = ENOMEM;
    return (void*)-1;
  }
  char* previous = brk;
  brk += increment;
  return previous;
}

int _write(int file, const char* bytes, int length) {
  if (length < 0) {
    errno = EINVAL;
    return -1;
  }
  const int written = cfn_semihosting_write(file, bytes, (size_t)length);
  if (written < 0) {
    errno = EBADF;
  }
  return written;
}

int _read(int file, char* bytes, int length) {
  (void)file;
  (void)bytes;
  (void)length;
  return 0; /* no stdin: always end of file */
}

int _close(int file) {
  (void)file;
  errno = EBADF;
  return -1;
}

int _lseek(int file, int offset, int whence) {
  (void)file;
  (void)offset;
  (void)whence;
  errno = ESPIPE;
  return -1;
}

int _fstat(int file, struct stat* status) {
  (void)file;
  status->st_mode = S_IFCHR; /* a console: newlib then line-buffers stdout */
  return 0;
}

int _isatty(int file) { return file >= 0 && file <= 2; }

int _getpid(void) { return 1; }

int _kill(int pid, int signal) {
  (void)pid;
  cfn_semihosting_write0("cortex-m: killed by a signal (abort?)\n");
  cfn_semihosting_exit(128 + signal);
}

__attribute__((noreturn)) void _exit(int status) { cfn_semihosting_exit(status); }
