/* Linker script for QEMU's mps2-an386 (Cortex-M4F, ARM AN386).
 * Memory map (QEMU hw/arm/mps2.c): ZBT SSRAM1 4 MiB at 0x00000000 (code, the
 * vector table must sit at address 0), ZBT SSRAM2/3 4 MiB at 0x20000000 (data).
 * QEMU's -kernel loader places every ELF segment at its address, so no
 * flash-to-RAM copy of .data is needed. */
ENTRY(Reset_Handler)

MEMORY
{
  CODE (rx)  : ORIGIN = 0x00000000, LENGTH = 4M
  RAM  (rwx) : ORIGIN = 0x20000000, LENGTH = 4M
}

__stack_size = 0x10000;

SECTIONS
{
  .vectors : { KEEP(*(.vectors)) } > CODE
  .text :
  {
    *(.text*)
    KEEP(*(.init)) KEEP(*(.fini))
    *(.rodata*)
    . = ALIGN(4);
  } > CODE
  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > CODE
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > CODE
  .preinit_array : { PROVIDE_HIDDEN(__preinit_array_start = .); KEEP(*(.preinit_array*)) PROVIDE_HIDDEN(__preinit_array_end = .); } > CODE
  .init_array : { PROVIDE_HIDDEN(__init_array_start = .); KEEP(*(SORT(.init_array.*))) KEEP(*(.init_array*)) PROVIDE_HIDDEN(__init_array_end = .); } > CODE
  .fini_array : { PROVIDE_HIDDEN(__fini_array_start = .); KEEP(*(SORT(.fini_array.*))) KEEP(*(.fini_array*)) PROVIDE_HIDDEN(__fini_array_end = .); } > CODE

  .data : { . = ALIGN(4); *(.data*) . = ALIGN(4); } > RAM
  .bss (NOLOAD) :
  {
    . = ALIGN(4);
    __bss_start__ = .;
    *(.bss*) *(COMMON)
    . = ALIGN(4);
    __bss_end__ = .;
  } > RAM
  end = .;
  __end__ = .;
  PROVIDE(_end = .);
  .stack (NOLOAD) : { . = ALIGN(8); . = . + __stack_size; __stack_top = .; } > RAM
  /* newlib's crt0 reads these when the semihosting HEAPINFO call gives no answer */
  PROVIDE(__stack = __stack_top);
  PROVIDE(_stack = __stack_top);
}
