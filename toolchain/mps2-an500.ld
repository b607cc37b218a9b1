/* Linker script for QEMU -M mps2-an500 (Arm AN500 FPGA image, Cortex-M7).
 *
 * QEMU maps (hw/arm/mps2.c, AN385/AN386/AN500 branch):
 *   0x00000000 .. 0x003fffff  ZBT SSRAM1, 4 MiB   -> CODE: vectors, text, rodata, .data image
 *   0x20000000 .. 0x203fffff  ZBT SSRAM2&3, 4 MiB -> RAM: .data, .bss, heap, stack
 * (both are mirrored at +4 MiB; a 16 MiB PSRAM at 0x60000000 is left unused).
 * The vector table sits at 0x0, where VTOR points out of reset. CODE is RAM in QEMU, but we treat
 * it as flash: .data is stored there and copied to RAM by the reset handler, as on real parts.
 */
MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

ENTRY(cfn_reset_handler)

/* The stack is reserved at the top of RAM; the heap (test images only) is what lies between
 * the end of .bss and the stack. Fixtures in target tests live on the stack, hence the size. */
__stack_size = DEFINED(__stack_size) ? __stack_size : 512K;

SECTIONS
{
  .vectors :
  {
    KEEP(*(.vectors))
  } > CODE

  .text :
  {
    *(.text .text.* .gnu.linkonce.t.*)
    *(.glue_7 .glue_7t .vfp11_veneer .v4_bx)
    . = ALIGN(4);
  } > CODE

  .rodata :
  {
    *(.rodata .rodata.* .gnu.linkonce.r.*)
    . = ALIGN(4);
  } > CODE

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
  .ARM.exidx :
  {
    __exidx_start = .;
    *(.ARM.exidx* .gnu.linkonce.armexidx.*)
    __exidx_end = .;
  } > CODE

  /* Static constructors (the gtest_lite registry uses them); run by the reset handler. */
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
  } > CODE

  /* Never run (firmware does not exit) but kept so that nothing dangles. */
  .fini_array :
  {
    KEEP(*(SORT(.fini_array.*)))
    KEEP(*(.fini_array))
    . = ALIGN(4);
  } > CODE

  .data :
  {
    . = ALIGN(4);
    __data_start = .;
    *(.data .data.* .gnu.linkonce.d.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > CODE
  __data_load_start = LOADADDR(.data);

  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start = .;
    *(.bss .bss.* .gnu.linkonce.b.* COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  __heap_start = ALIGN(__bss_end, 8);
  end = __heap_start;
  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
  __stack_limit = __stack_top - __stack_size;
  __heap_end = __stack_limit;
  ASSERT(__heap_start <= __stack_limit, "RAM overflow: .data + .bss leave no room for the stack")

}
