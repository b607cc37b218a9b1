/* Linker script for an STM32H743 (Cortex-M7 at 480 MHz): the memory map of a real flight
 * controller board, used to link the complete node image (core, node, both networks) and prove
 * that it fits. Regions from the STM32H742/743/753/750 reference manual (RM0433), memory map:
 *
 *   0x00000000  ITCM RAM       64 KiB   (unused here: fast code on a board)
 *   0x08000000  Flash         2 MiB    -> vectors, text, rodata (int8 weights), .data image
 *   0x20000000  DTCM RAM     128 KiB   -> the stack (zero-wait-state, CPU only)
 *   0x24000000  AXI SRAM     512 KiB   -> .data, .bss (node state, activation arena)
 *   0x30000000  SRAM1        128 KiB   (unused: DMA buffers, e.g. camera, on a board)
 *   0x30020000  SRAM2        128 KiB   (unused)
 *   0x30040000  SRAM3         32 KiB   (unused)
 *   0x38000000  SRAM4         64 KiB   (unused)
 *   0x38800000  Backup SRAM    4 KiB   (unused)
 *
 * The link fails ("region ... overflowed") when the image does not fit its region.
 * This image is linked only, never run: QEMU has no STM32H7 machine (tests boot mps2-an500).
 */
MEMORY
{
  ITCM     (rwx) : ORIGIN = 0x00000000, LENGTH = 64K
  FLASH    (rx)  : ORIGIN = 0x08000000, LENGTH = 2M
  DTCM     (rw)  : ORIGIN = 0x20000000, LENGTH = 128K
  AXI_SRAM (rw)  : ORIGIN = 0x24000000, LENGTH = 512K
  SRAM1    (rw)  : ORIGIN = 0x30000000, LENGTH = 128K
  SRAM2    (rw)  : ORIGIN = 0x30020000, LENGTH = 128K
  SRAM3    (rw)  : ORIGIN = 0x30040000, LENGTH = 32K
  SRAM4    (rw)  : ORIGIN = 0x38000000, LENGTH = 64K
}

ENTRY(cfn_reset_handler)

__stack_size = DEFINED(__stack_size) ? __stack_size : 64K;

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > FLASH

  .text :
  {
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    . = ALIGN(4);
  } > FLASH

  .rodata :
  {
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > FLASH

  .init_array :
  {
    . = ALIGN(4);
    __preinit_array_start = .;
    KEEP(*(.preinit_array))
    __preinit_array_end = .;
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
    . = ALIGN(4);
  } > FLASH

  .fini_array :
  {
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
    . = ALIGN(4);
  } > FLASH

  .data :
  {
    . = ALIGN(4);
    __data_start = .;
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(4);
    __data_end = .;
  } > AXI_SRAM AT > FLASH
  __data_load_start = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start = .;
    *(.bss .bss.* .gnu.linkonce.b.* COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > AXI_SRAM

  /* No heap in firmware. */
  __heap_start = ALIGN(__bss_end, 8);
  __heap_end = __heap_start;
  end = __heap_start;

  /* The stack fills DTCM from the top. */
  __stack_top = ORIGIN(DTCM) + LENGTH(DTCM);
  __stack_limit = __stack_top - __stack_size;
  ASSERT(__stack_size <= LENGTH(DTCM), "DTCM overflow: the stack does not fit the 128 KiB DTCM")
}
