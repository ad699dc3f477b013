/* Sections of the Cortex-M size images. The MEMORY regions come from the target's file
 * (memory_cortex_m7.ld, memory_cortex_m4.ld), which INCLUDEs this one. Stack and heap are
 * reserved at the top of RAM, so an image that does not fit fails to link. */

ENTRY(Reset_Handler)

STACK_SIZE = 8K;
HEAP_SIZE = DEFINED(HEAP_SIZE) ? HEAP_SIZE : 16K;  /* only used if something links malloc */

SECTIONS
{
  .isr_vector : ALIGN(4)
  {
    KEEP(*(.isr_vector))
  } > FLASH

  .text : ALIGN(4)
  {
    *(.text .text.*)
    *(.rodata .rodata.*)
    KEEP(*(.init))
    KEEP(*(.fini))
    . = ALIGN(4);
  } > FLASH

  .ARM.extab : { *(.ARM.extab* .gnu.linkonce.armextab.*) } > FLASH
  .ARM.exidx : { __exidx_start = .; *(.ARM.exidx* .gnu.linkonce.armexidx.*) __exidx_end = .; } > FLASH

  .init_array : ALIGN(4)
  {
    __init_array_start = .;
    KEEP(*(SORT(.init_array.*)))
    KEEP(*(.init_array))
    __init_array_end = .;
  } > FLASH

  .data : ALIGN(4)
  {
    __data_start = .;
    *(.data .data.*)
    . = ALIGN(4);
    __data_end = .;
  } > RAM AT > FLASH
  __data_load_start = LOADADDR(.data);

  .bss (NOLOAD) : ALIGN(4)
  {
    __bss_start = .;
    *(.bss .bss.*)
    *(COMMON)
    . = ALIGN(4);
    __bss_end = .;
  } > RAM

  /* Heap (only used if something links malloc: newlib's nosys _sbrk grows it from `end`) and
   * stack are reserved by symbols, not sections, so arm-none-eabi-size's bss is the image's own. */
  end = ALIGN(__bss_end, 8);
  _end = end;
  __heap_limit = end + HEAP_SIZE;
  __stack_top = ORIGIN(RAM) + LENGTH(RAM);
  ASSERT(__heap_limit + STACK_SIZE <= __stack_top, "RAM overflow: .data + .bss + heap + stack do not fit")

  /DISCARD/ : { *(.note.GNU-stack) *(.gnu_debuglink) }
}
