/* Cortex-M4F (single-precision FPU), sized like an STM32F407: 1 MB flash, 128 KB SRAM. */
MEMORY
{
  FLASH (rx)  : ORIGIN = 0x08000000, LENGTH = 1024K
  RAM   (rwx) : ORIGIN = 0x20000000, LENGTH = 128K
}
INCLUDE cortex_m.ld
